"""Levant's arbitrary-order differentiator and its filtering version: gains, reductions, accuracy slopes."""

import numpy as np
import pytest

import sihd
from sihd.schemes import design

TABLE = {  # lambda_0 .. lambda_nd (Levant, Livne 2014), lambda_0 = 1.1 first
    1: (1.1, 1.5), 2: (1.1, 2.12, 2.0), 3: (1.1, 3.06, 4.16, 3.0), 4: (1.1, 4.57, 9.30, 10.03, 5.0),
    5: (1.1, 6.75, 20.26, 32.24, 23.72, 7.0),
}


@pytest.mark.parametrize("nd", sorted(TABLE))
def test_gains_follow_the_recursive_sequence_and_the_table(nd):
    lam = design.levant_gains(nd)
    np.testing.assert_allclose(lam, TABLE[nd], atol=0.006)
    r = design.LEVANT_SEQUENCE
    assert lam[nd] == r[nd]
    for j in range(nd, 0, -1):
        assert lam[j - 1] == pytest.approx(r[j - 1] * lam[j] ** ((j - 1) / j), rel=1e-15)
    assert design.LEVANT_SEQUENCE == (1.1, 1.5, 2.0, 3.0, 5.0, 7.0, 10.0, 12.0)


def test_two_states_is_the_explicit_super_twisting_differentiator():
    h, L = 1e-3, 4.0
    t = np.arange(5000) * h
    y = np.sin(3 * t) + 0.001 * np.random.default_rng(0).standard_normal(t.size)
    a = sihd.Levant(h=h, n=2, L=L).process(y)
    b = sihd.ExplicitLevant(h=h, mu=1.0, lambda1=1.5 * np.sqrt(L), lambda2=1.1 * L).process(y)
    np.testing.assert_allclose(a.x, b.x, rtol=1e-9, atol=1e-9)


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
    tt = t[i0:] + h  # the estimates after sample k predict t_(k+1)
    return np.max(np.abs(e.x2[i0:] - np.cos(tt))), np.max(np.abs(e.x3[i0:] + np.sin(tt)))


def test_noise_free_accuracy_is_h_squared_and_h():
    hs = np.array([1e-2, 3e-3, 1e-3])
    E = np.array([_errors(h) for h in hs])
    s1 = np.polyfit(np.log(hs), np.log(E[:, 0]), 1)[0]
    s2 = np.polyfit(np.log(hs), np.log(E[:, 1]), 1)[0]
    assert abs(s1 - 2.0) <= 0.2 and abs(s2 - 1.0) <= 0.2, (s1, s2)


def test_noisy_accuracy_is_eps_to_two_thirds_and_one_third():
    eps = np.array([1e-6, 1e-5, 1e-4, 1e-3, 1e-2])
    E = np.array([_errors(1e-4, e, T=10.0) for e in eps])
    s1 = np.polyfit(np.log(eps), np.log(E[:, 0]), 1)[0]
    s2 = np.polyfit(np.log(eps), np.log(E[:, 1]), 1)[0]
    assert abs(s1 - 2 / 3) <= 0.1 and abs(s2 - 1 / 3) <= 0.1, (s1, s2)


@pytest.mark.parametrize("nf", [1, 2])
def test_filtering_does_better_on_large_high_frequency_noise(nf):
    plain = _errors(1e-4, 1e-2, T=10.0)
    filt = _errors(1e-4, 1e-2, T=10.0, cls=sihd.LevantFiltering, nf=nf)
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
    assert np.max(np.abs(e.x2[1500:] - 5 * np.cos(5 * tj[1500:]))) < 0.05
