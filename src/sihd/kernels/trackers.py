"""The steps of the recursive baselines: the backward difference, the alpha-beta-gamma tracker, zero.

Each is a kernel (:func:`sihd.kernels.register`) run by the generic loops of
:mod:`sihd.kernels.loops`, like the paper's schemes: blocks, four interleaved
channels, irregular timestamps (the constants recomputed for each period),
NaN samples predicted over, the tuner's population loops and the one-sample
path of ``step()``. None of their states predicts the next sample (``prior``
is False): each holds the estimates at the current sample.

Backward difference, state ``(x1, x2)``, constants ``c[0] = h``::

    x2 <- (y - x1)/h,   x1 <- y          (a missing sample: x1 <- x1 + h*x2)

Alpha-beta-gamma tracker, state ``(x, v, a)``, parameter vector
``p = [alpha, beta, gamma]``, constants::

    c[0] h          sampling period (s)
    c[1] alpha      position gain
    c[2] beta/h     velocity gain
    c[3] 2*gamma/h**2   acceleration gain

predict ``xp = x + h*v + h**2/2*a``, ``vp = v + h*a``; correct with
``r = y - xp``: ``x = xp + alpha*r``, ``v = vp + beta/h*r``,
``a = a + 2*gamma/h**2*r`` (a missing sample keeps the prediction). The
steady-state Kalman filter of a constant-acceleration model is this tracker
with ``(alpha, beta, gamma) = (K0, K1*h, K2*h**2/2)``
(:class:`sihd.baselines.KalmanCA`).

Zero, state ``(x1, x2)``, constants ``c[0] = h`` (unused)::

    x1 <- y,   x2 <- 0                   (a missing sample holds x1)
"""

import numba as nb

from .registry import Kernel, register

#: periods the alpha-beta-gamma tracker can use: h**2 and 1/h**2 then stay far from the float64 limits
H_MIN, H_MAX = 1e-150, 1e150

_JIT = dict(cache=True, nogil=True, inline="always", error_model="numpy")


@nb.njit(cache=True, nogil=True, error_model="numpy")
def period_consts(code, p, h, c):
    """Fill ``c`` with the one constant of the backward difference and of zero: the period ``h`` (s)."""
    c[0] = h


@nb.njit(**_JIT)
def step_backward_difference(c, s, y):
    """``x2 <- (y - x1)/h``, ``x1 <- y``."""
    x1, x2 = s
    nx2 = (y - x1) / c[0]
    return y, nx2


@nb.njit(**_JIT)
def backward_difference_predict(c, s):
    """The state after a missing sample: ``x1 <- x1 + h*x2``, x2 held."""
    x1, x2 = s
    return x1 + c[0] * x2, x2


@nb.njit(cache=True, nogil=True, error_model="numpy")
def alpha_beta_gamma_consts(code, p, h, c):
    """Fill ``c`` with the tracker's constants at period ``h`` (s): ``h``, ``alpha``, ``beta/h``, ``2*gamma/h**2``."""
    c[0] = h
    c[1] = p[0]
    c[2] = p[1] / h
    c[3] = 2.0 * p[2] / (h * h)


@nb.njit(**_JIT)
def step_alpha_beta_gamma(c, s, y):
    """Predict over one period, then correct with the residual ``r = y - xp`` (see the module notes)."""
    x, v, a = s
    xp = x + c[0] * v + 0.5 * c[0] * c[0] * a
    vp = v + c[0] * a
    r = y - xp
    return xp + c[1] * r, vp + c[2] * r, a + c[3] * r


@nb.njit(**_JIT)
def alpha_beta_gamma_predict(c, s):
    """The state after a missing sample: the prediction ``(x + h*v + h**2/2*a, v + h*a, a)``."""
    x, v, a = s
    xp = x + c[0] * v + 0.5 * c[0] * c[0] * a
    vp = v + c[0] * a
    return xp, vp, a


@nb.njit(**_JIT)
def step_zero(c, s, y):
    """``x1 <- y``, ``x2 <- 0``."""
    return y, 0.0


@nb.njit(**_JIT)
def zero_predict(c, s):
    """The state after a missing sample: x1 held, ``x2 = 0``."""
    x1, x2 = s
    return x1, 0.0


#: the kernels (:func:`sihd.kernels.register`)
BACKWARD_DIFFERENCE = register(Kernel(
    name="backward_difference", step=step_backward_difference, predict=backward_difference_predict,
    consts=period_consts, width=2, nout=2, nconst=1, label="backward difference"))
ALPHA_BETA_GAMMA = register(Kernel(
    name="alpha_beta_gamma", step=step_alpha_beta_gamma, predict=alpha_beta_gamma_predict,
    consts=alpha_beta_gamma_consts, width=3, nout=2, nconst=4, label="alpha-beta-gamma tracker"))
ZERO = register(Kernel(name="zero", step=step_zero, predict=zero_predict, consts=period_consts, width=2, nout=2,
                       nconst=1, label="zero estimator"))
