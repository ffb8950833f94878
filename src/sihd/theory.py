"""Section II and Theorems 1-2 of the paper, as functions and simulators.

Nothing here plots (figures live in :mod:`sihd.plots.theory`). The module
has four parts, in the order of the paper:

1. The scalar explicit-Euler error map (4)-(5) of Section II-A: iterate it
   (:func:`iterate_map`), its equilibrium e_eq (:func:`equilibrium`), its
   limit cycle z_os1, z_os2 (:func:`limit_cycle`), the quarters of the
   (z, z+) plane of Fig. 1 (:func:`quarter`), the oscillation bounds (9) and
   (10) for 0 < alpha < 1 (:func:`bound9`, :func:`bound10`) and the
   attraction domain of Fig. 3 for alpha > 1 (:func:`attraction_domain`).
2. Theorem 1 (SIHD-1): the set SD (20) (:func:`sd_radius`), the quantities
   e_2O1, e_2O2 (22)-(23) (:func:`theorem1_e2O`) and the sets SD_1, SD_2
   (:func:`theorem1_bounds`); the conditions (26)-(27)
   (:func:`check_conditions`) and a gain that satisfies them
   (:func:`propose_lambda1_mu`).
3. Theorem 2 (SIHD-2): |e2| <= h*p_M, |e1| <= h^2*p_M (:func:`theorem2_bounds`).
4. A simulator of the error dynamics of any scheme of :mod:`sihd.schemes` on
   the double integrator (13) (:func:`double_integrator`,
   :func:`simulate_error_dynamics`).

Notation: ``[x]^a = |x|^a sign(x)``; ``h`` is the sampling period in seconds.
In the map (4) only the products ``h*a`` and ``h*b`` matter; the functions
take ``h``, ``a`` and ``b`` separately so that time axes are in seconds.

Where this module departs from the printed text
-----------------------------------------------
- (22)-(23) as printed, ``p_M*l1/(l2*mu*h^(alpha-1)) -+ l2*mu*h^alpha/l1``
  (over 2 in (23)), drop the exponents of the scalar analysis they come
  from: in the proof, (29) is the map (4) with ``a = p`` and
  ``b = l2*mu*h^(alpha-1)/l1``, whose equilibrium is ``(a/b)^(1/alpha)`` (32)
  and whose oscillation is bounded through (9)-(10) by powers
  ``1/(1-alpha)`` of ``h*b``. The printed forms are not even homogeneous in
  the unit of the signal, and simulation violates them for admissible gains
  (e.g. the paper's own SIHD-1 gains at h = 1e-3 s). The default reading
  ``"eq10"`` of :func:`theorem1_bounds` restores the exponents:
  ``e_2O1 = e_2eq + (h*b)^(1/(1-alpha))`` (from (10)) and
  ``e_2O2 = e_2eq + max((h*b/2)^(1/(1-alpha)), h*p_M/2)`` (from (9)),
  with ``e_2eq = (p_M/b)^(1/alpha)`` (32). For 1/2 <= alpha < 1 the interval
  ``|e2| <= e_2eq + (h*b)^(1/(1-alpha))`` is invariant and attracting for
  (29) with any |p| <= p_M (see :func:`theorem1_bounds`, Notes), so the
  bound holds without Assumption 2.2.
- (27) as printed is ``T > max(X - T, X)`` with ``T > 0``: its maximum is
  always X, so (27) is ``X < T``, which is exactly Theorem 1's hypothesis
  ``h*e_2M in SD``. (26) implies it.
- Which true sample an estimate is compared with (see
  :func:`simulate_error_dynamics`): the explicit and semi-implicit schemes
  predict. After sample y(k) their state estimates x(k+1) of (13), and the
  next error e1 = y(k+1) - x1 is the paper's e1^+ of (14), (21), (38). The
  implicit schemes (ImplicitLevant, ImplicitHomogeneous) estimate x(k), the
  sample they have just used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba as nb
import numpy as np

from ._validation import POSITIVE, THETA, Range, check_real

__all__ = [
    "signed_power", "equilibrium", "error_map", "shifted_map", "iterate_map", "LimitCycle",
    "limit_cycle", "quarter", "QUARTER_STABLE", "bound9", "bound10", "AttractionDomain",
    "attraction_domain", "sd_radius", "theorem1_e2O", "Bounds", "theorem1_bounds",
    "theorem2_bounds", "Condition", "ConditionReport", "check_conditions", "propose_lambda1_mu",
    "double_integrator", "ErrorSimulation", "simulate_error_dynamics", "alignment_of",
    "THEOREM1_READINGS",
]

_EPS = np.finfo(np.float64).eps
_ALPHA_SUB = Range(0.0, 1.0, lo_closed=False, hi_closed=False)  # 0 < alpha < 1
_ALPHA_SUPER = Range(1.0, math.inf, lo_closed=False)  # alpha > 1
_ALPHA_ANY = Range(0.0, math.inf, lo_closed=False)
_ALPHA_SIHD = Range(0.5, 1.0, hi_closed=False)  # the SIHD schemes: [1/2, 1)
_REAL = Range()
_NONNEG = Range(0.0, math.inf)
_COUNT = Range(1, 10**9, integer=True)


# =====================================================================
# 1. Section II-A: the scalar explicit Euler map (4)-(5)
# =====================================================================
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


@nb.njit(cache=True, nogil=True)
def _iterate_kernel(z0, ha, hb, alpha, eeq, out):
    """Fill ``out`` with z_0..z_n of (5); return the count of finite iterates."""
    n = out.shape[0]
    z = z0
    out[0] = z
    for k in range(1, n):
        u = z + eeq
        if u > 0.0:
            p = u**alpha
        elif u < 0.0:
            p = -((-u) ** alpha)
        else:
            p = 0.0
        z = z + ha - hb * p
        if not (abs(z) <= DIVERGED):
            for j in range(k, n):
                out[j] = math.nan
            return k
        out[k] = z
    return n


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
    _iterate_kernel(z0, h * a, h * b, alpha, equilibrium(a, b, alpha), out)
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
    h, a, b : float
        As in :func:`error_map` (a is unused: (10) does not depend on it).
    alpha : float
        0 < alpha < 1.

    Returns
    -------
    float
        The bound, in the unit of e.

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


# =====================================================================
# 2. Theorem 1 (SIHD-1) and the conditions (26)-(27)
# =====================================================================
def _gains(h, lambda1, mu, alpha, theta1=0.0):
    return (
        check_real("h", h, POSITIVE),
        check_real("lambda1", lambda1, POSITIVE),
        check_real("mu", mu, POSITIVE),
        check_real("alpha", alpha, _ALPHA_SIHD),
        check_real("theta1", theta1, THETA),
    )


def sd_radius(h, lambda1, mu, alpha, theta1=0.0):
    """Radius of the set SD (20): ``SD = {|e1| < (lambda1*mu*h/(1-theta1))^(1/(1-alpha))}``.

    Inside SD the projector N1 (18), (36) is unsaturated and E1 = 1 (19).
    With theta1 > 0 this is the Section V projector as read in NOTES.md.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    lambda1, mu : float
        Gains, > 0.
    alpha : float
        1/2 <= alpha < 1.
    theta1 : float
        0 <= theta1 < 1.

    Returns
    -------
    float
        The radius, in the unit of the signal (``inf`` if it overflows).

    Examples
    --------
    >>> round(sd_radius(1e-2, 10.0, 1.0, 0.5), 12)
    0.01
    """
    h, lambda1, mu, alpha, theta1 = _gains(h, lambda1, mu, alpha, theta1)
    lg = (math.log(lambda1) + math.log(mu) + math.log(h) - math.log1p(-theta1)) / (1.0 - alpha)
    return math.exp(lg) if lg < 709.0 else math.inf


def _t1_parts(h, lambda1, lambda2, mu, alpha, p_M):
    """a/b, h*b and e_2eq of the map (29) (b = l2*mu*h^(alpha-1)/l1, a = p_M)."""
    hb = lambda2 * mu * h**alpha / lambda1
    a_over_b = p_M * lambda1 / (lambda2 * mu * h ** (alpha - 1.0))
    return a_over_b, hb, a_over_b ** (1.0 / alpha)


def _t1_args(h, lambda1, lambda2, mu, alpha, p_M):
    h, lambda1, mu, alpha, _ = _gains(h, lambda1, mu, alpha)
    return h, lambda1, check_real("lambda2", lambda2, POSITIVE), mu, alpha, check_real("p_M", p_M, POSITIVE)


#: the readings of (22)-(23) offered by :func:`theorem1_e2O` and :func:`theorem1_bounds`
THEOREM1_READINGS = ("eq10", "eq9", "printed")


def theorem1_e2O(h, lambda1, lambda2, mu, alpha, p_M, reading="eq10"):
    """Theorem 1's e_2O1 (22) and e_2O2 (23).

    In the proof, on SD the error e2 follows (29), the map (4) with
    ``a = p`` and ``b = lambda2*mu*h^(alpha-1)/lambda1``; e_2O1 and e_2O2
    bound its steady-state oscillation around e_2eq (32).

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    lambda1, lambda2, mu : float
        Gains of SIHD-1, > 0.
    alpha : float
        1/2 <= alpha < 1.
    p_M : float
        Bound of the perturbation, |p| <= p_M (Assumption 1), unit/s^2.
    reading : {"eq10", "eq9", "printed"}
        ``"printed"``: (22)-(23) exactly as printed,
        ``e_2O1 = |a/b - h*b|``, ``e_2O2 = a/b + h*b/2`` (with a = p_M);
        not homogeneous in the signal's unit and violated by simulation for
        admissible gains. ``"eq10"`` (default) and ``"eq9"`` restore the
        exponents of the scalar analysis: ``e_2O1 = e_2eq + (h*b)^(1/(1-alpha))``
        (from (10)), ``e_2O2 = e_2eq + max((h*b/2)^(1/(1-alpha)), h*p_M/2)``
        (from (9)), with ``e_2eq = (a/b)^(1/alpha)`` (32). Both readings
        return the same pair; they differ in :func:`theorem1_bounds`.

    Returns
    -------
    (float, float)
        e_2O1, e_2O2 in unit/s.
    """
    h, lambda1, lambda2, mu, alpha, p_M = _t1_args(h, lambda1, lambda2, mu, alpha, p_M)
    if reading not in THEOREM1_READINGS:
        raise ValueError(f"reading={reading!r} is not allowed: reading must be one of {list(THEOREM1_READINGS)}")
    a_over_b, hb, e2eq = _t1_parts(h, lambda1, lambda2, mu, alpha, p_M)
    if reading == "printed":
        return abs(a_over_b - hb), a_over_b + hb / 2.0
    k = 1.0 / (1.0 - alpha)
    return e2eq + hb**k, e2eq + max((hb / 2.0) ** k, h * p_M / 2.0)


@dataclass(frozen=True)
class Bounds:
    """Predicted steady-state sets |e1| <= e1, |e2| <= e2 of a theorem.

    Attributes
    ----------
    e1 : float
        Bound on |e1| (unit of the signal): SD_1 (34) or SD'_1.
    e2 : float
        Bound on |e2| (unit/s): SD_2 (33) or SD'_2.
    theorem : str
        ``"Theorem 1"`` or ``"Theorem 2"``.
    reading : str
        Which reading of the printed formulas (see :func:`theorem1_bounds`).
    """

    e1: float
    e2: float
    theorem: str
    reading: str = "printed"


def theorem1_bounds(h, lambda1, lambda2, mu, alpha, p_M, reading="eq10"):
    """Theorem 1: the sets SD_1 (34) and SD_2 (33) that SIHD-1's errors reach.

    ``SD_2 = {|e2| <= E}`` and ``SD_1 = {|e1| <= h*E}`` (from (28),
    e1+ = h*e2+ on SD), where E depends on ``reading``:

    - ``"printed"``: ``E = max(e_2O1, e_2O2)`` with (22)-(23) as printed;
    - ``"eq10"`` (default): ``E = max(e_2O1, e_2O2)`` with the exponents
      restored (:func:`theorem1_e2O`); a proven bound (Notes);
    - ``"eq9"``: ``E = e_2O2`` only, the (9)-based asymptotic estimate
      ``e_2eq + (h*b/2)^(1/(1-alpha))``: close to the measured steady state
      for constant p but not a strict bound (exceeded by about 1e-4
      relative at the paper's gains).

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    lambda1, lambda2, mu : float
        Gains of SIHD-1, > 0.
    alpha : float
        1/2 <= alpha < 1.
    p_M : float
        |p| <= p_M, unit/s^2.
    reading : {"eq10", "eq9", "printed"}

    Returns
    -------
    Bounds

    Notes
    -----
    Why ``"eq10"`` holds. Let ``B = (h*b)^(1/(1-alpha))`` and
    ``M = e_2eq + B`` (e_2eq = (p_M/b)^(1/alpha)), and ``f(e) = e + h*p - h*b*[e]^alpha``
    the map (29) with any |p| <= p_M. On [0, M], ``f(e) <= e + h*p_M - h*b*e^alpha``,
    a convex function whose maximum is at an end: ``h*p_M <= max(e_2eq, B) <= M``
    or ``M + h*p_M - h*b*M^alpha <= M``. Also ``f(e) >= -h*p_M - c*B`` with
    ``c = alpha^(alpha/(1-alpha))*(1-alpha)``, and ``h*p_M + c*B <= M`` holds
    when ``c <= 1/2``, i.e. for every alpha in [1/2, 1) (c <= 1/4). By oddness
    [-M, M] is invariant. Outside it |e| decreases by at least
    ``h*b*(M^alpha - e_2eq^alpha) > 0`` per step without jumping over
    [-M, M], so it is entered in finite time. With e1 = h*e2 on SD (28),
    |e1| <= h*M follows. Slow variation of p (Assumption 2.2) is not needed.

    Examples
    --------
    The paper's SIHD-1 gains at h = 2e-4 s, p_M = 4200 V/s^2 (the RC test):

    >>> b = theorem1_bounds(2e-4, 1e6, 1e6, 400.0, 0.64, 4200.0)
    >>> round(b.e2, 3), round(theorem1_bounds(2e-4, 1e6, 1e6, 400.0, 0.64, 4200.0, "eq9").e2, 3)
    (4.815, 0.982)
    """
    if reading not in THEOREM1_READINGS:
        raise ValueError(f"reading={reading!r} is not allowed: reading must be one of {list(THEOREM1_READINGS)}")
    h = check_real("h", h, POSITIVE)
    e2O1, e2O2 = theorem1_e2O(h, lambda1, lambda2, mu, alpha, p_M, reading=reading)
    e2 = e2O2 if reading == "eq9" else max(e2O1, e2O2)
    return Bounds(h * e2, e2, "Theorem 1", reading)


def theorem2_bounds(h, p_M):
    """Theorem 2 (SIHD-2, theta = 0): ``SD'_1 = {|e1| <= h^2*p_M}``, ``SD'_2 = {|e2| <= h*p_M}``.

    On the linear regime of SIHD-2 (e1 in SD, N2 unsaturated) the step is
    dead-beat: e2 = h*p(k+1) and e1 = h^2*p(k+1) exactly (the end of the
    proof of Theorem 2), so the bounds are attained by a constant p = +-p_M.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    p_M : float
        |p| <= p_M, unit/s^2.

    Returns
    -------
    Bounds

    Examples
    --------
    >>> b = theorem2_bounds(0.01, 3.0)
    >>> round(b.e1, 12), round(b.e2, 12)
    (0.0003, 0.03)
    """
    h = check_real("h", h, POSITIVE)
    p_M = check_real("p_M", p_M, POSITIVE)
    return Bounds(h * h * p_M, h * p_M, "Theorem 2", "printed")


@dataclass(frozen=True)
class Condition:
    """One checked inequality ``lhs < rhs`` (or ``<=``), named after the paper."""

    name: str
    holds: bool
    lhs: float
    rhs: float
    text: str


@dataclass(frozen=True)
class ConditionReport:
    """Which convergence conditions hold, from :func:`check_conditions`.

    Attributes
    ----------
    conditions : tuple of Condition
        In order: "(26)", "(27)", "h*e2M in SD" and, when the extra arguments
        were given, the theorem-specific ones.
    sd : float
        Radius of SD (20), unit of the signal.
    """

    conditions: tuple
    sd: float

    @property
    def holds(self) -> bool:
        """True when every condition holds."""
        return all(c.holds for c in self.conditions)

    @property
    def failed(self) -> list[str]:
        """Names of the conditions that fail."""
        return [c.name for c in self.conditions if not c.holds]

    def __getitem__(self, name: str) -> Condition:
        for c in self.conditions:
            if c.name == name:
                return c
        raise KeyError(name)

    def summary(self) -> str:
        """One line per condition: name, holds/fails, both sides."""
        return "\n".join(
            f"{c.name}: {'holds' if c.holds else 'FAILS'} ({c.lhs:.6g} vs {c.rhs:.6g}; {c.text})"
            for c in self.conditions
        )


def check_conditions(h, lambda1, mu, alpha, e2M, *, lambda2=None, p_M=None, theorem=None):
    """Check the convergence conditions (26), (27) of Theorem 1 and the hypotheses.

    With ``g = lambda1*mu``, ``X = (e2M/g)^(1/alpha)`` (the equilibrium of the
    e1 map outside SD in the worst case |e2| = e2M) and
    ``T = (g*h)^(1/(1-alpha))`` (the radius of SD (20)):

    - (26): ``X + (h*g/2)^(1/(1-alpha)) < T`` (the e1 oscillation, bound (9),
      fits inside SD);
    - (27): ``T > max(X - T, X)``, i.e. ``X < T`` (bound (10) reading);
    - "h*e2M in SD": ``h*e2M < T``, the hypothesis of Theorem 1. It is
      equivalent to (27) (both say ``g > e2M^(1-alpha)*h^(-alpha)``) and is
      what makes e1 reach SD in finite time: outside SD, |e1| decreases by
      at least ``T - h*e2M`` per step and cannot jump past -T.

    With ``theorem="Theorem 1"`` (needs lambda2, p_M) it adds
    "e2M >= SD_2": e2M at least the SD_2 bound (33) (read ``"eq10"``), as the
    proof requires; then h*e2M in SD keeps the steady oscillation inside SD.
    With ``theorem="Theorem 2"`` (needs lambda2, p_M) it adds
    "h^2*p_M in N2 window": ``h^2*p_M < (lambda2*mu^2*h^2)^(1/(2-2alpha))`` (the
    "lambda2 sufficiently large" of the proof: the steady state e1 = h^2*p
    leaves N2 (37) unsaturated) and "e2M >= h*p_M".

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    lambda1, mu : float
        Gains, > 0.
    alpha : float
        1/2 <= alpha < 1.
    e2M : float
        Bound on |e2| over the whole run (unit/s), > 0; the paper takes
        ``2*ydot_M`` (Assumption 2.1).
    lambda2 : float, optional
        Second gain, > 0 (needed for the theorem-specific conditions).
    p_M : float, optional
        Bound of |p| (unit/s^2), > 0 (same).
    theorem : {None, "Theorem 1", "Theorem 2"}
        Which theorem's extra hypotheses to add.

    Returns
    -------
    ConditionReport

    Examples
    --------
    >>> r = check_conditions(1e-3, propose_lambda1_mu(1e-3, 0.75, 5.0), 1.0, 0.75, 5.0)
    >>> r.holds, r.failed
    (True, [])
    >>> check_conditions(1e-3, 10.0, 1.0, 0.75, 5.0).failed
    ['(26)', '(27)', 'h*e2M in SD']
    """
    h, lambda1, mu, alpha, _ = _gains(h, lambda1, mu, alpha)
    e2M = check_real("e2M", e2M, POSITIVE)
    if theorem not in (None, "Theorem 1", "Theorem 2"):
        raise ValueError(f"theorem={theorem!r} is not allowed: theorem must be None, 'Theorem 1' or 'Theorem 2'")
    g = lambda1 * mu
    k = 1.0 / (1.0 - alpha)
    T = sd_radius(h, lambda1, mu, alpha)
    X = (e2M / g) ** (1.0 / alpha)
    z9 = (h * g / 2.0) ** k
    conds = [
        Condition("(26)", X + z9 < T, X + z9, T, "|e2M/(l1*mu)|^(1/a) + |h*l1*mu/2|^(1/(1-a)) < |l1*mu*h|^(1/(1-a))"),
        Condition("(27)", max(X - T, X) < T, max(X - T, X), T, "|l1*mu*h|^(1/(1-a)) > max(X - T, X), i.e. X < T"),
        Condition("h*e2M in SD", h * e2M < T, h * e2M, T, "Theorem 1 hypothesis h*e_2M in SD (20)"),
    ]
    if theorem is not None:
        if lambda2 is None or p_M is None:
            raise TypeError(f"theorem={theorem!r} needs lambda2 and p_M")
        lambda2 = check_real("lambda2", lambda2, POSITIVE)
        p_M = check_real("p_M", p_M, POSITIVE)
        if theorem == "Theorem 1":
            sd2 = theorem1_bounds(h, lambda1, lambda2, mu, alpha, p_M).e2
            conds.append(Condition("e2M >= SD_2", e2M >= sd2, sd2, e2M,
                                   "e_2M chosen larger than e_2O1, e_2O2 (proof of Theorem 1, eq10 reading)"))
        else:
            lg = (math.log(lambda2) + 2.0 * (math.log(mu) + math.log(h))) / (2.0 - 2.0 * alpha)
            thr2 = math.exp(lg) if lg < 709.0 else math.inf
            conds.append(Condition("h^2*p_M in N2 window", h * h * p_M < thr2, h * h * p_M, thr2,
                                   "lambda2 large enough: |e1| = h^2*p leaves N2 (37) unsaturated"))
            conds.append(Condition("e2M >= h*p_M", e2M >= h * p_M, h * p_M, e2M, "e_2M covers the steady state"))
    return ConditionReport(tuple(conds), T)


def propose_lambda1_mu(h, alpha, e2M, margin=2.0, condition="(26)"):
    """The product lambda1*mu that satisfies (26) (or (27)) with a margin.

    Both conditions are homogeneous in ``g = lambda1*mu``: (26) holds iff
    ``g > e2M^(1-alpha) * h^(-alpha) * c^(-alpha*(1-alpha))`` with
    ``c = 1 - 2^(-1/(1-alpha))``, and (27) iff ``g > e2M^(1-alpha) * h^(-alpha)``.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    alpha : float
        1/2 <= alpha < 1.
    e2M : float
        Bound on |e2| (unit/s), > 0.
    margin : float
        Factor > 1 applied to the threshold (the inequalities are strict).
    condition : {"(26)", "(27)"}

    Returns
    -------
    float
        ``margin`` times the smallest admissible lambda1*mu.

    Examples
    --------
    >>> g = propose_lambda1_mu(1e-3, 0.75, 5.0, margin=1.0 + 1e-9)
    >>> check_conditions(1e-3, g, 1.0, 0.75, 5.0)["(26)"].holds
    True
    >>> check_conditions(1e-3, g / (1.0 + 1e-6), 1.0, 0.75, 5.0)["(26)"].holds
    False
    """
    h = check_real("h", h, POSITIVE)
    alpha = check_real("alpha", alpha, _ALPHA_SIHD)
    e2M = check_real("e2M", e2M, POSITIVE)
    margin = check_real("margin", margin, Range(1.0, math.inf, lo_closed=False))
    if condition not in ("(26)", "(27)"):
        raise ValueError(f"condition={condition!r} is not allowed: condition must be '(26)' or '(27)'")
    g = e2M ** (1.0 - alpha) * h ** (-alpha)
    if condition == "(26)":
        c = -math.expm1(-math.log(2.0) / (1.0 - alpha))
        g *= c ** (-alpha * (1.0 - alpha))
    return margin * g


# =====================================================================
# 3. The double integrator (13) and the simulator of the error dynamics
# =====================================================================
@nb.njit(cache=True, nogil=True)
def _double_integrator_kernel(h, p, x10, x20, x1, x2):
    x1[0] = x10
    x2[0] = x20
    for k in range(1, p.shape[0]):
        x2[k] = x2[k - 1] + h * p[k]
        x1[k] = x1[k - 1] + h * x2[k]


def double_integrator(h, p, x1_0=0.0, x2_0=0.0):
    """The implicit Euler discretization (13) of the double integrator (11).

    ``x2(k+1) = x2(k) + h*p(k+1)``, ``x1(k+1) = x1(k) + h*x2(k+1)``, y = x1.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    p : array_like, shape (n,)
        The perturbation p(t_k) at t_k = k*h (p[0] is unused), unit/s^2.
    x1_0, x2_0 : float
        Initial state x(0).

    Returns
    -------
    (ndarray, ndarray)
        x1 and x2, shape (n,), float64.

    Examples
    --------
    >>> x1, x2 = double_integrator(0.5, [0.0, 2.0, 2.0])
    >>> x1.tolist(), x2.tolist()
    ([0.0, 0.5, 1.5], [0.0, 1.0, 2.0])
    """
    h = check_real("h", h, POSITIVE)
    pa = np.ascontiguousarray(np.asarray(p, dtype=np.float64))
    if pa.ndim != 1 or pa.size < 1 or not np.all(np.isfinite(pa)):
        raise ValueError(f"p must be a finite 1-D array with at least 1 value, got shape {pa.shape}")
    x1 = np.empty(pa.size)
    x2 = np.empty(pa.size)
    _double_integrator_kernel(h, pa, check_real("x1_0", x1_0, _REAL), check_real("x2_0", x2_0, _REAL), x1, x2)
    return x1, x2


#: schemes whose state after y(k) estimates x(k) (implicit Euler); others estimate x(k+1)
_SAME_SAMPLE = ("implicit_levant", "implicit_homogeneous")


def alignment_of(scheme) -> int:
    """Which true sample the state after y(k) estimates: 1 for x(k+1), 0 for x(k).

    Explicit (14) and semi-implicit (17), (35) schemes update
    ``x1 <- x1 + h*(x2 + ...)``: an Euler step forward, so their state after
    y(k) is the estimate of x(k+1) and the next innovation y(k+1) - x1 is
    e1 of the paper's error dynamics (14), (21), (38). The implicit schemes
    (ImplicitLevant, ImplicitHomogeneous) solve for the state at the time of
    the sample they used: 0.

    Parameters
    ----------
    scheme : Differentiator or str
        A differentiator or a method name of :data:`sihd.METHODS`.

    Returns
    -------
    int
        1 or 0.
    """
    method = scheme if isinstance(scheme, str) else getattr(scheme, "method", None)
    if not isinstance(method, str):
        raise TypeError(f"scheme must be a sihd differentiator or a method name, got {type(scheme).__name__}")
    return 0 if method in _SAME_SAMPLE else 1


@dataclass
class ErrorSimulation:
    """The result of :func:`simulate_error_dynamics`.

    Attributes
    ----------
    method : str
        Method name of the scheme simulated.
    t : ndarray, shape (N,)
        Time (s) of the true sample each error refers to.
    e1, e2 : ndarray, shape (N,)
        ``x1(t) - x1_hat`` and ``x2(t) - x2_hat`` (see
        :func:`simulate_error_dynamics` for the pairing).
    alignment : int
        1: the state after y(k) is compared with x(k+1); 0: with x(k).
    theorem : str or None
        "Theorem 1" (SIHD-1, theta1 = 0), "Theorem 2" (SIHD-2, theta = 0),
        or None (no theorem covers this scheme, theta or input).
    bounds : Bounds or None
        The predicted sets (None without a theorem and without user bounds).
    tol_e1, tol_e2 : float
        Rounding allowance added to the bounds in every comparison.
    conditions : ConditionReport or None
        The checked conditions, the a-posteriori check that |e2| <= e2M over
        the run included (named "|e2| <= e2M observed").
    e2M : float
        The e_2M used.
    entry_index : int or None
        First index from which both errors stay in the predicted sets to the
        end of the run; None if they are not inside at the end.
    entry_time : float or None
        ``t[entry_index]`` (s).
    steady_start : int
        First index of the steady-state window.
    max_e1, max_e2 : float
        max |e1|, max |e2| over the steady-state window.
    within : bool or None
        Whether the steady state lies in the predicted sets (None without bounds).
    status : str
        "confirmed": the conditions hold and the errors entered the sets
        before the steady-state window and stayed; "violated": the conditions
        hold but the errors left the sets after two consecutive samples inside
        them (from there on the sets are invariant, so the theorem, as read,
        fails); "not
        settled": the conditions hold but the sets were entered late or not
        yet (finite-time convergence has no time bound: run longer);
        "not guaranteed": some condition fails, so nothing is claimed whatever
        the simulation shows; "no theorem" (with user ``bounds``:
        "confirmed"/"violated" by the steady-state window only).
    message : str
        A plain-words summary naming the failing conditions.
    """

    method: str
    t: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    alignment: int
    theorem: str | None
    bounds: Bounds | None
    tol_e1: float
    tol_e2: float
    conditions: ConditionReport | None
    e2M: float
    entry_index: int | None
    entry_time: float | None
    steady_start: int
    max_e1: float
    max_e2: float
    within: bool | None
    status: str
    message: str

    def summary(self) -> dict:
        """The scalar results as a JSON-serialisable dict."""
        return {
            "method": self.method,
            "theorem": self.theorem,
            "status": self.status,
            "message": self.message,
            "bound_e1": None if self.bounds is None else self.bounds.e1,
            "bound_e2": None if self.bounds is None else self.bounds.e2,
            "max_e1": self.max_e1,
            "max_e2": self.max_e2,
            "entry_time": self.entry_time,
            "e2M": self.e2M,
            "failed_conditions": [] if self.conditions is None else self.conditions.failed,
        }


def _perturbation(p, h, n, p_M):
    t = np.arange(n + 1) * h
    if callable(p):
        pa = np.asarray(p(t), dtype=np.float64)
        if pa.ndim == 0:
            pa = np.full(n + 1, float(pa))
    elif np.ndim(p) == 0:
        pa = np.full(n + 1, float(check_real("p", p, _REAL)))
    else:
        pa = np.asarray(p, dtype=np.float64)
    if pa.shape != (n + 1,):
        raise ValueError(f"p must give n+1 = {n + 1} values p(t_0..t_n), got shape {pa.shape}")
    bad = np.flatnonzero(~np.isfinite(pa))
    if bad.size:
        raise ValueError(f"p(t) is not finite at t = {t[bad[0]]!r} s: {pa[bad[0]]!r}")
    big = float(np.max(np.abs(pa[1:]))) if n else 0.0
    if big > p_M:
        raise ValueError(f"max|p| = {big!r} exceeds p_M = {p_M!r}: Assumption 1 needs |p(t)| <= p_M")
    return t, np.ascontiguousarray(pa)


def _theorem_of(d):
    prm = d.params
    if d.method == "sihd1":
        return ("Theorem 1", None) if prm["theta1"] == 0.0 else (None, "theta1 > 0: Section V gives no bound")
    if d.method == "sihd2":
        if prm["theta1"] == 0.0 and prm["theta2"] == 0.0:
            return "Theorem 2", None
        return None, "theta > 0: Section V gives no bound"
    return None, f"no theorem of the paper covers {d.method}"


def _entry(inside):
    if inside.size == 0 or not inside[-1]:
        return None
    out = np.flatnonzero(~inside)
    return int(out[-1] + 1) if out.size else 0


def simulate_error_dynamics(scheme, p, p_M, n, *, x0=(0.0, 0.0), xhat0=(None, None), noise=None,
                            e2M=None, reading="eq10", bounds=None, settle=0.5):
    """Simulate a scheme on the double integrator (13) and check its theorem.

    The true state x(k) follows (13) with the perturbation p; the scheme
    processes the samples y(k) = x1(k) (+ noise) through its public
    interface. Errors are ``e = x_true - x_hat`` as in (21), (38) (e2 =
    x2 - x2_hat, NOTES.md). Pairing (see :func:`alignment_of`):

    - explicit and semi-implicit schemes (alignment 1): the state after
      y(k) is compared with x(k+1), so ``e1 = x1(k+1) - x1_hat`` is the next
      innovation y(k+1) - x1_hat and e2 the matching error of (21)/(38).
      Entry 0 is the initial error ``x(0) - xhat0``, at t = 0; entry k+1
      (k = 0..n-1) is at t_{k+1}. This is the pairing of Theorems 1-2; on
      SIHD-2's linear regime it gives e2 = h*p(k+1), e1 = h^2*p(k+1).
    - implicit schemes (alignment 0): the state after y(k) is compared with
      x(k), at t_k, k = 0..n-1.

    Parameters
    ----------
    scheme : Differentiator
        Any instance from :mod:`sihd.schemes` (or :func:`sihd.make`); it is
        copied, not modified. Its ``h`` is the sampling period.
    p : float, callable or array_like
        The perturbation: a constant, a function of the time array
        ``t = k*h`` (k = 0..n), or n+1 values p(t_0..t_n). |p| <= p_M.
    p_M : float
        Bound of Assumption 1, unit/s^2, > 0.
    n : int
        Number of samples processed.
    x0 : (float, float)
        True initial state (x1(0), x2(0)).
    xhat0 : (float or None, float or None)
        Initial estimates; None takes the scheme's default (x1_hat = y(0),
        x2_hat = 0).
    noise : array_like, shape (n,), optional
        Measurement noise added to y. A noisy run is checked against no
        theorem (the theorems assume exact samples).
    e2M : float, optional
        The e_2M of (26)-(27). Default: the paper's recipe ``2*ydot_M``
        (Assumption 2.1, ydot_M = max|x2| over the run), raised to at least
        |e2(0)| and the theorem's SD_2 bound (for Theorem 1 the ``"eq10"`` one,
        whatever ``reading``).
    reading : {"eq10", "eq9", "printed"}
        Reading of Theorem 1's bound (:func:`theorem1_bounds`).
    bounds : Bounds, optional
        Sets to check instead of the theorem's (e.g. for the schemes no
        theorem covers); then status is "confirmed"/"violated" with no
        conditions.
    settle : float
        Fraction of the run before the steady-state window, in [0, 1).

    Returns
    -------
    ErrorSimulation

    Raises
    ------
    TypeError
        If ``scheme`` is not a differentiator or ``x0``/``xhat0`` are not pairs.
    ValueError
        If |p| exceeds p_M, p or noise is not finite or has the wrong length,
        or a parameter is out of range (the message names it).
    OverflowError
        From the scheme, if it is unstable on this input (e.g. an explicit
        scheme with too large gains for h).

    Examples
    --------
    >>> import sihd
    >>> r = simulate_error_dynamics(sihd.SIHD2(h=1e-2), 1.5, 2.0, 400)
    >>> r.status, round(r.max_e2, 12), round(r.max_e1, 12)
    ('confirmed', 0.015, 0.00015)
    """
    from .base import Differentiator

    if not isinstance(scheme, Differentiator):
        raise TypeError(f"scheme must be a sihd differentiator (e.g. sihd.SIHD2(h=...)), got {type(scheme).__name__}")
    p_M = check_real("p_M", p_M, POSITIVE)
    n = check_real("n", n, _COUNT)
    settle = check_real("settle", settle, Range(0.0, 1.0, hi_closed=False))
    if reading not in THEOREM1_READINGS:
        raise ValueError(f"reading={reading!r} is not allowed: reading must be one of {list(THEOREM1_READINGS)}")
    if bounds is not None and not isinstance(bounds, Bounds):
        raise TypeError(f"bounds must be a sihd.theory.Bounds, got {type(bounds).__name__}")
    for name, pair in (("x0", x0), ("xhat0", xhat0)):
        if not isinstance(pair, (tuple, list)) or len(pair) != 2:
            raise TypeError(f"{name} must be a pair (x1, x2), got {pair!r}")
    x10, x20 = (check_real(f"x0[{i}]", v, _REAL) for i, v in enumerate(x0))
    xh1, xh2 = (None if v is None else check_real(f"xhat0[{i}]", v, _REAL) for i, v in enumerate(xhat0))
    h = scheme.h
    t, pa = _perturbation(p, h, n, p_M)
    x1, x2 = double_integrator(h, pa, x10, x20)
    y = x1[:n].copy()
    if noise is not None:
        w = np.asarray(noise, dtype=np.float64)
        if w.shape != (n,) or not np.all(np.isfinite(w)):
            raise ValueError(f"noise must be {n} finite values, got shape {w.shape}")
        y = y + w
    d = type(scheme)(**scheme.params)
    d.reset(x1=xh1, x2=xh2)
    est = d.process(y)
    align = alignment_of(d)
    if align == 1:
        x1hat = np.concatenate(([y[0] if xh1 is None else float(xh1)], est.x1))
        x2hat = np.concatenate(([0.0 if xh2 is None else float(xh2)], est.x2))
        e1, e2, tt = x1 - x1hat, x2 - x2hat, t
    else:
        e1, e2, tt = x1[:n] - est.x1, x2[:n] - est.x2, t[:n]
    # rounding allowance: x1_hat carries ~eps*|x1| errors, x2_hat those divided by h
    s1 = float(np.max(np.abs(x1))) + h * float(np.max(np.abs(x2)))
    tol1 = 64.0 * _EPS * s1
    tol2 = 64.0 * _EPS * (s1 / h + float(np.max(np.abs(x2))))

    theorem, why = _theorem_of(d)
    if noise is not None and np.any(np.asarray(noise) != 0.0):
        theorem, why = None, "noisy input: the theorems assume exact samples"
    prm = d.params
    report = None
    if theorem == "Theorem 1":
        bnd = theorem1_bounds(h, prm["lambda1"], prm["lambda2"], prm["mu"], prm["alpha"], p_M, reading)
    elif theorem == "Theorem 2":
        bnd = theorem2_bounds(h, p_M)
    else:
        bnd = None
    if bounds is not None:
        bnd, theorem, why = bounds, None, why or "user bounds"
    if e2M is None:
        need = 0.0 if bnd is None else bnd.e2
        if theorem == "Theorem 1":  # the condition "e2M >= SD_2" uses the proven (eq10) reading
            need = max(need, theorem1_bounds(h, prm["lambda1"], prm["lambda2"], prm["mu"], prm["alpha"], p_M).e2)
        e2M = max(2.0 * float(np.max(np.abs(x2))), abs(float(e2[0])), need)
        e2M = e2M if e2M > 0.0 else h * p_M
    e2M = check_real("e2M", e2M, POSITIVE)
    if theorem is not None:
        report = check_conditions(h, prm["lambda1"], prm["mu"], prm["alpha"], e2M, lambda2=prm["lambda2"],
                                  p_M=p_M, theorem=theorem)
        seen = float(np.max(np.abs(e2)))
        report = ConditionReport(
            report.conditions + (Condition("|e2| <= e2M observed", seen <= e2M, seen, e2M,
                                           "a-posteriori check of the bound e_2M assumed by (26)-(27)"),),
            report.sd,
        )

    i0 = int(settle * e1.size)
    ss1, ss2 = np.abs(e1[i0:]), np.abs(e2[i0:])
    max_e1, max_e2 = float(np.max(ss1)), float(np.max(ss2))
    left = False
    if bnd is not None:
        inside = (np.abs(e1) <= bnd.e1 + tol1) & (np.abs(e2) <= bnd.e2 + tol2)
        k = _entry(inside)
        within = bool(np.all(inside[i0:]))
        # Inside the sets at k-1, e1 is in SD at step k, so e1(k) = h*e2(k) (28): from
        # then on the sets are invariant (theorem1_bounds, Notes), and leaving them
        # after two consecutive samples inside is a violation. A single sample
        # inside during the transient (off the manifold e1 = h*e2) proves nothing.
        pairs = np.flatnonzero(inside[1:] & inside[:-1])
        left = bool(pairs.size) and not bool(np.all(inside[pairs[0] + 1:]))
    else:
        k, within = None, None
    measured = f"steady state max|e1| = {max_e1:.4g}, max|e2| = {max_e2:.4g}"
    if theorem is None and bounds is None:
        status, msg = "no theorem", f"{why}; {measured}"
    elif theorem is None:
        status = "confirmed" if within else "violated"
        msg = f"user bounds |e1| <= {bnd.e1:.4g}, |e2| <= {bnd.e2:.4g}: {status}; {measured}"
    elif not report.holds:
        status = "not guaranteed"
        msg = (f"{', '.join(report.failed)} fail(s): {theorem} does not apply, convergence is not claimed; "
               f"{measured} (bounds would be {bnd.e1:.4g}, {bnd.e2:.4g})")
    else:
        sets = f"{theorem}'s sets |e1| <= {bnd.e1:.4g}, |e2| <= {bnd.e2:.4g}"
        if left:
            status = "violated"
            msg = f"conditions hold but the errors left {sets} after entering them; {measured}"
        elif within:
            status = "confirmed"
            msg = f"conditions hold; {measured} inside {sets}, entered at t = {tt[k]:.4g} s"
        else:
            status = "not settled"
            when = "not yet entered" if k is None else f"entered only at t = {tt[k]:.4g} s"
            msg = (f"conditions hold; {sets} {when}, after the steady-state window starts at "
                   f"t = {tt[i0]:.4g} s: run longer; {measured}")
    return ErrorSimulation(
        method=d.method, t=tt, e1=e1, e2=e2, alignment=align, theorem=theorem, bounds=bnd, tol_e1=tol1,
        tol_e2=tol2, conditions=report, e2M=e2M, entry_index=k, entry_time=None if k is None else float(tt[k]),
        steady_start=i0, max_e1=max_e1, max_e2=max_e2, within=within, status=status, message=msg,
    )
