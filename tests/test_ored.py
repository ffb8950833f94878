"""The optimal robust exact differentiator: its equations, its exactness and its worst-case bound.

The bound is checked on the authors' own example (f = sin t, L = 1, h = 0.01,
noise amplitude 0.08, 20 s), under uniform noise, under the alternating +-N
sequence (the worst square wave of benchmarks/studies/ored_bound.py, about
0.74 of the bound) and under a noise arc that makes the samples before a
time where f'' = -L fit a parabola of curvature +L, which drives the error to
0.97 of the bound at the sample it aims at.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sihd
from sihd.baselines import OptimalRobustExact
from sihd.baselines.design import ORED_MEMORY_MAX, ored_error_bound, ored_memory

H = 0.01
T = np.arange(2001) * H  # the authors' example: 0 to 20 s
L, N = 1.0, 0.08


def oracle(y, h, L, N, gamma):
    """The differentiator from its equations, one sample at a time in plain Python floats."""
    kbar = math.ceil(math.sqrt(2 * N / L) / h + 1)
    x2 = 0.0
    out = []
    for k, mk in enumerate(y):
        if k == 0:
            out.append(x2)
            continue
        lmax = min(k, kbar)
        worst = 0.0
        for ell in range(2, lmax + 1):
            for i in range(1, ell):
                q = y[k - i] - mk + (mk - y[k - ell]) * (i / ell)
                worst = max(worst, abs(q) - 0.5 * L * h * h * (i * (ell - i)))
        w = 1
        if worst > 0:
            w = min(lmax, max(math.ceil(2 * math.sqrt(0.5 * worst / L) / h), 1))
        d = (mk - y[k - w]) / (w * h)
        x2 = d if abs(d - x2) <= gamma * h else x2 + math.copysign(gamma * h, d - x2)
        out.append(x2)
    return np.array(out)


def _noisy(seed, n=400, h=H):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * h
    return np.sin(t) + 0.3 * np.sin(3.1 * t + 1.0) + N * (2 * rng.random(n) - 1)


@pytest.mark.parametrize("seed", range(3))
def test_equals_its_equations(seed):
    y = _noisy(seed)
    got = OptimalRobustExact(h=H, L=L, N=N, gamma_over_L=1.96).process(y).x2
    np.testing.assert_array_equal(got, oracle(list(y), H, L, N, 1.96 * L))
    assert np.any(np.diff(got) != 0)


def test_memory_and_bound_of_the_example():
    assert ored_memory(N, L, H) == 41 and OptimalRobustExact(h=H, L=L, N=N).memory == 41
    assert ored_error_bound(N, L, H) == pytest.approx(2 * math.sqrt(2 * 0.08) + 0.005, rel=1e-15)
    assert ored_memory(0.0, L, H) == 1


def test_memory_beyond_the_limit_is_refused_naming_the_parameters():
    with pytest.raises(ValueError, match=r"N=10\.0, L=1\.0 and h=0\.001 .* more than 1000"):
        OptimalRobustExact(h=1e-3, L=1.0, N=10.0)
    with pytest.raises(ValueError, match=r"samples, more than 1000"):
        ored_memory(1e300, 1e-300, 1e-300)
    h = 0.01
    n_edge = 0.5 * (ORED_MEMORY_MAX - 1) ** 2 * h * h  # the largest N the limit admits at L = 1
    assert OptimalRobustExact(h=h, L=1.0, N=n_edge).memory == ORED_MEMORY_MAX


@pytest.mark.parametrize("curv", [0.2, 0.5, 0.999])
def test_noise_free_is_the_backward_difference(curv):
    # |f''| <= curv * L < L: no sample lies beyond the curvature bound, the window is one sample
    t = np.arange(600) * H
    y = curv * L * (np.sin(t) + 0.5 * t * t / 50.0) / 1.03  # |f''| <= curv * L * 1.02 / 1.03
    got = OptimalRobustExact(h=H, L=L, N=0.3, gamma_over_L=1e9).process(y).x2
    np.testing.assert_array_equal(got[1:], (y[1:] - y[:-1]) / H)


@pytest.mark.parametrize("seed", range(5))
def test_uniform_noise_stays_within_the_bound(seed):
    rng = np.random.default_rng(seed)
    y = np.sin(T) + N * (2 * rng.random(T.size) - 1)
    bound = ored_error_bound(N, L, H)
    for gamma in (1.96, 2.0, 1e9):  # the authors' filter, the default, no filter
        x2 = OptimalRobustExact(h=H, L=L, N=N, gamma_over_L=gamma).process(y).x2
        err = np.abs(x2 - np.cos(T))[T >= 2.0]  # the filter has caught up after 1/(gamma - L) s
        assert err.max() <= bound * (1 + 1e-12)
        assert err.max() >= 0.25 * bound  # the noise is felt


def test_alternating_noise_drives_the_error_towards_the_bound():
    eta = N * np.where(np.arange(T.size) % 2 == 0, -1.0, 1.0)
    bound = ored_error_bound(N, L, H)
    for gamma in (1.96, 1e9):
        x2 = OptimalRobustExact(h=H, L=L, N=N, gamma_over_L=gamma).process(np.sin(T) + eta).x2
        err = np.abs(x2 - np.cos(T))[T >= 2.0]
        assert 0.7 * bound <= err.max() <= bound * (1 + 1e-12)


def test_the_noise_arc_nearly_reaches_the_bound():
    k = int(round(4.5 * math.pi / H))  # f'' = -sin t = -1 there
    s = T[k] - T
    arc = N - math.sqrt(8 * N * L) * s + L * s * s  # from +N at t_k down to -N, slope 0 there
    eta = np.where((s >= 0) & (s <= math.sqrt(2 * N / L)), arc, -N)
    assert np.all(np.abs(eta) <= N * (1 + 1e-15))
    bound = ored_error_bound(N, L, H)
    for gamma in (1.96, 1e9):
        x2 = OptimalRobustExact(h=H, L=L, N=N, gamma_over_L=gamma).process(np.sin(T) + eta).x2
        err = np.abs(x2 - np.cos(T))
        assert err[T >= 2.0].max() <= bound * (1 + 1e-12)
        assert err[k] >= 0.95 * bound  # measured 0.969


def test_the_quotient_is_within_the_bound_once_the_memory_is_full():
    bound = ored_error_bound(N, L, H)
    d = OptimalRobustExact(h=H, L=L, N=N, gamma_over_L=1e12)  # no filter: x2 is the quotient
    alternating = N * np.where(np.arange(T.size) % 2 == 0, 1.0, -1.0)
    for eta in (alternating, N * (2 * np.random.default_rng(1).random(T.size) - 1)):
        d.reset()
        err = np.abs(d.process(np.sin(T) + eta).x2 - np.cos(T))
        assert err[d.memory:].max() <= bound * (1 + 1e-12)
        assert err[1:5].max() > bound  # the first samples, with little to estimate the noise from, are not


def test_overestimated_noise_bound_keeps_the_bound():
    # N sets only the memory: windows are chosen from the estimate, never from N
    rng = np.random.default_rng(7)
    y = np.sin(T) + N * (2 * rng.random(T.size) - 1)
    a = OptimalRobustExact(h=H, L=L, N=N).process(y).x2
    b = OptimalRobustExact(h=H, L=L, N=4 * N).process(y).x2
    assert OptimalRobustExact(h=H, L=L, N=4 * N).memory > 41
    assert np.any(a != b)  # the longer memory reaches further back
    err_b = np.abs(b - np.cos(T))[T >= 2.0].max()
    assert err_b <= ored_error_bound(N, L, H) * (1 + 1e-12)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(y=st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=80),
       gamma=st.floats(1.0, 50.0, exclude_min=True), lam=st.floats(1e-3, 1e3), noise=st.floats(0.0, 10.0))
def test_output_increments_never_exceed_gamma_h(y, gamma, lam, noise):
    h = 0.01
    try:
        d = OptimalRobustExact(h=h, L=lam, N=noise, gamma_over_L=gamma)
    except ValueError as exc:  # a memory beyond the limit is the one refusal these values can meet
        assert "more than 1000" in str(exc)
        return
    x2 = d.process(np.array(y)).x2
    step = gamma * lam * h
    assert np.all(np.abs(np.diff(x2)) <= step * (1 + 1e-12))
    np.testing.assert_array_equal(d.process(np.array([y[-1]])).x1, [y[-1]])  # x1 is the sample


def test_a_restored_state_needs_a_usable_count():
    d = OptimalRobustExact(h=H, L=L, N=N)
    d.process(np.sin(T[:50]))
    st = d.state
    for bad in (-1.0, 2.5, 42.0, 1e30):
        st["internal"][0][2] = bad
        with pytest.raises(ValueError, match=r"number of past samples held, must be whole numbers in \[0, 41\]"):
            sihd.from_state(st)
    st["internal"][0][2] = 41.0
    assert sihd.from_state(st).process(np.sin(T[50:60])).x2.shape == (10,)


def test_an_overflowing_quotient_is_an_overflow_error():
    y = np.where(np.arange(40) % 2 == 0, 1e308, -1e308)
    with pytest.raises(OverflowError, match="sample 1"):
        OptimalRobustExact(h=H, L=L, N=N).process(y)


def test_gamma_over_l_must_exceed_one_and_design_inputs_are_checked():
    with pytest.raises(ValueError, match=r"gamma_over_L=1\.0 is out of range"):
        OptimalRobustExact(h=H, gamma_over_L=1.0)
    for args, name in (((-1.0, 1.0, H), "N"), ((N, 0.0, H), "L"), ((N, L, 0.0), "h"), ((math.nan, L, H), "N")):
        for fn in (ored_memory, ored_error_bound):
            with pytest.raises(ValueError, match=rf"^{name}="):
                fn(*args)


def test_irregular_timestamps_are_refused():
    t = np.array([0.0, 0.01, 0.03, 0.04])
    with pytest.raises(ValueError, match="needs regular sampling"):
        OptimalRobustExact(h=H).process(np.zeros(4), t)


def test_registered_and_tuned():
    assert sihd.METHODS.count("ored") == 1 and sihd.get_method("ored") is OptimalRobustExact
    rng = np.random.default_rng(3)
    y = np.sin(T) + 0.01 * rng.standard_normal(T.size)
    r = sihd.tune("ored", y, H, reference=np.cos(T), options=dict(maxiter=20, popsize=8, seed=0))
    x2 = OptimalRobustExact(h=H, **r.params).process(y).x2
    rmse = float(np.sqrt(np.mean((x2 - np.cos(T))[T.size // 2:] ** 2)))
    bd = np.sqrt(np.mean((np.diff(y) / H - np.cos(T[1:]))[T.size // 2:] ** 2))
    assert rmse < 0.1 * bd  # far better than the backward difference on this noise
