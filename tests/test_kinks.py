"""find_kinks / slope_jump: kinks of the square-wave RC circuit found, none on smooth signals."""

import numpy as np
import pytest

from sihd.signals import testsignals as ts
from sihd.tuning.kinks import KINK_SETTINGS, find_kinks, slope_jump
from sihd.tuning.objectives import edge_samples


def _match(marks, edges):
    """(largest distance of an edge to its nearest mark, marks farther than 1 sample from every edge)."""
    marks = np.flatnonzero(marks)
    if edges.size == 0:
        return 0, marks.size
    worst = max(int(np.min(np.abs(marks - e))) for e in edges) if marks.size else np.inf
    false = sum(int(np.min(np.abs(edges - k)) > 1) for k in marks)
    return worst, false


# ------------------------------------------------------------------ exact oracles
@pytest.mark.parametrize("degree", [1, 2])
@pytest.mark.parametrize("L", [4, 8, 16])
def test_slope_jump_is_the_slope_change_of_a_piecewise_line(degree, L):
    t = np.arange(80.0)
    k0, D = 37, 0.75
    y = 2.0 + 0.3 * t + D * np.maximum(t - (k0 - 1), 0.0)  # slope 0.3 before sample k0 - 1, 1.05 after
    J = slope_jump(y, L, degree)
    # the hinge at sample k0 - 1 is between k0 - 1 and k0 for the fits that do not contain it on both sides
    assert J[k0] == pytest.approx(D, rel=1e-9)
    far = np.r_[L: k0 - L, k0 + L + 1: 80 - L + 1]  # both fits on one straight piece
    assert far.size > 10
    np.testing.assert_allclose(J[far], 0.0, atol=1e-10)
    assert np.all(J[:L] == 0.0) and np.all(J[80 - L + 1:] == 0.0)


def test_slope_jump_is_zero_on_a_parabola_for_degree_two():
    t = np.arange(60.0)
    J = slope_jump(1.0 - 0.2 * t + 0.01 * t ** 2, 6, 2)
    assert np.max(np.abs(J)) < 1e-11


def test_find_kinks_of_an_absolute_value():
    t = np.arange(40.0)
    m = find_kinks(np.abs(t - 19.5))
    assert m.shape == (40,) and m.dtype == bool
    assert np.flatnonzero(m).tolist() == [20]


def test_noiseless_piecewise_linear_columns():
    t = np.arange(200.0)
    a = np.abs(t - 49.5)  # kink between 49 and 50
    b = np.minimum(t, 120.0)  # kink between 120 and 121
    m = find_kinks(np.column_stack([a, b, 0.5 * t]))
    assert m.shape == (200, 3)
    assert np.flatnonzero(m[:, 0]).tolist() == [50]
    assert np.flatnonzero(m[:, 1]).tolist() == [121]
    assert not m[:, 2].any()  # a straight line: J is rounding error only


# ------------------------------------------------------------------ the RC circuit's edges
@pytest.mark.parametrize("h, duration, n_edges", [(2e-3, 4.0, 79), (0.01 / 48, 0.5, 9)])
def test_every_edge_of_the_rc_square_wave_is_found(h, duration, n_edges):
    # tau/h = 5 (the switch half-way between samples) and 48 (a slope change of 0.21 V per sample)
    sigs = [ts.rc_square(h, duration=duration, noise_std=0.05, seed=s) for s in range(5)]
    marks = find_kinks(np.column_stack([s.y for s in sigs]))  # one record per column
    compared = 0
    for j, s in enumerate(sigs):
        edges = edge_samples(s.reference)[0]
        assert edges.size == n_edges
        worst, false = _match(marks[:, j], edges)
        assert worst <= 1 and false == 0
        assert marks[:, j].sum() == n_edges  # one kink, one mark
        np.testing.assert_array_equal(find_kinks(s.y), marks[:, j])  # a column alone: the same marks
        compared += edges.size
    assert compared == 5 * n_edges


# ------------------------------------------------------------------ smooth signals: no kink
def _smooth_signals():
    out = []
    for h in (2e-4, 2e-3):
        for s in (0.005, 0.02, 0.05, 0.1, 0.2):
            out.append((f"rc_sine h={h} noise={s}", ts.rc_sine(h, noise_std=s, seed=1).y))
    for h in (1e-3, 1e-4):
        out.append((f"chirp h={h}", ts.chirp(h, seed=0).y))
        out.append((f"double_integrator h={h}", ts.double_integrator(h, seed=0).y))  # x' continuous
    rng = np.random.default_rng(3)
    out.append(("white noise", rng.standard_normal(20000)))
    t = np.arange(0.0, 4.0, 1e-3)
    out.append(("2 Hz sine", np.sin(2 * np.pi * 2.0 * t) + 0.01 * rng.standard_normal(t.size)))
    out.append(("2 Hz sine, noiseless", np.sin(2 * np.pi * 2.0 * t)))
    return out


def test_no_kink_on_smooth_signals():
    sigs = _smooth_signals()
    for name, y in sigs:
        assert not find_kinks(y).any(), name
    assert len(sigs) == 17


SMOOTH_PROBLEMS = [("sine", s) for s in (0.01, 0.1, 0.5)] + [("pop_dyn", s) for s in (0.01, 0.1, 0.5)] + [
    ("pi_cruise_control", s) for s in (0.01, 0.1, 0.5)] + [("linear_autonomous", 0.01), ("linear_autonomous", 0.5),
                                                           ("lorenz_x", 0.1), ("lorenz_x", 0.5)]


def _problem(problem, sigma, seed):
    pytest.importorskip("pynumdiff")
    from sihd.experiments.suite import peers
    return peers.simulate(problem, 0.01, sigma, seed)


@pytest.mark.parametrize("problem, sigma", SMOOTH_PROBLEMS)
def test_no_kink_on_pynumdiff_smooth_problems(problem, sigma):
    n = 0
    for seed in range(3):
        x, _xt, _dx = _problem(problem, sigma, seed)
        assert not find_kinks(x).any()
        n += x.size
    assert n == 1200


@pytest.mark.xfail(strict=True, reason="the fastest turns (the slope reverses within a few samples), with the noise "
                                       "small against them, look like kinks")
@pytest.mark.parametrize("problem, sigma", [("linear_autonomous", 0.1), ("lorenz_x", 0.01)])
def test_strongly_curved_pynumdiff_problems_at_low_noise(problem, sigma):
    x, _xt, _dx = _problem(problem, sigma, 0)
    assert not find_kinks(x).any()


def test_triangle_corners():
    # a triangle wave has true kinks, its corners (sign changes of the exact derivative)
    x, xt, dx = _problem("triangle", 0.01, 0)
    corners = np.flatnonzero(np.diff(np.sign(dx)) != 0) + 1
    assert corners.size == 5
    for y in (xt, x):  # noiseless and sigma = 0.01: every corner, within 1 sample, nothing else
        worst, false = _match(find_kinks(y), corners)
        assert worst <= 1 and false == 0
        assert find_kinks(y).sum() == corners.size
    # with noise 0.1 some corners are missed, none invented
    x, _xt, _dx = _problem("triangle", 0.1, 0)
    m = find_kinks(x)
    assert 0 < m.sum() < corners.size and _match(m, corners)[1] == 0


# ------------------------------------------------------------------ input
def test_short_records_have_no_kink():
    shortest = 2 * min(L for _d, L in KINK_SETTINGS)
    for n in (1, 2, shortest - 1):
        m = find_kinks(np.abs(np.arange(n) - n / 2))
        assert m.shape == (n,) and not m.any()


def test_bad_input():
    with pytest.raises(ValueError, match=r"y\[3, 0\]=nan is not finite"):
        find_kinks(np.r_[np.zeros(3), np.nan, np.zeros(10)])
    with pytest.raises(ValueError, match="threshold"):
        find_kinks(np.zeros(20), threshold=0.0)
    with pytest.raises(ValueError, match="degree"):
        slope_jump(np.zeros(20), 4, 3)
    with pytest.raises(ValueError, match="L must be"):
        slope_jump(np.zeros(20), 1, 1)
    with pytest.raises(ValueError, match="shape"):
        find_kinks(np.zeros((3, 3, 3)))


def test_an_offset_and_a_constant_record():
    """The marks do not depend on a constant added to the signal (up to 1e9 times its swing), and a constant
    record has none, without a division by its zero spread."""
    t = np.arange(600.0)
    y = np.abs((t % 120.0) - 59.5) + 1e-3 * np.random.default_rng(2).standard_normal(t.size)
    base = np.flatnonzero(find_kinks(y))
    assert base.size == 9
    for offset in (1e3, 1e7, 1e9):
        np.testing.assert_array_equal(np.flatnonzero(find_kinks(y + offset)), base)
    with np.errstate(all="raise"):
        assert not find_kinks(np.zeros(100)).any() and not find_kinks(np.full((50, 2), 3.0)).any()
