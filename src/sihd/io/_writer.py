"""Writing tables: CSV (blocks formatted by pyarrow on several cores), ``.npz`` and Parquet (:func:`write_table`).

CSV numbers are written in the shortest form that reads back to the same
double, so a table read back is bit for bit the one written. Every table is
written atomically (:func:`sihd.io.atomic_open`).
"""

from __future__ import annotations

import collections
import itertools
import os
import sys
from concurrent.futures import ThreadPoolExecutor
from typing import Mapping

import numpy as np

from ._atomic import atomic_open
from ._formats import _STDIO, _bar, _label, _need_pyarrow, _pyarrow, table_format

__all__ = ["write_table"]

#: rows per block when a CSV is written (and a progress bar moves)
_WRITE_BLOCK = 262_144

def _arrow_table(pa, names, arrays):
    """A pyarrow table of float64 columns, built from their buffers (``pa.array`` would import pandas)."""
    cols = []
    for a in arrays:
        a = np.ascontiguousarray(a, dtype=np.float64)
        cols.append(pa.Array.from_buffers(pa.float64(), a.shape[0], [None, pa.py_buffer(a)]))
    return pa.Table.from_arrays(cols, names=list(names))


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
