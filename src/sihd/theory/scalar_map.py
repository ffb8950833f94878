"""Section II-A of the paper: the scalar explicit Euler error map (4)-(5).

The scalar system (1) ``edot = a - b*[e]^alpha`` under the explicit Euler
method gives the error map (4) ``e+ = e + h*(a - b*[e]^alpha)``; around its
equilibrium e_eq (3) the shifted map (5) in ``z = e - e_eq``. This module
iterates the map (:func:`iterate_map`), gives its equilibrium
(:func:`equilibrium`), measures its limit cycle z_os1, z_os2 for
0 < alpha < 1 (:func:`limit_cycle`, Figs. 1-2) against the bounds (9) and
(10) (:func:`bound9`, :func:`bound10`), numbers the quarters of the
(z, z+) plane of Fig. 1 (:func:`quarter`) and finds the attraction domain of
Fig. 3 for alpha > 1 (:func:`attraction_domain`).

Only the products ``h*a`` and ``h*b`` enter the map; the functions take
``h``, ``a`` and ``b`` separately so that time axes are in seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validation import POSITIVE, Range, check_real
from ..kernels.theory import iterate_kernel
from ._common import _COUNT, _EPS, _REAL

__all__ = [
    "signed_power", "equilibrium", "error_map", "shifted_map", "iterate_map", "LimitCycle",
    "limit_cycle", "quarter", "QUARTER_STABLE", "bound9", "bound10", "AttractionDomain",
    "attraction_domain", "DIVERGED",
]

_ALPHA_SUB = Range(0.0, 1.0, lo_closed=False, hi_closed=False)  # 0 < alpha < 1
_ALPHA_SUPER = Range(1.0, math.inf, lo_closed=False)  # alpha > 1
_ALPHA_ANY = Range(0.0, math.inf, lo_closed=False)


def signed_power(x, a):
    """The paper's ``[x]^a = |x|^a * sign(x)``, elementwise, exactly 0 at x = 0.

    Parameters
    ----------
    x : float or array_like
        Any real values.
    a : float
        Exponent, > 0.

    Returns
    -------
    float or ndarray
        float64, shaped like ``x``.

    Examples
    --------
    >>> signed_power([-8.0, 0.0, 8.0], 1.0 / 3.0).round(12).tolist()
    [-2.0, 0.0, 2.0]
    """
    a = check_real("a", a, _ALPHA_ANY)
    xa = np.asarray(x, dtype=np.float64)
    out = np.sign(xa) * np.abs(xa) ** a
    return float(out) if out.ndim == 0 else out


def _map_params(h, a, b, alpha, alpha_range=_ALPHA_ANY):
    return (
        check_real("h", h, POSITIVE),
        check_real("a", a, _REAL),
        check_real("b", b, POSITIVE),
        check_real("alpha", alpha, alpha_range),
    )


def equilibrium(a, b, alpha):
    """Equilibrium ``e_eq = [a/b]^(1/alpha)`` of (3) and of its Euler map (4).

    Parameters
    ----------
    a : float
        The constant perturbation of (1), in unit/s.
    b : float
        Gain of the estimator (2), > 0, in unit^(1-alpha)/s.
    alpha : float
        Exponent, > 0.

    Returns
    -------
    float
        e_eq in the unit of e (the point where ``a = b*[e]^alpha``).

    Examples
    --------
    >>> round(equilibrium(1.0, 4.0, 0.5), 12)
    0.0625
    """
    a = check_real("a", a, _REAL)
    b = check_real("b", b, POSITIVE)
    alpha = check_real("alpha", alpha, _ALPHA_ANY)
    return math.copysign(abs(a / b) ** (1.0 / alpha), a)


def error_map(e, h, a, b, alpha):
    """One step of the explicit Euler error map (4): ``e+ = e + h*(a - b*[e]^alpha)``.

    Parameters
    ----------
    e : float or array_like
        Current error(s), in the unit of e.
    h : float
        Sampling period in seconds, > 0.
    a : float
        Perturbation of (1), unit/s.
    b : float
        Gain of (2), > 0.
    alpha : float
        Exponent, > 0.

    Returns
    -------
    float or ndarray
        e+ (float64), shaped like ``e``.
    """
    h, a, b, alpha = _map_params(h, a, b, alpha)
    ea = np.asarray(e, dtype=np.float64)
    out = ea + h * a - (h * b) * (np.sign(ea) * np.abs(ea) ** alpha)
    return float(out) if out.ndim == 0 else out


def shifted_map(z, h, a, b, alpha):
    """One step of (5): ``z+ = z + h*(a - b*[z + e_eq]^alpha)``, z = e - e_eq.

    This is the curve z+ versus z of Figs. 1 and 3.

    Parameters
    ----------
    z : float or array_like
        Shifted error(s) ``e - e_eq``.
    h, a, b, alpha : float
        As in :func:`error_map`.

    Returns
    -------
    float or ndarray
        z+ (float64), shaped like ``z``.

    Examples
    --------
    >>> abs(shifted_map(0.0, 1.0, 1e-3, 1.7783, 0.75)) < 1e-15   # e_eq is fixed
    True
    """
    h, a, b, alpha = _map_params(h, a, b, alpha)
    eeq = equilibrium(a, b, alpha)
    za = np.asarray(z, dtype=np.float64)
    u = za + eeq
    out = za + h * a - (h * b) * (np.sign(u) * np.abs(u) ** alpha)
    return float(out) if out.ndim == 0 else out


#: |z| beyond which an iteration of (5) is declared divergent
DIVERGED = 1e100


def iterate_map(z0, h, a, b, alpha, n):
    """Iterate (5) ``n`` times from ``z0`` (numba kernel, no allocation in the loop).

    Parameters
    ----------
    z0 : float
        Initial shifted error z(0) = e(0) - e_eq.
    h, a, b, alpha : float
        As in :func:`error_map`.
    n : int
        Number of steps, >= 1.

    Returns
    -------
    ndarray, shape (n + 1,)
        z_0, ..., z_n (the time of z_k is k*h seconds). Once |z| exceeds
        :data:`DIVERGED` (1e100) the remaining entries are NaN: the map diverged.

    Examples
    --------
    >>> z = iterate_map(1.0, 1.0, 1e-3, 1.7783, 0.75, 400)
    >>> round(float(abs(z[-1])), 2)
    0.63
    """
    z0 = check_real("z0", z0, _REAL)
    h, a, b, alpha = _map_params(h, a, b, alpha)
    n = check_real("n", n, _COUNT)
    out = np.empty(n + 1)
    iterate_kernel(z0, h * a, h * b, alpha, equilibrium(a, b, alpha), DIVERGED, out)
    return out


@dataclass(frozen=True)
class LimitCycle:
    """The limit cycle reached by (5) (Figs. 1-2), measured by :func:`limit_cycle`.

    Attributes
    ----------
    z_os1, z_os2 : float
        Lowest and highest z on the cycle (the green and magenta diamonds of
        Fig. 1), in the unit of e.
    amplitude : float
        ``(z_os2 - z_os1)/2``: half the peak-to-peak oscillation, the quantity
        bound (9) estimates (about 0.625 for the parameters of Fig. 1).
    max_abs : float
        ``max(|z_os1|, |z_os2|)``.
    period : int
        Number of steps of the cycle (2 for Fig. 1), 0 if none was found.
    transient : int
        Step from which the orbit is on the cycle.
    found : bool
        Whether a periodic orbit was detected within ``n_max`` steps.
    z : ndarray
        The whole orbit z_0..z_n.
    """

    z_os1: float
    z_os2: float
    amplitude: float
    max_abs: float
    period: int
    transient: int
    found: bool
    z: np.ndarray = field(repr=False)


def limit_cycle(h, a, b, alpha, z0=0.2, n_max=20000, max_period=64, rtol=1e-9):
    """Detect and measure the limit cycle of (5) for 0 < alpha < 1 (Section II-A, Case 1).

    Iterates (5) from ``z0`` and looks, on the last quarter of the orbit, for
    the smallest period p <= ``max_period`` such that
    ``|z_{k+p} - z_k| <= rtol*max|z|`` there.

    Parameters
    ----------
    h, a, b : float
        As in :func:`error_map` (only h*a and h*b matter).
    alpha : float
        Exponent, 0 < alpha < 1 (the equilibrium is then unstable and the map
        oscillates).
    z0 : float
        Initial shifted error (the black bullet of Fig. 1 is 0.2).
    n_max : int
        Steps iterated, >= 8.
    max_period : int
        Longest period looked for.
    rtol : float
        Relative tolerance of the periodicity test.

    Returns
    -------
    LimitCycle
        If no period is found, ``found`` is False and the extremes are those
        of the last quarter of the orbit.

    Examples
    --------
    >>> c = limit_cycle(1.0, 1e-3, 1.7783, 0.75)
    >>> c.period, round(c.amplitude, 4), round(bound9(1.0, 1e-3, 1.7783, 0.75), 4)
    (2, 0.625, 0.625)
    """
    h, a, b, alpha = _map_params(h, a, b, alpha, _ALPHA_SUB)
    n_max = check_real("n_max", n_max, Range(8, 10**9, integer=True))
    max_period = check_real("max_period", max_period, Range(1, 10**6, integer=True))
    rtol = check_real("rtol", rtol, POSITIVE)
    z = iterate_map(z0, h, a, b, alpha, n_max)
    if not np.all(np.isfinite(z)):  # cannot happen for alpha < 1, kept as a guard
        raise ValueError(f"the map (5) diverged from z0={z0!r}")
    tail = z[-(n_max // 4):]
    scale = max(float(np.max(np.abs(tail))), 1e-300)
    period = 0
    for p in range(1, min(max_period, tail.size // 2) + 1):
        if np.max(np.abs(tail[p:] - tail[:-p])) <= rtol * scale:
            period = p
            break
    if period:
        last = z[-period:]
        # first step from which the orbit repeats this cycle within tolerance
        d = np.abs(z[: z.size - period] - z[period:])
        bad = np.flatnonzero(d > rtol * scale)
        transient = int(bad[-1] + 1) if bad.size else 0
    else:
        last = tail
        transient = z.size
    lo, hi = float(np.min(last)), float(np.max(last))
    return LimitCycle(lo, hi, 0.5 * (hi - lo), max(abs(lo), abs(hi)), period, transient, bool(period), z)


def quarter(z, zp):
    """Quarter of the (z, z+) plane of Fig. 1 that each point lies in.

    The red lines of Fig. 1 are the diagonals z+ = z and z+ = -z; they cut the
    plane into four quarters, numbered counter-clockwise from the top:

    - 1: ``z+ > |z|`` (top) and 3: ``z+ < -|z|`` (bottom), where
      ``|z+| > |z|``: the iteration moves away from 0, unstable;
    - 2: ``z < -|z+|`` (left) and 4: ``z > |z+|`` (right), where
      ``|z+| < |z|``: the iteration contracts, stable.

    Parameters
    ----------
    z, zp : array_like
        Coordinates (broadcast together).

    Returns
    -------
    ndarray of int
        1..4, or 0 on the diagonals themselves (``|z+| = |z|``).

    Examples
    --------
    >>> quarter([0.0, -1.0, 0.0, 1.0, 1.0], [1.0, 0.0, -1.0, 0.0, 1.0]).tolist()
    [1, 2, 3, 4, 0]
    """
    za, pa = np.broadcast_arrays(np.asarray(z, dtype=np.float64), np.asarray(zp, dtype=np.float64))
    q = np.zeros(za.shape, dtype=np.int64)
    q[pa > np.abs(za)] = 1
    q[za < -np.abs(pa)] = 2
    q[pa < -np.abs(za)] = 3
    q[za > np.abs(pa)] = 4
    return q


#: whether the iteration contracts (True) in each quarter of :func:`quarter`
QUARTER_STABLE = {1: False, 2: True, 3: False, 4: True}


def bound9(h, a, b, alpha):
    """Bound (9) on the oscillation of (5): ``max((h*b/2)^(1/(1-alpha)), h*|a|/2)``.

    (9) is the majorant of the intersection z_int of the curve z+(z) with the
    line z+ = -z, i.e. the amplitude of the symmetric 2-cycle; it is an
    estimate of the limit cycle's half peak-to-peak amplitude (exact for
    a = 0), not a strict bound on max|z| (for Fig. 1, max|z| exceeds it by
    0.1 %).

    Parameters
    ----------
    h, a, b : float
        As in :func:`error_map`.
    alpha : float
        0 < alpha < 1.

    Returns
    -------
    float
        The bound, in the unit of e.

    Examples
    --------
    >>> round(bound9(1.0, 1e-3, 1.7783, 0.75), 6)
    0.625029
    """
    h, a, b, alpha = _map_params(h, a, b, alpha, _ALPHA_SUB)
    return max((h * b / 2.0) ** (1.0 / (1.0 - alpha)), h * abs(a) / 2.0)


def bound10(h, a, b, alpha):
    """Bound (10), the worst case of Section II-A: ``(h*b)^(1/(1-alpha))``.

    Parameters
    ----------
    h, a, b, alpha : float
        As in :func:`bound9` (a is unused: (10) does not depend on it).

    Returns
    -------
    float
        ``(h*b)^(1/(1-alpha))``, in the unit of e.

    Examples
    --------
    >>> round(bound10(1.0, 1e-3, 1.7783, 0.75), 3)
    10.0
    """
    h, a, b, alpha = _map_params(h, a, b, alpha, _ALPHA_SUB)
    return (h * b) ** (1.0 / (1.0 - alpha))


@dataclass(frozen=True)
class AttractionDomain:
    """Attraction domain of e_eq for alpha > 1 (Fig. 3), from :func:`attraction_domain`.

    Attributes
    ----------
    z_minus, z_plus : float
        The nonzero intersections of the curve z+(z) of (5) with the line
        z+ = -z (the green and magenta diamonds of Fig. 3), z_minus < 0 < z_plus.
        NaN if the equilibrium is unstable.
    inner : float
        ``min(|z_minus|, z_plus)``: from every |z(0)| < inner the iteration
        converges to 0 (e to e_eq).
    outer : float
        ``max(|z_minus|, z_plus)``: from every |z(0)| > outer it diverges.
        Between the two radii the outcome depends on the start.
    slope : float
        Derivative of (5) at z = 0, ``1 - alpha*h*b*|e_eq|^(alpha-1)``; the
        equilibrium is stable iff |slope| < 1.
    stable : bool
        Whether e_eq is locally stable.
    """

    z_minus: float
    z_plus: float
    inner: float
    outer: float
    slope: float
    stable: bool

    def contains(self, z) -> np.ndarray:
        """Whether each z lies strictly between the diamonds (z_minus < z < z_plus)."""
        za = np.asarray(z, dtype=np.float64)
        return (za > self.z_minus) & (za < self.z_plus)


def _convex_root(g, lo):
    """Root above ``lo`` of a convex g with g(lo) < 0 and g -> +inf."""
    hi = max(2.0 * lo, 1.0)
    while g(hi) <= 0.0:
        hi *= 2.0
        if hi > 1e300:
            raise ValueError("no intersection with z+ = -z was found")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if g(mid) > 0.0:
            hi = mid
        else:
            lo = mid
        if hi - lo <= 4.0 * _EPS * hi:
            break
    return 0.5 * (lo + hi)


def attraction_domain(h, a, b, alpha):
    """The attraction domain of e_eq for alpha > 1 (Section II-A, Case 2, Fig. 3).

    The diamonds of Fig. 3 are the nonzero solutions of z+(z) = -z for (5),
    i.e. of ``2z + h*a = h*b*[z + e_eq]^alpha``. Between them the curve stays
    in the stable quarters 2 and 4 (|z+| < |z|), outside it enters the
    unstable ones; with ``r = min(|z_minus|, z_plus)`` the interval
    ``|z| < r`` is invariant and |z| decreases strictly there, so z -> 0; for
    ``|z| > max(|z_minus|, z_plus)`` |z| increases strictly and the
    iteration diverges.

    Parameters
    ----------
    h, a, b : float
        As in :func:`error_map`; ``a`` must be nonzero and ``2*|e_eq| > h*|a|``
        (true whenever e_eq is stable and h*b is not huge).
    alpha : float
        alpha > 1.

    Returns
    -------
    AttractionDomain
        With NaN diamonds and zero radii if e_eq is unstable.

    Examples
    --------
    >>> d = attraction_domain(1.0, 1e-3, 1.7783, 2.0)
    >>> round(d.z_minus, 3), round(d.z_plus, 3), d.stable
    (-1.171, 1.077, True)
    """
    h, a, b, alpha = _map_params(h, a, b, alpha, _ALPHA_SUPER)
    if a == 0.0:
        raise ValueError("a=0.0 is not allowed here: with alpha > 1 and a = 0 the equilibrium 0 is "
                         "only marginally stable (slope 1); give a nonzero a")
    sgn = 1.0 if a > 0 else -1.0
    ha, hb = h * abs(a), h * b  # work with a > 0; mirror at the end
    eeq = (ha / hb) ** (1.0 / alpha)
    slope = 1.0 - alpha * hb * eeq ** (alpha - 1.0)
    stable = abs(slope) < 1.0
    if not stable or not 2.0 * eeq > ha:
        return AttractionDomain(math.nan, math.nan, 0.0, 0.0, slope, False)
    # right diamond: u = z + e_eq > e_eq solves hb*u^alpha - 2u + 2*e_eq - ha = 0 (convex in u)
    u_plus = _convex_root(lambda u: hb * u**alpha - 2.0 * u + 2.0 * eeq - ha, eeq * (1.0 + 1e-12) + 1e-300)
    # left diamond: v = -(z + e_eq) > 0 solves hb*v^alpha - 2v - 2*e_eq + ha = 0 (convex, negative at 0)
    v_minus = _convex_root(lambda v: hb * v**alpha - 2.0 * v - 2.0 * eeq + ha, 0.0)
    zp, zm = u_plus - eeq, -v_minus - eeq
    if sgn < 0:
        zp, zm = -zm, -zp
    return AttractionDomain(zm, zp, min(-zm, zp), max(-zm, zp), slope, True)
