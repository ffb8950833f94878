"""Benchmark every differentiator against the ones users would pick instead.

    sihd bench [--quick] [--out DIR] [--force] [--quiet] [--docs FILE] [--servo-dir DIR]

Runs :mod:`sihd.experiments.bench` (the quick or the full grid) and writes
its leaderboard, results and figures as the directory DIR, built beside it
and renamed at the end; ``--force`` replaces the output of an earlier
``sihd bench`` run only. ``--docs FILE`` also writes the docs page, a file
outside DIR, atomically (replaced only with ``--force``).
"""

from __future__ import annotations

import argparse

from ..errors import InputError
from ..signals import servo


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true", help="reduced grid (under 2 minutes)")
    parser.add_argument("--out", default="bench_results", help="output directory (default: bench_results)")
    parser.add_argument("--docs", default=None, metavar="FILE",
                        help="also write the docs page (e.g. docs/benchmarks.md), figures linked from --out")
    parser.add_argument("--force", action="store_true", help="replace existing outputs")
    parser.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    parser.add_argument("--servo-dir", default=None, metavar="DIR",
                        help="folder of the servo recordings (default: $SIHD_SERVO_DIR); "
                             "the servo signals are skipped when neither names a folder holding them")


def _command(args) -> str:
    """The command line recorded in the results and the docs page."""
    return ("sihd bench" + (" --quick" if args.quick else "") + f" --out {args.out}"
            + (f" --docs {args.docs}" if args.docs else "")
            + (f" --servo-dir {args.servo_dir}" if args.servo_dir is not None else ""))


def run(args) -> int:
    # the benchmark (its search spaces, the tuner) is imported only when the command runs
    from ..experiments.bench import Config, check_out, report, write_outputs
    from ..experiments.bench import run as run_experiment

    cfg = Config.quick() if args.quick else Config.full()
    if args.servo_dir is not None:
        if not servo.servo_available(args.servo_dir):
            raise InputError(f"--servo-dir {args.servo_dir}: does not hold both {servo.IDENT} and "
                             f"{servo.EXPERIMENT}")
        cfg.servo_dir = str(args.servo_dir)
    check_out(args.out, args.force, docs=args.docs)  # fail before the run, not after it
    res = run_experiment(cfg, progress=None if not args.quiet else False)
    res["command"] = _command(args)
    write_outputs(res, args.out, force=args.force, docs=args.docs)
    if not args.quiet:
        print(report(res, out=args.out))
    return 0
