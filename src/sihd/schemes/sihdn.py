"""SIHD-n: the semi-implicit homogeneous Euler differentiator of arbitrary order n.

The paper names higher-order differentiation as its future work. SIHD-n
extends SIHD-2 to a state of n estimates ``(y, y', ..., y^(n-1))`` with one
theta-projector per row and placed in-domain dynamics: inside every row's
domain the error obeys a linear map whose poles the user chooses
(:mod:`sihd.schemes.design`). See :mod:`sihd.kernels.sihdn` for the step.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import POSITIVE, Choice, Range, Vector, check_param, check_real
from ..kernels.sihdn import CIN, COUT, EXP, N_MAX, N_PARAMS, THR, TAY
from ..kernels.sihdn import BY_ORDER as SIHDN_KERNELS
from ..space import Param, SearchSpace
from . import design
from ._kernel import KernelScheme

__all__ = ["SIHDN", "SIHD_N_CLASSES"]

_GATES = ("E1", "none")
#: the smallest distance of a searched pole to the unit circle
_MIN_GAP = 1e-5


def _order_space(n: int) -> SearchSpace:
    """The tuner's space of SIHD-n: alpha, mu and the poles of the in-domain map, stable by construction.

    ``n // 2`` complex pairs ``r e^(+-i phi)`` and, for odd n, one real pole p.
    The radii are searched as their distance to the unit circle ``1 - r`` on a
    log scale (the poles that smooth well lie within 1e-3 of it), the angles
    in [0, pi/2] (a pole of negative real part makes the error oscillate from
    sample to sample), the real pole as ``1 - p`` on a log scale, p in [-0.5, 1).
    """
    pairs, real = design.pole_layout(n)
    params = [Param("alpha", 1.0 - 1.0 / n + 1e-9, 1.0 - 1e-9), Param("mu", 1e-4, 1e5, log=True)]
    for i in range(pairs):
        params += [Param(f"pole_gap{i + 1}", _MIN_GAP, 1.0, log=True),
                   Param(f"pole_angle{i + 1}", 0.0, math.pi / 2)]
    if real:
        params.append(Param("pole_real_gap", _MIN_GAP, 1.5, log=True))
    return SearchSpace(tuple(params), {"lambdas": 1e6})


def _search_ranges(n: int) -> dict:
    pairs, real = design.pole_layout(n)
    out = {}
    for i in range(pairs):
        out[f"pole_gap{i + 1}"] = Range(0.0, 1.0, lo_closed=False)
        out[f"pole_angle{i + 1}"] = Range(0.0, math.pi)
    if real:
        out["pole_real_gap"] = Range(0.0, 2.0, lo_closed=False, hi_closed=False)
    return out


class SIHDN(KernelScheme):
    """Semi-implicit homogeneous Euler differentiator of order n, every derivative out.

    The state predicts ``(y, y', ..., y^(n-1))`` at the next sample. One step
    with the new sample ``y_k``, ``e = y_k - z_1``:

    - projector of row q (q = 1..n): ``r_q = c_q [e]^(q(1-alpha)) / (l_q (mu h)^q)``;
      row q is inside its domain iff ``|r_q| < 1``;
    - correction ``g_q = c_q e / h^(q-1)`` inside (no power is evaluated),
      ``g_q = h l_q mu^q [e]^(1-q(1-alpha))`` outside (continuous at ``|r_q| = 1``);
      with ``gate="E1"`` the rows q >= 2 are corrected only while row 1 is
      inside (the paper's E of SIHD-2);
    - estimate ``xhat = z + g``: the estimate at ``t_k`` of ``(y, y', ...)``,
      the output (``x1`` is the filtered y at t_k, ``x2`` its derivative...);
    - prediction ``z <- Phi(h) xhat``, the exact chain of integrators
      ``Phi_ij = h^(j-i)/(j-i)!``; with timestamps each prediction uses the
      period that elapsed until the next sample, and the thresholds too.

    Inside every domain the error of the prediction obeys
    ``eps+ = Phi (I - D c e_1^T) eps``, ``D = diag(1, 1/h, ..., 1/h^(n-1))``,
    whose spectrum does not depend on h: the in-domain coefficients c place
    its poles. With n = 2, ``gate="E1"`` and ``theta=(theta1, theta2)`` it is
    SIHD-2 (35)-(37).

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    n : int
        Model order, 2 to 8: n - 1 derivatives are estimated. Default 3.
    coefficients : sequence of n floats, optional
        The in-domain coefficients c; their in-domain map must be stable
        (spectral radius < 1).
    poles : float or sequence of n numbers, optional
        The poles of the in-domain map, in the open unit disc (complex ones in
        conjugate pairs); a scalar puts all n there. c is solved from them
        (:func:`sihd.schemes.design.coefficients_for_poles`).
    theta : float or sequence of n floats, optional
        Row-wise relaxations in [0, 1): ``c_q = c_q^deadbeat (1 - theta_q)``.
        Give at most one of ``coefficients``, ``poles``, ``theta``; default
        ``poles=0.5``.
    alpha : float
        Homogeneity exponent, in [1 - 1/n, 1). Default ``1 - 1/(2n)``.
    mu : float
        Gain scaling, > 0. Default 1.
    lambdas : float or sequence of n floats
        The gains l_q, > 0. Default 1e6 (the paper's value).
    gate : {"E1", "none"}
        Default "E1" at n = 2 (SIHD-2), "none" above (with large gains the
        E1 gate never lets rows >= 2 lock).
    nan_policy : {"raise", "predict"}
        See :class:`sihd.base.Differentiator`; a missing sample advances the
        estimate by the model, ``xhat <- Phi(h) xhat``.

    Attributes
    ----------
    coefficients : ndarray, shape (n,)
        The in-domain coefficients in use.
    n : int
        The model order.

    Notes
    -----
    Deadbeat coefficients (every pole at 0): n = 2 (1, 1); n = 3 (1, 3/2, 1);
    n = 4 (1, 11/6, 2, 1). With them, and gains so large that every row stays
    inside, the derivative estimates are the backward-difference formulas of
    order n - 1 and a polynomial of degree <= n - 1 is tracked exactly after
    n steps. Scaling y by a and mu by ``a^(1-alpha)`` scales every estimate
    by a.

    See Also
    --------
    SIHD2 : the case n = 2 of the paper.
    sihd.schemes.design : the in-domain map, its poles and coefficients.

    Examples
    --------
    >>> import numpy as np, sihd
    >>> d = sihd.SIHDN(h=0.1, n=3, poles=0.0, lambdas=1e12)     # deadbeat: backward differences
    >>> est = d.process(0.5 * (np.arange(6) * 0.1) ** 2)        # y = t^2/2: y' = t, y'' = 1
    >>> np.round(est.x[-1], 9).tolist()
    [0.125, 0.5, 1.0]
    """

    method = "sihdn"
    semi_implicit_homogeneous = True
    label = "SIHD-n"
    # the benchmark ranks each order as its own method (sihd3 ... sihd8), each with the same budget
    benchmarked = False
    kernel = SIHDN_KERNELS[3]
    #: the order a subclass fixes (``sihd3``...), or None
    n_fixed: int | None = None
    n_default = 3
    n_estimates = 3
    #: the layout of the kernel's parameter vector (sihd.kernels.sihdn)
    kernel_params = ("n", "gate", "alpha", "mu", *(f"lambda_{q}" for q in range(1, N_MAX + 1)),
                     *(f"c_{q}" for q in range(1, N_MAX + 1)))
    param_ranges = {
        "n": Range(2, N_MAX, integer=True), "gate": Choice(_GATES), "alpha": Range(0.5, 1.0, hi_closed=False),
        "mu": POSITIVE, "lambdas": Vector(POSITIVE), "coefficients": Vector(Range()),
    }
    defaults = {"mu": 1.0, "lambdas": (1e6,)}
    search_space = _order_space(3)
    search_ranges = _search_ranges(3)
    #: the tuner's first stage: mu at its upper bound, every row inside its domain, the poles placed
    tune_first = {"mu": "upper"}
    c_export = True

    def __init__(self, h: float, *, nan_policy: str = "raise", poles=None, theta=None, **params):
        n = check_param("n", params.get("n", self.n_fixed or self.n_default), self.param_ranges["n"])
        given = [k for k, v in (("coefficients", params.get("coefficients")), ("poles", poles), ("theta", theta))
                 if v is not None]
        if len(given) > 1:
            raise TypeError(f"{type(self).__name__} takes at most one of coefficients, poles and theta; "
                            f"got {', '.join(given)}")
        if poles is None and theta is None and "coefficients" not in params:
            poles = 0.5
        if poles is not None:
            params["coefficients"] = tuple(design.coefficients_for_poles(_check_poles(poles, n)).tolist())
        elif theta is not None:
            th = Vector(Range(0.0, 1.0, hi_closed=False)).check("theta", theta)
            if len(th) not in (1, n):
                raise ValueError(f"theta has {len(th)} values: give 1 or n = {n}")
            th = th * n if len(th) == 1 else th
            dead = design.deadbeat_coefficients(n)
            params["coefficients"] = tuple(float(d * (1.0 - t)) for d, t in zip(dead, th))
        params["n"] = n
        params.setdefault("gate", "E1" if n == 2 else "none")
        params.setdefault("alpha", 1.0 - 1.0 / (2.0 * n))
        super().__init__(h, nan_policy=nan_policy, **params)

    # ------------------------------------------------------------ the kernel
    @classmethod
    def from_search(cls, params: dict) -> dict:
        """Constructor parameters of a tuner's candidate: its poles (gaps to the unit circle, angles) as coefficients."""
        p = dict(params)
        n = int(p.get("n", cls.n_fixed or cls.n_default))
        pairs, real = design.pole_layout(n)
        if "pole_gap1" in p or "pole_real_gap" in p:
            radii = [1.0 - p.pop(f"pole_gap{i + 1}") for i in range(pairs)]
            angles = [p.pop(f"pole_angle{i + 1}") for i in range(pairs)]
            reals = [1.0 - p.pop("pole_real_gap")] if real else []
            p["coefficients"] = tuple(float(v) for v in design.coefficients_for_poles(
                design.poles_from_layout(radii, angles, reals)))
        return p

    @classmethod
    def kernel_rows(cls, params, npop: int) -> np.ndarray:
        """The kernel's parameter vectors (npop, N_PARAMS) of candidates given by columns or scalars.

        ``params`` may hold the poles in the tuner's layout (columns
        ``pole_gap1``, ``pole_angle1``...), solved into coefficients row by row.
        """
        full = {**cls.defaults, **params}
        n = int(np.asarray(full.get("n", cls.n_fixed or cls.n_default)).ravel()[0])
        P = np.zeros((npop, N_PARAMS))
        P[:, 0] = n
        P[:, 1] = 1.0 if full.get("gate", "E1" if n == 2 else "none") == "E1" else 0.0
        P[:, 2] = full.get("alpha", 1.0 - 1.0 / (2.0 * n))
        P[:, 3] = full.get("mu", 1.0)
        lam = np.broadcast_to(np.asarray(full.get("lambdas", 1e6), dtype=np.float64).ravel(), (n,)) \
            if np.size(full.get("lambdas", 1e6)) in (1, n) else None
        if lam is None:
            raise ValueError(f"lambdas must hold 1 or n = {n} values")
        P[:, 4:4 + n] = lam
        pairs, real = design.pole_layout(n)
        if "pole_gap1" in full or "pole_real_gap" in full:
            gaps = [np.broadcast_to(np.asarray(full[f"pole_gap{i + 1}"], float), (npop,)) for i in range(pairs)]
            angs = [np.broadcast_to(np.asarray(full[f"pole_angle{i + 1}"], float), (npop,)) for i in range(pairs)]
            rgap = np.broadcast_to(np.asarray(full["pole_real_gap"], float), (npop,)) if real else None
            for r in range(npop):
                poles = design.poles_from_layout([1.0 - g[r] for g in gaps], [a[r] for a in angs],
                                                 [1.0 - rgap[r]] if real else [])
                P[r, 12:12 + n] = design.coefficients_for_poles(poles)
        else:
            P[:, 12:12 + n] = np.asarray(full["coefficients"], dtype=np.float64)
        return P

    @classmethod
    def kernel_for(cls, params):
        """The kernel of the order in ``params`` (each order has its own compiled loops)."""
        return SIHDN_KERNELS[cls._order(params)]

    @classmethod
    def _order(cls, params) -> int:
        return int(np.asarray(params.get("n", cls.n_fixed or cls.n_default)).ravel()[0])

    def _setup(self) -> None:
        p = self._params
        n = p["n"]
        if self.n_fixed is not None and n != self.n_fixed:
            raise ValueError(f"n={n} is out of range: {type(self).__name__} has n = {self.n_fixed} "
                             f"(use sihd.SIHDN for another order)")
        lo = 1.0 - 1.0 / n
        check_real("alpha", p["alpha"], Range(lo, 1.0, hi_closed=False))
        lam = p["lambdas"]
        if len(lam) not in (1, n):
            raise ValueError(f"lambdas has {len(lam)} values: give 1 or n = {n}")
        p["lambdas"] = lam * n if len(lam) == 1 else lam
        c = p["coefficients"]
        if len(c) != n:
            raise ValueError(f"coefficients has {len(c)} values: SIHD-n of order n = {n} needs {n}")
        rho = design.spectral_radius(c)
        if not rho < 1.0:
            raise ValueError(f"coefficients={list(c)} are out of range: their in-domain map has spectral radius "
                             f"{rho:.6g} >= 1 (the error would not decay); choose poles in the open unit disc")
        self.n_estimates = n
        self.kernel = SIHDN_KERNELS[n]
        super()._setup()

    def _check_consts(self) -> None:
        c = self._c
        n = self._params["n"]
        bad = [f"h**{j}/{j}!" for j in range(n) if not np.isfinite(c[TAY + j]) or (j and c[TAY + j] == 0.0)]
        bad += [f"c_{q + 1}/h**{q}" for q in range(n) if not np.isfinite(c[CIN + q])]
        if bad:
            raise ValueError(f"h={self.h!r} is out of range for SIHD-n of order {n}: {', '.join(bad)} is not a finite, "
                             "non-zero double")

    @property
    def coefficients(self) -> np.ndarray:
        """The in-domain coefficients c in use, shape (n,)."""
        return np.array(self._params["coefficients"])

    @property
    def n(self) -> int:
        """The model order."""
        return self._params["n"]

    @property
    def consts(self) -> dict:
        """The constants at the nominal period, by row (thresholds, gains, exponents, Taylor terms)."""
        n = self._params["n"]
        c = self._c
        return {"h": float(c[0]), "n": n, "gate": self._params["gate"],
                "thr": [float(c[THR + q]) for q in range(n)], "inside": [float(c[CIN + q]) for q in range(n)],
                "outside": [float(c[COUT + q]) for q in range(n)], "exponent": [float(c[EXP + q]) for q in range(n)],
                "taylor": [float(c[TAY + j]) for j in range(n)]}

    def _init_state(self, y0, x1=None, x2=None, *higher):
        # the given estimates are the prediction at the first sample: the state is the
        # estimate one period before, Phi(-h) times them
        m = y0.shape[0]
        n = self._params["n"]
        vals = (x1, x2, *higher)
        z = np.zeros((m, n))
        z[:, 0] = y0 if x1 is None else np.broadcast_to(np.asarray(x1, dtype=np.float64), (m,))
        for q in range(1, n):
            v = vals[q] if q < len(vals) else None
            if v is not None:
                z[:, q] = np.broadcast_to(np.asarray(v, dtype=np.float64), (m,))
        return design.apply_start_matrix(self.start_matrix(), z) if np.any(z[:, 1:]) else z

    def start_matrix(self) -> np.ndarray:
        """The state that :meth:`reset` sets from the given estimates, as a matrix: ``Phi(-h)``, (n, n).

        The estimates are the prediction at the first sample, so the state is
        the estimate one period before: ``s = Phi(-h) x`` with ``Phi(t)`` the
        Taylor matrix ``t**(j-i)/(j-i)!`` (upper triangular, unit diagonal).
        """
        return design.taylor_matrix(self._params["n"], -self.h)

    def _describe(self) -> str:
        return ", ".join(f"{k}={v}" if isinstance(v, str) else
                         (f"{k}=[{', '.join(f'{u:g}' for u in v)}]" if isinstance(v, tuple) else f"{k}={v:g}")
                         for k, v in self.params.items())



def _check_poles(poles, n):
    """``poles`` as n complex numbers in the open unit disc, complex ones in conjugate pairs."""
    if isinstance(poles, (str, bytes)):
        raise TypeError(f"poles must be a number or a list of n = {n} numbers, got {poles!r}")
    p = np.atleast_1d(np.asarray(poles))
    if p.dtype.kind not in "fiuc" or p.ndim != 1:
        raise TypeError(f"poles must be a number or a list of n = {n} numbers, got {poles!r}")
    p = p.astype(np.complex128)
    if p.size == 1:
        p = np.repeat(p, n)
    if p.size != n:
        raise ValueError(f"poles has {p.size} values: SIHD-n of order n = {n} needs 1 or {n}")
    if not np.all(np.isfinite(p)) or not np.all(np.abs(p) < 1.0):
        raise ValueError(f"poles={np.asarray(poles).tolist()} are out of range: every pole must lie in the open "
                         "unit disc (|p| < 1)")
    if not np.allclose(np.sort_complex(p), np.sort_complex(np.conj(p)), rtol=0.0, atol=1e-12):
        raise ValueError(f"poles={np.asarray(poles).tolist()}: complex poles must come in conjugate pairs")
    return p


def _fixed_order(n: int):
    """The class of SIHD-n with n fixed, registered as ``sihd<n>``."""
    return type(f"SIHD{n}", (SIHDN,), {
        "__doc__": f"SIHD-n with n = {n} (``sihd{n}``): estimates y and its first {n - 1} derivatives. "
                   f"See :class:`SIHDN`.",
        "__module__": __name__,
        "method": f"sihd{n}", "label": f"SIHD-{n}", "n_fixed": n, "n_default": n, "n_estimates": n,
        "kernel": SIHDN_KERNELS[n], "benchmarked": True,
        "param_ranges": {**SIHDN.param_ranges, "n": Range(n, n, integer=True)},
        "search_space": _order_space(n), "search_ranges": _search_ranges(n),
    })


#: SIHD-3 ... SIHD-8, each with its order fixed
SIHD_N_CLASSES = tuple(_fixed_order(n) for n in range(3, N_MAX + 1))
