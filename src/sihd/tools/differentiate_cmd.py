"""Differentiate columns of a CSV, .npz or .mat file.

    sihd differentiate IN --column NAME [--column NAME2 ...] (--h H | --time-column T)
        --method M [--param k=v ...] [--params FILE] -o OUT [--force] [--quiet]

Writes CSV (or ``.npz`` when OUT ends so) with the columns ``t`` and, for each
input column NAME, ``NAME`` (the input), ``NAME_value`` (the estimate x1 of
the signal) and ``NAME_derivative`` (x2, unit of NAME per second). ``-`` reads
CSV from standard input or writes it to standard output. Several columns are
differentiated as independent channels of one differentiator.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from ..errors import InputError

#: samples x channels above which a progress bar is shown (on a terminal)
_BAR_MIN_WORK = 2_000_000
_BLOCK = 500_000


# ------------------------------------------------------------------ shared helpers
def add_common(parser: argparse.ArgumentParser, *, multi_column: bool = True) -> None:
    """Input, column, sampling and method options shared by differentiate and tune."""
    parser.add_argument("input", metavar="IN", help="CSV (header row), .npz or .mat file; '-' = CSV on stdin")
    parser.add_argument("--column", "-c", action="append", required=True, metavar="NAME",
                        help="column to differentiate" + (" (repeat for several channels)" if multi_column else ""))
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--h", type=float, metavar="H", help="sampling period in seconds")
    g.add_argument("--time-column", metavar="T", help="column of timestamps in seconds")
    parser.add_argument("--method", "-m", metavar="M", help="method name (default: the params file's, else sihd2)")
    parser.add_argument("--param", "-p", action="append", default=[], metavar="K=V",
                        help="a parameter of the method, e.g. --param alpha=0.8 (repeatable)")
    parser.add_argument("--params", metavar="FILE", help="TOML parameter file written by 'sihd tune'")
    parser.add_argument("--force", "-f", action="store_true", help="replace existing output files")
    parser.add_argument("--quiet", "-q", action="store_true", help="print nothing but errors")


def parse_kv(items, what: str = "--param") -> dict:
    """Parse ``["k=v", ...]`` into ``{k: float(v)}`` (InputError on a malformed item)."""
    out = {}
    for item in items:
        if "=" not in item:
            raise InputError(f"{what} {item!r}: expected NAME=VALUE")
        k, v = item.split("=", 1)
        k = k.strip()
        try:
            val = float(v)
        except ValueError:
            raise InputError(f"{what} {item!r}: {v!r} is not a number") from None
        if not math.isfinite(val):
            raise InputError(f"{what} {item!r}: the value must be finite")
        out[k] = val
    return out


def resolve_method(args) -> tuple[str, dict]:
    """Method name and parameters from ``--params`` FILE, ``--method`` and ``--param``.

    ``--param`` values override the file's; ``--method`` must agree with the
    file's ``method`` when both are given. ``h`` may come from the file.
    """
    from ..params_io import load_params, validate_params

    method, params = None, {}
    if getattr(args, "params", None):
        method, params = load_params(args.params)
    if args.method:
        if method is not None and method != args.method:
            raise InputError(f"{args.params}: the file is for method {method!r}, but --method {args.method} was given")
        method = args.method
    method = method or "sihd2"
    params = {**params, **parse_kv(args.param)}
    validate_params(method, params, source="--params/--param")
    return method, params


def load_signal(args, columns: list[str], extra: list[str] = ()) -> tuple[dict, np.ndarray | None, float]:
    """Read the columns (plus ``extra`` ones and the time column); return (table, t, h)."""
    from ..io import check_vectors, read_table

    names = list(dict.fromkeys(list(columns) + list(extra)))
    if len(names) != len(columns) + len(extra):
        raise InputError("a column is named twice among --column/--reference")
    if args.time_column and args.time_column in names:
        raise InputError(f"--time-column {args.time_column!r} is also given as a data column")
    want = names + ([args.time_column] if args.time_column else [])
    # every format is read with non-finite values allowed and checked here, so
    # that the message names the file, its line (CSV) or row, and the column:
    # NaN is an error unless --nan-policy predict (a missing sample, but not
    # the first one: the state starts from it), inf always is, and so is a
    # non-finite timestamp
    missing_ok = getattr(args, "nan_policy", "raise") == "predict"
    lines: list[int] = []
    table = read_table(args.input, want, allow_nonfinite=True, lines=lines)
    label = "<stdin>" if args.input == "-" else args.input
    check_vectors(label, table, want)
    for name in want:
        a = table[name]
        is_time = name == args.time_column
        bad = np.flatnonzero(np.isinf(a) if missing_ok and not is_time else ~np.isfinite(a))
        if missing_ok and not is_time and a.size and np.isnan(a[0]) and (not bad.size or bad[0] > 0):
            bad = np.array([0])
        if bad.size:
            i = int(bad[0])
            where = f"line {lines[i]}" if i < len(lines) else f"row {i + 1}"
            v = float(a[i])
            if is_time:
                why = "every timestamp must be a finite number of seconds"
            elif np.isinf(v):
                why = "infinite samples are always rejected"
            elif missing_ok:
                why = "the first sample must be finite: the differentiator's state starts from it"
            elif hasattr(args, "nan_policy"):
                why = "use --nan-policy predict to treat NaN samples as missing"
            else:
                why = "NaN samples are rejected"
            raise InputError(f"{label}, {where} (sample {i}), column {name!r}: non-finite value {str(v)!r}; {why}")
    t = None
    h = args.h
    if args.time_column:
        t = table.pop(args.time_column)
        if t.shape[0] >= 2:
            with np.errstate(over="ignore"):  # a step beyond the doubles is reported below
                dt = np.diff(t)
            big = np.flatnonzero(np.isinf(dt))
            if big.size:
                i = int(big[0]) + 1
                raise InputError(f"{label}: column {args.time_column!r}, row {i}: the step t[{i}] - t[{i - 1}] = "
                                 f"{float(t[i])!r} - {float(t[i - 1])!r} overflows float64")
            bad = np.flatnonzero(~(dt > 0))
            if bad.size:
                i = int(bad[0]) + 1
                raise InputError(f"{label}: column {args.time_column!r} is not strictly increasing at row {i} "
                                 f"(t[{i}]={float(t[i])!r} after t[{i - 1}]={float(t[i - 1])!r})")
            h = float(np.median(dt))
            short = float(f"{h:.12g}")  # timestamps k*h stored in decimal: recover h itself
            if abs(short - h) <= 1e-9 * h:
                h = short
    return table, t, h


def check_output(path, force: bool) -> None:
    """Fail early (OutputExistsError) if ``path`` exists and ``force`` is False."""
    import os

    from ..errors import OutputExistsError

    if path != "-" and not force and os.path.lexists(path):
        raise OutputExistsError(f"{path}: already exists (use --force to replace it)")


def _want_bar(args, work: int) -> bool:
    if args.quiet or work < _BAR_MIN_WORK:
        return False
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common(parser)
    parser.add_argument("--output", "-o", required=True, metavar="OUT",
                        help="output CSV or .npz ('-' = CSV on stdout)")
    parser.add_argument("--nan-policy", choices=("raise", "predict"), default="raise",
                        help="NaN samples: error (default) or treated as missing")


def run(args) -> int:
    from ..io import write_table
    from ..methods import make

    method, params = resolve_method(args)
    columns = list(args.column)
    outnames = ["t"] + [f"{c}{s}" for c in columns for s in ("", "_value", "_derivative")]
    clash = sorted({x for x in outnames if outnames.count(x) > 1})
    if clash:
        raise InputError(f"output column name(s) {clash} would appear twice; rename the input column(s)")
    check_output(args.output, args.force)
    table, t, h = load_signal(args, columns)
    if h is None:
        h = params.get("h")
    if h is None:
        raise InputError("the sampling period is unknown: give --h, --time-column, or h in the --params file")
    params.pop("h", None)
    if table[columns[0]].shape[0] < 1:
        raise InputError("the input has no samples")
    d = make(method, h, nan_policy=args.nan_policy, **params)
    y = np.column_stack([table[c] for c in columns])
    n = y.shape[0]
    tt = t if t is not None else np.arange(n) * d.h
    x1 = np.empty_like(y)
    x2 = np.empty_like(y)
    bar = None
    if _want_bar(args, y.size):
        from tqdm.auto import tqdm

        bar = tqdm(total=n, desc=f"{method}", unit="sample", file=sys.stderr, leave=False)
    try:
        for k0 in range(0, n, _BLOCK):
            k1 = min(n, k0 + _BLOCK)
            est = d.process(y[k0:k1], None if t is None else t[k0:k1])
            x1[k0:k1] = est.x1
            x2[k0:k1] = est.x2
            if bar is not None:
                bar.update(k1 - k0)
    finally:
        if bar is not None:
            bar.close()
    out = {"t": tt}
    for j, c in enumerate(columns):
        out[c] = y[:, j]
        out[f"{c}_value"] = x1[:, j]
        out[f"{c}_derivative"] = x2[:, j]
    write_table(args.output, out, force=args.force)
    if not args.quiet:
        where = "stdout" if args.output == "-" else args.output
        print(f"sihd differentiate: {method} ({', '.join(f'{k}={v:g}' for k, v in d.params.items())}); "
              f"{n} samples x {len(columns)} column(s) -> {where}", file=sys.stderr)
    return 0
