"""Baseline differentiators: what a user would pick instead of SIHD.

Every class here has the interface of :class:`sihd.base.Differentiator`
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
``zero``                                  the always-zero derivative (the floor to beat)
========================================  ===================================================

For each, ``x1`` is the method's estimate of the signal itself and ``x2`` its
estimate of the derivative (unit of y per second); each class says which
quantities these are. The Butterworth filters are designed by
:func:`scipy.signal.butter` and run by :func:`scipy.signal.lfilter` /
:func:`scipy.signal.sosfilt` with their state ``zi`` kept per channel; the
Savitzky-Golay taps are a least-squares fit (:mod:`sihd.baselines.design`,
with the abscissae scaled to [-1, 1], a Legendre basis and a QR
factorisation). The per-sample recursions that scipy does not run (the
tracking filters, the backward difference with its NaN and timestamp
handling, the two Savitzky-Golay FIR sums, the zero estimator) are the numba
loops of :mod:`sihd.kernels.baselines`.

Initial state
-------------
As for the paper's schemes, :meth:`~sihd.base.Differentiator.reset` takes an
initial signal value ``x1`` (default: the first sample) and derivative ``x2``
(default 0). A filter with internal memory starts in the steady state it
would have reached had its input been the ramp ``x1 + x2*(t - t0)`` forever
before the first sample ``t0``: with the defaults, a constant input gives a
zero derivative from the first sample on.

Missing samples
---------------
With ``nan_policy="predict"`` a NaN sample is replaced by the method's own
one-step prediction: the linear filters are fed ``x1 + h*x2`` in its place;
the backward difference gives ``x1 + h*x2`` and keeps x2; the tracking
filters (alpha-beta, Kalman) keep their model prediction
(``x + h*v + h^2/2*a``, ``v + h*a``) and skip the correction; ``zero``
holds x1. Infinite samples always raise.

Parameter limits
----------------
Besides each parameter's own range, a few combinations cannot be computed
accurately in float64 and are rejected at construction (ValueError naming
the parameters): Butterworth cutoffs within ``1e-9/h`` (order 1) or
``1e-5/h`` (orders >= 2) of 0 or of the Nyquist frequency; Savitzky-Golay
polynomial degrees too high for the window
(:meth:`SavitzkyGolayCausal.max_polyorder`); tracking filters with
``h`` outside [1e-150, 1e150] s; and a Kalman filter with
``q*h**5/r < 1e-60``. Irregular steps outside the range a method can use
raise ValueError naming the timestamps.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import POSITIVE, Range, check_real
from ..base import Differentiator
from ..kernels import baselines as KB
from ..kernels.sample import BAD_INF, BAD_NAN, BAD_OVERFLOW, BAD_STEP, OK
from ..space import Param, SearchSpace
from .design import (
    SG_GAIN_MAX,
    SG_MOMENT_TOL,
    butterworth_design,
    check_steady_state,
    closed_loop,
    kalman_ca_unit_gain,
    ramp_steady_state,
    scale_gain,
    sg_end_taps,
    sg_max_degree,
    sos_ramp_state,
)

__all__ = [
    "BackwardDifference", "ButterworthHighpass", "ButterworthLowpassDifference",
    "SavitzkyGolayCausal", "KalmanCA", "AlphaBeta", "Zero", "BASELINES",
]

_BIG = 1.7976931348623157e308
#: periods a tracking filter can use: h**2 and 1/h**2 then stay far from the float64 limits
_TRACKER_STEPS = Range(KB.H_MIN, KB.H_MAX)
#: a cutoff searched in cycles per sample, i.e. in Hz at h = 1 s (search_period_exponents scales it by 1/h; 0.45 is
#: 0.9 times the Nyquist frequency, and sihd.tuning.get_space keeps it below CUTOFF_MAX/h)
_CUTOFF = Param("cutoff", 1e-4, 0.45, log=True)
_PER_PERIOD = {"cutoff": -1}


# ============================================================ base classes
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
            f"{type(self).__name__} needs every step in {allowed} s"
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


# ============================================================ the baselines
class BackwardDifference(_Baseline):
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

    def _init_state(self, y0, x1, x2):
        c, v = self._ramp(y0, x1, x2)
        # the sample before the first one, on the ramp through x1 with slope x2
        return np.stack([c - v * self.h, v], axis=1)

    def _run(self, y, t, t_prev):
        self._check_state()
        n, m = y.shape
        out1 = np.empty((n, m))
        out2 = np.empty((n, m))
        s, k, j = KB.backward_difference(y, t, t_prev, self.h, self._st, self.nan_policy == "predict", out1, out2)
        if s != OK:
            self._raise(s, k, j, y)
        return out1, out2


class Zero(_Baseline):
    """The always-zero derivative estimate: ``x2 = 0``, ``x1(k) = y(k)``.

    The floor every differentiator must beat: its RMSE is the RMS of the
    reference derivative. With ``nan_policy="predict"`` a NaN sample holds
    x1. Parameters: ``h`` only (s, > 0; unused but kept for the interface).
    """

    method = "zero"
    label = "zero"

    def _init_state(self, y0, x1, x2):
        c, _ = self._ramp(y0, x1, None)
        return np.stack([c, np.zeros_like(c)], axis=1)

    def _run(self, y, t, t_prev):
        self._check_state()
        n, m = y.shape
        out1 = np.empty((n, m))
        out2 = np.empty((n, m))
        s, k, j = KB.zero(y, self._st, self.nan_policy == "predict", out1, out2)
        if s != OK:
            self._raise(s, k, j, y)
        return out1, out2


class ButterworthHighpass(_LinearFilter):
    """First-order Butterworth high-pass scaled by 2*pi*fc: the paper's baseline.

    Section VI compares SIHD with ``butter(1, fc, 'high')`` at fc = 100 Hz,
    its output scaled by ``2*pi*fc`` to read as a derivative: for
    frequencies well below fc, ``s/(s + wc) * wc ~ s``. The digital filter is
    :func:`scipy.signal.butter` (bilinear transform with prewarping, as
    Matlab's ``butter``) run by :func:`scipy.signal.lfilter`.

    Estimates: ``x2 = 2*pi*fc * HP(y)``; ``x1 = y - HP(y)``, which is the
    first-order Butterworth low-pass of y at the same cutoff (the two
    bilinear designs sum to 1), so that x2 is the derivative of x1's
    continuous-time prototype. On a ramp of slope v, x2 settles on
    ``v * (pi*fc*h) / tan(pi*fc*h)`` (the prewarped gain; 0.97 v at
    fc*h = 0.1), not exactly v.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    cutoff : float
        Cutoff frequency fc in Hz, ``1e-9 <= fc*h <= 0.5 - 1e-9`` (below
        the Nyquist frequency 1/(2h); nearer to 0 or to Nyquist the float64
        coefficients cannot realize the pole), and ``2*pi*fc`` finite.
        Default 100 (the paper).
    nan_policy : {"raise", "predict"}
        See the module's notes.
    """

    method = "butterworth_highpass"
    label = "Butterworth"
    search_space = SearchSpace((_CUTOFF,))
    search_period_exponents = _PER_PERIOD
    param_ranges = {"cutoff": POSITIVE}
    defaults = {"cutoff": 100.0}

    @property
    def coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """``(b, a)`` of the digital high-pass (:func:`scipy.signal.butter`, ``output="ba"``)."""
        return self._b.copy(), self._a.copy()

    def _setup(self):
        fc = self._params["cutoff"]
        self._b, self._a = butterworth_design(type(self).__name__, self.h, fc, 1, "high", "ba")
        self._wc = 2.0 * math.pi * fc
        if not math.isfinite(self._wc):
            raise ValueError(f"cutoff={fc!r} Hz is out of range: 2*pi*cutoff must be finite (cutoff <= "
                             f"{_BIG / (2.0 * math.pi):g} Hz)")
        check_steady_state(type(self).__name__, self.h, fc, lambda: ramp_steady_state(self._b, self._a, 1.0, 1.0))

    def _width(self):
        return 3

    def _init_state(self, y0, x1, x2):
        c, v = self._ramp(y0, x1, x2)
        zi, C, V = ramp_steady_state(self._b, self._a, c, v * self.h)
        # x1, x2 as they would be at the sample before the first one (n = -1)
        hp = C - V
        return np.stack([c - v * self.h - hp, self._wc * hp, zi[0]], axis=1)

    def _filter(self, y, st):
        from scipy.signal import lfilter

        hp, zf = lfilter(self._b, self._a, y, axis=0, zi=st[:, 2][np.newaxis, :])
        x1 = y - hp
        x2 = self._wc * hp
        new = np.stack([x1[-1], x2[-1], zf[0]], axis=1)
        return x1, x2, new


class ButterworthLowpassDifference(_LinearFilter):
    """Butterworth low-pass of chosen order, then a backward difference.

    ``x1 = LP(y)``, the Butterworth low-pass of order ``order`` and cutoff
    ``cutoff`` (:func:`scipy.signal.butter`, run as second-order sections by
    :func:`scipy.signal.sosfilt`, each section's numerator scaled to unit
    DC gain so that internal signals keep the size of y);
    ``x2(k) = (x1(k) - x1(k-1)) / h``. The
    derivative is delayed by the filter's group delay (about
    ``0.225*order/cutoff`` s at low frequency for small orders) plus h/2.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    order : int
        Filter order, 1 to 8. Default 2.
    cutoff : float
        Cutoff frequency in Hz, below the Nyquist frequency 1/(2h):
        ``m <= cutoff*h <= 0.5 - m`` with ``m = 1e-9`` for order 1 and
        ``1e-5`` for higher orders (nearer to 0 or to Nyquist the float64
        coefficients cannot realize the poles). Default 100.
    nan_policy : {"raise", "predict"}
        See the module's notes.
    """

    method = "butterworth_lowpass_difference"
    label = "Butterworth low-pass + difference"
    search_space = SearchSpace((Param("order", 1, 8, integer=True), _CUTOFF))
    search_period_exponents = _PER_PERIOD
    param_ranges = {"order": Range(1, 8, integer=True), "cutoff": POSITIVE}
    defaults = {"order": 2, "cutoff": 100.0}

    def _setup(self):
        fc = self._params["cutoff"]
        sos = butterworth_design(type(self).__name__, self.h, fc, int(self._params["order"]), "low", "sos")
        # unit DC gain in every section (scipy puts the whole gain, about (pi*cutoff*h)**order, in the
        # first one): internal signals stay of the size of y, which keeps tiny signals out of the
        # subnormal range, and the DC gain is 1 to rounding whatever the coefficients' rounding
        for sec in sos:
            sec[:3] *= math.fsum(sec[3:]) / math.fsum(sec[:3])
        self._sos = sos
        self._nsec = self._sos.shape[0]
        check_steady_state(type(self).__name__, self.h, fc, lambda: sos_ramp_state(self._sos, np.ones(1), np.ones(1)))

    def _width(self):
        return 2 + 2 * self._nsec

    def _init_state(self, y0, x1, x2):
        c, v = self._ramp(y0, x1, x2)
        zi, C, V = sos_ramp_state(self._sos, c, v * self.h)
        m = y0.shape[0]
        prev = C - V  # LP output at n = -1
        return np.concatenate([prev[:, None], (V / self.h)[:, None], zi.reshape(-1, m).T], axis=1)

    def _filter(self, y, st):
        from scipy.signal import sosfilt

        m = y.shape[1]
        zi = st[:, 2:].T.reshape(self._nsec, 2, m)
        x1, zf = sosfilt(self._sos, y, axis=0, zi=zi)
        x2 = np.empty_like(x1)
        x2[0] = (x1[0] - st[:, 0]) / self.h
        x2[1:] = (x1[1:] - x1[:-1]) / self.h
        new = np.concatenate([x1[-1][:, None], x2[-1][:, None], zf.reshape(-1, m).T], axis=1)
        return x1, x2, new


class SavitzkyGolayCausal(_LinearFilter):
    """Causal Savitzky-Golay: polynomial fit over a trailing window, at its end.

    At each sample, the least-squares polynomial of degree ``polyorder``
    through the last ``window`` samples ``y(k-window+1), ..., y(k)`` is
    evaluated at the newest one: ``x1(k)`` is its value and ``x2(k)`` its
    slope (unit/s). Both are FIR filters (the taps of
    :func:`scipy.signal.savgol_coeffs` with ``pos=window-1``, computed here
    by a well-conditioned fit: abscissae scaled to [-1, 1], Legendre basis,
    QR, see :func:`sg_end_taps`), run by a numba kernel over a trailing
    buffer of the last ``window - 1`` samples (each output is summed in a
    fixed order, which :func:`scipy.signal.lfilter` does not guarantee
    across block boundaries for FIR filters). Polynomials up to degree
    ``polyorder`` are reproduced exactly, up to rounding (so a ramp has the
    exact slope, no lag); the price is a large noise gain at the window's
    end. Blocks give the same result, bit for bit, as the whole record.

    Before the first sample the window is filled with the ramp
    ``x1 + x2*(t - t0)`` (defaults: the first sample, slope 0).

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    window : int
        Window length in samples, 2 to 100001. Default 11.
    polyorder : int
        Polynomial degree, ``1 <= polyorder <= max_polyorder(window)``
        (which is ``< window``). Default 2.
    nan_policy : {"raise", "predict"}
        See the module's notes.

    Raises
    ------
    ValueError
        If ``polyorder`` exceeds :meth:`max_polyorder` of ``window``.

    Notes
    -----
    The derivative taps at the window's end grow quickly with the degree
    (their noise gain, the sum of their absolute values, measured per unit
    of the half window). Beyond a gain of 1e6 float64 rounding no longer
    gives an accurate fit, so such degrees are rejected:
    ``max_polyorder(window)`` is ``window - 1`` up to window 20, then

    ======  ===  ===  ===  ===  ====  ====  =====  ======
    window   30  101  201  501  1001  2001  10001  100001
    max      24   45   61   91   121   160    281     303
    ======  ===  ===  ===  ===  ====  ====  =====  ======

    Within the limit, polynomials of degree <= polyorder are reproduced to
    about 1e-10 (value and slope, relative to the signal's size).
    """

    method = "savitzky_golay_causal"
    label = "causal Savitzky-Golay"
    search_space = SearchSpace((Param("window", 3, 400, log=True, integer=True), Param("polyorder", 1, 4, integer=True)))
    param_ranges = {"window": Range(2, 100001, integer=True), "polyorder": Range(1, 100000, integer=True)}
    defaults = {"window": 11, "polyorder": 2}

    @staticmethod
    def max_polyorder(window) -> int:
        """The highest ``polyorder`` accepted with this ``window`` (see the class notes).

        Parameters
        ----------
        window : int
            Window length in samples, 2 to 100001.

        Returns
        -------
        int
            The largest degree whose end-point derivative taps, and those of
            every lower degree, have a noise gain of at most 1e6 (per unit of
            the half window); at most ``window - 1``.
        """
        w = check_real("window", window, SavitzkyGolayCausal.param_ranges["window"])
        return sg_max_degree(w, w - 1)

    def _setup(self):
        w = int(self._params["window"])
        p = int(self._params["polyorder"])
        if not p < w:
            raise ValueError(
                f"polyorder={p} is out of range: savitzky_golay_causal needs 1 <= polyorder < window={w}"
            )
        top = sg_max_degree(w, p)
        if top < p:
            raise ValueError(
                f"polyorder={p} is out of range for window={w}: savitzky_golay_causal needs "
                f"1 <= polyorder <= {top} at window={w} (a higher degree gives end-point derivative taps with "
                f"a noise gain above {SG_GAIN_MAX:g}, too large to fit accurately in float64; "
                "see SavitzkyGolayCausal.max_polyorder)"
            )
        self._w = w
        # b[i] multiplies y(k - i); b1 is the derivative per sample (the kernel divides by h)
        self._b0, self._b1, err = sg_end_taps(w, p)
        if not err <= SG_MOMENT_TOL:
            raise ValueError(
                f"window={w}, polyorder={p}: the least-squares taps reproduce polynomials of degree <= {p} only "
                f"to a relative error of {err:.3g} (> {SG_MOMENT_TOL:g}); use a lower polyorder"
            )

    def _width(self):
        return 2 + self._w - 1

    def _init_state(self, y0, x1, x2):
        c, v = self._ramp(y0, x1, x2)
        lags = np.arange(-(self._w - 1), 0, dtype=np.float64)  # the w-1 past samples, oldest first
        hist = c[:, None] + (v * self.h)[:, None] * lags[None, :]
        # polynomials of degree >= 1 are reproduced exactly: at n = -1 the estimates are the ramp's
        return np.concatenate([(c - v * self.h)[:, None], v[:, None], hist], axis=1)

    def _filter(self, y, st):
        n, m = y.shape
        x1 = np.empty((n, m))
        x2 = np.empty((n, m))
        new = st.copy()
        KB.fir_pair(y, self._b0, self._b1, self.h, new, x1, x2)
        return x1, x2, new


class _Tracker(_Baseline):
    """State (x, v, a) per channel run by :func:`KB.alpha_beta_gamma`."""

    def _width(self):
        return 3

    def _check_h(self):
        if not _TRACKER_STEPS.contains(self.h):
            raise ValueError(
                f"h={self.h!r} is out of range: {type(self).__name__} needs h in {_TRACKER_STEPS} s "
                "(its recursion uses h**2 and 1/h**2, which must stay far from the float64 limits)"
            )

    def _gains(self) -> tuple[float, float, float]:
        raise NotImplementedError

    def _init_state(self, y0, x1, x2):
        c, v = self._ramp(y0, x1, x2)
        # state before the first sample, so that the prediction lands on x1
        return np.stack([c - v * self.h, v, np.zeros_like(c)], axis=1)

    def _run(self, y, t, t_prev):
        self._check_state()
        n, m = y.shape
        out1 = np.empty((n, m))
        out2 = np.empty((n, m))
        ga, gb, gg = self._g
        s, k, j = KB.alpha_beta_gamma(y, t, t_prev, self.h, ga, gb, gg, self._st, self.nan_policy == "predict", out1, out2)
        if s == BAD_STEP:
            self._raise_step(k, t, t_prev, _TRACKER_STEPS)
        if s != OK:
            self._raise(s, k, j, y)
        return out1, out2



class AlphaBeta(_Tracker):
    """Alpha-beta(-gamma) tracking filter.

    Predict with a constant-velocity (gamma = 0) or constant-acceleration
    model, then correct with the residual ``r = y(k) - x_pred``::

        x <- x_pred + alpha*r;   v <- v_pred + beta*r/h;   a <- a_pred + 2*gamma*r/h^2

    ``x1`` is the filtered position x, ``x2`` the velocity v. With gamma = 0
    the acceleration stays 0 (the alpha-beta filter). Irregular timestamps
    use ``h_k = t(k) - t(k-1)`` in the prediction and in the corrections.

    Parameters
    ----------
    h : float
        Sampling period in seconds, in [1e-150, 1e150] (the recursion uses
        ``h**2`` and ``1/h**2``). Irregular steps must lie in the same range.
    alpha : float
        Position gain, in (0, 2). Default 0.5.
    beta : float
        Velocity gain, in (0, 4). Default 0.1.
    gamma : float
        Acceleration gain, in [0, 4). Default 0 (alpha-beta filter).
    nan_policy : {"raise", "predict"}
        "predict": a NaN sample keeps the prediction (no correction).

    Raises
    ------
    ValueError
        If the gains make the filter unstable (a closed-loop eigenvalue of
        modulus >= 1 in float64; for gamma = 0 stability is ``0 < alpha``,
        ``0 < beta``, ``2*alpha + beta < 4``), if ``h`` is outside
        [1e-150, 1e150], or (from :meth:`process`) if an irregular step is.
    """

    method = "alpha_beta"
    label = "alpha-beta"
    search_space = SearchSpace((Param("alpha", 1e-4, 1.5, log=True), Param("beta", 1e-8, 1.0, log=True)), {"gamma": 0.0})
    param_ranges = {
        "alpha": Range(0.0, 2.0, lo_closed=False, hi_closed=False),
        "beta": Range(0.0, 4.0, lo_closed=False, hi_closed=False),
        "gamma": Range(0.0, 4.0, hi_closed=False),
    }
    defaults = {"alpha": 0.5, "beta": 0.1, "gamma": 0.0}

    def _setup(self):
        self._check_h()
        p = self._params
        self._g = (p["alpha"], p["beta"], p["gamma"])
        A = closed_loop(*self._g, 1.0)
        if p["gamma"] == 0.0:
            A = A[:2, :2]  # the acceleration is not estimated
        rho = float(np.max(np.abs(np.linalg.eigvals(A))))
        if not rho < 1.0:
            raise ValueError(
                f"alpha={p['alpha']!r}, beta={p['beta']!r}, gamma={p['gamma']!r} make the alpha-beta filter "
                f"unstable (closed-loop spectral radius {rho:.6g} >= 1 in float64, which also rejects gains so "
                "small that the radius rounds to 1); for gamma = 0 it needs 2*alpha + beta < 4"
            )


class KalmanCA(_Tracker):
    """Steady-state Kalman filter of a constant-acceleration (white-jerk) model.

    Model (see :func:`kalman_ca_gain`): state (x, v, a), jerk a white noise
    of spectral density ``q`` (unit^2/s^5), measurement noise variance ``r``
    (unit^2). The gain ``K`` is that of the stationary filter, from the
    discrete algebraic Riccati equation of the model rescaled to unit period,
    solved by doubling (:func:`kalman_ca_gain`);
    the recursion is ``x_pred = F x``, ``x = x_pred + K (y(k) - x_pred[0])``.
    ``x1`` is the filtered position, ``x2`` the filtered velocity. Only the
    ratio q/r matters; in fact the filter depends on ``q*h**5/r`` alone. The
    gain depends on h, so sampling must be regular
    (``supports_irregular = False``).

    Parameters
    ----------
    h : float
        Sampling period in seconds, in [1e-150, 1e150] (the recursion uses
        ``h**2`` and ``1/h**2``).
    q : float
        Jerk spectral density, > 0. Default 1.
    r : float
        Measurement noise variance, > 0. Default 1.
    nan_policy : {"raise", "predict"}
        "predict": a NaN sample keeps the prediction (no update).

    Raises
    ------
    ValueError
        If ``h`` is out of range, or if ``q*h**5/r < 1e-60``: the gain K0
        (about ``2*(q*h**5/r)**(1/6)``) is then below 2e-10, too small for
        the filter's corrections to survive float64 rounding (its time
        constant would exceed 5e9 samples). For ``q*h**5/r >= 1e30`` the
        gain is its limit for ``r -> 0`` (equal to float64 precision).
    """

    method = "kalman_ca"
    label = "Kalman (constant acceleration)"
    #: q*h**5/r is what the filter depends on: searched over [1e-24, 1e6] (gain K0 from about 2e-4, a time
    #: constant of 5e3 samples, to the r -> 0 limit), in the unit of the signal squared via r = 1
    search_space = SearchSpace((Param("q", 1e-24, 1e6, log=True),), {"r": 1.0})
    search_period_exponents = {"q": -5}
    supports_irregular = False
    param_ranges = {"q": POSITIVE, "r": POSITIVE}
    defaults = {"q": 1.0, "r": 1.0}

    def _setup(self):
        self._check_h()
        p = self._params
        g = kalman_ca_unit_gain(self.h, p["q"], p["r"])
        self.gain = scale_gain(g, self.h)
        self._g = (float(g[0]), float(g[1]), float(g[2]) / 2.0)


BASELINES = (
    BackwardDifference, ButterworthHighpass, ButterworthLowpassDifference, SavitzkyGolayCausal,
    KalmanCA, AlphaBeta, Zero,
)

