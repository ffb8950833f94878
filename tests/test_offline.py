"""The offline estimates: the bandwidth of the zero-phase alpha-beta smoother chosen for the derivative."""

import numpy as np
import pytest

from sihd import offline as so

H = 1e-3


def _sine(n, sigma, seed=0):
    """A sum of two sines (1 and 1.7 Hz) sampled at H with white noise, and its derivative."""
    t = np.arange(n) * H
    x = 0.5 * (np.sin(2 * np.pi * t) + np.sin(2 * np.pi * 1.7 * t))
    dx = 0.5 * (2 * np.pi * np.cos(2 * np.pi * t) + 2 * np.pi * 1.7 * np.cos(2 * np.pi * 1.7 * t))
    return x + sigma * np.random.default_rng(seed).standard_normal(n), dx


def test_risk_of_a_line_is_zero():
    # every pair differentiates a line exactly, and the line through the end samples is all there is: no power
    # left at any frequency, no noise, no error
    t = np.arange(500) * H
    risk = so.derivative_risk(3.0 + 2.0 * t, H, so.flat_family(60))
    assert risk.shape == (60,)
    np.testing.assert_allclose(risk, 0.0, rtol=0, atol=1e-20 * 2.0 ** 2)


def test_risk_on_noise_falls_with_smoothing():
    # on white noise (no signal) the error is the noise through the derivative's gain: the lightest smoothing has the
    # largest, by far, and the estimate says so (its error is that of the noise level, common to every pair)
    y = 0.3 * np.random.default_rng(7).standard_normal(4096)
    pairs = so.flat_family(60)
    risk = so.derivative_risk(y, H, pairs)
    true = [float(np.mean(so.estimate(y, H, "linear_observer", causal=False, theta1=a, theta2=b).x2[200:-200] ** 2))
            for a, b in pairs[[0, -1]]]
    assert true[0] > 100.0 * true[1]
    # the noise level is the median of 1024 exponential powers over ln 2: relative error 1.44/sqrt(1024) = 4.5 % at one
    # standard deviation, which enters the difference twice (G ~ 1 over most of the band of the lightest pair): 3 sigma
    assert abs((risk[0] - risk[-1]) / (true[0] - true[1]) - 1.0) < 3 * 2 * 1.44 / np.sqrt(1024)
    assert int(np.argmin(risk)) >= 40


def test_risk_adds_the_channels_and_scales_with_h():
    y = _sine(2000, 0.01)[0]
    pairs = so.flat_family(12)
    one = so.derivative_risk(y, H, pairs)
    np.testing.assert_allclose(so.derivative_risk(np.c_[y, y], H, pairs), 2.0 * one, rtol=1e-12)
    np.testing.assert_allclose(so.derivative_risk(y, 2 * H, pairs), one / 4.0, rtol=1e-12)


def test_derivative_criterion_smooths_for_the_derivative_at_fine_sampling():
    # 4000 samples at 1 ms: GCV chooses the bandwidth of the signal, too light for its derivative
    y, dx = _sine(4000, 0.01)
    inner = slice(100, -100)
    errors = {}
    for criterion in ("gcv", "derivative"):
        _, d, p = so.zero_phase_alpha_beta(y, H, criterion=criterion)
        errors[criterion] = float(np.sqrt(np.mean((d - dx)[inner] ** 2)))
        errors[criterion + "_theta1"] = p["theta1"]
    best = min(float(np.sqrt(np.mean((so.estimate(y, H, "linear_observer", causal=False, theta1=a, theta2=b).x2
                                        - dx)[inner] ** 2)))
               for a, b in so.flat_family(60))
    assert errors["derivative_theta1"] > errors["gcv_theta1"]
    assert errors["derivative"] < 0.5 * errors["gcv"]
    assert errors["derivative"] < 1.3 * best


#: what is left of a quadratic's derivative error at the ends: the record is continued over ``pad`` samples,
#: the decay of the map's transient to 1e-6 of its start (docs/core.md, "The ends"), so the transient of an end
#: fit enters the record at most 1e-6 times the derivative's start-up error, itself below the derivative's size
#: at that end (2 here): 1e-6 absolute (measured 2.9e-7 at the first sample; rounding adds about an ulp of max|y|
#: over h, 1e-12).
END_TOL = 1e-6


def test_derivative_criterion_keeps_the_exactness_for_quadratics():
    t = np.arange(300) * 0.01
    y = 1.0 + 2.0 * t + 3.0 * t ** 2
    _, dx, p = so.zero_phase_alpha_beta(y, 0.01, criterion="derivative")
    np.testing.assert_allclose(dx, 2.0 + 6.0 * t, rtol=0, atol=END_TOL)
    assert sorted(p) == ["alpha", "mu", "theta1", "theta2"]


def test_options_are_checked():
    y = _sine(100, 0.01)[0]
    with pytest.raises(ValueError, match="criterion='aic' is not allowed"):
        so.zero_phase_alpha_beta(y, H, criterion="aic")
    with pytest.raises(ValueError, match="y has 5 samples; the derivative's risk needs at least 8"):
        so.derivative_risk(y[:5], H, so.flat_family(4))
    bad = y.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        so.derivative_risk(bad, H, so.flat_family(4))


def test_flat_family_at_given_theta1_is_flat():
    # the curvature c2 of the zero-phase gain vanishes on every row, up to 0.995 (where the band is some 200 samples)
    want = 1.0 - np.geomspace(0.8, 0.005, 25)
    fam = so.flat_family(25, want)
    np.testing.assert_array_equal(fam[:, 0], np.sort(want))
    w = 1e-3
    band = 1.0 / (1.0 - fam[:, 0])  # the memory in samples; w * band <= 0.2
    # G(w) = 1 + c2 w**2 + c4 w**4 + ...: on the curve c2 = 0, so 1 - G is below (w * band)**2 by far (the c4 term
    # and the rounding of G near 1, 1e-14); a theta2 off the curve by 1 % of 1 - theta2 keeps a c2 of 0.0065 band**2
    # or more
    gain = so.zero_phase_gain(fam[:, 0], fam[:, 1], w)
    assert np.all(np.abs(gain - 1.0) <= 1e-6 * (w * band) ** 2 + 1e-14)
    off = so.zero_phase_gain(fam[:, 0], fam[:, 1] - 0.01 * (1.0 - fam[:, 1]), w)
    assert np.all(np.abs(off - 1.0) >= 5e-3 * (w * band) ** 2)
    with pytest.raises(ValueError, match=r"theta1=\[1.2\] must hold values in \(0, 1\)"):
        so.flat_family(4, [1.2])


@pytest.mark.parametrize("causal", [False, True])
def test_the_default_start_is_the_fit_for_two_estimates_only(causal):
    y = _sine(300, 0.01)[0]
    checked = 0
    for method, prm, start in (("sihd2", dict(theta1=0.5, theta2=0.5), "fit"),
                               ("linear_observer", dict(theta1=0.5, theta2=0.5), "fit"),
                               ("sihd3", {}, "first"), ("levant", {}, "first")):
        got = so.estimate(y, H, method, causal=causal, **prm).x
        np.testing.assert_array_equal(got, so.estimate(y, H, method, causal=causal, init=start, **prm).x)
        other = "first" if start == "fit" else "fit"
        assert not np.array_equal(got, so.estimate(y, H, method, causal=causal, init=other, **prm).x)
        checked += 1
    # a length of the fit asks for the fit
    np.testing.assert_array_equal(so.estimate(y, H, "sihd3", causal=causal, init_samples=12).x,
                                  so.estimate(y, H, "sihd3", causal=causal, init="fit", init_samples=12).x)
    assert checked == 4


def test_derivative_criterion_on_too_short_a_record_is_gcvs_choice():
    # fewer than 8 samples carry no noise level for derivative_risk to read: the bandwidth is GCV's, the same
    # estimate bit for bit, not the first candidate of the family
    y = np.array([0.0, 0.11, 0.19, 0.32, 0.38, 0.52, 0.61])
    a = so.zero_phase_alpha_beta(y, 0.1, criterion="derivative")
    b = so.zero_phase_alpha_beta(y, 0.1, criterion="gcv")
    np.testing.assert_array_equal(a[1], b[1])
    assert a[2] == b[2]


def _amplitude(est, k, w, fn):
    """Least-squares amplitude of ``fn(w*k)`` in ``est`` over the middle half of the record."""
    mid = slice(k.size // 4, 3 * k.size // 4)
    ref = fn(w * k[mid])
    return float(est[mid] @ ref / (ref @ ref))


@pytest.mark.parametrize("passes", [1, 2, 3])
def test_gains_are_the_runs_gains(passes):
    # a sinusoid far from the ends: the zero-phase smoothed sample is S(w) times it, the cascade's derivative
    # G(w) S(w)**(passes - 1) times the exact derivative (unit period: w rad per sample, w per second)
    k = np.arange(6000, dtype=np.float64)
    compared = 0
    for th1, th2 in so.flat_family(4, [0.5, 0.9], passes=passes):
        for w in (0.05, 0.3, 1.2):
            x1 = so.estimate(np.cos(w * k), 1.0, "linear_observer", theta1=th1, theta2=th2).x1
            assert _amplitude(x1, k, w, np.cos) == pytest.approx(float(so.zero_phase_signal_gain(th1, th2, w)),
                                                                  rel=1e-9, abs=1e-12)
            z = np.sin(w * k)
            for _ in range(passes - 1):
                z = so.estimate(z, 1.0, "linear_observer", theta1=th1, theta2=th2).x1
            dx = so.estimate(z, 1.0, "linear_observer", theta1=th1, theta2=th2).x2
            assert _amplitude(dx, k, w, np.cos) / w == pytest.approx(float(so.zero_phase_gain(th1, th2, w, passes)),
                                                                     rel=1e-9, abs=1e-12)
            compared += 1
    assert compared == 6


@pytest.mark.parametrize("passes", [2, 3])
def test_flat_family_of_a_cascade_is_flat(passes):
    fam = so.flat_family(20, passes=passes)
    assert fam.shape[0] >= 15
    w = 1e-3
    band = 1.0 / (1.0 - fam[:, 0])
    gain = so.zero_phase_gain(fam[:, 0], fam[:, 1], w, passes)
    assert np.all(np.abs(gain - 1.0) <= 1e-6 * (w * band) ** 2 + 1e-13)
    # the one-pass family is not flat for the cascade: its smoothed sample bends the gain at second order
    one = so.flat_family(20)
    one_gain = so.zero_phase_gain(one[:, 0], one[:, 1], w, passes)
    assert np.all(np.abs(one_gain - 1.0) >= 1e-3 * (w / (1.0 - one[:, 0])) ** 2)


def test_cascade_diagonal_is_the_kernel_at_lag_zero():
    # GCV's diagonal for a cascade: the weight of y(k) in its own smoothed sample, read from an impulse
    z = np.zeros(4001)
    z[2000] = 1.0
    pairs = so.flat_family(3, [0.3, 0.8], passes=2)
    assert len(pairs) == 2  # both bandwidths compared
    for th1, th2 in pairs:
        x = so.estimate(so.estimate(z, 1.0, "linear_observer", theta1=th1, theta2=th2).x1, 1.0, "linear_observer",
                        theta1=th1, theta2=th2).x1
        assert so._diagonal(th1, th2, 2) == pytest.approx(float(x[2000]), rel=1e-9)
    assert so._diagonal(0.3, 0.5, 1) == 0.7


def test_adaptive_ends_and_cascades_keep_the_exactness_for_quadratics():
    t = np.arange(300) * 0.01
    checked = 0
    for criterion in ("gcv", "derivative"):
        for passes in (1, 2):
            for ends in ("fixed", "adaptive"):
                y = 1.0 + 2.0 * t + 3.0 * t ** 2
                _, dx, _ = so.zero_phase_alpha_beta(y, 0.01, criterion=criterion, passes=passes, ends=ends)
                np.testing.assert_allclose(dx, 2.0 + 6.0 * t, rtol=0, atol=END_TOL)
                checked += 1
    assert checked == 8


def test_end_fit_length_follows_noise_and_curvature():
    rng = np.random.default_rng(3)
    s = np.arange(400, dtype=np.float64)
    # a parabola: every length has an unbiased slope, the longest is kept; noise-free, the shortest (no noise to
    # average, the fit of the fewest samples has the least bias)
    quad = 1.0 + 0.01 * s - 1e-4 * s ** 2
    assert so._fit_length(quad + 0.1 * rng.standard_normal(s.size), s, 0.1, 8, 300) >= 200
    assert so._fit_length(quad, s, 0.0, 8, 300) == 8
    # a fast sine at low noise: the parabola stops following it within a fraction of its period (63 samples)
    fast = np.sin(0.1 * s) + 1e-3 * rng.standard_normal(s.size)
    assert so._fit_length(fast, s, 1e-3, 8, 300) < 30
    # the noise level read from third differences
    lvl = so._noise_level(np.c_[quad + 0.1 * rng.standard_normal(s.size), 0.5 * rng.standard_normal(s.size)])
    np.testing.assert_allclose(lvl, [0.1, 0.5], rtol=0.15)


def test_cascade_options_are_checked():
    y = _sine(100, 0.01)[0]
    with pytest.raises(ValueError, match="passes"):
        so.zero_phase_alpha_beta(y, H, passes=0)
    with pytest.raises(ValueError, match="ends='both' is not allowed"):
        so.zero_phase_alpha_beta(y, H, ends="both")
    with pytest.raises(ValueError, match="passes"):
        so.derivative_risk(y, H, so.flat_family(4), passes=0)


def test_zero_phase_near_the_largest_float():
    """A record of amplitude 1e300 (its sum of squares overflows float64) gives 1e300 times the estimates of
    the record of amplitude 1: the same filter, up to the rounding of the scaling."""
    h = 0.01
    y = np.sin(np.arange(400) * h) + 0.3 * np.cos(np.arange(400) * 3 * h)
    x, dx, chosen = so.zero_phase_alpha_beta(y, h)
    with np.errstate(all="raise"):
        X, DX, chosen_big = so.zero_phase_alpha_beta(1e300 * y, h)
    assert chosen_big == chosen
    # the two runs differ by the scalings (a few roundings of each value) and their effect through the chosen
    # bandwidth, the same for both (it is chosen on the record scaled to unit spread): 1e-12 relative to the
    # largest value is that with a wide margin, and far below any change of bandwidth
    np.testing.assert_allclose(np.asarray(X) / 1e300, x, rtol=0, atol=1e-12 * np.max(np.abs(x)))
    np.testing.assert_allclose(np.asarray(DX) / 1e300, dx, rtol=0, atol=1e-12 * np.max(np.abs(dx)))
