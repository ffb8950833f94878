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
import sys

import numpy as np

from ..errors import InputError
from ..io import write_table
from ..methods import make
from ._common import add_common, check_output, load_signal, resolve_method, want_bar

#: samples per block given to the differentiator (the progress bar moves once per block)
_BLOCK = 500_000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common(parser)
    parser.add_argument("--output", "-o", required=True, metavar="OUT",
                        help="output CSV or .npz ('-' = CSV on stdout)")
    parser.add_argument("--nan-policy", choices=("raise", "predict"), default="raise",
                        help="NaN samples: error (default) or treated as missing")


def run(args) -> int:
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
    if want_bar(args, y.size):
        from tqdm.auto import tqdm  # only when a bar is shown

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
