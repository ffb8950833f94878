"""The differentiators of the paper: explicit (14), implicit (15), SIHD-1
(17)-(20), SIHD-2 (35)-(37), with the theta projectors of Section V.

Each class validates its parameters once, holds the state ``(x1, x2)`` per
channel and calls the numba kernels of :mod:`sihd.kernels`. All share the
interface of :class:`sihd.base.Differentiator`.

Parameter names follow the paper: ``h`` (s), ``alpha``, ``mu``, ``lambda1``,
``lambda2``, ``theta1``, ``theta2``; the effective gains of the
continuous-time differentiator (12) are ``lambda1*mu`` and ``lambda2*mu**2``.
"""

from __future__ import annotations

import numpy as np

from . import kernels as K
from ._validation import POSITIVE, THETA, Range
from .base import Differentiator

#: channel count and sample count above which channels run on several threads
_PARALLEL_MIN_CHANNELS = 2
_PARALLEL_MIN_WORK = 200_000

_MESSAGES = {
    K.BAD_NAN: "is NaN; pass nan_policy='predict' to treat NaN samples as missing",
    K.BAD_INF: "is infinite; infinite samples are always rejected",
}

_GAINS = {"mu": POSITIVE, "lambda1": POSITIVE, "lambda2": POSITIVE}
_GAIN_DEFAULTS = {"mu": 1.0, "lambda1": 1e6, "lambda2": 1e6}


_POOL = None


def _pool():
    """The thread pool that runs channel groups (the kernels release the GIL)."""
    global _POOL
    if _POOL is None:
        from concurrent.futures import ThreadPoolExecutor

        _POOL = ThreadPoolExecutor(max_workers=_threads(), thread_name_prefix="sihd")
    return _POOL


def _threads() -> int:
    import os

    import numba

    return max(1, min(int(numba.get_num_threads()), os.cpu_count() or 1))


class _KernelScheme(Differentiator):
    """A scheme run by the kernels: state (m, 2) = (x1, x2) per channel."""

    _code: int = -1
    #: fixed values of parameters the class does not expose (e.g. alpha)
    _fixed: dict[str, float] = {}

    def _setup(self) -> None:
        v = {**self._fixed, **self._params}
        self._p = np.array(
            [v["alpha"], v["mu"], v["lambda1"], v["lambda2"], v.get("theta1", 0.0), v.get("theta2", 0.0)],
            dtype=np.float64,
        )
        self._c = np.empty(K.N_CONSTS)
        K.compute_consts(self._code, self._p, self.h, self._c)
        self._k = K.KERNELS[self._code]
        self._step_once = self._k.step_once
        self._check_gains()

    def _check_gains(self) -> None:
        # The explicit and implicit steps multiply by h*lambda1*mu, h*lambda2*mu**2 and
        # h**2*lambda2*mu**2 on every sample: if one is not a finite double, even
        # e1 = 0 would give 0*inf. SIHD-1/2 use a product only in the branch of its
        # projector: a gain too large to represent whose branch is unreachable (the
        # threshold computed in logs is +inf, the exact limit) is harmless, but the
        # gains of the reachable branches must be finite.
        c = self._c
        # the gain, and what makes it smaller
        g1 = ("h*lambda1*mu", "reduce mu, lambda1 or h")
        g2 = ("h*lambda2*mu**2", "reduce mu, lambda2 or h")
        if self._code in (K.SIHD1, K.SIHD2):
            names = {}
            if c[1] < np.inf:  # N1 can saturate: x1 <- x1 + h*x2 + h*lambda1*mu*[e]^alpha
                names[5] = g1
            if c[1] > 0.0:  # SD is not empty
                if self._code == K.SIHD1:  # inside SD: x2 <- x2 + (lambda2/lambda1)*mu*(1-theta1)*[e]^alpha
                    names[4] = ("(lambda2/lambda1)*mu*(1-theta1)", "reduce lambda2 or mu, or raise lambda1 or theta1")
                else:
                    if c[2] > 0.0:  # both unsaturated: x2 <- x2 + (1-theta2)*e/h
                        names[3] = ("(1-theta2)/h", "raise h or theta2")
                    if c[2] < c[1]:  # N2 saturated inside SD: x2 <- x2 + h*lambda2*mu**2*[e]^(2alpha-1)
                        names[6] = g2
        else:
            names = {5: g1, 6: g2, 7: ("h**2*lambda2*mu**2", "reduce mu, lambda2 or h")}
        for i, (what, advice) in names.items():
            if not np.isfinite(c[i]):
                raise ValueError(
                    f"{type(self).__name__}: the effective gain {what} overflows float64 with "
                    f"{self._describe()}; {advice}"
                )

    @property
    def consts(self) -> dict[str, float]:
        """The precomputed constants at the nominal period (for export and checks).

        ``thr1``/``thr2`` are the thresholds on |e1| below which the projectors
        N1/N2 are unsaturated (SD of (20) and (37), Section V).
        """
        names = ("h", "thr1", "thr2", "k2", "q1", "hg1", "hg2", "h2g2", "alpha", "alpha2m1", "theta1")
        return dict(zip(names, (float(x) for x in self._c)))

    def _init_state(self, y0, x1, x2):
        m = y0.shape[0]
        st = np.empty((m, 2))
        st[:, 0] = y0 if x1 is None else np.broadcast_to(np.asarray(x1, dtype=np.float64), (m,))
        st[:, 1] = 0.0 if x2 is None else np.broadcast_to(np.asarray(x2, dtype=np.float64), (m,))
        return st

    def _raise(self, status: int, k: int, j: int, value: float, one: bool = False) -> None:
        where = "y" if one else (f"y[{k}]" if self._st.shape[0] == 1 else f"y[{k}, {j}]")
        if status == K.BAD_OVERFLOW:
            raise OverflowError(
                f"the estimate overflowed to a non-finite value at sample {k} (channel {j}); "
                f"{type(self).__name__}({self._describe()}) is unstable on this input: "
                "reduce the gains (mu, lambda1, lambda2) or h"
            )
        raise ValueError(f"{where}={value!r} {_MESSAGES[status]}")

    def _describe(self) -> str:
        return ", ".join(f"{k}={v:g}" for k, v in self.params.items())

    def _run(self, y, t, t_prev):
        n, m = y.shape
        h_prev = self._h_last
        saved = None
        if t.shape[0] == 0 and h_prev != self.h:
            # a regular block after an irregular one: its first step has period h
            saved = self._st.copy()
            self._move_horizon(self.h - h_prev)
            h_prev = self.h
        out1 = np.empty((n, m))
        out2 = np.empty((n, m))
        predict = self.nan_policy == "predict"
        nthreads = _threads()
        if m >= _PARALLEL_MIN_CHANNELS and n * m >= _PARALLEL_MIN_WORK and nthreads > 1:
            s, k, j = self._run_threads(y, t, t_prev, h_prev, predict, out1, out2, min(nthreads, m))
        else:
            run = self._k.run_grouped if m >= 4 else self._k.run
            s, k, j = run(self._p, self._c, y, t, t_prev, h_prev, self._st, predict, out1, out2, 0, m)
        if s != K.OK:
            if saved is not None:
                self._st[:] = saved
            self._raise(s, k, j, float(y[k, j]))
        return out1, out2

    def _run_threads(self, y, t, t_prev, h_prev, predict, out1, out2, nchunks):
        # channel groups on threads; the state is committed only if every group succeeded
        m = y.shape[1]
        work = self._st.copy()
        bounds = [((g * m) // nchunks, ((g + 1) * m) // nchunks) for g in range(nchunks)]
        futures = [
            _pool().submit(self._k.run_grouped, self._p, self._c, y, t, t_prev, h_prev, work, predict, out1, out2,
                           j0, j1)
            for j0, j1 in bounds
        ]
        results = [f.result() for f in futures]
        bad = [r for r in results if r[0] != K.OK]
        if bad:
            return min(bad, key=lambda r: (r[1], r[2]))
        self._st[:] = work
        return K.OK, -1, -1

    def _move_horizon(self, dh: float) -> None:
        # x1 of the SIHD and explicit schemes predicts the next sample over one
        # period: move that prediction when the period changes (see make_kernels)
        if self._k.prior:
            self._st[:, 0] += dh * self._st[:, 1]

    def step(self, y, t=None):
        # fast path of Differentiator.step: one float into a one-channel stream
        row = self._row
        # (t_last != t_last: no timestamp to advance; h_last == h: no horizon to move)
        if row is not None and t is None and isinstance(y, float) and self._t_last != self._t_last \
                and self._h_last == self.h:
            s, x1, x2 = self._step_once(self._c, row, y)
            if s == K.OK:
                return x1, x2
            return self._step_failed(s, y)
        return super().step(y, t)

    step.__doc__ = Differentiator.step.__doc__

    def _step1(self, y: float):
        s, x1, x2 = self._step_once(self._c, self._row, y)
        if s == K.OK:
            return x1, x2
        return self._step_failed(s, y)

    def _step_failed(self, s: int, y: float):
        if s == K.BAD_NAN and self.nan_policy == "predict":
            s, x1, x2 = K.predict_once(self._c, self._row)
            if s == K.OK:
                return x1, x2
        self._raise(s, 0, 0, y, one=True)


class ExplicitHomogeneous(_KernelScheme):
    """Explicit Euler discretization (14) of the homogeneous differentiator (12).

    One step, with ``e1 = y(k) - x1`` (NOTES.md: the paper's ``e1^+`` in (14)
    is a typo)::

        x1 <- x1 + h*(x2 + lambda1*mu*[e1]^alpha)
        x2 <- x2 + h*lambda2*mu^2*[e1]^(2*alpha-1)

    alpha = 1/2 is the explicit super-twisting (Levant) differentiator,
    alpha = 1 a linear high-gain observer. Explicit schemes chatter with an
    amplitude given by (9)-(10) (Section II-A); they are here as baselines.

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

    Examples
    --------
    >>> import numpy as np, sihd
    >>> d = sihd.ExplicitHomogeneous(h=1e-3, alpha=1.0, mu=1.0, lambda1=20.0, lambda2=100.0)
    >>> est = d.process(2.0 * np.arange(5000) * 1e-3)
    >>> round(float(est.x2[-1]), 6)
    2.0
    """

    method = "explicit_homogeneous"
    _code = K.EXPLICIT
    param_ranges = {"alpha": Range(0.5, 1.0), **_GAINS}
    defaults = {"alpha": 0.5, **_GAIN_DEFAULTS}


class ExplicitLevant(ExplicitHomogeneous):
    """Explicit Euler super-twisting (Levant) differentiator: (14) with alpha = 1/2.

    ``x1 <- x1 + h*(x2 + lambda1*mu*|e1|^(1/2)*sign(e1))``,
    ``x2 <- x2 + h*lambda2*mu^2*sign(e1)``. Parameters as
    :class:`ExplicitHomogeneous` without ``alpha``.
    """

    method = "explicit_levant"
    param_ranges = dict(_GAINS)
    defaults = dict(_GAIN_DEFAULTS)
    _fixed = {"alpha": 0.5}


class HighGain(ExplicitHomogeneous):
    """Linear high-gain observer: (14) with alpha = 1.

    ``x1 <- x1 + h*(x2 + lambda1*mu*e1)``, ``x2 <- x2 + h*lambda2*mu^2*e1``:
    stable for small enough ``h*lambda1*mu``. Parameters as
    :class:`ExplicitHomogeneous` without ``alpha``.
    """

    method = "high_gain"
    param_ranges = dict(_GAINS)
    defaults = dict(_GAIN_DEFAULTS)
    _fixed = {"alpha": 1.0}


class SIHD1(_KernelScheme):
    """Semi-implicit homogeneous Euler differentiator with one projector.

    Implements (17)-(20) with the theta1 projector of Section V (read as in
    NOTES.md): ``N1 = sat((1-theta1)*[e1]^(1-alpha)/(lambda1*mu*h))``,
    ``E = 1`` iff N1 is unsaturated (e1 in SD, (20)). Inside SD the update is
    ``x2 <- x2 + (lambda2/lambda1)*mu*(1-theta1)*[e1]^alpha``,
    ``x1 <- x1 + h*x2 + (1-theta1)*e1``; outside, x2 is held and
    ``x1 <- x1 + h*(x2 + lambda1*mu*[e1]^alpha)``.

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
    """

    method = "sihd1"
    _code = K.SIHD1
    param_ranges = {"alpha": Range(0.5, 1.0, hi_closed=False), **_GAINS, "theta1": THETA}
    defaults = {"alpha": 0.75, **_GAIN_DEFAULTS, "theta1": 0.0}


class SIHD2(_KernelScheme):
    """Semi-implicit homogeneous Euler differentiator with two projectors.

    Implements (35)-(37) of the paper with the theta-projectors of Section V
    (read as in NOTES.md)::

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
    itself).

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

    Examples
    --------
    >>> import numpy as np, sihd
    >>> d = sihd.SIHD2(h=0.01)              # theta = 0: the backward difference
    >>> d.process(np.array([0.0, 1.0, 3.0])).x2
    array([  0., 100., 200.])
    """

    method = "sihd2"
    _code = K.SIHD2
    param_ranges = {"alpha": Range(0.5, 1.0, hi_closed=False), **_GAINS, "theta1": THETA, "theta2": THETA}
    defaults = {"alpha": 0.75, **_GAIN_DEFAULTS, "theta1": 0.0, "theta2": 0.0}


class ImplicitLevant(_KernelScheme):
    """Implicit Euler super-twisting differentiator of the paper's reference [8].

    Mojallizadeh, Brogliato, Acary, Int. J. Robust Nonlinear Control 31
    (2021), doi:10.1002/rnc.5710: the scheme (15) with alpha = 1/2, whose
    set-valued sign is resolved exactly and each step solved in closed form
    (NOTES.md). With ``b = y(k) - x1 - h*x2``, lambda_1 = lambda1*mu,
    lambda_2 = lambda2*mu^2:

    - if ``|b| <= h^2*lambda_2`` (dead zone): ``x2 <- (y - x1)/h``, ``x1 <- y``;
    - else ``x2 <- x2 + h*lambda_2*sign(b)`` and x1 from the root of a
      quadratic in ``sqrt|y - x1_new|``.

    x2 is the integral state v of the differentiator (not the slope
    ``(x1_new - x1)/h``). Parameters as :class:`ExplicitLevant`.
    """

    method = "implicit_levant"
    _code = K.IMPLICIT_LEVANT
    param_ranges = dict(_GAINS)
    defaults = dict(_GAIN_DEFAULTS)
    _fixed = {"alpha": 0.5}


class ImplicitHomogeneous(_KernelScheme):
    """Fully implicit Euler scheme (15) of the homogeneous differentiator (12).

    The new error ``r = y(k) - x1_new`` solves
    ``r + h*lambda_1*[r]^alpha + h^2*lambda_2*[r]^(2*alpha-1) = b`` with
    ``b = y(k) - x1 - h*x2``: strictly monotone, one root, solved to machine
    precision by safeguarded Newton iterations. Then
    ``x2 <- x2 + h*lambda_2*[r]^(2*alpha-1)``, ``x1 <- y(k) - r``.
    As Section II-B remarks, e1+ = 0 is never reached for alpha > 1/2: the
    scheme is here to be compared with.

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
    _code = K.IMPLICIT_HOMOGENEOUS
    param_ranges = {"alpha": Range(0.5, 1.0, lo_closed=False, hi_closed=False), **_GAINS}
    defaults = {"alpha": 0.75, **_GAIN_DEFAULTS}


SCHEMES = (ExplicitHomogeneous, ExplicitLevant, HighGain, SIHD1, SIHD2, ImplicitLevant, ImplicitHomogeneous)

__all__ = [c.__name__ for c in SCHEMES] + ["SCHEMES"]
