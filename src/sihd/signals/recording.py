"""Loading a real RC recording (the paper's Section VI data, or the user's own).

A recording is a table with columns ``t`` (s), ``v_c`` (V) and ``v_r`` (V),
in CSV (one header row) or ``.npz`` (one array per column), read by
:func:`sihd.io.read_table`. The reference derivative is ``v_r / (R C)``,
equation (39), with R and C given by the caller (the paper's 100 ohm and
100 uF by default).

Checks, each failing with :class:`sihd.errors.InputError` naming the file, the
place (for CSV the file line, as the CSV reader's own messages; for ``.npz``
the data row counted from 1; with the 0-based sample index) and the column:
every value finite; ``t`` strictly increasing and regularly sampled (every
step within 1 % of the median step: the tuner and the schemes' batch kernels
assume a constant period); equal column lengths; at least
:data:`MIN_SAMPLES` samples.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import POSITIVE, check_real
from ..errors import InputError
from ..io import check_vectors, read_table
from .rc import C_DEFAULT, R_DEFAULT, RCRecord

__all__ = ["load_rc_recording", "check_rc_columns", "MIN_SAMPLES", "JITTER_TOL"]

#: fewest samples accepted: the SSE is taken over the second half of the record
MIN_SAMPLES = 200
#: largest allowed relative deviation of a time step from the median step
JITTER_TOL = 0.01

COLUMNS = ("t", "v_c", "v_r")


def _where(k: int, lines=None) -> str:
    if lines is not None and k < len(lines):
        return f"line {lines[k]} (sample {k})"
    return f"row {k + 1} (sample {k})"


def check_rc_columns(label: str, cols: dict[str, np.ndarray], names=COLUMNS, lines=None) -> float:
    """Check the columns of a recording; return the sampling period (s).

    Parameters
    ----------
    label : str
        File name used in messages.
    cols : dict
        Column name -> array.
    names : tuple of str
        Names of the time, capacitor-voltage and resistor-voltage columns.
    lines : sequence of int, optional
        File line of each sample (CSV, from :func:`sihd.io.read_table`):
        messages then name the line, as the CSV reader's own do; otherwise
        they name the data row (1-based) of the array.

    Returns
    -------
    float
        The median time step (s), rounded to 12 significant digits (a file's
        times carry rounding noise far above that).

    Raises
    ------
    sihd.errors.InputError
        On the first problem found, naming the row and the column.
    """
    tn = names[0]
    n = check_vectors(label, cols, names)
    for name in names:
        a = np.asarray(cols[name])
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            k = int(bad[0])
            raise InputError(f"{label}, {_where(k, lines)}, column {name!r}: non-finite value {float(a[k])!r}")
    if n < MIN_SAMPLES:
        raise InputError(f"{label}: {n} rows, need at least {MIN_SAMPLES} samples (the SSE uses the second half)")
    t = np.asarray(cols[tn], dtype=np.float64)
    d = np.diff(t)
    bad = np.flatnonzero(~(d > 0))
    if bad.size:
        k = int(bad[0]) + 1
        raise InputError(
            f"{label}, {_where(k, lines)}, column {tn!r}: time not strictly increasing "
            f"({tn}={float(t[k])!r} after {float(t[k - 1])!r})"
        )
    h = float(np.median(d))
    dev = np.abs(d - h) / h
    bad = np.flatnonzero(dev > JITTER_TOL)
    if bad.size:
        k = int(bad[0]) + 1
        raise InputError(
            f"{label}, {_where(k, lines)}, column {tn!r}: irregular sampling, step {float(d[k - 1]):.6g} s "
            f"differs from the median step {h:.6g} s by more than {JITTER_TOL:.0%}"
        )
    return float(f"{h:.12g}")


def load_rc_recording(path, *, R: float = R_DEFAULT, C: float = C_DEFAULT, columns=COLUMNS) -> RCRecord:
    """Read an RC recording from CSV or ``.npz``.

    Parameters
    ----------
    path : str or os.PathLike
        The file (CSV with a header row, or ``.npz``).
    R, C : float
        Resistance (ohm) and capacitance (farad) of the circuit, > 0; the
        reference derivative is ``v_r / (R C)`` (39).
    columns : tuple of 3 str
        Names of the time (s), v_c (V) and v_r (V) columns.

    Returns
    -------
    RCRecord
        ``t`` shifted to start at 0, ``h`` the median step, no noiseless
        signals (``v_c_true`` etc. are None).

    Raises
    ------
    sihd.errors.InputError
        A missing or unreadable file, a missing column, a non-numeric or
        non-finite value, non-increasing or irregular times, or too few rows;
        the message names the file, the row and the column.
    """
    R = check_real("R", R, POSITIVE)
    C = check_real("C", C, POSITIVE)
    if len(columns) != 3:
        raise ValueError(f"columns must name 3 columns (t, v_c, v_r), got {columns!r}")
    lines: list[int] = []
    cols = read_table(path, list(columns), lines=lines)
    label = str(path)
    h = check_rc_columns(label, cols, tuple(columns), lines or None)
    t = np.asarray(cols[columns[0]], dtype=np.float64)
    t0 = float(t[0])
    v_c = np.ascontiguousarray(cols[columns[1]], dtype=np.float64)
    v_r = np.ascontiguousarray(cols[columns[2]], dtype=np.float64)
    if not math.isfinite(h) or h <= 0:  # pragma: no cover - excluded by the checks
        raise InputError(f"{label}: cannot infer a sampling period")
    return RCRecord(
        t=t - t0, h=h, v_c=v_c, v_r=v_r, reference=v_r / (R * C), R=R, C=C,
        config={"data": label, "R": R, "C": C, "h": h, "n": int(t.size), "t0": t0},
    )
