"""Baseline search spaces in units of the sampling period.

The same noisy chirp of 1000 samples is time-scaled to periods from 1e-6 s to
1 s (the samples are the same; time and the derivative scale with h). Each
baseline is tuned by :func:`sihd.tune` on one noise realisation and scored
on another (held out); the same filter tuned directly over a fine grid of its
parameters (scipy's ``butter`` + ``lfilter``, ``savgol_coeffs``; the class
itself for the Kalman and alpha-beta trackers, which scipy does not have)
must not do better than 1/1.1 of it at any period.
"""

import math

import numpy as np
import pytest
from scipy import signal

import sihd
from sihd import metrics

N = 1000


def chirp(h, seed):
    """A chirp from 0.002 to 0.02 cycles per sample plus noise (std 0.01), at period h: (y, dy/dt)."""
    k = np.arange(N, dtype=np.float64)
    f0, f1 = 0.002, 0.02
    phase = 2 * np.pi * (f0 * k + (f1 - f0) * k * k / (2 * N))
    y = np.sin(phase) + 0.01 * np.random.default_rng(seed).standard_normal(N)
    dy = np.cos(phase) * 2 * np.pi * (f0 + (f1 - f0) * k / N) / h
    return y, dy


def held_out(x2, ref):
    return metrics.sse(x2, ref)


def scipy_highpass(y, h, fc):
    b, a = signal.butter(1, fc, "high", fs=1.0 / h)
    return 2 * np.pi * fc * signal.lfilter(b, a, y, zi=signal.lfilter_zi(b, a) * 0.0)[0]


def scipy_lowpass_difference(y, h, order, fc):
    sos = signal.butter(order, fc, "low", fs=1.0 / h, output="sos")
    x1 = signal.sosfilt(sos, y, zi=signal.sosfilt_zi(sos) * y[0])[0]
    return np.concatenate([[0.0], np.diff(x1) / h])


def scipy_savgol(y, h, window, polyorder):
    c = signal.savgol_coeffs(window, polyorder, deriv=1, delta=h, pos=window - 1, use="dot")
    out = np.zeros_like(y)
    out[window - 1:] = np.convolve(y, c[::-1], mode="valid")
    return out


def grid_best(run, grid, y_tune, ref_tune, y_test, ref_test):
    """Held-out SSE of the grid point with the lowest tuning SSE."""
    best, best_p = math.inf, None
    for p in grid:
        # every grid point is a stable filter (the grids stay inside each filter's stable range):
        # an error or a non-finite score is a failure, not a point to pass over
        s = held_out(run(y_tune, *p), ref_tune)
        assert math.isfinite(s), (p, s)
        if s < best:
            best, best_p = s, p
    assert best_p is not None and len(grid) > 0
    return held_out(run(y_test, *best_p), ref_test), best_p


def direct(method, h):
    """(filter run on y, fine grid of its parameters) for each baseline."""
    fcs = np.geomspace(1e-4, 0.45, 300) / h
    if method == "butterworth_highpass":
        return (lambda y, fc: scipy_highpass(y, h, fc)), [(fc,) for fc in fcs]
    if method == "butterworth_lowpass_difference":
        return ((lambda y, o, fc: scipy_lowpass_difference(y, h, o, fc)),
                [(o, fc) for o in (1, 2, 3, 4) for fc in fcs[::2]])
    if method == "savitzky_golay_causal":
        return ((lambda y, w, p: scipy_savgol(y, h, w, p)),
                [(w, p) for w in range(3, 401) for p in range(1, 5) if p < w])
    if method == "kalman_ca":
        # the filter depends on q*h**5/r alone: a fine grid of that ratio
        return ((lambda y, q: sihd.make("kalman_ca", h, q=q, r=1.0).process(y).x2),
                [(q,) for q in np.geomspace(1e-24, 1e6, 400) / h**5])
    if method == "alpha_beta":
        return ((lambda y, a, b: sihd.make("alpha_beta", h, alpha=a, beta=b).process(y).x2),
                [(a, b) for a in np.geomspace(1e-3, 1.5, 40) for b in np.geomspace(1e-6, 1.0, 40)
                 if 2 * a + b < 4])
    raise AssertionError(method)


def check(method, h):
    y_tune, ref = chirp(h, 1)
    y_test, _ = chirp(h, 2)
    r = sihd.tune(method, y_tune, h, reference=ref, start=N // 2, options=dict(seed=0))  # scored as held_out
    ours = held_out(sihd.make(method, h, **r.params).process(y_test).x2, ref)
    run, grid = direct(method, h)
    theirs, p = grid_best(run, grid, y_tune, ref, y_test, ref)
    # units: relative to the reference's mean square, so that the message reads the same at every h
    ms = float(np.mean(ref[N // 2:] ** 2))
    assert ours <= 1.1 * theirs, (method, h, ours / ms, theirs / ms, r.params, p)
    return ours / ms, theirs / ms


@pytest.mark.parametrize("h", [1e-6, 1.0])
@pytest.mark.parametrize("method", ["butterworth_highpass", "kalman_ca"])
def test_tuned_baseline_matches_a_direct_grid_at_extreme_periods(method, h):
    check(method, h)


@pytest.mark.slow
@pytest.mark.parametrize("h", [1e-6, 1e-4, 1e-2, 1.0])
@pytest.mark.parametrize("method", ["butterworth_highpass", "butterworth_lowpass_difference",
                                    "savitzky_golay_causal", "kalman_ca", "alpha_beta"])
def test_tuned_baseline_matches_a_direct_grid_at_every_period(method, h):
    check(method, h)


@pytest.mark.parametrize("method", ["butterworth_highpass", "kalman_ca", "alpha_beta", "high_gain", "levant"])
def test_the_tuned_filter_is_the_same_in_units_of_the_period(method):
    """Tuned at h = 1e-6 s and at h = 1 s, the parameters describe the same filter in samples."""
    out = []
    for h in (1e-6, 1.0):
        y, ref = chirp(h, 1)
        r = sihd.tune(method, y, h, reference=ref, options=dict(seed=0, maxiter=30))
        out.append(r.score * h * h)  # SSE in (unit per sample)^2
    # Not a rounding tolerance. The two searches run in coordinates shifted by log10(h), so the
    # points they try differ by rounding; where no comparison of the search flips, they end at
    # the same filter and the scores agree to rounding (measured 1-5 eps: Butterworth, Kalman,
    # alpha-beta), where one flips they end at two points of the same flat optimum (measured
    # 4.8e-9 for Levant, 3.1e-7 for high_gain, whose lambda1 differs by 1e-4). 1e-4 is the
    # search's convergence with a margin of 300 over the worst measured.
    assert out[0] == pytest.approx(out[1], rel=1e-4, abs=0)
