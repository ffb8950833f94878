"""Offline estimates of a recorded signal: aligned with the samples, causal or zero-phase.

The online differentiators give, after each sample, the estimates of their
own state; for SIHD-1, SIHD-2, the explicit schemes and the linear observer
that state *predicts the next sample* (x1 after
y(k) estimates x(t_(k+1)), docs/core.md). For a record processed as a
whole (a regression of the derivative on the signal, a plot), the estimates
that belong to each sample are wanted instead. :func:`estimate` gives them:

- ``causal=True``: one forward pass, each estimate moved back to its own
  sample. For a method whose state predicts one period ahead, with K
  estimates ``x1..xK`` after sample k and the period ``p_k`` of the step
  into that sample, the estimates at ``t_k`` are ``Phi(-p_k) x`` with
  ``Phi(tau)_ij = tau**(j-i)/(j-i)!`` (the chain of integrators): for two
  estimates ``x(t_k) = x1 - p_k*x2`` and ``x'(t_k) = x2``. For SIHD-2
  inside its sliding domain that is ``y(k) - theta1*e1``, the corrected
  sample. The other methods already estimate the sample they used.
- ``causal=False``: zero-phase, for offline use only. The same method runs
  forward on ``y`` and forward on the time-reversed record ``y[::-1]``
  (times ``-t[::-1]``); the q-th derivative of the reversed record is
  ``(-1)**q`` times the q-th derivative of ``y`` read backwards. The two
  passes, both at the samples, are averaged::

      x_(q+1)(t_k) = (f_q(k) + (-1)**q * b_q(n-1-k)) / 2

  For a linear method whose derivative estimate has frequency response
  ``i*w*A(w)*exp(-i*w*tau(w))`` (a lag tau), the average has response
  ``i*w*A(w)*cos(w*tau(w))``: no phase error, the lag is turned into an
  attenuation of order ``(w*tau)**2``. Each estimate then uses samples on
  both sides of t_k: it is NOT usable in a control loop or any online
  setting, where only the causal estimates exist.

:func:`differentiate` returns the derivative alone, as
:func:`sihd.differentiate` does for the causal pass.

:func:`zero_phase_alpha_beta` is the adapters' default (PySINDy's fits, the
PyNumDiff-style functions without parameters): the linear observer, an
alpha-beta filter (SIHD-2 inside its sliding domain), run zero-phase with
its gains on the curve of :func:`flat_family` (a derivative gain flat to
fourth order: exact for cubics) and its bandwidth chosen on the record by
generalized cross-validation, the record continued at both ends by
reflection about a fitted parabola, and the signal estimate the
antiderivative of the derivative estimate (docs/core.md, "Offline
estimates for a regression"). The PyNumDiff adapter's default runs it with
``criterion="derivative", passes=2, ends="adaptive"``: two cascaded
passes, the bandwidth chosen for dx/dt, each end's fit chosen on the
record.
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import POSITIVE, Range, as_signal, as_times, check_choice, check_int, check_real
from ._startup import start_fit
from .base import Differentiator, Estimate
from .methods import make

__all__ = ["estimate", "differentiate", "at_samples", "predicts_next_sample", "zero_phase_gain",
           "zero_phase_signal_gain", "flat_family", "derivative_risk", "zero_phase_alpha_beta", "ALPHA_BETA_METHODS"]


def predicts_next_sample(d: Differentiator) -> bool:
    """Whether the state of ``d`` after sample k estimates the signal at t_(k+1) (SIHD-1/2, explicit)."""
    return d.kernel is not None and d.kernel.prior


def at_samples(d: Differentiator, x: np.ndarray, t=None) -> np.ndarray:
    """The estimates ``x`` of a fresh stream of ``d`` moved to the times of their samples.

    Parameters
    ----------
    d : Differentiator
        The object that produced ``x`` in one stream from its start (its
        ``h``, ``init`` and ``init_samples`` say which period each step used).
    x : ndarray, shape (n, K) or (n, m, K)
        ``Estimate.x`` of that stream.
    t : array_like, shape (n,), optional
        The timestamps it was given (s); None for regular sampling.

    Returns
    -------
    ndarray, like ``x``
        ``Phi(-p_k) x[k]`` for a method whose state predicts the next sample
        (see the module notes; ``p_k = t_k - t_(k-1)``, the nominal ``h``
        for the first step and for the steps of the start-up fit), else ``x``.
    """
    if not predicts_next_sample(d):
        return x
    n = x.shape[0]
    K = x.shape[-1]
    p = np.full(n, d.h)
    if t is not None:
        tt = np.asarray(t, dtype=np.float64)
        first = 1 if d.init == "first" else d.init_samples
        if first < n:
            p[first:] = np.diff(tt)[first - 1:]
    out = x.copy()
    # Phi(-p) row i: sum_j (-p)**(j-i)/(j-i)! x_j, summed from the highest order down
    shape = (n,) + (1,) * (x.ndim - 2)
    pk = p.reshape(shape)
    for i in range(K - 1):
        acc = np.zeros_like(x[..., i])
        for j in range(K - 1, i, -1):
            acc = acc + (-pk) ** (j - i) / math.factorial(j - i) * x[..., j]
        out[..., i] = x[..., i] + acc
    return out


def estimate(y, h: float, method: str = "sihd2", *, t=None, causal: bool = False, init: str | None = None,
             init_samples: int | None = None, init_noise: float | None = None, nan_policy: str = "raise",
             **params) -> Estimate:
    """The estimates of a whole record at its sample times, causal or zero-phase.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, m)
        Samples, m independent channels, in any unit.
    h : float
        Nominal sampling period in seconds, > 0.
    method : str
        One of :data:`sihd.METHODS` (default ``"sihd2"``).
    t : array_like, shape (n,), optional
        Timestamps in seconds, strictly increasing (irregular sampling).
    causal : bool
        False (default): the zero-phase forward-backward combination of the
        module notes, offline only. True: the forward pass alone, each
        estimate at its own sample (what an online differentiator knows at
        t_k).
    init : {"fit", "first"}, optional
        How each pass starts. Default: ``"fit"`` for a method with two
        estimates (x and dx/dt: SIHD-2, SIHD-1, the linear observer...) or
        when ``init_samples`` is given, ``"first"`` otherwise: with SIHD-3
        and up the higher derivatives of a short noisy fit are far off (the
        second derivative of a fit of 30 samples at noise 0.1 and h = 1 ms:
        thousands) and the scheme may not recover within the record.
        ``"fit"`` with ``causal=True``: the
        start-up fit of the differentiator classes (``init="fit"`` of
        :class:`~sihd.base.Differentiator`): over the first ``init_samples``
        samples, each sample k starts from the least-squares polynomial of
        degree ``min(n_estimates - 1, k)`` through samples 0..k and is run
        as the first sample of a stream, so that every estimate depends on
        its own and earlier samples only. ``"fit"`` with ``causal=False``:
        each pass starts from the least-squares polynomial through its first
        ``init_samples`` samples, evaluated with its derivatives at its first
        sample (values given to ``reset``); the record is known in advance,
        and this start uses samples after the first. Both remove most of the
        start-up transient at the ends of the record. ``"first"``: the
        classes' default start (the first sample, zero derivatives).
    init_samples : int, optional
        Length of that fit, an integer >= 1 (default ``10 * n_estimates``).
    init_noise : float, optional
        With ``init="fit"``: the noise's standard deviation (unit of y,
        finite, >= 0), by which each derivative of the fit is shrunk
        (``init_noise`` of :class:`~sihd.base.Differentiator`); default none.
    nan_policy : {"raise", "predict"}
    **params
        The method's parameters.

    Returns
    -------
    Estimate
        ``x1`` the signal at t_k, ``x2`` its derivative (unit of y per
        second), and so on, shaped like ``y`` (each component).

    Examples
    --------
    >>> import numpy as np, sihd.offline as so
    >>> t = np.arange(200) * 0.01
    >>> est = so.estimate(3.0 * t, 0.01, theta1=0.5, theta2=0.5)
    >>> bool(np.allclose(est.x2, 3.0)) and bool(np.allclose(est.x1, 3.0 * t))
    True
    """
    if not isinstance(causal, (bool, np.bool_)):
        raise TypeError(f"causal={causal!r} must be True or False")
    if init is not None:
        init = check_choice("init", init, ("first", "fit"))
    y2, one_d = as_signal(y)
    n = y2.shape[0]
    tt = None if t is None else as_times(t, n)
    d = make(method, h, nan_policy=nan_policy, **params)
    if init is None:
        init = "fit" if init_samples is not None or d.n_estimates == 2 else "first"
    if init_samples is not None:
        if init != "fit":
            raise ValueError(f"init_samples={init_samples!r} is not allowed with init={init!r}: "
                             "init_samples is the length of the start-up fit of init='fit'")
        init_samples = check_int("init_samples", init_samples, 1)
    if init_noise is not None:
        if init != "fit":
            raise ValueError(f"init_noise={init_noise!r} is not allowed with init={init!r}: "
                             "init_noise is the noise level that shrinks the start-up fit of init='fit'")
        init_noise = check_real("init_noise", init_noise, Range(0.0, math.inf, hi_closed=False))
    k = min(n, 10 * d.n_estimates if init_samples is None else init_samples)

    if causal:
        # the classes' own start-up fit: a growing fit, each sample the first of a stream (causal)
        if init == "fit":
            d = make(method, h, nan_policy=nan_policy, init="fit", init_samples=init_samples,
                     init_noise=init_noise, **params)
        return Estimate(_squeeze(at_samples(d, d.process(y2, tt).x, tt), one_d))

    def run(obj, yy, ts):
        if init == "fit":
            if not np.all(np.isfinite(yy[0])):
                raise ValueError(f"the first sample of each pass (y[0] and y[-1]) must be finite, got {yy[0]!r}")
            rows = [(yy[i], None if ts is None else float(ts[i])) for i in range(k)]
            vals = start_fit(rows, obj.h, obj.n_estimates, obj.reset_at, first=True, sigma=init_noise)
            obj.reset(*vals[:2], **{f"x{q + 1}": vals[q] for q in range(2, len(vals))})
        return at_samples(obj, obj.process(yy, ts).x, ts)

    fwd = run(d, y2, tt)
    tb = None if tt is None else -tt[::-1]
    bwd = run(make(method, h, nan_policy=nan_policy, **params), y2[::-1], tb)[::-1]
    sign = np.array([(-1.0) ** q for q in range(fwd.shape[-1])])
    return Estimate(_squeeze(0.5 * (fwd + sign * bwd), one_d))


def _squeeze(x: np.ndarray, one_d: bool) -> np.ndarray:
    """``x`` of shape (n, 1, K) as (n, K) for a one-dimensional record."""
    return x[:, 0, :] if one_d else x


def differentiate(y, h: float, method: str = "sihd2", *, t=None, causal: bool = False, **kw) -> np.ndarray:
    """The derivative estimate of a whole record at its samples (``estimate(...).x2``), unit of y per second.

    Zero-phase by default (``causal=False``, offline only); see :func:`estimate`.
    """
    return estimate(y, h, method, t=t, causal=causal, **kw).x2


# ------------------------------------------------------------ estimates for a regression
#: the methods :func:`zero_phase_alpha_beta` runs (their in-domain map is the linear observer's)
ALPHA_BETA_METHODS = ("sihd2", "linear_observer")

#: least mu of SIHD-2 in :func:`zero_phase_alpha_beta` (its upper search bound), raised to
#: ``_MU_H_INSIDE / h`` at short periods: with mu*h >= 100 (h in seconds) every error of a record scaled to
#: unit RMS deviation stays inside the sliding domain and below N2's threshold (SIHD-2 is the linear observer)
_MU_INSIDE = 1e5
_MU_H_INSIDE = 100.0


def zero_phase_gain(theta1: float, theta2, w, passes: int = 1):
    """The zero-phase derivative gain ``G(w)`` of the linear observer (SIHD-2 inside its sliding domain).

    With ``a = 1 - theta2`` and ``u = 1 - z**-1``, the forward derivative
    estimate (after sample k, per unit of ``1/h``) has the transfer
    function ``D(z) = a*u / (u*(1 - theta1*z**-1) + a*z**-1)``; the
    zero-phase average of :func:`estimate` keeps ``i*Im D(e^(iw))``, so
    its gain relative to the exact derivative ``i*w/h`` is

        G(w) = Im D(e^(iw)) / w,

    ``w`` in radians per sample (0 < w <= pi). Vectorized over ``theta2``
    and ``w``; dimensionless.

    With ``passes`` = p > 1, the gain of the cascade that
    :func:`zero_phase_alpha_beta` runs with ``passes=p``: the zero-phase
    smoothed signal applied p - 1 times, then the zero-phase derivative,
    ``G(w) * S(w)**(p - 1)`` with ``S`` of :func:`zero_phase_signal_gain`.
    """
    w, u, a, den = _observer_terms(theta1, theta2, w)
    g = np.imag(a * u / den) / w
    if passes == 1:
        return g
    return g * zero_phase_signal_gain(theta1, theta2, w) ** (check_int("passes", passes, 1) - 1)


def zero_phase_signal_gain(theta1: float, theta2, w):
    """The zero-phase gain ``S(w)`` of the linear observer's smoothed sample ``x1 = y - theta1*e``.

    With ``a = 1 - theta2`` and ``u = 1 - z**-1``, the error after sample k
    is ``e = u**2 / (u*(1 - theta1*z**-1) + a*z**-1) * y``, so the corrected
    sample (the signal estimate of :func:`estimate` at its own sample) has
    the transfer function ``X(z) = 1 - theta1*u**2 / (u*(1 - theta1*z**-1)
    + a*z**-1)``; the zero-phase average of the forward and the
    time-reversed pass keeps its real part::

        S(w) = Re X(e^(iw)),

    ``w`` in radians per sample. Vectorized over ``theta2`` and ``w``;
    dimensionless, ``S(0) = 1``.
    """
    _w, u, _a, den = _observer_terms(theta1, theta2, w)
    return np.real(1.0 - theta1 * u ** 2 / den)


def _observer_terms(theta1: float, theta2, w):
    """``(w, u, a, den)`` of the linear observer's transfer functions at ``z = e^(iw)``: ``w`` as
    float64, ``u = 1 - z**-1``, ``a = 1 - theta2``, ``den = u*(1 - theta1*z**-1) + a*z**-1``."""
    w = np.asarray(w, dtype=np.float64)
    zi = np.exp(-1j * w)
    u = 1.0 - zi
    a = 1.0 - np.asarray(theta2, dtype=np.float64)
    return w, u, a, u * (1.0 - theta1 * zi) + a * zi


def _curvature(theta1: float, theta2, w: float = 1e-3, passes: int = 1):
    """``c2`` of ``G(w) = 1 + c2*w**2 + O(w**4)`` (samples squared), by the gain at a small ``w``."""
    return (zero_phase_gain(theta1, theta2, w, passes) - 1.0) / w ** 2


def flat_family(count: int = 60, theta1=None, passes: int = 1) -> np.ndarray:
    """The (theta1, theta2) pairs whose zero-phase derivative gain is flat to fourth order, shape (k, 2).

    For each theta1 of ``count`` values evenly spaced in [0.2, 0.97] (or
    of the given ``theta1``, values in (0, 1)), theta2 solves ``c2(theta1, theta2) = 0`` (:func:`zero_phase_gain`,
    ``G(w) = 1 + c2*w**2 + O(w**4)``) on the branch above the maximum of
    c2 over theta2 (the branch from light to heavy smoothing); pairs
    without a root are left out. On this curve the zero-phase derivative of
    a cubic is exact, as for a Savitzky-Golay filter of degree 3, and the
    gain error over the signal's band is of order ``w**4``; theta1 alone
    sets the bandwidth (larger: narrower). Rows sorted by theta1.
    ``passes`` > 1: the same for the cascade's gain
    (``zero_phase_gain(..., passes)``), a different theta2 for each theta1.
    """
    from scipy.optimize import brentq  # imported here: only this rule needs scipy.optimize

    count = check_int("count", count, 2)
    passes = check_int("passes", passes, 1)
    if theta1 is None:
        values = np.linspace(0.2, 0.97, count)
        grid = np.linspace(0.0, 1.0 - 1e-4, 400)
    else:
        values = np.sort(np.asarray(theta1, dtype=np.float64).ravel())
        if values.size == 0 or not np.all((values > 0.0) & (values < 1.0)):
            raise ValueError(f"theta1={theta1!r} must hold values in (0, 1)")
        # the root lies within 1 - theta1 of 1 for a narrow band: a grid fine enough there
        grid = np.unique(np.concatenate([np.linspace(0.0, 1.0 - 1e-4, 400), 1.0 - np.geomspace(1e-1, 1e-7, 400)]))
    rows = []
    for th1 in values:
        v = _curvature(th1, grid, passes=passes)
        top = int(np.argmax(v))
        if v[top] <= 0.0 or v[-1] >= 0.0:
            continue
        j = top + int(np.argmax(v[top:] < 0.0))
        rows.append((th1, brentq(lambda b: float(_curvature(th1, b, passes=passes)), grid[j - 1], grid[j], xtol=1e-13)))
    return np.array(rows, dtype=np.float64).reshape(-1, 2)


def _diagonal(theta1: float, theta2: float, passes: int) -> float:
    """The weight of y(k) in the smoothed sample k of ``passes`` zero-phase passes (GCV's diagonal).

    One pass: ``1 - theta1`` (the prediction of sample k does not depend on
    it). A cascade's kernel is the inverse transform of ``S(w)**passes``
    (:func:`zero_phase_signal_gain`), whose value at lag 0 is its mean over
    ``0 <= w <= pi``, taken here on 4097 points (Simpson's rule).
    """
    if passes == 1:
        return 1.0 - theta1
    from scipy.integrate import simpson  # imported here: only a cascade's GCV needs it

    w = np.linspace(0.0, np.pi, 4097)
    return float(simpson(zero_phase_signal_gain(theta1, theta2, w) ** passes, x=w)) / np.pi


def _spectral_radius(theta1: float, theta2: float) -> float:
    """Largest pole modulus of the in-domain map, roots of ``z**2 - (theta1 + theta2) z + theta1``."""
    return float(np.max(np.abs(np.roots([1.0, -(theta1 + theta2), theta1]))))


def _reflect(y2: np.ndarray, tt, pad: int, fit_len: int, least: int | None = None):
    """``y2`` (n, channels) with ``pad`` samples of reflection added at each end, and its times (or None).

    At each end t_0, ``P`` is the least-squares parabola (in the time offset
    from t_0) through the ``fit_len`` samples nearest t_0, and the record is
    continued by reflecting its residual through the end point::

        y(t_0 - s) = P(-s) - (y(t_0 + s) - P(s))

    The continuation has the record's noise level and its value, slope and
    curvature at t_0 (to the accuracy of the fit): a quadratic record is
    continued exactly, and a smooth one with a jump in the third derivative
    only. A reflection about a line (the odd padding of scipy's
    ``filtfilt``) flips the curvature at t_0 and leaves a transient there.
    The reflected times are ``2*t_0 - t``.

    With ``least`` given, the length of each end's fit is chosen for each
    channel between ``least`` and ``fit_len`` (:func:`_fit_length`).
    """
    n = y2.shape[0]
    times = np.arange(n, dtype=np.float64) if tt is None else tt
    top = min(fit_len, n)
    sigma = None if least is None else _noise_level(y2)

    def continuation(seg, ts, c):  # seg, ts ordered from the end sample inward; c the channel (None: all)
        s = np.abs(ts - ts[0])
        m = top if sigma is None else _fit_length(seg, s, sigma[c], min(least, top), top)
        deg = min(_END_DEGREE, m - 1)
        scale = max(float(s[m - 1]), 1e-300)
        coef = np.linalg.lstsq(np.vander(s[:m] / scale, deg + 1, increasing=True), seg[:m], rcond=None)[0]
        out = s[1:pad + 1] / scale
        inside = np.vander(out, deg + 1, increasing=True) @ coef
        outside = np.vander(-out, deg + 1, increasing=True) @ coef
        return outside - (seg[1:pad + 1] - inside)

    if sigma is None:  # one length for every channel: the channels' fits in one least-squares solve
        left = continuation(y2, times, None)[::-1]
        right = continuation(y2[::-1], times[::-1], None)
    else:
        left = np.stack([continuation(y2[:, c], times, c) for c in range(y2.shape[1])], axis=1)[::-1]
        right = np.stack([continuation(y2[::-1, c], times[::-1], c) for c in range(y2.shape[1])], axis=1)
    ext = np.concatenate([left, y2, right])
    if tt is None:
        return ext, None
    te = np.concatenate([2.0 * tt[0] - tt[pad:0:-1], tt, 2.0 * tt[-1] - tt[-2:-pad - 2:-1]])
    return ext, te


def _noise_level(y2: np.ndarray) -> np.ndarray:
    """The standard deviation of white noise in each channel of ``y2`` (n, m), from its third differences.

    The third difference of white noise of variance ``s**2`` has variance
    ``20 s**2`` (1 + 9 + 9 + 1), that of a smooth signal little: the level
    is the median absolute third difference over 0.6745 (the median of
    ``|N(0, 1)|``) and ``sqrt(20)``. Zero with fewer than 4 samples.
    """
    if y2.shape[0] < 4:
        return np.zeros(y2.shape[1])
    return np.median(np.abs(np.diff(y2, 3, axis=0)), axis=0) / (0.6745 * math.sqrt(20.0))


#: the shortest end fit of ``ends="adaptive"`` (samples)
_END_LEAST = 5

#: the fits that :func:`_fit_length` compares grow by this factor, and a value differs from a shorter fit's
#: significantly beyond this many of that fit's standard errors
_FIT_GROWTH = 1.3
_FIT_KAPPA = 3.0
#: the degree of the end fits: a parabola, so that the reflection keeps the value and the curvature at the end
_END_DEGREE = 2


def _fit_length(seg: np.ndarray, s: np.ndarray, sigma: float, least: int, most: int) -> int:
    """The length of an end's parabola fit: the longest whose value at the end agrees with every shorter one's.

    Lepski's rule: over fits of lengths growing geometrically (by 1.3) from
    ``least`` to ``most`` samples (``seg`` and its time offsets ``s``
    ordered from the end inward), each gives the value ``P_m(0)`` at the end
    and its standard error ``se_m`` for white noise of standard deviation
    ``sigma``; the length kept is the longest m for which every shorter
    length l has ``|P_m(0) - P_l(0)| <= 3 se_l``. A longer fit averages more
    noise; its value leaves the shorter ones' band when the parabola no
    longer follows the signal (the bias then exceeds the noise). The value
    is what the reflection keeps: ``P(-s) + P(s)`` is twice the even part of
    the parabola, and the fitted slope cancels from it. Without noise the
    shortest.
    """
    lengths = []
    m = max(least, 3)
    while m <= most:
        lengths.append(m)
        m = max(m + 1, int(round(m * _FIT_GROWTH)))
    if not lengths:
        return most
    kept, seen = lengths[0], []
    for m in lengths:
        scale = max(float(s[m - 1]), 1e-300)
        V = np.vander(s[:m] / scale, _END_DEGREE + 1, increasing=True)
        value = float(np.linalg.lstsq(V, seg[:m], rcond=None)[0][0])
        se = sigma * math.sqrt(max(float(np.linalg.inv(V.T @ V)[0, 0]), 0.0))
        if any(abs(value - v0) > _FIT_KAPPA * se0 for v0, se0 in seen):
            break
        seen.append((value, se))
        kept = m
    return kept


#: fraction of the record tapered (cosine) by :func:`derivative_risk` before its Fourier transform, half at each end
_TAPER = 0.2


def derivative_risk(y, h: float, pairs, passes: int = 1) -> np.ndarray:
    r"""An estimate, from the record alone, of the mean squared error of the zero-phase derivative for each (theta1, theta2).

    For the zero-phase linear observer (:func:`estimate` with
    ``causal=False``, the map of :func:`zero_phase_gain`) the derivative
    estimate is the exact derivative filtered by the real gain ``G(w)``.
    With the samples ``y = x + noise`` (white, power ``s`` per frequency of
    the record's discrete Fourier transform ``Y``), the error of the
    derivative at frequency w is ``i*w/h*((G - 1)*X + G*N)``, and its mean
    square over the record is estimated as::

        R = sum_w c_w (w/h)**2 [(G(w) - 1)**2 S(w) + G(w)**2 s] / (n * sum(win**2))

    (``c_w`` 2, 1 at the Nyquist frequency), with ``S(w)``, the signal's
    power, equal to ``|Y(w)|**2 - s`` where ``|Y(w)|**2 > c*s`` and 0
    elsewhere, ``c = ln(n//2) + 3``: the power of a frequency of noise
    alone is exponential and passes ``c*s`` with probability ``exp(-c)``,
    at one frequency in 20 records. (Without the threshold, ``S`` would be
    unbiased and ``R`` Stein's unbiased risk estimate, but the noise of
    every frequency, weighted by ``w**2``, would make its minimum wander.)
    ``s`` is the mean of ``|Y|**2`` over the upper half of the band (w >=
    pi/2 rad per sample) weighted by ``w**2``: the signal must lie below a
    quarter of the sampling rate. Before the transform the line through the
    end samples is subtracted (every pair of :func:`flat_family`
    differentiates a line exactly) and the record is multiplied by a Tukey
    window ``win`` tapering 10 % at each end, so that its ends leak little
    power into high frequencies. The samples are taken as ``h`` apart.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, m)
        Samples, n >= 8, all finite; the risks of the channels are added.
    h : float
        Sampling period in seconds, > 0.
    pairs : array_like, shape (k, 2)
        The (theta1, theta2) pairs, e.g. :func:`flat_family`.
    passes : int
        The cascade whose error is estimated, >= 1 (``G`` is then
        ``zero_phase_gain(..., passes)``, the gain of
        :func:`zero_phase_alpha_beta` with ``passes``; default 1, the
        zero-phase derivative alone).

    Returns
    -------
    ndarray, shape (k,)
        The estimated mean squared error of dx/dt over the record for each
        pair, in (unit of y per second) squared.
    """
    from scipy.signal.windows import tukey  # imported here: only this estimate needs scipy.signal

    h = check_real("h", h, POSITIVE)
    passes = check_int("passes", passes, 1)
    y2, _ = as_signal(y)
    n = y2.shape[0]
    if n < 8:
        raise ValueError(f"y has {n} samples; the derivative's risk needs at least 8")
    if not np.all(np.isfinite(y2)):
        raise ValueError("y has non-finite values: the derivative's risk needs finite samples")
    pairs = np.asarray(pairs, dtype=np.float64).reshape(-1, 2)
    ramp = np.arange(n, dtype=np.float64)[:, None] / (n - 1)
    win = tukey(n, _TAPER)
    detrended = (y2 - (y2[:1] + (y2[-1:] - y2[:1]) * ramp)) * win[:, None]
    power = np.abs(np.fft.rfft(detrended, axis=0)) ** 2  # (n//2 + 1, m)
    w = 2.0 * np.pi * np.fft.rfftfreq(n)
    # the noise power per frequency: the mean of |Y|**2 over the upper half of the band weighted as the risk weighs it
    # (by w**2), so that the sampling error of this level cancels from the risk of any pair whose gain is ~0 there
    top = w >= 0.5 * np.pi
    noise = (w[top] ** 2) @ power[top] / float(np.sum(w[top] ** 2))  # (m,)
    weight = np.where(np.isclose(w, np.pi), 1.0, 2.0)[1:] * (w[1:] / h) ** 2 / (n * float(np.sum(win ** 2)))
    # the signal's power: the excess over the noise where the power exceeds it c times, none elsewhere; a frequency
    # of noise alone passes that level with probability exp(-c) (its power is exponential), once per e**3 = 20 records
    c = math.log(power.shape[0] - 1) + 3.0
    signal = np.where(power[1:] > c * noise, power[1:] - noise, 0.0)  # (n//2, m)
    out = np.empty(pairs.shape[0])
    for i, (th1, th2) in enumerate(pairs):
        g = zero_phase_gain(th1, th2, w[1:], passes)[:, None]
        out[i] = float(np.sum(weight[:, None] * ((g - 1.0) ** 2 * signal + g ** 2 * noise)))
    return out


def zero_phase_alpha_beta(y, h: float, method: str = "sihd2", *, t=None, init_samples: int | None = None,
                          count: int = 60, criterion: str = "gcv", passes: int = 1, ends: str = "fixed"):
    r"""A zero-phase alpha-beta smoother of a whole record, bandwidth chosen on the data: ``(x, dx/dt, parameters)``.

    The default estimate of the adapters (:mod:`sihd.compat`) when no
    parameter is given: what a regression of dx/dt on x needs from a
    recorded signal (PySINDy's fits), with nothing to tune.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, m)
        Samples, m channels in any unit; n >= 3, all finite.
    h : float
        Nominal sampling period in seconds, > 0.
    method : {"sihd2", "linear_observer"}
        The scheme that runs the map. Both give the same estimates, bit for
        bit: SIHD-2 runs with ``alpha = 0.75`` and ``mu = max(1e5, 100/h)``
        (h in seconds), so that its thresholds (36)-(37) lie far beyond any
        error of the scaled record and no projector saturates: it is then
        the linear observer (:class:`sihd.LinearObserver`). The method
        decides only which parameters are returned.
    t : array_like, shape (n,), optional
        Timestamps in seconds, strictly increasing.
    init_samples : int, optional
        Length of the start-up fit of each pass and the least length of the
        fits of the reflections, an integer >= 2 (default 20).
    count : int
        Number of candidate bandwidths on :func:`flat_family`, >= 2.
    criterion : {"gcv", "derivative"}
        How the bandwidth is chosen (Notes). ``"gcv"`` (default): for the
        smoothed signal x, by generalized cross-validation. ``"derivative"``:
        for dx/dt, by :func:`derivative_risk`, an estimate of the mean
        squared error of the derivative; it smooths more, as the derivative
        needs, most of all at fine sampling (regular sampling; with ``t`` the
        samples are taken as ``h`` apart for this choice only).
    passes : int
        The number of zero-phase passes, >= 1 (default 1). With p > 1 the
        zero-phase smoothed sample ``x1`` of a pass is run through the next
        pass p - 1 times, and the last pass gives dx/dt: the gain is
        ``G(w) S(w)**(p - 1)`` (:func:`zero_phase_gain`,
        :func:`zero_phase_signal_gain`), the candidates are those of
        ``flat_family(..., passes=p)`` (flat to fourth order again: exact
        for cubics), and beyond the signal's band the gain falls faster, so
        that less noise is left at the high frequencies that the derivative
        weighs most. The PyNumDiff adapter runs 2.
    ends : {"fixed", "adaptive"}
        The length of the parabola fit about which each end is reflected
        (Notes, "The ends"). ``"fixed"`` (default): the samples over which
        the map's transient decays to 1e-2 (at least ``init_samples``).
        ``"adaptive"``: for each end and channel, the longest fit, between
        5 samples (``init_samples`` when given) and four times that memory,
        whose value at the end agrees with that of every shorter fit within
        3 standard errors of the noise (Lepski's rule, :func:`_fit_length`;
        the noise level read from the third differences): long where the
        signal is nearly a parabola or the noise high, short where it bends
        fast.

    Returns
    -------
    x : ndarray, like y
        The smoothed signal: the antiderivative of ``dx`` (trapezoid rule over
        the sample times) plus the constant that fits ``y`` best, so that x
        and dx/dt are the same filter of the data.
    dx : ndarray, like y
        The zero-phase derivative estimate at the sample times (unit of y
        per second).
    params : dict
        The parameters used: theta1, theta2, and for SIHD-2 alpha and mu.

    See Also
    --------
    estimate : the zero-phase pass this function runs.
    flat_family : the candidate (theta1, theta2) pairs.

    Notes
    -----
    **What it computes.** The linear observer is the alpha-beta filter with
    ``alpha = 1 - theta1`` and ``beta = 1 - theta2``: with the prediction
    :math:`\hat y_k` of sample k,

    .. math::

        e_k = y_k - \hat y_k, \qquad
        v_k = v_{k-1} + \frac{1 - \theta_2}{h} e_k, \qquad
        \hat y_{k+1} = y_k - \theta_1 e_k + h v_k .

    It runs forward on the record and forward on the time-reversed record
    (:func:`estimate` with ``causal=False``), and the two derivative
    estimates at each sample are averaged,
    :math:`\dot x_k = (f_k - b_{n-1-k}) / 2`: the lag cancels. Relative to the
    exact derivative, the average has the real gain
    :math:`G(\omega) = \operatorname{Im} D(e^{i\omega}) / \omega`
    (:func:`zero_phase_gain`, :math:`\omega` in radians per sample), with
    :math:`G(\omega) = 1 + c_2 \omega^2 + O(\omega^4)`. The candidates
    (:func:`flat_family`) are the pairs with :math:`c_2 = 0`: the
    derivative of a cubic is exact, and the gain error over the signal's
    band is of order :math:`\omega^4`; theta1 alone sets the bandwidth.

    **The bandwidth.** Each channel is scaled to zero mean and unit RMS
    deviation, and one parameter set serves all channels. Along the family,
    theta1 minimizes the generalized cross-validation score of the corrected
    sample :math:`x_{1,k} = y_k - \theta_1 e_k` of the zero-phase pass, a
    linear smoother whose diagonal is :math:`1 - \theta_1`:

    .. math::

        \mathrm{GCV}(\theta_1) = \frac{\operatorname{mean}((y - x_1)^2)}{\theta_1^2},

    whose minimum estimates the minimum of the mean squared error of
    :math:`x_1` from the data alone (docs/core.md, "Offline estimates for a
    regression"). That bandwidth is the best for the signal, not for its
    derivative, which amplifies the noise by the frequency and needs more
    smoothing: with ``criterion="derivative"`` theta1 minimizes instead
    :func:`derivative_risk`, an estimate of the mean squared error of
    dx/dt, from the same scaled channels, over candidates that reach
    narrower bands (theta1 up to 0.995). On PyNumDiff's simulated problems
    (sine, Lorenz x, population dynamics, linear autonomous, triangle,
    cruise control; noise 0.01 and 0.1, seeds 0-2; one pass, fixed ends)
    its RMS error of dx/dt (2.5 % of the samples left out at each end) is
    0.35-1.67 times GCV's at dt = 0.01 s (400 samples) and 0.17-1.08 times
    at dt = 0.001 s (4000 samples), but for the cruise control at noise
    0.01 (3.6-14 times): its
    noise-free signal has steps that its given derivative does not carry
    (their finite differences differ from it by 7.8 RMS, against 2.6 for
    the derivative itself), and the criterion follows the signal's power
    (docs/core.md, "Offline estimates for a regression";
    ``python benchmarks/studies/offline_bandwidth.py`` prints these ratios). The noise level
    is read from the upper half of the band: a record whose signal has
    power there is smoothed too little. With ``passes`` > 1, GCV's diagonal
    is that of the cascade (the mean of ``S(w)**passes`` over the band) and
    the risk is that of the cascade's gain.

    **The ends.** The chosen passes run on the record extended at both ends
    over ``pad`` samples, ``passes`` times the decay of the map's transient
    to 1e-6 (:math:`\rho^{pad} \le 10^{-6}` per pass, :math:`\rho` the
    spectral radius of :math:`z^2 - (\theta_1 + \theta_2) z + \theta_1`;
    at most n - 1), by reflecting the residual about the least-squares
    parabola through the samples nearest the end (``ends``;
    :func:`_reflect`), and are cut back to the record: the ends carry no
    start-up transient, and a quadratic record is differentiated exactly at
    every sample.

    **For dx/dt sample by sample** (the PyNumDiff adapter: ``criterion=
    "derivative", passes=2, ends="adaptive"``). A single pass's gain falls
    slowly beyond its band, and the derivative weighs the noise left there
    by the frequency squared; the second pass cuts it, with theta2 solved
    again so that the cascade stays flat to fourth order. PyNumDiff scores
    every sample, the first and the last included, where a fixed fit
    length is too long for a fast signal at low noise and too short for a
    slow one at high noise: each end chooses its own. On PyNumDiff's
    problems (sine, triangle, population dynamics, linear autonomous,
    cruise control, Lorenz x; dt = 0.01 s, noise 0.01, 0.1 and 0.5, seeds
    0-2), against the best of PyNumDiff's savgoldiff, butterdiff,
    splinediff and rtsdiff optimized without the truth on each record, the
    RMS error of dx/dt over every sample is 0.995 times the best smoother's
    (geometric mean over the 18 problems and noise levels; 1.38 with one
    pass and fixed ends), from 0.42 (linear autonomous, noise 0.5) to 2.4
    (population dynamics, noise 0.5, where rtsdiff's constant-velocity
    smoother follows the slow logistic curve through the noise), and below
    the one-pass estimate at every problem and noise level at dt = 0.001 s
    (seed 0). ``python benchmarks/studies/offline_suite.py --seeds 0-2
    --cache DIR`` prints these ratios (its first run optimizes the
    smoothers, some 30 CPU seconds per record, and caches them in DIR).

    **Why it is the default.** A regression sees the whole record and
    averages the noise of the derivative over thousands of samples; what it
    cannot average out is systematic: a lag (none here: zero-phase), a gain
    error over the signal's band (of order :math:`\omega^4`: exact for
    cubics), an inconsistency between the smoothed signal and its derivative
    (none: one filter for both), transients at the ends (removed by the
    reflection), and a bandwidth tuned for the pointwise error, which
    over-smooths (here chosen from the data by GCV, no reference needed).
    Each estimate uses samples on both sides of t_k: for offline use only.

    **Measured accuracy.** PySINDy on the Lorenz system (dt = 0.002 s, 5001
    samples, noise 1 % and 5 % of each state's standard deviation, seeds
    0-4, degree-2 library, STLSQ), ``python
    benchmarks/studies/pysindy_lorenz.py``: relative coefficient error
    0.00097 at 1 % noise and 0.0034-0.0112 at 5 % (thresholds 0.5 and 0.1),
    0.36-0.75 times that of PySINDy's ``SmoothedFiniteDifference``, with
    fewer wrong terms (5 against 9 over the seeds at 5 % noise and threshold
    0.1, none for either elsewhere). Its derivative's RMSE against the true
    derivative is 0.43-0.46 times SmoothedFiniteDifference's at 1 % noise
    and 0.20-0.22 times at 5 % (per state and seed), with a gain within
    0.31 % of 1 (``--grid --seeds 0 1 2 3 4 --thresholds 0.1``;
    docs/tools.md, "Adapters").

    Examples
    --------
    >>> import numpy as np, sihd.offline as so
    >>> t = np.arange(500) * 0.01
    >>> x, dx, p = so.zero_phase_alpha_beta(1.0 + 2.0 * t + 3.0 * t**2, 0.01)
    >>> bool(np.allclose(dx, 2.0 + 6.0 * t, atol=1e-6))
    True
    >>> sorted(p)
    ['alpha', 'mu', 'theta1', 'theta2']
    """
    method = check_choice("method", method, ALPHA_BETA_METHODS)
    h = check_real("h", h, POSITIVE)
    count = check_int("count", count, 2)
    criterion = check_choice("criterion", criterion, ("gcv", "derivative"))
    passes = check_int("passes", passes, 1)
    ends = check_choice("ends", ends, ("fixed", "adaptive"))
    y2, one_d = as_signal(y)
    n = y2.shape[0]
    if n < 3:
        raise ValueError(f"y has {n} samples; a regression estimate needs at least 3")
    bad = ~np.isfinite(y2)
    if bad.any():
        first = int(np.argmax(bad.any(axis=1)))
        raise ValueError(f"y has {int(bad.sum())} non-finite value(s), the first at sample {first}: a regression "
                         "estimate needs finite samples (remove or fill them first)")
    tt = None if t is None else as_times(t, n)
    k = 20 if init_samples is None else check_int("init_samples", init_samples, 2)
    k = min(k, n)
    mean = y2.mean(axis=0)
    with np.errstate(over="ignore", invalid="ignore"):
        dev = np.sqrt(np.mean((y2 - mean) ** 2, axis=0))
    if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(dev))):
        # |y| near the largest float64: its sum or squares overflow, so both are taken of y scaled to max |y| = 1
        amp = np.max(np.abs(y2), axis=0)
        unit = y2 / amp
        mean_u = unit.mean(axis=0)
        dev_u = np.sqrt(np.mean((unit - mean_u) ** 2, axis=0))
        mean, dev = mean_u * amp, dev_u * amp
        if not np.all(np.isfinite(dev)):
            raise ValueError("y spans more than the largest float64 around its mean: scale it down first")
    dev = np.where(dev > 0, dev, 1.0)
    ys = (y2 - mean) / dev
    # the thresholds (36)-(37) depend on mu*h alone: mu*h >= 100 keeps both beyond 1e20 for every theta
    extra = {"alpha": 0.75, "mu": max(_MU_INSIDE, _MU_H_INSIDE / h)} if method == "sihd2" else {}
    best = None
    # the derivative may need a narrower band than the signal: its candidates reach theta1 = 0.995 (a memory of
    # some 200 samples), spaced evenly in log(1 - theta1)
    if criterion == "derivative" and n < 8:
        # the spectral estimate of derivative_risk needs a few periods of noise to read its level from: with fewer
        # samples the bandwidth is the signal's (GCV's), the only one the data can choose
        criterion = "gcv"
    if criterion == "gcv":
        family = flat_family(count, passes=passes)
    else:
        family = flat_family(count, 1.0 - np.geomspace(0.8, 0.005, count), passes=passes)
        scores = derivative_risk(ys, h, family, passes)
    for i, (th1, th2) in enumerate(family):
        if criterion == "derivative":
            score = float(scores[i])
        else:
            e = estimate(ys, h, method, t=tt, init="fit", init_samples=k, theta1=th1, theta2=th2, **extra)
            x1 = e.x1.reshape(ys.shape)
            for _ in range(passes - 1):
                x1 = estimate(x1, h, method, t=tt, init="fit", init_samples=k, theta1=th1, theta2=th2,
                              **extra).x1.reshape(ys.shape)
            # GCV's denominator 1 - diagonal: theta1 for one pass (written so, the same bits as ever)
            score = float(np.mean((ys - x1) ** 2)) / (th1 if passes == 1 else 1.0 - _diagonal(th1, th2, passes)) ** 2
        if np.isfinite(score) and (best is None or score < best[0]):
            best = (score, float(th1), float(th2))
    if best is None:
        raise ValueError("no candidate bandwidth gives a finite estimate of this record")
    _, th1, th2 = best
    params = {**extra, "theta1": th1, "theta2": th2}
    # the map's memory: its transient decays as rho**k (rho its spectral radius)
    rho = _spectral_radius(th1, th2)

    def memory(tol):
        return n - 1 if rho >= 1.0 else min(n - 1, max(1, math.ceil(math.log(tol) / math.log(max(rho, 1e-300)))))

    # each pass carries the transient of the one before: the cascade's memory is the sum of theirs
    pad = min(n - 1, passes * memory(1e-6))
    if ends == "fixed":
        ye, te = _reflect(ys, tt, pad, max(k, memory(1e-2) + 1))
    else:
        # each end's fit between _END_LEAST samples and four times the memory, by its own noise and curvature
        least = _END_LEAST if init_samples is None else k
        ye, te = _reflect(ys, tt, pad, max(least, 4 * (memory(1e-2) + 1)), least)
    for _ in range(passes - 1):
        ye = estimate(ye, h, method, t=te, init="fit", init_samples=k, **params).x1.reshape(ye.shape)
    dx = estimate(ye, h, method, t=te, init="fit", init_samples=k, **params).x2.reshape(ye.shape)[pad:pad + n]
    times = np.arange(n) * h if tt is None else tt
    steps = np.diff(times)[:, None] * 0.5 * (dx[1:] + dx[:-1])
    integral = np.concatenate([np.zeros((1, dx.shape[1])), np.cumsum(steps, axis=0)])
    x = integral + np.mean(ys - integral, axis=0)
    x, dx = x * dev + mean, dx * dev
    if one_d:
        x, dx = x[:, 0], dx[:, 0]
    return x, dx, params
