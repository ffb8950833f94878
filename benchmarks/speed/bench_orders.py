"""Throughput of SIHD-n's process() against scipy.signal.lfilter of an order-n IIR filter.

    python benchmarks/speed/bench_orders.py [--n 4000000] [--repeat 5] [--results FILE]

For n = 3 and 4, on one float64 channel of --n samples of the paper's noisy RC
voltage (h = 2e-4 s, 0.05 V of noise), all in the same run:

- lfilter running an order-n Butterworth low-pass (``scipy.signal.butter(n, 0.1)``):
  the yardstick, nanoseconds per sample;
- SIHD-n with parameters tuned on that record (linear regime: every projector
  inside its domain on almost every sample), as a ratio to the yardstick;
- SIHD-n with ``lambdas=1e2`` (the projectors saturate on most samples: every
  row then evaluates a signed power), as a ratio to the yardstick.

The tuned parameters are the ``robust_params`` of the ``sihd3`` and ``sihd4``
rows at h1 of a ``sihd reproduce`` results.json given with --results; without
it the script tunes them itself on one training record (SSE against the
reference derivative, ``sihd.tune`` with maxiter 20, popsize 8), which takes
about half a minute. The share of samples on which every row is inside its
domain is printed beside each case.
"""

from __future__ import annotations

import argparse
import json
import platform

import numpy as np
import scipy
import scipy.signal as ss

import sihd
from bench_core import best_time  # the script's own folder is on sys.path
from sihd.signals.rc import rc_experiment

H = 2e-4


def inside_share(d, y):
    """Share of samples k >= 1 on which every row of SIHD-n is inside its domain."""
    x = d.process(y).x
    n = x.shape[1]
    # the prediction of y_k made at k-1: z_1 = sum_j h^j / j! xhat_{j+1}
    z1 = np.zeros(x.shape[0] - 1)
    fact = 1.0
    for j in range(n):
        if j:
            fact *= j
        z1 += H**j / fact * x[:-1, j]
    e = np.abs(y[1:] - z1)
    thr = np.asarray(d.consts["thr"])
    return float(np.mean(np.all(e[:, None] < thr[None, :], axis=1)))


def tuned_params(results_path):
    """{n: params} for n = 3, 4: from a reproduce results.json, or tuned here."""
    if results_path:
        with open(results_path, encoding="utf-8") as f:
            res = json.load(f)
        out = {}
        for row in res["rows"]:
            if row.get("method") in ("sihd3", "sihd4") and row.get("h") == H:
                p = dict(row["robust_params"])
                p.pop("h", None)
                out[int(p["n"])] = p
        missing = {3, 4} - set(out)
        if missing:
            raise SystemExit(f"{results_path}: no sihd3/sihd4 row at h = {H} for n = {sorted(missing)}")
        return out
    rec = rc_experiment(H, seed=0)
    out = {}
    for n in (3, 4):
        r = sihd.tune(f"sihd{n}", rec.v_c, H, rec.reference, options=dict(maxiter=20, popsize=8, seed=0))
        out[n] = dict(r.params)
        out[n].pop("h", None)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4_000_000, help="samples of the timed array")
    ap.add_argument("--repeat", type=int, default=5, help="timed passes (the best is kept)")
    ap.add_argument("--results", default=None, help="results.json of sihd reproduce (its tuned SIHD-3/4 rows)")
    args = ap.parse_args(argv)
    y = np.ascontiguousarray(np.resize(rc_experiment(H, seed=1).v_c, args.n))
    params = tuned_params(args.results)
    import numba

    print(f"machine: {platform.machine()}, numpy {np.__version__}, scipy {scipy.__version__}, "
          f"numba {numba.__version__}; one channel of {args.n} float64 samples, best of {args.repeat}")
    print(f"{'case':34s} {'ns/sample':>10s} {'x lfilter':>10s} {'all rows inside':>16s}")
    for n in (3, 4):
        b, a = ss.butter(n, 0.1)
        t_lf = best_time(lambda: ss.lfilter(b, a, y), args.repeat)
        print(f"{f'lfilter, order {n}':34s} {t_lf / y.size * 1e9:10.2f} {1.0:10.2f} {'':>16s}")
        for name, kw in ((f"SIHD-{n} tuned (linear regime)", params[n]),
                         (f"SIHD-{n} lambdas=1e2 (saturating)", dict(n=n, lambdas=1e2))):
            t = best_time(lambda: sihd.SIHDN(h=H, **kw).process(y), args.repeat)
            share = inside_share(sihd.SIHDN(h=H, **kw), y[:200_000])
            print(f"{name:34s} {t / y.size * 1e9:10.2f} {t / t_lf:10.2f} {share * 100:15.1f}%")


if __name__ == "__main__":
    main()
