"""Reading tables of signals and writing outputs atomically.

Input formats
-------------
- CSV with one header row (comma separated, ``#`` comment lines and blank
  lines ignored, optional UTF-8 byte-order mark); ``"-"`` reads standard input.
  Empty cells and the texts of :data:`MISSING` (``NA``, ``NaN``...) are
  missing values (NaN); pandas' unnamed index column (an empty first header
  cell) is left out. Parsed by pyarrow when it is installed, else (and for
  the files pyarrow leaves, see :func:`read_table`) by a reader in Python
  with the same results and messages.
- NumPy ``.npz`` archives (one array per column).
- MATLAB ``.mat`` files read with :func:`scipy.io.loadmat`; vectors stored as
  (n, 1) or (1, n) matrices are squeezed to shape (n,).
- Parquet (``.parquet``), with pyarrow; nulls are NaN, timestamps seconds
  after the first one.

:func:`sampling_steps` says whether timestamps are regular sampling: every
step within :data:`REGULAR_RTOL` (1e-3, relative) of the median step.

Every problem in an input file raises :class:`sihd.errors.InputError` whose
message names the file and, for CSV, the line and column at fault. Inputs are
only ever opened for reading.

Outputs
-------
CSV numbers are written in the shortest form that reads back to the same
double, so a table read back is bit for bit the one written.
:func:`atomic_open`, :func:`atomic_write_bytes`, :func:`atomic_write_text`
and :func:`write_table` write into a temporary file in the destination
directory, flush and ``fsync`` it, then move it under the final name in one
step. An existing file is never replaced unless ``force=True``
(:class:`sihd.errors.OutputExistsError` otherwise). If anything fails,
including ``KeyboardInterrupt``, the temporary file is removed and nothing
appears under the final name.

A command that writes a directory of outputs does so through
:func:`output_directory`: the directory is built beside its final name and
renamed in one step; a non-empty directory is refused unless ``force``, and
``force`` replaces only the output of an earlier run of the same command.
Every JSON file is written under one rule, :func:`json_ready` (strict JSON:
non-finite numbers become ``null``).
"""

from __future__ import annotations

import collections
import contextlib
import csv
import faulthandler
import io
import itertools
import json
import math
import os
import pickle
import shutil
import signal
import sys
import tempfile
import threading
from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Iterable, Iterator, Mapping, Sequence

import numpy as np

from .errors import InputError, OutputExistsError

__all__ = [
    "read_table",
    "check_vectors",
    "check_writable_format",
    "sampling_steps",
    "REGULAR_RTOL",
    "MISSING",
    "write_table",
    "files_of_a_run",
    "check_new_file",
    "atomic_open",
    "atomic_write_bytes",
    "atomic_write_text",
    "table_format",
    "interrupts_deferred",
    "json_ready",
    "json_text",
    "write_json",
    "check_output_directory",
    "output_directory",
]

_STDIO = "-"


def _label(path) -> str:
    return "<stdin>" if str(path) == _STDIO else str(path)


def table_format(path) -> str:
    """Return ``"npz"``, ``"mat"``, ``"parquet"`` or ``"csv"`` from the name ``path``.

    Anything that is not ``.npz``, ``.mat`` or ``.parquet`` (``"-"`` included) is CSV.
    """
    p = str(path).lower()
    if p.endswith(".npz"):
        return "npz"
    if p.endswith(".mat"):
        return "mat"
    if p.endswith(".parquet"):
        return "parquet"
    return "csv"


#: the cell texts a CSV reader takes for a missing value (NaN), besides those ``float`` reads as NaN
MISSING = ("", "NA", "N/A", "n/a", "NaN", "nan", "-nan", "-NaN", "NULL", "null", "#N/A")

#: rows above which a read or write shows its progress (when asked to)
_BAR_MIN_ROWS = 1_000_000

#: rows per block when a CSV is written (and a progress bar moves)
_WRITE_BLOCK = 262_144


def _pyarrow():
    """``(pyarrow, pyarrow.csv)``, or None when pyarrow is not installed (imported on first use)."""
    try:
        import pyarrow
        import pyarrow.csv
    except ImportError:
        return None
    return pyarrow, pyarrow.csv


def _need_pyarrow(label, what: str):
    got = _pyarrow()
    if got is None:
        raise InputError(f"{label}: {what} .parquet files needs the package pyarrow, which is not installed "
                         "(pip install pyarrow, or pip install 'sihd[io]')")
    return got[0]


def check_writable_format(path) -> None:
    """Raise :class:`~sihd.errors.InputError` if the format of ``path`` needs a package that is missing."""
    if table_format(path) == "parquet":
        _need_pyarrow(_label(path), "writing")


def _bar(progress, total, desc):
    """A tqdm bar on standard error when ``progress`` and ``total`` rows is large, else None."""
    if not progress or total < _BAR_MIN_ROWS:
        return None
    from tqdm.auto import tqdm  # only when a bar is shown

    return tqdm(total=total, desc=desc, unit="row", unit_scale=True, file=sys.stderr, leave=False)


# --------------------------------------------------------------------- reading
def read_table(path, columns: Iterable[str] | None = None, *, allow_nonfinite: bool = False,
               lines: list | None = None, progress: bool = False, times: Iterable[str] = ()) -> dict[str, np.ndarray]:
    """Read named numeric columns from a CSV, ``.npz``, ``.mat`` or ``.parquet`` file.

    Parameters
    ----------
    path : str or os.PathLike
        The file; ``"-"`` reads CSV from standard input.
    columns : iterable of str, optional
        Names to return, in this order. Default: every numeric column.
    allow_nonfinite : bool, default False
        Accept ``nan``/``inf`` values and missing cells (read as NaN).
        Otherwise the first one is an error naming the file, the column and,
        for CSV, the file line, for ``.npz``, ``.mat`` and ``.parquet`` the
        row (1-based) of a 1-D array or the index of an N-D one.
    lines : list, optional
        For CSV, extended with the file line number (1-based, header and
        comment lines counted) of each data row, so that a caller's later
        checks can name the line at fault; left alone for other formats.
    progress : bool, default False
        Show a progress bar on standard error while a large file (more than
        a million rows) is read.
    times : iterable of str, optional
        CSV columns that may hold dates and times (ISO 8601, such as
        ``2024-05-01T08:00:00.001`` or ``2024-05-01 08:00:00.001``, an
        offset or ``Z`` allowed): such a column is returned in seconds after
        its first value. A column of numbers is returned as it is.

    Returns
    -------
    dict of str to numpy.ndarray
        One float64 array per column; CSV and Parquet columns have shape
        (n,), ``.npz`` and ``.mat`` arrays keep their shape after squeezing
        singleton axes. A missing CSV cell (empty, or one of :data:`MISSING`)
        and a Parquet null are NaN; a Parquet timestamp column is in seconds
        after its first value.

    Raises
    ------
    sihd.errors.InputError
        The file is missing, empty, unreadable, has a non-numeric cell, a
        ragged row, a non-finite value (unless ``allow_nonfinite``), or lacks
        a requested column; a ``.parquet`` file without pyarrow installed.
        The message names the file, and for CSV the line number (1 = header)
        and the column.

    Notes
    -----
    CSV is parsed by pyarrow (:mod:`pyarrow.csv`) when it is installed and
    the file has no comment line, blank line or quoted cell; otherwise, and
    whenever pyarrow refuses the file, by a reader in pure Python, which
    gives the located error messages. Both read every number to the nearest
    double. A header whose first cell is empty (the unnamed index column
    pandas writes with ``DataFrame.to_csv``) has that column ignored.
    """
    label = _label(path)
    wanted = None if columns is None else [str(c) for c in columns]
    if wanted is not None and len(set(wanted)) != len(wanted):
        dup = sorted({c for c in wanted if wanted.count(c) > 1})
        raise InputError(f"{label}: column(s) requested twice: {', '.join(dup)}")
    fmt = table_format(path)
    if str(path) != _STDIO and not os.path.isfile(path):
        if os.path.exists(path):
            raise InputError(f"{label}: not a regular file")
        raise InputError(f"{label}: no such file")
    if fmt == "csv":
        return _read_csv(path, label, wanted, allow_nonfinite, lines, progress, frozenset(times))
    if fmt == "npz":
        arrays = _load_npz(path, label)
    elif fmt == "parquet":
        arrays = _load_parquet(path, label, wanted)
    else:
        arrays = _load_mat(path, label)
    return _select(arrays, label, wanted, allow_nonfinite)


def _read_bytes(path, label) -> bytes:
    try:
        if str(path) == _STDIO:
            buf = getattr(sys.stdin, "buffer", None)
            return buf.read() if buf is not None else sys.stdin.read().encode("utf-8", "surrogateescape")
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as exc:
        raise InputError(f"{label}: cannot read: {exc.strerror or exc}") from None


def _read_csv(path, label, wanted, allow_nonfinite, lines=None, progress=False, times=frozenset()):
    data = _read_bytes(path, label)
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    got = _read_csv_arrow(data, label, wanted, allow_nonfinite, lines, progress, times)
    if got is not None:
        return got
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{label}: not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None
    return _read_csv_text(text, label, wanted, allow_nonfinite, lines, times)


def _seconds_after_first(ns: np.ndarray) -> np.ndarray:
    """Integer nanoseconds as float64 seconds after the first (exact differences, then one rounding)."""
    return (ns - ns[0]).astype(np.float64) / 1e9 if ns.size else ns.astype(np.float64)


def _check_header(header, label, header_line) -> list[int]:
    """Check the header row; return the indices of its data columns (pandas' unnamed index column left out)."""
    cols = list(range(len(header)))
    if len(header) > 1 and not header[0] and all(header[1:]):
        cols = cols[1:]  # DataFrame.to_csv's unnamed index column
    for j in cols:
        if not header[j]:
            raise InputError(f"{label}, line {header_line}: header cell {j + 1} is empty")
    seen = set()
    for j in cols:
        name = header[j]
        if name in seen:
            raise InputError(f"{label}, line {header_line}: column {name!r} appears twice in the header")
        seen.add(name)
    return cols


def _selected(header, cols, label, wanted) -> list[int]:
    if wanted is None:
        return cols
    names = [header[j] for j in cols]
    missing = [c for c in wanted if c not in names]
    if missing:
        raise InputError(
            f"{label}: no column named {', '.join(repr(m) for m in missing)}; "
            f"the header has {', '.join(repr(h) for h in names)}"
        )
    return [cols[names.index(c)] for c in wanted]


def _plain_body(data: bytes, start: int, stop: int, ncol: int) -> bool:
    """Whether ``data[start:stop]`` has rows only: no comment, blank line or quote (left to the reader in Python).

    pyarrow is told to keep blank lines: with two columns or more, it then
    refuses a blank line as a short row, which also sends the file to the
    reader in Python; a one-column file is searched for them here.
    """
    if stop <= start or data[start:start + 1] in (b"\n", b"\r"):
        return False
    marks = (b'"', b"#") + ((b"\n\n", b"\n\r\n", b"\n \n", b"\n\t\n") if ncol < 2 else ())
    for mark in marks:
        if data.find(mark, start, stop) >= 0:
            return False
    return True


def _read_csv_arrow(data: bytes, label, wanted, allow_nonfinite, lines, progress, times=frozenset()):
    """The columns read by pyarrow, or None to leave the file to the reader in Python."""
    got = _pyarrow()
    if got is None:
        return None
    pa, pcsv = got
    end = data.find(b"\n")
    first = data if end < 0 else data[:end]
    try:
        head = first.decode("utf-8")
    except UnicodeDecodeError:
        return None
    if not head.strip() or head.lstrip().startswith("#") or end < 0:
        return None
    tail = data[-4096:]
    stop = len(data) - (len(tail) - len(tail.rstrip()))  # trailing blank lines are no rows
    header = [f.strip() for f in next(csv.reader([head.rstrip("\r")]))]
    if not _plain_body(data, end + 1, stop, len(header)):
        return None
    cols = _check_header(header, label, 1)
    sel = _selected(header, cols, label, wanted)
    names = [f"c{j}" for j in range(len(header))]
    parse = pcsv.ParseOptions(ignore_empty_lines=False)
    read_opts = pcsv.ReadOptions(column_names=names, skip_rows=1)
    conv = pcsv.ConvertOptions(include_columns=[names[j] for j in sel],
                               column_types={names[j]: pa.float64() for j in sel if header[j] not in times},
                               null_values=list(MISSING), strings_can_be_null=True,
                               quoted_strings_can_be_null=True)
    bar = None
    if progress and stop - end > 2 * _BAR_MIN_ROWS:  # a row takes two bytes at least: fewer rows, no bar
        bar = _bar(progress, data.count(b"\n", end + 1, stop) + 1, f"reading {os.path.basename(label)}")
    try:
        if bar is None:
            table = pcsv.read_csv(pa.BufferReader(pa.py_buffer(data).slice(0, stop)), read_options=read_opts, parse_options=parse,
                                   convert_options=conv)
        else:
            read_opts.block_size = 1 << 22
            batches = []
            with pcsv.open_csv(pa.BufferReader(pa.py_buffer(data).slice(0, stop)), read_options=read_opts, parse_options=parse,
                                convert_options=conv) as reader:
                for batch in reader:
                    batches.append(batch)
                    bar.update(batch.num_rows)
            table = pa.Table.from_batches(batches, schema=reader.schema)
    except (pa.ArrowException, ValueError):
        return None  # the reader in Python finds the cell at fault and says where
    finally:
        if bar is not None:
            bar.close()
    out = {}
    for j in sel:
        col = table.column(names[j])
        if header[j] in times:  # numbers, or dates and times: anything else is located by the reader in Python
            if pa.types.is_timestamp(col.type) and col.null_count == 0:
                out[header[j]] = _seconds_after_first(_int64_of(pa, col.cast(pa.timestamp("ns", tz=col.type.tz))))
                continue
            if not (pa.types.is_integer(col.type) or pa.types.is_floating(col.type)):
                return None
        a = _float64_of(pa, col)
        if not allow_nonfinite and not np.isfinite(a).all():
            return None  # located by the reader in Python
        out[header[j]] = a
    if lines is not None:
        lines.extend(range(2, table.num_rows + 2))
    return out


def _float64_of(pa, col) -> np.ndarray:
    """A pyarrow column as a new float64 array, nulls as NaN.

    Read from the column's buffers: pyarrow's own ``to_numpy`` imports
    pandas, which takes longer than reading a large file.
    """
    arr = col.combine_chunks() if isinstance(col, pa.ChunkedArray) else col
    if arr.type != pa.float64():
        arr = arr.cast(pa.float64())
    n = len(arr)
    validity, data = arr.buffers()[:2]
    if n == 0:
        return np.empty(0, dtype=np.float64)
    out = np.frombuffer(data, dtype=np.float64, count=n, offset=arr.offset * 8).copy()
    if arr.null_count:
        bits = np.unpackbits(np.frombuffer(validity, dtype=np.uint8), bitorder="little")
        out[~bits[arr.offset: arr.offset + n].astype(bool)] = np.nan
    return out


def _arrow_table(pa, names, arrays):
    """A pyarrow table of float64 columns, built from their buffers (``pa.array`` would import pandas)."""
    cols = []
    for a in arrays:
        a = np.ascontiguousarray(a, dtype=np.float64)
        cols.append(pa.Array.from_buffers(pa.float64(), a.shape[0], [None, pa.py_buffer(a)]))
    return pa.Table.from_arrays(cols, names=list(names))


def _int64_of(pa, col) -> np.ndarray:
    """A pyarrow column without nulls as a new int64 array (see :func:`_float64_of`)."""
    arr = col.combine_chunks() if isinstance(col, pa.ChunkedArray) else col
    arr = arr.cast(pa.int64())
    if len(arr) == 0:
        return np.empty(0, dtype=np.int64)
    return np.frombuffer(arr.buffers()[1], dtype=np.int64, count=len(arr), offset=arr.offset * 8).copy()


def _read_csv_text(text, label, wanted, allow_nonfinite, lines=None, times=frozenset()):
    reader = csv.reader(io.StringIO(text, newline=""))
    header = None
    header_line = 0
    rows: list[tuple[int, list[str]]] = []
    try:
        for fields in reader:
            lineno = reader.line_num
            if not fields or all(not f.strip() for f in fields):
                continue
            if fields[0].lstrip().startswith("#"):
                continue
            if header is None:
                header = [f.strip() for f in fields]
                header_line = lineno
            else:
                rows.append((lineno, fields))
    except csv.Error as exc:
        raise InputError(f"{label}, line {reader.line_num}: malformed CSV: {exc}") from None

    if header is None:
        raise InputError(f"{label}: empty file (no header row)")
    cols = _check_header(header, label, header_line)
    if not rows:
        raise InputError(f"{label}: no data rows after the header")

    ncol = len(header)
    sel = _selected(header, cols, label, wanted)
    missing = set(MISSING)
    out = np.empty((len(rows), len(sel)), dtype=np.float64)
    dated = {}  # column index -> nanoseconds of a column of dates and times
    for j in sel:
        if header[j] in times and len(rows[0][1]) == ncol and _is_datetime(rows[0][1][j].strip()):
            dated[j] = np.empty(len(rows), dtype=np.int64)
    for i, (lineno, fields) in enumerate(rows):
        if len(fields) != ncol:
            raise InputError(
                f"{label}, line {lineno}: ragged row with {len(fields)} cell(s), the header has {ncol}"
            )
        for j, ns in dated.items():
            cell = fields[j].strip()
            v = _datetime_ns(cell)
            if v is None:
                shown = cell if len(cell) <= 40 else cell[:37] + "..."
                raise InputError(f"{label}, line {lineno}, column {j + 1} ({header[j]!r}): "
                                 f"not a date and time like the first row's: {shown!r}")
            ns[i] = v
        for k, j in enumerate(sel):
            if j in dated:
                continue
            cell = fields[j].strip()
            try:
                v = float(cell)
            except ValueError:
                if cell in missing and allow_nonfinite:
                    v = math.nan
                else:
                    shown = cell if len(cell) <= 40 else cell[:37] + "..."
                    what = ("empty cell" if not cell else f"missing value {shown!r}" if cell in missing
                            else "not a number: " + repr(shown))
                    raise InputError(f"{label}, line {lineno}, column {j + 1} ({header[j]!r}): {what}") from None
            if not allow_nonfinite and not math.isfinite(v):
                raise InputError(f"{label}, line {lineno}, column {j + 1} ({header[j]!r}): non-finite value {cell!r}")
            out[i, k] = v
    if lines is not None:
        lines.extend(lineno for lineno, _ in rows)
    return {header[j]: _seconds_after_first(dated[j]) if j in dated else np.ascontiguousarray(out[:, k])
            for k, j in enumerate(sel)}


def _datetime_ns(cell: str):
    """Nanoseconds since 1970 (UTC) of an ISO 8601 date and time, or None when ``cell`` is not one."""
    import datetime

    if not cell or not cell[:1].isdigit() or "-" not in cell[1:]:
        return None
    text = cell[:-1] + "+00:00" if cell.endswith(("Z", "z")) else cell
    frac = 0
    try:  # whole seconds by datetime, the fraction (up to nanoseconds) by hand
        head, dot, rest = text.partition(".")
        if dot:
            digits = len(rest) - len(rest.lstrip("0123456789"))
            if not 1 <= digits <= 9:
                return None
            frac = int(rest[:digits].ljust(9, "0"))
            text = head + rest[digits:]
        stamp = datetime.datetime.fromisoformat(text)
    except ValueError:
        return None
    if stamp.tzinfo is None:
        stamp = stamp.replace(tzinfo=datetime.timezone.utc)
    whole = stamp - datetime.datetime(1970, 1, 1, tzinfo=datetime.timezone.utc)
    return (whole.days * 86400 + whole.seconds) * 1_000_000_000 + frac


def _is_datetime(cell: str) -> bool:
    try:
        float(cell)
        return False
    except ValueError:
        return _datetime_ns(cell) is not None


def _load_parquet(path, label, wanted):
    pa = _need_pyarrow(label, "reading")
    import pyarrow.parquet as pq

    try:
        schema = pq.read_schema(path)
    except (pa.ArrowException, OSError, ValueError) as exc:
        raise InputError(f"{label}: not a readable .parquet file ({exc})") from None
    names = list(schema.names)
    if wanted is not None:
        missing = [c for c in wanted if c not in names]
        if missing:
            raise InputError(f"{label}: no column named {', '.join(repr(m) for m in missing)}; "
                             f"it has {', '.join(repr(k) for k in names) or 'none'}")
    try:
        table = pq.read_table(path, columns=wanted)
    except (pa.ArrowException, OSError, ValueError) as exc:
        raise InputError(f"{label}: not a readable .parquet file ({exc})") from None
    out = {}
    for name in table.column_names:
        col = table.column(name)
        typ = col.type
        if pa.types.is_timestamp(typ) or pa.types.is_duration(typ):
            if col.null_count:
                raise InputError(f"{label}: time column {name!r} has {col.null_count} missing value(s)")
            ns = _int64_of(pa, col)
            per_second = {"s": 1.0, "ms": 1e3, "us": 1e6, "ns": 1e9}[typ.unit]
            out[name] = (ns - ns[0]).astype(np.float64) / per_second if ns.size else ns.astype(np.float64)
        elif pa.types.is_integer(typ) or pa.types.is_floating(typ) or pa.types.is_decimal(typ):
            out[name] = _float64_of(pa, col)
        elif wanted is not None:
            out[name] = np.array([], dtype=object)  # refused by _select with its message
    return out


def _load_npz(path, label):
    try:
        with open(path, "rb") as fh:
            magic = fh.read(4)
    except OSError as exc:
        raise InputError(f"{label}: cannot read: {exc.strerror or exc}") from None
    if magic not in (b"PK\x03\x04", b"PK\x05\x06"):
        raise InputError(f"{label}: not a readable .npz archive (no zip signature at the start of the file)")
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError) as exc:
        raise InputError(f"{label}: not a readable .npz archive ({exc})") from None
    except Exception as exc:  # zipfile.BadZipFile and friends
        raise InputError(f"{label}: not a readable .npz archive ({type(exc).__name__}: {exc})") from None


def _load_mat(path, label):
    """Read a .mat file; on POSIX in a forked child process.

    scipy's MAT v5 reader (compiled code) can crash the whole process with a
    segmentation fault on a corrupted file (scipy 1.17: a single byte changed
    in a variable's header is enough). Reading in a child turns that crash
    into an InputError instead of killing the command.
    """
    if not hasattr(os, "fork"):  # pragma: no cover - non-POSIX
        return _load_mat_here(path, label)
    rfd, wfd = os.pipe()
    pid = os.fork()
    if pid == 0:  # child: read, send the result (or the error message), leave at once
        status = 0
        try:
            os.close(rfd)
            faulthandler.disable()  # a crash of the reader is reported by the parent, not dumped here
            try:
                result = ("ok", _load_mat_here(path, label))
            except InputError as exc:
                result = ("error", str(exc))
            data = pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL)
            with os.fdopen(wfd, "wb") as fh:
                fh.write(data)
        except BaseException:
            status = 1
        finally:
            os._exit(status)
    os.close(wfd)
    done = False
    try:
        with os.fdopen(rfd, "rb") as fh:
            data = fh.read()
        _, status = os.waitpid(pid, 0)
        done = True
    finally:
        if not done:  # interrupted: do not leave the child behind
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
    if os.WIFSIGNALED(status):
        raise InputError(f"{label}: not a readable .mat file (the MAT reader crashed with signal "
                         f"{os.WTERMSIG(status)}: the file is corrupted)")
    if os.WEXITSTATUS(status) != 0 or not data:
        raise InputError(f"{label}: not a readable .mat file (the MAT reader failed)")
    kind, value = pickle.loads(data)  # from our own child process
    if kind == "error":
        raise InputError(value)
    return value


def _load_mat_here(path, label):
    try:  # scipy.io only when a .mat file is read: it is slow to import
        import scipy.io
    except ImportError:  # pragma: no cover - scipy is a dependency
        raise InputError(f"{label}: reading .mat files needs scipy") from None
    try:
        raw = scipy.io.loadmat(path, squeeze_me=False)
    except NotImplementedError:
        raise InputError(f"{label}: MATLAB v7.3 (HDF5) files are not supported; save with -v7") from None
    except Exception as exc:
        raise InputError(f"{label}: not a readable .mat file ({type(exc).__name__}: {exc})") from None
    return {k: v for k, v in raw.items() if not k.startswith("__")}


def _select(arrays: Mapping[str, np.ndarray], label, wanted, allow_nonfinite=True):
    def numeric(a):
        return isinstance(a, np.ndarray) and a.dtype.kind in "biuf" and a.size > 0

    if wanted is None:
        names = [k for k, a in arrays.items() if numeric(a)]
        if not names:
            raise InputError(f"{label}: contains no numeric array")
    else:
        missing = [c for c in wanted if c not in arrays]
        if missing:
            raise InputError(
                f"{label}: no variable named {', '.join(repr(m) for m in missing)}; "
                f"it has {', '.join(repr(k) for k in arrays) or 'none'}"
            )
        for c in wanted:
            if not numeric(arrays[c]):
                a = arrays[c]
                what = f"dtype {a.dtype}" if isinstance(a, np.ndarray) else type(a).__name__
                raise InputError(f"{label}: variable {c!r} is not a non-empty real numeric array ({what})")
        names = wanted
    out = {}
    for k in names:
        a = np.asarray(arrays[k], dtype=np.float64)
        a = np.squeeze(a) if a.ndim > 1 else a
        if a.ndim == 0:
            a = a.reshape(1)
        if not allow_nonfinite:
            bad = np.flatnonzero(~np.isfinite(a))
            if bad.size:
                i = int(bad[0])
                v = float(a.flat[i])
                where = f"row {i + 1} (sample {i})" if a.ndim == 1 else \
                    f"index {tuple(int(j) for j in np.unravel_index(i, a.shape))}"
                raise InputError(f"{label}, {where}, column {k!r}: non-finite value {str(v)!r}")
        out[k] = np.array(a, dtype=np.float64, copy=True)
    return out


# --------------------------------------------------------------------- writing
@contextlib.contextmanager
def interrupts_deferred() -> Iterator[None]:
    """Hold SIGINT back for the duration of the block, then deliver it.

    Python raises ``KeyboardInterrupt`` between any two bytecodes, so a
    resource can be created (a temporary file or directory) and the exception
    arrive before the name is bound to a variable that a ``finally`` clause
    cleans up, or a rename pair can be cut in the middle. Inside this block a
    SIGINT is only recorded; the interrupt handler that was in force is called
    when the block ends (``KeyboardInterrupt`` for Python's default handler).
    Keep the block short: an interrupt waits for it. Outside the main thread
    (where Python does not allow changing signal handlers), or when the handler
    in force was not set from Python, the block runs as is.
    """
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGINT) is None:
        yield  # None: a handler set outside Python, which could not be put back
        return
    got = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: got.append(frame))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if got:
            if callable(previous):
                previous(signal.SIGINT, got[0])
            elif previous == signal.SIG_DFL:  # what the process would have done at once
                os.kill(os.getpid(), signal.SIGINT)


@contextlib.contextmanager
def atomic_open(path, mode: str = "w", *, force: bool = False, encoding: str | None = "utf-8",
                newline: str | None = None) -> Iterator:
    """Open ``path`` for writing through a temporary file renamed at the end.

    Parameters
    ----------
    path : str or os.PathLike
        Final name; ``"-"`` writes to standard output directly.
    mode : {"w", "wb"}
        Text or binary.
    force : bool, default False
        Replace an existing ``path``; otherwise
        :class:`~sihd.errors.OutputExistsError` is raised, both before writing
        starts and (if the file appeared meanwhile) at the rename.
    encoding, newline : str, optional
        As for :func:`open` (text mode only).

    Yields
    ------
    file object
        Write the content to it. When the ``with`` block ends normally the
        data are flushed, ``fsync``-ed and moved under ``path``; when it ends
        by an exception (``KeyboardInterrupt`` included) the temporary file is
        deleted and ``path`` is untouched.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode={mode!r} is not allowed: mode must be 'w' or 'wb'")
    binary = mode == "wb"
    if str(path) == _STDIO:
        stream = sys.stdout.buffer if binary else sys.stdout
        yield stream
        stream.flush()
        return
    path = os.fspath(path)
    check_new_file(path, force)
    directory = os.path.dirname(os.path.abspath(path))
    tmp = None
    done = False
    try:
        with interrupts_deferred():  # the temporary file exists only once ``tmp`` and ``fh`` hold it
            fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=directory)
            fh = os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding=encoding, newline=newline)
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        try:
            mask = os.umask(0)
            os.umask(mask)
            os.chmod(tmp, 0o666 & ~mask)
        except OSError:  # pragma: no cover - best effort
            pass
        with interrupts_deferred():  # the output is in place exactly when ``done`` says so
            if force:
                os.replace(tmp, path)
            else:
                _rename_no_clobber(tmp, path)
            done = True
        _fsync_dir(directory)
    finally:
        if not done and tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def _rename_no_clobber(tmp: str, path: str) -> None:
    """Move ``tmp`` to ``path`` failing if ``path`` exists (hard link when possible)."""
    try:
        os.link(tmp, path)
    except FileExistsError:
        raise OutputExistsError(f"{path}: already exists (use --force to replace it)") from None
    except OSError:  # file system without hard links: check, then rename
        if os.path.lexists(path):
            raise OutputExistsError(f"{path}: already exists (use --force to replace it)") from None
        os.replace(tmp, path)
        return
    os.unlink(tmp)


def _fsync_dir(directory: str) -> None:
    try:
        dfd = os.open(directory, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. not permitted
        return
    try:
        os.fsync(dfd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(dfd)


def atomic_write_bytes(path, data: bytes, *, force: bool = False) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_open`)."""
    with atomic_open(path, "wb", force=force) as fh:
        fh.write(data)


def atomic_write_text(path, text: str, *, force: bool = False, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_open`)."""
    with atomic_open(path, "w", force=force, encoding=encoding, newline="") as fh:
        fh.write(text)


# --------------------------------------------------------------------- JSON
def json_ready(obj):
    """A copy of ``obj`` that :mod:`json` writes as strict JSON.

    The one rule for every JSON file sihd writes: a non-finite float (NaN,
    +-inf) becomes ``null``; NumPy scalars become Python numbers (and
    ``numpy.bool_`` a Python bool); NumPy arrays become ``null`` (results
    keep their arrays for the figures, the JSON files do not); tuples become
    lists. Mappings and sequences are copied recursively; anything else is
    left for :func:`json.dumps` to accept or refuse.
    """
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.ndarray):
        return None
    if isinstance(obj, Mapping):
        return {k: json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    return obj


def json_text(obj, *, indent: int | None = 1) -> str:
    """``obj`` as strict JSON text (:func:`json_ready`, ``allow_nan=False``), newline-terminated."""
    return json.dumps(json_ready(obj), indent=indent, allow_nan=False) + "\n"


def write_json(path, obj, *, indent: int | None = 1, force: bool = False) -> None:
    """Write ``obj`` to ``path`` as strict JSON (:func:`json_text`), atomically (:func:`atomic_open`)."""
    atomic_write_text(path, json_text(obj, indent=indent), force=force)


# ------------------------------------------------------- output directories
def check_output_directory(out, force: bool = False, *, not_previous_run: Callable[[str], str], command: str,
                           option: str = "--out") -> None:
    """Refuse ``out`` unless it is absent, empty, or (with ``force``) an earlier run's output.

    The policy of every command that writes a directory (see
    :func:`output_directory`). ``force`` replaces only a directory that holds
    nothing but what an earlier run of the same command wrote:
    ``not_previous_run(out)`` says why a non-empty directory is not one
    (``""`` when it is one), so a directory of other files is never deleted.
    The current directory (or one that contains it) and a symbolic link are
    refused even when empty: the output directory is replaced by a rename.

    Parameters
    ----------
    out : str or os.PathLike
        The output directory; its parent must exist.
    force : bool
        Replace an earlier run's output.
    not_previous_run : callable
        ``f(path) -> str``: why the non-empty directory ``path`` is not the
        output of an earlier run of ``command``; ``""`` if it is.
    command : str
        The command named in the messages (e.g. ``"sihd reproduce"``).
    option : str
        The option named in the messages.

    Raises
    ------
    sihd.errors.OutputExistsError
        ``out`` may not be written or replaced.
    sihd.errors.InputError
        ``out`` is an empty string or its parent directory does not exist.
    """
    out = os.fspath(out)
    if not str(out).strip():
        raise InputError(f"{option}: give the path of the output directory, not an empty string")
    if os.path.islink(out):
        raise OutputExistsError(f"{out}: is a symbolic link; give the directory it points to, or another {option}")
    if os.path.lexists(out) and not os.path.isdir(out):
        raise OutputExistsError(f"{out}: exists and is not a directory")
    if os.path.isdir(out):
        cwd = os.path.realpath(os.getcwd())
        real = os.path.realpath(out)
        if cwd == real or cwd.startswith(real.rstrip(os.sep) + os.sep):
            raise OutputExistsError(f"{out}: is the current directory or contains it; the output directory is "
                                    f"replaced as a whole: choose another {option}")
        if os.listdir(out):
            if not force:
                raise OutputExistsError(f"{out}: already exists and is not empty (the output of an earlier run?); "
                                        "use --force to replace it")
            why = not_previous_run(out)
            if why:
                raise OutputExistsError(f"{out}: --force replaces only the output of an earlier {command} run, "
                                        f"and this directory is not one ({why}); choose another {option}")
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise InputError(f"{out}: the parent directory {parent} does not exist")


def files_of_a_run(path: str, names, results: str, keys, command: str) -> str:
    """Why directory ``path`` is not the output of an earlier run of ``command`` ('' if it is one).

    An earlier run's directory holds only regular files named in ``names``,
    among them ``results`` (a JSON object with every key of ``keys``).
    Commands whose runs write more (subdirectories, files named by a
    pattern) check those themselves.
    """
    for name in sorted(os.listdir(path)):
        p = os.path.join(path, name)
        if name not in names or os.path.islink(p) or not os.path.isfile(p):
            return f"it holds {name!r}, which no run writes"
    try:
        with open(os.path.join(path, results), encoding="utf-8") as fh:
            doc = json.load(fh)
    except (OSError, ValueError):
        return f"it has no {results} written by {command}"
    if not isinstance(doc, dict) or any(k not in doc for k in keys):
        return f"its {results} was not written by {command}"
    return ""


def check_new_file(path, force: bool = False) -> None:
    """Refuse to write ``path`` where :func:`atomic_open` would: a directory, an
    existing file without ``force`` (:class:`~sihd.errors.OutputExistsError`), a
    missing parent directory (:class:`~sihd.errors.InputError`)."""
    path = os.fspath(path)
    if os.path.isdir(path):
        raise OutputExistsError(f"{path}: is a directory")
    if not force and os.path.lexists(path):
        raise OutputExistsError(f"{path}: already exists (use --force to replace it)")
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise InputError(f"{path}: the directory {directory} does not exist")


@contextlib.contextmanager
def output_directory(out, force: bool = False, *, not_previous_run: Callable[[str], str], command: str,
                     option: str = "--out") -> Iterator[str]:
    """Build an output directory beside ``out`` and put it in place of ``out`` at the end.

    ``out`` is checked first (:func:`check_output_directory`, same
    arguments). The block receives the path of a new, empty temporary
    directory in the parent of ``out`` and writes every output there. When
    the block ends normally, the files are ``fsync``-ed and the directory is
    renamed to ``out`` (an existing ``out``, empty or an earlier run's output
    replaced with ``force``, is moved aside first and deleted after the
    rename); when it ends by an exception (``KeyboardInterrupt`` included)
    the temporary directory is deleted and ``out`` is untouched. An
    interruption never leaves a temporary directory behind, nor half of the
    swap (both are done with SIGINT deferred, :func:`interrupts_deferred`).

    Yields
    ------
    str
        The temporary directory to write into.
    """
    check_output_directory(out, force, not_previous_run=not_previous_run, command=command, option=option)
    out_abs = os.path.abspath(os.fspath(out))
    parent = os.path.dirname(out_abs)
    tmp = None
    done = False
    try:
        with interrupts_deferred():  # the directory exists only once ``tmp`` names it
            tmp = tempfile.mkdtemp(prefix="." + os.path.basename(out_abs) + ".", suffix=".tmp", dir=parent)
        yield tmp
        for dirpath, _, names in os.walk(tmp):
            for name in names:
                with open(os.path.join(dirpath, name), "rb") as fh:
                    os.fsync(fh.fileno())
        with interrupts_deferred():  # the swap of directories is not cut in the middle
            if os.path.lexists(out_abs):  # still what it was when checked (it may have appeared meanwhile)
                check_output_directory(out_abs, force, not_previous_run=not_previous_run, command=command,
                                       option=option)
            _install_dir(tmp, out_abs)
            done = True
        _fsync_dir(parent)
    finally:
        if not done and tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _install_dir(tmp: str, out: str) -> None:
    """Move the finished directory ``tmp`` to ``out`` (an existing ``out`` is moved aside, then deleted)."""
    os.chmod(tmp, 0o777 & ~_umask())
    if not os.path.isdir(out):
        os.rename(tmp, out)
        return
    old = tempfile.mkdtemp(prefix="." + os.path.basename(out) + ".", suffix=".old", dir=os.path.dirname(out))
    os.rmdir(old)
    os.rename(out, old)
    try:
        os.rename(tmp, out)
    except BaseException:
        os.rename(old, out)
        raise
    shutil.rmtree(old, ignore_errors=True)


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


#: relative spread of the steps of a time column around their median within which sampling counts as regular
REGULAR_RTOL = 1e-3


def sampling_steps(t, rtol: float = REGULAR_RTOL) -> tuple[float, bool, int]:
    """The median step of timestamps ``t`` and whether every step is within ``rtol`` of it.

    Parameters
    ----------
    t : array_like, shape (n,), n >= 2
        Strictly increasing timestamps in seconds.
    rtol : float
        Tolerance relative to the median step (default :data:`REGULAR_RTOL`).

    Returns
    -------
    h : float
        The median of ``t[k] - t[k-1]`` (s).
    regular : bool
        ``max_k |t[k] - t[k-1] - h| <= rtol * h``: loggers' timestamps, with
        their rounding and small jitter, count as regular sampling at ``h``.
    k : int
        The row of the step farthest from ``h`` (``t[k] - t[k-1]``).
    """
    a = np.asarray(t, dtype=np.float64)
    dt = np.diff(a)
    if dt.size == 0:
        raise ValueError("sampling_steps needs at least two timestamps")
    h = float(np.median(dt))
    dev = np.abs(dt - h)
    k = int(np.argmax(dev))
    return h, bool(dev[k] <= rtol * h), k + 1


def check_vectors(label: str, cols: Mapping[str, np.ndarray], names: Sequence[str]) -> int:
    """Check that columns ``names`` of a table read from ``label`` are 1-D and equally long.

    Returns the common length; raises :class:`sihd.errors.InputError` naming
    the file and the first column at fault (a missing column included).
    """
    n = None
    for name in names:
        if name not in cols:
            raise InputError(f"{label}: no column {name!r}; found {sorted(cols)}")
        shape = np.shape(cols[name])
        if len(shape) != 1:
            raise InputError(f"{label}: column {name!r} must be 1-D, got shape {shape}")
        if n is None:
            n = shape[0]
        elif shape[0] != n:
            raise InputError(f"{label}: column {name!r} has {shape[0]} rows, column {names[0]!r} has {n}")
    return 0 if n is None else n


def write_table(path, columns: Mapping[str, np.ndarray], *, force: bool = False, progress: bool = False) -> None:
    """Write equal-length 1-D columns to CSV, ``.npz`` or ``.parquet``, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        ``.npz`` writes a NumPy archive, ``.parquet`` a Parquet file (needs
        pyarrow); anything else (``"-"`` = standard output included) writes
        CSV with a header row, each number in the shortest form that reads
        back to the same double (``repr``), so a written table reads back bit
        for bit; NaN is written ``nan``.
    columns : mapping of str to array_like
        Column name -> values of shape (n,); all the same n.
    force : bool, default False
        Replace an existing file.
    progress : bool, default False
        Show a progress bar on standard error while a large table (more than
        a million rows) is written.

    Raises
    ------
    ValueError
        Empty mapping, a column that is not 1-D, unequal lengths, or a name
        unusable as a CSV header cell.
    sihd.errors.OutputExistsError
        ``path`` exists and ``force`` is False.
    sihd.errors.InputError
        ``.parquet`` without pyarrow installed.

    Notes
    -----
    CSV is written by pyarrow (:mod:`pyarrow.csv`) when it is installed,
    otherwise by Python's own shortest round-trip formatting; the two
    differ only in spelling (``1e-05`` or ``0.00001``, ``-0.0`` or ``-0``),
    never in the value read back.
    """
    if not columns:
        raise ValueError("write_table needs at least one column")
    names = [str(k) for k in columns]
    arrays = []
    n = None
    for name, values in zip(names, columns.values()):
        a = np.asarray(values, dtype=np.float64)
        if a.ndim != 1:
            raise ValueError(f"column {name!r} must be 1-D, got shape {a.shape}")
        if n is None:
            n = a.shape[0]
        elif a.shape[0] != n:
            raise ValueError(f"column {name!r} has {a.shape[0]} values, the first column has {n}")
        arrays.append(a)
    fmt = table_format(path)
    if fmt == "npz":
        with atomic_open(path, "wb", force=force) as fh:
            np.savez(fh, **dict(zip(names, arrays)))
        return
    if fmt == "parquet":
        pa = _need_pyarrow(_label(path), "writing")
        import pyarrow.parquet as pq

        table = _arrow_table(pa, names, arrays)
        with atomic_open(path, "wb", force=force) as fh:
            pq.write_table(table, fh)
        return
    for name in names:
        if not name or any(ch in name for ch in ',"\n\r') or name.lstrip().startswith("#"):
            raise ValueError(f"column name {name!r} cannot be a CSV header cell")
    header = (",".join(names) + "\n").encode("utf-8")
    bar = _bar(progress, n, f"writing {os.path.basename(_label(path))}")
    try:
        if str(path) == _STDIO and getattr(sys.stdout, "buffer", None) is None:
            for chunk in _csv_chunks(header, names, arrays, n, bar):
                sys.stdout.write(bytes(chunk).decode("utf-8"))
            sys.stdout.flush()
            return
        with atomic_open(path, "wb", force=force) as fh:
            if str(path) == _STDIO:
                sys.stdout.flush()  # text already written comes first
            for chunk in _csv_chunks(header, names, arrays, n, bar):
                fh.write(chunk)
    finally:
        if bar is not None:
            bar.close()


def _csv_chunks(header: bytes, names, arrays, n: int, bar):
    """The CSV text (bytes): the header, then blocks of rows, each number in its shortest round-trip form."""
    yield header
    got = _pyarrow()
    if got is not None:
        pa, pcsv = got
        opts = pcsv.WriteOptions(include_header=False, quoting_style="none", batch_size=65536)
        cols = [f"c{j}" for j in range(len(arrays))]

        def block(k0):
            k1 = min(n, k0 + _WRITE_BLOCK)
            sink = pa.BufferOutputStream()
            pcsv.write_csv(_arrow_table(pa, cols, [a[k0:k1] for a in arrays]), sink, write_options=opts)
            return sink.getvalue(), k1 - k0

        # pyarrow formats a block without the GIL: blocks are formatted on every core, a few
        # ahead of the one being written (the memory held stays a few blocks, whatever n)
        workers = max(1, min(4, os.cpu_count() or 1))
        starts = iter(range(0, n, _WRITE_BLOCK))
        with ThreadPoolExecutor(max_workers=workers) as ex:
            ahead = collections.deque(ex.submit(block, k0) for k0 in itertools.islice(starts, workers + 1))
            while ahead:
                buf, rows = ahead.popleft().result()
                nxt = next(starts, None)
                if nxt is not None:
                    ahead.append(ex.submit(block, nxt))
                yield buf
                if bar is not None:
                    bar.update(rows)
        return
    data = np.column_stack(arrays)
    for k0 in range(0, n, _WRITE_BLOCK):
        k1 = min(n, k0 + _WRITE_BLOCK)
        rows = data[k0:k1].tolist()  # Python floats: repr is the shortest form that reads back exactly
        yield ("".join(",".join(map(repr, r)) + "\n" for r in rows)).encode("ascii")
        if bar is not None:
            bar.update(k1 - k0)
