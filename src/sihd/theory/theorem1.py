"""Theorem 1 of the paper (SIHD-1): the set SD (20), the bounds (22)-(23) and the conditions (26)-(27).

:func:`sd_radius` gives the radius of SD (20); :func:`theorem1_e2O` the
quantities e_2O1 (22) and e_2O2 (23); :func:`theorem1_bounds` the sets SD_1
(34) and SD_2 (33) that SIHD-1's errors reach; :func:`check_conditions` the
conditions (26)-(27) and the hypotheses of Theorems 1-2; and
:func:`propose_lambda1_mu` a gain that satisfies them.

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

The reading of the paper these functions implement is in docs/core.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .._validation import POSITIVE, THETA, Range, check_choice, check_real

__all__ = [
    "sd_radius", "theorem1_e2O", "Bounds", "theorem1_bounds", "THEOREM1_READINGS", "Condition",
    "ConditionReport", "check_conditions", "propose_lambda1_mu",
]

_ALPHA_SIHD = Range(0.5, 1.0, hi_closed=False)  # the SIHD schemes: [1/2, 1)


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
    With theta1 > 0 this is the Section V projector, in the reading of the
    paper in docs/core.md.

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
    check_choice("reading", reading, THEOREM1_READINGS)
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
    h, lambda1, lambda2, mu, alpha, p_M : float
        As in :func:`theorem1_e2O`: the sampling period (s), SIHD-1's gains,
        its exponent and the bound of the perturbation (unit/s^2).
    reading : {"eq10", "eq9", "printed"}
        Which E, above.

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
    The paper's SIHD-1 gains at h = 2e-4 s with the RC circuit's
    ``p_M = max|d^2 v_c/dt^2| = A omega / RC = 32355 V/s^2`` (reached at t = 0;
    see docs/theory.md):

    >>> b = theorem1_bounds(2e-4, 1e6, 1e6, 400.0, 0.64, 32355.0)
    >>> round(b.e2, 3), round(theorem1_bounds(2e-4, 1e6, 1e6, 400.0, 0.64, 32355.0, "eq9").e2, 3)
    (12.438, 11.186)
    """
    check_choice("reading", reading, THEOREM1_READINGS)
    h = check_real("h", h, POSITIVE)
    e2O1, e2O2 = theorem1_e2O(h, lambda1, lambda2, mu, alpha, p_M, reading=reading)
    e2 = e2O2 if reading == "eq9" else max(e2O1, e2O2)
    return Bounds(h * e2, e2, "Theorem 1", reading)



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
    h, lambda1, mu, alpha : float
        As in :func:`sd_radius`: the sampling period in seconds and the
        gains, > 0, and 1/2 <= alpha < 1.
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

