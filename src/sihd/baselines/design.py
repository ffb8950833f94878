"""Design numerics of the baselines, apart from the objects that run them.

As :func:`scipy.signal.butter` designs a filter that
:func:`scipy.signal.lfilter` runs, the functions here compute what the
baseline classes of :mod:`sihd.baselines` apply: Butterworth
coefficients checked against what float64 can realize, the steady state a
linear filter starts from, the causal Savitzky-Golay taps (a least-squares
fit on abscissae scaled to [-1, 1] in a Legendre basis, solved by QR), and
the steady-state gain of the constant-acceleration Kalman filter (solved by
doubling on a model rescaled to unit period), and the memory and worst-case
error of the optimal robust exact differentiator.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import POSITIVE, Range, check_real

__all__ = ["ramp_steady_state", "sos_ramp_state", "steady_state_gain", "kalman_ca_gain", "kalman_ca_unit_gain",
           "scale_gain", "ca_model", "closed_loop", "butterworth_design", "check_steady_state",
           "sg_end_taps", "sg_max_degree", "SG_GAIN_MAX", "SG_MOMENT_TOL", "ored_memory", "ored_error_bound",
           "ORED_MEMORY_MAX"]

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


def sos_ramp_state(sos, c, v):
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


def ca_model(h, q):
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


def kalman_ca_unit_gain(h, q, r) -> np.ndarray:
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
    radius = float(np.max(np.abs(np.linalg.eigvals(closed_loop(g[0], g[1], 0.5 * g[2], 1.0)))))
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
    return scale_gain(kalman_ca_unit_gain(h, q, r), float(h))


def scale_gain(g, h):
    """``(g0, g1/h, g2/h^2)``, the gain in physical units.

    Always finite: ``q*h**5/r >= 1e-60`` with q/r a ratio of doubles forces
    h >= about 1e-138, and g1, g2 <= 2.
    """
    return np.array([g[0], g[1] / h, g[2] / h / h])


#: largest noise gain sum(|taps|) of the Savitzky-Golay derivative taps, in units of the half window
#: (the derivative of the ramp u in [-1, 1] is 1): float64 rounding of the fit and of the FIR sum then
#: stays below about 1e6*eps = 2e-10 of the signal's size per unit slope
SG_GAIN_MAX = 1e6
#: elements of the Legendre-Vandermonde matrix built at a time (bounds the fit's memory)
_SG_BLOCK = 1 << 22
#: largest relative error allowed in the fitted moments (checked after the fit)
SG_MOMENT_TOL = 1e-9


def _sg_abscissae(w, i):
    """Abscissae of samples ``y(k - i)`` of a window of ``w``, scaled to [-1, 1] (newest at +1)."""
    return (w - 1 - 2.0 * i) / (w - 1)


def sg_max_degree(w, p):
    """Largest degree ``d <= p`` whose end-point derivative taps have noise gain <= ``SG_GAIN_MAX``.

    The taps of degree d are ``sum_{k<=d} q_k'(1) q_k(u_i)`` with ``q_k`` the
    polynomials orthonormal on the ``w`` scaled abscissae (Gram
    polynomials), built by their three-term recurrence
    ``u q_k = c_{k+1} q_{k+1} + c_k q_{k-1}``,
    ``c_k^2 = k^2 (w^2 - k^2) / ((w - 1)^2 (4k^2 - 1))``, one degree at a
    time; the gain of degree d is the sum of the absolute taps. The gain
    only decides which degrees are accepted: the taps themselves come from
    :func:`sg_end_taps`. The degrees accepted are those for which every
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
        if not np.sum(np.abs(taps)) <= SG_GAIN_MAX:
            return k - 1
    return p


def sg_end_taps(w, p):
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



#: cutoff*h must lie in [margin, 0.5 - margin]: for order 1, and for orders >= 2
_BW_MARGIN_ORDER1 = 1e-9
_BW_MARGIN = 1e-5


def butterworth_design(name, h, cutoff, order, btype, output):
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
    from scipy.signal import butter  # scipy.signal takes a while to import: only when a filter is made

    margin = _BW_MARGIN_ORDER1 if order == 1 else _BW_MARGIN
    x = cutoff * h
    if not (margin <= x <= 0.5 - margin):
        raise ValueError(
            f"cutoff={cutoff!r} Hz is out of range for h={h!r} s: {name} of order {order} needs "
            f"{margin:g} <= cutoff*h <= 0.5 - {margin:g}, i.e. {margin / h:g} <= cutoff <= "
            f"{(0.5 - margin) / h:g} Hz (1/(2h) = {0.5 / h:g} Hz is the Nyquist frequency; nearer to 0 or "
            "to it, float64 coefficients cannot realize the filter's poles)"
        )
    coeffs = butter(order, 2.0 * x, btype=btype, output=output)
    if not all(np.all(np.isfinite(c)) for c in (coeffs if output == "ba" else (coeffs,))):
        raise ValueError(f"cutoff={cutoff!r} Hz with h={h!r} s gives non-finite Butterworth coefficients")
    return coeffs


def check_steady_state(name, h, cutoff, solve):
    """Run ``solve()`` (a ramp steady state): it must succeed and be finite."""
    try:
        parts = solve()
    except np.linalg.LinAlgError as exc:
        raise ValueError(
            f"cutoff={cutoff!r} Hz with h={h!r} s: the steady state of {name} cannot be computed ({exc})"
        ) from None
    if not all(np.all(np.isfinite(v)) for v in parts):
        raise ValueError(f"cutoff={cutoff!r} Hz with h={h!r} s: the steady state of {name} is not finite")



def closed_loop(ga, gb, gg, h):
    """The matrix of the noise-free error recursion of the alpha-beta-gamma filter."""
    F = np.array([[1.0, h, 0.5 * h * h], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
    K = np.array([[ga], [gb / h], [2.0 * gg / (h * h)]])
    Hm = np.array([[1.0, 0.0, 0.0]])
    return (np.eye(3) - K @ Hm) @ F


#: the longest memory of the optimal robust exact differentiator, in samples: its work per sample
#: grows as the square of the memory (about 5e5 operations at this length)
ORED_MEMORY_MAX = 1000
_NONNEG = Range(0.0, math.inf, hi_closed=False)


def ored_memory(N, L, h) -> int:
    """The memory of the optimal robust exact differentiator, in samples.

    ``kbar = ceil(sqrt(2 N / (L h^2)) + 1)``, the memory Aldana-López et al.
    (IEEE TAC 2025) give for a noise bound ``N`` and ``|f''| <= L``: the
    samples over which the noise is estimated, and the longest window the
    difference quotient may span (the window the estimate calls for,
    ``ceil(2 sqrt(N_hat/L)/h)``, is cut to it).

    Parameters
    ----------
    N : float
        Bound on the noise amplitude, unit of the signal, >= 0.
    L : float
        Bound on ``|f''|``, unit of the signal per s^2, > 0.
    h : float
        Sampling period (s), > 0.

    Returns
    -------
    int
        ``kbar``, at least 1.

    Raises
    ------
    ValueError
        If ``kbar`` exceeds :data:`ORED_MEMORY_MAX`.
    """
    N = check_real("N", N, _NONNEG)
    L = check_real("L", L, POSITIVE)
    h = check_real("h", h, POSITIVE)
    r = math.sqrt(2.0 * N / L) / h  # sqrt(2N/(L h^2)) without forming h^2
    if not r + 1.0 <= ORED_MEMORY_MAX:
        raise ValueError(f"N={N!r}, L={L!r} and h={h!r} give a memory of ceil(sqrt(2*N/(L*h**2)) + 1) = "
                         f"{_memory_text(r)} samples, more than {ORED_MEMORY_MAX} (the work per sample grows as its "
                         "square): use a smaller N, a larger L or a longer h")
    return max(int(math.ceil(r + 1.0)), 1)


def _memory_text(r: float) -> str:
    return f"{math.ceil(r + 1.0):d}" if r < 1e15 else f"{r:.3g}"


def ored_error_bound(N, L, h) -> float:
    """The worst-case error of the optimal robust exact differentiator, unit of the signal per second.

    ``2 sqrt(2 N L) + L h / 2``: the bound on ``|x2(k) - f'(t_k)|`` for noise
    of amplitude at most ``N`` and ``|f''| <= L`` sampled every ``h`` seconds.
    It holds for the difference quotient once the memory is full (from
    sample ``kbar`` on), and for the filtered output once the filter has
    caught up (``gamma > L``; the bound is kept from then on). The second term is the sampling's: without
    noise the bound is the backward difference's ``L h / 2``.

    Parameters
    ----------
    N, L, h : float
        As in :func:`ored_memory`.

    Returns
    -------
    float
        The bound (unit of the signal per second).
    """
    N = check_real("N", N, _NONNEG)
    L = check_real("L", L, POSITIVE)
    h = check_real("h", h, POSITIVE)
    return 2.0 * math.sqrt(2.0 * N * L) + 0.5 * L * h
