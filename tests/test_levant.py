"""Levant's arbitrary-order differentiator and its filtering version: gains, reductions, accuracy slopes."""

import math

import numpy as np
import pytest

import sihd
from sihd.offline import at_samples
from sihd.schemes import design

EPS = float(np.finfo(np.float64).eps)

TABLE = {  # lambda_0 .. lambda_nd (Levant, Livne 2014), lambda_0 = 1.1 first
    1: (1.1, 1.5), 2: (1.1, 2.12, 2.0), 3: (1.1, 3.06, 4.16, 3.0), 4: (1.1, 4.57, 9.30, 10.03, 5.0),
    5: (1.1, 6.75, 20.26, 32.24, 23.72, 7.0),
}


@pytest.mark.parametrize("nd", sorted(TABLE))
def test_gains_follow_the_recursive_sequence_and_the_table(nd):
    lam = np.array(design.levant_gains(nd))
    table = np.array(TABLE[nd])
    # the table prints two decimals: half a unit of the last one (0.005), and a few ulps of the
    # values for the binary forms of the decimal literals and the subtraction
    assert np.all(np.abs(lam - table) <= 0.005 + 4 * EPS * np.abs(table)), lam - table
    r = design.LEVANT_SEQUENCE
    assert lam[nd] == r[nd]
    for j in range(nd, 0, -1):
        assert lam[j - 1] == r[j - 1] * lam[j] ** ((j - 1) / j)  # the recursion, as the module forms it
    assert design.LEVANT_SEQUENCE == (1.1, 1.5, 2.0, 3.0, 5.0, 7.0, 10.0, 12.0)


def test_two_states_is_the_explicit_super_twisting_differentiator():
    h, L = 1e-3, 4.0
    t = np.arange(5000) * h
    y = np.sin(3 * t) + 0.001 * np.random.default_rng(0).standard_normal(t.size)
    a = sihd.Levant(h=h, n=2, L=L).process(y)
    e = sihd.ExplicitLevant(h=h, mu=1.0, lambda1=1.5 * np.sqrt(L), lambda2=1.1 * L)
    b = e.process(y)
    # ExplicitLevant's x1 predicts t_(k+1); Levant's estimates are at t_k: the same recursion with
    # the prediction taken back one period, x1 - h*x2 (sihd.offline.at_samples)
    bt = at_samples(e, b.x)
    # x2 takes the same sign corrections (bit for bit here, 4 ulps asserted); x1 differs by the
    # roundings of the prediction x1 + h*x2 and of the take-back, and a rounding of x1 decays only
    # over the ~20 steps of its correction (2 sqrt|sigma| / (h lambda1 sqrt(L)) with |sigma| of
    # the noise, 1e-3): 7.5 to 13.4 ulps of max|x1| measured over eight noise seeds, 40 asserted
    # (two roundings per step over those 20 steps)
    scale = np.max(np.abs(bt[:, 0]))
    assert np.max(np.abs(a.x1 - bt[:, 0])) <= 40 * EPS * scale
    assert np.max(np.abs(a.x2 - bt[:, 1])) <= 4 * EPS * np.max(np.abs(bt[:, 1]))


def _poly(n, T, h, top):
    """Samples of t in [0, T) at period h and the derivatives 0..n-1 of a polynomial of degree n - 1
    centred in the record, its (n-1)-th derivative ``top``: a list of n arrays."""
    t = np.arange(int(round(T / h))) * h
    a = [0.5, -1.0, 0.75, -0.5, 0.25, -0.125, 0.0625][: n - 1] + [top]
    s = t - T / 2
    return [sum(a[j] * s ** (j - q) / math.factorial(j - q) for j in range(q, n)) for q in range(n)]


@pytest.mark.parametrize("nf", [0, 1, 2])
@pytest.mark.parametrize("n", [2, 3])
def test_a_polynomial_of_degree_below_n_is_a_fixed_point_with_its_derivatives_at_the_samples(n, nf):
    """Started on a polynomial of degree n - 1, the estimates after sample k are its value and
    derivatives at t_k exactly, bit for bit: sigma = 0, so no correction, and the prediction
    Phi(h) is exact for such a polynomial. Dyadic period and coefficients, and n <= 3 (the Taylor
    terms h, h^2/2), so that every value of the recursion is a double without rounding."""
    h = 2.0**-8
    ders = _poly(n, 8.0, h, top=0.75)  # values up to 4**2, on the grid 2**-16: exact doubles
    d = sihd.Levant(h=h, n=n, L=3.0) if nf == 0 else sihd.LevantFiltering(h=h, n=n, nf=nf, L=3.0)
    d.reset(**{f"x{q + 1}": float(v[0]) for q, v in enumerate(ders)})
    x = d.process(ders[0]).x
    assert x.shape == (ders[0].size, n)
    for q in range(n):
        np.testing.assert_array_equal(x[:, q], ders[q])
    # and one period late is not the same: the polynomial moves (the estimates do not predict t_(k+1))
    assert np.all(x[:-1, n - 2] != ders[n - 2][1:])


@pytest.mark.parametrize(("n", "nf"), [(2, 0), (3, 0), (4, 0), (2, 1), (3, 1), (4, 1), (2, 2), (3, 2)])
def test_a_polynomial_of_degree_below_n_gives_its_derivatives_at_the_samples_after_convergence(n, nf):
    """Noise-free, from an error of 1 in the top derivative: after convergence every estimate after
    sample k is the polynomial's derivative at t_k, within the discrete differentiator's accuracy
    ``K L h^(n-q)`` for derivative q (Levant: a constant K of the order and the gains)."""
    h, L, T = 1e-2, 1.0, 40.0
    ders = _poly(n, T, h, top=1.0)
    d = sihd.Levant(h=h, n=n, L=L) if nf == 0 else sihd.LevantFiltering(h=h, n=n, nf=nf, L=L)
    d.reset(**{f"x{q + 1}": float(v[0]) + (1.0 if q == n - 1 else 0.0) for q, v in enumerate(ders)})
    x = d.process(ders[0]).x
    i0 = x.shape[0] // 2  # converged within 1.7 s (measured for these orders), the second half checked
    tol = 20.0 * L * h ** (n - np.arange(n))
    # K measured over five polynomials per order: at most 2.1 (n = 2, 3), 5 (n = 4) without filter
    # states and 9.7 with them; 20 asserted. The one-period misalignment of derivative n - 2,
    # h |y^(n-1)| = 100 L h^2, is 5 times this tolerance: estimates of t_(k+1) would fail.
    err = np.abs(x[i0:] - np.stack(ders, axis=1)[i0:])
    assert np.all(err.max(axis=0) <= tol), err.max(axis=0) / (L * h ** (n - np.arange(n)))
    late = np.abs(x[i0:-1, n - 2] - ders[n - 2][i0 + 1:])
    assert late.max() > tol[n - 2]


def _errors(h, eps=0.0, T=20.0, cls=sihd.Levant, **kw):
    """Steady-state max errors of y' and y'' on sin t (L = 1), started on the true state."""
    t = np.arange(int(round(T / h))) * h
    y = np.sin(t)
    if eps:
        y = y + eps * np.random.default_rng(1).uniform(-1.0, 1.0, t.size)
    d = cls(h=h, n=3, L=1.0, **kw)
    d.reset(x1=0.0, x2=1.0, x3=0.0)
    e = d.process(y)
    i0 = t.size // 2
    tt = t[i0:]  # the estimates after sample k are those of t_k
    return np.max(np.abs(e.x2[i0:] - np.cos(tt))), np.max(np.abs(e.x3[i0:] + np.sin(tt)))


def test_noise_free_accuracy_is_h_squared_and_h():
    hs = np.array([1e-2, 3e-3, 1e-3])
    E = np.array([_errors(h) for h in hs])
    s1 = np.polyfit(np.log(hs), np.log(E[:, 0]), 1)[0]
    s2 = np.polyfit(np.log(hs), np.log(E[:, 1]), 1)[0]
    # fitted orders, not roundings: the theory's h**2 and h are asymptotic, the fit over three
    # periods measures 1.96 and 1.00; 0.2 still tells each order from the next integer one
    assert abs(s1 - 2.0) <= 0.2 and abs(s2 - 1.0) <= 0.2, (s1, s2)


def test_noisy_accuracy_is_eps_to_two_thirds_and_one_third():
    eps = np.array([1e-6, 1e-5, 1e-4, 1e-3, 1e-2])
    E = np.array([_errors(1e-4, e, T=10.0) for e in eps])
    s1 = np.polyfit(np.log(eps), np.log(E[:, 0]), 1)[0]
    s2 = np.polyfit(np.log(eps), np.log(E[:, 1]), 1)[0]
    # fitted orders, not roundings: the theory's eps**(2/3) and eps**(1/3) are bounds' orders,
    # the fit over five noise levels measures 0.655 and 0.324; 0.1, under a third of the gap
    # between 1/3 and 2/3, tells the two orders apart and from 0 and 1
    assert abs(s1 - 2 / 3) <= 0.1 and abs(s2 - 1 / 3) <= 0.1, (s1, s2)


@pytest.mark.parametrize("nf", [1, 2])
def test_filtering_does_better_on_large_high_frequency_noise(nf):
    plain = _errors(1e-4, 1e-2, T=10.0)
    filt = _errors(1e-4, 1e-2, T=10.0, cls=sihd.LevantFiltering, nf=nf)
    # measured ratios to the plain differentiator: 0.27 and 0.54 (nf = 1), 0.26 and 0.52 (nf = 2)
    assert filt[0] < 0.5 * plain[0] and filt[1] < plain[1], (plain, filt)


def test_orders_and_irregular_periods():
    with pytest.raises(ValueError, match=r"n - 1 \+ nf must be at most 7"):
        sihd.LevantFiltering(h=1e-3, n=6, nf=3)
    d = sihd.LevantFiltering(h=1e-3, n=4, nf=2)
    assert d.gains == design.levant_gains(5) and d.process(np.zeros(10)).x.shape == (10, 4)
    # equal periods given as timestamps: the same bits as without them
    h = 2.0**-10
    t = np.arange(3000) * h
    y = np.sin(5 * t)
    np.testing.assert_array_equal(sihd.Levant(h=h, L=200.0).process(y, t).x, sihd.Levant(h=h, L=200.0).process(y).x)
    # jittered periods: each prediction uses the period that elapsed, the derivative still follows
    tj = np.cumsum(h * (1 + 0.3 * np.random.default_rng(0).uniform(-1, 1, 3000)))
    e = sihd.Levant(h=h, L=200.0).process(np.sin(5 * tj), tj)
    # an accuracy figure: the worst error is 7.8e-4 (measured) on a derivative of amplitude 5;
    # the bound is 0.1% of that amplitude
    assert np.max(np.abs(e.x2[1500:] - 5 * np.cos(5 * tj[1500:]))) < 0.005


def test_the_tuner_searches_the_order_and_the_nth_root_of_L():
    from sihd.tuning import get_space

    for cls in (sihd.Levant, sihd.LevantFiltering):
        spaces = [get_space(cls.method, h=h) for h in (1e-6, 1e-2, 1.0)]
        for sp in spaces:
            assert sp.names == ("n", "L_root")
            n, r = sp.params
            assert n.integer and n.natural_bounds == (2.0, 5.0) and r.log
        # L_root is a rate: its bounds in units of 1/h are the same at every period (rounding of the
        # scaling by 1/h only), so the search in samples does not depend on h, whatever the order
        per_sample = np.array([[sp.params[1].lo * h, sp.params[1].hi * h] for sp, h in zip(spaces, (1e-6, 1e-2, 1.0))])
        np.testing.assert_allclose(per_sample, np.broadcast_to(per_sample[-1], per_sample.shape), rtol=4 * EPS, atol=0)
        assert cls.from_search({"n": 4, "L_root": 3.0}) == {"n": 4, "L": 81.0}
        assert cls.from_search({"n": 2, "L_root": 3.0, "L": 5.0}) == {"n": 2, "L": 5.0}  # a fixed L is kept
        # with L held fixed its root is not searched: the order alone is, and a tuning keeps that L
        assert get_space(cls.method, fixed={"L": 5.0}, h=1e-3).names == ("n",)
        assert spaces[0].middle()["n"] == 3  # the middle of the search is the default order


@pytest.mark.parametrize("method", ["levant", "levant_filtering"])
def test_the_tuned_order_and_L_score_at_least_as_well_as_a_fine_grid(method):
    """On a noisy two-tone record the tuner's (n, L) is at least as good as the best point of a grid
    of 20 values of L_root per decade at every searched order (measured 3.4 % and 2.2 % better)."""
    from sihd import metrics

    h = 1e-3
    t = np.arange(3000) * h
    y = np.sin(7 * t) + 0.3 * np.sin(23 * t) + 0.01 * np.random.default_rng(3).standard_normal(t.size)
    ref = 7 * np.cos(7 * t) + 6.9 * np.cos(23 * t)
    r = sihd.tune(method, y, h, reference=ref, start=t.size // 2)
    extra = {"nf": 1} if method == "levant_filtering" else {}
    scores = []
    for n in (2, 3, 4, 5):
        for root in np.logspace(-1, 5, 121):
            try:
                x2 = sihd.make(method, h, n=n, L=float(root) ** n, **extra).process(y).x2
            except OverflowError:
                continue
            scores.append(metrics.sse(x2, ref, t.size // 2))
    assert len(scores) > 300
    assert r.params["n"] in (2, 3, 4, 5) and r.score <= min(scores), (r.params, r.score, min(scores))


def test_tuning_with_L_fixed_searches_the_order_alone():
    h = 1e-3
    t = np.arange(1000) * h
    y = np.sin(7 * t) + 0.01 * np.random.default_rng(4).standard_normal(t.size)
    r = sihd.tune("levant", y, h, reference=7 * np.cos(7 * t), fixed={"L": 400.0},
                  options={"maxiter": 5, "popsize": 5})
    assert r.space.names == ("n",) and r.params["L"] == 400.0 and 2 <= r.params["n"] <= 5
