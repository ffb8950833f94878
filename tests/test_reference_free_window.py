"""Reference-free tuning with the criterion's window and the method chosen from the data."""

import numpy as np
import pytest

import sihd
from sihd import metrics
from sihd.cli import main
from sihd.io import write_table
from sihd.signals.rc import rc_experiment
from sihd.tuning import TuneResult, choose_window, tune, tune_reference_free
from sihd.tuning.reference_free import REFERENCE_FREE_METHODS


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


def test_reference_free_on_an_oversampled_sine_is_close_to_reference_tuning():
    y, h, ref = oversampled()
    r_ref = tune("sihd2", y, h, reference=ref, options=dict(maxiter=40, popsize=12))
    r = tune_reference_free(y, h, "sihd2")
    assert isinstance(r, TuneResult) and r.method == "sihd2" and r.window >= 160 and r.elapsed > 0
    true = {k: metrics.sse(sihd.make("sihd2", h, **x.params).process(y).x2, ref) for k, x in (("ref", r_ref), ("rf", r))}
    assert true["rf"] <= 1.5 * true["ref"]


def test_reference_free_chooses_the_method_of_least_criterion():
    e = rc_experiment(2e-3, seed=0)
    r = tune_reference_free(e.v_c, 2e-3, maxiter=6, popsize=5)
    assert r.method in REFERENCE_FREE_METHODS and r.window == 10
    scores = {}
    for m in REFERENCE_FREE_METHODS:
        scores[m] = tune_reference_free(e.v_c, 2e-3, m, maxiter=6, popsize=5).score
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
    r = tune_reference_free(y, h, "sihd2", window=10, maxiter=15, popsize=6)
    # the slope of the RC voltage jumps at samples 401, 801, ... (the input switches at 400, 800, ...): 10 + 5
    # samples before and 5 after each are left out, counted over the scored samples n // 10 .. n - window - 1
    n, m = 8000, 8000 - 10
    out = np.zeros(n, dtype=bool)
    for k in range(401, n, 400):
        out[k - 15: k + 6] = True
    assert r.excluded == int(out[n // 10: m].sum())
    assert r.excluded_fraction == r.excluded / (m - n // 10)  # one division of the same integers
    r0 = tune_reference_free(y, h, "sihd2", window=10, maxiter=15, popsize=6, exclude_edges=None)
    assert r0.excluded == 0
    # scored between the edges, the estimate tuned without them is the better one there
    from sihd.tuning.objectives import edge_weights

    keep = edge_weights(dv, 5)[:, 0]
    err = {k: metrics.sse(sihd.make("sihd2", h, **x.params).process(y).x2, dv, weights=keep) for k, x in
           (("masked", r), ("plain", r0))}
    assert err["masked"] < err["plain"]
    # a smooth signal has no kink
    ys, hs, _ = oversampled(n=20_000)
    assert tune_reference_free(ys, hs, "sihd1", window=10, maxiter=3, popsize=4).excluded == 0
