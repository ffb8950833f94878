"""Baselines against independent references, and the shared interface."""

import json
import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal as sps

import sihd
from sihd import baselines as B

H = 1e-3
#: the double's epsilon (2**-52): the tolerances below are multiples of it and of the compared scale
EPS = float(np.finfo(np.float64).eps)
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
    np.testing.assert_array_equal(est.x2[1:], np.diff(y) / H)  # the same two roundings


def test_backward_difference_irregular():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5e-3, 2e-3, 300))
    y = t**2
    est = sihd.make("backward_difference", H).process(y, t)
    np.testing.assert_array_equal(est.x2[1:], np.diff(y) / np.diff(t))  # the same three roundings


@pytest.mark.parametrize("window,polyorder", [(2, 1), (9, 2), (31, 3), (12, 4)])
def test_savgol_matches_savgol_coeffs(window, polyorder):
    y = _sig(400)
    est = sihd.make("savitzky_golay_causal", H, window=window, polyorder=polyorder).process(y)
    c0 = sps.savgol_coeffs(window, polyorder, deriv=0, pos=window - 1, use="dot")
    c1 = sps.savgol_coeffs(window, polyorder, deriv=1, delta=H, pos=window - 1, use="dot")
    # scipy fits on the raw powers of the offsets, sihd on Legendre polynomials (QR): the two sets of
    # coefficients differ by scipy's rounding, which grows with the conditioning of its fit, and so
    # is a measured figure: the worst is 1.6e4 ulps of |c|.|seg| (window 31, order 3; 14 to 4e3 in
    # the other cases), the bound 1e6 ulps of that scale (2.2e-10 of it)
    for k in range(window - 1, y.size, 7):
        seg = y[k - window + 1:k + 1]
        assert abs(est.x1[k] - c0 @ seg) <= 1e6 * EPS * (np.abs(c0) @ np.abs(seg))
        assert abs(est.x2[k] - c1 @ seg) <= 1e6 * EPS * (np.abs(c1) @ np.abs(seg))


def test_savgol_exact_on_polynomials_and_ramp_start():
    t = np.arange(200) * H
    y = 2.0 - 3.0 * t + 40.0 * t**2
    d = sihd.make("savitzky_golay_causal", H, window=15, polyorder=2)
    d.reset(x1=2.0, x2=-3.0)  # the window starts filled with the ramp 2 - 3 t
    est = d.process(y)
    # exact but for the rounding of the dot product: an ulp of max|y| times the coefficients'
    # sum of magnitudes (0.63 of it measured); 4 ulps
    c1 = sps.savgol_coeffs(15, 2, deriv=1, delta=H, pos=14, use="dot")
    tol = 4 * EPS * np.max(np.abs(y)) * np.sum(np.abs(c1))
    assert np.max(np.abs(est.x2[15:] - (-3.0 + 80.0 * t[15:]))) <= tol
    assert abs(est.x2[0] + 3.0) <= tol


def test_butterworth_highpass_matches_lfilter():
    y = _sig(800)
    b, a = sps.butter(1, 100.0, btype="high", fs=1 / H)
    ref, _ = sps.lfilter(b, a, y, zi=sps.lfilter_zi(b, a) * y[0])
    est = sihd.make("butterworth_highpass", H).process(y)
    # a first-order recursion with a pole of 0.5: each step rounds an ulp of its operands, which
    # the pole sums to about two; bit for bit here (measured), 4 ulps of the scale
    # 2 pi fc max|y| (x2) and of max|y| (x1, the complement, formed otherwise: 1.3 ulps measured)
    assert np.max(np.abs(est.x2 - 2 * np.pi * 100.0 * ref)) <= 4 * EPS * 2 * np.pi * 100.0 * np.max(np.abs(y))
    # x1 is the complementary first-order low-pass
    bl, al = sps.butter(1, 100.0, btype="low", fs=1 / H)
    lp, _ = sps.lfilter(bl, al, y, zi=sps.lfilter_zi(bl, al) * y[0])
    assert np.max(np.abs(est.x1 - lp)) <= 4 * EPS * np.max(np.abs(y))


def test_butterworth_highpass_ramp_gain():
    # prewarped bilinear design: on a ramp of slope v the scaled output settles on v*x/tan(x), x = pi*fc*h
    h, fc, v = 2e-3, 100.0, 3.0
    y = v * np.arange(400) * h
    est = sihd.make("butterworth_highpass", h, cutoff=fc).process(y)
    x = math.pi * fc * h
    # settled (the pole (1 - tan x)/(1 + tan x) = 0.16 has decayed after 400 steps): the rounding
    # of the output, ulps of max|y|/h (0.32 measured); 4 ulps
    assert abs(est.x2[-1] - v * x / math.tan(x)) <= 4 * EPS * np.max(np.abs(y)) / h


def test_butterworth_lowpass_difference_matches_sosfilt():
    y = _sig(800)
    sos = sps.butter(3, 55.0, btype="low", fs=1 / H, output="sos")
    lp, _ = sps.sosfilt(sos, y, zi=sps.sosfilt_zi(sos) * y[0])
    est = sihd.make("butterworth_lowpass_difference", H, order=3, cutoff=55.0).process(y)
    # sihd's sections have unit DC gain, scipy's carry the gain in the first: the same filter with
    # other roundings, summed by the stable poles; 6.2 ulps of max|y| measured
    # for x1 and 2.7 of max|y|/H for the difference; 32 and 16 ulps
    scale = np.max(np.abs(y))
    assert np.max(np.abs(est.x1 - lp)) <= 32 * EPS * scale
    assert np.max(np.abs(est.x2[1:] - np.diff(lp) / H)) <= 16 * EPS * scale / H
    assert abs(est.x2[0]) <= 4 * EPS * scale / H  # started in the steady state of y[0]


@pytest.mark.parametrize("order", [1, 2, 4, 7])
def test_ramp_steady_state(order):
    b, a = sps.butter(order, 0.07)
    c, v = 1.5, -0.25
    zi, C, V = B.ramp_steady_state(b, a, c, v)
    n = np.arange(300)
    out, _ = sps.lfilter(b, a, c + v * n, zi=zi)
    # lfilter's direct form rounds an ulp of its operands per step, and the poles (up to order 7 near
    # 1 at a cutoff of 0.07) carry the roundings a long way: a measured figure, 0.9, 5.4, 555 and
    # 5.3e5 ulps of max|C + V n| for orders 1, 2, 4, 7; bound 4e6 ulps (about 1e-9 of it)
    assert np.max(np.abs(out - (C + V * n))) <= 4e6 * EPS * np.max(np.abs(C + V * n))
    zi0, C0, V0 = B.ramp_steady_state(b, a, c, 0.0)
    # the same steady state without slope (bit for bit measured); 4 ulps
    assert np.max(np.abs(zi0 - sps.lfilter_zi(b, a) * c)) <= 4 * EPS * np.max(np.abs(zi0))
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
    F, H_, Q = B.design.ca_model(h, q)
    # the iteration has converged to its fixed point; the two solutions differ by their roundings,
    # 3 ulps measured; 16 ulps of each gain
    ref = _riccati_iterated(F, H_, Q, np.array([[r]]))
    assert np.all(np.abs(K - ref) <= 16 * EPS * np.abs(ref))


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
    # the Riccati solution against the closed form (whose subtractions cancel, by up to a factor
    # 47 at lam = 10), a measured figure: 42 ulps at most (lam = 0.01); 256 ulps
    assert abs(K[0] - alpha) <= 256 * EPS * alpha
    assert abs(K[1] * h - beta) <= 256 * EPS * beta


def test_kalman_process_matches_matrix_filter():
    h, q, r = H, 1e6, 0.01
    y = _sig(500)
    K = B.kalman_ca_gain(h, q, r)
    F, _, _ = B.design.ca_model(h, q)
    x = np.array([y[0], 0.0, 0.0])
    x = np.linalg.solve(F, x)  # so that the first prediction lands on (y0, 0, 0)
    ref = []
    for yk in y:
        x = F @ x
        x = x + K * (yk - x[0])
        ref.append(x.copy())
    ref = np.array(ref)
    est = sihd.make("kalman_ca", h, q=q, r=r).process(y)
    # the same filter with the prediction unrolled: each step rounds an ulp of y's scale in x1 (and
    # of y's scale over h in x2), which the filter's stable poles sum: 1.1 and 0.1 ulps measured; 8
    scale = np.max(np.abs(y))
    assert np.max(np.abs(est.x1 - ref[:, 0])) <= 8 * EPS * scale
    assert np.max(np.abs(est.x2 - ref[:, 1])) <= 8 * EPS * scale / h


def test_kalman_exact_on_quadratic():
    t = np.arange(3000) * H
    y = 1.0 + 2.0 * t - 5.0 * t**2
    est = sihd.make("kalman_ca", H, q=1e9, r=1.0).process(y)
    # the transient has decayed: the rounding of the innovation over H remains (0.58 ulp of
    # max|y|/H measured); 8 ulps
    assert np.max(np.abs(est.x2[-500:] - (2.0 - 10.0 * t[-500:]))) <= 8 * EPS * np.max(np.abs(y)) / H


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
    # as the Kalman filter above, with each step's own period: 0.98 ulp of max|y| (x1) and 0.2 of
    # max|y| over the shortest period (x2) measured; 8 ulps
    scale = np.max(np.abs(y))
    assert np.max(np.abs(est.x1 - ref[:, 0])) <= 8 * EPS * scale
    assert np.max(np.abs(est.x2 - ref[:, 1])) <= 8 * EPS * scale / np.diff(t).min()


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
    ("butterworth_lowpass_difference", {"order": 2.5}, TypeError),   # an integer parameter takes integers only
    ("butterworth_lowpass_difference", {"order": 2.0}, TypeError),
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
        # the prediction formed in the same order (bit for bit measured); 4 ulps of its terms
        assert abs(est.x1[50] - (x + H * v + 0.5 * H * H * a)) <= 4 * EPS * (abs(x) + H * abs(v) + H * H * abs(a))
        assert abs(est.x2[50] - (v + H * a)) <= 4 * EPS * (abs(v) + H * abs(a))
    # for the linear filters the NaN is replaced by that prediction
    if name in ("butterworth_highpass", "butterworth_lowpass_difference", "savitzky_golay_causal"):
        sub = y.copy()
        sub[50] = clean.x1[-1] + H * clean.x2[-1]
        ref = sihd.make(name, H, **PARAMS[name]).process(sub)
        # the substituted sample rounds as the prediction does (bit for bit measured); 4 ulps of
        # the derivative's scale max|y|/H
        assert np.max(np.abs(est.x2 - ref.x2)) <= 4 * EPS * np.nanmax(np.abs(y)) / H


@pytest.mark.parametrize("name", [n for n in NAMES if n != "zero"])
def test_reset_ramp_gives_slope_from_start(name):
    # started in the steady state of the ramp, every baseline but the high-pass (gain x/tan x)
    # estimates the ramp's slope from the first sample on
    v = 2.5
    y = 1.0 + v * np.arange(50) * H
    d = sihd.make(name, H, **PARAMS[name])
    d.reset(x1=1.0, x2=v)
    est = d.process(y)
    ref = v
    if name == "butterworth_highpass":
        x = math.pi * PARAMS[name]["cutoff"] * H
        ref = v * x / math.tan(x)
    # exact but for rounding: the derivative is formed from differences of samples of size max|y|,
    # so each rounding (of the ramp's samples, of the filter's sums) is an ulp of max|y|/H, which
    # the stable poles sum: 1.6 ulps measured at most (the low-pass difference; 0.3 to 0.7 for
    # the others); 8 ulps
    assert np.max(np.abs(est.x2 - ref)) <= 8 * EPS * np.max(np.abs(y)) / H


@settings(max_examples=25, deadline=None)
@given(scale=st.floats(1e-3, 1e3), shift=st.floats(-1e3, 1e3),
       name=st.sampled_from(["butterworth_highpass", "butterworth_lowpass_difference", "savitzky_golay_causal",
                             "kalman_ca", "alpha_beta", "backward_difference"]))
def test_linear_equivariance(scale, shift, name):
    # every baseline is linear and translation-invariant in its derivative: x2(a*y + b) = a*x2(y)
    y = _sig(200)
    e1 = sihd.make(name, H, **PARAMS[name]).process(y).x2
    e2 = sihd.make(name, H, **PARAMS[name]).process(scale * y + shift).x2
    # equal but for rounding: that of scale*y + shift and of each run's filter (e1's scaled by
    # scale), each an ulp of the derivative's scale (scale*max|y| + |shift|)/H summed by the stable
    # poles; 4.1 ulps of it measured at most over 1575 draws of (scale, shift) across the drawn
    # ranges (the low-pass difference; 1.2 at most for the others); 16 ulps
    tol = 16 * EPS * (scale * np.max(np.abs(y)) + abs(shift)) / H
    np.testing.assert_allclose(e2, scale * e1, rtol=0, atol=tol)


# ------------------------------------------------------------ numerical limits of the parameters
def _legendre_window(w, p, h, seed):
    """A polynomial of degree p over a window of w samples (a Legendre series in the scaled time),
    with its exact value and derivative (unit/s) at the newest sample."""
    rng = np.random.default_rng(seed)
    c = rng.standard_normal(p + 1)
    s = (2.0 * np.arange(w) - (w - 1)) / (w - 1)  # oldest at -1, newest at +1
    k = np.arange(p + 1)
    y = 3.0 + np.polynomial.legendre.legval(s, c)
    # P_k(1) = 1 and P_k'(1) = k(k+1)/2; ds/dt = 2/((w-1)h)
    return y, 3.0 + c.sum(), 2.0 / ((w - 1) * h) * np.sum(c * k * (k + 1) / 2.0)


def _savgol_last(d, y):
    """Estimates at the newest sample of y (len = window): the window's history is set through the state."""
    d.process(y[:1])
    state = d.state
    state["internal"] = [[0.0, 0.0] + y[:-1].tolist()]
    est = sihd.from_state(state).process(y[-1:])
    return est.x1[0], est.x2[0]


def _savgol_tolerances(d, mags):
    """Bounds on the rounding of the fit's value (unit) and slope (unit/s) over a window whose
    samples' magnitudes are ``mags`` (oldest first), in ulps of the dot products' scales
    ``|b0|.|y|`` and ``|b1|.|y|/h``.

    The value's taps sum to 1 and carry their own rounding (from the QR fit, and that of the data,
    which they reproduce): a measured figure, at most 0.75 w ulps for a window of w samples (w =
    1001, degree 60; 1.6e3 ulps at w = 10001), bound 4 w ulps (eight times the worst case of the
    sum's own w roundings, w/2 ulps). The slope's taps sum to 0 and cancel the taps' and the
    data's smooth errors: what remains is the random walk of the sum's w roundings, at most
    0.25 sqrt(w) ulps measured (w = 10001; 0.2 sqrt(w) at w = 100001), bound 4 sqrt(w) ulps.
    """
    w = d._b0.size
    a = np.asarray(mags, dtype=np.float64)[::-1]  # b[i] multiplies y(k - i)
    return (4 * w * EPS * (np.abs(d._b0) @ a),
            4 * math.sqrt(w) * EPS * (np.abs(d._b1) @ a) / d.h)


@pytest.mark.parametrize("window,polyorder", [
    (2, 1), (5, 4), (20, 19), (30, 9), (30, 12), (30, 24), (101, 6), (101, 45), (201, 61), (1001, 121),
    (2001, 160), (10001, 281),
    pytest.param(100001, 303, marks=pytest.mark.slow),  # 12 s: the exhaustive run only
])
def test_savgol_reproduces_polynomials_up_to_polyorder(window, polyorder):
    # the fit is done on abscissae scaled to [-1, 1] (Legendre basis, QR): polynomials of degree <= polyorder
    # come out exact to rounding, value and slope, up to the largest accepted degree of big windows
    h = 1e-2
    for seed, degree in ((0, polyorder), (1, max(1, polyorder // 2))):
        y, val, der = _legendre_window(window, degree, h, seed)
        d = sihd.make("savitzky_golay_causal", h, window=window, polyorder=polyorder)
        x1, x2 = _savgol_last(d, y)
        tol1, tol2 = _savgol_tolerances(d, np.abs(y))
        assert abs(x1 - val) <= tol1
        assert abs(x2 - der) <= tol2
    # a ramp (the probe's case: window=30, polyorder=12 gave the value -4.2e-8 instead of 1.99, slope -2.6e-6)
    d = sihd.make("savitzky_golay_causal", h, window=window, polyorder=polyorder)
    d.reset(x1=1.0, x2=2.5)
    ramp = 1.0 + 2.5 * np.arange(5) * h
    est = d.process(ramp)
    # the windows hold the ramp continued backwards (down to 1 - 2.5 (w - 1) h) and its first
    # samples: bounded by the largest magnitude of either in every slot (4.7 and 0.35 ulps of
    # those scales measured at most)
    biggest = max(abs(1.0 - 2.5 * (window - 1) * h), np.max(np.abs(ramp)))
    tol1, tol2 = _savgol_tolerances(d, np.full(window, biggest))
    assert np.max(np.abs(est.x1 - ramp)) <= tol1
    assert np.max(np.abs(est.x2 - 2.5)) <= tol2


def test_savgol_probe_ramp():
    y = 1 + np.arange(100) * 1e-2
    d = sihd.make("savitzky_golay_causal", 1e-2, window=30, polyorder=12)
    est = d.process(y)
    tol1, tol2 = _savgol_tolerances(d, np.abs(y[-30:]))  # the last window, past the start's transient
    assert abs(est.x1[-1] - 1.99) <= tol1
    assert abs(est.x2[-1] - 1.0) <= tol2


@pytest.mark.parametrize("window,polyorder,top", [(30, 25, 24), (200, 100, 61), (2000, 1500, 160), (21, 20, 19)])
def test_savgol_rejects_degrees_float64_cannot_fit(window, polyorder, top):
    with pytest.raises(ValueError) as e:
        sihd.make("savitzky_golay_causal", 1e-2, window=window, polyorder=polyorder)
    msg = str(e.value)
    assert f"polyorder={polyorder}" in msg and f"window={window}" in msg
    assert f"1 <= polyorder <= {top}" in msg


def test_savgol_max_polyorder_matches_docstring_and_constructor():
    S = B.SavitzkyGolayCausal
    assert [S.max_polyorder(w) for w in range(2, 21)] == list(range(1, 20))
    lines = [ln.split() for ln in S.__doc__.splitlines()]
    windows = next(ln[1:] for ln in lines if ln[:1] == ["window"] and "".join(ln[1:]).isdigit())
    tops = next(ln[1:] for ln in lines if ln[:1] == ["max"] and "".join(ln[1:]).isdigit())
    assert len(windows) == len(tops) == 8
    for w, top in zip(windows, tops):
        assert S.max_polyorder(int(w)) == int(top)
    for w in (21, 30, 64, 333):
        top = S.max_polyorder(w)
        sihd.make("savitzky_golay_causal", 1e-3, window=w, polyorder=top)
        with pytest.raises(ValueError, match=f"polyorder={top + 1} is out of range for window={w}"):
            sihd.make("savitzky_golay_causal", 1e-3, window=w, polyorder=top + 1)
    with pytest.raises(ValueError, match="window=1 is out of range"):
        S.max_polyorder(1)


@pytest.mark.parametrize("h", [1e-200, 1e-160, 1e160, 1e200])
@pytest.mark.parametrize("name", ["alpha_beta", "kalman_ca"])
def test_trackers_reject_periods_float64_cannot_square(name, h):
    # h**2 underflowed (ZeroDivisionError) or overflowed (NaN, then an OverflowError on a zero input)
    pattern = re.escape(f"h={h!r} is out of range: ") + r".* needs h in \[1e-150, 1e\+150\] s"
    with pytest.raises(ValueError, match=pattern):
        sihd.make(name, h)


@pytest.mark.parametrize("name,h,kw", [
    ("alpha_beta", 1e-150, {}), ("alpha_beta", 1e150, {}),
    ("kalman_ca", 1e100, {}),  # raised OverflowError (34, 'Numerical result out of range') from h**5
    ("kalman_ca", 1e150, {}), ("kalman_ca", 1e-60, {"q": 1e300, "r": 1e-100}),
])
def test_trackers_at_extreme_periods_track_a_ramp(name, h, kw):
    v = 3.0
    y = v * h * np.arange(200)
    d = sihd.make(name, h, **kw)
    est = d.process(y)
    assert np.all(np.isfinite(est.x2))
    # started at rest, the transient has decayed far below rounding after 200 steps (the
    # alpha-beta's default poles have modulus sqrt(1 - alpha) = 0.71, the Kalman gain at these
    # ratios is its r -> 0 limit, poles of modulus 0.43 at most): what remains is the rounding of
    # differences of samples of size max|y|, ulps of max|y|/h (2.2 measured at most, Kalman at
    # h = 1e100, for the transient as for the reset start); 8 ulps
    tol = 8 * EPS * np.max(np.abs(y)) / h
    assert abs(est.x2[-1] - v) <= tol
    d.reset(x1=0.0, x2=v)
    assert np.max(np.abs(d.process(y).x2 - v)) <= tol


def test_alpha_beta_rejects_irregular_steps_out_of_range():
    d = sihd.make("alpha_beta", 1e-3)
    with pytest.raises(ValueError, match=r"step t\[1\] - t\[0\] = 5e-324 - 0.0 = 5e-324 s is out of range: "
                                         r"AlphaBeta needs every step in \[1e-150, 1e\+150\] s"):
        d.process(np.zeros(3), t=[0.0, 5e-324, 1e-3])
    d.process([0.0], t=[0.0])
    before = d.state
    with pytest.raises(ValueError, match=r"t\[0\] - \(the last timestamp already processed\) = 1e-200 - 0.0"):
        d.process([0.0], t=[1e-200])
    with pytest.raises(ValueError, match=r"t\[1\] - t\[0\] = 1e\+300 - 2.0 = 1e\+300 s is out of range"):
        d.process([0.0, 0.0], t=[2.0, 1e300])
    assert d.state == before  # an error leaves the state untouched


def test_kalman_rejects_ratio_too_small_for_float64():
    # q*h**5/r = 1e-65: the gain K0 would be about 2e-11
    with pytest.raises(ValueError, match=r"q\*h\*\*5/r = 1e-65 is out of range for h=0.001, q=1e-50, r=1.0: "
                                         r".*must be >= 1e-60"):
        sihd.make("kalman_ca", 1e-3, q=1e-50, r=1.0)
    with pytest.raises(ValueError, match=r"q\*h\*\*5/r = 10\*\*-900.0 is out of range for h=1e-150, q=1.0"):
        B.kalman_ca_gain(1e-150, 1.0, 1e150)
    with pytest.raises(ValueError, match="q=-1.0 is out of range"):
        B.kalman_ca_gain(1.0, -1.0, 1.0)


@pytest.mark.parametrize("ratio", [1e-60, 1e-54, 1e-48])
def test_kalman_gain_small_ratio_against_asymptotics(ratio):
    # for q*h^5/r -> 0 the gains (K0, K1*h, K2*h^2) tend to (2 w, 2 w^2, w^3) (1 - w) with
    # w = (q*h^5/r)^(1/6); scipy's Schur solver was off by 2e-3 at 1e-50 and failed below
    h = 1e-2
    K = B.kalman_ca_gain(h, ratio / h**5, 1.0)
    w = ratio ** (1.0 / 6.0)
    ref = np.array([2 * w, 2 * w * w, w**3]) * (1.0 - w)
    # the next term of the expansion is about 0.7 w^2 relative (measured from ratios of 1e-36 to
    # 1e-30, where it dominates; 1e-16 at most here, below an ulp); the rest is the solver's
    # rounding, a measured figure: 133 ulps of each gain at most (ratio 1e-48; 24 at 1e-60);
    # bound w^2 + 512 ulps
    np.testing.assert_allclose(K * np.array([1.0, h, h * h]), ref, rtol=w * w + 512 * EPS, atol=0)
    d = sihd.make("kalman_ca", h, q=ratio / h**5, r=1.0)
    d.reset(x1=1.0, x2=2.0)
    y = 1.0 + 2.0 * h * np.arange(50)
    # started on the ramp: the rounding of differences of samples, ulps of max|y|/h (exact,
    # measured); 8 ulps
    assert np.max(np.abs(d.process(y).x2 - 2.0)) <= 8 * EPS * np.max(np.abs(y)) / h


@pytest.mark.parametrize("q", [1e25, 1e40, 1e100, 1e300])
def test_kalman_gain_large_ratio_against_iterated_riccati(q):
    # above q*h^5/r = 1e30 the gain is its r -> 0 limit (scipy's solver was off by a factor 400 at 1e40)
    ref_q = 1e20  # there the gain equals the limit to rounding, and the plain recursion converges
    F, H_, Q = B.design.ca_model(1.0, ref_q)
    ref = _riccati_iterated(F, H_, Q, np.array([[1.0]]), n=200)
    # at 1e20 the gain's departure from the limit (about 50/(q h^5/r) relative, measured from 1e12
    # to 1e16) is far below an ulp, so the two solutions differ by their roundings: 9.3 ulps of
    # each gain measured at most; 32 ulps
    tol = 32 * EPS * np.abs(ref)
    assert np.all(np.abs(B.kalman_ca_gain(1.0, q, 1.0) - ref) <= tol)
    assert np.all(np.abs(B.kalman_ca_gain(1e-3, q, 1e-15) * np.array([1.0, 1e-3, 1e-6]) - ref) <= tol)


@pytest.mark.parametrize("name,h,cutoff", [
    ("butterworth_highpass", 1e-2, 1e-15),               # constructed, then LinAlgError: Singular matrix
    ("butterworth_highpass", 1e-308, 100.0),
    ("butterworth_highpass", 1e-2, 5e-324),              # scipy's message did not name cutoff
    ("butterworth_highpass", 1e-2, 50.0 - 1e-9),         # within 1e-9/h of Nyquist
    ("butterworth_lowpass_difference", 1e-2, 1e-15),
    ("butterworth_lowpass_difference", 1e-2, 5e-4),      # cutoff*h = 5e-6 < 1e-5: a DC gain off by 1e-6
    ("butterworth_lowpass_difference", 1e-3, 499.99999),  # order 2 within 1e-5/h of Nyquist: unstable poles
])
def test_butterworth_rejects_cutoffs_float64_cannot_realize(name, h, cutoff):
    with pytest.raises(ValueError) as e:
        sihd.make(name, h, cutoff=cutoff)
    msg = str(e.value)
    assert msg.startswith(f"cutoff={cutoff!r} Hz is out of range for h={h!r} s")
    assert "cutoff*h" in msg and "Nyquist" in msg


@pytest.mark.parametrize("order", [1, 2, 8])
@pytest.mark.parametrize("where", ["low", "high"])
def test_butterworth_at_the_margins_is_accurate(order, where):
    h = 1e-3
    margin = 1e-9 if order == 1 else 1e-5
    x = margin if where == "low" else 0.5 - margin
    c, v = 2.0, 3.0
    lp = sihd.make("butterworth_lowpass_difference", h, order=order, cutoff=x / h)
    est = lp.process(np.full(300, c))
    # at the margins the coefficients' rounding is amplified by the poles' closeness to z = 1 or
    # -1 (eps/x per pole): the steady state the filter starts from is off by up to the accuracy the
    # design states there, about 1e-7 relative, and a pole near 1 keeps that error for the 300
    # samples. A measured figure: 4.7e-8 of c at most (order 8 at the low margin; 0 at order 1,
    # 300 ulps of c at the Nyquist side); bound the stated 1e-7
    np.testing.assert_allclose(est.x1, c, rtol=1e-7, atol=0)
    # x2*h is a difference of successive x1: their roundings (and the slow drift of the starting
    # error), 599 ulps of c measured at most (order 8 at the Nyquist side, where the pole near -1
    # keeps the roundings' alternating part); 4096 ulps
    assert np.max(np.abs(est.x2)) * h <= 4096 * EPS * c
    lp.reset(x1=c, x2=v)
    # the ramp's steady state carries the same stated accuracy: 4.8e-8 of v measured at most
    # (order 8, low margin); bound 1e-7
    np.testing.assert_allclose(lp.process(c + v * h * np.arange(300)).x2, v, rtol=1e-7, atol=0)
    if order == 1:
        hp = sihd.make("butterworth_highpass", h, cutoff=x / h)
        hp.reset(x1=c, x2=v)
        g = math.pi * x / math.tan(math.pi * x)
        # the same for the high-pass, relative to its settled output v*g: 1.7e-8 measured at the low
        # margin, 3.2e-12 at the Nyquist side (where v*g = 1.5e-8); bound the stated 1e-7
        np.testing.assert_allclose(hp.process(c + v * h * np.arange(300)).x2, v * g, rtol=1e-7, atol=0)


def test_butterworth_lowpass_difference_keeps_tiny_signals():
    # scipy's sections carry the whole gain (~(pi*cutoff*h)^8 = 1e-28) in the first one: a signal of 1e-290
    # fell in the subnormal range there and its derivative came out wrong; sections now have unit DC gain
    h, v = 1e-3, 2e-290
    d = sihd.make("butterworth_lowpass_difference", h, order=8, cutoff=0.1)
    d.reset(x1=1e-290, x2=v)
    est = d.process(1e-290 + v * h * np.arange(400))
    # as accurate as a unit-size signal: the started steady state's error at cutoff*h = 1e-4 and
    # order 8, 1.46e-10 of v measured (1.47e-10 for c = 1, v = 2); 1e-9
    np.testing.assert_allclose(est.x2, v, rtol=1e-9, atol=0)
    bl = sps.butter(8, 2 * 0.1 * h, output="sos")
    n_sec = 0
    for sec in d._sos:
        # a low-pass section's numerator is g*(1, 2, 1), all of one sign, so each of its sums
        # rounds once relative to itself: the rescaling (two fsums, a quotient, three products)
        # and this check (two fsums and a quotient) are about 9 half-ulp roundings of 1 (0
        # measured); 8 ulps
        assert abs(math.fsum(sec[:3]) / math.fsum(sec[3:]) - 1.0) <= 8 * EPS
        n_sec += 1
    assert n_sec == 4  # order 8: four second-order sections
    assert np.array_equal(d._sos[:, 3:], bl[:, 3:])


@pytest.mark.parametrize("name", [n for n in NAMES if n != "zero"])
def test_initial_ramp_overflow_is_an_overflow_error_not_a_warning(name):
    import warnings

    d = sihd.make(name, 1e10, **{k: v for k, v in PARAMS[name].items() if k != "cutoff"},
                  **({"cutoff": 1e-12} if "cutoff" in PARAMS[name] else {}))
    d.reset(x1=0.0, x2=1e300)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(OverflowError, match="overflowed at sample 0"):
            d.process(np.zeros(4))


# ------------------------------------------------------------ the recursive baselines as kernel steps
TRACKERS = ("backward_difference", "alpha_beta", "kalman_ca", "zero")


@pytest.mark.parametrize("name", TRACKERS)
def test_recursive_baselines_are_kernel_steps_tuned_through_process(name):
    from sihd.kernels import trackers as KT

    cls = sihd.get_method(name)
    want = {"backward_difference": KT.BACKWARD_DIFFERENCE, "zero": KT.ZERO}.get(name, KT.ALPHA_BETA_GAMMA)
    assert cls.kernel is want and sihd.kernels.registered(cls.kernel) is want
    assert not cls.kernel.prior  # the state holds the estimates at the current sample
    # the tuner builds each candidate (the constructor's checks) and scores it by process()
    assert cls.tune_by_kernel is False
    d = sihd.make(name, H, **PARAMS[name])
    assert len(d.consts) == cls.kernel.nconst and d.consts["h"] == H


def test_tracker_constants_are_the_gains_at_the_period():
    d = sihd.make("alpha_beta", 0.3, alpha=0.4, beta=0.08, gamma=0.004)
    assert d.consts == {"h": 0.3, "alpha": 0.4, "beta_h": 0.08 / 0.3, "gamma_h2": 2.0 * 0.004 / (0.3 * 0.3)}
    k = sihd.make("kalman_ca", 0.3, q=2.0, r=0.5)
    g = B.design.kalman_ca_unit_gain(0.3, 2.0, 0.5)
    assert k.consts == {"h": 0.3, "alpha": g[0], "beta_h": g[1] / 0.3, "gamma_h2": 2.0 * (g[2] / 2.0) / (0.3 * 0.3)}
    np.testing.assert_array_equal(k.gain, B.kalman_ca_gain(0.3, 2.0, 0.5))
    rows = B.KalmanCA.kernel_rows({"q": np.array([2.0, 30.0]), "r": 0.5}, 2, h=0.3)
    assert rows[0].tolist() == [g[0], g[1], g[2] / 2.0] and rows.shape == (2, 3)
    with pytest.raises(TypeError, match="needs the period h"):
        B.KalmanCA.kernel_rows({"q": 2.0}, 1)


@pytest.mark.parametrize("name", TRACKERS)
def test_recursive_baselines_channels_interleaved_equal_one_at_a_time(name):
    # five channels: one group of four interleaved (two-state steps) and one alone
    y = _sig(400, m=5, seed=4)
    y[[17, 90], 2] = np.nan
    d = sihd.make(name, H, nan_policy="predict", **PARAMS[name])
    x = d.process(y).x
    for j in range(5):
        one = sihd.make(name, H, nan_policy="predict", **PARAMS[name]).process(y[:, j]).x
        assert np.array_equal(x[:, j], one)


@pytest.mark.parametrize("name", TRACKERS)
def test_recursive_baselines_step_is_the_specialized_kernel_step(name):
    y = _sig(50)
    d = sihd.make(name, H, **PARAMS[name])
    got = [d.step(float(v)) for v in y]
    assert "step" in vars(d)  # the one-sample path made from the kernel's step source
    want = sihd.make(name, H, **PARAMS[name]).process(y).x
    assert np.array_equal(np.array(got), want)
