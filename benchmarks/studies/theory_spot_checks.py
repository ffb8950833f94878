"""The single-setting figures quoted in docs/theory.md, printed.

    python benchmarks/studies/theory_spot_checks.py

The figures and curves of docs/theory.md come from ``sihd theory``; three
sentences there quote one simulation each instead, and this script runs them:

1. SIHD-2 (theta = 0, lambda1 = lambda2 = 1e6, mu = 1, alpha = 0.75) under a
   constant perturbation p = 0.97 p_M: max|e2| and max|e1| over Theorem 2's
   bounds h p_M and h^2 p_M (dead-beat linear regime: both ratios are 0.97).
2. SIHD-1 with the paper's gains (alpha = 0.64, mu = 400, lambda1 = lambda2 =
   1e6) at h = 1e-3 s, constant p = 1.9, p_M = 2, 6000 samples: the simulated
   max|e2| against Theorem 1 as printed, with the exponents restored ("eq10")
   and the (9)-based estimate ("eq9").

Each line names its setting; nothing is random.
"""

from __future__ import annotations

import sihd
from sihd import theory as T


def theorem2_constant_p(h=1e-3, p_M=10.0, frac=0.97, n=4000):
    d = sihd.SIHD2(h=h, alpha=0.75, mu=1.0, lambda1=1e6, lambda2=1e6)
    r = T.simulate_error_dynamics(d, frac * p_M, p_M, n)
    b = T.theorem2_bounds(h, p_M)
    return r, b


def theorem1_paper_gains(h=1e-3, p=1.9, p_M=2.0, n=6000):
    d = sihd.SIHD1(h=h, alpha=0.64, mu=400.0, lambda1=1e6, lambda2=1e6)
    out = {}
    for reading in T.THEOREM1_READINGS:
        r = T.simulate_error_dynamics(d, p, p_M, n, reading=reading)
        b = T.theorem1_bounds(h, 1e6, 1e6, 400.0, 0.64, p_M, reading=reading)
        out[reading] = (r, b)
    return out


def main() -> None:
    r, b = theorem2_constant_p()
    print("1. SIHD-2, theta = 0, alpha = 0.75, mu = 1, lambda1 = lambda2 = 1e6, h = 1e-3 s, "
          "constant p = 0.97 p_M (p_M = 10):")
    print(f"   max|e2| / (h p_M)   = {r.max_e2 / b.e2:.4f}   (status {r.status})")
    print(f"   max|e1| / (h^2 p_M) = {r.max_e1 / b.e1:.4f}")
    res = theorem1_paper_gains()
    print("2. SIHD-1, the paper's gains (alpha = 0.64, mu = 400, lambda1 = lambda2 = 1e6), h = 1e-3 s, "
          "constant p = 1.9, p_M = 2:")
    sim = res["eq10"][0].max_e2
    print(f"   simulated max|e2| = {sim:.4g}")
    for reading in T.THEOREM1_READINGS:
        r, b = res[reading]
        print(f"   reading {reading!r:9s}: bound e2 = {b.e2:.4g}, simulated / bound = {sim / b.e2:.4f}, "
              f"status {r.status}")


if __name__ == "__main__":
    main()
