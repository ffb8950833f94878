"""Held-out RMSE of SIHD-n (n = 2..8) against causal Savitzky-Golay on the benchmark's fast RC signals.

    python benchmarks/studies/bench_rc_orders.py [--methods sihd2,sihd3,...]

The three signals ``rc_h2e-4_noise5e-3``, ``rc_h2e-4_noise0.05`` and
``rc_h2e-4_noise0.2`` of ``sihd bench`` (full grid), each method tuned by the
benchmark's tuner with the full grid's budget (the same for every method) on
the training record and scored on the held-out ones: this is the part of the
full leaderboard that compares the orders, run on its own (about 2.5 minutes
on 2 cores). Rows are sorted by held-out RMSE per signal.
"""

from __future__ import annotations

import argparse
import time

from sihd.experiments.bench import Config, run
from sihd.experiments.bench.config import SignalSpec

DEFAULT = ("savitzky_golay_causal,sihd2,sihd3,sihd4,sihd5,sihd6,sihd7,sihd8,levant,levant_filtering,"
           "linear_observer")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--methods", default=DEFAULT, help="comma-separated method names")
    args = ap.parse_args(argv)
    cfg = Config.full()
    cfg.signals = [SignalSpec("rc", dict(h=2e-4, noise_std=s, duration=1.0)) for s in (0.005, 0.05, 0.2)]
    cfg.methods = tuple(args.methods.split(","))
    cfg.offline = False
    t0 = time.perf_counter()
    res = run(cfg.validate())
    print(f"{'signal':22s} {'method':24s} {'held-out RMSE':>14s} {'train RMSE':>11s} {'delay':>6s}")
    for r in sorted(res["rows"], key=lambda r: (r["signal"], r["rmse"])):
        print(f"{r['signal']:22s} {r['method']:24s} {r['rmse']:14.5g} {r['train_rmse']:11.5g} {r['delay']:6d}")
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
