"""The RC circuit and scope models, the Butterworth baseline and the recording loader."""

import math

import numpy as np
import pytest

from sihd.errors import InputError
from sihd.signals import rc
from sihd.experiments.reproduce.baseline import butterworth_coefficients, butterworth_derivative
from sihd.signals.recording import MIN_SAMPLES, load_rc_recording

#: unit roundoff of float64 (one ulp of 1.0)
EPS = float(np.finfo(np.float64).eps)


# ------------------------------------------------------------------ circuit
@pytest.mark.parametrize("h", [2e-4, 2e-3, 7e-3])
def test_closed_form_matches_exact_discretization(h):
    n = int(round(1.0 / h))
    t = np.arange(n) * h
    v_c, _, _ = rc.rc_response(t)
    v_d = rc.rc_response_discrete(n, h)
    # rounding only: each of the n steps z <- Phi z adds a few roundings of |z| (about the
    # amplitude), and the rounding of expm's Phi is applied once more at every step, so the
    # difference grows linearly in n. Measured: 0.17..0.76*n*eps*A; 4*(n + 4)*eps*A is a margin
    # of five over the worst (the 4 extra: the closed form's own roundings).
    assert np.max(np.abs(v_c - v_d)) <= 4 * (n + 4) * EPS * rc.AMPLITUDE_DEFAULT


@pytest.mark.parametrize("R,C,omega,A", [(100.0, 100e-6, 64.71, 5.0), (1e3, 1e-6, 2000.0, -2.0), (10.0, 1e-3, 3.0, 1.0)])
def test_closed_form_solves_the_ode_from_rest(R, C, omega, A):
    tau = R * C
    t = np.linspace(0.0, 5 * tau + 2 * math.pi / omega, 301)
    v_c, v_r, d = rc.rc_response(t, R, C, omega, A)
    # from rest: at t = 0 the closed form is g*(0 - wt*1 + wt*1), exactly 0
    assert v_c[0] == 0.0
    # v_r = v_in - v_c, and (39) dv_c/dt = v_r/(RC): the same operations, so the same bits
    np.testing.assert_array_equal(v_r, A * np.sin(omega * t) - v_c)
    np.testing.assert_array_equal(d, v_r / tau)
    # the returned derivative is the derivative of v_c (central differences, O(dt^2) error)
    dt = 1e-6 * min(tau, 1 / omega)
    vp, _, _ = rc.rc_response(t + dt, R, C, omega, A)
    vm, _, _ = rc.rc_response(t + 3 * dt, R, C, omega, A)
    # derivative at t + 2dt by central difference of t+dt and t+3dt
    _, _, d2 = rc.rc_response(t + 2 * dt, R, C, omega, A)
    # The truncation error dt**2/6*|v'''| is below 1e-12*|A|/tau; rounding dominates. The terms
    # of v_c are at most g*(1 + 2*wt), and the shifted times carry a rounding of up to eps*t,
    # which moves v_c by |dv_c/dt|*eps*t: each evaluation is off by about
    # 2*eps*(g*(1 + 2*wt) + t_max*max|d|), the difference of two over 2dt by that over dt.
    # Measured: 0.3..0.9e-9*|A|/tau; 8 instead of 2 is a margin of four (20 over the worst).
    wt = omega * tau
    g = abs(A) / (1 + wt * wt)
    atol = 8 * EPS * (g * (1 + 2 * wt) + t[-1] * np.max(np.abs(d))) / dt
    np.testing.assert_allclose((vm - vp) / (2 * dt), d2, rtol=0, atol=atol)


def test_steady_state_amplitude_and_phase():
    R, C, w, A = 100.0, 100e-6, 64.71, 5.0
    wt = w * R * C
    t = np.linspace(1.0, 1.0 + 2 * math.pi / w, 20001)  # transient exp(-100 s^-1 * 1 s) is gone
    v_c, _, _ = rc.rc_response(t, R, C, w, A)
    # the grid of one period in 20000 steps misses the crest by at most half a step, a phase of
    # pi/20000, which lowers the sampled maximum by at most (pi/20000)**2/2 = 1.2e-8 relative;
    # the rest is a few roundings (measured -1.4e-9)
    peak = A / math.sqrt(1 + wt * wt)
    assert peak * (1 - (math.pi / 20000) ** 2 / 2 - 16 * EPS) <= np.max(v_c) <= peak * (1 + 16 * EPS)


# -------------------------------------------------------------------- scope
def test_scope_noise_statistics():
    n = 200_000
    rng = np.random.default_rng(123)
    x = np.zeros(n)
    y = rc.scope(x, rng, noise_std=0.05)
    s = 0.05
    # statistical bounds, not rounding: five standard errors of each estimate (a correct
    # generator exceeds one with probability 6e-7); the seed makes the draw fixed
    assert abs(np.mean(y)) < 5 * s / math.sqrt(n)
    assert abs(np.std(y) - s) < 5 * s / math.sqrt(2 * n)
    r1 = np.corrcoef(y[:-1], y[1:])[0, 1]
    assert abs(r1) < 5 / math.sqrt(n)  # white
    # Gaussian: fourth standardized moment 3 (its std is sqrt(96/n))
    k = np.mean((y / np.std(y)) ** 4)
    assert abs(k - 3.0) < 5 * math.sqrt(96 / n)


def test_channels_independent_and_seeded():
    a = rc.rc_experiment(2e-4, seed=7)
    b = rc.rc_experiment(2e-4, seed=7)
    c = rc.rc_experiment(2e-4, seed=8)
    np.testing.assert_array_equal(a.v_c, b.v_c)
    np.testing.assert_array_equal(a.v_r, b.v_r)
    assert not np.array_equal(a.v_c, c.v_c)
    nc = a.v_c - a.v_c_true
    nr = a.v_r - a.v_r_true
    n = nc.size
    # five standard errors of a correlation of independent series (statistical, seeded)
    assert abs(np.corrcoef(nc, nr)[0, 1]) < 5 / math.sqrt(n)
    # (39), computed with the same operations: the same bits
    np.testing.assert_array_equal(a.reference, a.v_r / (a.R * a.C))
    np.testing.assert_array_equal(a.reference_true, a.v_r_true / (a.R * a.C))
    assert a.t.size == 5000 and a.t[1] == 2e-4  # t = k*h: exact at k = 1


def test_quantization_on_grid_and_within_half_step():
    rng = np.random.default_rng(0)
    x = np.linspace(-6.0, 6.0, 10001)
    y = rc.scope(x, rng, noise_std=0.0, bits=8, full_scale=5.0)
    q = 10.0 / 255
    levels = (y + 5.0) / q
    # y = k*q - 5 and back: three roundings of values up to 10 (k*q, -5, +5), half an ulp of 10
    # each, divided by q, and the division's half ulp of 255; twice that sum (measured 128*eps)
    ulp10 = float(np.spacing(10.0))
    np.testing.assert_allclose(levels, np.round(levels), rtol=0, atol=2 * (1.5 * ulp10 / q + 0.5 * np.spacing(255.0)))
    inside = np.abs(x) <= 5.0
    # within half a step, up to the four roundings (half an ulp of 10 each) of x -> level -> y
    assert np.max(np.abs(y[inside] - x[inside])) <= q / 2 + 2 * ulp10
    # the extreme levels 255*q - 5 and 0*q - 5, up to two roundings of values up to 10
    assert abs(np.max(y) - 5.0) <= ulp10 and abs(np.min(y) + 5.0) <= ulp10
    assert len(np.unique(np.round(levels))) == 256


def test_hum_is_a_sinusoid_of_given_amplitude():
    rng = np.random.default_rng(1)
    t = np.arange(10000) * 1e-4
    y = rc.scope(np.zeros_like(t), rng, noise_std=0.0, t=t, hum_amplitude=0.3, hum_frequency=50.0, hum_phase=0.5)
    # the same expression in the same order as scope's: the same bits
    np.testing.assert_array_equal(y, 0.3 * np.sin(2 * math.pi * 50 * t + 0.5))
    with pytest.raises(ValueError, match="t is required"):
        rc.scope(np.zeros(3), rng, hum_amplitude=0.1)


def test_bad_parameters_named():
    with pytest.raises(ValueError, match="noise_std"):
        rc.rc_experiment(1e-3, noise_std=-1)
    with pytest.raises(ValueError, match="R="):
        rc.rc_response([0.0], R=0.0)
    with pytest.raises(ValueError, match="full_scale"):
        rc.rc_experiment(1e-3, bits=8)


# --------------------------------------------------------------- Butterworth
@pytest.mark.parametrize("h,fc", [(2e-4, 100.0), (2e-3, 100.0), (1e-3, 7.5)])
def test_butterworth_matches_bilinear_design_and_scipy(h, fc):
    from scipy.signal import butter

    b, a = butterworth_coefficients(h, fc)
    bs, as_ = butter(1, fc, "high", fs=1 / h)
    # the baseline is designed by scipy.signal.butter too; the cutoff may reach it normalized
    # another way (2*fc*h against fc with fs=1/h): a rounding or two of tan's argument, which tan
    # passes on about unchanged at these small arguments; 4 eps (measured: equal bits)
    np.testing.assert_allclose(b, bs, rtol=4 * EPS, atol=0)
    np.testing.assert_allclose(a, as_, rtol=4 * EPS, atol=0)
    # the first-order bilinear high-pass with prewarped cutoff, written by hand: tan, 1+K, K-1
    # and the division, half an ulp each on either side; 8 eps is a margin of two (measured 0.5)
    K = math.tan(math.pi * fc * h)
    np.testing.assert_allclose(b, [1 / (1 + K), -1 / (1 + K)], rtol=8 * EPS, atol=0)
    np.testing.assert_allclose(a, [1.0, (K - 1) / (1 + K)], rtol=8 * EPS, atol=0)


def test_butterworth_derivative_is_causal_and_exact_on_a_ramp():
    h = 1e-4
    t = np.arange(20000) * h
    y = 3.0 * t
    d = butterworth_derivative(y, h)
    # steady state on a ramp: slope * x / tan(x), x = pi*fc*h (the bilinear transform's prewarping)
    x = math.pi * 100.0 * h
    # The transient (pole p = (1-K)/(1+K) = 0.94, after 20000 samples) is gone; what is left
    # is rounding. The filter sees the differences y[k] - y[k-1] = 3h, each off by up to one ulp
    # of max|y| = 6; its steady-state gain passes a constant input error through unchanged, so
    # the relative error is at most spacing(6)/(3h) = 3e-12 (measured 6e-13); twice that.
    assert d[-1] == pytest.approx(3.0 * x / math.tan(x), rel=2 * np.spacing(y.max()) / (3.0 * h), abs=0)
    y2 = y.copy()
    y2[500:] += 1.0
    d2 = butterworth_derivative(y2, h)
    np.testing.assert_array_equal(d[:500], d2[:500])  # causal
    with pytest.raises(ValueError, match="Nyquist"):
        butterworth_derivative(y, h, cutoff=6000.0)


# -------------------------------------------------------------- recordings
def _write_csv(path, t, vc, vr, header="t,v_c,v_r"):
    with open(path, "w") as fh:
        fh.write(header + "\n")
        for a, b, c in zip(t, vc, vr):
            fh.write(f"{float(a)!r},{float(b)!r},{float(c)!r}\n")


def test_load_recording_csv_and_npz(tmp_path):
    rec = rc.rc_experiment(2e-3, seed=3)
    p = tmp_path / "rec.csv"
    _write_csv(p, rec.t + 5.0, rec.v_c, rec.v_r)
    got = load_rc_recording(p, R=100.0, C=100e-6)
    np.testing.assert_array_equal(got.v_c, rec.v_c)
    # the CSV holds repr()s (exact round trip) and the loader computes v_r/(R*C) as the model
    np.testing.assert_array_equal(got.reference, rec.reference)
    # h is the median step of the shifted times t + 5 in [5, 7): each step off by up to one
    # ulp of 7 (two rounded times), 4.4e-13 of h; twice that (measured: exact)
    assert got.h == pytest.approx(2e-3, rel=2 * np.spacing(7.0) / 2e-3, abs=0) and got.t[0] == 0.0
    q = tmp_path / "rec.npz"
    np.savez(q, t=rec.t, v_c=rec.v_c, v_r=rec.v_r)
    got2 = load_rc_recording(q)
    np.testing.assert_array_equal(got2.v_r, rec.v_r)


@pytest.mark.parametrize(
    "mutate,pattern",
    [
        (lambda t, c, r: (t.__setitem__(300, t[299]), (t, c, r))[1], r"line 302 \(sample 300\), column 't'.*increasing"),
        (lambda t, c, r: (t.__setitem__(300, t[300] + 0.5 * (t[1] - t[0])), (t, c, r))[1], r"line 302 \(sample 300\), column 't'.*irregular"),
        (lambda t, c, r: (t[:100], c[:100], r[:100]), rf"100 rows, need at least {MIN_SAMPLES}"),
    ],
)
def test_malformed_recordings_name_row_and_column(tmp_path, mutate, pattern):
    rec = rc.rc_experiment(2e-3, seed=0)
    t, c, r = mutate(rec.t.copy(), rec.v_c.copy(), rec.v_r.copy())
    p = tmp_path / "bad.csv"
    _write_csv(p, t, c, r)
    with pytest.raises(InputError, match=pattern):
        load_rc_recording(p)


def test_malformed_npz_nonfinite_and_missing_column(tmp_path):
    rec = rc.rc_experiment(2e-3, seed=0)
    vc = rec.v_c.copy()
    vc[42] = np.nan
    p = tmp_path / "bad.npz"
    np.savez(p, t=rec.t, v_c=vc, v_r=rec.v_r)
    with pytest.raises(InputError, match=r"row 43 \(sample 42\), column 'v_c': non-finite"):
        load_rc_recording(p)
    q = tmp_path / "nocol.npz"
    np.savez(q, t=rec.t, v_c=rec.v_c)
    with pytest.raises(InputError, match="v_r"):
        load_rc_recording(q)
    s = tmp_path / "text.csv"
    _write_csv(s, rec.t, rec.v_c, rec.v_r)
    lines = s.read_text().splitlines()
    lines[10] = lines[10].replace(",", ",abc", 1)
    s.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"line 11, column 2 \('v_c'\)"):
        load_rc_recording(s)


def test_agrees_with_the_benchmark_baseline_on_the_scored_half():
    """The benchmark's ButterworthHighpass (sihd.baselines) starts from steady state instead of
    zero; past the transient both are the same filter, so the scored SSE is the same."""
    import sihd

    rec = rc.rc_experiment(2e-4, seed=0)
    mine = butterworth_derivative(rec.v_c, rec.h)
    theirs = sihd.make("butterworth_highpass", rec.h).process(rec.v_c).x2
    i0 = rec.t.size // 2
    # Past 2500 samples the initial states' difference has decayed as p**2500 = 1e-136
    # (p = 0.88, the filter's pole): only rounding is left, a few roundings of max|x2| per step,
    # kept for about 1/(1 - p) = 8.5 steps, at most 34 eps; 64 eps (measured: equal bits).
    np.testing.assert_allclose(mine[i0:], theirs[i0:], rtol=0, atol=64 * EPS * np.max(np.abs(mine)))
