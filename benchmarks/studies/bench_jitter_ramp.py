"""SIHD-2 on a ramp with jittered timestamps: when the exact fixed point is stable.

    python benchmarks/studies/bench_jitter_ramp.py [--n 20000] [--h 2e-4]

A ramp y = 3 t is an exact fixed point of SIHD-2 with timestamps, whatever
the jitter (docs/core.md, irregular sampling): started on it (x1 = y(0),
x2 = 3), the scheme stays on it in exact arithmetic. In floating point the
rounding of each step perturbs it, and the time-varying error recursion

    e(k+1) = theta1*e(k) + h_{k+1}*w(k),  w(k+1) = w(k) - (1-theta2)*e(k+1)/h_{k+1}

(w = 3 - x2; tests/test_schemes.py checks it step by step) either damps the
perturbation or amplifies it. Each line prints, for a (theta1, theta2) and a
jitter (periods drawn uniformly in h*[1 - j, 1 + j], seed 0), the largest
|x2 - 3| over the second half of the run. Nothing but the timestamps is random.
"""

from __future__ import annotations

import argparse

import numpy as np

import sihd

THETAS = ((0.0, 0.0), (0.5, 0.5), (0.8, 0.5), (0.9, 0.37), (0.98, 0.37))
JITTERS = (0.0, 0.1, 0.3, 0.5)


def run(theta, jitter, n, h, seed=0, v=3.0):
    rng = np.random.default_rng(seed)
    hs = np.concatenate([[h], h * rng.uniform(1 - jitter, 1 + jitter, n - 1)])
    t = np.cumsum(hs) - h
    y = v * t
    d = sihd.SIHD2(h=h, theta1=theta[0], theta2=theta[1])
    d.reset(x1=0.0, x2=v)
    try:
        x2 = d.process(y, t=t).x2
    except (OverflowError, ValueError) as exc:  # an unstable run may overflow
        return float("inf"), f"({type(exc).__name__})"
    return float(np.max(np.abs(x2[n // 2:] - v))), ""


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20000, help="samples per run (default 20000)")
    ap.add_argument("--h", type=float, default=2e-4, help="nominal period, s (default 2e-4)")
    a = ap.parse_args(argv)
    print(f"SIHD-2 (alpha 0.75, mu 1, lambda1 = lambda2 = 1e6) on y = 3 t, h = {a.h:g} s, n = {a.n}:")
    print("max |x2 - 3| over the second half, V/s (V = unit of y)")
    print("theta1, theta2 | " + " | ".join(f"jitter +-{int(j * 100)} %" for j in JITTERS))
    for th in THETAS:
        cells = []
        for j in JITTERS:
            worst, note = run(th, j, a.n, a.h)
            cells.append(f"{worst:.2g}{note}")
        print(f"{th[0]:.2f}, {th[1]:.2f}     | " + " | ".join(cells))


if __name__ == "__main__":
    main()
