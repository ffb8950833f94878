"""Does a semi-implicit discretization improve Levant's arbitrary-order differentiator?

    python benchmarks/studies/semi_implicit_levant.py [--n 3] [--L 1]

SIHD-n with alpha = 1 - 1/n, mu = L^(1/n) and gains l_q = lambda_(n-q) (Levant's
gains, ``sihd.schemes.design.levant_gains``) has, outside its domains, exactly the
corrections of Levant's differentiator, h lambda_(n-q) L^(q/n) [e]^((n-q)/n); it differs
in two ways: the prediction is applied to the corrected estimate (semi-implicit), and
inside its domains each row is the linear correction of the placed in-domain map (here
deadbeat, poles at 0) instead of the power. This script measures, on y = sin t
(so L = 1 bounds |y'''| for n = 3), the largest errors of y' and y'' over t in [10, 20] s:

- noise-free, at h = 1e-2, 3e-3, 1e-3 and 1e-4 s: both have the slopes 2 (y') and 1 (y'')
  of Levant's theory; the ratio of the errors is printed;
- with uniform noise of amplitude eps = 1e-6, 1e-4, 1e-2 at h = 1e-4 s.
"""

from __future__ import annotations

import argparse

import numpy as np

import sihd
from sihd.schemes.design import levant_gains


def max_errors(x, t, lo, ahead):
    """Largest |error| of y' and y'' of sin t from sample ``lo`` on; ``ahead``: estimates predict t + h."""
    tt = t + (t[1] - t[0]) * ahead
    return (float(np.max(np.abs(x[lo:, 1] - np.cos(tt[lo:])))),
            float(np.max(np.abs(x[lo:, 2] + np.sin(tt[lo:])))))


def pair(n, L, h):
    g = levant_gains(n - 1)
    explicit = sihd.Levant(h=h, n=n, L=L)
    semi = sihd.SIHDN(h=h, n=n, alpha=1.0 - 1.0 / n, mu=L ** (1.0 / n),
                      lambdas=tuple(g[n - q] for q in range(1, n + 1)), poles=0.0)
    return explicit, semi


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=3, help="number of states (n >= 3: y' and y'' are printed)")
    ap.add_argument("--L", type=float, default=1.0)
    args = ap.parse_args(argv)
    n, L = args.n, args.L
    print(f"n = {n}, L = {L}: max |error| over t in [10, 20] s of y = sin t")
    print(f"{'case':22s} {'Levant y1':>10s} {'y2':>10s} {'semi-impl. y1':>14s} {'y2':>10s} {'ratio y1':>9s} {'y2':>6s}")

    def row(label, y, t, h):
        lo = int(round(10.0 / h))
        ex, si = pair(n, L, h)
        a = max_errors(ex.process(y).x, t, lo, 0)
        s = max_errors(si.process(y).x, t, lo, 0)
        print(f"{label:22s} {a[0]:10.3g} {a[1]:10.3g} {s[0]:14.3g} {s[1]:10.3g} {a[0] / s[0]:9.1f} {a[1] / s[1]:6.1f}")

    for h in (1e-2, 3e-3, 1e-3, 1e-4):
        t = np.arange(int(round(20.0 / h))) * h
        row(f"noise-free h={h:g}", np.sin(t), t, h)
    h = 1e-4
    t = np.arange(int(round(20.0 / h))) * h
    rng = np.random.default_rng(0)
    for eps in (1e-6, 1e-4, 1e-2):
        row(f"eps={eps:g} h={h:g}", np.sin(t) + eps * rng.uniform(-1.0, 1.0, t.size), t, h)


if __name__ == "__main__":
    main()
