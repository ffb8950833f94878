"""The table formats by file name, pyarrow on first use, the progress bar.

Shared by the readers (:mod:`._readers`) and the writer (:mod:`._writer`):
``"-"`` names standard input or output, a format is told by the file name's
suffix (:func:`table_format`), pyarrow is imported only when a CSV or
Parquet file is read or written, and tqdm only when a bar is shown.
"""

from __future__ import annotations

import sys

from ..errors import InputError

__all__ = ["table_format", "check_writable_format"]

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

#: rows above which a read or write shows its progress (when asked to)
_BAR_MIN_ROWS = 1_000_000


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
