"""The differentiators of the paper against exact oracles, independent
transcriptions of their equations, and the theorems' bounds by simulation."""

import json
import math

import numpy as np
import pytest

import sihd
from sihd import SIHD1, SIHD2, ExplicitHomogeneous, ImplicitHomogeneous, ImplicitLevant

#: the double's epsilon (2**-52): the tolerances below are multiples of it and of the compared scale
EPS = float(np.finfo(np.float64).eps)

# ---------------------------------------------------------------- oracles


def spow(e, a):
    return math.copysign(abs(e) ** a, e) if e != 0 else 0.0


def sat(u):
    return max(-1.0, min(1.0, u))


def ref_sihd(x1, x2, y, h, alpha, mu, lambda1, lambda2, theta1=0.0, theta2=None):
    """Literal transcription of (17)-(18) (theta2 None) or (35)-(37), with the
    Section V projectors read as in docs/core.md."""
    a = alpha
    e = y - x1
    u1 = (1 - theta1) * spow(e, 1 - a) / (lambda1 * mu * h)
    N1 = sat(u1)
    E = 1.0 if abs(u1) < 1 else 0.0
    if theta2 is None:
        N = N1
    else:
        N = sat((1 - theta2) * spow(e, 2 - 2 * a) / (lambda2 * mu**2 * h**2))
    x2n = x2 + E * h * (lambda2 * mu**2 * abs(e) ** (2 * a - 1) * N)
    x1n = x1 + h * (x2n + lambda1 * mu * abs(e) ** a * N1)
    return x1n, x2n


def ref_explicit(x1, x2, y, h, alpha, mu, lambda1, lambda2):
    """Literal transcription of (14) with e1 the current error (docs/core.md)."""
    e = y - x1
    return x1 + h * (x2 + lambda1 * mu * spow(e, alpha)), x2 + h * lambda2 * mu**2 * spow(e, 2 * alpha - 1)


def random_states(rng, n, scale_lo=-8, scale_hi=3):
    """States (x1, x2) and samples y with |y - x1| log-uniform over many decades."""
    e = np.exp(rng.uniform(scale_lo * math.log(10), scale_hi * math.log(10), n)) * rng.choice([-1, 1], n)
    # x1 of the size of e, so that y - x1 recovers e without cancellation
    x1 = rng.normal(size=n) * np.abs(e) * 3
    x2 = rng.normal(size=n) * 10
    return x1, x2, x1 + e


def one_step(d, x1, x2, y):
    d.reset(x1=x1, x2=x2)
    return d.step(float(y))


def step_tolerances(x1, x2, y, ref):
    """Bounds of |kernel - transcription| for one step from (x1, x2) with sample y, ``ref`` the
    transcription's (x1+, x2+).

    The two sum the same terms grouped otherwise (the kernel's constants fold products, its
    unsaturated branches simplify the projector exactly), each rounding an ulp of the terms
    it sums: x1's terms are x1, y, e, h x2+ and the correction ref - x1 - h x2+; x2's are x2 and
    its correction. The kernel's signed power has a relative error that grows with
    |log2|e|| (sihd.kernels.power: 4 ulps while |a log2|e|| < 4, 19 over |e| in [1e-6, 1e3]),
    so the multiple is 4 + |log2|e|| ulps (the worst measured over these draws is an eighth of
    it). Returns ``(tol1, tol2)``.
    """
    e = y - x1
    k = 4.0 + (abs(math.log2(abs(e))) if e != 0.0 else 0.0)
    s1 = abs(x1) + abs(y) + abs(e) + abs(ref[0] - x1 - SAT_PARAMS["h"] * ref[1]) \
        + SAT_PARAMS["h"] * abs(ref[1])
    s2 = abs(x2) + abs(ref[1] - x2)
    return k * EPS * s1, k * EPS * s2


def assert_step_close(got, ref, x1, x2, y):
    tol1, tol2 = step_tolerances(x1, x2, y, ref)
    assert abs(got[0] - ref[0]) <= tol1 and abs(got[1] - ref[1]) <= tol2, (got, ref, tol1, tol2)


def test_backward_difference_oracle():
    """SIHD-2, theta = 0, lambda = 1e6: x2 is the backward difference (y[k] - y[k-1])/h (docs/core.md)."""
    rng = np.random.default_rng(0)
    h = 1e-3
    y = np.cumsum(rng.normal(size=20000)) * 1e-2  # every |e1| < 1 = thr2: linear regime
    d = SIHD2(h=h, alpha=0.75, mu=1.0)
    assert abs(d.consts["thr2"] - 1.0) <= 4 * EPS  # exp of a log of exact inputs: a few ulps of 1
    est = d.process(y)
    bd = np.diff(y) / h
    assert est.x2[0] == 0.0 and est.x1[0] == y[0]
    # x2[k] = x2[k-1] + (y[k] - x1[k-1])/h with x1[k-1] = y[k-1] + h*x2[k-1]: x2[k-1] (and its
    # error) cancels, so nothing accumulates; each step rounds x1[k-1] (an ulp of |y[k-1]|, then
    # divided by h), the innovation, the sum, and the oracle its difference and quotient:
    # about an ulp of each of these magnitudes (0.84 ulp of their sum measured); 4 ulps
    scale = np.abs(y[:-1]) / h + np.abs(est.x2[:-1]) + np.abs(est.x2[1:]) + np.abs(bd)
    assert np.all(np.abs(est.x2[1:] - bd) <= 4 * EPS * scale)
    # most samples are far better than that bound: the median error is 9 ulps of |bd| (measured;
    # |y|/|y[k] - y[k-1]| is about 10 on this walk); 45 ulps
    assert np.median(np.abs(est.x2[1:] - bd) / np.abs(bd)) < 45 * EPS
    # x1 after sample k is the one-step-ahead prediction y[k] + h*x2[k]: x2's bound times h, and
    # the roundings of the two sums (an ulp of |y[k]| each; 0.89 of the total measured)
    assert np.all(np.abs(est.x1[1:] - (y[1:] + h * bd)) <= 4 * EPS * (np.abs(y[1:]) + h * scale))


def test_backward_difference_exact_on_dyadic_samples():
    """Encoder-like samples (multiples of 2^-12) at h = 2^-10: every operation
    is exact in binary floating point, so the oracle holds bit for bit."""
    rng = np.random.default_rng(10)
    h = 2.0**-10
    y = np.cumsum(rng.integers(-40, 41, size=50000)) * 2.0**-12
    est = SIHD2(h=h, alpha=0.6, mu=3.0).process(y)
    np.testing.assert_array_equal(est.x2[1:], np.diff(y) / h)
    np.testing.assert_array_equal(est.x1[1:], y[1:] + np.diff(y))


def test_unsaturated_sihd2_is_the_linear_observer():
    rng = np.random.default_rng(1)
    h, th1, th2 = 1e-3, 0.7, 0.4
    y = np.cumsum(rng.normal(size=5000)) * 1e-2
    d = SIHD2(h=h, alpha=0.8, mu=2.0, theta1=th1, theta2=th2)
    assert d.consts["thr2"] > 1.0  # every |e| below stays in the linear regime
    est = d.process(y)
    x1, x2 = y[0], 0.0
    lin1, lin2 = [], []
    for v in y:
        e = v - x1
        x2 = x2 + (1 - th2) * e / h
        x1 = x1 + h * x2 + (1 - th1) * e
        lin1.append(x1)
        lin2.append(x2)
    # the same recursion with the kernel's folded constants: each step rounds about an ulp of x1
    # (and, through the innovation divided by h, an ulp of x1/h in x2); the observer's error
    # dynamics are stable (theta1, theta2 < 1) and carry them on as a bounded sum: 2.0 and 1.5
    # ulps measured; 16 ulps of max|x1| (over h for x2)
    s1 = np.max(np.abs(lin1))
    assert np.max(np.abs(est.x1 - np.array(lin1))) <= 16 * EPS * s1
    assert np.max(np.abs(est.x2 - np.array(lin2))) <= 16 * EPS * s1 / h


SAT_PARAMS = dict(h=1e-2, mu=0.7, lambda1=3.0, lambda2=5.0)


@pytest.mark.parametrize("alpha", [0.5, 0.62, 0.75, 0.93])
@pytest.mark.parametrize("theta", [(0.0, 0.0), (0.3, 0.8), (0.95, 0.1)])
def test_sihd_steps_equal_transcription(alpha, theta):
    """One step at a time from random states, both projectors in both regimes."""
    rng = np.random.default_rng(2)
    x1s, x2s, ys = random_states(rng, 600, -30, 3)
    d2 = SIHD2(alpha=alpha, theta1=theta[0], theta2=theta[1], **SAT_PARAMS)
    d1 = SIHD1(alpha=alpha, theta1=theta[0], **SAT_PARAMS)
    regimes = set()
    for x1, x2, y in zip(x1s, x2s, ys):
        e = abs(y - x1)
        regimes.add((e < d2.consts["thr1"], e < d2.consts["thr2"]))
        r2 = ref_sihd(x1, x2, y, alpha=alpha, theta1=theta[0], theta2=theta[1], **SAT_PARAMS)
        assert_step_close(one_step(d2, x1, x2, y), r2, x1, x2, y)
        r1 = ref_sihd(x1, x2, y, alpha=alpha, theta1=theta[0], **SAT_PARAMS)
        assert_step_close(one_step(d1, x1, x2, y), r1, x1, x2, y)
    possible = {(True, True), (False, False)}
    if d2.consts["thr2"] < d2.consts["thr1"]:
        possible.add((True, False))  # N1 unsaturated with N2 saturated
    assert possible <= regimes


@pytest.mark.parametrize("alpha", [0.5, 0.7, 1.0])
def test_explicit_steps_equal_transcription(alpha):
    rng = np.random.default_rng(3)
    d = ExplicitHomogeneous(alpha=alpha, **SAT_PARAMS)
    for x1, x2, y in zip(*random_states(rng, 300)):
        assert_step_close(one_step(d, x1, x2, y), ref_explicit(x1, x2, y, alpha=alpha, **SAT_PARAMS), x1, x2, y)


def test_named_explicit_variants():
    rng = np.random.default_rng(4)
    y = np.cumsum(rng.normal(size=300))
    p = dict(h=1e-2, mu=0.5, lambda1=2.0, lambda2=3.0)
    np.testing.assert_array_equal(
        sihd.ExplicitLevant(**p).process(y).x2, ExplicitHomogeneous(alpha=0.5, **p).process(y).x2
    )
    np.testing.assert_array_equal(sihd.HighGain(**p).process(y).x2, ExplicitHomogeneous(alpha=1.0, **p).process(y).x2)


@pytest.mark.parametrize("cls,alpha", [(ImplicitLevant, 0.5), (ImplicitHomogeneous, 0.6), (ImplicitHomogeneous, 0.85)])
def test_implicit_steps_solve_the_implicit_equations(cls, alpha):
    """The new state satisfies (15) exactly (to rounding), sign set-valued at r = 0."""
    rng = np.random.default_rng(5)
    h, mu, l1, l2 = 1e-2, 0.7, 3.0, 5.0
    kw = dict(h=h, mu=mu, lambda1=l1, lambda2=l2)
    if cls is ImplicitHomogeneous:
        kw["alpha"] = alpha
    d = cls(**kw)
    L1, L2 = l1 * mu, l2 * mu**2
    dead = 0
    x1s, x2s, _ = random_states(rng, 400, -6, 3)
    # b = y - x1 - h*x2 log-uniform over decades around the dead zone h^2*L2
    b = np.exp(rng.uniform(-14, 7, 400)) * rng.choice([-1, 1], 400)
    for x1, x2, y in zip(x1s, x2s, x1s + h * x2s + b):
        x1n, x2n = one_step(d, x1, x2, y)
        r = y - x1n
        scale = abs(y) + abs(x1) + h * abs(x2) + 1e-300
        if alpha == 0.5 and x1n == y:
            dead += 1
            s = (x2n - x2) / (h * L2)  # the selection of the set-valued sign
            # within [-1, 1] up to the rounding of x2n - x2 (an ulp of each, over h*L2) and of the
            # quotient; 4 ulps (exactly in [-1, 1] in every draw here)
            assert abs(s) <= 1 + 4 * EPS * ((abs(x2n) + abs(x2)) / (h * L2) + 1)
            # x2n = x2 + (y - x1 - h*x2)/h: an ulp of each operand of b (over h) and of the sum; 4 ulps
            assert abs(x2n - (y - x1) / h) <= 4 * EPS * ((abs(y) + abs(x1)) / h + abs(x2) + abs(x2n))
            continue
        # the r implied by the x2 update equals y - x1_new up to the rounding of that difference
        dx2 = (x2n - x2) / (h * L2)
        r2 = math.copysign(abs(dx2) ** (1 / (2 * alpha - 1)), dx2) if alpha > 0.5 else None
        if r2 is not None:
            # 2.3e-16: the double's epsilon (2.22e-16) rounded up; the bounds propagate it
            a2 = 2 * alpha - 1
            err_dx2 = 2.3e-16 * (abs(x2n) + abs(x2)) / (h * L2) + 2.3e-16 * abs(dx2)
            err_r2 = err_dx2 / a2 * abs(dx2) ** (1 / a2 - 1)
            assert abs(r2 - r) <= 4 * (err_r2 + 2.3e-16 * (abs(y) + abs(x1n))) + 1e-300
        else:
            # the sign, up to the rounding of x2n - x2 over h*L2 (as the selection above)
            assert abs(abs(dx2) - 1.0) <= 4 * EPS * ((abs(x2n) + abs(x2)) / (h * L2) + 1)
            assert math.copysign(1.0, dx2) == math.copysign(1.0, r)
        # the x1 equation of (15) evaluated here: a measured figure, not a derived one (the root is
        # solved to a few ulps of b, and x1n = y - r then rounds at the operands' scale): the worst
        # residual over these draws is 141 ulps of |y| + |x1| + h|x2|; 450 ulps (1e-13 of it)
        resid = x1n - (x1 + h * (x2n + L1 * spow(r, alpha)))
        assert abs(resid) <= 450 * EPS * scale
    if alpha == 0.5:
        assert 0 < dead < 400


def test_implicit_levant_dead_zone_and_ramp():
    h, v = 1e-3, 3.0
    d = ImplicitLevant(h=h, mu=1.0, lambda1=30.0, lambda2=400.0)
    # dead zone: |y - x1 - h x2| <= h^2 lambda2 mu^2 gives x1_new == y exactly
    for b in (0.0, 1e-7, -3.9e-4, 4e-4, -4e-4):
        d.reset(x1=1.25, x2=-2.0)
        y = 1.25 - 2.0 * h + b
        x1n, _ = d.step(y)
        assert x1n == y
    d.reset(x1=1.25, x2=-2.0)
    x1n, _ = d.step(1.25 - 2.0 * h + 4.01e-4)
    assert x1n != 1.25 - 2.0 * h + 4.01e-4
    # ramp: exact in finite time
    d = ImplicitLevant(h=h, mu=1.0, lambda1=30.0, lambda2=400.0)
    t = np.arange(4000) * h
    y = 0.3 + v * t
    est = d.process(y)
    # x2 = v up to the rounding of b/h (an ulp of |y| over h; 0.69 of it measured once exact): 8 ulps
    exact = (est.x1 == y) & (np.abs(est.x2 - v) <= 8 * EPS * np.abs(y) / h)
    first = int(np.argmax(exact))
    assert exact[first:].all() and 0 < first < 3000


@pytest.mark.parametrize("h,alpha,tiny", [(1e-2, 0.505, True), (1e-3, 0.505, True), (1e-2, 0.5 + 1e-9, True),
                                          (2e-4, 0.52, False)])
def test_implicit_homogeneous_near_one_half_tracks_like_levant(h, alpha, tiny):
    """alpha -> 1/2: the root of (15) underflows, yet x2 still gets its correction.

    Below the normal doubles u^(2a-1) cannot be computed from u, so the kernel
    takes h^2 l2 mu^2 u^(2a-1) from the equation itself; the scheme then tends
    to the implicit Levant scheme (its alpha = 1/2 limit) instead of freezing x2.
    """
    from sihd.kernels.paper import TINY as _TINY, implicit_root

    t = np.arange(3000) * h
    y = np.sin(t)
    d = ImplicitHomogeneous(h=h, alpha=alpha)
    est = d.process(y)
    lev = ImplicitLevant(h=h).process(y)
    tail = slice(2000, None)
    # an accuracy figure: the worst error on this unit-amplitude derivative is 0.005 at h = 1e-2
    # (measured); 0.1 says it tracks
    assert np.max(np.abs(est.x2[tail] - np.cos(t[tail]))) < 0.1
    # and as implicit Levant does, to rounding: the tails differ by 1 ulp of max|x2| at most (measured)
    assert np.max(np.abs(est.x2[tail] - lev.x2[tail])) <= 8 * EPS * np.max(np.abs(lev.x2[tail]))
    # which branch the steps take: some root below the normal range, or none
    c = d.consts
    b = np.abs(y[1:] - est.x1[:-1] - h * est.x2[:-1])
    roots = [implicit_root(v, c["hg1"], c["h2g2"], c["alpha"], c["alpha2m1"]) for v in b[:200]]
    assert (min(roots) < _TINY) == tiny
    # every step satisfies (15): b = r + h*L1*[r]^a + h*(x2_new - x2_old), r = y - x1_new
    r = y[1:] - est.x1[1:]
    resid = (y[1:] - est.x1[:-1] - h * est.x2[:-1]) - r - c["hg1"] * np.sign(r) * np.abs(r) ** alpha \
        - h * np.diff(est.x2)
    # five terms, each an ulp of the signal's scale (b, r, the power's term) or of h*x2, summed by
    # numpy: 11 ulps measured at most; 64 ulps
    assert np.max(np.abs(resid)) <= 64 * EPS * (np.max(np.abs(y)) + h * np.max(np.abs(est.x2)))


def test_implicit_homogeneous_root_precision():
    from sihd.kernels.paper import implicit_root

    rng = np.random.default_rng(6)
    for _ in range(2000):
        a = rng.uniform(0.5001, 0.9999)
        hl1, h2l2 = 10 ** rng.uniform(-8, 4, 2)
        bb = 10 ** rng.uniform(-12, 6)
        u = implicit_root(bb, hl1, h2l2, a, 2 * a - 1)
        assert 0 <= u <= bb
        f = lambda x: x + hl1 * x**a + h2l2 * x ** (2 * a - 1) - bb  # noqa: E731
        # u is the root to machine precision: within a few ulp of u, f changes sign
        # or is zero to within its own evaluation error (a few ulp of bb, the
        # largest term of the sum)
        lo, hi = u * (1 - 8e-16), u * (1 + 8e-16) + 1e-300
        assert f(lo) <= 8 * 2.3e-16 * bb and f(hi) >= -8 * 2.3e-16 * bb


# ---------------------------------------------------------- theorems


def double_integrator(h, n, p_M, v0=2.0, seed=0):
    """(13): x2+ = x2 + h p+, x1+ = x1 + h x2+, with |p| <= p_M slowly varying."""
    rng = np.random.default_rng(seed)
    f = rng.uniform(0.2, 0.5)
    k = np.arange(n)
    p = p_M * np.sin(2 * np.pi * f * k * h + rng.uniform(0, 6.28))
    x2 = v0 + h * np.cumsum(p)
    x1 = 1.0 + h * np.cumsum(x2)
    return x1, x2, p


GRID = [(h, a, mu) for h in (1e-3, 1e-2) for a in (0.6, 0.75, 0.9) for mu in (0.5, 1.0, 10.0)]


@pytest.mark.parametrize("h,alpha,mu", GRID)
def test_theorem2_sihd2_steady_state(h, alpha, mu):
    """Theorem 2: |e2| <= h p_M, |e1| <= h^2 p_M, the estimate after y(k)
    being the paper's x^+ (an estimate of the state at k+1)."""
    p_M = 1.0
    n = int(round(20 / h))
    x1, x2, _ = double_integrator(h, n + 1, p_M)
    est = SIHD2(h=h, alpha=alpha, mu=mu).process(x1[:n])
    ss = slice(n // 2, n)
    e1 = x1[1:][ss] - est.x1[ss]
    e2 = x2[1:][ss] - est.x2[ss]
    # the bound is attained, so rounding counts: the simulated plant rounds x1 at each step
    # (half an ulp of max|x1|) and the scheme rounds its x1 alike, and x2 through its innovation
    # over h; as a disturbance these enter e1's bound as ulps of max|x1| and e2's as ulps of
    # max|x1|/h (e1 is over h**2 p_M by 0.51 ulp of max|x1| at h = 1e-3, measured); 8 ulps
    tol = 8 * EPS * np.abs(x1).max()
    assert np.abs(e2).max() <= h * p_M + tol / h
    assert np.abs(e1).max() <= h**2 * p_M + tol
    # the bound is attained up to the variation of p: it is not vacuous
    assert np.abs(e2).max() >= 0.5 * h * p_M


@pytest.mark.parametrize("h,alpha,mu", GRID)
def test_theorem1_sihd1_steady_state(h, alpha, mu):
    """Theorem 1: e2 in SD2 = {|e2| <= max(e_2O1, e_2O2)}, e1 in SD1 = h*SD2 (22)-(23)."""
    p_M, l1, l2 = 1.0, 1e6, 1e6
    n = int(round(40 / h))
    x1, x2, _ = double_integrator(h, n + 1, p_M)
    est = SIHD1(h=h, alpha=alpha, mu=mu).process(x1[:n])
    e2o1 = abs(p_M * l1 / (l2 * mu * h ** (alpha - 1)) - l2 * mu * h**alpha / l1)
    e2o2 = p_M * l1 / (l2 * mu * h ** (alpha - 1)) + l2 * mu * h**alpha / (2 * l1)
    bound = max(e2o1, e2o2)
    ss = slice(n // 2, n)
    e2 = x2[1:][ss] - est.x2[ss]
    e1 = x1[1:][ss] - est.x1[ss]
    # the roundings as in Theorem 2's test (8 ulps of max|x1|, over h for e2); the errors measured
    # are 0.6 of the bound at most
    tol = 8 * EPS * np.abs(x1).max()
    assert np.abs(e2).max() <= bound + tol / h
    assert np.abs(e1).max() <= h * bound + tol


def test_explicit_chatters_within_bound_10():
    """(14) on a ramp: e1 = y(k) - x1 oscillates with |z| < (h*lambda1*mu)^(1/(1-alpha))."""
    h, alpha, mu, l1, l2 = 1e-2, 0.75, 1.0, 8.0, 6.0
    n = 40000
    y = 0.5 + 1.5 * np.arange(n) * h
    est = ExplicitHomogeneous(h=h, alpha=alpha, mu=mu, lambda1=l1, lambda2=l2).process(y)
    e1 = y[1:] - est.x1[:-1]
    z = e1[n // 2 :]
    bound10 = (h * l1 * mu) ** (1 / (1 - alpha))
    amp = 0.5 * (z.max() - z.min())
    assert amp < bound10
    assert amp > 1e-3 * bound10  # it does chatter: the explicit scheme never settles
    assert np.mean(np.sign(np.diff(z[:2000])) != 0) > 0.5


# ------------------------------------------------ streaming and batch

ALL = [
    (SIHD2, dict(h=2e-4, alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)),
    (SIHD2, dict(h=1e-2, alpha=0.6, mu=0.8, lambda1=30.0, lambda2=50.0, theta1=0.2, theta2=0.5)),
    (SIHD1, dict(h=2e-4, alpha=0.64, mu=400.0, theta1=0.95)),
    (ExplicitHomogeneous, dict(h=1e-3, alpha=0.8, mu=1.0, lambda1=30.0, lambda2=200.0)),
    (sihd.ExplicitLevant, dict(h=1e-3, mu=1.0, lambda1=30.0, lambda2=200.0)),
    (sihd.HighGain, dict(h=1e-3, mu=1.0, lambda1=30.0, lambda2=200.0)),
    (ImplicitLevant, dict(h=1e-3, mu=1.0, lambda1=30.0, lambda2=200.0)),
    (ImplicitHomogeneous, dict(h=1e-3, alpha=0.7, mu=1.0, lambda1=30.0, lambda2=200.0)),
]
IDS = [f"{c.__name__}-{i}" for i, (c, _) in enumerate(ALL)]


def noisy(n, m=None, seed=7, h=1e-3):
    rng = np.random.default_rng(seed)
    shape = (n,) if m is None else (n, m)
    t = np.arange(n) * h
    base = np.sin(2 * np.pi * 3 * t)
    if m is not None:
        base = base[:, None]
    return base + 0.05 * rng.standard_normal(shape)


@pytest.mark.parametrize("cls,params", ALL, ids=IDS)
def test_stream_equals_batch_equals_blocks(cls, params):
    y = noisy(3000)
    whole = cls(**params).process(y)
    d = cls(**params)
    steps = np.array([d.step(float(v)) for v in y])
    np.testing.assert_array_equal(steps[:, 0], whole.x1)
    np.testing.assert_array_equal(steps[:, 1], whole.x2)
    d = cls(**params)
    parts = [d.process(y[a:b]) for a, b in ((0, 1), (1, 700), (700, 701), (701, 3000))]
    np.testing.assert_array_equal(np.concatenate([p.x1 for p in parts]), whole.x1)
    np.testing.assert_array_equal(np.concatenate([p.x2 for p in parts]), whole.x2)
    assert whole.x1.dtype == np.float64 and whole.x1.shape == y.shape


@pytest.mark.parametrize("cls,params", ALL, ids=IDS)
@pytest.mark.parametrize("m", [3, 9])
def test_channels_equal_single_runs(cls, params, m):
    y = noisy(40000 if m == 9 else 2000, m)  # 9 x 40000 takes the threaded path
    est = cls(**params).process(y)
    assert est.x2.shape == y.shape
    for j in range(m):
        single = cls(**params).process(y[:, j].copy())
        np.testing.assert_array_equal(est.x1[:, j], single.x1)
        np.testing.assert_array_equal(est.x2[:, j], single.x2)
    # multi-channel step() returns arrays, same values
    d = cls(**params)
    d.process(y[:10])
    x1, x2 = d.step(y[10])
    np.testing.assert_array_equal(x2, est.x2[10])


@pytest.mark.parametrize("cls,params", ALL, ids=IDS)
def test_irregular_sampling(cls, params):
    h = params["h"]
    y = noisy(1500, h=h)
    regular = cls(**params).process(y)
    t = 5.0 + np.arange(1500) * h
    t_const = cls(**params).process(y, t=t)
    # the differences of these timestamps are h up to the rounding of t (about 1e-12 relative): the
    # constants of each step are those of a period off by dh, and the estimates move by the
    # scheme's sensitivity to the period times dh; a measured figure: at most 17 dh max|x2| (the
    # SIHD-2 of h = 2e-4), the others below 0.4 dh max|x2|; 100 dh max|x2|
    dh = np.max(np.abs(np.diff(t) - h)) / h
    assert 0.0 < dh < 1e-11
    assert np.max(np.abs(t_const.x2 - regular.x2)) <= 100 * dh * np.abs(regular.x2).max()
    # bit-for-bit when the steps are exactly h
    t_exact = np.arange(1500) * 2.0**-10  # differences exactly h
    p = dict(params, h=2.0**-10)
    np.testing.assert_array_equal(cls(**p).process(y, t=t_exact).x2, cls(**p).process(y).x2)
    # jittered timestamps: each step uses its own period, blocks = whole
    rng = np.random.default_rng(8)
    tj = np.cumsum(h * rng.uniform(0.5, 1.5, 1500))
    whole = cls(**params).process(y, t=tj)
    d = cls(**params)
    a = d.process(y[:600], t=tj[:600])
    b = d.process(y[600:], t=tj[600:])
    np.testing.assert_array_equal(np.concatenate([a.x2, b.x2]), whole.x2)
    d = cls(**params)
    st = [d.step(float(v), t=float(tt)) for v, tt in zip(y, tj)]
    np.testing.assert_array_equal(np.array(st)[:, 1], whole.x2)
    assert not np.array_equal(whole.x2, regular.x2)


def test_irregular_step_uses_its_own_period():
    """SIHD-2 oracle with timestamps: x2 = (y[k] - y[k-1]) / (t[k] - t[k-1])."""
    rng = np.random.default_rng(9)
    t = np.cumsum(rng.uniform(0.5e-3, 2e-3, 3000))
    y = np.cumsum(rng.normal(size=3000)) * 1e-3
    est = SIHD2(h=1e-3).process(y, t=t)
    # the backward difference's bound (test_backward_difference_oracle) with each step's own period
    dt = np.diff(t)
    bd = np.diff(y) / dt
    scale = np.abs(y[:-1]) / dt + np.abs(est.x2[:-1]) + np.abs(est.x2[1:]) + np.abs(bd)
    assert np.all(np.abs(est.x2[1:] - bd) <= 4 * EPS * scale)


def _jittered_ramp(h, n, jitter, seed, v=3.0):
    rng = np.random.default_rng(seed)
    hs = np.concatenate([[h], h * rng.uniform(1 - jitter, 1 + jitter, n - 1)])  # hs[k]: period of step k
    t = np.cumsum(hs) - h
    return t, v * t, hs


@pytest.mark.parametrize("theta", [(0.5, 0.5), (0.98, 0.37), (0.2, 0.9)])
def test_irregular_linear_regime_error_recursion(theta):
    """SIHD-2's linear regime under jitter follows its exact error recursion.

    On a ramp of slope v, with w = v - x2 and e(k) the innovation of step k
    (period h_k): e(k+1) = theta1*e(k) + h_{k+1}*w(k), w(k+1) = w(k) -
    (1-theta2)*e(k+1)/h_{k+1} (docs/core.md, irregular sampling). The
    recursion is computed here independently and compared, step by step, with
    the scheme started off the ramp.
    """
    th1, th2 = theta
    h, v, n = 1e-3, 3.0, 80
    t, y, hs = _jittered_ramp(h, n, 0.5, seed=1, v=v)
    d = SIHD2(h=h, theta1=th1, theta2=th2)
    d.reset(x1=0.0, x2=v + 0.5)
    est = d.process(y, t=t)
    w_obs = v - est.x2
    # step 0: x1 = y(0), so e(0) = 0 and x2 is unchanged (w(0) = -0.5); then the recursion
    e, w = 0.0, -0.5
    e_model, w_model = [e], [w]
    for k in range(1, n):
        e = th1 * e + hs[k] * w
        w = w - (1 - th2) * e / hs[k]
        e_model.append(e)
        w_model.append(w)
    # the whole run stays in the linear regime: |e| below N2's threshold at the shortest period
    thr2 = (1e6 * hs.min() ** 2 / (1 - th2)) ** (1 / (2 - 2 * 0.75))
    assert np.max(np.abs(e_model)) < 0.1 * thr2
    # the scheme forms e as y - x1 (an ulp of |y|) and adds it over h_k to x2: ulps of
    # max|y|/min(h_k) per step, carried by the stable recursion (2.6 of them measured, theta =
    # (0.98, 0.37)); 16 ulps
    assert np.max(np.abs(w_obs - np.array(w_model))) <= 16 * EPS * np.max(np.abs(y)) / hs.min()


def test_irregular_ramp_jitter_stability():
    """A ramp is a fixed point under any jitter; whether it is a stable one depends on theta.

    theta = 0: x2 is the backward difference over the elapsed interval, exact
    on a ramp. Moderate theta stays at rounding level under +-50 % jitter; the
    paper's h1 projectors (theta1 = 0.98, theta2 = 0.37) do too under +-10 %,
    but not under +-50 %, where the time-varying error recursion above grows
    (the limitation docs/core.md states; benchmarks/studies/bench_jitter_ramp.py).
    """
    def worst(theta, jitter, n=20000, h=2e-4):
        t, y, _ = _jittered_ramp(h, n, jitter, seed=0)
        d = SIHD2(h=h, theta1=theta[0], theta2=theta[1])
        d.reset(x1=0.0, x2=3.0)
        # in ulps of max|y|/h, the rounding of the innovation over the period
        return np.max(np.abs(d.process(y, t=t).x2[n // 2:] - 3.0)) / (EPS * np.max(np.abs(y)) / h)

    # measured: 1.9, 1.6 and 15.9 ulps (the h1 projectors' recursion carries the roundings further)
    assert worst((0.0, 0.0), 0.5) < 16
    assert worst((0.5, 0.5), 0.5) < 16
    assert worst((0.98, 0.37), 0.1) < 64
    # grown far beyond rounding: 3.6e12 ulps (an error of 47 on a slope of 3) measured
    assert worst((0.98, 0.37), 0.5) > 1e9


@pytest.mark.parametrize("cls,params", ALL, ids=IDS)
def test_state_resumes_exactly(cls, params):
    y = noisy(2000)
    whole = cls(**params).process(y)
    d = cls(**params)
    d.process(y[:1234])
    saved = json.loads(json.dumps(d.state))
    resumed = sihd.from_state(saved)
    assert type(resumed) is cls and resumed.params == d.params
    rest = resumed.process(y[1234:])
    np.testing.assert_array_equal(rest.x2, whole.x2[1234:])
    np.testing.assert_array_equal(rest.x1, whole.x1[1234:])
    fresh = cls.from_state(cls(**params).state)
    np.testing.assert_array_equal(fresh.process(y).x2, whole.x2)


def test_reset_and_initial_state():
    d = SIHD2(h=1e-3, alpha=0.7, mu=2.0, theta1=0.5, theta2=0.5)
    y = noisy(100)
    first = d.process(y)
    assert first.x1[0] == y[0] and first.x2[0] == 0.0
    d.reset()
    np.testing.assert_array_equal(d.process(y).x2, first.x2)
    d.reset(x1=0.0, x2=5.0)
    other = d.process(y)
    assert other.x2[0] != 0.0
    d.reset(x1=[0.0, 1.0])
    est = d.process(np.ones((5, 2)))
    assert est.x1.shape == (5, 2)
    with pytest.raises(ValueError, match="x1"):
        d.reset(x1=[0.0, 1.0, 2.0])
        d.process(np.ones((5, 2)))


def test_float32_and_int_inputs_match_float64():
    y = noisy(500)
    p = ALL[0][1]
    y32 = y.astype(np.float32)
    np.testing.assert_array_equal(SIHD2(**p).process(y32).x2, SIHD2(**p).process(y32.astype(np.float64)).x2)
    yi = np.arange(100) ** 2
    np.testing.assert_array_equal(SIHD2(h=1.0).process(yi).x2, SIHD2(h=1.0).process(yi.astype(float)).x2)


def test_differentiate_and_methods():
    assert {"sihd1", "sihd2", "explicit_homogeneous", "implicit_levant", "implicit_homogeneous"} <= set(sihd.METHODS)
    y = noisy(400)
    p = ALL[0][1]
    np.testing.assert_array_equal(sihd.differentiate(y, method="sihd2", **p), SIHD2(**p).process(y).x2)
    with pytest.raises(ValueError, match="method='nope' is unknown"):
        sihd.differentiate(y, h=1e-3, method="nope")


# ------------------------------------------------------------- bad input


def test_nan_policy():
    y = noisy(50)
    y[20] = np.nan
    p = ALL[0][1]
    with pytest.raises(ValueError, match=r"y\[20\]=nan is NaN; pass nan_policy='predict'"):
        SIHD2(**p).process(y)
    d = SIHD2(nan_policy="predict", **p)
    est = d.process(y)
    h = p["h"]
    assert est.x2[20] == est.x2[19]
    assert est.x1[20] == est.x1[19] + h * est.x2[19]
    assert np.all(np.isfinite(est.x2))
    ref = SIHD2(**p)
    ref.process(y[:20])
    ref.reset(x1=est.x1[20], x2=est.x2[20])
    np.testing.assert_array_equal(ref.process(y[21:]).x2, est.x2[21:])
    # step() follows the same policy
    d = SIHD2(nan_policy="predict", **p)
    vals = [d.step(float(v)) for v in y]
    np.testing.assert_array_equal(np.array(vals)[:, 1], est.x2)
    with pytest.raises(ValueError, match="is NaN"):
        d2 = SIHD2(**p)
        d2.step(1.0)
        d2.step(float("nan"))
    with pytest.raises(ValueError, match="first sample"):
        SIHD2(**p).process(np.array([np.nan, 1.0]))
    # predict: a leading NaN has no estimate, and the stream starts at the first sample
    late = SIHD2(nan_policy="predict", **p).process(np.array([np.nan, 1.0, 1.5]))
    assert np.isnan(late.x[0]).all()
    np.testing.assert_array_equal(late.x[1:], SIHD2(nan_policy="predict", **p).process(np.array([1.0, 1.5])).x)
    d3 = SIHD2(nan_policy="predict", **p)
    assert all(math.isnan(v) for v in d3.step(float("nan")))
    assert d3.step(1.0) == SIHD2(nan_policy="predict", **p).step(1.0)


def test_errors_leave_the_state_untouched():
    p = ALL[0][1]
    y = noisy(100)
    d = SIHD2(**p)
    d.process(y[:50])
    before = d.state
    bad = y[50:].copy()
    bad[30] = np.inf
    with pytest.raises(ValueError, match=r"y\[30\]=inf is infinite"):
        d.process(bad)
    assert d.state == before
    with pytest.raises(ValueError, match="infinite"):
        SIHD2(nan_policy="predict", **p).process(bad)


def test_overflow_is_reported():
    d = ExplicitHomogeneous(h=1.0, alpha=1.0, mu=1.0, lambda1=1e6, lambda2=1e6)
    with pytest.raises(OverflowError, match="unstable"):
        d.process(np.sin(np.arange(1000.0)))


@pytest.mark.parametrize(
    "y,exc,msg",
    [
        (np.zeros((3, 2, 2)), ValueError, r"shape \(n,\) or \(n, m\)"),
        (np.zeros(0), ValueError, "empty"),
        (np.zeros((4, 0)), ValueError, "empty"),
        (np.array(["a", "b"]), TypeError, "real numbers"),
        (np.array([True, False]), TypeError, "real numbers"),
        ("abc", TypeError, "array of real numbers"),
        (np.array([1 + 2j]), TypeError, "real numbers"),
    ],
)
def test_bad_shapes_and_types(y, exc, msg):
    with pytest.raises(exc, match=msg):
        SIHD2(h=1e-3).process(y)


def test_bad_timestamps():
    d = SIHD2(h=1e-3)
    with pytest.raises(ValueError, match=r"strictly increasing: t\[2\]=1.0 <= t\[1\]=2.0"):
        d.process(np.zeros(3), t=[0.0, 2.0, 1.0])
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        d.process(np.zeros(3), t=[0.0, 1.0])
    with pytest.raises(ValueError, match="not finite"):
        d.process(np.zeros(3), t=[0.0, np.nan, 1.0])
    d.process(np.zeros(3), t=[0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="after the last timestamp"):
        d.process(np.zeros(2), t=[2.0, 3.0])


@pytest.mark.parametrize(
    "cls,kw,msg",
    [
        (SIHD2, dict(h=0.0), r"h=0.0 is out of range: h must be in \(0, inf\)"),
        (SIHD2, dict(h=math.inf), "h=inf is out of range"),
        (SIHD2, dict(h=-1e-3), "h=-0.001"),
        (SIHD2, dict(h=1e-3, theta1=1.0), r"theta1=1.0 is out of range: theta1 must be in \[0, 1\)"),
        (SIHD2, dict(h=1e-3, theta2=-0.1), r"theta2=-0.1 is out of range: theta2 must be in \[0, 1\)"),
        (SIHD2, dict(h=1e-3, alpha=1.0), r"alpha=1.0 is out of range: alpha must be in \[0.5, 1\)"),
        (SIHD1, dict(h=1e-3, alpha=0.4), r"alpha must be in \[0.5, 1\)"),
        (ExplicitHomogeneous, dict(h=1e-3, alpha=1.1), r"alpha must be in \[0.5, 1\]"),
        (ImplicitHomogeneous, dict(h=1e-3, alpha=0.5), r"alpha must be in \(0.5, 1\)"),
        (SIHD2, dict(h=1e-3, mu=0.0), r"mu=0.0 is out of range: mu must be in \(0, inf\)"),
        (SIHD2, dict(h=1e-3, lambda1=-1.0), "lambda1=-1.0"),
        (SIHD2, dict(h=1e-3, lambda2=math.nan), "lambda2=nan"),
    ],
)
def test_parameter_validation(cls, kw, msg):
    with pytest.raises(ValueError, match=msg):
        cls(**kw)


def test_parameter_types_and_names():
    with pytest.raises(TypeError, match="unknown parameter"):
        SIHD2(h=1e-3, theta3=0.1)
    with pytest.raises(TypeError, match="unknown parameter"):
        SIHD1(h=1e-3, theta2=0.1)
    with pytest.raises(TypeError, match="alpha must be a real number"):
        SIHD2(h=1e-3, alpha="0.7")
    with pytest.raises(TypeError, match="mu must be a real number"):
        SIHD2(h=1e-3, mu=True)
    with pytest.raises(ValueError, match="nan_policy='zero'"):
        SIHD2(h=1e-3, nan_policy="zero")
    with pytest.raises(ValueError, match="y has 3 channel.s. but this stream has 2"):
        d = SIHD2(h=1e-3)
        d.process(np.zeros((3, 2)))
        d.process(np.zeros((3, 3)))


@pytest.mark.parametrize("cls,params", ALL[:3] + ALL[6:7], ids=IDS[:3] + IDS[6:7])
def test_step_between_timestamped_blocks_advances_time(cls, params):
    """A regular step() inside a timestamped stream counts one nominal period."""
    h = 2.0**-10
    params = dict(params, h=h)
    rng = np.random.default_rng(11)
    # dyadic times, so that t[k] - t[k-1] == h holds exactly from sample 20 on
    t = np.cumsum(rng.integers(2, 7, 40) * 2.0**-12)
    t[20:] = t[19] + h * np.arange(1, 21)
    y = np.sin(t * 30.0)
    whole = cls(**params).process(y, t=t)
    d = cls(**params)
    d.process(y[:20], t=t[:20])
    x1, x2 = d.step(float(y[20]))
    rest = d.process(y[21:], t=t[21:])
    assert x2 == whole.x2[20]
    np.testing.assert_array_equal(rest.x2, whole.x2[21:])


@pytest.mark.parametrize("theta1,theta2", [(0.0, 0.0), (0.9, 0.4), (0.98, 0.37)])
def test_linear_observer_is_sihd2_inside_its_domain(theta1, theta2):
    """With thresholds beyond any error (alpha < 1, gains 1e300) SIHD-2 never leaves SD:
    it is then the linear observer, bit for bit, and at theta = 0 the backward difference."""
    h = 1e-3
    y = np.cumsum(np.random.default_rng(3).standard_normal(3000)) * 1e-3
    lin = sihd.LinearObserver(h=h, theta1=theta1, theta2=theta2).process(y)
    s2 = sihd.SIHD2(h=h, alpha=0.99, lambda1=1e300, lambda2=1e300, theta1=theta1, theta2=theta2)
    assert s2.consts["thr1"] == np.inf and s2.consts["thr2"] == np.inf
    full = s2.process(y)
    np.testing.assert_array_equal(lin.x, full.x)
    if theta1 == theta2 == 0.0:
        # the backward difference's bound (test_backward_difference_oracle)
        bd = np.diff(y) / h
        scale = np.abs(y[:-1]) / h + np.abs(lin.x2[:-1]) + np.abs(lin.x2[1:]) + np.abs(bd)
        assert np.all(np.abs(lin.x2[1:] - bd) <= 4 * EPS * scale)
