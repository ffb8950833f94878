"""Tuning without a reference: a criterion computed from the measured signal alone.

The paper (Section VI) tunes against the measured current, the very sensor a
differentiator is meant to replace. Here the reference is replaced by a
*future-only proxy* of the derivative, built from the signal itself.

The criterion
-------------
For each sample ``j`` let ``d[j]`` be the derivative at time ``t_j`` of the
least-squares polynomial of degree ``degree`` (default 3) fitted to the next
``window`` samples ``y[j+1], ..., y[j+window]`` (default 10), extrapolated one
sample back to ``t_j``. It is a fixed linear filter of *future* samples
(:func:`proxy_weights`). The criterion of a candidate is the mean, over
``j >= start``, of ``(x2[j] - d[j])**2``, where ``x2[j]`` is the candidate's
causal derivative estimate after sample ``y[j]``.

Why it works. Write ``y = x + n`` with ``n`` white noise of variance
``sigma**2`` and ``d = x'(t_j) + b_j + w_j``, where ``b_j`` is the
polynomial bias and ``w_j`` the filtered noise. The estimate ``x2[j]`` only
uses ``y[0..j]``, while ``w_j`` only uses ``n[j+1..j+window]``: they are
independent. Hence

    E[(x2 - d)^2] = E[(x2 - x')^2] + E[w^2] + E[b^2] - 2 E[(x2 - x') b],

The first term is the SSE against the true derivative, which is what we want.
The second, ``sigma**2 * sum(w_i**2) / h**2``, does not depend on the
candidate. The last two are small when the signal is close to a cubic over
``window`` samples. So minimizing the criterion minimizes the true SSE, up to
the proxy's bias, and without needing any model of the noise. The proxy's own noise
only adds a constant in expectation. Its sampling fluctuations shrink as more
samples are scored, which is why the default ``start`` is ``n // 10``
(the reference-tuned SSE of the paper scores the second half).

Two simpler proxies fail in a way worth knowing. The one-sided difference
``(y[j+1+m] - y[j+1]) / (m h)`` is also independent of ``x2[j]``, but it
estimates the derivative ``m/2 + 1`` samples *ahead*. A causal estimator
cannot lead, so the tuner then trades accuracy for less lag: on the paper's RC
benchmark at h = 2e-3 s (m = 9, the same ten samples) this gives 2.6-4.7x the
reference-tuned SSE over noise seeds 0-9. The degree-3 extrapolation removes
that lead. A short window (e.g. 3 samples at degree 2) has a large noise gain:
its sampling fluctuations then dominate the differences between candidates,
and the optimizer fits the noise (up to 15x the reference-tuned SSE at
h = 2e-4 s, on 4 of the 10 seeds). Both figures:
``python benchmarks/studies/bench_criterion_variants.py``.

:func:`estimated_sse` subtracts an estimate of the constant ``E[w**2]``
(``sigma`` from the residuals of the same polynomial fits) to report an
approximate SSE against the true derivative.

References
----------
The criterion follows the spirit of van Breugel, Kutz and Brunton, "Numerical
differentiation of noisy data: a unifying multi-objective optimization
framework", IEEE Access 8 (2020): judge a derivative against the data alone.
Their criterion (fidelity of the integrated derivative plus a total-variation
penalty weighted from a cutoff frequency) needs a cutoff frequency from the
user. This one needs none, only a window in samples.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import POSITIVE, Range, as_signal, check_int, check_real
from .objectives import SSEObjective

__all__ = [
    "proxy_weights", "future_derivative_proxy", "noise_std", "proxy_noise_variance", "ReferenceFreeObjective",
    "reference_free_objective", "estimated_sse", "WINDOW_DEFAULT", "DEGREE_DEFAULT",
]

#: default number of future samples in each polynomial fit
WINDOW_DEFAULT = 10
#: default degree of the polynomial
DEGREE_DEFAULT = 3


def _check_window(window, degree) -> tuple[int, int]:
    degree = int(check_real("degree", degree, Range(1, 8, integer=True)))
    window = int(check_real("window", window, Range(degree + 1, 10_000, integer=True)))
    if degree < 2:
        # a straight line cannot extrapolate back: its slope estimates the derivative window/2 samples ahead
        raise ValueError(f"degree={degree} is out of range: degree must be an integer in [2, 8]")
    return window, degree


def _finite_signal(y, name: str = "y") -> np.ndarray:
    """``y`` as a float64 array of its own shape, (n,) or (n, r): real dtype, every sample finite."""
    a2, one = as_signal(y, name)  # no conversion from strings, bools or objects
    a = a2[:, 0] if one else a2
    if not np.all(np.isfinite(a)):
        idx = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
        where = ", ".join(str(i) for i in idx)
        raise ValueError(f"{name}[{where}] = {float(a[idx])!r} is not finite: the criterion needs finite samples")
    return a


def proxy_weights(window: int = WINDOW_DEFAULT, degree: int = DEGREE_DEFAULT) -> np.ndarray:
    """Weights of the future-only derivative proxy.

    Parameters
    ----------
    window : int
        Number of future samples, > degree.
    degree : int
        Polynomial degree, in [2, 8].

    Returns
    -------
    ndarray, shape (window,)
        ``w`` such that ``sum(w[i] * y[j+1+i]) / h`` is the derivative at
        ``t_j`` of the least-squares polynomial through ``y[j+1..j+window]``.
        Exact for polynomials of degree <= ``degree``: ``sum(w) = 0`` and
        ``sum(w[i] * (i+1)) = 1``.

    Examples
    --------
    >>> w = proxy_weights(4, 2)
    >>> round(float(w.sum()), 12), round(float(w @ (np.arange(4) + 1.0)), 12)
    (0.0, 1.0)
    """
    window, degree = _check_window(window, degree)
    s = np.arange(1, window + 1, dtype=np.float64)  # offsets of the samples from t_j, in samples
    scale = window  # keep the Vandermonde matrix well conditioned
    V = np.vander(s / scale, degree + 1, increasing=True)
    coef = np.linalg.pinv(V)  # (degree+1, window): polynomial coefficients in u = s/scale
    return coef[1] / scale  # d/ds at s = 0


def future_derivative_proxy(y, h: float, window: int = WINDOW_DEFAULT, degree: int = DEGREE_DEFAULT) -> np.ndarray:
    """The proxy ``d[j]`` of ``y'(t_j)`` from the samples after ``j`` only.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, r)
        Signal samples at period ``h`` (r records).
    h : float
        Sampling period in seconds, > 0.
    window, degree : int
        See :func:`proxy_weights`.

    Returns
    -------
    ndarray, shape (n - window,) or (n - window, r)
        ``d[j]`` for ``j = 0 .. n - window - 1``, in unit of y per second.

    Raises
    ------
    TypeError
        If ``y`` does not hold real numbers.
    ValueError
        If a sample is not finite, or there are fewer than window + 2.
    """
    h = check_real("h", h, POSITIVE)
    a = _finite_signal(y)
    one = a.ndim == 1
    a2 = a[:, None] if one else a
    n = a2.shape[0]
    w = proxy_weights(window, degree)
    m = w.shape[0]
    if n < m + 2:
        raise ValueError(f"the signal has {n} samples; the reference-free criterion needs at least window + 2 = {m + 2}")
    out = np.empty((n - m, a2.shape[1]))
    for col in range(a2.shape[1]):
        # c[q] = sum_i w[i] y[q + i]; d[j] uses q = j + 1
        c = np.correlate(a2[:, col], w, mode="valid")
        out[:, col] = c[1:] / h
    return out[:, 0] if one else out


def noise_std(y, window: int = WINDOW_DEFAULT, degree: int = DEGREE_DEFAULT) -> float:
    """Estimate the white-noise standard deviation of ``y`` (same unit as y).

    From the residuals of least-squares polynomial fits of degree ``degree``
    to consecutive non-overlapping blocks of ``window`` samples (their
    residual sum of squares has ``window - degree - 1`` degrees of freedom per
    block). Biased upward by the signal's own deviation from a polynomial.
    ``y`` must hold real, finite samples (TypeError/ValueError otherwise).
    """
    window, degree = _check_window(window, degree)
    a = _finite_signal(y)
    a2 = a[:, None] if a.ndim == 1 else a
    n = a2.shape[0]
    nb = n // window
    if nb < 1:
        raise ValueError(f"need at least window={window} samples to estimate the noise, got {n}")
    s = np.arange(window, dtype=np.float64) / window
    V = np.vander(s, degree + 1, increasing=True)
    Q, _ = np.linalg.qr(V)
    rss = 0.0
    for col in range(a2.shape[1]):
        B = a2[: nb * window, col].reshape(nb, window)
        R = B - (B @ Q) @ Q.T
        rss += float(np.sum(R * R))
    dof = a2.shape[1] * nb * (window - degree - 1)
    return math.sqrt(rss / dof)


def proxy_noise_variance(y, h: float, window: int = WINDOW_DEFAULT, degree: int = DEGREE_DEFAULT) -> float:
    r"""The variance of the proxy's noise, :math:`\sigma^2 \lVert w \rVert^2 / h^2`, in (unit of y / s)^2.

    The proxy (:func:`future_derivative_proxy`) is the FIR filter ``w``
    (:func:`proxy_weights`) of the samples over ``h``; white noise of
    standard deviation :math:`\sigma` (:func:`noise_std`) gives it this
    variance, the candidate-independent part of the reference-free score.
    """
    w = proxy_weights(window, degree)
    s = noise_std(y, window, degree)
    return float(s * s * np.dot(w, w) / (h * h))


class ReferenceFreeObjective:
    """The reference-free criterion as an objective for :func:`sihd.tuning.tune`.

    Same protocol as :class:`sihd.tuning.SSEObjective` (``space``,
    ``score_population``, ``params_of``, ``nfev``): the score of a candidate
    is the mean over ``j >= start`` of ``(x2[j] - d[j])**2``, ``d`` the
    future-only proxy (:func:`future_derivative_proxy`), in (unit of y / s)^2.

    Parameters
    ----------
    method : str
        A name of :data:`sihd.METHODS`.
    y : array_like, shape (n,) or (n, r)
        Signal, r records at period ``h``.
    h : float
        Sampling period in seconds, > 0.
    window, degree : int
        The proxy (defaults 10 and 3).
    start : int, optional
        First scored sample, an integer in [0, n - window - 1] (a bool or a
        float raises TypeError); default ``n // 10``.
    space, fixed
        As :class:`sihd.tuning.SSEObjective` (``fixed`` is checked against
        the method's parameters and ranges).

    Notes
    -----
    The last ``window`` samples have no proxy: the candidate is run on
    ``y[:n - window]``, which changes nothing before them because every
    scheme is causal. Kernel schemes are scored by one parallel numba call per
    population (the population loop of :mod:`sihd.kernels.loops`), other methods one
    candidate at a time.
    """

    def __init__(self, method: str, y, h: float, *, window: int = WINDOW_DEFAULT, degree: int = DEGREE_DEFAULT,
                 start: int | None = None, space=None, fixed: dict | None = None):
        self.h = check_real("h", h, POSITIVE)
        self.window, self.degree = _check_window(window, degree)
        if start is not None:
            check_int("start", start, 0)
        yy = _finite_signal(y)
        n = yy.shape[0]
        d = future_derivative_proxy(yy, self.h, self.window, self.degree)
        m = d.shape[0]
        self.n = n
        self.start = n // 10 if start is None else check_int("start", start, 0, m - 1, " (n - window - 1)")
        self.proxy = d
        self._inner = SSEObjective(method, yy[:m], self.h, d, self.start, space=space, fixed=fixed)
        self.method = method
        self.space = self._inner.space
        self.cls = self._inner.cls
        self.y = yy

    @property
    def nfev(self) -> int:
        return self._inner.nfev

    def with_space(self, space) -> "ReferenceFreeObjective":
        """The same criterion (signal, proxy, scored samples) over another search space."""
        return ReferenceFreeObjective(self.method, self.y, self.h, window=self.window, degree=self.degree,
                                      start=self.start, space=space)

    def params_of(self, x):
        """Full keyword parameters of one candidate (Python API names)."""
        return self._inner.params_of(x)

    def score_population(self, X) -> np.ndarray:
        """Criterion of each candidate of ``X`` ((npop, d) or list of dicts), +inf if unusable."""
        return self._inner.score_population(X)

    def proxy_noise_variance(self) -> float:
        """Estimate of ``E[w**2]``, the candidate-independent part of the score ((unit/s)^2)."""
        return proxy_noise_variance(self.y, self.h, self.window, self.degree)


def reference_free_objective(method: str, y, h: float, *, space=None, fixed: dict | None = None,
                             window: int = WINDOW_DEFAULT, degree: int = DEGREE_DEFAULT,
                             start: int | None = None) -> ReferenceFreeObjective:
    """Build the reference-free objective (of each method :func:`sihd.tuning.tune_reference_free` tunes).

    See :class:`ReferenceFreeObjective` and the module docstring for the
    criterion and why it works.

    Examples
    --------
    >>> import numpy as np
    >>> h = 1e-3
    >>> t = np.arange(3000) * h
    >>> y = np.sin(2 * np.pi * 3 * t) + 1e-3 * np.random.default_rng(0).standard_normal(t.size)
    >>> obj = reference_free_objective("sihd2", y, h)
    >>> obj.score_population([{"alpha": 0.9, "mu": 1.0, "theta1": 0.9, "theta2": 0.9}]).shape
    (1,)
    """
    return ReferenceFreeObjective(method, y, h, space=space, fixed=fixed, window=window, degree=degree,
                                  start=start)


def estimated_sse(objective: ReferenceFreeObjective, score: float) -> float:
    """Approximate SSE against the true derivative: ``score`` minus the proxy's noise variance.

    Clipped at 0. Only an estimate: it ignores the proxy's polynomial bias and
    assumes white noise. ``score`` must be a finite real number >= 0 (a NaN
    would otherwise come out as 0).
    """
    if not callable(getattr(objective, "proxy_noise_variance", None)):
        raise TypeError(f"objective must be a ReferenceFreeObjective, got {type(objective).__name__}")
    score = check_real("score", score, Range(0.0, math.inf))
    return max(0.0, score - objective.proxy_noise_variance())
