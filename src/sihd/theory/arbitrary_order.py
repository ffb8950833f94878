"""Beyond the paper: the in-domain map of SIHD-n over its coefficient space, and accuracy on a sine.

The design numerics of SIHD-n (the map ``M(c) = P (I - c e_1^T)``, its
poles, the coefficients that place them) are in :mod:`sihd.schemes.design`;
this module analyses them over many coefficients at once and measures the
accuracy of any arbitrary-order scheme:

- :func:`spectral_radii`: the spectral radius of ``M(c)`` for a batch of
  coefficient vectors (the batched form of
  :func:`sihd.schemes.design.spectral_radius`);
- :func:`stable_fraction`: the fraction of a box of coefficients whose map
  is stable (spectral radius < 1);
- :func:`theta_limit`: the largest common relaxation theta for which
  ``c = (1 - theta) c_deadbeat`` stays stable;
- :func:`spectrum_deviation_over_h`: how far the spectrum of the unscaled
  error map ``Phi(h) (I - D c e_1^T)`` lies from that of ``M(c)``: it does
  not depend on h, up to rounding;
- :func:`sine_errors`: the steady-state errors of every derivative estimate
  on ``y = sin t`` (optionally with uniform noise), started on the true state.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .._validation import POSITIVE, Range, check_real
from ..base import Differentiator
from ..schemes import design
from ._common import _COUNT

__all__ = ["spectral_radii", "stable_fraction", "theta_limit", "spectrum_deviation_over_h", "sine_errors"]


def _coefficient_rows(coefficients) -> np.ndarray:
    C = np.asarray(coefficients, dtype=np.float64)
    if C.ndim == 1:
        C = C[None, :]
    if C.ndim != 2 or not 1 <= C.shape[1] <= 16:
        raise ValueError(f"coefficients must be an array of shape (m, n) with 1 <= n <= 16, got shape {C.shape}")
    if not np.all(np.isfinite(C)):
        raise ValueError("coefficients must be finite")
    return C


def spectral_radii(coefficients) -> np.ndarray:
    """The spectral radius of the in-domain map ``M(c) = P (I - c e_1^T)`` for each row c.

    ``P_ij = 1/(j-i)!`` (:func:`sihd.schemes.design.taylor_matrix` at h = 1),
    so ``M(c) = P - (P c) e_1^T``: P with its first column reduced by P c.
    The error of SIHD-n inside every row's domain decays iff the radius is < 1.

    Parameters
    ----------
    coefficients : array_like, shape (m, n) or (n,)
        In-domain coefficient vectors, one per row (dimensionless: the map is
        in the scaled coordinates ``w_q = h^(q-1) eps_q``).

    Returns
    -------
    ndarray, shape (m,)
        ``max |eig M(c)|`` per row.

    See Also
    --------
    sihd.schemes.design.spectral_radius : the same for one vector.

    Examples
    --------
    n = 2: stable iff ``0 < c1 < 2``, ``0 < c2`` and ``2 c1 + c2 < 4``

    >>> spectral_radii([[1.0, 1.0], [1.0, 2.0], [1.0, 3.0]]).round(12).tolist()  # deadbeat, edge, outside
    [0.0, 1.0, 2.0]
    """
    C = _coefficient_rows(coefficients)
    n = C.shape[1]
    P = design.taylor_matrix(n)
    M = np.repeat(P[None, :, :], C.shape[0], axis=0)
    M[:, :, 0] -= C @ P.T
    return np.max(np.abs(np.linalg.eigvals(M)), axis=-1)


def stable_fraction(lo, hi, samples: int, seed: int = 0) -> float:
    """The fraction of the box ``lo <= c <= hi`` whose in-domain map is stable, by uniform sampling.

    Parameters
    ----------
    lo, hi : array_like, shape (n,)
        Corners of the box of coefficients, ``lo < hi`` elementwise.
    samples : int
        Number of uniform points drawn, >= 1.
    seed : int
        Seed of :func:`numpy.random.default_rng`.

    Returns
    -------
    float
        The fraction of the points with :func:`spectral_radii` < 1, in [0, 1]
        (its standard error is ``sqrt(f (1 - f) / samples)``).
    """
    lo, hi = np.asarray(lo, dtype=np.float64).ravel(), np.asarray(hi, dtype=np.float64).ravel()
    if lo.shape != hi.shape or not np.all(lo < hi):
        raise ValueError(f"the box lo={lo.tolist()}, hi={hi.tolist()} must have lo < hi in every coordinate")
    samples = check_real("samples", samples, _COUNT)
    U = np.random.default_rng(seed).uniform(0.0, 1.0, (samples, lo.size))
    return float(np.mean(spectral_radii(lo + U * (hi - lo)) < 1.0))


def theta_limit(n: int, grid: int = 400) -> float:
    """The smallest theta in (0, 1) at which ``c = (1 - theta) c_deadbeat`` has spectral radius 1.

    A common relaxation of every row (SIHD-2's theta1 = theta2 carried over to
    order n) is stable on ``0 <= theta < theta_limit(n)``: the radius is
    scanned on ``grid`` points of [0, 1) and the first crossing of 1 is
    refined by bisection to 1e-12.

    Parameters
    ----------
    n : int
        Model order, 2 to 8.
    grid : int
        Scan points, >= 2.

    Returns
    -------
    float
        The limit (dimensionless); 1.0 when every theta in [0, 1) is stable
        (n = 2: ``c = (1 - theta, 1 - theta)`` lies inside the triangle
        ``0 < c1 < 2, 0 < c2, 2 c1 + c2 < 4``).
    """
    n = int(check_real("n", n, Range(2, 8, integer=True)))
    grid = int(check_real("grid", grid, Range(2, 10**6, integer=True)))
    dead = design.deadbeat_coefficients(n)
    th = np.linspace(0.0, 1.0, grid, endpoint=False)
    r = spectral_radii((1.0 - th)[:, None] * dead[None, :])
    bad = np.flatnonzero(~(r < 1.0))
    if bad.size == 0:
        return 1.0
    a, b = float(th[bad[0] - 1]), float(th[bad[0]])
    while b - a > 1e-12:
        m = 0.5 * (a + b)
        if design.spectral_radius((1.0 - m) * dead) < 1.0:
            a = m
        else:
            b = m
    return b


def spectrum_deviation_over_h(coefficients, hs) -> float:
    """The largest distance between the spectrum of the unscaled map at each h and that of ``M(c)``.

    Inside every domain SIHD-n's prediction error obeys
    ``eps+ = Phi(h) (I - D c e_1^T) eps``, ``D = diag(1, 1/h, ..., 1/h^(n-1))``;
    with ``S = diag(h^(q-1))`` it is ``S M(c) S^-1``, so its eigenvalues are
    those of ``M(c)`` whatever h. This computes both spectra numerically and
    returns their Hausdorff distance, maximized over ``hs``: rounding only.

    Parameters
    ----------
    coefficients : array_like, shape (n,)
        In-domain coefficients.
    hs : sequence of float
        Sampling periods in seconds, > 0.

    Returns
    -------
    float
        ``max_h max(max_i min_j |l_i(h) - m_j|, max_j min_i |l_i(h) - m_j|)``,
        with l the eigenvalues of the unscaled map and m those of ``M(c)``.
    """
    c = _coefficient_rows(coefficients)[0]
    n = c.size
    ref = np.linalg.eigvals(design.in_domain_map(c))
    worst = 0.0
    for h in hs:
        h = check_real("h", h, POSITIVE)
        D = h ** -np.arange(n, dtype=np.float64)
        Mh = design.taylor_matrix(n, h) @ (np.eye(n) - np.outer(D * c, np.eye(n)[0]))
        ev = np.linalg.eigvals(Mh)
        dist = np.abs(ev[:, None] - ref[None, :])
        worst = max(worst, float(np.max(np.min(dist, axis=1))), float(np.max(np.min(dist, axis=0))))
    return worst


# The accuracy sweeps run many schemes on the same records: the sine, the unit noise and the true
# derivatives are computed once per record (read-only arrays, a few records kept).
@functools.lru_cache(maxsize=8)
def _sine(N, h):
    y = np.sin(np.arange(N) * h)
    y.flags.writeable = False
    return y


@functools.lru_cache(maxsize=8)
def _unit_noise(N, seed):
    u = np.random.default_rng(seed).uniform(-1.0, 1.0, N)
    u.flags.writeable = False
    return u


@functools.lru_cache(maxsize=32)
def _derivative(N, h, q, lead, i0):
    """``sin^(q)(t_(k+lead))`` for k = i0..N-1."""
    d = np.sin((np.arange(i0, N) + lead) * h + q * math.pi / 2.0)
    d.flags.writeable = False
    return d


def sine_errors(scheme: Differentiator, duration: float, *, lead: int, eps: float = 0.0, seed: int = 1,
                settle: float = 0.5) -> np.ndarray:
    """Steady-state max errors of the derivative estimates of ``scheme`` on ``y(t) = sin t`` (+ noise).

    The samples are ``y_k = sin(t_k) + eps u_k``, ``t_k = k h`` (h is the
    scheme's period), ``u_k`` uniform in [-1, 1]. The scheme is started on the
    true state (``reset(x1=0, x2=1, x3=0, x4=-1, ...)``, the derivatives of
    sin at 0) and its estimate ``x_(q+1)`` after sample k is compared with
    ``sin^(q)(t_(k+lead)) = sin(t_(k+lead) + q pi/2)``.

    Parameters
    ----------
    scheme : Differentiator
        A scheme estimating ``n >= 2`` components (its copy is run, not it).
    duration : float
        Length of the record in seconds (``round(duration/h)`` samples), > 0.
    lead : {0, 1}
        Which sample an estimate refers to: 1 when the estimate after sample k
        predicts ``t_(k+1)`` (SIHD-1/2, the explicit schemes), 0 when it
        estimates ``t_k`` (SIHD-n's ``xhat``, Levant's differentiators);
        :func:`sihd.theory.simulate.alignment_of` gives it.
    eps : float
        Noise amplitude, >= 0 (unit of y).
    seed : int
        Seed of :func:`numpy.random.default_rng` for the noise.
    settle : float
        Fraction of the record left out before the steady state, in [0, 1).

    Returns
    -------
    ndarray, shape (n - 1,)
        ``max |x_(q+1) - y^(q)|`` over the steady state for q = 1..n-1
        (unit of y per s^q).
    """
    if not isinstance(scheme, Differentiator):
        raise TypeError(f"scheme must be a sihd differentiator, got {type(scheme).__name__}")
    if lead not in (0, 1):
        raise ValueError(f"lead={lead!r} is out of range: give 0 or 1")
    duration = check_real("duration", duration, POSITIVE)
    eps = check_real("eps", eps, Range(0.0, math.inf))
    settle = check_real("settle", settle, Range(0.0, 1.0, hi_closed=False))
    h = scheme.h
    N = int(round(duration / h))
    n = scheme.n_estimates
    if N < 4 or n < 2:
        raise ValueError(f"sine_errors needs at least 4 samples and 2 estimates, got {N} samples and {n}")
    # a new writable array: the kernels are compiled for writable inputs
    y = _sine(N, h) + eps * _unit_noise(N, int(seed)) if eps > 0.0 else _sine(N, h).copy()
    d = type(scheme)(**scheme.params)
    d.reset(**{f"x{q + 1}": (0.0, 1.0, 0.0, -1.0)[q % 4] for q in range(n)})  # sin^(q)(0)
    est = d.process(y)
    i0 = int(settle * N)
    return np.array([float(np.max(np.abs(est.x[i0:, q] - _derivative(N, h, q, lead, i0)))) for q in range(1, n)])
