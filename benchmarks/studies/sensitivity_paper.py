"""The 1-ulp sensitivity of the paper's tuned parameters, on the simulated RC record.

    python benchmarks/studies/sensitivity_paper.py                    # the paper's parameters
    python benchmarks/studies/sensitivity_paper.py --noise-std 0.005 --seeds 3
    python benchmarks/studies/sensitivity_paper.py --no-paper --seeds 3 --results runs/s0/results.json

For several noise seeds and perturbed positions, prints the worst relative
and absolute change of x2 after one input sample moves by one ulp
(:func:`sihd.tuning.sensitivity.ulp_sensitivity`), for the paper's parameter sets
(:data:`sihd.published.PAPER_PARAMETERS`), the tuned rows of ``sihd reproduce``
results files, and parameter files. See docs/robustness.md.
"""

import argparse
import json

from sihd.published import PAPER_PARAMETERS
from sihd.params_io import load_params
from sihd.tuning.sensitivity import ulp_sensitivity
from sihd.tuning import KERNEL_CODES
from sihd.signals.rc import rc_experiment


def _paper_table(seeds: int, positions: int, params_file=None, noise_std=None, results=(), paper=True) -> list[dict]:
    cases = list(PAPER_PARAMETERS) if paper else []
    for path in results:
        # rows of the results.json written by `sihd reproduce` (method, h, params)
        with open(path) as fh:
            doc = json.load(fh)
        for row in doc.get("rows", []):
            prm = row.get("params")
            if row.get("method") in KERNEL_CODES and isinstance(prm, dict) and "h" in row:
                cases.append((row["method"], float(row["h"]), dict(prm)))
    if params_file:
        for path in params_file:
            method, prm = load_params(path)
            prm = dict(prm)
            h = prm.pop("h")
            cases.append((method, h, prm))
    rows = []
    for method, h, prm in cases:
        worst = None
        for s in range(seeds):
            kw = {} if noise_std is None else {"noise_std": noise_std}
            y = rc_experiment(h, seed=s, **kw).v_c
            n = y.shape[0]
            ks = [int(n * (i + 1) / (positions + 1)) for i in range(positions)]
            r = ulp_sensitivity(method, prm, y, h, k=ks)
            if worst is None or r.rel_x2 > worst[1].rel_x2:
                worst = (s, r)
        s, r = worst
        rows.append(dict(method=method, h=h, params=prm, seed=s, k=r.k, abs_x1=r.abs_x1, abs_x2=r.abs_x2,
                         rms_x2=r.rms_x2, rel_x2=r.rel_x2, robust=r.robust))
    return rows


def main(argv=None) -> int:
    """The 1-ulp sensitivity of the paper's parameters (and of tuned ones).

    On the simulated RC record of Section VI (:func:`sihd.signals.rc.rc_experiment`,
    1 s, default scope noise), for several noise seeds and perturbed positions,
    prints the worst relative and absolute change of x2 for each parameter set
    (and for the parameter files given with ``--params``).
    """
    ap = argparse.ArgumentParser(prog="python benchmarks/studies/sensitivity_paper.py", description=main.__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5, help="noise realizations (default 5)")
    ap.add_argument("--positions", type=int, default=3, help="perturbed samples per record (default 3)")
    ap.add_argument("--params", action="append", default=[], metavar="FILE.toml",
                    help="also measure the parameters of this file (e.g. written by sihd tune/reproduce)")
    ap.add_argument("--noise-std", type=float, default=None, help="scope noise on v_c, V (default: rc_experiment's)")
    ap.add_argument("--results", action="append", default=[], metavar="results.json",
                    help="also measure the tuned parameters in this `sihd reproduce` results file")
    ap.add_argument("--no-paper", action="store_true", help="skip the paper's parameter sets")
    args = ap.parse_args(argv)
    print(f"{'method':8s} {'h':>7s}  {'parameters':48s} {'max|dx2| (V/s)':>15s} {'/RMS(x2)':>10s} "
          f"{'max|dx1| (V)':>13s}  robust")
    for r in _paper_table(args.seeds, args.positions, args.params, args.noise_std, args.results, not args.no_paper):
        p = ", ".join(f"{k}={v:g}" for k, v in r["params"].items() if k not in ("lambda1", "lambda2"))
        print(f"{r['method']:8s} {r['h']:7.0e}  {p:48s} {r['abs_x2']:15.3e} {r['rel_x2']:10.2e} "
              f"{r['abs_x1']:13.3e}  {'yes' if r['robust'] else 'NO'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
