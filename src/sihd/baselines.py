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
Savitzky-Golay taps come from :func:`scipy.signal.savgol_coeffs`. The
per-sample recursions that are not run by scipy (the tracking filters, the
backward difference with its NaN and timestamp handling, the two
Savitzky-Golay FIR sums, the zero estimator) are numba kernels of this
module.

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
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ._validation import POSITIVE, Range
from .base import Differentiator
from .kernels.driver import _period

__all__ = [
    "BackwardDifference", "ButterworthHighpass", "ButterworthLowpassDifference",
    "SavitzkyGolayCausal", "KalmanCA", "AlphaBeta", "Zero", "BASELINES",
    "ramp_steady_state", "kalman_ca_gain", "steady_state_gain",
]

_OK, _BAD_NAN, _BAD_INF, _BAD_OVERFLOW = 0, 1, 2, 3
_BIG = 1.7976931348623157e308
_NO_TIMES = np.empty(0, dtype=np.float64)


# ============================================================== numba kernels
@nb.njit(cache=True, nogil=True)
def _bd_kernel(y, t, t_prev, h, st, predict, out1, out2):
    """Backward difference over a block; ``st`` (m, 2) = (last value, last slope).

    ``x2(k) = (y(k) - x1(k-1)) / h_k`` and ``x1(k) = y(k)``; ``h_k`` is the
    nominal ``h`` or, when ``t`` is not empty, ``t[k] - t[k-1]``. A NaN with
    ``predict`` gives ``x1 <- x1 + h_k*x2``, x2 held. Returns
    ``(status, k, j)``; ``st`` is updated only on success.
    """
    n, m = y.shape
    irregular = t.shape[0] > 0
    w = st.copy()
    for k in range(n):
        hk = _period(k, t, t_prev, h) if irregular else h
        for j in range(m):
            yk = y[k, j]
            if abs(yk) <= _BIG:
                x2 = (yk - w[j, 0]) / hk
                x1 = yk
            elif yk != yk and predict:
                x2 = w[j, 1]
                x1 = w[j, 0] + hk * x2
            elif yk != yk:
                return _BAD_NAN, k, j
            else:
                return _BAD_INF, k, j
            if not (abs(x1) <= _BIG and abs(x2) <= _BIG):
                return _BAD_OVERFLOW, k, j
            w[j, 0] = x1
            w[j, 1] = x2
            out1[k, j] = x1
            out2[k, j] = x2
    st[:, :] = w
    return _OK, -1, -1


@nb.njit(cache=True, nogil=True)
def _abg_kernel(y, t, t_prev, h, ga, gb, gg, st, predict, out1, out2):
    """Alpha-beta-gamma filter over a block; ``st`` (m, 3) = (x, v, a) per channel.

    Per sample, with period ``h_k`` (``h``, or ``t[k] - t[k-1]`` when ``t`` is
    not empty)::

        prediction  xp = x + h_k*v + h_k^2/2*a,  vp = v + h_k*a,  ap = a
        residual    r  = y(k) - xp
        correction  x = xp + ga*r,  v = vp + gb*r/h_k,  a = ap + 2*gg*r/h_k^2

    A NaN with ``predict`` keeps the prediction. The steady-state Kalman
    filter of a constant-acceleration model is this filter with
    ``(ga, gb, gg) = (K0, K1*h, K2*h^2/2)``.
    """
    n, m = y.shape
    irregular = t.shape[0] > 0
    w = st.copy()
    for k in range(n):
        hk = _period(k, t, t_prev, h) if irregular else h
        cb = gb / hk
        cg = 2.0 * gg / (hk * hk)
        for j in range(m):
            yk = y[k, j]
            x = w[j, 0]
            v = w[j, 1]
            a = w[j, 2]
            xp = x + hk * v + 0.5 * hk * hk * a
            vp = v + hk * a
            if abs(yk) <= _BIG:
                r = yk - xp
                x = xp + ga * r
                v = vp + cb * r
                a = a + cg * r
            elif yk != yk and predict:
                x = xp
                v = vp
            elif yk != yk:
                return _BAD_NAN, k, j
            else:
                return _BAD_INF, k, j
            if not (abs(x) <= _BIG and abs(v) <= _BIG and abs(a) <= _BIG):
                return _BAD_OVERFLOW, k, j
            w[j, 0] = x
            w[j, 1] = v
            w[j, 2] = a
            out1[k, j] = x
            out2[k, j] = v
    st[:, :] = w
    return _OK, -1, -1


@nb.njit(cache=True, nogil=True)
def _fir2_kernel(y, b0, b1, st, out1, out2):
    """Two FIR filters sharing one input; ``st`` (m, 2 + w - 1) = (x1, x2, history).

    ``out1[k] = sum_i b0[i]*y(k - i)`` and likewise ``out2`` with ``b1``;
    the history holds the last ``w - 1`` inputs, oldest first. Finite input
    only (the caller handles NaN). Updates ``st`` in place.
    """
    n, m = y.shape
    w = b0.shape[0]
    for k in range(n):
        for j in range(m):
            yk = y[k, j]
            s0 = b0[0] * yk
            s1 = b1[0] * yk
            for i in range(1, w):
                v = st[j, 2 + w - 1 - i]
                s0 += b0[i] * v
                s1 += b1[i] * v
            for i in range(2, 2 + w - 2):
                st[j, i] = st[j, i + 1]
            if w > 1:
                st[j, 2 + w - 2] = yk
            st[j, 0] = s0
            st[j, 1] = s1
            out1[k, j] = s0
            out2[k, j] = s1


@nb.njit(cache=True, nogil=True)
def _zero_kernel(y, st, predict, out1, out2):
    """The zero estimator: x1 = y(k) (held over NaN with ``predict``), x2 = 0."""
    n, m = y.shape
    w = st.copy()
    for k in range(n):
        for j in range(m):
            yk = y[k, j]
            if abs(yk) <= _BIG:
                w[j, 0] = yk
            elif yk != yk and not predict:
                return _BAD_NAN, k, j
            elif yk == yk:
                return _BAD_INF, k, j
            w[j, 1] = 0.0
            out1[k, j] = w[j, 0]
            out2[k, j] = 0.0
    st[:, :] = w
    return _OK, -1, -1


# ============================================================ linear helpers
def ramp_steady_state(b, a, c, v):
    """Steady state of a direct-form-II-transposed filter driven by a ramp.

    For the input ``u[n] = c + v*n`` (all n, the first processed sample being
    ``n = 0``) a stable filter ``b/a`` settles on a state affine in n. This
    returns the state ``zi`` before sample 0, in the convention of
    :func:`scipy.signal.lfilter`, and the output's intercept and slope
    ``(C, V)`` (``out[n] = C + V*n``). With ``v = 0`` the state is
    ``scipy.signal.lfilter_zi(b, a) * c``.

    Parameters
    ----------
    b, a : array_like, 1-D
        Numerator and denominator, ``a[0] != 0``.
    c, v : float or ndarray (m,)
        Intercept and slope per sample of the ramp (per channel).

    Returns
    -------
    zi : ndarray, shape (N, ...) with N = max(len(a), len(b)) - 1
    C, V : float or ndarray
    """
    b = np.atleast_1d(np.asarray(b, dtype=np.float64))
    a = np.atleast_1d(np.asarray(a, dtype=np.float64))
    b = b / a[0]
    a = a / a[0]
    nn = max(a.size, b.size)
    b = np.pad(b, (0, nn - b.size))
    a = np.pad(a, (0, nn - a.size))
    N = nn - 1
    c = np.asarray(c, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    if N == 0:
        return np.zeros((0,) + c.shape), b[0] * c, b[0] * v
    # z_i[n] = P_i + Q_i*n; out[n] = b0*u[n] + z_0[n]; z_i[n+1] = b_{i+1}u - a_{i+1}out + z_{i+1}[n]
    # coefficients of n:  Q_i + a_{i+1} Q_0 - Q_{i+1} = (b_{i+1} - a_{i+1} b0) v
    # constants:          P_i + a_{i+1} P_0 - P_{i+1} = (b_{i+1} - a_{i+1} b0) c - Q_i
    M = np.eye(N)
    M[:, 0] += a[1:]
    M[np.arange(N - 1), np.arange(1, N)] -= 1.0
    d = b[1:] - a[1:] * b[0]
    # unit solutions, then combined elementwise (so every channel gets the same arithmetic)
    q1 = np.linalg.solve(M, d)        # Q for v = 1
    pc = np.linalg.solve(M, d)        # P for c = 1, v = 0
    pv = np.linalg.solve(M, -q1)      # P for c = 0, v = 1
    ex = (slice(None),) + (np.newaxis,) * c.ndim
    Q = q1[ex] * v
    P = pc[ex] * c + pv[ex] * v
    return P, b[0] * c + P[0], b[0] * v + Q[0]


def _sos_ramp_state(sos, c, v):
    """:func:`ramp_steady_state` for a cascade of second-order sections.

    Returns ``zi`` of shape (sections, 2, m) for :func:`scipy.signal.sosfilt`
    and the output's intercept and slope per channel.
    """
    zs = []
    for sec in sos:
        zi, c, v = ramp_steady_state(sec[:3], sec[3:], c, v)
        zs.append(zi)
    return np.stack(zs), c, v


def steady_state_gain(F, H, Q, R):
    """Steady-state Kalman gain of ``x(k+1) = F x(k) + w``, ``y(k) = H x(k) + n``.

    Solves the discrete algebraic Riccati equation for the prior covariance
    ``P`` with :func:`scipy.linalg.solve_discrete_are` and returns
    ``K = P H^T (H P H^T + R)^-1`` (state update ``x <- x + K (y - H x)``).

    Parameters
    ----------
    F : ndarray (d, d)
    H : ndarray (1, d)
    Q : ndarray (d, d), process noise covariance
    R : ndarray (1, 1), measurement noise variance

    Returns
    -------
    ndarray (d,)
    """
    from scipy.linalg import solve_discrete_are

    P = solve_discrete_are(F.T, H.T, Q, R)
    S = H @ P @ H.T + R
    return (P @ H.T @ np.linalg.inv(S)).ravel()


def _ca_model(h, q):
    F = np.array([[1.0, h, 0.5 * h * h], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
    Q = q * np.array(
        [
            [h**5 / 20.0, h**4 / 8.0, h**3 / 6.0],
            [h**4 / 8.0, h**3 / 3.0, h**2 / 2.0],
            [h**3 / 6.0, h**2 / 2.0, h],
        ]
    )
    return F, np.array([[1.0, 0.0, 0.0]]), Q


def kalman_ca_gain(h, q, r):
    """Steady-state gain of the constant-acceleration (white-jerk) Kalman filter.

    Model: state (x, v, a), ``F = [[1, h, h^2/2], [0, 1, h], [0, 0, 1]]``,
    jerk a continuous white noise of spectral density ``q`` (unit^2/s^5),
    discretized exactly: ``Q = q*[[h^5/20, h^4/8, h^3/6], [h^4/8, h^3/3,
    h^2/2], [h^3/6, h^2/2, h]]``; measurement ``y = x + n`` with variance
    ``r`` (unit^2).

    Returns
    -------
    ndarray (3,)
        ``K`` such that the filtered state is ``x_pred + K*(y - x_pred[0])``.
    """
    F, H, Q = _ca_model(h, q)
    return steady_state_gain(F, H, Q, np.array([[r]]))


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
        if status == _BAD_OVERFLOW:
            raise OverflowError(
                f"the estimate of {type(self).__name__} overflowed at sample {k} (channel {j})"
            )
        value = y[k, j]
        if status == _BAD_NAN:
            raise ValueError(f"{where}={value!r} is NaN; pass nan_policy='predict' to treat NaN samples as missing")
        raise ValueError(f"{where}={value!r} is infinite; infinite samples are always rejected")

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
        if finite.all():
            x1, x2, st = self._filter(y, self._st)
        else:
            bad = np.argwhere(~finite) if self.nan_policy == "raise" else np.argwhere(np.isinf(y))
            if bad.size:
                k, j = bad[0]
                self._raise(_BAD_NAN if np.isnan(y[k, j]) else _BAD_INF, k, j, y)
            x1, x2, st = self._with_gaps(y, finite)
        ok = np.isfinite(x1) & np.isfinite(x2)
        if not ok.all():
            k, j = np.argwhere(~ok)[0]
            self._raise(_BAD_OVERFLOW, k, j, y)
        if not np.all(np.isfinite(st)):
            self._raise(_BAD_OVERFLOW, y.shape[0] - 1, 0, y)
        self._st[...] = st  # in place: the base class keeps views of the state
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
            e1, e2 = self._estimates(st)
            row[0, miss] = (e1 + self.h * e2)[miss]
            a, b, st = self._filter(row, st)
            x1[k:k + 1], x2[k:k + 1] = a, b
            k0 = k + 1
        if k0 < n:
            a, b, st = self._filter(y[k0:], st)
            x1[k0:], x2[k0:] = a, b
        return x1, x2, st


def _check_cutoff(cls, h, cutoff):
    nyq = 0.5 / h
    if not cutoff < nyq:
        raise ValueError(
            f"cutoff={cutoff!r} Hz is out of range for h={h!r} s: {cls.__name__} needs "
            f"0 < cutoff < 1/(2h) = {nyq:g} Hz (the Nyquist frequency)"
        )


# ============================================================ the baselines
class BackwardDifference(_Baseline):
    """Backward difference: ``x2(k) = (y(k) - y(k-1)) / h``, ``x1(k) = y(k)``.

    The first sample is differenced against ``x1 - h*x2`` with ``x1``,
    ``x2`` of :meth:`reset` (default: the first sample and 0, so
    ``x2(0) = 0``). It is also the
    derivative estimate of SIHD-2 with theta1 = theta2 = 0 inside SD
    (NOTES.md). Irregular timestamps use ``t(k) - t(k-1)``.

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

    def _init_state(self, y0, x1, x2):
        c, v = self._ramp(y0, x1, x2)
        # the sample before the first one, on the ramp through x1 with slope x2
        return np.stack([c - v * self.h, v], axis=1)

    def _run(self, y, t, t_prev):
        self._check_state()
        n, m = y.shape
        out1 = np.empty((n, m))
        out2 = np.empty((n, m))
        s, k, j = _bd_kernel(y, t, t_prev, self.h, self._st, self.nan_policy == "predict", out1, out2)
        if s != _OK:
            self._raise(s, k, j, y)
        return out1, out2


class Zero(_Baseline):
    """The always-zero derivative estimate: ``x2 = 0``, ``x1(k) = y(k)``.

    The floor every differentiator must beat: its RMSE is the RMS of the
    reference derivative. With ``nan_policy="predict"`` a NaN sample holds
    x1. Parameters: ``h`` only (s, > 0; unused but kept for the interface).
    """

    method = "zero"

    def _init_state(self, y0, x1, x2):
        c, _ = self._ramp(y0, x1, None)
        return np.stack([c, np.zeros_like(c)], axis=1)

    def _run(self, y, t, t_prev):
        self._check_state()
        n, m = y.shape
        out1 = np.empty((n, m))
        out2 = np.empty((n, m))
        s, k, j = _zero_kernel(y, self._st, self.nan_policy == "predict", out1, out2)
        if s != _OK:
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
        Cutoff frequency fc in Hz, 0 < fc < 1/(2h). Default 100 (the paper).
    nan_policy : {"raise", "predict"}
        See the module's notes.
    """

    method = "butterworth_highpass"
    param_ranges = {"cutoff": POSITIVE}
    defaults = {"cutoff": 100.0}

    def _setup(self):
        from scipy.signal import butter

        fc = self._params["cutoff"]
        _check_cutoff(type(self), self.h, fc)
        self._b, self._a = butter(1, fc, btype="high", fs=1.0 / self.h)
        self._wc = 2.0 * math.pi * fc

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
    :func:`scipy.signal.sosfilt`); ``x2(k) = (x1(k) - x1(k-1)) / h``. The
    derivative is delayed by the filter's group delay (about
    ``0.225*order/cutoff`` s at low frequency for small orders) plus h/2.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    order : int
        Filter order, 1 to 8. Default 2.
    cutoff : float
        Cutoff frequency in Hz, 0 < cutoff < 1/(2h). Default 100.
    nan_policy : {"raise", "predict"}
        See the module's notes.
    """

    method = "butterworth_lowpass_difference"
    param_ranges = {"order": Range(1, 8, integer=True), "cutoff": POSITIVE}
    defaults = {"order": 2, "cutoff": 100.0}

    def _setup(self):
        from scipy.signal import butter

        fc = self._params["cutoff"]
        _check_cutoff(type(self), self.h, fc)
        self._sos = butter(int(self._params["order"]), fc, btype="low", fs=1.0 / self.h, output="sos")
        self._nsec = self._sos.shape[0]

    def _width(self):
        return 2 + 2 * self._nsec

    def _init_state(self, y0, x1, x2):
        c, v = self._ramp(y0, x1, x2)
        zi, C, V = _sos_ramp_state(self._sos, c, v * self.h)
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
    slope (unit/s). Both are FIR filters whose taps are
    :func:`scipy.signal.savgol_coeffs` with ``pos=window-1``, run by a numba
    kernel over a trailing buffer of the last ``window - 1`` samples (each
    output is summed in a fixed order, which :func:`scipy.signal.lfilter`
    does not guarantee across block boundaries for FIR filters). Polynomials up to degree ``polyorder`` are
    reproduced exactly (so a ramp has the exact slope, no lag); the price is
    a large noise gain at the window's end. Blocks give the same result,
    bit for bit, as the whole record.

    Before the first sample the window is filled with the ramp
    ``x1 + x2*(t - t0)`` (defaults: the first sample, slope 0).

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    window : int
        Window length in samples, 2 to 100001. Default 11.
    polyorder : int
        Polynomial degree, 1 <= polyorder < window. Default 2.
    nan_policy : {"raise", "predict"}
        See the module's notes.
    """

    method = "savitzky_golay_causal"
    param_ranges = {"window": Range(2, 100001, integer=True), "polyorder": Range(1, 100000, integer=True)}
    defaults = {"window": 11, "polyorder": 2}

    def _setup(self):
        from scipy.signal import savgol_coeffs

        w = int(self._params["window"])
        p = int(self._params["polyorder"])
        if not p < w:
            raise ValueError(
                f"polyorder={p} is out of range: savitzky_golay_causal needs 1 <= polyorder < window={w}"
            )
        self._w = w
        # use="conv" gives filter taps: b[i] multiplies y(k - i)
        self._b0 = savgol_coeffs(w, p, deriv=0, pos=w - 1, use="conv")
        self._b1 = savgol_coeffs(w, p, deriv=1, delta=self.h, pos=w - 1, use="conv")

    def _width(self):
        return 2 + self._w - 1

    def _init_state(self, y0, x1, x2):
        c, v = self._ramp(y0, x1, x2)
        lags = np.arange(-(self._w - 1), 0) * self.h  # times of the w-1 past samples, oldest first
        hist = c[:, None] + v[:, None] * lags[None, :]
        # polynomials of degree >= 1 are reproduced exactly: at n = -1 the estimates are the ramp's
        return np.concatenate([(c - v * self.h)[:, None], v[:, None], hist], axis=1)

    def _filter(self, y, st):
        n, m = y.shape
        x1 = np.empty((n, m))
        x2 = np.empty((n, m))
        new = st.copy()
        _fir2_kernel(y, self._b0, self._b1, new, x1, x2)
        return x1, x2, new


class _Tracker(_Baseline):
    """State (x, v, a) per channel run by :func:`_abg_kernel`."""

    def _width(self):
        return 3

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
        s, k, j = _abg_kernel(y, t, t_prev, self.h, ga, gb, gg, self._st, self.nan_policy == "predict", out1, out2)
        if s != _OK:
            self._raise(s, k, j, y)
        return out1, out2


def _closed_loop(ga, gb, gg, h):
    """The matrix of the noise-free error recursion of the alpha-beta-gamma filter."""
    F = np.array([[1.0, h, 0.5 * h * h], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
    K = np.array([[ga], [gb / h], [2.0 * gg / (h * h)]])
    Hm = np.array([[1.0, 0.0, 0.0]])
    return (np.eye(3) - K @ Hm) @ F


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
        Sampling period in seconds, > 0.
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
        modulus >= 1; for gamma = 0 stability is ``0 < alpha``,
        ``0 < beta``, ``2*alpha + beta < 4``).
    """

    method = "alpha_beta"
    param_ranges = {
        "alpha": Range(0.0, 2.0, lo_closed=False, hi_closed=False),
        "beta": Range(0.0, 4.0, lo_closed=False, hi_closed=False),
        "gamma": Range(0.0, 4.0, hi_closed=False),
    }
    defaults = {"alpha": 0.5, "beta": 0.1, "gamma": 0.0}

    def _setup(self):
        p = self._params
        self._g = (p["alpha"], p["beta"], p["gamma"])
        A = _closed_loop(*self._g, 1.0)
        if p["gamma"] == 0.0:
            A = A[:2, :2]  # the acceleration is not estimated
        rho = float(np.max(np.abs(np.linalg.eigvals(A))))
        if not rho < 1.0:
            raise ValueError(
                f"alpha={p['alpha']!r}, beta={p['beta']!r}, gamma={p['gamma']!r} make the alpha-beta filter "
                f"unstable (closed-loop spectral radius {rho:.6g} >= 1); for gamma = 0 it needs "
                "2*alpha + beta < 4"
            )


class KalmanCA(_Tracker):
    """Steady-state Kalman filter of a constant-acceleration (white-jerk) model.

    Model (see :func:`kalman_ca_gain`): state (x, v, a), jerk a white noise
    of spectral density ``q`` (unit^2/s^5), measurement noise variance ``r``
    (unit^2). The gain ``K`` is that of the stationary filter, from the
    discrete algebraic Riccati equation (:func:`scipy.linalg.solve_discrete_are`);
    the recursion is ``x_pred = F x``, ``x = x_pred + K (y(k) - x_pred[0])``.
    ``x1`` is the filtered position, ``x2`` the filtered velocity. Only the
    ratio q/r matters. The gain depends on h, so sampling must be regular
    (``supports_irregular = False``).

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    q : float
        Jerk spectral density, > 0. Default 1.
    r : float
        Measurement noise variance, > 0. Default 1.
    nan_policy : {"raise", "predict"}
        "predict": a NaN sample keeps the prediction (no update).
    """

    method = "kalman_ca"
    supports_irregular = False
    param_ranges = {"q": POSITIVE, "r": POSITIVE}
    defaults = {"q": 1.0, "r": 1.0}

    def _setup(self):
        p = self._params
        try:
            K = kalman_ca_gain(self.h, p["q"], p["r"])
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise ValueError(
                f"no steady-state Kalman gain for h={self.h!r}, q={p['q']!r}, r={p['r']!r} "
                f"(q/r too extreme for the Riccati solver: {exc})"
            ) from None
        if not np.all(np.isfinite(K)):
            raise ValueError(f"the Kalman gain for h={self.h!r}, q={p['q']!r}, r={p['r']!r} is not finite")
        self.gain = K
        self._g = (float(K[0]), float(K[1] * self.h), float(K[2] * self.h * self.h / 2.0))


BASELINES = (
    BackwardDifference, ButterworthHighpass, ButterworthLowpassDifference, SavitzkyGolayCausal,
    KalmanCA, AlphaBeta, Zero,
)


def _register():
    from .methods import register

    for cls in BASELINES:
        register(cls)


_register()
