"""Metrics: closed forms, the delay estimator on pure shifts, noise gain."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sihd
from sihd import metrics as M


def _smooth(n, seed):
    rng = np.random.default_rng(seed)
    # band-limited random signal: a few random sines with periods much longer than the lags tried
    t = np.arange(n)
    f = rng.uniform(0.002, 0.01, 4)
    ph = rng.uniform(0, 2 * np.pi, 4)
    return np.sum(np.sin(2 * np.pi * f[:, None] * t[None, :] + ph[:, None]), axis=0)


def test_sse_unchanged():
    assert M.sse([0.0, 0.0, 1.0, 3.0], [0.0, 0.0, 0.0, 0.0]) == 5.0
    assert M.sse([1.0, 2.0, 3.0], [0.0, 0.0, 0.0], start=0) == pytest.approx(14.0 / 3.0)


def test_rmse_peak_rms_closed_forms():
    e = np.array([9.0, -9.0, 3.0, -4.0, 0.0, 5.0])
    r = np.zeros(6)
    assert M.rmse(e, r) == pytest.approx(math.sqrt((16 + 0 + 25) / 3))
    assert M.rmse(e, r, start=0) == pytest.approx(math.sqrt(np.mean(e**2)))
    assert M.peak_error(e, r) == 5.0
    assert M.peak_error(e, r, start=0) == 9.0
    assert M.rms(e, start=2) == pytest.approx(math.sqrt((9 + 16 + 0 + 25) / 4))
    assert M.rmse(e, r) ** 2 == pytest.approx(M.sse(e, r))


def test_nrmse_of_zero_is_one():
    ref = _smooth(500, 1)
    assert M.nrmse(np.zeros(500), ref) == 1.0
    assert M.nrmse(ref, ref) == 0.0
    with pytest.raises(ValueError, match="zero"):
        M.nrmse(ref, np.zeros(500))


@settings(max_examples=40, deadline=None)
@given(lag=st.integers(-12, 12), seed=st.integers(0, 10_000), n=st.integers(300, 2000))
def test_delay_of_pure_shift(lag, seed, n):
    ref = _smooth(n + 40, seed)
    # est[k] = ref[k - lag]: a positive lag means the estimate comes late
    est = ref[20 - lag:20 - lag + n]
    ref = ref[20:20 + n]
    assert M.effective_delay(est, ref, max_lag=15) == lag
    got_lag, rc = M.delay_compensated_rmse(est, ref, max_lag=15)
    assert got_lag == lag
    assert rc == pytest.approx(0.0, abs=1e-12)


def test_delay_of_scaled_noisy_shift():
    rng = np.random.default_rng(2)
    ref = _smooth(4000, 3)
    est = 0.8 * np.concatenate([np.full(5, ref[0]), ref[:-5]]) + 0.05 * rng.standard_normal(4000)
    assert M.effective_delay(est, ref, max_lag=20) == 5


def test_aligned_errors_window_and_errors():
    ref = _smooth(100, 0)
    lags, mse = M.aligned_errors(ref, ref, 3, start=10)
    assert list(lags) == [-3, -2, -1, 0, 1, 2, 3]
    assert mse[3] == 0.0 and np.all(mse[[0, 1, 2, 4, 5, 6]] > 0)
    with pytest.raises(ValueError, match="max_lag"):
        M.aligned_errors(ref, ref, -1)
    with pytest.raises(ValueError, match="max_lag"):
        M.aligned_errors(ref, ref, 2.5)
    with pytest.raises(ValueError, match="no sample"):
        M.aligned_errors(ref, ref, 60)
    with pytest.raises(ValueError, match="shape"):
        M.rmse(ref, ref[:-1])
    with pytest.raises(ValueError, match="start"):
        M.peak_error(ref, ref, start=100)


def test_noise_gain_backward_difference():
    # the backward difference of white noise of std s has RMS sqrt(2)*s/h
    h, s = 1e-3, 0.3
    y = s * np.random.default_rng(7).standard_normal(200_000)
    x2 = sihd.make("backward_difference", h).process(y).x2
    assert M.noise_gain(x2, s) == pytest.approx(math.sqrt(2) / h, rel=0.01)
    assert M.noise_gain(sihd.make("zero", h).process(y).x2, s) == 0.0
    with pytest.raises(ValueError, match="noise_rms"):
        M.noise_gain(x2, 0.0)


def test_sse_of_records_is_the_mean_of_the_columns_sse():
    """(n, r) arrays: the footnote-2 SSE of each record (column), then their mean."""
    rng = np.random.default_rng(5)
    est, ref = rng.standard_normal((41, 3)), rng.standard_normal((41, 3))
    per = [M.sse(est[:, j], ref[:, j]) for j in range(3)]
    # both sides sum the same nonnegative squares in different orders: each sum of k terms is within
    # k*u of the exact one (u = eps/2, the bound of recursive summation), so 123 terms and the means'
    # few roundings differ by at most about 2*123*u = 123*eps relative; 2*123*eps leaves a margin of 2
    rel = 2 * est.size * np.finfo(np.float64).eps
    assert M.sse(est, ref) == pytest.approx(np.mean(per), rel=rel, abs=0.0)
    assert M.sse(est[:, :1], ref[:, :1]) == M.sse(est[:, 0], ref[:, 0])
    assert M.sse(est, ref, start=0) == pytest.approx(np.mean((est - ref) ** 2), rel=rel, abs=0.0)
    with pytest.raises(ValueError, match="shape"):
        M.sse(est, ref[:, 0])
    with pytest.raises(ValueError, match="shape"):
        M.sse(est[:, :2], ref)
