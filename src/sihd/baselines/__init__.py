"""Baseline differentiators: what a user would pick instead of SIHD.

:mod:`.filters` holds the classes (the interface of
:class:`sihd.base.Differentiator`, registered in :data:`sihd.METHODS`) and
:mod:`.design` the numerics they are built from, apart from the objects that
run them (as :func:`scipy.signal.butter` is apart from
:func:`scipy.signal.lfilter`).
"""

from .design import kalman_ca_gain, ramp_steady_state, steady_state_gain
from .filters import (
    BASELINES,
    AlphaBeta,
    BackwardDifference,
    ButterworthHighpass,
    ButterworthLowpassDifference,
    KalmanCA,
    SavitzkyGolayCausal,
    Zero,
)

__all__ = [
    "BackwardDifference", "ButterworthHighpass", "ButterworthLowpassDifference",
    "SavitzkyGolayCausal", "KalmanCA", "AlphaBeta", "Zero", "BASELINES",
    "ramp_steady_state", "kalman_ca_gain", "steady_state_gain",
]
