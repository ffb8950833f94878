"""Run the interrupt tests many times on a loaded machine and count the failures.

    python tests/stress/stress_interrupts.py [--runs 30] [--busy 2] [FILE ...]

The SIGINT tests of tests/test_interrupt.py (default FILE) send the signal at
times that depend on the machine's load; a rare window (an interrupt between
two statements that must go together) shows only now and then. This script
starts ``--busy`` processes that spin on the CPU (two on a 2-core machine: as
loaded as a CI runner), runs pytest on the files ``--runs`` times, and prints
how many runs failed and which tests failed in how many runs. Exit status 1 if
any run failed. docs/robustness.md quotes its figures.
"""

from __future__ import annotations

import argparse
import collections
import subprocess
import sys
import time
from pathlib import Path

SPIN = "while True: pass"

#: the interrupt tests, located from this file so that the script runs from any directory
DEFAULT_FILE = str(Path(__file__).resolve().parent.parent / "test_interrupt.py")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", default=[DEFAULT_FILE],
                    help="test files (default: tests/test_interrupt.py, found from this script's folder)")
    ap.add_argument("--runs", type=int, default=30, help="pytest runs (default: %(default)s)")
    ap.add_argument("--busy", type=int, default=2, help="CPU-spinning processes during the runs (default: %(default)s)")
    args = ap.parse_args(argv)
    if args.runs < 1 or args.busy < 0:
        ap.error(f"--runs must be >= 1 and --busy >= 0, got --runs {args.runs} --busy {args.busy}")
    spinners = [subprocess.Popen([sys.executable, "-c", SPIN]) for _ in range(args.busy)]
    failed_runs = 0
    failures = collections.Counter()
    t0 = time.monotonic()
    try:
        for k in range(args.runs):
            r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args.files],
                               capture_output=True, text=True)
            names = [line.split()[1] for line in r.stdout.splitlines() if line.startswith("FAILED ")]
            if r.returncode != 0:
                failed_runs += 1
                failures.update(names or [f"(pytest exit status {r.returncode})"])
            last = r.stdout.strip().splitlines()[-1] if r.stdout.strip() else ""
            print(f"run {k + 1}/{args.runs}: {last}", flush=True)
    finally:
        for p in spinners:
            p.kill()
            p.wait()
    print(f"{failed_runs} of {args.runs} runs failed ({args.busy} busy processes, {time.monotonic() - t0:.0f} s)")
    for name, count in failures.most_common():
        print(f"  {count:3d}  {name}")
    return 1 if failed_runs else 0


if __name__ == "__main__":
    sys.exit(main())
