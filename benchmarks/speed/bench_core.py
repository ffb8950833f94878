"""Throughput of the kernel schemes' process() and step(), with scipy.signal.lfilter
running a 2nd-order Butterworth filter on the same array as the yardstick.

    python benchmarks/speed/bench_core.py [--n 10000000] [--repeat 3]

The schemes timed are SIHD-2 (unsaturated, and with the paper's h1 tuning),
SIHD-1, ExplicitHomogeneous, HighGain, ImplicitLevant and ImplicitHomogeneous.
All figures are measured in the same run, on a float64 array of n samples:
- samples per second of process() and its time as a ratio to lfilter's;
- the cost of one step() call in microseconds (best of --repeat passes over --steps
  samples; on one channel step() runs the kernel's step function as plain Python);
- the sample rate with 8 channels at once, as a ratio to one channel.
"""

from __future__ import annotations

import argparse
import math
import platform
import time

import numba
import numpy as np
import scipy.signal as ss

import sihd


def best_time(fn, repeat):
    fn()  # warm-up (compilation, caches)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def noisy_rc(n, h, seed=0):
    """A noisy 10.3 Hz sine of 5 V through the paper's RC circuit (Section VI)."""
    t = np.arange(n) * h
    rc = 0.01
    w = 64.71
    vc = 5.0 / np.hypot(1.0, w * rc) * np.sin(w * t - np.arctan(w * rc))
    return vc + 0.05 * np.random.default_rng(seed).standard_normal(n)


def saturated_fraction(d, y):
    """Share of samples where projector N2 saturates (SIHD schemes only)."""
    if not isinstance(d, (sihd.SIHD1, sihd.SIHD2)):
        return "-"
    x1 = d.process(y).x1
    e = np.abs(y[1:] - x1[:-1])
    return f"{np.mean(e >= d.consts['thr2']) * 100:.0f}%"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--steps", type=int, default=300_000)
    args = ap.parse_args(argv)
    n = args.n
    h = 2e-4
    rng = np.random.default_rng(1)
    # a random walk small enough that SIHD-2 (theta = 0) stays in its linear regime
    smooth = np.cumsum(rng.standard_normal(n)) * 1e-5
    noisy = noisy_rc(n, h)
    b, a = ss.butter(2, 0.1)
    t_lf = best_time(lambda: ss.lfilter(b, a, smooth), args.repeat)
    print(f"machine: {platform.machine()}, {numba.get_num_threads()} numba threads, numpy {np.__version__}, "
          f"scipy {ss.__name__ and __import__('scipy').__version__}, numba {numba.__version__}")
    print(f"n = {n} float64 samples; lfilter (2nd-order Butterworth): {t_lf * 1e3:.1f} ms "
          f"= {n / t_lf / 1e6:.1f} Msamples/s")
    cases = [
        ("SIHD2 unsaturated (theta=0, lambda=1e6)", sihd.SIHD2, dict(h=h), smooth),
        ("SIHD2 paper h1 tuning, noisy RC", sihd.SIHD2,
         dict(h=h, alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37), noisy),
        ("SIHD1 paper h1 tuning, noisy RC", sihd.SIHD1, dict(h=h, alpha=0.64, mu=400.0, theta1=0.95), noisy),
        ("ExplicitHomogeneous a=0.75, noisy RC", sihd.ExplicitHomogeneous,
         dict(h=h, alpha=0.75, mu=1.0, lambda1=60.0, lambda2=900.0), noisy),
        ("HighGain, noisy RC", sihd.HighGain, dict(h=h, mu=1.0, lambda1=400.0, lambda2=4e4), noisy),
        ("ImplicitLevant, noisy RC", sihd.ImplicitLevant, dict(h=h, mu=1.0, lambda1=50.0, lambda2=2e4), noisy),
        ("ImplicitHomogeneous a=0.75, noisy RC", sihd.ImplicitHomogeneous,
         dict(h=h, alpha=0.75, mu=1.0, lambda1=50.0, lambda2=2e4), noisy),
    ]
    print()
    print(f"{'process()':44s} {'Msamples/s':>10s} {'x lfilter':>10s} {'step() us':>10s} {'8ch / 1ch':>10s}"
          f" {'N2 sat.':>8s}")
    for name, cls, params, y in cases:
        t_p = best_time(lambda: cls(**params).process(y), args.repeat)
        d = cls(**params)
        d.step(float(y[0]))
        d.step(float(y[1]))  # the second call starts the one-sample path (the step as Python)
        ys = [float(v) for v in y[: args.steps]]
        t_s = math.inf
        for _ in range(args.repeat):  # best pass, like the other columns
            t0 = time.perf_counter()
            for v in ys:
                d.step(v)
            t_s = min(t_s, (time.perf_counter() - t0) / len(ys))
        m8 = n // 8
        y8 = np.ascontiguousarray(np.repeat(y[:m8, None], 8, axis=1) + 1e-3 * rng.standard_normal((m8, 8)))
        t_8 = best_time(lambda: cls(**params).process(y8), args.repeat)
        t_1 = best_time(lambda: cls(**params).process(y8[:, 0].copy()), args.repeat)
        ratio8 = (8 * m8 / t_8) / (m8 / t_1)
        print(f"{name:44s} {n / t_p / 1e6:10.1f} {t_p / t_lf:10.2f} {t_s * 1e6:10.2f} {ratio8:10.2f}"
              f" {saturated_fraction(cls(**params), y):8s}")


if __name__ == "__main__":
    main()
