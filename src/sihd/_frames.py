"""pandas input for the entry points, without importing pandas.

:func:`sihd.differentiate` and :meth:`sihd.Differentiator.process` accept a
``pandas.Series`` (one channel) or ``DataFrame`` (one channel per column).
pandas stays optional: an object is recognised by the module of its type,
and pandas is taken from :data:`sys.modules` only once such an object has
been given (so pandas is already imported).

Time comes from, in this order: the ``t`` argument (an array of seconds, or
of ``datetime64`` / a ``DatetimeIndex``), the one ``datetime64`` column of a
DataFrame, or a ``DatetimeIndex`` / ``TimedeltaIndex``. Datetimes become
seconds after the first one (:func:`seconds_since`), computed from integer
nanoseconds so that a step of 1 ms is exactly ``0.001`` apart from the
rounding of the subtraction.
"""

from __future__ import annotations

import sys

import numpy as np

__all__ = ["is_pandas", "is_datetime", "seconds_since", "split", "wrap_like", "time_plan"]


def is_pandas(obj) -> bool:
    """Whether ``obj`` is a pandas Series or DataFrame (pandas not imported)."""
    cls = type(obj)
    return cls.__module__.split(".", 1)[0] == "pandas" and cls.__name__ in ("Series", "DataFrame")


def _pandas():
    return sys.modules["pandas"]


def is_datetime(t) -> bool:
    """Whether ``t`` holds datetimes or time spans (``datetime64``/``timedelta64``, pandas' included)."""
    if t is None or isinstance(t, (str, bytes)):
        return False
    dtype = getattr(t, "dtype", None)
    if dtype is None:
        return False
    kind = getattr(dtype, "kind", None)
    if kind in ("M", "m"):
        return True
    # a timezone-aware pandas column has a DatetimeTZDtype (kind "M" too, but be explicit)
    return type(dtype).__name__ == "DatetimeTZDtype"


def _int_ns(t) -> np.ndarray:
    """Integer nanoseconds of datetimes or time spans ``t`` (timezone-aware ones in UTC)."""
    if type(t).__module__.split(".", 1)[0] == "pandas":
        pd = _pandas()
        idx = pd.Index(t) if not isinstance(t, pd.Index) else t
        if hasattr(idx, "as_unit"):
            idx = idx.as_unit("ns")
        if idx.hasnans:
            raise ValueError("t holds a missing timestamp (NaT): give every timestamp")
        return np.asarray(idx.asi8, dtype=np.int64)
    a = np.asarray(t)
    if a.dtype.kind == "M":
        a = a.astype("datetime64[ns]")
    else:
        a = a.astype("timedelta64[ns]")
    if np.isnat(a).any():
        raise ValueError("t holds a missing timestamp (NaT): give every timestamp")
    return a.view(np.int64)


def seconds_since(t, origin_ns: int | None = None) -> tuple[np.ndarray, int]:
    """Datetimes ``t`` as float64 seconds after ``origin_ns`` (default: the first of ``t``).

    Returns the seconds, shape (n,), and the origin (integer nanoseconds).
    """
    ns = _int_ns(t)
    if ns.ndim != 1:
        raise ValueError(f"t must have shape (n,), got shape {ns.shape}")
    if origin_ns is None:
        origin_ns = int(ns[0]) if ns.size else 0
    return (ns - np.int64(origin_ns)).astype(np.float64) / 1e9, origin_ns


def split(y, t=None):
    """``(values, times, kind)`` of pandas input ``y``.

    ``values`` is a float64 array, (n,) for a Series, (n, m) for a
    DataFrame (missing values NaN); ``times`` the time the input carries or
    ``t`` itself when given (None if neither); ``kind`` what
    :func:`wrap_like` needs to rebuild the same kind of object.

    Raises
    ------
    TypeError
        A column that holds neither numbers nor the one datetime column.
    """
    pd = _pandas()
    time_col = None
    if isinstance(y, pd.DataFrame):
        dt_cols = [c for c in y.columns if is_datetime(y[c])]
        if len(dt_cols) > 1:
            raise TypeError(f"the DataFrame has {len(dt_cols)} datetime columns {dt_cols}: keep one (the time) "
                            "or pass t=")
        if dt_cols:
            time_col = dt_cols[0]
        data = y.drop(columns=[time_col]) if time_col is not None else y
        for c in data.columns:
            if not _numeric(data[c]):
                raise TypeError(f"column {c!r} of the DataFrame must hold real numbers, got dtype {data[c].dtype}")
        values = data.to_numpy(dtype=np.float64, na_value=np.nan)
    else:
        if not _numeric(y):
            raise TypeError(f"the Series must hold real numbers, got dtype {y.dtype}")
        values = y.to_numpy(dtype=np.float64, na_value=np.nan)
    if t is None:
        if time_col is not None:
            t = y[time_col]
        elif is_datetime(y.index):
            t = y.index
    return values, t, (y, time_col)


def _numeric(s) -> bool:
    kind = getattr(s.dtype, "kind", "O")
    return kind in "iuf" and kind != "b"


def wrap_like(kind, x: np.ndarray):
    """``x`` (shaped like the values of :func:`split`) as the same kind of pandas object, same index and names."""
    pd = _pandas()
    y, time_col = kind
    if isinstance(y, pd.DataFrame):
        data = y.drop(columns=[time_col]) if time_col is not None else y
        out = pd.DataFrame(x, index=y.index, columns=data.columns)
        if time_col is not None:
            out.insert(list(y.columns).index(time_col), time_col, y[time_col])
        return out
    return pd.Series(x, index=y.index, name=y.name)


def time_plan(t_sec: np.ndarray, h, supports_irregular: bool, *, strict: bool, what: str = "the timestamps"):
    """How to run on timestamps ``t_sec`` (s): ``(h, t, note)``.

    Steps within :data:`sihd.io.REGULAR_RTOL` of their median are regular
    sampling: ``t`` is None and the method runs at ``h`` (the median step
    when ``h`` is None, else ``h`` checked against it). Otherwise a method
    that takes timestamps gets them (``h``, default the median step, is then
    only the period of the stream's first step); one that does not raises
    ValueError when ``strict``, else runs at ``h`` (default the median step)
    and ``note`` says so.

    Raises
    ------
    ValueError
        ``h`` disagrees with the median step of regular timestamps beyond
        the tolerance (every derivative would be off by their ratio); irregular timestamps for a
        method that needs regular sampling, with ``strict``.
    """
    from .io import REGULAR_RTOL, sampling_steps

    if t_sec.shape[0] < 2:
        if h is None:
            raise ValueError(f"{what} hold one sample: the sampling period is unknown, give h")
        return float(h), (t_sec if supports_irregular else None), None
    med, regular, k = sampling_steps(t_sec)
    short = float(f"{med:.12g}")  # timestamps k*h in decimal or whole nanoseconds: recover h itself
    if abs(short - med) <= 1e-9 * med:
        med = short
    if regular and h is not None and abs(float(h) - med) > REGULAR_RTOL * max(float(h), med):
        raise ValueError(f"h={float(h)!r} s disagrees with the median step of {what}, {med!r} s: every derivative "
                         "would be off by their ratio; give h of the data (or omit it)")
    h = med if h is None else float(h)
    if regular:
        return h, None, None
    if supports_irregular:
        return h, t_sec, None
    step = float(t_sec[k] - t_sec[k - 1])
    msg = (f"{what} are not regular: the step at row {k} is {step!r} s, more than {REGULAR_RTOL:g} (relative) "
           f"from the median step {med!r} s")
    if strict:
        raise ValueError(f"{msg}; this method needs regular sampling")
    return h, None, f"{msg}; this method needs regular sampling and runs at h = {h!r} s"
