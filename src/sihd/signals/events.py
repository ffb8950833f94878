"""Event-triggered sampling: the samples a send-on-delta sensor would send.

A send-on-delta (level-crossing) sensor sends a sample only when the signal
has moved by more than ``delta`` since the last sample it sent:

    keep y_k  iff  |y_k - y_j| > delta,   j the last sample kept (sample 0 is kept).

Between two kept samples every sample of the record stayed within
``+-delta`` of the last kept value. The kept samples, with their times, are
an irregularly sampled record: every differentiator of sihd runs on it with
``process(y, t=t)`` (each step over the interval that elapsed), and
:meth:`Events.hold` puts an estimate made at the events back on the
record's regular grid, as a controller that reads the last estimate at each
of its own periods would. A differentiator can also step at every period of
the record: :meth:`Events.grid` is the stream it then receives (NaN where
nothing was sent), and with ``nan_policy="predict", band=delta`` the kernel
schemes correct their prediction into the band the events guarantee
(:class:`sihd.Differentiator`).

Examples
--------
>>> import numpy as np
>>> from sihd.signals.events import send_on_delta
>>> y = np.array([0.0, 0.05, 0.2, 0.25, 0.1, 0.5])
>>> ev = send_on_delta(y, 0.1, h=0.01)
>>> ev.index.tolist(), ev.t.tolist()
([0, 2, 5], [0.0, 0.02, 0.05])
>>> ev.hold(ev.y).tolist()
[0.0, 0.0, 0.2, 0.2, 0.2, 0.5]
>>> ev.grid().tolist()
[0.0, nan, 0.2, nan, nan, 0.5]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import POSITIVE, Range, as_signal, as_times, check_int, check_real
from ..kernels.events import send_on_delta_mask

__all__ = ["Events", "send_on_delta"]


@dataclass(frozen=True, eq=False)
class Events:
    """The samples kept from a regular record by an event-triggered sampler.

    Attributes
    ----------
    index : ndarray (m,) int64
        Positions of the kept samples in the record, increasing, the first 0.
    t : ndarray (m,) float64
        Their times (s).
    y : ndarray (m,) float64
        Their values (signal unit).
    n : int
        Number of samples of the record they were kept from.
    delta : float
        The threshold (signal unit).
    """

    index: np.ndarray
    t: np.ndarray
    y: np.ndarray
    n: int
    delta: float

    def __post_init__(self):
        n = check_int("n", self.n, 1)
        index = np.asarray(self.index)
        if index.ndim != 1 or index.shape[0] < 1 or index.dtype.kind not in "iu":
            raise ValueError(f"index must be a non-empty 1-D array of integers, got {index.dtype} of shape "
                             f"{index.shape}")
        if index[0] != 0 or not np.all(np.diff(index) > 0) or index[-1] >= n:
            raise ValueError(f"index must increase from 0 and stay below n={n}: got {index[0]} .. {index[-1]}")
        for name in ("t", "y"):
            v = np.asarray(getattr(self, name))
            if v.shape != index.shape:
                raise ValueError(f"{name} has shape {v.shape}: it must have one value per event, {index.shape}")
        object.__setattr__(self, "index", index.astype(np.int64, copy=False))
        object.__setattr__(self, "n", n)

    @property
    def rate(self) -> float:
        """The fraction of the record's samples kept, ``m / n``, in (0, 1]."""
        return self.index.shape[0] / self.n

    def grid(self) -> np.ndarray:
        """The events on the record's regular grid, (n,): the value sent at each event's sample, NaN elsewhere.

        What a differentiator stepping at every period of the record receives:
        with ``nan_policy="predict"`` and ``band=delta`` (the kernel schemes) it
        also uses what a NaN tells, that the signal stayed within delta of the
        last value sent.
        """
        out = np.full(self.n, np.nan)
        out[self.index] = self.y
        return out

    def hold(self, values) -> np.ndarray:
        """``values`` given at the events, held over the record's samples (zero-order hold).

        ``values`` has shape (m,) or (m, ...), one row per event; the result
        has n rows, row k being the row of the last event at or before
        sample k: ``out[k] = values[i]`` with ``index[i] <= k < index[i + 1]``.
        """
        v = np.asarray(values)
        if v.ndim == 0 or v.shape[0] != self.index.shape[0]:
            raise ValueError(f"values has shape {v.shape}: it must have one row per event, "
                             f"{self.index.shape[0]} rows")
        last = np.searchsorted(self.index, np.arange(self.n), side="right") - 1
        return v[last]


def send_on_delta(y, delta: float, *, h: float | None = None, t=None) -> Events:
    """The samples of ``y`` that a send-on-delta sensor of threshold ``delta`` sends.

    Sample 0 is kept, then each sample that differs from the last kept one
    by more than ``delta``: ``|y_k - y_j| > delta``. With ``delta = 0``
    every sample that differs from its predecessor is kept.

    Parameters
    ----------
    y : array_like, shape (n,)
        The regular record, real and finite, n >= 1 (signal unit).
    delta : float
        The threshold, finite, >= 0 (signal unit).
    h : float, optional
        The record's sampling period (s), > 0: sample k is at ``k*h``.
    t : array_like, shape (n,), optional
        The record's sample times (s), finite and strictly increasing; instead of ``h``.

    Returns
    -------
    Events
        The kept samples' positions, times and values.

    See Also
    --------
    sihd.base.Differentiator.process : runs on irregular times with ``t=``.
    """
    arr, one_d = as_signal(y, "y")
    if not one_d:
        raise ValueError(f"y must have shape (n,): one signal, got shape {np.shape(y)}")
    arr = arr[:, 0]
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ValueError(f"y[{bad[0]}]={float(arr[bad[0]])!r} is not finite: send-on-delta compares "
                         "every sample with the last one kept")
    delta = check_real("delta", delta, Range(0.0, math.inf, hi_closed=False))
    if (h is None) == (t is None):
        raise ValueError("give the record's period h or its sample times t (one of them)")
    n = arr.shape[0]
    if t is None:
        h = check_real("h", h, POSITIVE)
        times = np.arange(n, dtype=np.float64) * h
    else:
        times = as_times(t, n)
    keep = np.empty(n, dtype=np.bool_)
    send_on_delta_mask(np.ascontiguousarray(arr), delta, keep)
    index = np.flatnonzero(keep).astype(np.int64)
    return Events(index=index, t=times[index], y=arr[index], n=n, delta=delta)
