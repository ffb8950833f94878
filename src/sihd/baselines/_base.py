"""Machinery the baseline classes share: status handling, the state-shape check, the ramp start,
and the linear filters' run over a block with NaN samples predicted.
"""

from __future__ import annotations

import numpy as np

from ..base import Differentiator
from ..kernels.sample import BAD_INF, BAD_NAN, BAD_OVERFLOW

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
        m = self._st.shape[0]
        where = f"y[{k}]" if m == 1 else f"y[{k}, {j}]"
        if status == BAD_OVERFLOW:
            raise OverflowError(
                f"the estimate of {type(self).__name__} overflowed at sample {k} (channel {j})"
            )
        value = float(y[k, j])
        if status == BAD_NAN:
            raise ValueError(f"{where}={value!r} is NaN; pass nan_policy='predict' to treat NaN samples as missing")
        raise ValueError(f"{where}={value!r} is infinite; infinite samples are always rejected")

    def _raise_step(self, k, t, t_prev, allowed):
        """ValueError for the step into sample ``k`` of timestamps ``t``, outside ``allowed``."""
        if k > 0:
            a, b, which = float(t[k]), float(t[k - 1]), f"t[{k}] - t[{k - 1}]"
        else:
            a, b, which = float(t[0]), float(t_prev), "t[0] - (the last timestamp already processed)"
        raise ValueError(
            f"the step {which} = {a!r} - {b!r} = {a - b!r} s is out of range: "
            f"{type(self).__name__} needs every step {allowed} s"
        )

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


class _LinearFilter(_Baseline):
    """A baseline that is a fixed linear filter run with scipy.signal.

    Subclasses define ``_filter(y, st) -> (x1, x2, new_st)`` on a finite
    (n, m) block. NaN samples (policy "predict") are replaced one at a time
    by the prediction ``x1 + h*x2``.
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
