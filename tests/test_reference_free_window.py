"""Reference-free tuning with the criterion's window and the method chosen from the data."""

import numpy as np
import pytest

import sihd
from sihd import metrics
from sihd.cli import main
from sihd.io import write_table
from sihd.signals.rc import rc_experiment
from sihd.tuning import TuneResult, choose_window, tune, tune_reference_free
from sihd.tuning import DEOptions, default_tuning
from sihd.tuning.reference_free import REFERENCE_FREE_METHODS, REFERENCE_FREE_OPTIONS, reference_free_options


def oversampled(n=60_000, h=1e-4, noise=1e-3):
    t = np.arange(n) * h
    y = np.sin(2 * np.pi * t) + noise * np.random.default_rng(0).standard_normal(n)
    return y, h, 2 * np.pi * np.cos(2 * np.pi * t)


def test_window_is_short_on_a_fast_signal_and_long_on_an_oversampled_one():
    e = rc_experiment(2e-3, seed=0)
    assert choose_window(e.v_c, 2e-3) == 10
    y, h, _ = oversampled()
    assert choose_window(y, h) >= 160
    # too short a record for a longer window: the default
    assert choose_window(y[:150], h) == 10
    with pytest.raises(ValueError, match="finite"):
        choose_window(np.array([0.0, np.nan] * 100), h)


@pytest.mark.parametrize("n", [10, 11, 97, 400, 4000, 10_007])
def test_the_window_choices_convolution_is_fftconvolves_bit_for_bit(n):
    """choose_window convolves with scipy.fft alone; its values are those of scipy.signal.fftconvolve."""
    from scipy.signal import fftconvolve

    from sihd.tuning import criteria
    from sihd.tuning.reference_free import _convolve_valid

    a = np.random.default_rng(n).standard_normal(n) * 37.0
    compared = 0
    for W in (10, 13, 20, 160, 640):  # the windows it is given are >= criteria.WINDOW_DEFAULT (10)
        if W > n:
            continue
        w = criteria.proxy_weights(W, 3)[::-1]
        got, want = _convolve_valid(a, w), fftconvolve(a, w, mode="valid")
        assert got.shape == want.shape == (n - W + 1,)
        np.testing.assert_array_equal(got, want)
        compared += 1
    assert compared >= (1 if n < 13 else 2)


def test_reference_free_on_an_oversampled_sine_is_close_to_reference_tuning():
    y, h, ref = oversampled()
    r_ref = tune("sihd2", y, h, reference=ref, start=y.size // 2, options=dict(maxiter=40, popsize=12))
    r = tune_reference_free(y, h, "sihd2")
    assert isinstance(r, TuneResult) and r.method == "sihd2" and r.window >= 160 and r.elapsed > 0
    true = {k: metrics.sse(sihd.make("sihd2", h, **x.params).process(y).x2, ref) for k, x in (("ref", r_ref), ("rf", r))}
    assert true["rf"] <= 1.5 * true["ref"]


def test_reference_free_chooses_the_method_of_least_criterion():
    e = rc_experiment(2e-3, seed=0)
    r = tune_reference_free(e.v_c, 2e-3, options=dict(maxiter=6, popsize=5))
    assert r.method in REFERENCE_FREE_METHODS and r.window == 10
    scores = {}
    for m in REFERENCE_FREE_METHODS:
        scores[m] = tune_reference_free(e.v_c, 2e-3, m, options=dict(maxiter=6, popsize=5)).score
    assert r.score == min(scores.values())
    assert any(n.startswith("criterion window") for n in r.notes)
    with pytest.raises(ValueError, match="method="):
        tune_reference_free(e.v_c, 2e-3, fixed={"alpha": 0.8})


def test_cli_tune_without_reference_says_which_window(tmp_path, capsys):
    y, h, _ = oversampled(n=20_000)
    src = str(tmp_path / "s.csv")
    write_table(src, {"y": y})
    assert main(["tune", src, "--column", "y", "--h", str(h), "--method", "sihd1", "-o", str(tmp_path / "p.toml"),
                 "--maxiter", "4", "--popsize", "4"]) == 0
    out = capsys.readouterr().out
    assert "criterion window " in out and "(chosen from the signal)" in out
    assert main(["tune", src, "--column", "y", "--h", str(h), "--method", "sihd1", "-o", str(tmp_path / "q.toml"),
                 "--maxiter", "4", "--popsize", "4", "--window", "12"]) == 0
    out = capsys.readouterr().out
    assert "criterion window 12 samples" in out and "chosen" not in out


def test_reference_free_leaves_out_the_kinks_of_a_square_wave_response():
    from test_tuning_robust import rc_square

    y, h, dv = rc_square(tau_samples=20.0, noise=2e-3, half_period=400, n=8000)
    r = tune_reference_free(y, h, "sihd2", window=10, options=dict(maxiter=15, popsize=6))
    # the slope of the RC voltage jumps at samples 401, 801, ... (the input switches at 400, 800, ...): one kink
    # found at each, within the detector's 2 samples (sihd.tuning.kinks.KINK_MERGE), and nowhere else
    from sihd.tuning.kinks import KINK_MERGE, find_kinks

    n, m = 8000, 8000 - 10
    marks = np.flatnonzero(find_kinks(y))
    true = np.arange(401, n, 400)
    assert marks.size == true.size == 19 and np.all(np.abs(marks - true) <= KINK_MERGE)
    # 10 + 5 samples before each kink and the kink are left out (the 5 after it are scored with rising weights:
    # the kinks are 400 samples apart), counted over the scored samples n // 10 .. n - window - 1
    out = np.zeros(n, dtype=bool)
    for k in marks:
        out[k - 15: k + 1] = True
    assert r.excluded == int(out[n // 10: m].sum())
    assert r.excluded_fraction == r.excluded / (m - n // 10)  # one division of the same integers
    r0 = tune_reference_free(y, h, "sihd2", window=10, options=dict(maxiter=15, popsize=6), exclude_edges=None)
    assert r0.excluded == 0
    # scored between the edges, the estimate tuned without them is the better one there
    from sihd.tuning.objectives import edge_weights

    keep = edge_weights(dv, 5)[:, 0]
    err = {k: metrics.sse(sihd.make("sihd2", h, **x.params).process(y).x2, dv, weights=keep) for k, x in
           (("masked", r), ("plain", r0))}
    assert err["masked"] < err["plain"]
    # a smooth signal has no kink
    ys, hs, _ = oversampled(n=20_000)
    assert tune_reference_free(ys, hs, "sihd1", window=10, options=dict(maxiter=3, popsize=4)).excluded == 0


def test_tune_without_reference_is_the_default_tuning_of_sihd_differentiate():
    """sihd.tune(method, y, h) takes the path of default_tuning (sihd differentiate without parameters): the same
    window chosen from the signal, the same search, the same parameters."""
    h = 1e-3
    t = np.arange(400) * h
    y = np.sin(2 * np.pi * 2 * t) + 0.02 * np.random.default_rng(1).standard_normal(t.size)
    r = tune("sihd2", y, h)
    method, params, info = default_tuning("sihd2", y, h)
    assert method == r.method == "sihd2"
    assert params == r.params
    assert f"window {r.window} samples chosen from the signal" in info["criterion"]
    assert info["score"] == r.score


def test_tune_without_reference_leaves_out_the_kinks_as_tune_reference_free():
    from test_tuning_robust import rc_square

    y, h, _ = rc_square(tau_samples=20.0, noise=2e-3, half_period=400, n=4000)
    opts = dict(maxiter=4, popsize=4)
    a = tune("sihd2", y, h, options=opts)
    b = tune_reference_free(y, h, "sihd2", options=opts)
    assert a.excluded > 0 and a.excluded == b.excluded and a.window == b.window == choose_window(y, h)
    assert a.params == b.params and a.score == b.score and a.start == b.start == y.size // 10


def test_reference_free_options():
    assert reference_free_options(None) is REFERENCE_FREE_OPTIONS
    assert (REFERENCE_FREE_OPTIONS.maxiter, REFERENCE_FREE_OPTIONS.popsize, REFERENCE_FREE_OPTIONS.seed) == (40, 12, 0)
    # a dict replaces fields of the reference-free search, an instance is taken as it is
    assert reference_free_options({"seed": 3}) == DEOptions(maxiter=40, popsize=12, seed=3)
    o = DEOptions(maxiter=2)
    assert reference_free_options(o) is o
    with pytest.raises(TypeError, match=r"options has unknown key\(s\) \['maxiters'\]"):
        tune_reference_free(np.zeros(200), 1e-3, "sihd2", options={"maxiters": 3})
    with pytest.raises(TypeError, match=r"maxiter=2.5 \(float\) is not an integer"):
        tune_reference_free(np.zeros(200), 1e-3, "sihd2", options={"maxiter": 2.5})
    with pytest.raises(TypeError, match=r"options must be a DEOptions"):
        tune_reference_free(np.zeros(200), 1e-3, "sihd2", options=[3])
    with pytest.raises(TypeError, match="maxiter"):
        tune_reference_free(np.zeros(200), 1e-3, "sihd2", maxiter=3)  # the search is given by options= only


def test_space_is_one_methods():
    y, h, _ = oversampled(n=2000)
    sp = sihd.tuning.get_space("sihd2").with_fixed(alpha=0.8, theta2=0.5)
    r = tune_reference_free(y, h, "sihd2", space=sp, options=dict(maxiter=3, popsize=4))
    assert r.params["alpha"] == 0.8 and r.params["theta2"] == 0.5 and r.space.names == ("mu", "theta1")
    with pytest.raises(ValueError, match="space= is one method's search space: give method= with it"):
        tune_reference_free(y, h, space=sp)


def _cli_record(tmp_path, n=1500):
    h = 1e-3
    t = np.arange(n) * h
    y = np.sin(2 * np.pi * 2 * t) + 0.01 * np.random.default_rng(0).standard_normal(n)
    ref = 4 * np.pi * np.cos(4 * np.pi * t)
    src = str(tmp_path / "s.csv")
    write_table(src, {"y": y, "dy": ref})
    return src, y, h, ref


def test_cli_tune_without_method_is_the_best_of_sihd2_3_4(tmp_path, capsys):
    from sihd.params_io import load_params

    src, y, h, ref = _cli_record(tmp_path)
    fast = ["--maxiter", "4", "--popsize", "4"]
    opts = dict(maxiter=4, popsize=4)
    # without a reference: tune_reference_free's choice, by the criterion
    assert main(["tune", src, "-c", "y", "--h", str(h), "-o", str(tmp_path / "a.toml"), *fast]) == 0
    out = capsys.readouterr().out
    want = tune_reference_free(y[:, None], h, options=opts)
    method, params = load_params(str(tmp_path / "a.toml"))
    assert method == want.method and {k: v for k, v in params.items() if k != "h"} == _as_file(want.params)
    assert all(f"note: {m}: criterion " in out for m in REFERENCE_FREE_METHODS)
    # with a reference: the least SSE against it, every sample scored
    assert main(["tune", src, "-c", "y", "--h", str(h), "-r", "dy", "-o", str(tmp_path / "b.toml"), *fast]) == 0
    out = capsys.readouterr().out
    each = {m: tune(m, y[:, None], h, reference=ref[:, None], options=opts) for m in REFERENCE_FREE_METHODS}
    best = min(each, key=lambda m: each[m].score)
    method, params = load_params(str(tmp_path / "b.toml"))
    assert method == best and {k: v for k, v in params.items() if k != "h"} == _as_file(each[best].params)
    assert "note: the least SSE vs reference of " + ", ".join(f"{m} {each[m].score:.6g}" for m in each) in out
    assert f"(samples 0..{y.size - 1})" in out


def _as_file(params):
    """Parameters as a TOML file gives them back (a tuple as a list)."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in params.items()}


def test_cli_tune_without_method_refuses_one_methods_parameters(tmp_path, capsys):
    src, y, h, ref = _cli_record(tmp_path, n=300)
    for extra in (["--fix", "alpha=0.8"], ["--param", "theta1=0.5"]):
        assert main(["tune", src, "-c", "y", "--h", str(h), "-o", str(tmp_path / "a.toml"), *extra]) == 2
        err = capsys.readouterr().err
        assert "are one method's: give --method with them" in err
    assert main(["tune", src, "-c", "y", "--h", str(h), "-r", "dy", "--loss", "huber",
                 "-o", str(tmp_path / "a.toml")]) == 2
    assert "give --method or --huber-delta" in capsys.readouterr().err
    assert not (tmp_path / "a.toml").exists()


def _weights_for(monkeypatch, marks, n):
    """``_kink_weights`` (window 10, after 5) of an n-sample record whose kinks are exactly ``marks`` (one list per
    channel): the detector replaced, so that every boundary of the rule is placed where the test wants it."""
    import sihd.tuning.reference_free as rf

    found = np.zeros((n, len(marks)), dtype=bool)
    for j, ks in enumerate(marks):
        found[list(ks), j] = True
    monkeypatch.setattr(rf, "find_kinks", lambda Y: found.copy())
    return rf._kink_weights(np.zeros((n, len(marks))), 10, 5)


#: the weights of the 5 samples after a sparse kink: (i / 6) ** 3
RAMP = np.array([1.0, 8.0, 27.0, 64.0, 125.0]) / 216.0


def _same(actual, expected):
    """Equal to within 4 ulps relative (the ramp's powers round differently from i**3 / 216), 0 and 1 exactly."""
    np.testing.assert_allclose(actual, expected, rtol=4 * np.finfo(np.float64).eps, atol=0.0)


def _expected(n, kinks, ramped):
    w = np.ones(n)
    for k in kinks:
        w[k - 15: k + 1] = 0.0
    for k in kinks:
        w[k + 1: k + 6] = np.minimum(w[k + 1: k + 6], RAMP if k in ramped else 0.0)
    return w


def test_kink_weights_score_the_recovery_after_sparse_kinks(monkeypatch):
    # kinks more than 2 * (10 + 5 + 1) = 32 samples apart: each recovery scored with the (i/6)^3 ramp
    w = _weights_for(monkeypatch, [[100, 133, 300]], 400)
    _same(w[:, 0], _expected(400, [100, 133, 300], {100, 133, 300}))
    _same(w[101:106, 0], RAMP)
    assert w[99, 0] == 0.0 and w[84, 0] == 1.0 and w[85, 0] == 0.0 and w[106, 0] == 1.0


def test_kink_weights_leave_out_the_recovery_between_dense_kinks(monkeypatch):
    # 32 samples apart (at most twice window + after + 1): the samples after both stay left out; the third kink,
    # 167 samples on, keeps its ramp
    w = _weights_for(monkeypatch, [[100, 132, 299]], 400)
    _same(w[:, 0], _expected(400, [100, 132, 299], {299}))
    # evenly 25 apart, as the square wave at 5 samples per time constant: all left out
    ks = list(range(100, 300, 25))
    w = _weights_for(monkeypatch, [ks], 400)
    _same(w[:, 0], _expected(400, ks, set()))
    # a lone kink in a record shorter than that spacing is still sparse
    w = _weights_for(monkeypatch, [[20]], 30)
    _same(w[:, 0], _expected(30, [20], {20}))


def test_kink_weights_keep_the_start_up_scored(monkeypatch):
    # a kink at sample 15 would leave out samples 0..15: it is not left out; one at 16 leaves out 1..16
    w = _weights_for(monkeypatch, [[15, 200]], 300)
    _same(w[:, 0], _expected(300, [200], {200}))
    w = _weights_for(monkeypatch, [[16, 200]], 300)
    _same(w[:, 0], _expected(300, [16, 200], {16, 200}))
    assert w[0, 0] == 1.0 and w[1, 0] == 0.0
    # only a kink of the start-up: no weights at all
    assert _weights_for(monkeypatch, [[10]], 300) is None


def test_kink_weights_per_channel(monkeypatch):
    # each channel its own kinks and spacing: sparse in the first, dense in the second, none in the third
    w = _weights_for(monkeypatch, [[100, 200], [100, 120], []], 300)
    assert w.shape == (300, 3)
    _same(w[:, 0], _expected(300, [100, 200], {100, 200}))
    _same(w[:, 1], _expected(300, [100, 120], set()))
    _same(w[:, 2], np.ones(300))


def test_kink_weights_of_a_detected_zigzag():
    # the detector itself on a noiseless zigzag: the weights follow its marks
    from sihd.tuning.kinks import find_kinks
    from sihd.tuning.reference_free import _kink_weights

    n = 600
    slope = np.ones(n)
    for c in (200, 400):
        slope[c:] *= -1.0
    y = np.concatenate(([0.0], np.cumsum(slope[1:])))
    marks = np.flatnonzero(find_kinks(y))
    assert marks.size == 2 and np.all(np.abs(marks - [200, 400]) <= 1)
    _same(_kink_weights(y, 10, 5)[:, 0], _expected(n, list(marks), set(marks)))
