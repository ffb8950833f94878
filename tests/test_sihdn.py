"""SIHD-n on its general n-state kernel: reductions, exact identities, design of its in-domain map."""

import math

import numpy as np
import pytest
from conftest import FULL
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

import sihd
from sihd.schemes import design

EPS = np.finfo(float).eps


# --------------------------------------------------------------- the design
def test_deadbeat_coefficients():
    assert design.deadbeat_coefficients(2).tolist() == [1.0, 1.0]
    np.testing.assert_allclose(design.deadbeat_coefficients(3), [1.0, 1.5, 1.0], rtol=1e-14)
    np.testing.assert_allclose(design.deadbeat_coefficients(4), [1.0, 11 / 6, 2.0, 1.0], rtol=1e-14)
    for n in range(2, 9):  # nilpotent: M^n = 0
        M = design.in_domain_map(design.deadbeat_coefficients(n))
        assert np.max(np.abs(np.linalg.matrix_power(M, n))) < 1e-9


@pytest.mark.parametrize("n", range(2, 9))
def test_coefficients_place_the_poles(n):
    rng = np.random.default_rng(n)
    pairs, real = design.pole_layout(n)
    poles = design.poles_from_layout(rng.uniform(0, 0.95, pairs), rng.uniform(0, np.pi, pairs),
                                     rng.uniform(-0.5, 0.95, real))
    c = design.coefficients_for_poles(poles)
    got = np.poly(design.in_domain_map(c))
    np.testing.assert_allclose(got, np.real(np.poly(poles)), atol=1e-9)
    assert design.spectral_radius(c) < 1.0


def test_the_map_does_not_depend_on_h():
    c = np.array([0.9, 0.7, 0.2])
    for h in (1e-4, 1.0, 30.0):
        D = np.diag([1.0, 1 / h, 1 / h**2])
        M_h = design.taylor_matrix(3, h) @ (np.eye(3) - D @ np.outer(c, [1.0, 0.0, 0.0]))
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(M_h)),
                                   np.sort_complex(np.linalg.eigvals(design.in_domain_map(c))), atol=1e-10)


def test_unstable_coefficients_and_bad_poles_are_refused():
    with pytest.raises(ValueError, match=r"spectral radius .* >= 1"):
        sihd.SIHDN(h=1e-3, n=3, coefficients=[3.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="open unit disc"):
        sihd.SIHDN(h=1e-3, n=3, poles=[0.5, 1.2, 0.1])
    with pytest.raises(ValueError, match="conjugate pairs"):
        sihd.SIHDN(h=1e-3, n=3, poles=[0.5j, 0.1, 0.2])
    with pytest.raises(TypeError, match="at most one of coefficients, poles and theta"):
        sihd.SIHDN(h=1e-3, n=3, poles=0.5, theta=0.1)
    with pytest.raises(ValueError, match=r"alpha=0.6 is out of range: alpha must be in \[0.666667, 1\)"):
        sihd.SIHDN(h=1e-3, n=3, alpha=0.6)
    with pytest.raises(ValueError, match="coefficients has 2 values"):
        sihd.SIHDN(h=1e-3, n=3, coefficients=[1.0, 1.0])
    d = sihd.SIHDN(h=1e-3, n=4, poles=0.5)
    np.testing.assert_allclose(d.coefficients, design.coefficients_for_poles([0.5] * 4))
    d = sihd.SIHDN(h=1e-3, n=3, theta=[0.1, 0.2, 0.3])
    np.testing.assert_allclose(d.coefficients, [0.9, 1.5 * 0.8, 0.7])


# --------------------------------------------------------------- n = 2 is SIHD-2
@st.composite
def sihd2_cases(draw):
    alpha = draw(st.floats(0.5, 0.99))
    mu = 10.0 ** draw(st.floats(-3, 3))
    l1 = 10.0 ** draw(st.floats(0, 7))
    l2 = 10.0 ** draw(st.floats(0, 7))
    th1 = draw(st.floats(0.0, 0.99))
    th2 = draw(st.floats(0.0, 0.99))
    h = 10.0 ** draw(st.floats(-4, -1))
    x1 = draw(st.floats(-10, 10))
    x2 = draw(st.floats(-100, 100))
    mag = draw(st.sampled_from([0.0] + [10.0**k for k in range(-10, 3)]))
    y = x1 + mag * draw(st.floats(-2, 2))
    return dict(alpha=alpha, mu=mu, lambda1=l1, lambda2=l2, theta1=th1, theta2=th2), h, x1, x2, y


@settings(max_examples=3000 if FULL else 300)
@given(case=sihd2_cases())
@example(case=(dict(alpha=0.5, mu=1.0, lambda1=1.0, lambda2=1.0, theta1=0.0, theta2=0.0), 1e-4, -4.0, 1.0, -4.0))
def test_order_two_with_the_e1_gate_is_sihd2_one_step_from_any_state(case):
    p, h, x1, x2, y = case
    s2 = sihd.SIHD2(h=h, **p)
    s2.reset(x1=x1, x2=x2)
    a = s2.process(np.array([y])).x[0]
    sn = sihd.SIHDN(h=h, n=2, gate="E1", theta=(p["theta1"], p["theta2"]), alpha=p["alpha"], mu=p["mu"],
                    lambdas=(p["lambda1"], p["lambda2"]))
    sn.reset(x1=x1, x2=x2)  # the state predicts (x1, x2) at the sample
    b = sn.process(np.array([y])).x[0]
    z1 = b[0] + h * b[1]  # SIHD-n's prediction of the next sample, SIHD-2's x1
    # The two compute the same map by other operations (SIHD-n: Taylor terms, a shared exp2/log2 chain for
    # the powers, thresholds from other logarithms), each within a few tens of ulps of the exact value
    # (sihd.kernels.power); 1e-12 relative to the largest term of the update (|x2|, the correction
    # |e|/h, the result) is that with a margin of about 100. Errors this close to a threshold may take
    # the other branch in one of the two (the thresholds themselves differ in their last bits): left out.
    for thr in (s2.consts["thr1"], s2.consts["thr2"]):
        assume(not (math.isfinite(thr) and abs(abs(y - x1) - thr) <= 1e-9 * thr))
    scale = abs(a[1]) + abs(x2) + abs(y - x1) / h
    # SIHD-n keeps the state at the previous sample (reset stores x1 - h*x2) and predicts x1 again by
    # x1 - h*x2 + h*x2: two roundings of |x1| + h|x2|, so its error e may differ from SIHD-2's by up to
    # eps (|x1| + h|x2|), which the linear correction divides by h (SIHD-2 gets e = 0 where SIHD-n gets
    # an ulp of x1). 8 eps of that, over h, is the prediction's share with a margin of 4.
    pred = 8 * EPS * (abs(x1) + abs(y) + h * abs(x2)) / h
    assert abs(b[1] - a[1]) <= 1e-12 * scale + pred + 1e-300
    assert abs(z1 - a[0]) <= 1e-12 * (abs(a[0]) + abs(y) + h * scale) + h * pred + 1e-300


def test_order_two_follows_sihd2_along_a_trajectory():
    h = 2e-4
    t = np.arange(5000) * h
    y = np.sin(2 * np.pi * 10.3 * t) * 5 + 0.001 * np.random.default_rng(0).standard_normal(t.size)
    p = dict(alpha=0.8, mu=2.0, theta1=0.6, theta2=0.5)
    a = sihd.SIHD2(h=h, **p).process(y)
    b = sihd.SIHDN(h=h, n=2, gate="E1", theta=(0.6, 0.5), alpha=0.8, mu=2.0).process(y)
    np.testing.assert_allclose(b.x2, a.x2, rtol=1e-9, atol=1e-9 * np.max(np.abs(a.x2)))
    np.testing.assert_allclose(b.x1[:-1] + h * b.x2[:-1], a.x1[:-1], rtol=1e-12, atol=1e-12)


# --------------------------------------------------------------- exact identities
def _deadbeat(n, h):
    return sihd.SIHDN(h=h, n=n, poles=0.0, lambdas=1e300, alpha=1.0 - 1.0 / (2 * n))


@pytest.mark.parametrize("h", [1e-3, 0.1])
def test_deadbeat_order_three_is_the_backward_difference_formulas(h):
    y = np.cumsum(np.random.default_rng(1).standard_normal(200))
    d = _deadbeat(3, h)
    assert all(math.isinf(v) for v in d.consts["thr"])
    est = d.process(y)
    k = np.arange(2, y.size)
    d1 = (3 * y[k] - 4 * y[k - 1] + y[k - 2]) / (2 * h)
    d2 = (y[k] - 2 * y[k - 1] + y[k - 2]) / h**2
    scale = np.max(np.abs(y))
    np.testing.assert_allclose(est.x2[2:], d1, rtol=0, atol=1e3 * EPS * scale / h)
    np.testing.assert_allclose(est.x3[2:], d2, rtol=0, atol=1e3 * EPS * scale / h**2)
    np.testing.assert_allclose(est.x1, y, rtol=0, atol=1e3 * EPS * scale)


def test_deadbeat_order_four_is_the_backward_difference_formula():
    h = 1e-2
    y = np.cumsum(np.random.default_rng(2).standard_normal(200))
    est = _deadbeat(4, h).process(y)
    k = np.arange(3, y.size)
    d1 = (11 * y[k] - 18 * y[k - 1] + 9 * y[k - 2] - 2 * y[k - 3]) / (6 * h)
    np.testing.assert_allclose(est.x2[3:], d1, rtol=0, atol=1e3 * EPS * np.max(np.abs(y)) / h)


@pytest.mark.parametrize("n", range(2, 9))
def test_polynomials_of_degree_below_n_are_tracked_exactly(n):
    h = 0.05
    rng = np.random.default_rng(n)
    coef = rng.standard_normal(n)
    t = np.arange(4 * n) * h
    y = np.polynomial.polynomial.polyval(t, coef)
    est = _deadbeat(n, h).process(y)
    scale = np.max(np.abs(y))
    for q in range(n):  # the q-th derivative of the polynomial
        dq = np.polynomial.polynomial.polyval(t, np.polynomial.polynomial.polyder(coef, q)) if q else y
        err = np.max(np.abs(est.x[n:, q] - dq[n:]))
        assert err <= 1e3 * EPS * scale / h**q, (q, err)


@pytest.mark.parametrize("n,a", [(3, 8.0), (4, 1e-3), (5, 250.0)])
def test_scale_equivariance(n, a):
    h = 1e-3
    t = np.arange(3000) * h
    y = np.sin(7 * t) + 0.01 * np.random.default_rng(n).standard_normal(t.size)
    alpha, mu = 1.0 - 1.0 / (2 * n), 3.0
    base = sihd.SIHDN(h=h, n=n, alpha=alpha, mu=mu, lambdas=50.0, poles=0.4).process(y)
    scaled = sihd.SIHDN(h=h, n=n, alpha=alpha, mu=mu * a ** (1 - alpha), lambdas=50.0, poles=0.4).process(a * y)
    tol = 1e-9 * a * np.max(np.abs(base.x), axis=0)
    assert np.all(np.abs(scaled.x - a * base.x) <= tol)


def test_every_derivative_out_and_irregular_steps():
    h = 1e-2
    t = np.cumsum(np.full(500, h) * (1 + 0.2 * np.random.default_rng(0).uniform(-1, 1, 500)))
    y = t**2
    d = sihd.SIHDN(h=h, n=3, poles=0.0, lambdas=1e300)
    est = d.process(y, t)
    # a quadratic in t is tracked exactly whatever the periods (each prediction uses its own); with
    # varying periods the in-domain map changes from step to step, so the start takes more than n steps
    np.testing.assert_allclose(est.x2[30:], 2 * t[30:], rtol=1e-9)
    np.testing.assert_allclose(est.x3[30:], 2.0, rtol=1e-7)
    x1, x2, x3 = est
    assert x3 is not None and len(est) == 3
    assert d.step(float(t[-1] ** 2 + 1.0), t=float(t[-1] + h)) is not None
