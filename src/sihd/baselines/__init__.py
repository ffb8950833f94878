"""Baseline differentiators: what a user would pick instead of SIHD.

Every class has the interface of :class:`sihd.base.Differentiator`
(``process``, ``step``, ``reset``, ``state``, ``from_state``; parameters
validated at construction) and is registered in :data:`sihd.METHODS`:

========================================  ===================================================
method                                    what it is
========================================  ===================================================
``backward_difference``                   ``(y(k) - y(k-1)) / h``
``butterworth_highpass``                  first-order Butterworth high-pass times 2*pi*fc
                                          (the paper's baseline, Section VI)
``butterworth_lowpass_difference``        Butterworth low-pass of any order, then a backward
                                          difference
``savitzky_golay_causal``                 least-squares polynomial over a trailing window,
                                          evaluated (and differentiated) at the newest sample
``kalman_ca``                             steady-state Kalman filter, constant-acceleration
                                          (white-jerk) model
``alpha_beta``                            alpha-beta(-gamma) tracking filter
``ored``                                  optimal robust exact differentiator (Aldana-López,
                                          Seeber, Haimovich, Gómez-Gutiérrez): a window chosen
                                          from a noise estimate, a sliding-mode output filter
``zero``                                  the always-zero derivative (the floor to beat)
========================================  ===================================================

For each, ``x1`` is the method's estimate of the signal itself and ``x2`` its
estimate of the derivative (unit of y per second); each class says which
quantities these are. The Butterworth filters are designed by
:func:`scipy.signal.butter` and run by :func:`scipy.signal.lfilter` /
:func:`scipy.signal.sosfilt` with their state ``zi`` kept per channel; the
Savitzky-Golay taps are a least-squares fit (:mod:`sihd.baselines.design`,
with the abscissae scaled to [-1, 1], a Legendre basis and a QR
factorisation). The recursions that scipy does not run (the tracking
filters, the backward difference with its NaN and timestamp handling, the
zero estimator) are kernel steps (:mod:`sihd.kernels.trackers`) run by the
generic loops of :mod:`sihd.kernels.loops`, as the paper's schemes are; the
two Savitzky-Golay FIR sums are the numba loop of :mod:`sihd.kernels.fir`, the optimal
robust exact differentiator's window search that of :mod:`sihd.kernels.ored`.

Initial state
-------------
As for the paper's schemes, :meth:`~sihd.base.Differentiator.reset` takes an
initial signal value ``x1`` (default: the first sample) and derivative ``x2``
(default 0). A filter with internal memory starts in the steady state it
would have reached had its input been the ramp ``x1 + x2*(t - t0)`` forever
before the first sample ``t0``: with the defaults, a constant input gives a
zero derivative from the first sample on. The optimal robust exact differentiator is the
exception: its window holds only the samples received, so it starts from
its first sample without a guessed history.

Missing samples
---------------
With ``nan_policy="predict"`` a NaN sample is replaced by the method's own
one-step prediction: the linear filters and the optimal robust exact differentiator are fed
``x1 + h*x2`` in its place;
the backward difference gives ``x1 + h*x2`` and keeps x2; the tracking
filters (alpha-beta, Kalman) keep their model prediction
(``x + h*v + h^2/2*a``, ``v + h*a``) and skip the correction; ``zero``
holds x1. Infinite samples always raise.

Parameter limits
----------------
Besides each parameter's own range, a few combinations cannot be computed
accurately in float64 and are rejected at construction (ValueError naming
the parameters): Butterworth cutoffs within ``1e-9/h`` (order 1) or
``1e-5/h`` (orders >= 2) of 0 or of the Nyquist frequency; an optimal robust exact
differentiator whose memory would exceed 1000 samples; Savitzky-Golay
polynomial degrees too high for the window
(:meth:`SavitzkyGolayCausal.max_polyorder`); tracking filters with
``h`` outside [1e-150, 1e150] s; and a Kalman filter with
``q*h**5/r < 1e-60``. Irregular steps outside the range a method can use
raise ValueError naming the timestamps.

Modules
-------
One module per family, as PyNumDiff's: :mod:`.finite_difference`
(:class:`BackwardDifference`, :class:`Zero`), :mod:`.smooth_finite_difference`
(:class:`ButterworthHighpass`, :class:`ButterworthLowpassDifference`),
:mod:`.polynomial_fit` (:class:`SavitzkyGolayCausal`) and
:mod:`.kalman_smooth` (:class:`AlphaBeta`, :class:`KalmanCA`), :mod:`.robust_exact`
(:class:`OptimalRobustExact`); :mod:`.design`
holds the numerics they are built from, apart from the objects that run them
(as :func:`scipy.signal.butter` is apart from :func:`scipy.signal.lfilter`).
"""

from .design import kalman_ca_gain, ramp_steady_state, steady_state_gain
from .finite_difference import BackwardDifference, Zero
from .kalman_smooth import AlphaBeta, KalmanCA
from .polynomial_fit import SavitzkyGolayCausal
from .robust_exact import OptimalRobustExact
from .smooth_finite_difference import ButterworthHighpass, ButterworthLowpassDifference

BASELINES = (
    BackwardDifference, ButterworthHighpass, ButterworthLowpassDifference, SavitzkyGolayCausal,
    KalmanCA, AlphaBeta, OptimalRobustExact, Zero,
)

__all__ = [
    "BackwardDifference", "ButterworthHighpass", "ButterworthLowpassDifference",
    "SavitzkyGolayCausal", "KalmanCA", "AlphaBeta", "OptimalRobustExact", "Zero", "BASELINES",
    "ramp_steady_state", "kalman_ca_gain", "steady_state_gain",
]
