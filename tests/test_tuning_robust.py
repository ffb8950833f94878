"""Tuning on real records: sample weights, edge exclusion, the Huber loss, amplitude-robust
objectives, and SIHD-2's search next to SIHD-1's optimum."""

import numpy as np
import pytest

import sihd
from sihd import metrics
from sihd.cli import main
from sihd.io import write_table
from sihd.tuning import SSEObjective, tune
from sihd.signals import testsignals
from sihd.tuning.objectives import (AmplitudeObjective, RecoveryObjective, edge_objectives, edge_samples, edge_weights,
                                    recovery_weights)

#: unit roundoff of float64 (one ulp of 1.0)
EPS = float(np.finfo(np.float64).eps)


def rc_square(tau_samples=5.0, noise=1e-3, seed=1, half_period=100, n=4000, h=1e-5):
    """An RC low-pass (time constant tau_samples*h) driven by a +-1 square wave: (y, h, dy/dt)."""
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    u = np.where((k // half_period) % 2 == 0, 1.0, -1.0)
    a = np.exp(-1.0 / tau_samples)
    v = np.zeros(n)
    for i in range(1, n):
        v[i] = a * v[i - 1] + (1 - a) * u[i - 1]
    dv = (u - v) / (tau_samples * h)
    return v + noise * rng.standard_normal(n), h, dv


def test_weighted_sse_is_the_mean_over_the_samples_kept():
    e = np.array([0.0, 0.0, 1.0, 3.0, 2.0, 5.0])
    r = np.zeros(6)
    w = np.array([1.0, 1.0, 1.0, 0.0, 1.0, 0.0])
    # squares and sums of small integers, then a halving: every operation is exact
    assert metrics.sse(e, r, 2, weights=w) == (1.0 + 4.0) / 2
    assert metrics.sse(e, r, 2, weights=np.ones(6)) == metrics.sse(e, r, 2)
    with pytest.raises(ValueError, match="weights"):
        metrics.sse(e, r, 2, weights=-w)


@pytest.mark.parametrize("method", ["sihd2", "butterworth_highpass"])
def test_weighted_objective_equals_weighted_sse_of_the_estimate(method):
    y, h, dv = rc_square()
    w = edge_weights(dv, 3)
    prm = {"sihd2": dict(alpha=0.8, mu=50.0, theta1=0.2, theta2=0.3), "butterworth_highpass": dict(cutoff=5e3)}[method]
    obj = SSEObjective(method, y, h, dv, weights=w[:, 0])
    est = sihd.make(method, h, **prm).process(y).x2
    # the same estimates; the objective sums the m = n/2 weighted squares of the scored half in its own
    # order: m - 1 partial sums rounded by half an ulp of at most the total on each side, 4 more ulps
    # for the weighting and the division (measured 3 eps)
    m = y.size - y.size // 2
    assert obj.score_params([prm])[0] == pytest.approx(metrics.sse(est, dv, weights=w[:, 0]), rel=(m + 4) * EPS, abs=0)
    assert obj.excluded == int(np.sum(w[y.size // 2:] == 0))


def test_edges_of_a_square_wave_are_found_and_a_smooth_reference_has_none():
    y, h, dv = rc_square(half_period=100, n=4000)
    w = edge_weights(dv, 3)
    # 39 jumps (between samples 100j - 1 and 100j), 3 samples on each side of each; the record's first
    # step (the largest of the decay the record starts in) is not one
    assert int(np.sum(w == 0)) == 39 * 6
    assert np.all(w[97:103] == 0) and w[96, 0] == 1 and w[103, 0] == 1 and np.all(w[:97] == 1)
    assert [k.tolist() for k in edge_samples(dv)] == [list(range(100, 4000, 100))]
    # window 0: the first sample after each jump only
    assert np.flatnonzero(edge_weights(dv, 0)[:, 0] == 0).tolist() == list(range(100, 4000, 100))
    t = np.arange(5000) * 1e-3
    noisy_cos = np.cos(7 * t) + 1e-3 * np.random.default_rng(0).standard_normal(t.size)
    assert np.all(edge_weights(noisy_cos, 3) == 1)


def _bench_rc_square(h, duration):
    """The bench's square-wave RC record and the first sample after each switch of its source.

    The source switches half-way between samples ``j P/2 - 1`` and ``j P/2`` (P, the period in samples,
    from the generator's 10 Hz rounded to an even count): those are the true edges.
    """
    s = testsignals.rc_square(h, duration=duration, noise_std=0.05)
    period = int(round(1.0 / (s.config["frequency"] * h)))
    return s, np.arange(period // 2, s.y.size, period // 2)


@pytest.mark.parametrize("spec", [dict(h=2e-4, duration=0.5), dict(h=1e-3, duration=0.4), dict(h=1e-5, duration=0.5)],
                         ids=["full", "quick", "h=1e-5"])
@pytest.mark.parametrize("variant", ["exact", "noisy", "quantized"])
@pytest.mark.parametrize("window", [1, 7, 13])
def test_exclusions_of_the_bench_rc_square_are_at_its_switches(spec, variant, window):
    """Every excluded sample is within W samples of a switching instant, and every switch is excluded.

    On the exact reference, with noise of 1 % of a jump on it, and quantized to 1 % of a jump (whose
    steps of one level must not count as jumps)."""
    s, switches = _bench_rc_square(**spec)
    ref = s.reference
    jump = 2.0 * s.config["amplitude"] / (s.config["R"] * s.config["C"])
    if variant == "noisy":
        ref = ref + 0.01 * jump * np.random.default_rng(7).standard_normal(ref.size)
    elif variant == "quantized":
        ref = np.round(ref / (0.01 * jump)) * (0.01 * jump)
    assert switches.size >= 7
    assert edge_samples(ref)[0].tolist() == switches.tolist()
    w = edge_weights(ref, window)[:, 0]
    out = np.flatnonzero(w == 0)
    # the switch is at k - 1/2: the W samples before it and the W after it, nothing else
    dist = np.min(np.abs(out[:, None] - (switches[None, :] - 0.5)), axis=1)
    assert out.size == 2 * window * switches.size and np.all(dist <= window)
    for k in switches:
        assert np.all(w[k - window: k + window] == 0)


def test_first_step_quantized_and_piecewise_constant_references():
    # a piecewise-constant reference: every step is a jump (its smallest step is its range)
    sq = np.repeat([0.0, 2.0, 0.0, 2.0, 0.0], 50)
    assert edge_samples(sq)[0].tolist() == [50, 100, 150, 200]
    # a smooth reference quantized to 1/4096 of its range: its steps of one level are not jumps
    t = np.arange(20000) * 1e-4
    q = 2.0 / 4096
    assert edge_samples(np.round(np.sin(2 * np.pi * t) / q) * q)[0].size == 0
    # a record that starts in a decay: its first step is the largest of the run, and not a jump
    dec = 50.0 * np.exp(-np.arange(300) / 10.0)
    assert edge_samples(dec)[0].size == 0
    # records are independent
    both = edge_samples(np.column_stack([sq, np.zeros(250)]))
    assert both[0].tolist() == [50, 100, 150, 200] and both[1].size == 0


def test_recovery_samples_follow_each_window_and_stay_out_of_the_next():
    ref = np.repeat([0.0, 1.0, 0.0], [40, 10, 40])  # jumps before samples 40 and 50
    w = recovery_weights(ref, 3)[:, 0]
    # after the jump at 40: samples 43..48 (3 to 8 after it), but 47 is in the next jump's window (47..52)
    # after the jump at 50: samples 53..58
    assert np.flatnonzero(w).tolist() == [43, 44, 45, 46, 53, 54, 55, 56, 57, 58]
    assert np.all(recovery_weights(ref, 0) == 0)


def test_tune_reports_what_was_excluded():
    y, h, dv = rc_square()
    r = tune("sihd1", y, h, reference=dv, start=2000, scoring=dict(exclude_edges=3),
             options=dict(maxiter=10, popsize=6))
    # the jumps at 2100..3900, 6 samples each, and the 3 scored samples of the one at 2000 (1997..2002)
    assert r.excluded == 19 * 6 + 3
    assert r.excluded_fraction == r.excluded / 2000  # one division of the same integers
    assert any(note.startswith("exclude_edges: 20 edge(s) of the reference, 3 sample(s) left out on each side; "
                               "RMS error ") for note in r.notes)
    w = np.ones_like(y)
    w[3000:3100] = 0.0
    r2 = tune("sihd1", y, h, reference=dv, weights=w, options=dict(maxiter=10, popsize=6))
    assert r2.excluded == 100


def test_a_reference_without_edges_tunes_as_the_plain_sse():
    h = 1e-3
    t = np.arange(3000) * h
    y = np.sin(5 * t) + 1e-3 * np.random.default_rng(2).standard_normal(t.size)
    ref = 5 * np.cos(5 * t)
    opts = dict(maxiter=8, popsize=5)
    plain = tune("sihd2", y, h, reference=ref, options=opts)
    masked = tune("sihd2", y, h, reference=ref, scoring=dict(exclude_edges=5), options=opts)
    assert masked.params == plain.params and masked.score == plain.score and masked.excluded == 0
    assert masked.notes[-1] == "exclude_edges: no edge found in the scored part of the reference, nothing left out"


def test_recovery_objective_scores_an_unrecovered_candidate_above_the_plain_optimum():
    y, h, dv = rc_square(tau_samples=20.0, noise=5e-3, half_period=400, n=8000)
    base = SSEObjective("sihd2", y, h, dv, 0)
    masked, recovery, edges = edge_objectives(base, 7)
    assert edges == 19
    plain = {"alpha": 0.8, "mu": 40.0, "theta1": 0.2, "theta2": 0.3}
    obj = RecoveryObjective(masked, recovery, plain)
    X = obj.space.to_natural(np.random.default_rng(3).uniform(
        [b[0] for b in obj.space.internal_bounds()], [b[1] for b in obj.space.internal_bounds()], (60, 4)))
    X = np.vstack([obj.space.to_natural(obj.internal_row()[None, :]), X])
    s, r, f = masked.score_population(X), recovery.score_population(X), obj.score_population(X)
    s0, r0 = obj.plain_score, obj.plain_recovery
    assert f[0] == s0 and r[0] == r0  # the plain point, as the optimizer scores its row: the limits themselves
    ok = r <= r0
    assert ok.sum() >= 2 and (~ok).sum() >= 2  # both kinds compared
    assert np.array_equal(f[ok], s[ok])  # a recovered candidate: the SSE outside the windows, unchanged
    # one that has not recovered: 2 max(S, S0) (1 + (R - R0)/R0), above S0 and above every recovered one
    # whose SSE outside the windows is at most S0's double (three roundings: 2 ulps of margin each)
    want = 2.0 * np.maximum(s[~ok], s0) * (1.0 + (r[~ok] - r0) / r0)
    assert f[~ok] == pytest.approx(want, rel=6 * EPS, abs=0)
    assert np.all(f[~ok] > 2.0 * s0)


@pytest.mark.parametrize("method", ["sihd1", "sihd2"])
@pytest.mark.parametrize("window", [7, 13])
def test_excluded_edges_hide_no_transient(method, window):
    """Tuned with the edges left out, the estimate has recovered after each window at least as well as
    the plain tuning's, and is at least as accurate outside the windows."""
    s, switches = _bench_rc_square(h=2e-4, duration=0.5)
    opts = dict(maxiter=15, popsize=6)
    plain = tune(method, s.y, s.h, reference=s.reference, options=opts)
    masked = tune(method, s.y, s.h, reference=s.reference, scoring=dict(exclude_edges=window), options=opts)
    band = np.concatenate([np.arange(k + window, k + 3 * window) for k in switches])
    keep = edge_weights(s.reference, window)[:, 0]
    err = {}
    for name, r in (("plain", plain), ("masked", masked)):
        e = sihd.make(method, s.h, **r.params).process(s.y).x2 - s.reference
        err[name] = (float(np.mean(e[band] ** 2)), metrics.sse(e + s.reference, s.reference, 0, weights=keep))
    # the bound is checked on the optimizer's own rows (a log-scaled parameter through its logarithm and
    # back): the figures of the rebuilt parameters may differ from them by a few ulps of each square summed
    m = band.size
    assert err["masked"][0] <= err["plain"][0] * (1 + (m + 8) * EPS)
    assert err["masked"][1] <= err["plain"][1] * (1 + (s.y.size + 8) * EPS)


def test_excluding_edges_tunes_for_accuracy_between_them():
    y, h, dv = rc_square(tau_samples=20.0, noise=5e-3, half_period=400, n=8000)
    keep = edge_weights(dv, 10)
    plain = tune("sihd2", y, h, reference=dv, options=dict(maxiter=30))
    masked = tune("sihd2", y, h, reference=dv, scoring=dict(exclude_edges=10), options=dict(maxiter=30))
    err = {}
    for name, r in (("plain", plain), ("masked", masked)):
        est = sihd.make("sihd2", h, **r.params).process(y).x2
        err[name] = metrics.sse(est, dv, weights=keep[:, 0])
    assert err["masked"] < err["plain"]


def test_huber_loss_resists_outliers_of_the_reference():
    h = 1e-3
    t = np.arange(6000) * h
    y = np.sin(2 * np.pi * 3 * t) + 2e-3 * np.random.default_rng(3).standard_normal(t.size)
    ref = 2 * np.pi * 3 * np.cos(2 * np.pi * 3 * t)
    bad = ref.copy()
    rng = np.random.default_rng(4)
    bad[rng.choice(t.size, 60, replace=False)] += rng.choice([-1, 1], 60) * 2000.0  # spikes of the reference
    r_sse = tune("sihd2", y, h, reference=bad, options=dict(maxiter=30))
    r_hub = tune("sihd2", y, h, reference=bad, scoring=dict(loss="huber"), options=dict(maxiter=30))
    assert r_hub.loss == "huber" and r_hub.huber_delta > 0
    true_err = {k: metrics.sse(sihd.make("sihd2", h, **r.params).process(y).x2, ref)
                for k, r in (("sse", r_sse), ("huber", r_hub))}
    assert true_err["huber"] <= true_err["sse"]
    with pytest.raises(ValueError, match="loss"):
        tune("sihd2", y, h, reference=ref, scoring=dict(loss="l1"))
    with pytest.raises(ValueError, match=r"^scoring= \(loss='huber'\) needs reference= and no objective= "
                                         r"\(no reference= was given\): it changes the SSE against the reference$"):
        tune("sihd2", y, h, scoring=dict(loss="huber"))
    with pytest.raises(ValueError, match=r"^weights= and scoring= \(exclude_edges=3, amplitudes=\(1.0, 2.0\)\) need "
                                         r"reference= and no objective= \(no reference= was given\)"):
        tune("sihd2", y, h, weights=np.ones_like(y), scoring=dict(exclude_edges=3, amplitudes=[1, 2]))
    with pytest.raises(ValueError, match=r"^weights= needs reference= and no objective= \(objective= was given\)"):
        tune("sihd2", None, h, weights=np.ones_like(y), objective=SSEObjective("sihd2", y, h, ref))


def test_amplitude_objective_is_the_mean_of_the_normalized_scaled_sse():
    y, h, dv = rc_square(noise=1e-2)
    base = SSEObjective("sihd2", y, h, dv)
    obj = AmplitudeObjective(base, (0.5, 1.0, 2.0))
    prm = dict(alpha=0.7, mu=30.0, theta1=0.1, theta2=0.2)
    d = sihd.make("sihd2", h, **prm)
    want = np.mean([metrics.sse(d.process(a * y).x2, a * dv) / a**2 for a in (0.5, 1.0, 2.0)])
    # each SSE is a sum of m = n/2 squares accumulated in its own order ((m + 4) eps, as above); the
    # amplitudes are powers of two (the scalings are exact) and the mean of three adds 2 roundings
    # (measured 0.5 eps)
    rtol = (y.size - y.size // 2 + 8) * EPS
    assert obj.score_params([prm])[0] == pytest.approx(want, rel=rtol, abs=0)
    X = np.array([[0.7, 30.0, 0.1, 0.2]])
    assert obj.score_population(X)[0] == pytest.approx(want, rel=rtol, abs=0)
    r = tune("sihd2", y, h, reference=dv, scoring=dict(amplitudes=(0.5, 1, 2)), options=dict(maxiter=10, popsize=6))
    assert r.amplitudes == (0.5, 1.0, 2.0)


@pytest.mark.parametrize("noise", [1e-3, 1e-2])
def test_sihd2_is_not_worse_than_sihd1_at_five_samples_per_time_constant(noise):
    """SIHD-2 nearly contains SIHD-1: tuned on the same record its SSE is at most 1.01 times SIHD-1's."""
    y, h, dv = rc_square(tau_samples=5.0, noise=noise)
    s1 = tune("sihd1", y, h, reference=dv).score
    s2 = tune("sihd2", y, h, reference=dv).score
    # a tuned figure, not rounding: SIHD-2 contains SIHD-1 only where N2 saturates (the mapping
    # below), and each search ends near, not at, its optimum; 1% allows for both
    assert s2 <= 1.01 * s1


def test_sihd1_to_sihd2_mapping_gives_the_same_x2_correction_where_n2_saturates():
    h = 1e-4
    p1 = dict(alpha=0.8, mu=200.0, theta1=0.3, lambda1=1e6, lambda2=1e6)
    p2 = sihd.SIHD2.from_nested(p1, h)
    # (1 + 0.8)/2 and the literal 0.9 are each rounded once (halving is exact): within an ulp
    assert p2["alpha"] == pytest.approx(0.9, rel=EPS, abs=0)
    # (lambda2/lambda1)*mu1*(1-theta1) == h*lambda2*mu2**2, mu2 = sqrt(mu1*(1-theta1)/(lambda1*h)):
    # 1-theta1, the products, the division and the square (counting the root's rounding twice) make
    # about 8 half-ulps between the sides; 8 eps is a margin of two (measured: equal)
    assert p1["mu"] * (1 - p1["theta1"]) == pytest.approx(h * 1e6 * p2["mu"] ** 2, rel=8 * EPS, abs=0)
    assert p2["theta1"] == p1["theta1"] and p2["theta2"] == 0.0


def test_cli_tune_exclude_edges_weight_column_and_huber(tmp_path, capsys):
    y, h, dv = rc_square()
    w = np.ones_like(y)
    w[3000:3050] = 0.0
    src = str(tmp_path / "rc.csv")
    write_table(src, {"y": y, "dy": dv, "w": w})
    out = str(tmp_path / "p.toml")
    rc = main(["tune", src, "--column", "y", "--reference", "dy", "--h", str(h), "--method", "sihd1", "-o", out,
               "--exclude-edges", "3", "--weight-column", "w", "--loss", "huber", "--maxiter", "8", "--popsize", "5"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "excluded: " in text and "Huber threshold delta" in text
    assert "3 samples around each edge" in text and "'w'" in text
    assert main(["tune", src, "--column", "y", "--h", str(h), "--method", "sihd1", "-o", str(tmp_path / "q.toml"),
                 "--exclude-edges", "3"]) == 2
    assert "need --reference" in capsys.readouterr().err
    assert main(["tune", src, "--column", "y", "--reference", "dy", "--h", str(h), "--method", "sihd1",
                 "-o", str(tmp_path / "q.toml"), "--exclude-edges", "-1"]) == 2
