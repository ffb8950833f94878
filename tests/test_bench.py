"""The benchmark: test signals, the servo loader, the run end to end."""

import csv
import json
import math
import os

import numpy as np
import pytest

import sihd
from sihd import cli
from sihd.errors import InputError, OutputExistsError
from sihd.experiments import bench as B
from sihd.experiments.bench.config import SignalSpec
from sihd.experiments.bench.experiment import max_lag_for
from sihd.experiments.bench.outputs import regenerate_docs
from sihd.signals import servo
from sihd.signals import testsignals as T


# ------------------------------------------------------------ test signals
def test_chirp_reference_is_derivative():
    s = T.chirp(1e-3, duration=2.0, f0=0.5, f1=10.0, noise_std=0.0)
    c = s.clean
    d = (c[2:] - c[:-2]) / (2 * s.h)
    # central difference error is O(h^2 * x''') <= h^2/6 * (2 pi f1)^3 (98.6% of it reached), plus the
    # rounding of the two samples (an ulp of max|c| in all) over 2h
    rounding = float(np.spacing(np.max(np.abs(c)))) / (2 * s.h)
    assert np.max(np.abs(d - s.reference[1:-1])) <= 1e-6 / 6 * (2 * math.pi * 10) ** 3 + rounding
    assert s.name == "chirp_h1e-3_noise0"
    noisy = T.chirp(1e-3, noise_std=0.1, seed=4)
    # statistical: a sample std of n = 2000 draws has a relative standard error of 1/sqrt(2n) = 1.6%;
    # 5% is three of them (seeded: measured -0.8%)
    assert np.std(noisy.y - noisy.clean) == pytest.approx(0.1, rel=0.05)
    np.testing.assert_array_equal(noisy.y, T.chirp(1e-3, noise_std=0.1, seed=4).y)


def _five_point(c, h):
    """The fourth-order central difference of ``c`` at its interior samples 2..n-3."""
    return (c[:-4] - 8 * c[1:-3] + 8 * c[3:-1] - c[4:]) / (12 * h)


@pytest.mark.parametrize("make", [
    lambda: T.noise_step(1e-3, noise_std=0.0),
    lambda: T.growing_chirp(1e-3, noise_std=0.0),
])
def test_changing_records_reference_is_derivative(make):
    s = make()
    # the five-point stencil's error is h^4/30 |x^(5)|: below 1e-5 of the derivative's peak here
    # (x^(5) <= 3 (2 pi 4 + 40)^5 for the chirp, whose envelope step has tau = 0.1 s); a wrong term of
    # the reference is of the order of the peak itself
    np.testing.assert_allclose(_five_point(s.clean, s.h), s.reference[2:-2], rtol=0,
                               atol=1e-5 * np.max(np.abs(s.reference)))


def test_noise_step_and_growing_chirp_change_half_way():
    s = T.noise_step(1e-3, noise_std=0.01, factor=10.0, seed=3)
    n = s.y.size
    e = s.y - s.clean
    # sample stds of 2000 draws: a relative standard error of 1.6 %, 5 % is three of them
    assert np.std(e[: n // 2]) == pytest.approx(0.01, rel=0.05)
    assert np.std(e[n // 2:]) == pytest.approx(0.1, rel=0.05)
    assert s.name == "noise_step_h1e-3_noise0.01x10"
    np.testing.assert_array_equal(s.y, T.noise_step(1e-3, noise_std=0.01, factor=10.0, seed=3).y)
    c = T.growing_chirp(1e-3, noise_std=0.0, growth=3.0)
    m = c.y.size
    # the envelope: A at the start, 3 A at the end (tanh(+-20) = +-1 within 1e-17), 2 A half-way
    assert np.max(np.abs(c.clean[: m // 10])) <= 1.0 and np.max(np.abs(c.clean[-m // 10:])) > 2.9
    # the halves' RMS ratio: below 3 because the envelope's step (tau = T/40) spreads across the middle;
    # measured 2.83
    ratio = np.sqrt(np.mean(c.clean[m // 2:] ** 2) / np.mean(c.clean[: m // 2] ** 2))
    assert 2.6 < ratio < 3.0


def test_records_that_change_are_tuned_before_the_change_and_scored_after():
    from sihd.experiments.bench.config import Config
    from sihd.experiments.bench.experiment import _records

    cfg = Config.full()
    kinds = [sp for sp in cfg.signals if sp.kind in ("noise_step", "growing_chirp")]
    assert [sp.kind for sp in kinds] == ["noise_step", "growing_chirp"]
    for sp in kinds:
        train, held, _s = _records(sp, cfg)
        whole = {"noise_step": T.noise_step, "growing_chirp": T.growing_chirp}[sp.kind]
        kw = {k: v for k, v in sp.kwargs.items() if k != "h"}
        first = whole(sp.kwargs["h"], seed=cfg.train_seed, **kw)
        n = first.y.size
        np.testing.assert_array_equal(train.y, first.y[: n // 2])
        np.testing.assert_array_equal(train.reference, first.reference[: n // 2])
        assert [r.y.size for r in held] == [n] * len(cfg.heldout_seeds)
        np.testing.assert_array_equal(held[0].y, whole(sp.kwargs["h"], seed=cfg.heldout_seeds[0], **kw).y)


def test_double_integrator_exact():
    h, pm = 1e-3, 10.0
    s = T.double_integrator(h, duration=1.0, p_max=pm, period=0.1, noise_std=0.0)
    x, v = s.clean, s.reference
    dv = np.diff(v)
    # the acceleration is +-p_max, switching half-way between samples: each dv is h*p_max or 0 up to
    # the rounding of two samples of v (an ulp of max|v| = 0.25); twice that (measured: 8.7e-18)
    ulp_v = float(np.spacing(np.max(np.abs(v))))
    assert np.all(np.abs(dv) <= h * pm + 2 * ulp_v)
    full = np.abs(np.abs(dv) - h * pm) <= 2 * ulp_v
    assert full.mean() > 0.9 and np.all(np.abs(dv[~full]) <= 2 * ulp_v)
    # exact kinematics on a full interval of constant acceleration: x(k+1) = x + h v + h^2/2 a, a few
    # roundings of values up to max|x| on each side (4 half-ulps); 8 ulps (measured 2)
    k = np.flatnonzero(full)[:-1]
    a = dv[k] / h
    np.testing.assert_allclose(x[k + 1], x[k] + h * v[k] + 0.5 * h * h * a, rtol=0,
                               atol=8 * float(np.spacing(np.max(np.abs(x)))))
    # zero-mean triangle wave: over whole periods the samples, half a step off the switching, average
    # -h*p_max/2 (measured); twice that
    assert abs(np.mean(v)) <= h * pm


def test_rc_square_satisfies_ode():
    h, tau = 2e-4, 1e-2
    s = T.rc_square(h, duration=0.3, amplitude=5.0, frequency=10.0, noise_std=0.0)
    vc, d = s.clean, s.reference
    vin = d * tau + vc
    # the input rebuilt from (39): +-5 up to two roundings of values up to 5 (measured: one ulp of 5)
    ulp5 = float(np.spacing(5.0))
    assert np.all(np.abs(np.abs(vin) - 5.0) <= 2 * ulp5) and vin.min() < 0 < vin.max()
    same = vin[1:] == vin[:-1]
    # between two samples with the same input the exact step is exponential: the sides differ by a few
    # roundings of values up to 10 (vin's error, the product, the sums); 8 ulps of 10 (measured 2 of them)
    np.testing.assert_allclose(vc[1:][same], (vin[:-1] + (vc[:-1] - vin[:-1]) * math.exp(-h / tau))[same],
                               rtol=0, atol=8 * float(np.spacing(10.0)))


def test_rc_sine_uses_shared_rc_module():
    s = T.rc_sine(2e-3, noise_std=0.05, seed=1)
    assert s.name == "rc_h2e-3_noise0.05"
    assert s.y.size == 500 and np.all(np.isfinite(s.reference))
    # statistical: n = 500 draws, relative standard error 1/sqrt(2n) = 3.2%; 15% is 4.7 of them (measured -8.7%)
    assert np.std(s.y - s.clean) == pytest.approx(0.05, rel=0.15)


def test_noise_only():
    s = T.noise_only(1e-3, n=5000, noise_std=2.0, seed=3)
    assert not np.any(s.reference)
    # statistical: n = 5000 draws, relative standard error 1/sqrt(2n) = 1%; 5% is five of them (measured 0.6%)
    assert np.std(s.y) == pytest.approx(2.0, rel=0.05)


def test_signal_validation():
    with pytest.raises(ValueError, match="Nyquist"):
        T.chirp(1e-2, f1=60.0)
    with pytest.raises(ValueError, match="noise_std"):
        T.double_integrator(1e-3, noise_std=-1.0)
    with pytest.raises(ValueError, match="samples"):
        T.rc_square(1e-1, duration=0.3)


# ------------------------------------------------------------ servo
needs_servo = pytest.mark.skipif(not servo.servo_available(), reason="servo recordings absent")


@needs_servo
def test_servo_loader_on_shared_files():
    d = servo.load_servo()
    # the README: encoder slope over tach 0.986..0.998, tach leads by 1..2 samples
    assert 0.98 < d.gain < 1.01
    assert 0 <= d.lag <= 2
    assert d.identification.h == d.experiment.h == 0.01
    assert d.identification.y.size == 5001 - d.lag
    assert d.experiment.y.size == 1700 - d.lag
    # the aligned reference is the tach itself, scaled and shifted
    raw = servo.load_mat_columns(servo.default_folder() / "experiment3.mat", ("angle_real", "tach_raw"))
    np.testing.assert_array_equal(d.experiment.reference, d.gain * raw["tach_raw"][1:1701 - d.lag])  # one product
    np.testing.assert_array_equal(d.experiment.y, raw["angle_real"][1 + d.lag:])
    # and it is close to the encoder's slope (RMS residual about the tach noise)
    bd = sihd.make("backward_difference", 0.01).process(d.experiment.y).x2
    assert sihd.metrics.rmse(bd, d.experiment.reference) < 0.1 * sihd.metrics.rms(d.experiment.reference)


def test_fit_tach_alignment_recovers_shift():
    rng = np.random.default_rng(0)
    h = 0.01
    t = np.arange(3000) * h
    speed = 20 * np.sin(2 * np.pi * 0.3 * t) + 5 * np.sin(2 * np.pi * 1.1 * t)
    angle = np.cumsum(speed) * h
    slope = np.empty_like(angle)
    slope[1:-1] = (angle[2:] - angle[:-2]) / (2 * h)
    tach = np.empty_like(angle)
    tach[:-2] = slope[2:] / 0.97 + 0.01 * rng.standard_normal(t.size - 2)  # leads by 2 samples
    tach[-2:] = tach[-3]
    g, lag, _ = servo.fit_tach_alignment(angle, tach, h)
    assert lag == 2
    # statistical: the tach noise (0.01 on speeds of about 20, over 3000 samples) leaves the fitted gain a
    # relative standard error of about 1.3e-5 (measured 2e-5 off); 1e-4 is about seven of them
    assert g == pytest.approx(0.97, rel=1e-4, abs=0)


def test_servo_absent_and_malformed(tmp_path):
    assert not servo.servo_available(tmp_path)
    with pytest.raises(FileNotFoundError):
        servo.load_servo(tmp_path)
    from scipy.io import savemat

    savemat(tmp_path / "identification_tacho.mat", {"enc": np.arange(100.0), "tach": np.ones(100)})
    savemat(tmp_path / "experiment3.mat", {"angle_real": np.arange(100.0)})
    assert servo.servo_available(tmp_path)
    with pytest.raises(InputError, match="tach_raw"):
        servo.load_servo(tmp_path)
    (tmp_path / "experiment3.mat").write_bytes(b"not a mat file")
    with pytest.raises(InputError, match="experiment3"):
        servo.load_servo(tmp_path)
    bad = np.ones(100)
    bad[7] = np.nan
    savemat(tmp_path / "experiment3.mat", {"angle_real": bad, "tach_raw": np.ones(100)})
    with pytest.raises(InputError, match=r"angle_real\[7\]"):
        servo.load_servo(tmp_path)


def _fake_servo_files(folder):
    from scipy.io import savemat

    folder.mkdir(parents=True, exist_ok=True)
    savemat(folder / "identification_tacho.mat", {"enc": np.arange(100.0), "tach": np.ones(100)})
    savemat(folder / "experiment3.mat", {"angle_real": np.arange(100.0), "tach_raw": np.ones(100)})


def test_servo_folder_is_named_by_the_environment_only(tmp_path, monkeypatch):
    # without SIHD_SERVO_DIR nothing is searched, and the loader says how to name the folder
    monkeypatch.delenv("SIHD_SERVO_DIR", raising=False)
    monkeypatch.chdir(tmp_path)
    _fake_servo_files(tmp_path / "shared" / "data" / "inteco_servo")  # a folder a search might have found
    assert servo.default_folder() is None
    assert not servo.servo_available()
    assert servo.load_servo_experiments() == {}
    with pytest.raises(FileNotFoundError, match="SIHD_SERVO_DIR") as err:
        servo.load_servo()
    assert "--servo-dir" in str(err.value) and "identification_tacho.mat" in str(err.value)
    # a folder without the files: the message names the folder, the missing file and the variable
    monkeypatch.setenv("SIHD_SERVO_DIR", str(tmp_path / "elsewhere"))
    assert servo.default_folder() == tmp_path / "elsewhere"
    assert not servo.servo_available()
    with pytest.raises(FileNotFoundError, match="elsewhere.*identification_tacho.mat.*SIHD_SERVO_DIR"):
        servo.load_servo()
    # the folder it names is the one read
    _fake_servo_files(tmp_path / "elsewhere")
    assert servo.servo_available()
    assert servo.load_servo().identification.config["folder"] == str(tmp_path / "elsewhere")


def test_bench_servo_dir_option(tmp_path, capsys, monkeypatch):
    code = cli.main(["bench", "--quick", "--quiet", "--out", str(tmp_path / "o"), "--servo-dir", str(tmp_path)])
    assert code == 2
    err = capsys.readouterr().err
    assert "--servo-dir" in err and "identification_tacho.mat" in err
    assert not (tmp_path / "o").exists()
    # an explicit folder is what the run uses, and its absence is reported with the folder
    monkeypatch.delenv("SIHD_SERVO_DIR", raising=False)
    cfg = B.Config(signals=[SignalSpec("servo", {})], methods=("zero",), maxiter=1, popsize=2,
                        heldout_seeds=(1,), throughput_samples=200, offline=False, servo_dir=str(tmp_path))
    res = B.run(cfg)
    assert not res["signals"]
    assert str(tmp_path) in res["skipped"][0]["reason"]
    assert res["config"]["servo_dir"] == str(tmp_path)


# ------------------------------------------------------------ the benchmark
def _tiny():
    return B.Config(
        signals=[SignalSpec("rc", dict(h=2e-3, noise_std=0.05, duration=0.4)),
                 SignalSpec("double_integrator", dict(h=2e-3, duration=0.4, p_max=10.0, period=0.1,
                                                        noise_std=1e-3)),
                 SignalSpec("pynumdiff", dict(problem="sine", dt=0.01, noise_std=0.1))],
        methods=("sihd2", "butterworth_highpass", "savitzky_golay_causal", "kalman_ca", "alpha_beta",
                 "backward_difference", "zero"),
        maxiter=2, popsize=3, heldout_seeds=(1, 2), throughput_samples=500, offline=False, label="custom")


@pytest.fixture(scope="module")
def tiny_result():
    return B.run(_tiny())


def test_bench_end_to_end(tiny_result, tmp_path):
    res = tiny_result
    cfg = _tiny()
    n_sig = len(res["signals"])
    assert n_sig == 3  # the rc, double-integrator and PyNumDiff signals (pynumdiff is a test dependency)
    assert len(res["rows"]) == n_sig * len(cfg.methods)
    out = tmp_path / "out"
    docs = tmp_path / "benchmarks.md"
    written = B.write_outputs(res, str(out), docs=str(docs))
    for f in B.OUTPUT_FILES:
        assert (out / f).is_file() and (out / f).stat().st_size > 0
    for f in B.OUTPUT_FILES:
        if f.endswith(".png"):
            assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(docs) in written
    with open(out / "leaderboard.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(res["rows"])
    for col in ("signal", "method", "rmse", "nrmse", "sse", "peak_error", "delay", "rmse_delay_compensated",
                "noise_gain", "throughput", "train_rmse", "params"):
        assert col in rows[0]
    assert {r["method"] for r in rows} == set(cfg.methods)
    assert "rc_h2e-3_noise0.05" in {r["signal"] for r in rows}
    for r in rows:
        if r["method"] == "zero":
            assert float(r["nrmse"]) == 1.0
            assert float(r["noise_gain"]) == 0.0
        if r["method"] == "butterworth_highpass":
            assert "cutoff" in r["params"]
    # ranks: a permutation per signal, by held-out RMSE
    for s in res["signals"]:
        rs = sorted((r for r in res["rows"] if r["signal"] == s), key=lambda r: r["rank"])
        assert [r["rank"] for r in rs] == list(range(1, len(cfg.methods) + 1))
        assert all(a["rmse"] <= b["rmse"] for a, b in zip(rs, rs[1:]))
    md = (out / "leaderboard.md").read_text()
    assert "Overall rank" in md and "`rc_h2e-3_noise0.05`" in md
    page = docs.read_text()
    assert "Protocol" in page and res["date"] in page and "sihd bench" in page
    assert ("SIHD loses" in page) or ("SIHD wins" in page)
    assert "excerpts.png" in page
    # never clobber without force
    with pytest.raises(OutputExistsError):
        B.write_outputs(res, str(out))
    B.write_outputs(res, str(out), force=True)


def test_bench_train_and_heldout_differ(tiny_result):
    # the held-out records are other noise seeds: scores are not the training scores
    rs = [r for r in tiny_result["rows"] if r["method"] == "sihd2"]
    assert all(r["rmse"] != r["train_rmse"] for r in rs)
    info = tiny_result["signals"]["rc_h2e-3_noise0.05"]
    assert "seed 1" in info["heldout"][0] and "seed 2" in info["heldout"][1]


@pytest.mark.parametrize("method", ["butterworth_highpass", "savitzky_golay_causal", "sihd2"])
def test_bench_scores_reproducible(tiny_result, method):
    # the reported training SSE and held-out RMSE are those of the reported parameters
    row = next(r for r in tiny_result["rows"] if r["signal"] == "rc_h2e-3_noise0.05" and r["method"] == method)
    tr = T.rc_sine(2e-3, noise_std=0.05, duration=0.4, seed=0)
    est = sihd.make(method, 2e-3, **row["params"]).process(tr.y).x2
    # the same estimates; the bench's score sums the m = n/2 squares of the scored half in its own order:
    # (m - 1) half-ulps of the total on either side, 4 more for the division
    eps = float(np.finfo(np.float64).eps)
    m = est.size - est.size // 2
    assert sihd.metrics.sse(est, tr.reference) == pytest.approx(row["train_sse"], rel=(m + 4) * eps, abs=0)
    held = [T.rc_sine(2e-3, noise_std=0.05, duration=0.4, seed=s) for s in (1, 2)]
    rm = [sihd.metrics.rmse(sihd.make(method, 2e-3, **row["params"]).process(r.y).x2, r.reference) for r in held]
    # an RMSE is the square root of such a mean (half its relative error), and the mean of two adds 2 roundings
    assert np.mean(rm) == pytest.approx(row["rmse"], rel=(m + 8) * eps, abs=0)


def test_max_lag_for_periodic_signal():
    h = 1e-3
    t = np.arange(4000) * h
    ref = np.cos(2 * np.pi * 10 * t)  # period 100 samples
    lag = max_lag_for(ref, h, cap=1000)
    assert 1 <= lag <= 25


def test_config_validation():
    with pytest.raises(ValueError, match="unknown"):
        B.Config(signals=_tiny().signals, methods=("nope",)).validate()
    with pytest.raises(ValueError, match="train_seed"):
        B.Config(signals=_tiny().signals, heldout_seeds=(0,)).validate()
    with pytest.raises(ValueError, match="signal"):
        B.Config(signals=[]).validate()
    assert B.Config.quick().validate().label == "quick"
    assert len(B.Config.full().signals) >= 10


def test_cli_refuses_existing_output(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "leaderboard.csv").write_text("x")
    code = cli.main(["bench", "--quick", "--quiet", "--out", str(out)])
    assert code == 2
    assert "--force" in capsys.readouterr().err
    assert (out / "leaderboard.csv").read_text() == "x"
    # --force replaces only an earlier sihd bench run's directory: a lone leaderboard.csv is not one
    code = cli.main(["bench", "--quick", "--quiet", "--force", "--out", str(out)])
    assert code == 2
    assert "not one" in capsys.readouterr().err
    assert (out / "leaderboard.csv").read_text() == "x" and os.listdir(tmp_path) == ["o"]


def test_bench_output_directory_policy(tiny_result, tmp_path, monkeypatch):
    """The directory is replaced as a whole, only when it holds an earlier run's output; the docs page is a
    file outside it, checked before anything is written."""
    res = tiny_result
    out = tmp_path / "out"
    with pytest.raises(InputError, match="outside the output directory"):
        B.write_outputs(res, str(out), docs=str(out / "page.md"))
    (tmp_path / "page.md").write_text("mine")
    with pytest.raises(OutputExistsError, match="already exists"):
        B.write_outputs(res, str(out), docs=str(tmp_path / "page.md"))
    assert not out.exists() and (tmp_path / "page.md").read_text() == "mine"
    written = B.write_outputs(res, str(out))
    assert sorted(os.listdir(out)) == sorted(B.OUTPUT_FILES) == sorted(os.path.basename(p) for p in written)
    (out / "notes.txt").write_text("precious")
    with pytest.raises(OutputExistsError, match="not one"):
        B.write_outputs(res, str(out), force=True)
    assert (out / "notes.txt").read_text() == "precious"
    assert sorted(os.listdir(tmp_path)) == ["out", "page.md"]  # no temporary directory left
    (out / "notes.txt").unlink()
    monkeypatch.chdir(out)  # an earlier run's output, but the current directory: never replaced
    with pytest.raises(OutputExistsError, match="current directory"):
        B.write_outputs(res, ".", force=True)
    assert sorted(os.listdir(out)) == sorted(B.OUTPUT_FILES)


def test_bench_results_json_is_strict(tiny_result, tmp_path):
    """Non-finite metrics are null in results.json (strict JSON) and inf in leaderboard.csv; the docs page
    regenerated from the file reads them back as inf."""
    res = dict(tiny_result)
    res["rows"] = [dict(r) for r in tiny_result["rows"]]
    bad = res["rows"][0]
    bad.update(rmse=math.inf, nrmse=math.inf, sse=math.inf, throughput=math.nan, rank=len(res["rows"]))
    out = tmp_path / "out"
    B.write_outputs(res, str(out))

    def refuse(token):
        raise AssertionError(f"{token} in results.json")

    doc = json.loads((out / "results.json").read_text(), parse_constant=refuse)
    row = doc["rows"][0]
    assert row["rmse"] is None and row["throughput"] is None and row["signal"] == bad["signal"]
    assert "excerpts" not in doc
    with open(out / "leaderboard.csv", newline="") as fh:
        first = next(csv.DictReader(fh))
    assert first["rmse"] == "inf" and first["throughput"] == "nan"
    page = tmp_path / "page.md"
    regenerate_docs(str(out), str(page))
    assert "Protocol" in page.read_text() and "inf" in page.read_text()


def test_baseline_spaces_registered():
    from sihd.tuning import SPACES

    for m in ("butterworth_highpass", "butterworth_lowpass_difference", "savitzky_golay_causal", "kalman_ca",
              "alpha_beta"):
        assert m in SPACES


@pytest.mark.slow
def test_cli_quick(tmp_path):
    out = tmp_path / "q"
    assert cli.main(["bench", "--quick", "--quiet", "--out", str(out)]) == 0
    for f in B.OUTPUT_FILES:
        assert (out / f).is_file()


# ------------------------------------------------------------ servo, leave-one-out over the position runs
needs_runs = pytest.mark.skipif(
    not servo.servo_available()
    or not all((servo.default_folder() / f).is_file() for f in servo.EXPERIMENTS + (servo.IDENT,)),
    reason="servo position runs absent")


@needs_runs
def test_servo_experiments_loader_aligns_every_run_like_experiment3():
    runs = servo.load_servo_experiments()
    assert sorted(runs) == [f"servo_experiment{k}" for k in (1, 2, 3, 4)]
    d = servo.load_servo()
    np.testing.assert_array_equal(runs["servo_experiment3"].y, d.experiment.y)
    np.testing.assert_array_equal(runs["servo_experiment3"].reference, d.experiment.reference)
    for name, r in runs.items():
        raw = servo.load_mat_columns(servo.default_folder() / f"{name[len('servo_'):]}.mat", ("angle_real", "tach_raw"))
        assert r.h == 0.01 and r.y.size == raw["angle_real"].size - 1 - d.lag
        np.testing.assert_array_equal(r.y, raw["angle_real"][1 + d.lag:])
        # the encoder's slope follows the aligned tach (an RMS residual far below the speeds reached)
        bd = sihd.make("backward_difference", 0.01).process(r.y).x2
        # a physical figure, not rounding: the backward difference of the encoder carries its quantization
        # and the tach its noise, so the residual is that noise, far below the speeds reached; 20% of the
        # largest speed bounds it
        assert np.sqrt(np.mean((bd[10:] - r.reference[10:]) ** 2)) < 0.2 * np.max(np.abs(r.reference))


@needs_runs
def test_bench_servo_leave_one_out_tunes_on_one_run_and_scores_on_the_others():
    cfg = B.Config(signals=[SignalSpec("servo_loo", dict(train=f"experiment{k}")) for k in (1, 4)],
                        methods=("sihd2", "butterworth_highpass"), maxiter=2, popsize=3, heldout_seeds=(1,),
                        throughput_samples=200, offline=False)
    res = B.run(cfg)
    assert set(res["signals"]) == {"servo_loo_experiment1", "servo_loo_experiment4"}
    info = res["signals"]["servo_loo_experiment1"]
    assert info["train"] == "servo_experiment1"
    assert sorted(info["heldout"]) == ["servo_experiment2", "servo_experiment3", "servo_experiment4"]
    assert {r["signal"] for r in res["rows"]} == set(res["signals"])
    assert all(math.isfinite(r["rmse"]) for r in res["rows"])
    # next to the identification -> experiment3 transfer in the full grid
    full = [s for s in B.Config.full().signals if s.kind.startswith("servo")]
    assert [s.kind for s in full] == ["servo"] + ["servo_loo"] * 4


def test_bench_servo_leave_one_out_skips_cleanly_without_the_runs(tmp_path):
    cfg = B.Config(signals=[SignalSpec("servo_loo", dict(train="experiment1"))], methods=("zero",),
                        maxiter=1, popsize=2, heldout_seeds=(1,), throughput_samples=200, offline=False,
                        servo_dir=str(tmp_path))
    res = B.run(cfg)
    assert not res["signals"] and res["skipped"][0]["kind"] == "servo_loo"
    assert str(tmp_path) in res["skipped"][0]["reason"]
