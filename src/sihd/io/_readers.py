"""Reading CSV, Parquet, NumPy ``.npz`` and MATLAB ``.mat`` tables (:func:`read_table`).

Every problem in an input file raises :class:`sihd.errors.InputError` whose
message names the file and, for CSV, the line and column at fault. Inputs are
only ever opened for reading. CSV is parsed by pyarrow when it is installed
and the file is plain rows, else by a reader in Python with the same results
and messages; a ``.mat`` file is read in a forked child process (POSIX), so
that a crash of the reader on a malformed file ends the child, not the
command.
"""

from __future__ import annotations

import contextlib
import csv
import faulthandler
import io
import math
import os
import pickle
import signal
import sys
from typing import Iterable, Mapping, Sequence

import numpy as np

from ..errors import InputError
from ._formats import _BAR_MIN_ROWS, _STDIO, _bar, _label, _need_pyarrow, _pyarrow, table_format

__all__ = ["read_table", "check_vectors", "MISSING"]

#: the cell texts a CSV reader takes for a missing value (NaN), besides those ``float`` reads as NaN
MISSING = ("", "NA", "N/A", "n/a", "NaN", "nan", "-nan", "-NaN", "NULL", "null", "#N/A")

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
