"""The differentiators of the paper: explicit (14), implicit (15), SIHD-1
(17)-(20), SIHD-2 (35)-(37), with the theta projectors of Section V.

Each class validates its parameters once, holds the state ``(x1, x2)`` per
channel and runs the numba kernels of :mod:`sihd.kernels.paper`. All share
the interface of :class:`sihd.base.Differentiator`.

Parameter names follow the paper: ``h`` (s), ``alpha``, ``mu``, ``lambda1``,
``lambda2``, ``theta1``, ``theta2``; the effective gains of the
continuous-time differentiator (12) are ``lambda1*mu`` and ``lambda2*mu**2``.
"""

from __future__ import annotations

import math

import numpy as np

from .. import kernels as K
from ..kernels import paper as KP
from .._validation import POSITIVE, THETA, Range
from ..space import THETA_MAX, Param, SearchSpace
from ._kernel import KernelScheme

__all__ = ["ExplicitHomogeneous", "ExplicitLevant", "HighGain", "SIHD1", "SIHD2", "ImplicitLevant",
           "ImplicitHomogeneous", "SCHEMES"]

_GAINS = {"mu": POSITIVE, "lambda1": POSITIVE, "lambda2": POSITIVE}
_GAIN_DEFAULTS = {"mu": 1.0, "lambda1": 1e6, "lambda2": 1e6}

# the paper's search (Section VI): lambda1 = lambda2 = 1e6 fixed, theta, alpha, mu searched
_LAMBDAS = {"lambda1": 1e6, "lambda2": 1e6}
_MU = Param("mu", 1e-4, 1e5, log=True)
_ALPHA = Param("alpha", 0.5 + 1e-9, 1.0 - 1e-9)
_THETA1 = Param("theta1", 0.0, THETA_MAX)
_THETA2 = Param("theta2", 0.0, THETA_MAX)
# The benchmark's search for the Levant-type and high-gain schemes: with the paper's
# lambda1 = lambda2 = 1e6 the gain ratio lambda1*mu / sqrt(lambda2*mu^2) is 1000 whatever
# mu (linear case: s^2 + 1e6*mu*s + 1e6*mu^2, damping ratio 500; Levant's usual tuning has
# a ratio of about 1.4): hopelessly overdamped. So mu = 1 and both effective gains are
# searched on log scales (SIHD keeps the paper's space, its projectors absorb the gains).
# Both are in units of the sampling period (declared for h = 1 s, scaled by search_period_exponents):
# lambda1*h in [1e-5, 1e3] and lambda2*h**2 in [1e-9, 1e6], as 0.1..1e6 and 0.1..1e12 are at h ~ 1e-4 s.
_L1 = Param("lambda1", 1e-5, 1e3, log=True)
_L2 = Param("lambda2", 1e-9, 1e6, log=True)
# The default spaces of the Levant-type and high-gain schemes, in units of the sampling period too:
# mu*h, so that lambda1*mu*h (the correction per sample) is the same at every period: the bounds are
# those of 1e-4..1e5 (1e-7..1e4 for the explicit schemes, which need h*lambda1*mu < 2) at h = 1 ms.
_MU_PERIOD = Param("mu", 1e-7, 1e2, log=True)
# The explicit schemes' linear part is stable for h*lambda1 < 2 and h**2*lambda2 below about 4 (mu = 1): their
# benchmark search stays there, so that the population is not mostly unstable candidates.
_L1_EXPLICIT = Param("lambda1", 1e-4, 2.0, log=True)
_L2_EXPLICIT = Param("lambda2", 1e-8, 4.0, log=True)
_PER_PERIOD = {"mu": -1, "lambda1": -1, "lambda2": -2}

# PyNumDiff's optimizer (Nelder-Mead from every seed combination): seeds and bounds
_TH = (0.0, 0.999999)
_MU_B = (1e-4, 1e5)
_MU_EXPLICIT_B = (1e-7, 1e4)
_PND_EXPLICIT_MU = [1e-6, 1e-5, 1e-4, 1e-3]


class _PaperScheme(KernelScheme):
    """The common part of the paper's schemes: parameter vector, constants, gain checks."""

    kernel_params = ("alpha", "mu", "lambda1", "lambda2", "theta1", "theta2")
    const_names = ("h", "thr1", "thr2", "k2", "q1", "hg1", "hg2", "h2g2", "alpha", "alpha2m1", "theta1")
    c_export = True

    def _check_consts(self) -> None:
        # The explicit and implicit steps multiply by h*lambda1*mu, h*lambda2*mu**2 and
        # h**2*lambda2*mu**2 on every sample: if one is not a finite double, even
        # e1 = 0 would give 0*inf. SIHD-1/2 use a product only in the branch of its
        # projector: a gain too large to represent whose branch is unreachable (the
        # threshold computed in logs is +inf, the exact limit) is harmless, but the
        # gains of the reachable branches must be finite.
        c = self._c
        for i, (what, advice) in self._reachable_gains(c).items():
            if not np.isfinite(c[i]):
                raise ValueError(
                    f"{type(self).__name__}: the effective gain {what} overflows float64 with "
                    f"{self._describe()}; {advice}"
                )

    def _reachable_gains(self, c) -> dict:
        """Index of each constant a step multiplies by -> (its formula, what makes it smaller)."""
        return {5: _G1, 6: _G2, 7: ("h**2*lambda2*mu**2", "reduce mu, lambda2 or h")}


_G1 = ("h*lambda1*mu", "reduce mu, lambda1 or h")
_G2 = ("h*lambda2*mu**2", "reduce mu, lambda2 or h")


class ExplicitHomogeneous(_PaperScheme):
    """Explicit Euler discretization (14) of the homogeneous differentiator (12).

    One step, with ``e1 = y(k) - x1`` (the ``e1^+`` printed in (14) is a
    typo, docs/core.md)::

        x1 <- x1 + h*(x2 + lambda1*mu*[e1]^alpha)
        x2 <- x2 + h*lambda2*mu^2*[e1]^(2*alpha-1)

    alpha = 1/2 is the explicit super-twisting (Levant) differentiator,
    alpha = 1 a linear high-gain observer. Explicit schemes chatter with an
    amplitude given by (9)-(10) (Section II-A); they are here as baselines.
    x1 is the estimate of the next sample (``x1 = x1 + h*x2 + ...``).

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    alpha : float
        Homogeneity exponent, in [0.5, 1]. Default 0.5.
    mu : float
        Gain scaling, > 0 (the effective gains are lambda1*mu and
        lambda2*mu**2). Default 1.
    lambda1, lambda2 : float
        Gains, > 0. Default 1e6 each (the paper's values for the SIHD schemes;
        far too large for an explicit scheme unless mu is small).
    nan_policy : {"raise", "predict"}
        See :class:`sihd.base.Differentiator`.

    See Also
    --------
    ExplicitLevant, HighGain : the cases alpha = 1/2 and alpha = 1.
    SIHD2 : the semi-implicit scheme that does not chatter.

    Examples
    --------
    >>> import numpy as np, sihd
    >>> d = sihd.ExplicitHomogeneous(h=1e-3, alpha=1.0, mu=1.0, lambda1=20.0, lambda2=100.0)
    >>> est = d.process(2.0 * np.arange(5000) * 1e-3)
    >>> round(float(est.x2[-1]), 6)
    2.0
    """

    method = "explicit_homogeneous"
    label = "explicit homogeneous"
    kernel = KP.EXPLICIT
    param_ranges = {"alpha": Range(0.5, 1.0), **_GAINS}
    defaults = {"alpha": 0.5, **_GAIN_DEFAULTS}
    # both gains searched (mu = 1), in units of the period: with lambda1 = lambda2 = 1e6 fixed the
    # gain ratio lambda1*mu / sqrt(lambda2*mu^2) is 1000 whatever mu (a damping ratio of 500), and
    # the search over mu alone ends at the zero estimator on every record
    search_space = SearchSpace((Param("alpha", 0.5, 1.0), _L1_EXPLICIT, _L2_EXPLICIT), {"mu": 1.0})
    bench_space = search_space
    search_period_exponents = _PER_PERIOD
    pynumdiff_space = ({"alpha": [0.6, 0.8, 1.0], "mu": _PND_EXPLICIT_MU},
                       {"alpha": (0.5, 1.0), "mu": _MU_EXPLICIT_B})


class ExplicitLevant(ExplicitHomogeneous):
    """Explicit Euler super-twisting (Levant) differentiator: (14) with alpha = 1/2.

    ``x1 <- x1 + h*(x2 + lambda1*mu*|e1|^(1/2)*sign(e1))``,
    ``x2 <- x2 + h*lambda2*mu^2*sign(e1)``. Parameters as
    :class:`ExplicitHomogeneous` without ``alpha``.
    """

    method = "explicit_levant"
    label = "explicit Levant"
    param_ranges = dict(_GAINS)
    defaults = dict(_GAIN_DEFAULTS)
    fixed = {"alpha": 0.5}
    search_space = SearchSpace((_L1_EXPLICIT, _L2_EXPLICIT), {"mu": 1.0})  # as ExplicitHomogeneous
    bench_space = search_space
    search_period_exponents = _PER_PERIOD
    pynumdiff_space = ({"mu": _PND_EXPLICIT_MU}, {"mu": _MU_EXPLICIT_B})


class HighGain(ExplicitHomogeneous):
    """Linear high-gain observer: (14) with alpha = 1.

    ``x1 <- x1 + h*(x2 + lambda1*mu*e1)``, ``x2 <- x2 + h*lambda2*mu^2*e1``:
    stable for small enough ``h*lambda1*mu``. Parameters as
    :class:`ExplicitHomogeneous` without ``alpha``.
    """

    method = "high_gain"
    label = "high-gain observer"
    param_ranges = dict(_GAINS)
    defaults = dict(_GAIN_DEFAULTS)
    fixed = {"alpha": 1.0}
    search_space = SearchSpace((_L1_EXPLICIT, _L2_EXPLICIT), {"mu": 1.0})  # as ExplicitHomogeneous
    bench_space = search_space
    search_period_exponents = _PER_PERIOD
    pynumdiff_space = ({"mu": _PND_EXPLICIT_MU}, {"mu": _MU_EXPLICIT_B})


class SIHD1(_PaperScheme):
    """Semi-implicit homogeneous Euler differentiator with one projector.

    Implements (17)-(20) with the theta1 projector of Section V (read as in
    docs/core.md): ``N1 = sat((1-theta1)*[e1]^(1-alpha)/(lambda1*mu*h))``,
    ``E = 1`` iff N1 is unsaturated (e1 in SD, (20)). Inside SD the update is
    ``x2 <- x2 + (lambda2/lambda1)*mu*(1-theta1)*[e1]^alpha``,
    ``x1 <- x1 + h*x2 + (1-theta1)*e1``; outside, x2 is held and
    ``x1 <- x1 + h*(x2 + lambda1*mu*[e1]^alpha)``. x1 is the estimate of the
    next sample (the paper's x1^+).

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    alpha : float
        Homogeneity exponent, in [0.5, 1). Default 0.75.
    mu : float
        Gain scaling, > 0. Default 1.
    lambda1, lambda2 : float
        Gains, > 0. Default 1e6 each (the paper's choice).
    theta1 : float
        Projector relaxation, in [0, 1): the step asks e1+ = (1-theta1)*e1
        instead of e1+ = 0 (Section V). Default 0.
    nan_policy : {"raise", "predict"}
        See :class:`sihd.base.Differentiator`.

    Notes
    -----
    Theorem 1: for the double integrator (13) with |p| <= p_M, e1 and e2
    converge to the sets SD1, SD2 built from (22)-(23)
    (:func:`sihd.theory.theorem1_bounds`).

    See Also
    --------
    SIHD2 : the same with a second projector on the x2 correction.
    """

    method = "sihd1"
    semi_implicit_homogeneous = True
    label = "SIHD-1"
    kernel = KP.SIHD1
    param_ranges = {"alpha": Range(0.5, 1.0, hi_closed=False), **_GAINS, "theta1": THETA}
    defaults = {"alpha": 0.75, **_GAIN_DEFAULTS, "theta1": 0.0}
    search_space = SearchSpace((_ALPHA, _MU, _THETA1), _LAMBDAS)
    pynumdiff_space = ({"alpha": [0.6, 0.75, 0.9], "mu": [0.1, 1.0, 10.0], "theta1": [0.5, 0.9]},
                       {"alpha": (0.5, 0.999), "mu": _MU_B, "theta1": _TH})

    def _reachable_gains(self, c):
        names = {}
        if c[1] < np.inf:  # N1 can saturate: x1 <- x1 + h*x2 + h*lambda1*mu*[e]^alpha
            names[5] = _G1
        if c[1] > 0.0:  # SD is not empty: x2 <- x2 + (lambda2/lambda1)*mu*(1-theta1)*[e]^alpha
            names[4] = ("(lambda2/lambda1)*mu*(1-theta1)", "reduce lambda2 or mu, or raise lambda1 or theta1")
        return names



class SIHD2(_PaperScheme):
    """Semi-implicit homogeneous Euler differentiator with two projectors.

    Implements (35)-(37) of the paper with the theta-projectors of Section V
    (read as in docs/core.md)::

        N1 = sat((1-theta1)*[e1]^(1-alpha)/(lambda1*mu*h))          (36)
        N2 = sat((1-theta2)*[e1]^(2-2*alpha)/(lambda2*mu^2*h^2))    (37)
        x2 <- x2 + E*h*lambda2*mu^2*|e1|^(2*alpha-1)*N2
        x1 <- x1 + h*(x2_new + lambda1*mu*|e1|^alpha*N1)

    with E = 1 iff N1 is unsaturated (19)-(20). N1 is unsaturated while
    ``|e1| < (lambda1*mu*h/(1-theta1))^(1/(1-alpha))`` (the set SD) and N2
    while ``|e1| < (lambda2*mu^2*h^2/(1-theta2))^(1/(2-2*alpha))``, in the
    unit of y: with the defaults at h = 2e-4 s, 1.6e9 and 1.6e-3 (the
    object's ``consts["thr1"]`` and ``consts["thr2"]``). Below both
    thresholds the update reduces exactly to the linear observer
    ``x2 <- x2 + (1-theta2)*e1/h``, ``x1 <- x1 + h*x2 + (1-theta1)*e1``
    (no power function is evaluated); with theta1 = theta2 = 0 the
    derivative estimate is then the backward difference ``(y[k]-y[k-1])/h``
    (to rounding: x2 is computed as ``x2 + e1/h``, not as the difference
    itself). x1 is the estimate of the next sample (the paper's x1^+).

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    alpha : float
        Homogeneity exponent, in [0.5, 1). Default 0.75.
    mu : float
        Gain scaling, > 0. Default 1.
    lambda1, lambda2 : float
        Gains, > 0. Default 1e6 each (the paper's choice).
    theta1, theta2 : float
        Projector relaxations, in [0, 1). Default 0.
    nan_policy : {"raise", "predict"}
        See :class:`sihd.base.Differentiator`.

    Notes
    -----
    Theorem 2: for the double integrator (13) with |p| <= p_M and
    theta = 0, in steady state |e2| <= h*p_M and |e1| <= h^2*p_M.

    See Also
    --------
    SIHD1 : one projector only.
    sihd.tune : tune alpha, mu, theta1, theta2 on a record.

    Examples
    --------
    >>> import numpy as np, sihd
    >>> d = sihd.SIHD2(h=0.01)              # theta = 0: the backward difference
    >>> d.process(np.array([0.0, 1.0, 3.0])).x2
    array([  0., 100., 200.])
    """

    method = "sihd2"
    semi_implicit_homogeneous = True
    label = "SIHD-2"
    kernel = KP.SIHD2
    param_ranges = {"alpha": Range(0.5, 1.0, hi_closed=False), **_GAINS, "theta1": THETA, "theta2": THETA}
    defaults = {"alpha": 0.75, **_GAIN_DEFAULTS, "theta1": 0.0, "theta2": 0.0}
    search_space = SearchSpace((_ALPHA, _MU, _THETA1, _THETA2), _LAMBDAS)
    #: the tuner also tunes SIHD-1 and, when SIHD-2 scores more than 1 % above it, searches again from its
    #: optimum (:meth:`from_nested`)
    tune_nested = "sihd1"
    pynumdiff_space = ({"alpha": [0.6, 0.75, 0.9], "mu": [0.1, 1.0, 10.0], "theta1": [0.5, 0.9],
                        "theta2": [0.5, 0.9]},
                       {"alpha": (0.5, 0.999), "mu": _MU_B, "theta1": _TH, "theta2": _TH})

    @classmethod
    def from_nested(cls, params: dict, h: float) -> dict:
        """SIHD-1 parameters mapped to the SIHD-2 point of the same x2 correction where N2 saturates.

        SIHD-1 corrects ``x2 += (lambda2/lambda1)*mu1*(1-theta1)*[e1]^alpha1``
        inside SD; SIHD-2 with N2 saturated ``x2 += h*lambda2*mu2^2*[e1]^(2*alpha2-1)``.
        They agree for ``alpha2 = (1 + alpha1)/2`` and
        ``mu2 = sqrt(mu1*(1-theta1)/(lambda1*h))``; theta1 is kept and
        theta2 = 0 (the x1 updates are the same). Below N2's threshold
        SIHD-2 is linear with gain ``(1-theta2)/h``, never above the backward
        difference's, so the two coincide only where SIHD-1's correction is
        below ``|e1|/h``: the point seeds the search, it is not a solution.
        """
        a1, mu1, th1 = float(params["alpha"]), float(params["mu"]), float(params.get("theta1", 0.0))
        l1 = float(params.get("lambda1", cls.defaults["lambda1"]))
        return {"alpha": (1.0 + a1) / 2.0, "mu": math.sqrt(mu1 * (1.0 - th1) / (l1 * h)), "theta1": th1,
                "theta2": 0.0, "lambda1": l1, "lambda2": float(params.get("lambda2", cls.defaults["lambda2"]))}

    def _reachable_gains(self, c):
        names = {}
        if c[1] < np.inf:  # N1 can saturate: x1 <- x1 + h*x2 + h*lambda1*mu*[e]^alpha
            names[5] = _G1
        if c[1] > 0.0:  # SD is not empty
            if c[2] > 0.0:  # both unsaturated: x2 <- x2 + (1-theta2)*e/h
                names[3] = ("(1-theta2)/h", "raise h or theta2")
            if c[2] < c[1]:  # N2 saturated inside SD: x2 <- x2 + h*lambda2*mu**2*[e]^(2alpha-1)
                names[6] = _G2
        return names



class ImplicitLevant(_PaperScheme):
    """Implicit Euler super-twisting differentiator of the paper's reference [8].

    Mojallizadeh, Brogliato, Acary, Int. J. Robust Nonlinear Control 31
    (2021), doi:10.1002/rnc.5710: the scheme (15) with alpha = 1/2, whose
    set-valued sign is resolved exactly and each step solved in closed form
    (docs/core.md). With ``b = y(k) - x1 - h*x2``, lambda_1 = lambda1*mu,
    lambda_2 = lambda2*mu^2:

    - if ``|b| <= h^2*lambda_2`` (dead zone): ``x2 <- (y - x1)/h``, ``x1 <- y``;
    - else ``x2 <- x2 + h*lambda_2*sign(b)`` and x1 from the root of a
      quadratic in ``sqrt|y - x1_new|``.

    x2 is the integral state v of the differentiator (not the slope
    ``(x1_new - x1)/h``); x1 is the corrected estimate of the current
    sample. Parameters as :class:`ExplicitLevant`.
    """

    method = "implicit_levant"
    label = "implicit Levant"
    reset_at = -1  # the state before a sample is the estimate one period before it
    kernel = KP.IMPLICIT_LEVANT
    param_ranges = dict(_GAINS)
    defaults = dict(_GAIN_DEFAULTS)
    fixed = {"alpha": 0.5}
    search_space = SearchSpace((_MU_PERIOD,), _LAMBDAS)
    bench_space = SearchSpace((_L1, _L2), {"mu": 1.0})
    search_period_exponents = _PER_PERIOD
    pynumdiff_space = ({"mu": [0.01, 0.1, 1.0, 10.0]}, {"mu": _MU_B})



class ImplicitHomogeneous(_PaperScheme):
    """Fully implicit Euler scheme (15) of the homogeneous differentiator (12).

    The new error ``r = y(k) - x1_new`` solves
    ``r + h*lambda_1*[r]^alpha + h^2*lambda_2*[r]^(2*alpha-1) = b`` with
    ``b = y(k) - x1 - h*x2``: strictly monotone, one root, solved to machine
    precision by safeguarded Newton iterations. Then
    ``x2 <- x2 + h*lambda_2*[r]^(2*alpha-1)``, ``x1 <- y(k) - r`` (the
    corrected estimate of the current sample). As Section II-B remarks,
    e1+ = 0 is never reached for alpha > 1/2: the scheme is here to be
    compared with.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    alpha : float
        Homogeneity exponent, in (0.5, 1). Default 0.75.
    mu, lambda1, lambda2 : float
        Gains, > 0 (defaults 1, 1e6, 1e6).
    """

    method = "implicit_homogeneous"
    label = "implicit homogeneous"
    reset_at = -1  # the state before a sample is the estimate one period before it
    kernel = KP.IMPLICIT_HOMOGENEOUS
    param_ranges = {"alpha": Range(0.5, 1.0, lo_closed=False, hi_closed=False), **_GAINS}
    defaults = {"alpha": 0.75, **_GAIN_DEFAULTS}
    search_space = SearchSpace((_ALPHA, _MU_PERIOD), _LAMBDAS)
    bench_space = SearchSpace((Param("alpha", 0.5 + 1e-9, 1.0 - 1e-9), _L1, _L2), {"mu": 1.0})
    search_period_exponents = _PER_PERIOD
    pynumdiff_space = ({"alpha": [0.6, 0.75, 0.9], "mu": [0.01, 0.1, 1.0]},
                       {"alpha": (0.501, 0.999), "mu": _MU_B})

    def c_step(self, c):
        """The step in C, written by hand: :mod:`sihd.kernels.c99` emits loop-free steps only, and
        this one finds its root by Newton iterations (:func:`sihd.kernels.paper.implicit_root`, a
        loop). The same operations as the kernel, in its order (``min(a, b)`` as Python's, ``b``
        if ``b < a``), so that in double the C gives the bits of ``step()``."""
        k = self.consts
        T = c.T
        h = c.lit(k["h"])
        eps = "1.2e-7f" if c.single else "2.3e-16"
        tiny = "1.17549435e-38f" if c.single else "2.2250738585072014e-308"  # FLT_MIN, DBL_MIN
        narrow = "1e-5f" if c.single else "1e-12"
        pw, sq, ex = c.pow, c.sqrt, c.exp
        root = (
            f"static {T} root_({T} bb)\n{{\n"
            f"    /* unique root u in [0, bb] of u + hl1*u^a + h2l2*u^a2 = bb: Newton in log(u), bracketed */\n"
            f"    const {T} hl1 = {c.lit(k['hg1'])}, h2l2 = {c.lit(k['h2g2'])};\n"
            f"    const {T} a = {c.lit(k['alpha'])}, a2 = {c.lit(k['alpha2m1'])};\n"
            f"    {T} hi, lo, u, t;\n"
            f"    int it;\n"
            f"    if (bb <= 0) return 0;\n"
            f"    hi = bb;\n"
            f"    lo = bb / ({T})3;\n"
            f"    if (hl1 > 0) {{\n"
            f"        t = {pw}(bb / hl1, ({T})1 / a); if (t < hi) hi = t;\n"
            f"        t = {pw}(bb / (({T})3 * hl1), ({T})1 / a); if (t < lo) lo = t;\n"
            f"    }}\n"
            f"    if (h2l2 > 0) {{\n"
            f"        t = {pw}(bb / h2l2, ({T})1 / a2); if (t < hi) hi = t;\n"
            f"        t = {pw}(bb / (({T})3 * h2l2), ({T})1 / a2); if (t < lo) lo = t;\n"
            f"    }}\n"
            f"    /* the powers are rounded (error grows like 1/a2): widen hi to stay an upper bound */\n"
            f"    t = hi * (({T})1 + ({T})32 * {eps} / a2); hi = (t < bb) ? t : bb;\n"
            f"    if (hi <= 0) return 0;   /* the root is below the smallest number */\n"
            f"    u = hi;\n"
            f"    for (it = 0; it < 100; ++it) {{\n"
            f"        {T} ua = {pw}(u, a), ua2 = {pw}(u, a2), f, g, un;\n"
            f"        f = u + hl1 * ua + h2l2 * ua2 - bb;\n"
            f"        if (f == 0) return u;\n"
            f"        if (f > 0) hi = u; else lo = u;\n"
            f"        if (hi - lo <= {eps} * hi) break;\n"
            f"        g = u + hl1 * a * ua + h2l2 * a2 * ua2;   /* u f'(u) */\n"
            f"        un = u * {ex}(-f / g);\n"
            f"        if (!(lo < un && un < hi)) {{\n"
            f"            if (hi - lo <= {narrow} * hi) return u;   /* f is at its rounding level */\n"
            f"            un = (lo > 0) ? lo * {sq}(hi / lo) : ({T})0.5 * hi;\n"
            f"        }}\n"
            f"        if ({c.fabs}(un - u) <= {eps} * u) return un;\n"
            f"        u = un;\n"
            f"    }}\n"
            f"    return u;\n}}\n"
        )
        body = (
            f"    {T} b = y - x1 - {h} * x2;\n"
            f"    {T} nx1, nx2;\n"
            f"    if (b == 0) {{\n"
            f"        nx1 = y;\n"
            f"        nx2 = x2;\n"
            f"    }} else {{\n"
            f"        {T} s = (b > 0) ? ({T})1 : ({T})-1;\n"
            f"        {T} bb = {c.fabs}(b);\n"
            f"        {T} u = root_(bb);\n"
            f"        if (u >= {tiny}) {{\n"
            f"            nx2 = x2 + {c.lit(k['hg2'])} * s * {pw}(u, {c.lit(k['alpha2m1'])});\n"
            f"        }} else {{   /* u below the normal numbers: the x2 term from the equation */\n"
            f"            {T} t2 = bb - u - {c.lit(k['hg1'])} * {pw}(u, {c.lit(k['alpha'])});\n"
            f"            nx2 = x2 + s * ((t2 > 0) ? t2 : ({T})0) / {h};\n"
            f"        }}\n"
            f"        nx1 = y - s * u;\n"
            f"    }}\n"
        )
        return root, body


#: in display order (the registry's, the benchmark's)
SCHEMES = (SIHD2, SIHD1, ImplicitLevant, ImplicitHomogeneous, ExplicitLevant, HighGain, ExplicitHomogeneous)
