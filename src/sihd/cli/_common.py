"""Helpers shared by the sub-commands: input, column, sampling and method options; output checks."""

from __future__ import annotations

import argparse
import io
import math
import os
import sys

import numpy as np

from ..errors import InputError, OutputExistsError
from ..io import REGULAR_RTOL, atomic_write_bytes, check_vectors, check_writable_format, read_table, sampling_steps
from ..methods import get_method
from ..params_io import load_params, validate_params

__all__ = ["add_common", "parse_kv", "resolve_method", "load_signal", "sampling_for", "complete_records",
           "check_output", "write_figure", "want_bar", "isatty"]

#: samples x channels above which a progress bar is shown (on a terminal)
_BAR_MIN_WORK = 2_000_000


def add_common(parser: argparse.ArgumentParser, *, multi_column: bool = True) -> None:
    """Input, column, sampling and method options shared by differentiate and tune."""
    parser.add_argument("input", metavar="IN",
                        help="CSV (header row), .npz, .mat or .parquet file; '-' = CSV on stdin")
    parser.add_argument("--column", "-c", action="append", required=True, metavar="NAME",
                        help="column to differentiate" + (" (repeat for several channels)" if multi_column else ""))
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--h", type=float, metavar="H", help="sampling period in seconds")
    g.add_argument("--time-column", metavar="T",
                   help="column of timestamps in seconds, or of ISO 8601 dates and times (read as seconds after "
                        "the first); steps within 1e-3 of their median are regular sampling")
    parser.add_argument("--method", "-m", metavar="M",
                        help="method name (default: the params file's; else the best of sihd2, sihd3 and sihd4 on "
                             "the file: for tune by the SSE against --reference or the reference-free criterion, "
                             "for differentiate without parameters by the criterion; differentiate with --param "
                             "values alone runs sihd2)")
    parser.add_argument("--param", "-p", action="append", default=[], metavar="K=V",
                        help="a parameter of the method, e.g. --param alpha=0.8 (repeatable)")
    parser.add_argument("--params", metavar="FILE", help="TOML parameter file written by 'sihd tune'")
    parser.add_argument("--use-params-h", action="store_true",
                        help="run at the h of --params/--param h=... even where it disagrees with --h or the "
                             "time column (refused otherwise)")
    parser.add_argument("--force", "-f", action="store_true", help="replace existing output files")
    parser.add_argument("--quiet", "-q", action="store_true", help="print nothing but errors")


def _number(text: str):
    """``text`` as an int when it is an integer literal (``2``), else a float (``2.0``, ``1e-3``)."""
    t = text.strip()
    try:
        return int(t)
    except ValueError:
        return float(t)


def parse_kv(items, what: str = "--param") -> dict:
    """Parse ``["k=v", ...]`` into ``{k: value}`` (InputError on a malformed item).

    A value is an integer (``order=2``), a float (``alpha=0.8``, ``2.0``), a
    comma-separated list of numbers (``coefficients=1,1.5,1``) or a word
    (``gate=E1``); whether it suits the parameter is checked with the method.
    """
    out = {}
    for item in items:
        if "=" not in item:
            raise InputError(f"{what} {item!r}: expected NAME=VALUE")
        k, v = item.split("=", 1)
        k = k.strip()
        try:
            val = [_number(u) for u in v.split(",")] if "," in v else _number(v)
        except ValueError:
            if "," in v or not v.strip().isidentifier():
                raise InputError(f"{what} {item!r}: {v!r} is not a number") from None
            val = v.strip()
        for u in (val if isinstance(val, list) else [val]):
            if isinstance(u, float) and not math.isfinite(u):
                raise InputError(f"{what} {item!r}: the value must be finite")
        out[k] = val
    return out


def format_params(params: dict) -> str:
    """``k=v, ...`` for a message: numbers with 6 significant digits, lists in brackets."""
    def one(v):
        if isinstance(v, str):
            return v
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(one(u) for u in v) + "]"
        return f"{v:g}"

    return ", ".join(f"{k}={one(v)}" for k, v in params.items())


def resolve_method(args) -> tuple[str, dict]:
    """Method name and parameters from ``--params`` FILE, ``--method`` and ``--param``.

    ``--param`` values override the file's; ``--method`` must agree with the
    file's ``method`` when both are given. ``h`` may come from the file.
    """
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


def _given_h(args):
    """``(h, where)`` from ``--param h=...`` (first) or the ``--params`` file, or ``(None, None)``."""
    kv = parse_kv(getattr(args, "param", None) or [])
    if "h" in kv:
        return kv["h"], "--param"
    if getattr(args, "params", None):
        _, params = load_params(args.params)
        if "h" in params:
            return params["h"], f"the parameter file {args.params}"
    return None, None


def _agree(a: float, b: float, rtol: float) -> bool:
    return abs(a - b) <= rtol * max(abs(a), abs(b))


def _check_h(args, h, t_col):
    """The period to run at: the input's ``h``, checked against the parameters' ``h``.

    A parameters' ``h`` that disagrees with ``--h`` (beyond 1e-6 relative)
    or with the time column's median step (beyond :data:`sihd.io.REGULAR_RTOL`)
    is refused, since every derivative would be off by their ratio, unless
    ``--use-params-h`` asks for the parameters' ``h``.
    """
    given, where = _given_h(args)
    use = getattr(args, "use_params_h", False)
    if given is None:
        if use:
            raise InputError("--use-params-h: no h to use: neither --param h=... nor the --params file gives one")
        return h
    if isinstance(given, (list, str)) or not given > 0:
        raise InputError(f"{where}: h={given!r}: h must be a positive number of seconds")
    given = float(given)
    if h is None or use:
        return given
    if t_col is not None:
        ok = _agree(h, given, REGULAR_RTOL)
        input_h = f"the time column {t_col!r} has a median step of {h!r} s"
    else:
        ok = _agree(h, given, 1e-6)
        input_h = f"--h is {h!r} s"
    if not ok:
        raise InputError(f"the sampling period disagrees: {where} gives h = {given!r} s but {input_h}; every derivative "
                         f"would be off by their ratio ({given / h:.6g}). Give parameters for this period, or "
                         "--use-params-h to run at the parameters' h")
    return h


#: input files above this size (bytes) have the method's compiled code loaded while they are read
_WARM_MIN_BYTES = 8 << 20


def _warm_up(args):
    """For a large input file, load the method's compiled code (numba's cache) in a thread; or None.

    pyarrow parses a CSV without holding the GIL, so loading the kernels
    meanwhile takes no time of its own. The thread only builds the method
    and runs it on two zero samples; whatever goes wrong there is left for
    the real call to report. The caller joins it once the file is read.
    """
    try:
        if args.input == "-" or os.path.getsize(args.input) < _WARM_MIN_BYTES:
            return None
        method, params = resolve_method(args)
    except (OSError, InputError, ValueError, TypeError):
        return None
    import threading

    def run():
        try:
            h = params.get("h", 1.0)
            d = get_method(method)(h=h, **{k: v for k, v in params.items() if k != "h"})
            d.process(np.zeros(2))
        except Exception:  # noqa: BLE001 - reported by the real call, if it fails there too
            pass

    thread = threading.Thread(target=run, name="sihd-warm-up", daemon=True)
    thread.start()
    return thread


def load_signal(args, columns: list[str], extra: list[str] = ()) -> tuple[dict, np.ndarray | None, float]:
    """Read the columns (plus ``extra`` ones and the time column); return (table, t, h).

    NaN samples (empty cells, ``NA``, ``NaN``... in CSV, see
    :data:`sihd.io.MISSING`) are an error naming the file, line and column
    unless ``--nan-policy predict``, where they are missing samples (a
    column must still hold one sample). ``h`` is ``--h``, else the time
    column's median step, else the parameters' ``h`` (None when there is
    none); a parameters' ``h`` that disagrees with ``--h`` or the time
    column is refused unless ``--use-params-h``.
    """
    names = list(dict.fromkeys(list(columns) + list(extra)))
    if len(names) != len(columns) + len(extra):
        raise InputError("a column is named twice among --column/--reference")
    if args.time_column and args.time_column in names:
        raise InputError(f"--time-column {args.time_column!r} is also given as a data column")
    want = names + ([args.time_column] if args.time_column else [])
    # every format is read with non-finite values allowed and checked here, so
    # that the message names the file, its line (CSV) or row, and the column:
    # NaN is an error unless --nan-policy predict (a missing sample), inf
    # always is, and so is a non-finite timestamp
    missing_ok = getattr(args, "nan_policy", "raise") == "predict"
    progress = not getattr(args, "quiet", False) and isatty(sys.stderr)
    # the file line of each row is only needed for a message: a file read again then (not standard input)
    lines: list[int] | None = [] if args.input == "-" else None
    warm = _warm_up(args)
    try:
        table = read_table(args.input, want, allow_nonfinite=True, lines=lines, progress=progress,
                           times=[args.time_column] if args.time_column else ())
    finally:
        if warm is not None:
            warm.join()
    label = "<stdin>" if args.input == "-" else args.input
    check_vectors(label, table, want)
    for name in want:
        a = table[name]
        is_time = name == args.time_column
        bad = np.flatnonzero(np.isinf(a) if missing_ok and not is_time else ~np.isfinite(a))
        if bad.size:
            i = int(bad[0])
            if lines is None:
                lines = []
                read_table(args.input, want, allow_nonfinite=True, lines=lines,
                           times=[args.time_column] if args.time_column else ())
            where = f"line {lines[i]}" if i < len(lines) else f"row {i + 1}"
            v = float(a[i])
            if is_time:
                why = "every timestamp must be a finite number of seconds"
            elif np.isinf(v):
                why = "infinite samples are always rejected"
            elif hasattr(args, "nan_policy"):
                why = "use --nan-policy predict to treat NaN samples as missing"
            else:
                why = "NaN samples are rejected"
            raise InputError(f"{label}, {where} (sample {i}), column {name!r}: non-finite value {str(v)!r}; {why}")
        if missing_ok and not is_time and a.size and np.isnan(a).all():
            raise InputError(f"{label}, rows 1-{a.size}, column {name!r}: every value is missing (NaN): "
                             "the column has no sample")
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
    h = _check_h(args, h, args.time_column if t is not None and t.shape[0] >= 2 else None)
    return table, t, h


def complete_records(table: dict, t, names, label: str, *, quiet: bool = False):
    """Records without missing samples, for tuning under ``--nan-policy predict``: ``(table, t)``.

    The tuner scores complete records, so missing (NaN) samples are
    removed: the rows before the first one and after the last one in which
    every column of ``names`` has a sample are dropped, and a missing
    sample in between is filled by linear interpolation between its
    neighbours (in sample index). A note on standard error says how many
    rows were dropped and samples filled. The differentiator itself treats
    missing samples as missing (its prediction), as ``sihd differentiate``
    does.
    """
    have = np.ones(np.shape(table[names[0]])[0], dtype=bool)
    for name in names:
        have &= ~np.isnan(table[name])
    if have.all():
        return table, t
    rows = np.flatnonzero(have)
    if rows.size < 2:
        raise InputError(f"{label}: fewer than two rows have a sample in every column {', '.join(names)}")
    k0, k1 = int(rows[0]), int(rows[-1]) + 1
    out = dict(table)
    filled = 0
    for name in names:
        a = np.array(table[name][k0:k1], dtype=np.float64)
        gap = np.isnan(a)
        if gap.any():
            idx = np.arange(a.size)
            a[gap] = np.interp(idx[gap], idx[~gap], a[~gap])
            filled += int(gap.sum())
        out[name] = a
    if not quiet:
        print(f"note: {label}: tuning on rows {k0 + 1}..{k1} (dropped {k0} leading and {have.size - k1} trailing "
              f"row(s) with missing samples); {filled} missing sample(s) inside filled by linear interpolation",
              file=sys.stderr)
    return out, (None if t is None else t[k0:k1])


def sampling_for(method: str | None, t, h: float, label: str, *, quiet: bool = False, tuning: bool = False):
    """The timestamps to run ``method`` with: ``t``, or None to run at the period ``h``.

    A time column whose steps are all within :data:`sihd.io.REGULAR_RTOL`
    (relative) of their median ``h`` is regular. A method that takes
    timestamps (``supports_irregular``) gets them, regular or not; one that
    does not runs at ``h``: silently when the column is regular, with a note
    on standard error otherwise. Tuning (``tuning=True``) always runs at
    ``h``, with the same note for an irregular column.
    """
    if t is None or np.shape(t)[0] < 2:
        return None if tuning or t is None else t
    irregular_ok = not tuning and get_method(method).supports_irregular
    if irregular_ok:
        return t
    med, regular, k = sampling_steps(t)
    if not regular and not quiet:
        step = float(t[k] - t[k - 1])
        what = "tuning runs" if tuning else f"{method} needs regular sampling and runs"
        at = f"the median period h = {h!r} s" if _agree(h, med, REGULAR_RTOL) else f"h = {h!r} s"
        print(f"note: {label}: the time column's steps are not within {REGULAR_RTOL:g} (relative) of their median "
              f"(row {k}: {step!r} s against {med!r} s); {what} at {at}", file=sys.stderr)
    return None


def check_output(path, force: bool) -> None:
    """Fail early (OutputExistsError) if ``path`` exists and ``force`` is False."""
    check_writable_format(path)
    if path != "-" and not force and os.path.lexists(path):
        raise OutputExistsError(f"{path}: already exists (use --force to replace it)")


def write_figure(path, force: bool, draw, *args) -> None:
    """Write the figure ``draw(target, *args, fmt=...)`` draws into ``path``, atomically.

    The format is PDF or SVG when ``path`` ends so (in any case), PNG
    otherwise; the figure is drawn into memory first, so that an
    interrupted run leaves no partial file (:func:`sihd.io.atomic_write_bytes`).
    """
    low = str(path).lower()
    fmt = low.rsplit(".", 1)[1] if low.endswith((".pdf", ".svg")) else "png"
    buf = io.BytesIO()
    draw(buf, *args, fmt=fmt)
    atomic_write_bytes(path, buf.getvalue(), force=force)


def want_bar(args, work: int) -> bool:
    """Whether to show a progress bar: not ``--quiet``, enough work, and standard error on a terminal."""
    return not args.quiet and work >= _BAR_MIN_WORK and isatty(sys.stderr)


def isatty(stream) -> bool:
    """``stream.isatty()``, False for a stream without one or closed."""
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False
