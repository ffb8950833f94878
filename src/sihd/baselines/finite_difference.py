"""Finite differences: the backward difference and the always-zero estimate (the floor to beat).

Both are kernel steps (:mod:`sihd.kernels.trackers`) run by the generic loops,
which handle NaN samples and irregular timestamps.
"""

from __future__ import annotations

import numpy as np

from ..kernels.trackers import BACKWARD_DIFFERENCE, ZERO
from ._base import _KernelBaseline

__all__ = ["BackwardDifference", "Zero"]


class BackwardDifference(_KernelBaseline):
    """Backward difference: ``x2(k) = (y(k) - y(k-1)) / h``, ``x1(k) = y(k)``.

    The first sample is differenced against ``x1 - h*x2`` with ``x1``,
    ``x2`` of :meth:`reset` (default: the first sample and 0, so
    ``x2(0) = 0``). It is also the
    derivative estimate of SIHD-2 with theta1 = theta2 = 0 inside SD
    (docs/core.md). Irregular timestamps use ``t(k) - t(k-1)``; a step that
    overflows to infinity (timestamps of opposite signs near the float64
    limit) raises ValueError.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    nan_policy : {"raise", "predict"}
        "predict": a NaN sample gives ``x1 <- x1 + h*x2`` and keeps x2.

    Examples
    --------
    >>> import numpy as np, sihd
    >>> sihd.make("backward_difference", h=0.5).process(np.array([1.0, 2.0, 4.0])).x2
    array([0., 2., 4.])
    """

    method = "backward_difference"
    label = "backward difference"
    kernel = BACKWARD_DIFFERENCE
    const_names = ("h",)

    c_export = True

    def _init_state(self, y0, x1, x2):
        c, v = self._ramp(y0, x1, x2)
        # the sample before the first one, on the ramp through x1 with slope x2
        return np.stack([c - v * self.h, v], axis=1)

    def start_matrix(self) -> np.ndarray:
        """``(x1 - h*x2, x2)``: the sample before the first one, as :meth:`reset` sets it."""
        return np.array([[1.0, -self.h], [0.0, 1.0]])


class Zero(_KernelBaseline):
    """The always-zero derivative estimate: ``x2 = 0``, ``x1(k) = y(k)``.

    The floor every differentiator must beat: its RMSE is the RMS of the
    reference derivative. With ``nan_policy="predict"`` a NaN sample holds
    x1. Parameters: ``h`` only (s, > 0; unused but kept for the interface).
    """

    method = "zero"
    label = "zero"
    kernel = ZERO
    const_names = ("h",)

    c_export = True

    def _init_state(self, y0, x1, x2):
        c, _ = self._ramp(y0, x1, None)
        return np.stack([c, np.zeros_like(c)], axis=1)

    def start_matrix(self) -> np.ndarray:
        """``(x1, 0)``: the derivative given to :meth:`reset` is not used."""
        return np.array([[1.0, 0.0], [0.0, 0.0]])
