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
Savitzky-Golay taps are a least-squares fit computed here, with the
abscissae scaled to [-1, 1], a Legendre basis and a QR factorisation. The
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

import numba as nb
import numpy as np

from ._validation import POSITIVE, Range, check_real
from .base import Differentiator
from .kernels.cachekey import KEY
from .kernels.driver import _period

__all__ = [
    "BackwardDifference", "ButterworthHighpass", "ButterworthLowpassDifference",
    "SavitzkyGolayCausal", "KalmanCA", "AlphaBeta", "Zero", "BASELINES",
    "ramp_steady_state", "kalman_ca_gain", "steady_state_gain",
]

_OK, _BAD_NAN, _BAD_INF, _BAD_OVERFLOW, _BAD_STEP = 0, 1, 2, 3, 4
_BIG = 1.7976931348623157e308
#: periods a tracking filter can use: h**2 and 1/h**2 then stay far from the float64 limits
_H_MIN, _H_MAX = 1e-150, 1e150
_TRACKER_STEPS = Range(_H_MIN, _H_MAX)
_NO_TIMES = np.empty(0, dtype=np.float64)


# ============================================================== numba kernels
def _period_kernels(key):
    """The kernels that inline :func:`sihd.kernels.driver._period`, made here
    so that they close over ``key``, the cache key of :mod:`sihd.kernels.cachekey`."""

    @nb.njit(cache=True, nogil=True)
    def _bd_kernel(y, t, t_prev, h, st, predict, out1, out2):
        """Backward difference over a block; ``st`` (m, 2) = (last value, last slope).

        ``x2(k) = (y(k) - x1(k-1)) / h_k`` and ``x1(k) = y(k)``; ``h_k`` is the
        nominal ``h`` or, when ``t`` is not empty, ``t[k] - t[k-1]``. A NaN with
        ``predict`` gives ``x1 <- x1 + h_k*x2``, x2 held. Returns
        ``(status, k, j)``; ``st`` is updated only on success. (Every ``h_k`` is
        finite: timestamps whose difference overflows are refused before, by
        :func:`sihd._validation.as_times` and :meth:`Differentiator.process`.)
        """
        key  # the source key, hashed into numba's cache index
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
        ``(ga, gb, gg) = (K0, K1*h, K2*h^2/2)``. A step ``h_k`` outside
        [_H_MIN, _H_MAX] returns ``(_BAD_STEP, k, -1)``.
        """
        key  # the source key, hashed into numba's cache index
        n, m = y.shape
        irregular = t.shape[0] > 0
        w = st.copy()
        for k in range(n):
            hk = _period(k, t, t_prev, h) if irregular else h
            if not (_H_MIN <= hk <= _H_MAX):
                return _BAD_STEP, k, -1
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

    return _bd_kernel, _abg_kernel


_bd_kernel, _abg_kernel = _period_kernels(KEY)


@nb.njit(cache=True, nogil=True)
def _fir2_kernel(y, b0, b1, h, st, out1, out2):
    """Two FIR filters sharing one input; ``st`` (m, 2 + w - 1) = (x1, x2, history).

    ``out1[k] = sum_i b0[i]*y(k - i)`` and ``out2[k] = (sum_i b1[i]*y(k - i)) / h``
    (``b1`` is a derivative per sample; dividing by ``h`` last keeps it
    independent of the size of ``h``); the history holds the last ``w - 1``
    inputs, oldest first. Finite input only (the caller handles NaN).
    Updates ``st`` in place.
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
            s1 = s1 / h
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


#: below this value of q*h**5/r the gain K0 (about 2*(q*h**5/r)**(1/6)) falls under 2e-10: the filter's
#: corrections would no longer survive float64 rounding (and its time constant exceeds 5e9 samples)
_KCA_RATIO_MIN = 1e-60
#: above this value of q*h**5/r the gain equals its limit for r -> 0 to float64 precision
_KCA_RATIO_SAT = 1e30
_Q_UNIT = np.array([[1.0 / 20.0, 1.0 / 8.0, 1.0 / 6.0], [1.0 / 8.0, 1.0 / 3.0, 0.5], [1.0 / 6.0, 0.5, 1.0]])


def _exp_text(log_value: float) -> str:
    """``exp(log_value)`` for a message, also when it is beyond float64."""
    if -700.0 < log_value < 700.0:
        return f"{math.exp(log_value):.6g}"
    return f"10**{log_value / math.log(10.0):.1f}"


def _ca_gain_doubling(rho: float) -> np.ndarray:
    """Gain ``(K0, K1*h, K2*h^2)`` of the constant-acceleration model with ``q*h**5/r = rho``.

    The state is scaled to ``(x, v*T, a*T^2)`` with ``T = h/s`` and
    ``s = min(1, rho**(1/6))`` (the filter's time scale, in periods, is
    about ``1/s``): the model then has ``F = [[1, s, s^2/2], [0, 1, s],
    [0, 0, 1]]``, ``Q = rho*diag(d) Q1 diag(d)`` with ``d = (1, 1/s, 1/s^2)``,
    ``Q1`` the unit-period noise matrix, ``r = 1``, and a prior covariance
    whose entries are all of the order of ``s``. That balance keeps the
    solution accurate to about 1e-13 even for tiny ``rho``, where the
    unscaled Riccati equation has entries spread over dozens of orders of
    magnitude.

    The Riccati equation ``P = F P F^T - F P H^T (H P H^T + 1)^-1 H P F^T + Q``
    (``H = [1, 0, 0]``) is solved by structure-preserving doubling: with
    ``A = F^T``, ``G = H^T H``, ``P = Q`` and ``W = (I + G P)^-1``, iterate
    ``P <- P + A^T P W A``, ``G <- G + A W G A^T``, ``A <- A W A``, which
    converges quadratically (``A`` is the closed loop raised to the power
    2^k).
    """
    s = min(1.0, rho ** (1.0 / 6.0))
    d = np.array([1.0, 1.0 / s, 1.0 / (s * s)])
    a = np.array([[1.0, 0.0, 0.0], [s, 1.0, 0.0], [0.5 * s * s, s, 1.0]])  # F^T
    g = np.zeros((3, 3))
    g[0, 0] = 1.0
    p = rho * _Q_UNIT * d[:, None] * d[None, :]
    eye = np.eye(3)
    for _ in range(200):
        m = eye + g @ p
        wa = np.linalg.solve(m, a)
        wg = np.linalg.solve(m, g)
        p_next = p + a.T @ p @ wa
        g = g + a @ wg @ a.T
        a = a @ wa
        p_next = 0.5 * (p_next + p_next.T)
        g = 0.5 * (g + g.T)
        done = np.max(np.abs(p_next - p)) <= 4.0 * np.finfo(np.float64).eps * np.max(np.abs(p_next))
        p = p_next
        if done:
            return p[:, 0] / (p[0, 0] + 1.0) / d
    raise np.linalg.LinAlgError("the doubling iteration did not converge")


def _kalman_ca_unit_gain(h, q, r) -> np.ndarray:
    """``(K0, K1*h, K2*h^2)`` of :func:`kalman_ca_gain`: a function of q*h**5/r only.

    Raises ValueError (naming h, q and r) when q*h**5/r < 1e-60.
    """
    h = check_real("h", h, POSITIVE)
    q = check_real("q", q, POSITIVE)
    r = check_real("r", r, POSITIVE)
    log_ratio = math.log(q) + 5.0 * math.log(h) - math.log(r)
    if log_ratio < math.log(_KCA_RATIO_MIN):
        raise ValueError(
            f"q*h**5/r = {_exp_text(log_ratio)} is out of range for h={h!r}, q={q!r}, r={r!r}: the "
            f"steady-state gain of the constant-acceleration Kalman filter depends on q*h**5/r only, "
            f"which must be >= {_KCA_RATIO_MIN:g} (below, its gain K0 < 2e-10 is too small for the "
            "filter's corrections to survive float64 rounding)"
        )
    rho = _KCA_RATIO_SAT if log_ratio >= math.log(_KCA_RATIO_SAT) else math.exp(log_ratio)
    try:
        g = _ca_gain_doubling(rho)
    except np.linalg.LinAlgError as exc:
        raise ValueError(
            f"no steady-state Kalman gain for h={h!r}, q={q!r}, r={r!r} (q*h**5/r = {rho:g}): {exc}"
        ) from None
    radius = float(np.max(np.abs(np.linalg.eigvals(_closed_loop(g[0], g[1], 0.5 * g[2], 1.0)))))
    if not (np.all(np.isfinite(g)) and np.all(g > 0.0) and radius < 1.0):
        raise ValueError(
            f"no usable steady-state Kalman gain for h={h!r}, q={q!r}, r={r!r} (q*h**5/r = {rho:g}): "
            f"got {g.tolist()}, closed-loop spectral radius {radius:.6g}"
        )
    return g


def kalman_ca_gain(h, q, r):
    """Steady-state gain of the constant-acceleration (white-jerk) Kalman filter.

    Model: state (x, v, a), ``F = [[1, h, h^2/2], [0, 1, h], [0, 0, 1]]``,
    jerk a continuous white noise of spectral density ``q`` (unit^2/s^5),
    discretized exactly: ``Q = q*[[h^5/20, h^4/8, h^3/6], [h^4/8, h^3/3,
    h^2/2], [h^3/6, h^2/2, h]]``; measurement ``y = x + n`` with variance
    ``r`` (unit^2).

    The state scaled to ``(x, v*h, a*h^2)`` gives a model with unit period
    and jerk density ``q*h**5/r`` relative to the noise, so the gain is
    ``(g0, g1/h, g2/h^2)`` with ``g`` a function of ``q*h**5/r`` alone
    (computed from logarithms, so ``h**5`` is never formed); ``g`` comes
    from the discrete algebraic Riccati equation of that model, balanced and
    solved by doubling (:func:`_ca_gain_doubling`), accurate to about 1e-13
    over the whole allowed range.

    Parameters
    ----------
    h, q, r : float
        Period (s), jerk spectral density and measurement noise variance,
        each > 0 and finite.

    Returns
    -------
    ndarray (3,)
        ``K`` such that the filtered state is ``x_pred + K*(y - x_pred[0])``.

    Raises
    ------
    ValueError
        If ``q*h**5/r < 1e-60`` (the gain K0, about
        ``2*(q*h**5/r)**(1/6)``, is then below 2e-10: too small for the
        filter's corrections to survive float64 rounding).
        For ``q*h**5/r >= 1e30`` the gain is its limit for ``r -> 0``, which
        it equals there to float64 precision.
    """
    return _scale_gain(_kalman_ca_unit_gain(h, q, r), float(h))


def _scale_gain(g, h):
    """``(g0, g1/h, g2/h^2)``, the gain in physical units.

    Always finite: ``q*h**5/r >= 1e-60`` with q/r a ratio of doubles forces
    h >= about 1e-138, and g1, g2 <= 2.
    """
    return np.array([g[0], g[1] / h, g[2] / h / h])


#: largest noise gain sum(|taps|) of the Savitzky-Golay derivative taps, in units of the half window
#: (the derivative of the ramp u in [-1, 1] is 1): float64 rounding of the fit and of the FIR sum then
#: stays below about 1e6*eps = 2e-10 of the signal's size per unit slope
_SG_GAIN_MAX = 1e6
#: elements of the Legendre-Vandermonde matrix built at a time (bounds the fit's memory)
_SG_BLOCK = 1 << 22
#: largest relative error allowed in the fitted moments (checked after the fit)
_SG_MOMENT_TOL = 1e-9


def _sg_abscissae(w, i):
    """Abscissae of samples ``y(k - i)`` of a window of ``w``, scaled to [-1, 1] (newest at +1)."""
    return (w - 1 - 2.0 * i) / (w - 1)


def _sg_max_degree(w, p):
    """Largest degree ``d <= p`` whose end-point derivative taps have noise gain <= ``_SG_GAIN_MAX``.

    The taps of degree d are ``sum_{k<=d} q_k'(1) q_k(u_i)`` with ``q_k`` the
    polynomials orthonormal on the ``w`` scaled abscissae (Gram
    polynomials), built by their three-term recurrence
    ``u q_k = c_{k+1} q_{k+1} + c_k q_{k-1}``,
    ``c_k^2 = k^2 (w^2 - k^2) / ((w - 1)^2 (4k^2 - 1))``, one degree at a
    time; the gain of degree d is the sum of the absolute taps. The gain
    only decides which degrees are accepted: the taps themselves come from
    :func:`_sg_end_taps`. The degrees accepted are those for which every
    degree up to them is within the limit.
    """
    u = _sg_abscissae(w, np.arange(w))
    q_old = np.zeros(w)
    q = np.full(w, 1.0 / math.sqrt(w))
    dq_old, dq = 0.0, 0.0  # q_{k-1}'(1), q_k'(1)
    c_old = 0.0
    taps = np.zeros(w)
    for k in range(1, p + 1):
        c = math.sqrt(k * k * (w * w - k * k) / ((w - 1.0) ** 2 * (4.0 * k * k - 1.0)))
        q_new = (u * q - c_old * q_old) / c
        dq_new = (q[0] + dq - c_old * dq_old) / c  # derivative of u*q_k at u = 1 is q_k(1) + q_k'(1)
        q_old, q, dq_old, dq, c_old = q, q_new, dq, dq_new, c
        taps += dq * q
        if not np.sum(np.abs(taps)) <= _SG_GAIN_MAX:
            return k - 1
    return p


def _sg_end_taps(w, p):
    """Taps of the least-squares polynomial of degree ``p`` over ``w`` samples, at the newest.

    Returns ``(b0, b1, err)``: ``sum_i b0[i]*y(k - i)`` is the fit's value
    at the newest sample and ``sum_i b1[i]*y(k - i)`` its derivative per
    sample (divide by h for unit/s); ``err`` is the largest relative error
    of the moments checked afterwards.

    The abscissae are scaled to [-1, 1] and the basis is the Legendre
    polynomials ``P_0..P_p``, so the matrix ``V`` (w, p+1) is well
    conditioned where the monomials on raw sample indices are not. The
    taps are the minimum-norm solutions of ``V^T b = m``, with
    ``m = P_k(1) = 1`` (value) and ``m = P_k'(1) = k(k+1)/2`` (derivative
    per unit of u): ``b = V R^-1 R^-T m`` with ``R`` from a QR
    factorization of ``V`` (accumulated block by block, so that the whole of
    ``V`` is never stored), followed by one step of iterative refinement on
    the residual ``m - V^T b`` (the corrected semi-normal equations). The
    moments are then recomputed as a check.
    """
    from numpy.polynomial import legendre
    from scipy.linalg import solve_triangular

    rows = max(p + 1, _SG_BLOCK // (p + 1))

    def blocks():
        for i0 in range(0, w, rows):
            i = np.arange(i0, min(w, i0 + rows))
            yield slice(i0, i0 + i.size), legendre.legvander(_sg_abscissae(w, i), p)

    R = np.zeros((0, p + 1))
    for _, V in blocks():
        R = np.linalg.qr(np.vstack([R, V]), mode="r")
    k = np.arange(p + 1, dtype=np.float64)
    m = np.stack([np.ones(p + 1), k * (k + 1.0) / 2.0], axis=1)

    def solve(rhs):
        return solve_triangular(R, solve_triangular(R, rhs, trans="T", check_finite=False), check_finite=False)

    def residual(b):
        res = m.copy()
        for rows_i, V in blocks():
            res -= V.T @ b[rows_i]
        return res

    b = np.empty((w, 2))
    z = solve(m)
    for rows_i, V in blocks():
        b[rows_i] = V @ z
    z = solve(residual(b))
    for rows_i, V in blocks():
        b[rows_i] += V @ z
    res = residual(b)
    err = float(np.max(np.abs(res) / np.maximum(m, 1.0))) if np.all(np.isfinite(b)) else math.inf
    return b[:, 0].copy(), b[:, 1] * (2.0 / (w - 1)), err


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
                self._raise(_BAD_NAN if np.isnan(y[k, j]) else _BAD_INF, k, j, y)
        with np.errstate(over="ignore", invalid="ignore"):  # non-finite results are reported just below
            x1, x2, st = self._filter(y, self._st) if finite.all() else self._with_gaps(y, finite)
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


#: cutoff*h must lie in [margin, 0.5 - margin]: for order 1, and for orders >= 2
_BW_MARGIN_ORDER1 = 1e-9
_BW_MARGIN = 1e-5


def _butterworth(cls, h, cutoff, order, btype, output):
    """:func:`scipy.signal.butter` at the normalized cutoff ``cutoff*h``, after checking it.

    A Butterworth design has poles at a distance of about ``cutoff*h`` from
    z = 1 and of ``0.5 - cutoff*h`` from z = -1. Once that distance
    approaches the resolution of float64 coefficients (relative error about
    ``eps/x`` for one pole, ``eps/x**2`` for a pair), the coefficients no
    longer realize the design: a wrong DC gain, a pole on or outside the unit
    circle, a singular steady state. Margins ``1e-9`` (order 1) and ``1e-5``
    (orders >= 2) keep the relative error of the poles (and of the steady
    state the filter starts from) below about 1e-7.
    """
    from scipy.signal import butter

    margin = _BW_MARGIN_ORDER1 if order == 1 else _BW_MARGIN
    x = cutoff * h
    if not (margin <= x <= 0.5 - margin):
        raise ValueError(
            f"cutoff={cutoff!r} Hz is out of range for h={h!r} s: {cls.__name__} of order {order} needs "
            f"{margin:g} <= cutoff*h <= 0.5 - {margin:g}, i.e. {margin / h:g} <= cutoff <= "
            f"{(0.5 - margin) / h:g} Hz (1/(2h) = {0.5 / h:g} Hz is the Nyquist frequency; nearer to 0 or "
            "to it, float64 coefficients cannot realize the filter's poles)"
        )
    coeffs = butter(order, 2.0 * x, btype=btype, output=output)
    if not all(np.all(np.isfinite(c)) for c in (coeffs if output == "ba" else (coeffs,))):
        raise ValueError(f"cutoff={cutoff!r} Hz with h={h!r} s gives non-finite Butterworth coefficients")
    return coeffs


def _check_steady_state(cls, h, cutoff, solve):
    """Run ``solve()`` (a ramp steady state): it must succeed and be finite."""
    try:
        parts = solve()
    except np.linalg.LinAlgError as exc:
        raise ValueError(
            f"cutoff={cutoff!r} Hz with h={h!r} s: the steady state of {cls.__name__} cannot be computed ({exc})"
        ) from None
    if not all(np.all(np.isfinite(v)) for v in parts):
        raise ValueError(f"cutoff={cutoff!r} Hz with h={h!r} s: the steady state of {cls.__name__} is not finite")


# ============================================================ the baselines
class BackwardDifference(_Baseline):
    """Backward difference: ``x2(k) = (y(k) - y(k-1)) / h``, ``x1(k) = y(k)``.

    The first sample is differenced against ``x1 - h*x2`` with ``x1``,
    ``x2`` of :meth:`reset` (default: the first sample and 0, so
    ``x2(0) = 0``). It is also the
    derivative estimate of SIHD-2 with theta1 = theta2 = 0 inside SD
    (NOTES.md). Irregular timestamps use ``t(k) - t(k-1)``; a step that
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
        Cutoff frequency fc in Hz, ``1e-9 <= fc*h <= 0.5 - 1e-9`` (below
        the Nyquist frequency 1/(2h); nearer to 0 or to Nyquist the float64
        coefficients cannot realize the pole), and ``2*pi*fc`` finite.
        Default 100 (the paper).
    nan_policy : {"raise", "predict"}
        See the module's notes.
    """

    method = "butterworth_highpass"
    param_ranges = {"cutoff": POSITIVE}
    defaults = {"cutoff": 100.0}

    def _setup(self):
        fc = self._params["cutoff"]
        self._b, self._a = _butterworth(type(self), self.h, fc, 1, "high", "ba")
        self._wc = 2.0 * math.pi * fc
        if not math.isfinite(self._wc):
            raise ValueError(f"cutoff={fc!r} Hz is out of range: 2*pi*cutoff must be finite (cutoff <= "
                             f"{_BIG / (2.0 * math.pi):g} Hz)")
        _check_steady_state(type(self), self.h, fc, lambda: ramp_steady_state(self._b, self._a, 1.0, 1.0))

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
    param_ranges = {"order": Range(1, 8, integer=True), "cutoff": POSITIVE}
    defaults = {"order": 2, "cutoff": 100.0}

    def _setup(self):
        fc = self._params["cutoff"]
        sos = _butterworth(type(self), self.h, fc, int(self._params["order"]), "low", "sos")
        # unit DC gain in every section (scipy puts the whole gain, about (pi*cutoff*h)**order, in the
        # first one): internal signals stay of the size of y, which keeps tiny signals out of the
        # subnormal range, and the DC gain is 1 to rounding whatever the coefficients' rounding
        for sec in sos:
            sec[:3] *= math.fsum(sec[3:]) / math.fsum(sec[:3])
        self._sos = sos
        self._nsec = self._sos.shape[0]
        _check_steady_state(type(self), self.h, fc, lambda: _sos_ramp_state(self._sos, np.ones(1), np.ones(1)))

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
    slope (unit/s). Both are FIR filters (the taps of
    :func:`scipy.signal.savgol_coeffs` with ``pos=window-1``, computed here
    by a well-conditioned fit: abscissae scaled to [-1, 1], Legendre basis,
    QR, see :func:`_sg_end_taps`), run by a numba kernel over a trailing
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
        return _sg_max_degree(w, w - 1)

    def _setup(self):
        w = int(self._params["window"])
        p = int(self._params["polyorder"])
        if not p < w:
            raise ValueError(
                f"polyorder={p} is out of range: savitzky_golay_causal needs 1 <= polyorder < window={w}"
            )
        top = _sg_max_degree(w, p)
        if top < p:
            raise ValueError(
                f"polyorder={p} is out of range for window={w}: savitzky_golay_causal needs "
                f"1 <= polyorder <= {top} at window={w} (a higher degree gives end-point derivative taps with "
                f"a noise gain above {_SG_GAIN_MAX:g}, too large to fit accurately in float64; "
                "see SavitzkyGolayCausal.max_polyorder)"
            )
        self._w = w
        # b[i] multiplies y(k - i); b1 is the derivative per sample (the kernel divides by h)
        self._b0, self._b1, err = _sg_end_taps(w, p)
        if not err <= _SG_MOMENT_TOL:
            raise ValueError(
                f"window={w}, polyorder={p}: the least-squares taps reproduce polynomials of degree <= {p} only "
                f"to a relative error of {err:.3g} (> {_SG_MOMENT_TOL:g}); use a lower polyorder"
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
        _fir2_kernel(y, self._b0, self._b1, self.h, new, x1, x2)
        return x1, x2, new


class _Tracker(_Baseline):
    """State (x, v, a) per channel run by :func:`_abg_kernel`."""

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
        s, k, j = _abg_kernel(y, t, t_prev, self.h, ga, gb, gg, self._st, self.nan_policy == "predict", out1, out2)
        if s == _BAD_STEP:
            self._raise_step(k, t, t_prev, _TRACKER_STEPS)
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
        A = _closed_loop(*self._g, 1.0)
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
    supports_irregular = False
    param_ranges = {"q": POSITIVE, "r": POSITIVE}
    defaults = {"q": 1.0, "r": 1.0}

    def _setup(self):
        self._check_h()
        p = self._params
        g = _kalman_ca_unit_gain(self.h, p["q"], p["r"])
        self.gain = _scale_gain(g, self.h)
        self._g = (float(g[0]), float(g[1]), float(g[2]) / 2.0)


BASELINES = (
    BackwardDifference, ButterworthHighpass, ButterworthLowpassDifference, SavitzkyGolayCausal,
    KalmanCA, AlphaBeta, Zero,
)


def _register():
    from .methods import register

    for cls in BASELINES:
        register(cls)


_register()
