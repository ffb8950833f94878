"""Baselines against independent references, and the shared interface."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal as sps

import sihd
from sihd import baselines as B

H = 1e-3
NAMES = ("backward_difference", "butterworth_highpass", "butterworth_lowpass_difference",
         "savitzky_golay_causal", "kalman_ca", "alpha_beta", "zero")
#: a non-default, valid parameter set of each baseline
PARAMS = {
    "backward_difference": {},
    "butterworth_highpass": {"cutoff": 37.0},
    "butterworth_lowpass_difference": {"order": 3, "cutoff": 55.0},
    "savitzky_golay_causal": {"window": 9, "polyorder": 2},
    "kalman_ca": {"q": 1e7, "r": 0.5},
    "alpha_beta": {"alpha": 0.4, "beta": 0.08, "gamma": 0.004},
    "zero": {},
}


def _sig(n=600, m=None, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * H
    y = np.sin(2 * np.pi * 3 * t) + 0.05 * rng.standard_normal(n)
    if m is not None:
        y = np.stack([y * (j + 1) + j for j in range(m)], axis=1)
    return y


def test_registered():
    for name in NAMES:
        assert name in sihd.METHODS
        assert sihd.get_method(name).method == name


# ------------------------------------------------------------ oracles
def test_backward_difference_is_diff():
    y = _sig()
    est = sihd.make("backward_difference", H).process(y)
    np.testing.assert_array_equal(est.x1, y)
    assert est.x2[0] == 0.0
    np.testing.assert_allclose(est.x2[1:], np.diff(y) / H, rtol=0, atol=1e-9)


def test_backward_difference_irregular():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5e-3, 2e-3, 300))
    y = t**2
    est = sihd.make("backward_difference", H).process(y, t)
    np.testing.assert_allclose(est.x2[1:], np.diff(y) / np.diff(t), rtol=1e-12)


@pytest.mark.parametrize("window,polyorder", [(2, 1), (9, 2), (31, 3), (12, 4)])
def test_savgol_matches_savgol_coeffs(window, polyorder):
    y = _sig(400)
    est = sihd.make("savitzky_golay_causal", H, window=window, polyorder=polyorder).process(y)
    c0 = sps.savgol_coeffs(window, polyorder, deriv=0, pos=window - 1, use="dot")
    c1 = sps.savgol_coeffs(window, polyorder, deriv=1, delta=H, pos=window - 1, use="dot")
    for k in range(window - 1, y.size, 7):
        seg = y[k - window + 1:k + 1]
        assert est.x1[k] == pytest.approx(c0 @ seg, rel=1e-9, abs=1e-12)
        assert est.x2[k] == pytest.approx(c1 @ seg, rel=1e-9, abs=1e-9)


def test_savgol_exact_on_polynomials_and_ramp_start():
    t = np.arange(200) * H
    y = 2.0 - 3.0 * t + 40.0 * t**2
    d = sihd.make("savitzky_golay_causal", H, window=15, polyorder=2)
    d.reset(x1=2.0, x2=-3.0)  # the window starts filled with the ramp 2 - 3 t
    est = d.process(y)
    np.testing.assert_allclose(est.x2[15:], -3.0 + 80.0 * t[15:], rtol=0, atol=1e-6)
    assert est.x2[0] == pytest.approx(-3.0, abs=1e-8)


def test_butterworth_highpass_matches_lfilter():
    y = _sig(800)
    b, a = sps.butter(1, 100.0, btype="high", fs=1 / H)
    ref, _ = sps.lfilter(b, a, y, zi=sps.lfilter_zi(b, a) * y[0])
    est = sihd.make("butterworth_highpass", H).process(y)
    np.testing.assert_allclose(est.x2, 2 * np.pi * 100.0 * ref, rtol=1e-12, atol=1e-9)
    # x1 is the complementary first-order low-pass
    bl, al = sps.butter(1, 100.0, btype="low", fs=1 / H)
    lp, _ = sps.lfilter(bl, al, y, zi=sps.lfilter_zi(bl, al) * y[0])
    np.testing.assert_allclose(est.x1, lp, rtol=1e-10, atol=1e-10)


def test_butterworth_highpass_ramp_gain():
    # prewarped bilinear design: on a ramp of slope v the scaled output settles on v*x/tan(x), x = pi*fc*h
    h, fc, v = 2e-3, 100.0, 3.0
    y = v * np.arange(400) * h
    est = sihd.make("butterworth_highpass", h, cutoff=fc).process(y)
    x = math.pi * fc * h
    assert est.x2[-1] == pytest.approx(v * x / math.tan(x), rel=1e-9)


def test_butterworth_lowpass_difference_matches_sosfilt():
    y = _sig(800)
    sos = sps.butter(3, 55.0, btype="low", fs=1 / H, output="sos")
    lp, _ = sps.sosfilt(sos, y, zi=sps.sosfilt_zi(sos) * y[0])
    est = sihd.make("butterworth_lowpass_difference", H, order=3, cutoff=55.0).process(y)
    np.testing.assert_allclose(est.x1, lp, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(est.x2[1:], np.diff(lp) / H, rtol=1e-9, atol=1e-8)
    assert est.x2[0] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("order", [1, 2, 4, 7])
def test_ramp_steady_state(order):
    b, a = sps.butter(order, 0.07)
    c, v = 1.5, -0.25
    zi, C, V = B.ramp_steady_state(b, a, c, v)
    n = np.arange(300)
    out, _ = sps.lfilter(b, a, c + v * n, zi=zi)
    np.testing.assert_allclose(out, C + V * n, rtol=1e-9, atol=1e-9)
    zi0, C0, V0 = B.ramp_steady_state(b, a, c, 0.0)
    np.testing.assert_allclose(zi0, sps.lfilter_zi(b, a) * c, rtol=1e-10)
    assert V0 == 0.0


def _riccati_iterated(F, H_, Q, R, n=20000):
    P = np.eye(F.shape[0]) * 1e3
    for _ in range(n):
        S = H_ @ P @ H_.T + R
        K = P @ H_.T / S
        P = F @ (P - K @ H_ @ P) @ F.T + Q
    S = H_ @ P @ H_.T + R
    return (P @ H_.T / S).ravel()


def test_kalman_gain_against_iterated_riccati():
    h, q, r = 1e-2, 50.0, 0.01
    K = B.kalman_ca_gain(h, q, r)
    F, H_, Q = B._ca_model(h, q)
    np.testing.assert_allclose(K, _riccati_iterated(F, H_, Q, np.array([[r]])), rtol=1e-7)


@pytest.mark.parametrize("lam", [0.01, 0.3, 2.0, 10.0])
def test_steady_state_gain_kalata_closed_form(lam):
    # constant-velocity model, piecewise-constant white acceleration of std sa, measurement std sn:
    # the steady-state gains are alpha-beta with Kalata's tracking index lam = sa*h^2/sn:
    # beta = (lam^2 + 4 lam - lam*sqrt(lam^2 + 8 lam))/4, alpha = -(lam^2 + 8 lam - (lam + 4) sqrt(lam^2 + 8 lam))/8
    h, sn = 0.1, 1.0
    sa = lam * sn / h**2
    F = np.array([[1.0, h], [0.0, 1.0]])
    G = np.array([[h * h / 2], [h]])
    K = B.steady_state_gain(F, np.array([[1.0, 0.0]]), sa**2 * (G @ G.T), np.array([[sn**2]]))
    s = math.sqrt(lam**2 + 8 * lam)
    beta = (lam**2 + 4 * lam - lam * s) / 4
    alpha = -(lam**2 + 8 * lam - (lam + 4) * s) / 8
    assert K[0] == pytest.approx(alpha, rel=1e-9)
    assert K[1] * h == pytest.approx(beta, rel=1e-9)


def test_kalman_process_matches_matrix_filter():
    h, q, r = H, 1e6, 0.01
    y = _sig(500)
    K = B.kalman_ca_gain(h, q, r)
    F, _, _ = B._ca_model(h, q)
    x = np.array([y[0], 0.0, 0.0])
    x = np.linalg.solve(F, x)  # so that the first prediction lands on (y0, 0, 0)
    ref = []
    for yk in y:
        x = F @ x
        x = x + K * (yk - x[0])
        ref.append(x.copy())
    ref = np.array(ref)
    est = sihd.make("kalman_ca", h, q=q, r=r).process(y)
    np.testing.assert_allclose(est.x1, ref[:, 0], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(est.x2, ref[:, 1], rtol=1e-8, atol=1e-7)


def test_kalman_exact_on_quadratic():
    t = np.arange(3000) * H
    y = 1.0 + 2.0 * t - 5.0 * t**2
    est = sihd.make("kalman_ca", H, q=1e9, r=1.0).process(y)
    np.testing.assert_allclose(est.x2[-500:], 2.0 - 10.0 * t[-500:], rtol=0, atol=1e-6)


def _abg_reference(y, t, h, a, b, g):
    x, v, acc = y[0] - 0.0, 0.0, 0.0
    out = []
    for k, yk in enumerate(y):
        hk = h if k == 0 else t[k] - t[k - 1]
        xp = x + hk * v + 0.5 * hk * hk * acc
        vp = v + hk * acc
        r = yk - xp
        x = xp + a * r
        v = vp + b * r / hk
        acc = acc + 2 * g * r / hk**2
        out.append((x, v))
    return np.array(out)


def test_alpha_beta_matches_transcription_irregular():
    rng = np.random.default_rng(5)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 400))
    y = np.sin(7 * t) + 0.01 * rng.standard_normal(t.size)
    p = PARAMS["alpha_beta"]
    est = sihd.make("alpha_beta", H, **p).process(y, t)
    ref = _abg_reference(y, t, H, p["alpha"], p["beta"], p["gamma"])
    np.testing.assert_allclose(est.x1, ref[:, 0], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(est.x2, ref[:, 1], rtol=1e-9, atol=1e-9)


def test_zero():
    y = _sig()
    est = sihd.make("zero", H).process(y)
    np.testing.assert_array_equal(est.x1, y)
    assert not np.any(est.x2)


# ------------------------------------------------------------ validation
@pytest.mark.parametrize("name,kw,exc", [
    ("butterworth_highpass", {"cutoff": 600.0}, ValueError),      # above Nyquist (500 Hz)
    ("butterworth_highpass", {"cutoff": -1.0}, ValueError),
    ("butterworth_lowpass_difference", {"order": 0}, ValueError),
    ("butterworth_lowpass_difference", {"order": 2.5}, ValueError),
    ("savitzky_golay_causal", {"window": 5, "polyorder": 5}, ValueError),
    ("savitzky_golay_causal", {"window": 1}, ValueError),
    ("alpha_beta", {"alpha": 1.5, "beta": 1.5}, ValueError),      # 2 alpha + beta > 4: unstable
    ("alpha_beta", {"alpha": 0.0}, ValueError),
    ("kalman_ca", {"q": 0.0}, ValueError),
    ("zero", {"alpha": 1.0}, TypeError),
    ("backward_difference", {"cutoff": 1.0}, TypeError),
])
def test_validation(name, kw, exc):
    with pytest.raises(exc) as e:
        sihd.make(name, H, **kw)
    if exc is ValueError:
        assert any(k in str(e.value) for k in kw)


@pytest.mark.parametrize("name", ["butterworth_highpass", "butterworth_lowpass_difference",
                                  "savitzky_golay_causal", "kalman_ca"])
def test_irregular_rejected(name):
    d = sihd.make(name, H, **PARAMS[name])
    assert d.supports_irregular is False
    with pytest.raises(ValueError, match="regular"):
        d.process([0.0, 1.0, 2.0], t=[0.0, 1e-3, 3e-3])


# ------------------------------------------------------------ interface properties
@pytest.mark.parametrize("name", NAMES)
def test_streaming_equals_batch_and_state_resume(name):
    y = _sig(500, m=2)
    whole = sihd.make(name, H, **PARAMS[name]).process(y)
    d = sihd.make(name, H, **PARAMS[name])
    parts1, parts2 = [], []
    for a, b in ((0, 1), (1, 137), (137, 300)):
        e = d.process(y[a:b])
        parts1.append(e.x1)
        parts2.append(e.x2)
    state = json.loads(json.dumps(d.state))
    d2 = sihd.from_state(state)
    e = d2.process(y[300:])
    parts1.append(e.x1)
    parts2.append(e.x2)
    np.testing.assert_array_equal(np.concatenate(parts1), whole.x1)
    np.testing.assert_array_equal(np.concatenate(parts2), whole.x2)
    # one channel at a time gives the same as all channels
    for j in range(2):
        one = sihd.make(name, H, **PARAMS[name]).process(y[:, j])
        np.testing.assert_array_equal(one.x2, whole.x2[:, j])


@pytest.mark.parametrize("name", NAMES)
def test_step_equals_process(name):
    y = _sig(60)
    whole = sihd.make(name, H, **PARAMS[name]).process(y)
    d = sihd.make(name, H, **PARAMS[name])
    got = np.array([d.step(float(v)) for v in y])
    np.testing.assert_array_equal(got[:, 0], whole.x1)
    np.testing.assert_array_equal(got[:, 1], whole.x2)


@pytest.mark.parametrize("name", NAMES)
def test_nan_policy(name):
    y = _sig(200)
    y[50] = np.nan
    d = sihd.make(name, H, **PARAMS[name])
    d.process(y[:10])
    before = d.state
    with pytest.raises(ValueError, match="NaN"):
        d.process(y[10:])
    assert d.state == before  # an error leaves the state untouched
    bad = y.copy()
    bad[3] = np.inf
    with pytest.raises(ValueError, match="infinite"):
        sihd.make(name, H, nan_policy="predict", **PARAMS[name]).process(bad)
    dp = sihd.make(name, H, nan_policy="predict", **PARAMS[name])
    est = dp.process(y)
    assert np.all(np.isfinite(est.x1)) and np.all(np.isfinite(est.x2))
    # before the gap the estimates are those of the clean stream
    clean = sihd.make(name, H, **PARAMS[name]).process(y[:50])
    np.testing.assert_array_equal(est.x2[:50], clean.x2)
    # the NaN sample gives the prediction x1 + h*x2 (tracking filters, backward difference)
    if name == "backward_difference":
        assert est.x1[50] == clean.x1[-1] + H * clean.x2[-1]
        assert est.x2[50] == clean.x2[-1]
    if name in ("alpha_beta", "kalman_ca"):  # the model's prediction, no correction
        ref = sihd.make(name, H, **PARAMS[name])
        ref.process(y[:50])
        x, v, a = ref.state["internal"][0]
        assert est.x1[50] == pytest.approx(x + H * v + 0.5 * H * H * a, rel=1e-14)
        assert est.x2[50] == pytest.approx(v + H * a, rel=1e-14)
    # for the linear filters the NaN is replaced by that prediction
    if name in ("butterworth_highpass", "butterworth_lowpass_difference", "savitzky_golay_causal"):
        sub = y.copy()
        sub[50] = clean.x1[-1] + H * clean.x2[-1]
        ref = sihd.make(name, H, **PARAMS[name]).process(sub)
        np.testing.assert_allclose(est.x2, ref.x2, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("name", [n for n in NAMES if n != "zero"])
def test_reset_ramp_gives_slope_from_start(name):
    # started in the steady state of the ramp, every baseline but the high-pass (gain x/tan x)
    # estimates the ramp's slope from the first sample on
    v = 2.5
    y = 1.0 + v * np.arange(50) * H
    d = sihd.make(name, H, **PARAMS[name])
    d.reset(x1=1.0, x2=v)
    est = d.process(y)
    if name == "butterworth_highpass":
        x = math.pi * PARAMS[name]["cutoff"] * H
        np.testing.assert_allclose(est.x2, v * x / math.tan(x), rtol=1e-9)
    else:
        np.testing.assert_allclose(est.x2, v, rtol=1e-7)


@settings(max_examples=25, deadline=None)
@given(scale=st.floats(1e-3, 1e3), shift=st.floats(-1e3, 1e3),
       name=st.sampled_from(["butterworth_highpass", "butterworth_lowpass_difference", "savitzky_golay_causal",
                             "kalman_ca", "alpha_beta", "backward_difference"]))
def test_linear_equivariance(scale, shift, name):
    # every baseline is linear and translation-invariant in its derivative: x2(a*y + b) = a*x2(y)
    y = _sig(200)
    e1 = sihd.make(name, H, **PARAMS[name]).process(y).x2
    e2 = sihd.make(name, H, **PARAMS[name]).process(scale * y + shift).x2
    np.testing.assert_allclose(e2, scale * e1, rtol=1e-7, atol=1e-10 * (abs(shift) + scale) / H)
