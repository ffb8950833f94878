"""Draw and check Section II and Theorems 1-2: Figs. 1-3 and the error bounds versus h and theta.

    sihd theory [--out DIR] [--force] [--quick]

Writes the figures and ``theory.json`` of :mod:`sihd.experiments.theory`
into DIR (default ``sihd-theory``), built beside it and renamed at the end;
``--force`` replaces the output of an earlier ``sihd theory`` run only.
Prints the key numbers.
"""

from __future__ import annotations

import argparse
import sys

DEFAULT_OUT = "sihd-theory"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``sihd theory``."""
    parser.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                        help=f"output directory (default {DEFAULT_OUT}; created if missing)")
    parser.add_argument("--force", action="store_true", help="replace existing outputs")
    parser.add_argument("--quick", action="store_true", help="small configuration (a few seconds)")


def run(args) -> int:
    """Run ``sihd theory``; print where the files are and the key numbers."""
    # the experiment (and the numerics it runs) is imported only when the command runs
    from ..experiments.theory import Config, check_out, report, write_outputs
    from ..experiments.theory import run as run_experiment

    check_out(args.out, args.force)  # fail before the work
    res = run_experiment(Config.quick() if args.quick else Config())
    write_outputs(res, args.out, force=args.force)
    violated = [k for k, row in res["theorem2"].items() if "violated" in row["status"]]
    print(report(res, out=args.out))
    if violated:
        print(f"warning: simulation outside the theorem's sets for {violated}", file=sys.stderr)
    return 0
