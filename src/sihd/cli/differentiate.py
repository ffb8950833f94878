"""Differentiate columns of CSV, .npz, .mat or Parquet files (one file, several, a directory or a glob).

    sihd differentiate IN [IN ...] --column NAME [--column NAME2 ...] (--h H | --time-column T)
        [--method M] [--param k=v ...] [--params FILE] [--raw] -o OUT [--jobs N]
        [--reference COLUMN] [--plot FILE.png] [--force] [--quiet]

Writes CSV (or ``.npz`` / ``.parquet`` when OUT ends so) with the columns ``t`` and, for each
input column NAME, ``NAME`` (the input), ``NAME_value`` (the estimate x1 of
the signal) and ``NAME_derivative`` (x2, unit of NAME per second); with ``--derivatives K``
also ``NAME_derivative2`` ... ``NAME_derivativeK`` (unit of NAME per s**q). ``-`` reads
CSV from standard input or writes it to standard output. Several columns are
differentiated as independent channels of one differentiator.

Parameters: ``--params FILE`` and ``--param K=V`` give them. Without either,
the method of ``--method`` (without it each of sihd2, sihd3 and sihd4, the one
of least criterion kept; ``sihd tune`` without ``--method`` makes the same
choice) is tuned on the file itself with the reference-free criterion of
:mod:`sihd.tuning.criteria` (:func:`sihd.tuning.default_tuning`, as
``sihd.tune(method, y, h)`` without a reference); the command says which
parameters it chose and writes them beside the output as
``<output stem>.params.toml`` (the format ``sihd tune`` writes), so that the
run can be repeated with ``--params``. ``--raw`` skips the tuning and uses
the method's defaults (for sihd2, theta1 = theta2 = 0: the backward
difference in its linear regime).

Several inputs (file names, a directory, or a quoted glob pattern) are
differentiated one by one, each tuned on its own unless parameters are
given, on ``--jobs N`` processes; ``-o`` is then a directory that receives
``<input stem>_derivative.<ext>`` per input (``.npz`` and Parquet inputs keep
their format, others are written as CSV). A file that fails is reported on
standard error with the reason and the others go on; the exit code is then 2.
"""

from __future__ import annotations

import argparse
import glob
import os
import sys

import numpy as np

from ..errors import InputError, OutputExistsError
from ..io import check_new_file, table_format, write_table
from ..methods import make
from ..metrics import finite_rms
from ._common import add_common, format_params, load_signal, resolve_method, sampling_for, want_bar, write_figure

#: samples per block given to the differentiator (the progress bar moves once per block)
_BLOCK = 500_000

#: file name endings taken from a directory given as input
_INPUT_SUFFIXES = (".csv", ".npz", ".mat", ".parquet")

#: stem ending of the files this command writes (skipped when a directory or glob is expanded)
_OUT_TAG = "_derivative"

_EPILOG = ("exit status: 0 when every output was written; 2 for a bad argument or input, and with "
           "several inputs when any of them failed (each failure is reported on standard error "
           "with its reason; the other files are still written); 1 for another failure of a single input; "
           "130 when interrupted (no partial output is left).")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common(parser)
    for action in parser._actions:  # the shared IN positional, here taking one or more inputs
        if action.dest == "input":
            action.nargs = "+"
            action.help = ("CSV (header row), .npz, .mat or .parquet file; several files, a directory or a quoted glob "
                           "pattern; '-' = CSV on stdin")
    parser.add_argument("--output", "-o", required=True, metavar="OUT",
                        help="output CSV, .npz or .parquet ('-' = CSV on stdout; an existing directory receives "
                             "<stem>_derivative.<ext>); with several inputs, a directory (created if its "
                             "parent exists)")
    parser.add_argument("--nan-policy", choices=("raise", "predict"), default="raise",
                        help="NaN samples (empty cells, NA, NaN...): error (default) or treated as missing")
    parser.add_argument("--band", type=float, default=None, metavar="DELTA",
                        help="with --nan-policy predict: a NaN sample is one an event-triggered (send-on-delta) "
                             "sensor did not send, the signal within DELTA (unit of the column) of the last "
                             "value sent; the estimate is corrected when its prediction leaves that band "
                             "(the kernel schemes, e.g. sihd2)")
    parser.add_argument("--derivatives", type=int, default=1, metavar="K",
                        help="write the derivatives of orders 1..K (NAME_derivative, NAME_derivative2, ...; "
                             "default 1); the method must estimate them (e.g. sihd4 for K <= 3)")
    parser.add_argument("--raw", action="store_true",
                        help="no tuning: the method's default parameters (for sihd2 theta1 = theta2 = 0, "
                             "the backward difference); without --raw, --param or --params the method is "
                             "tuned on each file")
    parser.add_argument("--jobs", "-j", type=int, default=1, metavar="N",
                        help="processes for several inputs (default 1), each with one numba thread")
    parser.add_argument("--reference", "-r", action="append", default=[], metavar="COLUMN",
                        help="column holding a reference derivative (one per --column): its RMS error is "
                             "printed and --plot draws it")
    parser.add_argument("--plot", metavar="FILE.png",
                        help="draw the signal, its estimate and the derivative estimate (one input only)")
    parser.epilog = _EPILOG


def _names(column: str, k: int) -> list[str]:
    """Output columns of one input column: the input, the estimate of the signal, derivatives 1..k."""
    return [column, f"{column}_value"] + [f"{column}_derivative" + (str(q) if q > 1 else "") for q in range(1, k + 1)]


def _label(path: str) -> str:
    return "<stdin>" if path == "-" else path


# ------------------------------------------------------------------- inputs and outputs
def _expand_inputs(items: list[str]) -> tuple[list[str], bool]:
    """The input files named by ``items`` (files, directories, glob patterns) and whether they are "many".

    A directory gives its files ending in ``.csv``, ``.npz``, ``.mat`` or
    ``.parquet`` (sorted, hidden ones and this command's own outputs
    ``*_derivative.*`` left out); a name that is not an existing path but
    holds ``*``, ``?`` or ``[`` is a glob pattern (the same outputs left
    out). More than one item, a directory or a pattern is "many": the output
    is then a directory.
    """
    files: list[str] = []
    many = len(items) > 1
    for item in items:
        if item != "-" and os.path.isdir(item):
            many = True
            found = sorted(os.path.join(item, f) for f in os.listdir(item)
                           if not f.startswith(".") and f.lower().endswith(_INPUT_SUFFIXES)
                           and not _is_output_name(f) and os.path.isfile(os.path.join(item, f)))
            if not found:
                raise InputError(f"{item}: the directory holds no input file (names ending in "
                                 f"{', '.join(_INPUT_SUFFIXES)})")
            files.extend(found)
        elif item != "-" and not os.path.lexists(item) and glob.has_magic(item):
            many = True
            found = sorted(p for p in glob.glob(item) if os.path.isfile(p) and not _is_output_name(os.path.basename(p)))
            if not found:
                raise InputError(f"{item}: the pattern matches no input file")
            files.extend(found)
        else:
            files.append(item)
    return list(dict.fromkeys(files)), many


def _is_output_name(name: str) -> bool:
    stem = os.path.splitext(name)[0]
    return stem.endswith(_OUT_TAG) or name.endswith(".params.toml")


def _output_extension(path: str) -> str:
    """Extension of the output written for input ``path``: .npz and Parquet kept, CSV otherwise."""
    low = path.lower()
    if low.endswith(".npz"):
        return ".npz"
    if low.endswith((".parquet", ".pq")) and table_format("x.parquet") == "parquet":
        return ".parquet"
    return ".csv"


def _output_in(directory: str, path: str) -> str:
    stem = os.path.splitext(os.path.basename(path))[0]
    return os.path.join(directory, stem + _OUT_TAG + _output_extension(path))


def params_path(output: str) -> str:
    """Where the parameters chosen by the default tuning are written: ``<output stem>.params.toml``."""
    root, ext = os.path.splitext(output)
    return (root if ext else output) + ".params.toml"


# ------------------------------------------------------------------- one file
def _check_args(args) -> tuple[str, dict, bool]:
    """Checks that do not need the data: (method, params, tuned?)."""
    given = bool(args.params) or bool(args.param)
    if args.raw and given:
        raise InputError("--raw runs the method untuned; it cannot be combined with --param/--params")
    method, params = resolve_method(args)
    columns = list(args.column)
    K = args.derivatives
    if isinstance(K, bool) or K < 1:
        raise InputError(f"--derivatives {K}: give an integer >= 1")
    outnames = ["t"] + [x for c in columns for x in _names(c, K)]
    clash = sorted({x for x in outnames if outnames.count(x) > 1})
    if clash:
        raise InputError(f"output column name(s) {clash} would appear twice; rename the input column(s)")
    if args.reference and len(args.reference) != len(columns):
        raise InputError(f"give one --reference per --column: {len(columns)} column(s), "
                         f"{len(args.reference)} reference(s)")
    if args.jobs < 1:
        raise InputError(f"--jobs {args.jobs}: give an integer >= 1")
    return method, params, not (given or args.raw)


def _differentiate_file(args, path: str, output: str, say, *, progress=None) -> None:
    """Differentiate one input into ``output``; messages go to ``say(text)``."""
    method, params, tuned = _check_args(args)
    columns = list(args.column)
    K = args.derivatives
    label = _label(path)
    pfile = params_path(output) if tuned and output != "-" else None
    for p in (output, pfile, args.plot):
        if p is not None and p != "-":
            check_new_file(p, args.force)
    args = argparse.Namespace(**{**vars(args), "input": path})
    table, t, h = load_signal(args, columns, list(args.reference))
    if h is None:
        h = params.get("h")
    if h is None:
        raise InputError("the sampling period is unknown: give --h, --time-column, or h in the --params file")
    params.pop("h", None)
    if table[columns[0]].shape[0] < 1:
        raise InputError(f"{label}: the input has no samples")
    y = np.column_stack([table[c] for c in columns])
    n = y.shape[0]
    band = {} if args.band is None else {"band": args.band}
    d = make(method, h, nan_policy=args.nan_policy, **band, **params)
    _check_order(d, method, K)
    if tuned:
        from ..tuning.default import default_tuning  # only when tuning: scipy.optimize is slow to import

        try:
            method, params, info = default_tuning(args.method, y, float(h), derivatives=K,
                                                  progress=False if args.quiet else progress)
        except InputError as exc:  # too few complete samples
            raise InputError(f"{label}: {exc}: give --param/--params, or --raw for the untuned method") from None
        d = make(method, h, nan_policy=args.nan_policy, **band, **params)
        _check_order(d, method, K)
    tt = t if t is not None else np.arange(n) * d.h
    t = sampling_for(method, t, d.h, "<stdin>" if args.input == "-" else args.input, quiet=args.quiet)
    x = np.empty((n, y.shape[1], K + 1))
    bar = None
    if progress is not False and want_bar(args, y.size):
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
    write_table(output, out, force=args.force, progress=progress is not False and want_bar(args, n * len(out)))
    if tuned:
        _say_tuned(say, label, method, d, info, pfile, h, t, args)
    where = "stdout" if output == "-" else output
    if not args.quiet:
        say(f"sihd differentiate: {method} ({format_params({**d.params, **d.start})}); "
            f"{n} samples x {len(columns)} column(s) -> {where}")
    if args.reference:
        ref = np.column_stack([table[r] for r in args.reference])
        if not args.quiet:
            i0 = n // 2
            for j, (c, r) in enumerate(zip(columns, args.reference)):
                rmse = finite_rms(x[:, j, 1] - ref[:, j], i0)
                say(f"sihd differentiate: {c}_derivative against {r}: RMS error {rmse:.4g} "
                    f"over samples {i0}..{n - 1}")
    else:
        ref = None
    if args.plot:
        from ..plots.differentiate import estimate_figure  # only for --plot: matplotlib is slow to import

        write_figure(args.plot, args.force, estimate_figure, columns, y, x, tt, method, ref)
        if not args.quiet:
            say(f"sihd differentiate: wrote {args.plot}")


def _check_order(d, method: str, K: int) -> None:
    if d.n_estimates <= K:
        raise InputError(f"--derivatives {K}: {method} estimates the derivatives up to order {d.n_estimates - 1}; "
                         f"use a method of order n > {K} (e.g. --method sihd{max(3, K + 1)})")


def _say_tuned(say, label, method, d, info, pfile, h, t, args) -> None:
    """Write the parameter file of the default tuning and say what was chosen."""
    from ..params_io import dump_params  # only when a file is written

    if "note" in info:
        if not args.quiet:
            say(f"sihd differentiate: {label}: no parameters given; {info['note']}")
        return
    # the start the tuning chose is part of what repeats the run
    chosen = {**{k: v for k, v in d.params.items() if k != "h"}, **d.start}
    irregular = t is not None and t.shape[0] > 2 and float(np.max(np.abs(np.diff(t) - h))) > 1e-6 * h
    if pfile is not None:
        comment = (f"written by sihd differentiate: {method} tuned on {label} column(s) {', '.join(args.column)}, "
                   f"samples {info['first']}..{info['last']}\n"
                   f"{info['criterion']} = {info['score']!r}")
        dump_params(pfile, method, {"h": float(h), **chosen}, force=args.force, comment=comment)
    if args.quiet:
        return
    where = (f"parameters written to {pfile} (repeat the run with --params {pfile})" if pfile is not None
             else "parameters not saved (the output is standard output): repeat them with --param")
    say(f"sihd differentiate: {label}: no parameters given, so {method} was tuned on this file without a "
        f"reference ({info['criterion']}, samples {info['first']}..{info['last']} of {info['of']}"
        + (", at the median sampling period" if irregular else "")
        + f", {info['elapsed']:.2f} s): {format_params(chosen)}; {where}; --raw skips the tuning")


# ------------------------------------------------------------------- several files
def _file_task(args, path: str, output: str) -> tuple[bool, list[str]]:
    """Worker task for one of several inputs: (ok, messages); the error is the last message."""
    lines: list[str] = []
    try:
        _differentiate_file(args, path, output, lines.append, progress=False)
        return True, lines
    except (InputError, OutputExistsError, ValueError, TypeError) as exc:
        return False, lines + [_failure(path, "error", str(exc))]
    except Exception as exc:  # a runtime failure of this file: the others go on
        return False, lines + [_failure(path, "failed", f"{type(exc).__name__}: {exc}")]


def _failure(path: str, kind: str, why: str) -> str:
    """The line reporting a failed input: the file's name (once) and the reason."""
    return f"sihd differentiate: {kind}: {why if why.startswith(path) else f'{path}: {why}'}"


def _output_directory(out: str) -> str:
    """``-o`` for several inputs: an existing directory, or a new one whose parent exists."""
    if out == "-" or not out.strip():
        raise InputError("several inputs are written into a directory: give -o DIR")
    if os.path.isdir(out):
        return out
    if os.path.lexists(out):
        raise InputError(f"-o {out}: several inputs are written into a directory, and {out} is not one")
    if out.lower().endswith(_INPUT_SUFFIXES):
        raise InputError(f"-o {out}: several inputs are written into a directory; {out} names a file")
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise InputError(f"{out}: the parent directory {parent} does not exist")
    os.mkdir(out)
    return out


def _run_many(args, inputs: list[str]) -> int:
    if "-" in inputs:
        raise InputError("'-' (standard input) cannot be one of several inputs")
    if args.plot:
        raise InputError("--plot draws one input; give a single IN")
    _check_args(args)  # the same for every file: fail once, before any work
    for p in inputs:  # a name mistyped on the command line is an argument error, not a failed file
        if not os.path.isfile(p):
            raise InputError(f"{p}: {'not a regular file' if os.path.exists(p) else 'no such file'}")
    outputs = {}
    for p in inputs:
        o = _output_in(args.output, p)
        if o in outputs:
            raise InputError(f"{outputs[o]} and {p} would both be written to {o}; rename one of them")
        outputs[o] = p
    directory = _output_directory(args.output)
    pairs = [(p, _output_in(directory, p)) for p in inputs]
    failed: list[str] = []

    def report(path, ok, lines):
        for ln in lines[:-1] if not ok else lines:
            print(ln, file=sys.stderr)
        if not ok:
            print(lines[-1], file=sys.stderr)
            failed.append(path)

    jobs = min(args.jobs, len(pairs))
    if jobs == 1:
        for p, o in pairs:
            report(p, *_file_task(args, p, o))
    else:
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        from ..batch import process_pool

        with process_pool(jobs) as pool:
            futures = {pool.submit(_file_task, args, p, o): p for p, o in pairs}
            for fut in as_completed(futures):
                p = futures[fut]
                try:
                    ok, lines = fut.result()
                except BrokenProcessPool as exc:
                    ok, lines = False, [_failure(p, "failed", f"the worker process ended abruptly ({exc})")]
                report(p, ok, lines)
    if not args.quiet:
        print(f"sihd differentiate: {len(pairs) - len(failed)} of {len(pairs)} input(s) written to {directory}"
              + (f"; {len(failed)} failed" if failed else ""), file=sys.stderr)
    return 2 if failed else 0


# ------------------------------------------------------------------- entry point
def run(args) -> int:
    inputs, many = _expand_inputs(list(args.input))
    if many:
        return _run_many(args, inputs)
    path = inputs[0]
    _check_args(args)
    output = args.output
    if output != "-" and os.path.isdir(output):
        output = _output_in(output, path if path != "-" else "stdin.csv")
    _differentiate_file(args, path, output, lambda text: print(text, file=sys.stderr), progress=None)
    return 0
