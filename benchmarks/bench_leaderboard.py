"""Print the benchmark leaderboard (overall rank and per-signal winners).

Usage::

    python benchmarks/bench_leaderboard.py [--quick] [--out DIR]

Runs :func:`sihd.experiments.bench.run_benchmark` (the quick grid with
``--quick``, else the full one), writes its outputs to ``--out`` if given,
and prints the overall rank by median normalized RMSE and the winner of
each signal. Same numbers as ``sihd bench``.
"""

import argparse
import sys

from sihd.experiments import bench as B


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=None)
    ap.add_argument("--force", action="store_true")
    a = ap.parse_args(argv)
    res = B.run_benchmark(B.BenchConfig.quick() if a.quick else B.BenchConfig.full(), progress=None)
    if a.out:
        B.write_outputs(res, a.out, force=a.force)
    print(f"# {res['config']['label']} grid, {res['date']}, {res['elapsed_s']:.0f} s")
    print(f"{'rank':>4}  {'method':32s} {'median nRMSE':>12} {'worst':>8} {'wins':>4}")
    for i, (m, med, worst, wins) in enumerate(B.overall_ranking(res["rows"]), 1):
        print(f"{i:4d}  {m:32s} {med:12.4g} {worst:8.3g} {wins:4d}")
    print()
    for s in res["signals"]:
        best = min((r for r in res["rows"] if r["signal"] == s), key=lambda r: r["rank"])
        print(f"{s:40s} best {best['method']:32s} RMSE {best['rmse']:.4g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
