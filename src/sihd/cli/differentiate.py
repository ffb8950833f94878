"""Differentiate columns of a CSV, .npz or .mat file.

    sihd differentiate IN --column NAME [--column NAME2 ...] (--h H | --time-column T)
        --method M [--param k=v ...] [--params FILE] -o OUT [--force] [--quiet]

Writes CSV (or ``.npz`` / ``.parquet`` when OUT ends so) with the columns ``t`` and, for each
input column NAME, ``NAME`` (the input), ``NAME_value`` (the estimate x1 of
the signal) and ``NAME_derivative`` (x2, unit of NAME per second); with ``--derivatives K``
also ``NAME_derivative2`` ... ``NAME_derivativeK`` (unit of NAME per s**q). ``-`` reads
CSV from standard input or writes it to standard output. Several columns are
differentiated as independent channels of one differentiator.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ..errors import InputError
from ..io import write_table
from ..methods import make
from ._common import add_common, check_output, format_params, load_signal, resolve_method, sampling_for, want_bar

#: samples per block given to the differentiator (the progress bar moves once per block)
_BLOCK = 500_000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common(parser)
    parser.add_argument("--output", "-o", required=True, metavar="OUT",
                        help="output CSV, .npz or .parquet ('-' = CSV on stdout)")
    parser.add_argument("--nan-policy", choices=("raise", "predict"), default="raise",
                        help="NaN samples (empty cells, NA, NaN...): error (default) or treated as missing")
    parser.add_argument("--derivatives", type=int, default=1, metavar="K",
                        help="write the derivatives of orders 1..K (NAME_derivative, NAME_derivative2, ...; "
                             "default 1); the method must estimate them (e.g. sihd4 for K <= 3)")


def _names(column: str, k: int) -> list[str]:
    """Output columns of one input column: the input, the estimate of the signal, derivatives 1..k."""
    return [column, f"{column}_value"] + [f"{column}_derivative" + (str(q) if q > 1 else "") for q in range(1, k + 1)]


def run(args) -> int:
    method, params = resolve_method(args)
    columns = list(args.column)
    K = args.derivatives
    if isinstance(K, bool) or K < 1:
        raise InputError(f"--derivatives {K}: give an integer >= 1")
    outnames = ["t"] + [x for c in columns for x in _names(c, K)]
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
    if d.n_estimates <= K:
        raise InputError(f"--derivatives {K}: {method} estimates the derivatives up to order {d.n_estimates - 1}; "
                         f"use a method of order n > {K} (e.g. --method sihd{max(3, K + 1)})")
    y = np.column_stack([table[c] for c in columns])
    n = y.shape[0]
    tt = t if t is not None else np.arange(n) * d.h
    t = sampling_for(method, t, d.h, "<stdin>" if args.input == "-" else args.input, quiet=args.quiet)
    x = np.empty((n, y.shape[1], K + 1))
    bar = None
    if want_bar(args, y.size):
        from tqdm.auto import tqdm  # only when a bar is shown

        bar = tqdm(total=n, desc=f"{method}", unit="sample", file=sys.stderr, leave=False)
    try:
        for k0 in range(0, n, _BLOCK):
            k1 = min(n, k0 + _BLOCK)
            est = d.process(y[k0:k1], None if t is None else t[k0:k1])
            x[k0:k1] = est.x[..., : K + 1]
            if bar is not None:
                bar.update(k1 - k0)
    finally:
        if bar is not None:
            bar.close()
    out = {"t": tt}
    for j, c in enumerate(columns):
        names = _names(c, K)
        out[names[0]] = y[:, j]
        for q, name in enumerate(names[1:]):
            out[name] = x[:, j, q]
    write_table(args.output, out, force=args.force, progress=want_bar(args, n * len(out)))
    if not args.quiet:
        where = "stdout" if args.output == "-" else args.output
        print(f"sihd differentiate: {method} ({format_params(d.params)}); "
              f"{n} samples x {len(columns)} column(s) -> {where}", file=sys.stderr)
    return 0
