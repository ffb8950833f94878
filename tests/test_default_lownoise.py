"""The start chosen by the default tuning: the first sample, or a start-up fit when it lowers the criterion."""

import numpy as np
import pytest

import sihd
from sihd.tuning import criteria, default_tuning, tune_reference_free
from sihd.tuning.reference_free import GAIN_HALVINGS, START_FIT_SAMPLES, choose_start, lower_gain

H = 0.01
PARAMS = {"alpha": 0.8, "mu": 1.0, "theta1": 0.85, "theta2": 0.9}


def _criterion(method, params, y, window=10):
    """The criterion over every sample, computed here from its definition (the mean square gap to the proxy)."""
    d = criteria.future_derivative_proxy(y, H, window)
    x2 = sihd.make(method, H, **params).process(y).x2[: d.size]
    return float(np.mean((x2 - d) ** 2))


def test_a_ramp_starts_from_the_fit():
    """On a noise-free ramp the proxy is the slope; from the first sample x2 starts at 0, a fit of two samples or
    more gives the slope exactly: a fit start, whose criterion is the gap of the first sample alone."""
    v = 3.0
    y = v * H * np.arange(200)
    d = criteria.future_derivative_proxy(y, H, 10)
    np.testing.assert_allclose(d, v, rtol=1e-9)
    start, score = choose_start("sihd2", PARAMS, y[:, None], H, d[:, None])
    assert start["init"] == "fit" and start["init_samples"] in START_FIT_SAMPLES
    first = _criterion("sihd2", PARAMS, y)
    fit = _criterion("sihd2", {**PARAMS, **start}, y)
    # no noise: no penalty, the score is the criterion of that start
    assert score == pytest.approx(fit, rel=1e-12)
    # the fit of one sample is a constant (x2 = 0, off by v); every later sample is exact, to rounding
    assert fit == pytest.approx(v * v / d.size, rel=1e-9)
    assert fit < first / 3


def test_noise_alone_starts_from_the_first_sample():
    """A constant plus noise has derivative 0, the value of x2 from the first sample: a fit start only adds the
    noise of its short fits and is not chosen."""
    y = 1.0 + 0.05 * np.random.default_rng(3).standard_normal(400)
    d = criteria.future_derivative_proxy(y, H, 10)
    start, score = choose_start("sihd2", PARAMS, y[:, None], H, d[:, None])
    assert start == {}
    assert score == pytest.approx(_criterion("sihd2", PARAMS, y), rel=1e-12)


def test_startup_tuning_returns_the_start_and_the_method_of_least_criterion():
    t = np.arange(400) * H
    y = np.sin(2 * np.pi * 0.5 * t + 1.0) + 0.01 * np.random.default_rng(0).standard_normal(t.size)
    opts = dict(maxiter=5, popsize=5)
    r = tune_reference_free(y, H, options=opts, startup=True)
    assert r.start == 0
    plain = {m: tune_reference_free(y, H, m, options=opts) for m in ("sihd2", "sihd3", "sihd4")}
    d = criteria.future_derivative_proxy(y, H, r.window)
    each = {m: choose_start(m, p.params, y[:, None], H, d[:, None]) for m, p in plain.items()}
    assert r.method == min(each, key=lambda m: each[m][1])
    started = {**plain[r.method].params, **each[r.method][0]}
    # then the gain lowered within the proxy's noise: mu halved k times, the rest as started
    assert (r.params, r.score) == lower_gain(r.method, started, y[:, None], H, d[:, None])
    assert {k: v for k, v in r.params.items() if k != "mu"} == {k: v for k, v in started.items() if k != "mu"}
    k = np.log2(started["mu"] / r.params["mu"])
    assert k == round(k) and 0 <= k <= GAIN_HALVINGS
    assert any("over every sample" in n for n in r.notes)


def test_the_gain_is_lowered_on_noise_and_kept_on_a_clean_signal():
    """Noise alone (derivative 0): a lower gain follows less noise, the criterion falls, the lowest halving is
    kept. A clean sine: the gain is lowered only down to where the estimate starts to lag (the proxy has
    almost no noise: no band)."""
    y = 1.0 + 0.05 * np.random.default_rng(3).standard_normal(400)
    d = criteria.future_derivative_proxy(y, H, 10)
    prm = {**PARAMS, "mu": 10.0}
    low, score = lower_gain("sihd2", prm, y[:, None], H, d[:, None])
    assert low["mu"] == 10.0 * 0.5 ** GAIN_HALVINGS
    assert score < _criterion("sihd2", prm, y)
    t = np.arange(400) * H
    y = np.sin(2 * np.pi * t)
    d = criteria.future_derivative_proxy(y, H, 10)
    kept, score = lower_gain("sihd2", prm, y[:, None], H, d[:, None])
    c0 = _criterion("sihd2", prm, y)
    # above some mu these parameters give the same estimate (the criterion ties and the lowest tie is kept);
    # the gain stops where the lag begins: half of it already lags
    assert score == pytest.approx(c0, rel=1e-9) and kept["mu"] < prm["mu"]
    assert _criterion("sihd2", {**kept, "mu": kept["mu"] / 2}, y) > c0 * (1 + 1e-3)


def test_default_tuning_starts_fast_on_a_low_noise_sine():
    """PyNumDiff's sine problem at noise 0.01 (400 samples): the start-up fit is chosen and it lowers the error
    over every sample (against the exact derivative) below that of the same parameters started from the first
    sample; the default stays causal (changing the samples after k leaves the estimates up to k as they are)."""
    t = np.arange(400) * H
    y = np.sin(2 * np.pi * t + 1.0) + 0.01 * np.random.default_rng(1).standard_normal(t.size)
    dy = 2 * np.pi * np.cos(2 * np.pi * t + 1.0)
    method, params, info = default_tuning(None, y, H)
    assert params.get("init") == "fit" and "start-up fit" in info["criterion"]
    fast = sihd.make(method, H, **params).process(y).x2
    slow = sihd.make(method, H, **{k: v for k, v in params.items()
                                   if k not in ("init", "init_samples", "init_noise")}).process(y).x2
    rms = lambda e: float(np.sqrt(np.mean(e ** 2)))  # noqa: E731
    assert rms(fast - dy) < rms(slow - dy)
    z = y.copy()
    z[50:] += 1.0
    np.testing.assert_array_equal(sihd.make(method, H, **params).process(z).x2[:50], fast[:50])


def test_start_and_gain_arguments_are_checked():
    y = (3.0 * H * np.arange(200))[:, None]
    d = criteria.future_derivative_proxy(y[:, 0], H, 10)[:, None]
    with pytest.raises(ValueError, match=r"h=-0.01 is out of range: h must be in \(0, inf\)"):
        choose_start("sihd2", PARAMS, y, -H, d)
    with pytest.raises(ValueError, match=r"proxy has shape \(190, 2\) for y of shape \(200, 1\)"):
        choose_start("sihd2", PARAMS, y, H, np.c_[d, d])
    with pytest.raises(ValueError, match=r"fit_samples\[\]=0 is out of range: fit_samples\[\] must be an integer in \[1, inf\)"):
        choose_start("sihd2", PARAMS, y, H, d, fit_samples=(0, 4))
    with pytest.raises(TypeError, match=r"fit_samples\[\]=2.5"):
        choose_start("sihd2", PARAMS, y, H, d, fit_samples=(2.5,))
    with pytest.raises(ValueError, match=r"band=-1.0 is out of range: band must be in \[0, inf\)"):
        lower_gain("sihd2", PARAMS, y, H, d, band=-1.0)
    with pytest.raises(ValueError, match=r"halvings=-1 is out of range: halvings must be an integer in \[0, inf\)"):
        lower_gain("sihd2", PARAMS, y, H, d, halvings=-1)
    with pytest.raises(ValueError, match=r"unknown"):
        choose_start("nope", PARAMS, y, H, d)


def test_the_start_noise_is_the_quietest_channels():
    from sihd.tuning.reference_free import start_noise

    rng = np.random.default_rng(5)
    t = np.arange(400) * H
    y = np.column_stack([np.sin(t) + 0.3 * rng.standard_normal(400), np.cos(t) + 1e-3 * rng.standard_normal(400)])
    assert start_noise(y) == criteria.noise_std(y[:, 1]) and start_noise(y) < 0.1 * criteria.noise_std(y[:, 0])
    assert start_noise(y[:, 0]) == criteria.noise_std(y[:, 0])
    assert start_noise(y[:9]) == 0.0  # fewer samples than the estimate's window: no shrinkage
    d = criteria.future_derivative_proxy(y[:, 1], H, 10)[:, None]
    with pytest.raises(ValueError, match=r"init_noise=-1.0 is out of range"):
        choose_start("sihd2", PARAMS, y[:, 1:], H, d, init_noise=-1.0)
