"""One step of each discrete scheme of the paper, as numba functions of plain floats.

Every step takes the constants ``c`` of the current sampling period (see
:func:`paper_consts`), the state ``s = (x1, x2)`` and the new sample ``y``,
and returns the new state. They allocate nothing and are inlined into the
loops of :mod:`sihd.kernels.loops`; the same source also runs as plain Python
for :meth:`sihd.base.Differentiator.step` (:mod:`sihd.kernels.python`), so
they use :mod:`math` only and call other kernel functions by their bare name.

Notation (docs/core.md, the reading of the paper): ``[x]^a = |x|^a sign(x)``,
``e = y - x1`` is the current error, ``lambda_1 = l1*mu`` and
``lambda_2 = l2*mu**2`` are the effective gains.

Parameter vector ``p`` of the family (unused entries ignored)::

    p = [alpha, mu, lambda1, lambda2, theta1, theta2]

Constants ``c`` (filled by :func:`paper_consts`)::

    c[0] h          sampling period (s)
    c[1] thr1       |e| < thr1  <=>  projector N1 unsaturated, e in SD (20)
    c[2] thr2       |e| < thr2  <=>  projector N2 unsaturated
    c[3] k2         (1 - theta2)/h, unsaturated x2 gain of SIHD-2
    c[4] q1         (l2/l1)*mu*(1 - theta1), unsaturated x2 gain of SIHD-1
    c[5] hg1        h*l1*mu      (saturated x1 correction)
    c[6] hg2        h*l2*mu**2   (saturated x2 correction)
    c[7] h2g2       h**2*l2*mu**2 (implicit schemes: dead zone)
    c[8] alpha
    c[9] 2*alpha-1
    c[10] theta1
"""

import math

import numba as nb

from .power import spow
from .registry import Kernel, register

#: length of the parameter vector and of the constants of the family
N_PARAMS = 6
N_CONSTS = 11

_JIT = dict(cache=True, nogil=True, inline="always", error_model="numpy")


@nb.njit(cache=True, nogil=True, error_model="numpy")
def paper_consts(code, p, h, c):
    """Fill ``c`` with the constants of the paper's schemes at period ``h`` (s) from ``p``.

    ``code`` is the kernel's code, which the loops pass to every consts
    function; the paper's schemes share these constants and do not read it.

    The projector thresholds (docs/core.md): N1 is unsaturated iff
    ``|e| < (l1*mu*h/(1-theta1))**(1/(1-alpha))`` (the set SD of (20) with the
    theta-projector of Section V) and N2 iff
    ``|e| < (l2*mu**2*h**2/(1-theta2))**(1/(2-2*alpha))`` ((37), Section V).
    A threshold that overflows is +inf (never saturated), one that
    underflows is 0 (always saturated): both are exact limits.
    """
    alpha = p[0]
    mu = p[1]
    l1 = p[2]
    l2 = p[3]
    th1 = p[4]
    th2 = p[5]
    g1 = l1 * mu
    g2 = l2 * mu * mu
    c[0] = h
    if alpha < 1.0:
        # log form avoids overflow inside the base before the power
        lg1 = math.log(l1) + math.log(mu) + math.log(h)
        lg2 = math.log(l2) + 2.0 * (math.log(mu) + math.log(h))
        c[1] = math.exp((lg1 - math.log1p(-th1)) / (1.0 - alpha))
        c[2] = math.exp((lg2 - math.log1p(-th2)) / (2.0 - 2.0 * alpha))
    else:
        c[1] = math.inf
        c[2] = math.inf
    c[3] = (1.0 - th2) / h
    c[4] = (l2 / l1) * mu * (1.0 - th1)
    c[5] = h * g1
    c[6] = h * g2
    c[7] = h * h * g2
    # a partial product may overflow (or underflow) where the whole one would not:
    # only then take the product from logs (elsewhere the bits stay those above)
    if not (0.0 < c[4] < math.inf) and th1 < 1.0:
        c[4] = math.exp(math.log(l2) - math.log(l1) + math.log(mu) + math.log1p(-th1))
    if not (0.0 < c[5] < math.inf):
        c[5] = math.exp(math.log(h) + math.log(l1) + math.log(mu))
    if not (0.0 < c[6] < math.inf):
        c[6] = math.exp(math.log(h) + math.log(l2) + 2.0 * math.log(mu))
    if not (0.0 < c[7] < math.inf):
        c[7] = math.exp(2.0 * math.log(h) + math.log(l2) + 2.0 * math.log(mu))
    c[8] = alpha
    c[9] = 2.0 * alpha - 1.0
    c[10] = th1


@nb.njit(**_JIT)
def step_explicit(c, s, y):
    """Explicit Euler (14) of the homogeneous differentiator (12).

    ``x2 <- x2 + h*l2*mu^2*[e]^(2a-1)``, ``x1 <- x1 + h*(x2_old + l1*mu*[e]^a)``.
    alpha = 1/2 is the explicit super-twisting (Levant) differentiator,
    alpha = 1 a linear high-gain observer.
    """
    x1, x2 = s
    e = y - x1
    a = c[8]
    if a == 1.0:
        nx1 = x1 + c[0] * x2 + c[5] * e
        nx2 = x2 + c[6] * e
    else:
        nx1 = x1 + c[0] * x2 + c[5] * spow(e, a)
        nx2 = x2 + c[6] * spow(e, c[9])
    return nx1, nx2


@nb.njit(**_JIT)
def step_sihd1(c, s, y):
    """SIHD-1, equations (17)-(20) with the theta1 projector of Section V.

    Inside SD (``|e| < thr1``): ``E = 1`` and
    ``x2 <- x2 + (l2/l1)*mu*(1-theta1)*[e]^a`` (the exact simplification of
    ``h*l2*mu^2*|e|^(2a-1)*N1``), ``x1 <- y - theta1*e + h*x2_new``.
    Outside: ``E = 0`` (x2 unchanged), ``x1 <- x1 + h*(x2 + l1*mu*[e]^a)``.
    """
    x1, x2 = s
    e = y - x1
    ae = abs(e)
    if ae < c[1]:
        nx2 = x2 + c[4] * spow(e, c[8])
        nx1 = (y - c[10] * e) + c[0] * nx2
    else:
        nx2 = x2
        nx1 = x1 + c[0] * nx2 + c[5] * spow(e, c[8])
    return nx1, nx2


@nb.njit(**_JIT)
def step_sihd2(c, s, y):
    """SIHD-2, equations (35)-(37) with the theta projectors of Section V.

    ``E`` and N1 from (36), N2 from (37). Unsaturated products simplify
    exactly (docs/core.md), so the linear regime costs no power function::

        x2 <- x2 + (1-theta2)*e/h            (|e| < thr1 and |e| < thr2)
        x2 <- x2 + h*l2*mu^2*[e]^(2a-1)      (|e| < thr1, N2 saturated)
        x2 <- x2                             (e outside SD: E = 0)
        x1 <- y - theta1*e + h*x2_new        (N1 unsaturated)
        x1 <- x1 + h*(x2_new + l1*mu*[e]^a)  (N1 saturated)
    """
    x1, x2 = s
    e = y - x1
    ae = abs(e)
    if ae < c[1]:
        if ae < c[2]:
            nx2 = x2 + c[3] * e
        else:
            nx2 = x2 + c[6] * spow(e, c[9])
        nx1 = (y - c[10] * e) + c[0] * nx2
    else:
        nx2 = x2
        nx1 = x1 + c[0] * nx2 + c[5] * spow(e, c[8])
    return nx1, nx2


@nb.njit(**_JIT)
def step_implicit_levant(c, s, y):
    """Implicit Euler discretization of the alpha = 1/2 differentiator.

    The scheme of the paper's reference [8] (Mojallizadeh, Brogliato, Acary,
    2021), written as (15) with alpha = 1/2, solved in closed form with the
    set-valued sign resolved exactly. With ``b = y - x1 - h*x2``:

    - dead zone ``|b| <= h^2*lambda_2``: ``x2 <- (y - x1)/h``, ``x1 <- y``;
    - otherwise ``s = sign(b)``, ``c = |b| - h^2*lambda_2``,
      ``rho = 2c/(h*lambda_1 + sqrt(h^2*lambda_1^2 + 4c))`` (``rho^2 = |y - x1_new|``),
      ``x2 <- x2 + h*lambda_2*s``, ``x1 <- x1 + h*(x2_new + lambda_1*s*rho)``.

    x2 is the integral state v of the differentiator, not the slope.
    """
    x1, x2 = s
    h = c[0]
    b = y - x1 - h * x2
    if abs(b) <= c[7]:
        return y, (y - x1) / h
    sg = 1.0 if b > 0.0 else -1.0
    cc = abs(b) - c[7]
    hl1 = c[5]
    if hl1 < 1e150 and cc < 1e300:
        root = math.sqrt(hl1 * hl1 + 4.0 * cc)
    else:  # the same without overflow (hypot is slower: only where the squares would overflow)
        root = math.hypot(hl1, 2.0 * math.sqrt(cc))
    rho = 2.0 * cc / (hl1 + root)
    nx2 = x2 + c[6] * sg
    nx1 = x1 + h * nx2 + hl1 * sg * rho
    return nx1, nx2


@nb.njit(**_JIT)
def paper_move(c, s, dh):
    """A one-period-ahead prediction moved to a horizon longer by ``dh`` (s): ``x1 <- x1 + dh*x2``."""
    return s[0] + dh * s[1], s[1]


@nb.njit(**_JIT)
def paper_predict(c, s):
    """The state after a missing sample: ``x1 <- x1 + h*x2``, x2 held."""
    x1, x2 = s
    return x1 + c[0] * x2, x2


#: the smallest normal double: below it a root of the implicit equation has lost digits
TINY = 2.2250738585072014e-308


@nb.njit(cache=True, nogil=True, error_model="numpy")
def implicit_root(bb, hl1, h2l2, a, a2):
    """Unique root ``u`` in ``[0, bb]`` of ``u + hl1*u^a + h2l2*u^a2 = bb``.

    ``bb >= 0``, ``0 < a2 = 2a - 1 < a < 1``. In ``v = log(u)`` the left side
    ``g(v) = e^v + hl1*e^(a v) + h2l2*e^(a2 v)`` is increasing and convex, so
    Newton's method in v started right of the root converges monotonically
    and quadratically, whatever the exponents (Newton in u crawls when a2 is
    small, where u^a2 is nearly flat). The iterates are kept inside a bracket
    ``[lo, hi]`` (geometric bisection if one leaves it). The start ``hi`` is
    the smallest u at which one term alone reaches bb; ``lo`` the smallest u
    at which one term reaches bb/3 (below it the sum cannot reach bb).
    """
    if bb <= 0.0:
        return 0.0
    hi = bb
    lo = bb / 3.0
    if hl1 > 0.0:
        hi = min(hi, (bb / hl1) ** (1.0 / a))
        lo = min(lo, (bb / (3.0 * hl1)) ** (1.0 / a))
    if h2l2 > 0.0:
        hi = min(hi, (bb / h2l2) ** (1.0 / a2))
        lo = min(lo, (bb / (3.0 * h2l2)) ** (1.0 / a2))
    # the powers above are rounded (their relative error grows like 1/a2):
    # widen hi so that it stays a true upper bound (bb itself always is one)
    hi = min(bb, hi * (1.0 + 32.0 * 2.3e-16 / a2))
    if hi <= 0.0:
        return 0.0  # the root is below the smallest double
    u = hi
    for _ in range(100):
        ua = u**a
        ua2 = u**a2
        f = u + hl1 * ua + h2l2 * ua2 - bb
        if f == 0.0:
            return u
        if f > 0.0:
            hi = u
        else:
            lo = u
        if hi - lo <= 2.3e-16 * hi:
            break
        g = u + hl1 * a * ua + h2l2 * a2 * ua2  # u * f'(u) = dg/dv
        un = u * math.exp(-f / g)
        if not (lo < un < hi):
            if hi - lo <= 1e-12 * hi:
                # Newton points outside a bracket this narrow only when f is
                # at the level of its own rounding: u is the root
                return u
            un = lo * math.sqrt(hi / lo) if lo > 0.0 else 0.5 * hi
        if abs(un - u) <= 2.3e-16 * u:
            return un
        u = un
    return u


@nb.njit(**_JIT)
def step_implicit_homogeneous(c, s, y):
    """Fully implicit Euler scheme (15) at a general alpha in (1/2, 1).

    With ``b = y - x1 - h*x2`` the new error ``r = y - x1_new`` solves
    ``r + h*lambda_1*[r]^a + h^2*lambda_2*[r]^(2a-1) = b`` (strictly monotone,
    one root, found by :func:`implicit_root`); then
    ``x2 <- x2 + h*lambda_2*[r]^(2a-1)`` and ``x1 <- y - r``. When |r| is
    below the normal doubles (alpha close to 1/2), the x2 increment is taken
    from the equation, ``(b - r - h*lambda_1*[r]^a)/h``, since ``[r]^(2a-1)``
    cannot be computed from an underflowed r.
    """
    x1, x2 = s
    h = c[0]
    b = y - x1 - h * x2
    if b == 0.0:
        return y, x2
    sg = 1.0 if b > 0.0 else -1.0
    bb = abs(b)
    u = implicit_root(bb, c[5], c[7], c[8], c[9])
    if u >= TINY:
        nx2 = x2 + c[6] * sg * u ** c[9]
    else:
        # the root is below the normal doubles (alpha near 1/2 makes it as small
        # as 1e-600): u is 0 or has lost its digits, so u^(2a-1) is wrong, but the
        # equation itself gives the term: h^2*l2*mu^2*u^(2a-1) = bb - u - h*l1*mu*u^a
        t2 = bb - u - c[5] * u ** c[8]
        nx2 = x2 + sg * (t2 if t2 > 0.0 else 0.0) / h
    nx1 = y - sg * u
    return nx1, nx2


def _paper(name, step, prior):
    return register(Kernel(name=name, step=step, predict=paper_predict, consts=paper_consts, width=2, nout=2,
                           nconst=N_CONSTS, prior=prior, move=paper_move if prior else None))


#: the kernels of the paper's schemes (:func:`sihd.kernels.register`); the SIHD and explicit
#: schemes' state after a step predicts the next sample (prior), the implicit ones' does not
EXPLICIT = _paper("explicit", step_explicit, True)
SIHD1 = _paper("sihd1", step_sihd1, True)
SIHD2 = _paper("sihd2", step_sihd2, True)
IMPLICIT_LEVANT = _paper("implicit_levant", step_implicit_levant, False)
IMPLICIT_HOMOGENEOUS = _paper("implicit_homogeneous", step_implicit_homogeneous, False)
