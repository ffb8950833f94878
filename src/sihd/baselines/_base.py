"""Machinery the baseline classes share: status handling, the state-shape check, the ramp start,
the regular filters' run over a block with NaN samples predicted, and the base of the baselines
whose recursion is a kernel step (:mod:`sihd.kernels.trackers`).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from .._status import status_error
from .._validation import Range
from ..base import Differentiator
from ..kernels.sample import BAD_INF, BAD_NAN, BAD_OVERFLOW, BAD_STEP
from ..schemes._kernel import KernelScheme


class _Baseline(Differentiator):
    """Common plumbing: status handling and the state-shape check."""

    def _width(self) -> int:
        """Number of state columns per channel."""
        return 2

    def _check_state(self):
        if self._st.ndim != 2 or self._st.shape[1] != self._width():
            raise ValueError(
                f"{type(self).__name__} state has shape {self._st.shape}; expected (channels, {self._width()})"
            )

    def _raise(self, status, k, j, y):
        raise status_error(status, k, j, y, overflow=f"the estimate of {type(self).__name__} overflowed at "
                                                      f"sample {k} (channel {j})")

    def _ensure_state(self, y2):
        # an initial ramp too steep for float64 (x2*h, or a filter's steady state, overflowing) gives a
        # non-finite state, which the first block reports as an OverflowError naming the sample
        with np.errstate(over="ignore", invalid="ignore"):
            super()._ensure_state(y2)

    def _ramp(self, y0, x1, x2):
        m = y0.shape[0]
        c = y0.copy() if x1 is None else np.broadcast_to(np.asarray(x1, dtype=np.float64), (m,)).copy()
        v = np.zeros(m) if x2 is None else np.broadcast_to(np.asarray(x2, dtype=np.float64), (m,)).copy()
        return c, v


class _KernelBaseline(_Baseline, KernelScheme):
    """A baseline whose recursion is a kernel step, run by the generic loops (:class:`KernelScheme`).

    It keeps the baselines' messages, their ramp start (each class's
    ``_init_state``) and their tuning: each candidate built and scored by
    :meth:`process` (``tune_by_kernel = False``), so that the tuner refuses
    what the constructor refuses and sums the SSE as :func:`sihd.metrics.sse`.
    """

    tune_by_kernel = False
    #: the periods (s) the step can use, or None (any period); an irregular step outside raises ValueError
    steps: ClassVar[Range | None] = None

    def _width(self) -> int:
        return self.kernel.width

    def _run(self, y, t, t_prev):
        self._check_state()
        if self.steps is not None and t.shape[0]:
            # the step of each sample (sihd.kernels.loops.period), checked before the loop runs
            hk = np.empty(t.shape[0])
            hk[1:] = t[1:] - t[:-1]
            hk[0] = t[0] - t_prev if t_prev == t_prev else self.h
            r = self.steps
            ok = (hk >= r.lo) if r.lo_closed else (hk > r.lo)
            ok &= (hk <= r.hi) if r.hi_closed else (hk < r.hi)
            bad = np.flatnonzero(~ok)
            if bad.size:
                raise status_error(BAD_STEP, int(bad[0]), 0, y, t=t, t_prev=t_prev,
                                   needs=f"{type(self).__name__} needs every step {r} s")
        return super()._run(y, t, t_prev)


class _RegularFilter(_Baseline):
    """A baseline run over regular blocks by a filter function of its own.

    The Butterworth filters (scipy.signal), the causal Savitzky-Golay FIR pair
    and the optimal robust exact differentiator (numba loops). Subclasses
    define ``_filter(y, st) -> (x1, x2, new_st)`` on a finite (n, m) block.
    NaN samples (policy "predict") are replaced one at a time by the
    prediction ``x1 + h*x2``.
    """

    supports_irregular = False

    def _run(self, y, t, t_prev):
        self._check_state()
        finite = np.isfinite(y)
        if not finite.all():
            bad = np.argwhere(~finite) if self.nan_policy == "raise" else np.argwhere(np.isinf(y))
            if bad.size:
                k, j = bad[0]
                self._raise(BAD_NAN if np.isnan(y[k, j]) else BAD_INF, k, j, y)
        with np.errstate(over="ignore", invalid="ignore"):  # non-finite results are reported just below
            x1, x2, st = self._filter(y, self._st) if finite.all() else self._with_gaps(y, finite)
        ok = np.isfinite(x1) & np.isfinite(x2)
        if not ok.all():
            k, j = np.argwhere(~ok)[0]
            self._raise(BAD_OVERFLOW, k, j, y)
        if not np.all(np.isfinite(st)):
            self._raise(BAD_OVERFLOW, y.shape[0] - 1, 0, y)
        self._st[...] = st
        return x1, x2

    def _with_gaps(self, y, finite):
        n, m = y.shape
        x1 = np.empty((n, m))
        x2 = np.empty((n, m))
        st = self._st
        rows = np.flatnonzero(~finite.all(axis=1))
        k0 = 0
        for k in rows:
            if k > k0:
                a, b, st = self._filter(y[k0:k], st)
                x1[k0:k], x2[k0:k] = a, b
            row = y[k:k + 1].copy()
            miss = ~finite[k]
            e = self._estimates(st)
            row[0, miss] = (e[:, 0] + self.h * e[:, 1])[miss]
            a, b, st = self._filter(row, st)
            x1[k:k + 1], x2[k:k + 1] = a, b
            k0 = k + 1
        if k0 < n:
            a, b, st = self._filter(y[k0:], st)
            x1[k0:], x2[k0:] = a, b
        return x1, x2, st
