"""The PyNumDiff adapter's zero-phase default against PyNumDiff's smoothers, on PyNumDiff's problems.

    python benchmarks/studies/offline_suite.py --seeds 0-2 --cache DIR [--dt 0.01] [--sigmas 0.01,0.1,0.5]
    python benchmarks/studies/offline_suite.py --seeds 0-2 --cache DIR --peers-only --smoothers rtsdiff

For each problem of ``sihd bench --suite pynumdiff`` (duration 4 s), each noise
level and each seed, the record of ``pynumdiff.utils.simulate`` is
differentiated by ``sihd.compat.pynumdiff.sihd2(x, dt)`` (the adapter's
default, no parameter) and by the previous default, and by PyNumDiff's
smoothers optimized without the truth (``pynumdiff.optimize.optimize`` with
the bandlimit read from the noisy record, as the suite runs them:
``sihd.experiments.suite.experiment.run_method``). The previous default's
RMSEs are read from ``DIR/old_<dt>.json`` when it holds the record (written
by the previous release's code), else computed as the same smoother with
one pass and fixed ends (``sihd.offline.zero_phase_alpha_beta(...,
criterion="derivative")``). The RMSE of dx/dt covers every sample (padding
0). Printed per configuration (problem, noise): the geometric mean over the
seeds of old / best smoother and new / best smoother (the best smoother:
the one of least RMSE on each record), and of the new default's RMSE with
padding 0 over padding 'auto'; then the geometric mean and the worst ratio
over the configurations.

The smoothers' results never change for a record: they are cached in
``DIR/peers_<smoother>.json`` (one file per smoother, so that several runs
can fill the cache at once); ``--peers-only`` only fills it. tvrdiff needs
about a minute per record at dt 0.01 and rtsdiff about 25 s: ``--smoothers``
chooses which are compared (default savgoldiff, butterdiff, splinediff,
rtsdiff). Needs ``pynumdiff``.
"""

import argparse
import glob
import json
import math
import os

import numpy as np

from sihd.compat import pynumdiff as spd
from sihd.experiments.suite import config, experiment, peers

DEFAULT_SMOOTHERS = ("savgoldiff", "butterdiff", "splinediff", "rtsdiff")


def seeds_arg(text):
    out = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out.extend(range(int(a), int(b or a) + 1))
    return out


def key(problem, dt, sigma, seed):
    return f"{problem}|{dt:g}|{sigma:g}|{seed}"


class Cache:
    """One JSON file per smoother under ``root``, read once, written after each new record."""

    def __init__(self, root):
        self.root = root
        os.makedirs(root, exist_ok=True)
        self.data = {}

    def _path(self, name):
        return os.path.join(self.root, f"peers_{name}.json")

    def table(self, name):
        if name not in self.data:
            tab = {}
            # files of other runs in subdirectories are read too (several runs may fill a cache at once)
            for p in sorted(glob.glob(os.path.join(self.root, "*", f"peers_{name}.json"))) + [self._path(name)]:
                if os.path.exists(p):
                    tab.update(json.load(open(p)))
            self.data[name] = tab
        return self.data[name]

    def old(self, dt):
        p = os.path.join(self.root, f"old_{dt:g}.json")
        return json.load(open(p)) if os.path.exists(p) else {}

    def get(self, name, k, compute):
        tab = self.table(name)
        if k not in tab:
            # another run may have filled it meanwhile
            p = self._path(name)
            if os.path.exists(p):
                tab.update(json.load(open(p)))
        if k not in tab:
            tab[k] = compute()
            tmp = self._path(name) + ".tmp"
            with open(tmp, "w") as f:
                json.dump(tab, f, indent=1, sort_keys=True)
            os.replace(tmp, self._path(name))
        return tab[k]


def peer(cache, name, problem, dt, sigma, seed):
    def compute():
        x, _, dxt = peers.simulate(problem, dt, sigma, seed)
        cfg = config.Config()
        est, tune, _run, params = experiment.run_method(f"{name}_tvgamma", x, dt, None, cfg,
                                                        bandlimit=peers.cutoff_frequency(x, dt))
        return {**experiment.score(dxt, est), "params": params, "tune_cpu_s": tune[1]}

    return cache.get(name, key(problem, dt, sigma, seed), compute)


def gmean(values):
    values = list(values)
    return math.exp(sum(math.log(v) for v in values) / len(values))


def worst(values):
    values = [v for v in values if not math.isnan(v)]
    return max(values) if values else math.nan


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-2", help="e.g. 0-2 or 3,4")
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--sigmas", default="0.01,0.1,0.5")
    ap.add_argument("--problems", default=",".join(config.PROBLEMS))
    ap.add_argument("--smoothers", default=",".join(DEFAULT_SMOOTHERS))
    ap.add_argument("--cache", required=True, help="directory of the smoothers' cached results")
    ap.add_argument("--peers-only", action="store_true", help="only fill the cache")
    ap.add_argument("--cached-only", action="store_true",
                    help="compare with the smoothers' cached results only (a record's best among those cached)")
    args = ap.parse_args(argv)
    seeds = seeds_arg(args.seeds)
    sigmas = [float(v) for v in args.sigmas.split(",")]
    problems = args.problems.split(",")
    smoothers = args.smoothers.split(",")
    cache = Cache(args.cache)
    dt = args.dt
    if args.peers_only:
        for seed in seeds:
            for sigma in sigmas:
                for p in problems:
                    for s in smoothers:
                        r = peer(cache, s, p, dt, sigma, seed)
                        print(f"{p} {sigma:g} {seed} {s}: {r['rmse']:.4g}", flush=True)
        return
    rows = []
    missing = 0
    cached_old = cache.old(dt)
    print(f"dt {dt:g}, seeds {seeds}, smoothers {', '.join(smoothers)}; RMSE of dx/dt, padding 0")
    print(f"{'problem':18s} {'sigma':>5s} {'best':>8s} {'old':>8s} {'new':>8s} {'old/best':>8s} "
          f"{'new/best':>8s} {'new 0/auto':>10s}  best smoother per seed")
    for p in problems:
        for sigma in sigmas:
            r_old, r_new, r_pad, bests, olds, news, names = [], [], [], [], [], [], []
            for seed in seeds:
                x, _, dxt = peers.simulate(p, dt, sigma, seed)
                k = key(p, dt, sigma, seed)
                if args.cached_only:
                    scores = {s: cache.table(s)[k]["rmse"] for s in smoothers if k in cache.table(s)}
                    missing += len(smoothers) - len(scores)
                    if not scores:  # the old and new RMSEs are still printed, the ratios are NaN
                        scores = {"-": math.nan}
                else:
                    scores = {s: peer(cache, s, p, dt, sigma, seed)["rmse"] for s in smoothers}
                name = min(scores, key=scores.get)
                best = scores[name]
                old = cached_old[k]["rmse"] if k in cached_old else experiment.score(dxt, old_default(x, dt))["rmse"]
                new = experiment.score(dxt, spd.sihd2(x, dt)[1])
                r_old.append(old / best)
                r_new.append(new["rmse"] / best)
                r_pad.append(new["rmse"] / new["rmse_auto"])
                bests.append(best)
                olds.append(old)
                news.append(new["rmse"])
                names.append(name)
            row = dict(problem=p, sigma=sigma, best=gmean(bests), old=gmean(r_old), new=gmean(r_new),
                       pad=gmean(r_pad))
            rows.append(row)
            print(f"{p:18s} {sigma:5g} {row['best']:8.4g} {gmean(olds):8.4g} {gmean(news):8.4g} {row['old']:8.3f} "
                  f"{row['new']:8.3f} {row['pad']:10.3f}  {' '.join(names)}", flush=True)
    print(f"geometric mean over {len(rows)} configurations: old {gmean(r['old'] for r in rows):.3f}, "
          f"new {gmean(r['new'] for r in rows):.3f}; worst: old {worst(r['old'] for r in rows):.3f}, "
          f"new {worst(r['new'] for r in rows):.3f}; padding 0 / 'auto' of new: geometric mean "
          f"{gmean(r['pad'] for r in rows):.3f}, worst {worst(r['pad'] for r in rows):.3f}")
    if missing:
        print(f"({missing} smoother results not cached were left out of the records' best)")


def old_default(x, dt):
    from sihd import offline

    return offline.zero_phase_alpha_beta(x, dt, criterion="derivative")[1]


if __name__ == "__main__":
    main()
