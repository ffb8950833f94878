"""Accuracy of SIHD-n's saturated powers: one exp2 per row against the shared chain.

    python benchmarks/studies/power_chain_accuracy.py [--samples 3000] [--seed 0]

SIHD-n needs ``|e|^(1 - q(1-alpha))`` for the rows q = 1..n that saturate. The
kernel (:mod:`sihd.kernels.sihdn`) evaluates ``t = exp2(-(1-alpha) log2|e|)``
once and forms ``|e| t^q`` left to right; the alternative is one
``exp2((1 - q(1-alpha)) log2|e|)`` per row. Both are compared here with
numpy's ``power`` in 80-bit extended precision (the reference, 11 bits more
than float64) over ``|e|`` log-uniform in [1e-6, 1e3]; the table gives the
largest error over the rows 1..n, in units in the last place of the float64
result.
"""

from __future__ import annotations

import argparse
import math

import numpy as np


def worst_ulp(alpha: float, n: int, ae: np.ndarray) -> tuple[float, float]:
    """Largest error (ulp) over the rows 1..n: one exp2 per row, the shared chain."""
    ext = np.longdouble
    d = 1.0 - alpha
    c0 = 1.0 - 1 * (1.0 - alpha)  # the kernel's first exponent; c0 - 1 is -(1-alpha) exactly
    per_row = chain = 0.0
    for a in ae:
        lg = math.log2(a)
        t = math.exp2((c0 - 1.0) * lg)
        p = a
        for k in range(1, n + 1):
            p = p * t
            direct = math.exp2((1.0 - k * (1.0 - alpha)) * lg)
            exact = np.power(ext(a), ext(1) - ext(k) * ext(d))
            u = ext(math.ulp(float(exact)))
            per_row = max(per_row, abs(float((ext(direct) - exact) / u)))
            chain = max(chain, abs(float((ext(p) - exact) / u)))
    return per_row, chain


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    if np.finfo(np.longdouble).nmant < 60:
        raise SystemExit("numpy.longdouble is not an extended type on this platform: no reference")
    ae = 10.0 ** np.random.default_rng(args.seed).uniform(-6.0, 3.0, args.samples)
    print(f"|e| log-uniform in [1e-6, 1e3], {args.samples} values; largest error in ulp over rows 1..n")
    print(f"{'alpha':>8} {'n':>3} {'exp2 per row':>14} {'shared chain':>14}")
    for alpha in (0.1, 0.5, 0.6, 0.8333333333333334, 0.95, 0.99):
        for n in (2, 4, 8):
            a, b = worst_ulp(alpha, n, ae)
            print(f"{alpha:8.4g} {n:3d} {a:14.1f} {b:14.1f}")


if __name__ == "__main__":
    main()
