"""End-to-end speed of ``sihd differentiate`` on a large CSV against pyarrow's own CSV input and output.

    python benchmarks/speed/bench_csv_io.py              # 2 000 000 rows, 5 repeats
    python benchmarks/speed/bench_csv_io.py --rows 2e5   # quick

Writes a two-column CSV (``t``, ``y``: a noisy sine sampled at 1 ms) into a
temporary directory, then times, in the same run and on the same file:

- the floor: pyarrow reading the file (``pyarrow.csv.read_csv``) and
  writing ``t``, ``y`` and ``y_derivative`` (``pyarrow.csv.write_csv``);
  the derivative column itself is computed outside the timed part;
- the command, end to end in a new process (interpreter start, imports,
  reading, differentiating, writing)::

      sihd differentiate big.csv --column y --time-column t --method sihd2
          --param alpha=0.76 --param mu=0.74 --param theta1=0.98 --param theta2=0.37
          -o out.csv --force --quiet

  which writes ``t``, ``y``, ``y_value`` and ``y_derivative``; one run
  before the timed ones loads numba's caches and the file into the page
  cache.

Prints both times and their ratio, from the medians of the repeats and from
their minima (the least disturbed runs on a shared machine), and the size of
the command's output against the same table written with 17 significant
digits.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

PARAMS = ["alpha=0.76", "mu=0.74", "theta1=0.98", "theta2=0.37"]


def _floor(src: str, dst: str) -> float:
    import pyarrow as pa
    import pyarrow.csv as pcsv

    t0 = time.perf_counter()
    table = pcsv.read_csv(src)
    t1 = time.perf_counter()
    y = table.column("y").to_numpy()
    deriv = np.empty_like(y)  # not timed: stands for the differentiator's work
    deriv[0] = 0.0
    np.subtract(y[1:], y[:-1], out=deriv[1:])
    deriv[1:] /= 1e-3
    out = pa.table({"t": table.column("t"), "y": table.column("y"), "y_derivative": deriv})
    t2 = time.perf_counter()
    pcsv.write_csv(out, dst)
    t3 = time.perf_counter()
    return (t1 - t0) + (t3 - t2)


def _command(src: str, dst: str) -> float:
    argv = [sys.executable, "-m", "sihd.cli", "differentiate", src, "--column", "y", "--time-column", "t",
            "--method", "sihd2", *[x for p in PARAMS for x in ("--param", p)], "-o", dst, "--force", "--quiet"]
    t0 = time.perf_counter()
    subprocess.run(argv, check=True)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=float, default=2e6, help="rows of the CSV (2e6)")
    ap.add_argument("--repeats", type=int, default=5, help="timed runs of each (5)")
    args = ap.parse_args(argv)
    n = int(args.rows)
    from sihd.io import write_table

    with tempfile.TemporaryDirectory() as tmp:
        src = os.path.join(tmp, "big.csv")
        rng = np.random.default_rng(0)
        t = np.arange(n) * 1e-3
        write_table(src, {"t": t, "y": np.sin(2 * np.pi * t) + 1e-3 * rng.standard_normal(n)})
        size = os.path.getsize(src)
        _command(src, os.path.join(tmp, "out.csv"))  # numba caches, page cache
        floors, runs = [], []
        for _ in range(args.repeats):
            floors.append(_floor(src, os.path.join(tmp, "floor.csv")))
            runs.append(_command(src, os.path.join(tmp, "out.csv")))
        out_size = os.path.getsize(os.path.join(tmp, "out.csv"))
        from sihd.io import read_table

        got = read_table(os.path.join(tmp, "out.csv"))
        with open(os.path.join(tmp, "g17.csv"), "w") as fh:  # the same table with 17 significant digits
            fh.write(",".join(got) + "\n")
            np.savetxt(fh, np.column_stack(list(got.values())), fmt="%.17g", delimiter=",")
        g17_size = os.path.getsize(os.path.join(tmp, "g17.csv"))
    f, c = statistics.median(floors), statistics.median(runs)
    print(f"{n} rows, input {size / 1e6:.1f} MB, output of the command {out_size / 1e6:.1f} MB "
          f"({g17_size / 1e6:.1f} MB with 17 significant digits)")
    print(f"pyarrow read + write of t, y, y_derivative: {f:.3f} s (runs: {', '.join(f'{v:.3f}' for v in floors)})")
    print(f"sihd differentiate end to end:              {c:.3f} s (runs: {', '.join(f'{v:.3f}' for v in runs)})")
    print(f"ratio: {c / f:.2f} (medians), {min(runs) / min(floors):.2f} (minima)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
