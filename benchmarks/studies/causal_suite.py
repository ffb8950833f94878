"""sihd's no-parameter causal default against PyNumDiff's forward Kalman filter, record by record.

For every configuration (problem x dt x noise) of PyNumDiff's simulated problems and every seed,
runs ``sihd.tuning.default.default_tuning(None, x, dt)`` (what ``sihd differentiate`` runs
without parameters) and PyNumDiff's Kalman filter (forward estimate, order-2 model) optimized
with the smoothness weight of its bandlimit (``kalman_tvgamma`` of ``sihd bench --suite
pynumdiff``). Prints, per configuration, the geometric mean over seeds of

- ``new/K``: the default's RMSE (padding 0, every sample) over the Kalman filter's;
- ``old/K``: the same for a baseline recorded earlier with ``--save-baseline`` (if any);
- ``pad0/auto``: the default's RMSE with padding 0 over its RMSE with padding 'auto'
  (2.5 % of the samples left out at each end: how much the start-up costs);

and the geometric mean over configurations.

The Kalman results do not depend on sihd: they are cached in ``--cache`` (a JSON file per
record), as is the baseline.

    python benchmarks/studies/causal_suite.py --seeds 0-2
    python benchmarks/studies/causal_suite.py --seeds 0 --dts 0.001
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

from sihd.experiments.suite import experiment, peers
from sihd.experiments.suite.config import PROBLEMS, Config


def _ints(text: str) -> tuple:
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out.extend(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return tuple(out)


def _floats(text: str) -> tuple:
    return tuple(float(v) for v in text.split(","))


def _key(problem, dt, sigma, seed) -> str:
    return f"{problem}_dt{dt:g}_s{sigma:g}_seed{seed}"


def _load(path):
    if os.path.exists(path):
        with open(path) as f:
            return json.load(f)
    return {}


def _save(path, data):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(data, f, indent=1, sort_keys=True)
    os.replace(tmp, path)


def kalman(problem, dt, sigma, seed, cache_dir, cfg):
    """The Kalman filter's scores on one record, from the cache or computed (and cached)."""
    path = os.path.join(cache_dir, "kalman_tvgamma.json")
    data = _load(path)
    k = _key(problem, dt, sigma, seed)
    if k not in data:
        x, _xt, truth = peers.simulate(problem, dt, sigma, seed, cfg.duration)
        fc = peers.cutoff_frequency(x, dt)
        est, _t, _r, params = experiment.run_method("kalman_tvgamma", x, dt, truth, cfg, bandlimit=fc)
        data = _load(path)  # another run may have written meanwhile
        data[k] = {**experiment.score(truth, est), "params": params, "bandlimit": fc}
        _save(path, data)
    return data[k]


def default(problem, dt, sigma, seed, cfg):
    x, _xt, truth = peers.simulate(problem, dt, sigma, seed, cfg.duration)
    est, tuned, _ran, params = experiment.run_method("sihd_default", x, dt, truth, cfg)
    return {**experiment.score(truth, est), "params": params, "tune_seconds": tuned[0]}


def gmean(v):
    v = [x for x in v if x is not None]
    return math.exp(sum(math.log(x) for x in v) / len(v)) if v else float("nan")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problems", default=",".join(PROBLEMS))
    ap.add_argument("--dts", default="0.01", type=_floats)
    ap.add_argument("--sigmas", default="0.01,0.1,0.5", type=_floats)
    ap.add_argument("--seeds", default="0-2", type=_ints, help="e.g. 0-2 or 3,4")
    ap.add_argument("--cache", default=os.path.join(os.path.expanduser("~"), ".cache", "sihd_causal_suite"),
                    help="directory of the cached Kalman results and baseline")
    ap.add_argument("--save-baseline", action="store_true",
                    help="record the default's results of this run as the baseline ('old')")
    ap.add_argument("--kalman-only", action="store_true", help="fill the Kalman cache and stop")
    ap.add_argument("--baseline-only", action="store_true",
                    help="with --save-baseline: run the default only, record it and stop")
    ap.add_argument("--json", default=None, help="write every record's results to this file")
    a = ap.parse_args(argv)
    os.makedirs(a.cache, exist_ok=True)
    cfg = Config()
    problems = tuple(a.problems.split(","))
    base_path = os.path.join(a.cache, "baseline.json")
    baseline = _load(base_path)
    rows, records = [], {}
    t0 = time.perf_counter()
    for dt in a.dts:
        for s in a.sigmas:
            for p in problems:
                new, old, pad = [], [], []
                for seed in a.seeds:
                    if a.baseline_only:
                        baseline = _load(base_path)
                        baseline[_key(p, dt, s, seed)] = default(p, dt, s, seed, cfg)
                        _save(base_path, baseline)
                        continue
                    kr = kalman(p, dt, s, seed, a.cache, cfg)
                    if a.kalman_only:
                        continue
                    k = _key(p, dt, s, seed)
                    d = default(p, dt, s, seed, cfg)
                    records[k] = {"default": d, "kalman": kr}
                    new.append(d["rmse"] / kr["rmse"])
                    pad.append(d["rmse"] / d["rmse_auto"])
                    if k in baseline:
                        old.append(baseline[k]["rmse"] / kr["rmse"])
                    if a.save_baseline:
                        baseline = _load(base_path)
                        baseline[k] = d
                        _save(base_path, baseline)
                if a.kalman_only or a.baseline_only:
                    continue
                meth = ",".join(sorted({records[_key(p, dt, s, sd)]["default"]["params"]["method"]
                                        for sd in a.seeds}))
                rows.append((p, dt, s, gmean(old) if len(old) == len(new) else None, gmean(new), gmean(pad), meth))
                print(f"{p:18s} dt={dt:<6g} sigma={s:<5g} old/K={rows[-1][3] or float('nan'):6.3f} "
                      f"new/K={rows[-1][4]:6.3f} pad0/auto={rows[-1][5]:6.3f} {meth}", flush=True)
    if a.kalman_only or a.baseline_only:
        print(f"cache filled in {time.perf_counter() - t0:.0f} s")
        return 0
    olds = [r[3] for r in rows]
    print(f"geometric mean over {len(rows)} configurations: "
          f"old/K={gmean(olds) if all(o is not None for o in olds) else float('nan'):.3f} "
          f"new/K={gmean([r[4] for r in rows]):.3f}; worst new/K={max(r[4] for r in rows):.3f}; "
          f"worst pad0/auto={max(r[5] for r in rows):.3f}; {time.perf_counter() - t0:.0f} s")
    if a.json:
        _save(a.json, records)
    return 0


if __name__ == "__main__":
    sys.exit(main())
