"""Why the reference-free criterion uses a degree-3 fit to 10 future samples: two simpler proxies.

    python benchmarks/studies/bench_criterion_variants.py                      # sihd2, RC seeds 0-9, h = 2e-4 and 2e-3
    python benchmarks/studies/bench_criterion_variants.py --seeds 0            # one noise realization
    python benchmarks/studies/bench_criterion_variants.py --h 2e-3 --m 2       # a shorter future increment

For each RC record (``sihd.signals.rc.rc_experiment(h, seed=s)``, the paper's
circuit) the tuner (``sihd.tuning.tune``, differential evolution, 60
generations, popsize 16, optimizer seed 0) is run once against the measured
reference v_r/(RC) and once per reference-free proxy d[j] of the derivative,
minimizing the mean of (x2[j] - d[j])^2 over j >= n//10 as
``sihd.tuning.criteria`` does:

- ``cubic-10`` the criterion of ``sihd.tuning.criteria`` (degree-3 least-squares fit
  to y[j+1..j+10], its derivative extrapolated back to t_j);
- ``increment-m`` the future increment (y[j+1+m] - y[j+1]) / (m h), which
  estimates the derivative m/2 + 1 samples ahead (default m = 9: the same
  10 future samples as cubic-10);
- ``quadratic-3`` a short window: degree-2 fit to y[j+1..j+3]
  (``sihd.tuning.criteria.reference_free_objective(window=3, degree=2)``).

Every result is scored like the table of docs/tools.md (``tests/test_criteria.py``):
SSE of x2 against the measured reference over the second half of the
record. The ratio is that SSE over the SSE of the reference-tuned parameters.
The last column says whether the criterion itself scores the result lower
than the reference-tuned parameters ("yes": a ratio above 1 is the
criterion's fault, not the optimizer's). It prints one row per record and
criterion, then per period and criterion the range of the ratio over the
seeds and how many seeds exceed the 1.5 bar of docs/tools.md. Everything is seeded; the cubic-10 rows of seeds 0-2 equal
the sihd2 RC rows of ``python tests/test_criteria.py``.
"""

from __future__ import annotations

import argparse

import numpy as np

import sihd
from sihd.tuning import criteria
from sihd.signals.rc import rc_experiment
from sihd.tuning import SSEObjective, tune


class IncrementObjective:
    """Tuning objective against the future increment (y[j+1+m] - y[j+1]) / (m h)."""

    def __init__(self, method, y, h, m, start=None):
        y = np.asarray(y, dtype=np.float64)
        n = y.shape[0]
        d = (y[1 + m:] - y[1:n - m]) / (m * h)  # d[j], j = 0 .. n - m - 2
        k = d.shape[0]
        self.y = y
        self.start = n // 10 if start is None else int(start)
        self._inner = SSEObjective(method, y[:k], h, d, self.start)  # causal: x2[j] only needs y[:k]
        self.space = self._inner.space
        self.cls = self._inner.cls
        self.method = method

    @property
    def nfev(self):
        return self._inner.nfev

    def params_of(self, x):
        return self._inner.params_of(x)

    def score_population(self, X):
        return self._inner.score_population(X)


def sse_second_half(method, params, y, h, ref):
    x2 = sihd.make(method, h, **params).process(y).x2
    i0 = len(y) // 2
    return float(np.mean((x2[i0:] - ref[i0:]) ** 2))


def parse_seeds(text):
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += list(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="sihd2")
    ap.add_argument("--seeds", default="0-9", help="RC noise seeds, e.g. 0, 0-2 or 0,4 (default 0-9)")
    ap.add_argument("--h", type=float, action="append", help="sampling period(s), s (default 2e-4 and 2e-3)")
    ap.add_argument("--m", type=int, default=9, help="samples spanned by the future increment (default 9)")
    ap.add_argument("--maxiter", type=int, default=60)
    ap.add_argument("--popsize", type=int, default=16)
    args = ap.parse_args(argv)
    hs = args.h or [2e-4, 2e-3]
    method = args.method
    kw = dict(options=dict(maxiter=args.maxiter, popsize=args.popsize, seed=0))

    print(f"method {method}; tuner: {args.maxiter} generations, popsize {args.popsize}, optimizer seed 0")
    print("| record | criterion | SSE | ratio to reference-tuned | criterion prefers it to the reference-tuned |")
    print("|---|---|---|---|---|")
    seeds = parse_seeds(args.seeds)
    ratios = {}
    for h in hs:
        for s in seeds:
            rec = rc_experiment(h, seed=s)
            y, ref = rec.v_c, rec.reference
            r_ref = tune(method, y, h, reference=ref, **kw)
            s_ref = sse_second_half(method, r_ref.params, y, h, ref)
            objectives = [
                ("cubic-10", criteria.reference_free_objective(method, y, h)),
                (f"increment-{args.m}", IncrementObjective(method, y, h, args.m)),
                ("quadratic-3", criteria.reference_free_objective(method, y, h, window=3, degree=2)),
            ]
            label = f"RC h={h:g} seed {s}"
            print(f"| {label} | reference (SSE vs v_r/(RC)) | {s_ref:.4g} | 1 | |")
            for name, obj in objectives:
                r = tune(method, y, h, objective=obj, **kw)
                sse = sse_second_half(method, r.params, y, h, ref)
                c_tuned, c_ref = obj.score_population([r.params, r_ref.params])
                prefers = "yes" if c_tuned < c_ref else "no"
                print(f"| {label} | {name} | {sse:.4g} | {sse / s_ref:.3f} | {prefers} |", flush=True)
                ratios.setdefault((h, name), []).append(sse / s_ref)
    print()
    print(f"| h (s) | criterion | ratio min | ratio max | seeds with ratio > 1.5 (of {len(seeds)}) |")
    print("|---|---|---|---|---|")
    for (h, name), r in ratios.items():
        r = np.array(r)
        print(f"| {h:g} | {name} | {r.min():.3f} | {r.max():.3f} | {int(np.sum(r > 1.5))} |")


if __name__ == "__main__":
    main()
