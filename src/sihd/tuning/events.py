"""Tuning on an event stream: the SSE of a differentiator run on the samples an event-triggered sensor sent.

:class:`EventObjective` scores a candidate the way it will run: on the
events of :func:`sihd.signals.events.send_on_delta` (their times, the
estimate held until the next event), or at every period of the record with
the NaN samples of the events' grid and ``band=delta`` (the kernel schemes),
against the derivative on the record's regular grid.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .. import metrics
from .._validation import POSITIVE, as_signal, check_int, check_real
from ..methods import get_method
from ..signals.events import Events
from ..space import SearchSpace
from .objectives import candidate_params
from .registry import check_admissible, get_space

__all__ = ["EventObjective"]


class EventObjective:
    r"""Mean squared error of a method run on an event stream, against a derivative on the record's grid.

    For a candidate's estimate ``xhat2`` on the record's grid (n samples),
    the score is

    .. math::

        J = \frac{1}{k_1 - k_0} \sum_{k = k_0}^{k_1 - 1} \big(\hat x_2(k) - r(k)\big)^2

    with ``r`` the reference (unit of y per second) and ``[k0, k1)`` the
    scored samples (``start``, ``stop``): :func:`sihd.metrics.sse` of the
    estimate from ``start``. How the estimate is made:

    - ``band=False``: the candidate runs on the events alone, at their times
      (``process(events.y, t=events.t)``), with the nominal period ``h``;
      its estimate at an event holds until the next one
      (:meth:`~sihd.signals.events.Events.hold`), as a controller reading it
      between events sees it;
    - ``band=True``: the candidate steps at every period ``h`` of the record
      on :meth:`~sihd.signals.events.Events.grid` (NaN where nothing was
      sent) with ``nan_policy="predict"`` and ``band=events.delta``: it also
      uses what a missing sample tells, that the signal stayed within delta
      of the last value sent (the kernel schemes, ``supports_band``).

    Only the events before ``stop`` are used. Give the objective to
    :func:`sihd.tuning.tune` as ``objective=``, with the events' values as
    ``y`` and the same ``h``::

        obj = EventObjective("sihd2", ev, reference, stop=n // 2)
        r = sihd.tune("sihd2", obj.y, obj.h, objective=obj)

    Parameters
    ----------
    method : str
        A name of :data:`sihd.METHODS`.
    events : sihd.signals.events.Events
        The stream (``send_on_delta``'s result).
    reference : array_like, shape (events.n,)
        The derivative at every sample of the record (finite on the scored
        samples; those from ``stop`` on are not used).
    h : float, optional
        The nominal period of the candidates (s), > 0. With ``band=True`` the
        record's period, required; otherwise by default the mean interval
        between the events used.
    start, stop : int, optional
        The scored samples of the record, ``0 <= start < stop <= n``;
        default 0 and n.
    band : bool
        Run on the grid with the band (above). Default False.
    space : SearchSpace, optional
        The search space; default the method's (:func:`get_space`).
    fixed : dict, optional
        Parameters held fixed (as :func:`sihd.tuning.tune`'s ``fixed``).

    Attributes
    ----------
    space : SearchSpace
        The candidates' space.
    h : float
        The nominal period the candidates are built with (s).
    used : int
        The number of events used (those before ``stop``).
    prefers_insensitive : bool
        False: the tuner's tie-break by the 1-ulp sensitivity measures
        regular records, not event streams, and is not applied.

    Raises
    ------
    ValueError
        Fewer than two events before ``stop``; a reference of another length
        or not finite on the scored samples; ``start``/``stop`` out of range;
        ``band=True`` without ``h``, with events whose times are not on the
        grid of period ``h``, or for a method without band; ``band=False``
        for a method that needs regular sampling.

    See Also
    --------
    sihd.signals.events.send_on_delta : the event stream.
    SSEObjective : the same score on a regular record.
    """

    prefers_insensitive = False

    def __init__(self, method: str, events: Events, reference, *, h: float | None = None, start: int = 0,
                 stop: int | None = None, band: bool = False, space: SearchSpace | None = None,
                 fixed: dict | None = None):
        if not isinstance(events, Events):
            raise TypeError(f"events must be an Events stream (sihd.signals.events.send_on_delta), got "
                            f"{type(events).__name__}")
        if not isinstance(band, (bool, np.bool_)):
            raise TypeError(f"band must be True or False, got {band!r}")
        self.cls = get_method(method)
        self.method = method
        n = events.n
        ref, one_d = as_signal(reference, "reference")
        if not one_d or ref.shape[0] != n:
            raise ValueError(f"reference has shape {np.shape(reference)}: it must hold the derivative at each of "
                             f"the record's {n} samples, shape ({n},)")
        ref = ref[:, 0]
        self.stop = n if stop is None else check_int("stop", stop, 1, n)
        self.start = check_int("start", start, 0, self.stop - 1)
        if not np.all(np.isfinite(ref[self.start:self.stop])):
            bad = self.start + int(np.flatnonzero(~np.isfinite(ref[self.start:self.stop]))[0])
            raise ValueError(f"reference[{bad}]={float(ref[bad])!r} is not finite (a scored sample)")
        m = int(np.searchsorted(events.index, self.stop))
        if m < 2:
            raise ValueError(f"{m} event(s) before sample {self.stop}: at least 2 are needed to tune on "
                             "(a smaller delta sends more)")
        self.used = m
        self.events = Events(events.index[:m], np.asarray(events.t)[:m], np.asarray(events.y)[:m], self.stop,
                             events.delta)
        self.band = bool(band)
        if self.band:
            if h is None:
                raise ValueError("band=True runs at every period of the record: give its period h")
            if not self.cls.supports_band:
                raise ValueError(f"band=True: {self.cls.__name__} does not take band= (the kernel schemes do)")
            if not (math.isfinite(events.delta) and events.delta >= 0.0):
                raise ValueError(f"band=True needs the stream's delta, got {events.delta!r}")
        elif not self.cls.supports_irregular:
            raise ValueError(f"{self.cls.__name__} needs regular sampling: run it with band=True on the grid")
        t = np.asarray(self.events.t, dtype=np.float64)
        self.h = check_real("h", h if h is not None else float(np.mean(np.diff(t))), POSITIVE)
        if self.band:
            # the grid is the record's: the events' times must be its samples' times
            off = np.abs(t - t[0] - self.events.index * self.h)
            tol = 1e-6 * self.h * np.maximum(self.events.index, 1)
            if np.any(off > tol):
                i = int(np.flatnonzero(off > tol)[0])
                raise ValueError(f"band=True steps at every period h={self.h!r} s of the record, but the events' "
                                 f"times are not on that grid: event {i} (sample {int(self.events.index[i])}) is "
                                 f"at t={float(t[i])!r} s, not {float(t[0] + self.events.index[i] * self.h)!r} s")
        self.reference = np.ascontiguousarray(ref[:self.stop], dtype=np.float64)
        self._grid = self.events.grid() if self.band else None
        self.y = np.asarray(self.events.y, dtype=np.float64)  # what the tuner is given as y
        self.space = get_space(method, space, fixed, h=self.h)
        check_admissible(self.cls, method, self.h, self.space)
        self.nfev = 0
        self._given = events  # the stream as given (with_space rebuilds from it)

    def with_space(self, space: SearchSpace) -> "EventObjective":
        """The same objective (stream, reference, scored samples, period, band) over another search space
        (the tuner's first stage, ``tune_first``, searches through it)."""
        ref = np.full(self._given.n, 0.0)
        ref[:self.stop] = self.reference
        return EventObjective(self.method, self._given, ref, h=self.h, start=self.start, stop=self.stop,
                              band=self.band, space=space)

    def params_of(self, x: Sequence[float]) -> dict:
        """Full keyword parameters of one candidate, in the Python API's names."""
        return candidate_params(self.cls, self.space, x)

    def estimate(self, params: dict) -> np.ndarray:
        """The candidate's derivative estimate on the record's grid, samples ``0 .. stop - 1``.

        Raises what the constructor or :meth:`~sihd.base.Differentiator.process` raises.
        """
        prm = {k: v for k, v in params.items() if k != "h"}
        if self.band:
            d = self.cls(h=self.h, nan_policy="predict", band=self.events.delta, **prm)
            return np.asarray(d.process(self._grid).x2, dtype=np.float64)
        d = self.cls(h=self.h, **prm)
        x2 = np.asarray(d.process(self.events.y, t=self.events.t).x2, dtype=np.float64)
        return self.events.hold(x2)

    def score(self, params: dict) -> float:
        """The score ``J`` of one candidate given by its constructor parameters; +inf if unusable."""
        try:
            with np.errstate(all="ignore"):
                v = metrics.sse(self.estimate(params), self.reference, self.start)
        except (ValueError, OverflowError, FloatingPointError, ZeroDivisionError):
            return math.inf
        return v if math.isfinite(v) else math.inf

    def score_population(self, X) -> np.ndarray:
        """``J`` of each candidate of ``X`` ((npop, d) or a list of dicts); +inf if unusable."""
        X = self.space.as_matrix(X)
        self.nfev += X.shape[0]
        return np.array([self.score(self.params_of(x)) for x in X], dtype=np.float64)
