"""How common 1-ulp-sensitive parameter sets are, and what scoring them costs.

    python benchmarks/studies/bench_sensitivity_random.py               # 512 rows, the figures of docs/robustness.md
    python benchmarks/studies/bench_sensitivity_random.py --rows 2048   # more rows

Draws ``--rows`` random SIHD-2 parameter rows ``[alpha, mu, lambda1, lambda2,
theta1, theta2]`` with one seeded generator (``numpy.random.default_rng(seed)``,
in this order: alpha uniform in [0.5, 0.999], mu log-uniform in [0.1, 1000],
theta1 and theta2 uniform in [0, 0.99]; lambda1 = lambda2 = 1e6) and scores
them with :func:`sihd.tuning.sensitivity.sensitivity_population` (three perturbed
positions, n/4, n/2, 3n/4) on the simulated RC record of Section VI
(:func:`sihd.signals.rc.rc_experiment`, 1 s at h = 2e-4, 5000 samples, noise
seed ``--seed``) at each noise level of ``--noise``. The same rows are then
scored as SIHD-1 (theta2 and lambda2 unused).

Prints

- per method and noise level, the number and percentage of rows whose
  relative change max|dx2| / RMS(x2) is above
  :data:`sihd.tuning.sensitivity.ROBUST_RTOL` (1e-6), with the number of rows whose
  state overflows (relative change inf, counted among them) and the largest
  finite relative change;
- the time of one call scoring the first ``--time-rows`` rows (default 64) of
  SIHD-2 on the first noise level, with ``sensitivity_population`` and with
  :func:`sihd.kernels.sse_population` (the tuner's SSE, scored from n//2 as
  :class:`sihd.tuning.SSEObjective` does), median and minimum of
  ``--repeats`` calls after a compiling call, and their ratio. For reference
  the script also prints the ratio of recursion steps: ``sum(2n - k)`` over
  the perturbed positions k against n for the SSE.

The counts depend only on the seed and the numbers drawn (bit-reproducible on
one machine); the times depend on the machine and its load (numba uses every
core, ``NUMBA_NUM_THREADS`` to change).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import sihd.kernels as K
from sihd.tuning.sensitivity import ROBUST_RTOL, sensitivity_population
from sihd.signals.rc import rc_experiment
from sihd.tuning import KERNEL_CODES


def random_rows(n: int, seed: int) -> np.ndarray:
    """``n`` random SIHD-2 rows ``[alpha, mu, lambda1, lambda2, theta1, theta2]``."""
    rng = np.random.default_rng(seed)
    P = np.empty((n, 6))
    P[:, 0] = rng.uniform(0.5, 0.999, n)
    P[:, 1] = 10.0 ** rng.uniform(-1.0, 3.0, n)
    P[:, 2] = 1e6
    P[:, 3] = 1e6
    P[:, 4] = rng.uniform(0.0, 0.99, n)
    P[:, 5] = rng.uniform(0.0, 0.99, n)
    return P


def _time(fn, repeats: int) -> tuple[float, float]:
    fn()  # compile / warm up
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)), float(np.min(ts))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=512, help="random parameter rows (default 512)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the rows and of the record's noise (default 0)")
    ap.add_argument("--h", type=float, default=2e-4, help="sampling period, s (default 2e-4)")
    ap.add_argument("--noise", type=float, nargs="+", default=[0.05, 0.005, 0.0005],
                    help="scope noise std on v_c, V (default 0.05 0.005 0.0005)")
    ap.add_argument("--time-rows", type=int, default=64, help="rows scored in the timed call (default 64)")
    ap.add_argument("--repeats", type=int, default=20, help="timed calls (default 20)")
    args = ap.parse_args(argv)

    P = random_rows(args.rows, args.seed)
    print(f"{args.rows} random rows, seed {args.seed}, h = {args.h:g} s; sensitive: max|dx2|/RMS(x2) > {ROBUST_RTOL:g}")
    print(f"{'method':7s} {'noise (V)':>9s} {'n':>5s} {'sensitive':>9s} {'%':>6s} {'overflow':>8s} "
          f"{'largest finite':>14s}")
    records = {}
    for method in ("sihd2", "sihd1"):
        for ns in args.noise:
            rec = records.setdefault(ns, rc_experiment(args.h, seed=args.seed, noise_std=ns))
            rel = sensitivity_population(method, P, rec.v_c, args.h)[:, 0]
            bad = int(np.count_nonzero(~(rel <= ROBUST_RTOL)))
            over = int(np.count_nonzero(np.isinf(rel)))
            fin = rel[np.isfinite(rel)]
            big = float(fin.max()) if fin.size else float("nan")
            print(f"{method:7s} {ns:9g} {rec.v_c.size:5d} {bad:9d} {100.0 * bad / args.rows:6.2f} {over:8d} "
                  f"{big:14.2e}")

    rec = records[args.noise[0]]
    n = rec.v_c.size
    Pt = np.ascontiguousarray(P[: args.time_rows])
    y2 = np.ascontiguousarray(rec.v_c[:, None])
    ref2 = np.ascontiguousarray(rec.reference[:, None])
    out = np.empty(Pt.shape[0])
    code = KERNEL_CODES["sihd2"][0]
    t_sens = _time(lambda: sensitivity_population("sihd2", Pt, rec.v_c, args.h), args.repeats)
    t_sse = _time(lambda: K.sse_population(code, Pt, y2, ref2, args.h, n // 2, out), args.repeats)
    ks = [n // 4, n // 2, (3 * n) // 4]
    threads = os.environ.get("NUMBA_NUM_THREADS", str(os.cpu_count()))
    print(f"\ntiming: {Pt.shape[0]} SIHD-2 rows, {n} samples, noise {args.noise[0]:g} V, "
          f"{args.repeats} calls after a compiling one ({platform.machine()}, {threads} numba threads)")
    print(f"  sensitivity_population (3 positions): median {1e3 * t_sens[0]:7.2f} ms, min {1e3 * t_sens[1]:7.2f} ms")
    print(f"  sse_population (SSE from n//2):       median {1e3 * t_sse[0]:7.2f} ms, min {1e3 * t_sse[1]:7.2f} ms")
    print(f"  ratio (median): {t_sens[0] / t_sse[0]:.2f}; recursion steps: {sum(2 * n - k for k in ks) / n:.2f} x n "
          f"against n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
