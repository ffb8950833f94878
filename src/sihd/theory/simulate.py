"""The double integrator (13) and a simulator of the error dynamics (21), (38).

:func:`discrete_double_integrator` is the implicit Euler discretization (13)
of the double integrator (11); :func:`simulate_error_dynamics` runs any
scheme of :mod:`sihd.schemes` on it and checks the errors against
Theorem 1 (:func:`sihd.theory.theorem1_bounds`) or Theorem 2
(:func:`sihd.theory.theorem2_bounds`) and their conditions.

Which true sample an estimate is compared with (see :func:`alignment_of`):
the explicit and semi-implicit schemes predict. After sample y(k) their
state estimates x(k+1) of (13), and the next error e1 = y(k+1) - x1 is the
paper's e1^+ of (14), (21), (38). The implicit schemes (ImplicitLevant,
ImplicitHomogeneous) estimate x(k), the sample they have just used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import POSITIVE, Range, check_real
from ..base import Differentiator
from ..kernels.theory import double_integrator_kernel
from ..methods import REGISTRY
from ._common import _COUNT, _EPS, _REAL
from .theorem1 import (
    THEOREM1_READINGS,
    Bounds,
    Condition,
    ConditionReport,
    check_conditions,
    theorem1_bounds,
)
from .theorem2 import theorem2_bounds

__all__ = ["discrete_double_integrator", "ErrorSimulation", "simulate_error_dynamics", "alignment_of"]


def discrete_double_integrator(h, p, x1_0=0.0, x2_0=0.0):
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
    >>> x1, x2 = discrete_double_integrator(0.5, [0.0, 2.0, 2.0])
    >>> x1.tolist(), x2.tolist()
    ([0.0, 0.5, 1.5], [0.0, 1.0, 2.0])
    """
    h = check_real("h", h, POSITIVE)
    pa = np.ascontiguousarray(np.asarray(p, dtype=np.float64))
    if pa.ndim != 1 or pa.size < 1 or not np.all(np.isfinite(pa)):
        raise ValueError(f"p must be a finite 1-D array with at least 1 value, got shape {pa.shape}")
    x1 = np.empty(pa.size)
    x2 = np.empty(pa.size)
    double_integrator_kernel(h, pa, check_real("x1_0", x1_0, _REAL), check_real("x2_0", x2_0, _REAL), x1, x2)
    return x1, x2


def alignment_of(scheme) -> int:
    """Which true sample the state after y(k) estimates: 1 for x(k+1), 0 for x(k).

    Explicit (14) and semi-implicit (17), (35) schemes update
    ``x1 <- x1 + h*(x2 + ...)``: an Euler step forward, so their state after
    y(k) is the estimate of x(k+1) and the next innovation y(k+1) - x1 is
    e1 of the paper's error dynamics (14), (21), (38). The implicit schemes
    (ImplicitLevant, ImplicitHomogeneous) solve for the state at the time of
    the sample they used: 0; so do SIHD-n (its output is the corrected
    estimate at t_k), Levant's differentiators (their step's result taken
    back one period to t_k) and the baselines. It is the kernel's ``prior`` flag
    (:func:`sihd.kernels.register`).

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
    if method not in REGISTRY:
        raise ValueError(f"scheme {method!r} is unknown: choose from {sorted(REGISTRY)}")
    kernel = REGISTRY[method].kernel
    return 1 if kernel is not None and kernel.prior else 0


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
    x2 - x2_hat, as in the reading of the paper in docs/core.md). Pairing
    (see :func:`alignment_of`):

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
    x1, x2 = discrete_double_integrator(h, pa, x10, x20)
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
