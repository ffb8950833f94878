"""sihd differentiate: several inputs, --jobs, the default tuning, --raw, --reference, --plot; export-c's -o."""

import os

import numpy as np
import pytest

import sihd
from sihd.tuning.reference_free import tune_reference_free
from sihd.cli import main
from sihd.tuning.default import default_tuning
from sihd.io import read_table, write_table
from sihd.params_io import load_params

H = 2e-4


def _signal(n, seed):
    t = np.arange(n) * H
    y = np.sin(2 * np.pi * 10.3 * t) + 0.01 * np.random.default_rng(seed).standard_normal(n)
    return {"t": t, "y": y, "dy": 2 * np.pi * 10.3 * np.cos(2 * np.pi * 10.3 * t)}


@pytest.fixture()
def files(tmp_path):
    """Three short records of different lengths in tmp_path/in (CSV, CSV, npz)."""
    d = tmp_path / "in"
    d.mkdir()
    paths = []
    for i, (n, ext) in enumerate([(700, "csv"), (900, "csv"), (800, "npz")]):
        p = str(d / f"r{i}.{ext}")
        write_table(p, _signal(n, i))
        paths.append(p)
    return paths


def _bytes(path):
    with open(path, "rb") as fh:
        return fh.read()


def _out(directory, src):
    stem, ext = os.path.splitext(os.path.basename(src))
    return os.path.join(directory, f"{stem}_derivative{'.npz' if ext == '.npz' else '.csv'}")


def _same_table(a, b):
    ta, tb = read_table(a), read_table(b)
    assert list(ta) == list(tb)
    for k in ta:
        np.testing.assert_array_equal(ta[k], tb[k])


# ------------------------------------------------------------------ the default: tuned on the file
def test_default_tunes_reference_free_and_says_so(tmp_path, files, capsys):
    src = files[0]
    out = str(tmp_path / "o.csv")
    assert main(["differentiate", src, "-c", "y", "--h", str(H), "-o", out]) == 0
    err = capsys.readouterr().err
    pfile = str(tmp_path / "o.params.toml")
    assert os.path.isfile(pfile)
    method, params = load_params(pfile)
    y = read_table(src)["y"]
    # the method and parameters are those of the reference-free tuner (the best of SIHD-2/3/4, each
    # from its best start, scored over every sample)
    res = tune_reference_free(y[:, None], H, startup=True)
    assert method == res.method and params.pop("h") == H
    assert {k: (tuple(v) if isinstance(v, list) else v) for k, v in params.items()} == dict(res.params)
    # the message names the method, the chosen parameters, the window, the time taken and the parameter file
    line = next(ln for ln in err.splitlines() if "no parameters given" in ln)
    assert f"{method} was tuned on this file without a reference" in line
    assert f"alpha={params['alpha']:g}" in line and f"window {res.window} samples" in line
    assert " s)" in line and pfile in line and "--raw" in line
    # the output is that of the tuned method
    got = read_table(out)
    est = sihd.make(method, H, **params).process(y)
    np.testing.assert_array_equal(got["y_derivative"], est.x2)
    np.testing.assert_array_equal(got["y_value"], est.x1)
    # tuned beats the untuned default on this signal
    dy = read_table(src)["dy"]
    raw = sihd.make("sihd2", H).process(y).x2
    assert np.sqrt(np.mean((est.x2[350:] - dy[350:]) ** 2)) < 0.5 * np.sqrt(np.mean((raw[350:] - dy[350:]) ** 2))
    # the same run with the written file gives the same output, bit for bit
    out2 = str(tmp_path / "o2.csv")
    assert main(["differentiate", src, "-c", "y", "--params", pfile, "-o", out2, "-q"]) == 0
    _same_table(out, out2)
    assert not os.path.exists(str(tmp_path / "o2.params.toml"))


def test_default_tuning_never_clobbers_the_parameter_file(tmp_path, files, capsys):
    src = files[0]
    out = str(tmp_path / "o.csv")
    pfile = str(tmp_path / "o.params.toml")
    with open(pfile, "w") as fh:
        fh.write("# mine\n")
    assert main(["differentiate", src, "-c", "y", "--h", str(H), "-o", out, "-q"]) == 2
    assert "o.params.toml: already exists (use --force" in capsys.readouterr().err
    assert not os.path.exists(out) and _bytes(pfile) == b"# mine\n"
    assert main(["differentiate", src, "-c", "y", "--h", str(H), "-o", out, "-q", "--force"]) == 0
    assert load_params(pfile)[0] == tune_reference_free(read_table(src)["y"][:, None], H, startup=True).method


def test_raw_is_untuned_sihd2_and_excludes_parameters(tmp_path, files, capsys):
    src = files[1]
    out = str(tmp_path / "raw.csv")
    assert main(["differentiate", src, "-c", "y", "--h", str(H), "--raw", "-o", out]) == 0
    assert "no parameters given" not in capsys.readouterr().err
    assert sorted(os.listdir(tmp_path)) == ["in", "raw.csv"]
    y = read_table(src)["y"]
    got = read_table(out)["y_derivative"]
    np.testing.assert_array_equal(got, sihd.make("sihd2", H, theta1=0.0, theta2=0.0).process(y).x2)
    np.testing.assert_array_equal(got, sihd.SIHD2(h=H).process(y).x2)
    assert main(["differentiate", src, "-c", "y", "--h", str(H), "--raw", "--param", "alpha=0.8",
                 "-o", str(tmp_path / "x.csv")]) == 2
    assert "--raw" in capsys.readouterr().err and not os.path.exists(str(tmp_path / "x.csv"))


def test_given_parameters_are_not_tuned(tmp_path, files, capsys):
    out = str(tmp_path / "p.csv")
    assert main(["differentiate", files[0], "-c", "y", "--h", str(H), "--param", "theta1=0.9", "-o", out]) == 0
    assert "no parameters given" not in capsys.readouterr().err
    assert not os.path.exists(str(tmp_path / "p.params.toml"))
    y = read_table(files[0])["y"]
    np.testing.assert_array_equal(read_table(out)["y_derivative"], sihd.make("sihd2", H, theta1=0.9).process(y).x2)


def test_default_tuning_on_too_short_a_record_exit_2(tmp_path, capsys):
    p = str(tmp_path / "short.csv")
    write_table(p, {"y": np.arange(10.0)})
    assert main(["differentiate", p, "-c", "y", "--h", "1", "-o", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert "too few to tune" in err and "--raw" in err and "Traceback" not in err
    assert sorted(os.listdir(tmp_path)) == ["short.csv"]
    assert main(["differentiate", p, "-c", "y", "--h", "1", "--raw", "-o", str(tmp_path / "o.csv"), "-q"]) == 0


def test_default_tuning_skips_missing_samples():
    y = _signal(900, 3)["y"]
    y[500] = np.nan
    method, params, info = default_tuning("sihd2", y[:, None], H)
    assert (info["first"], info["last"]) == (0, 499)
    assert params == tune_reference_free(y[:500, None], H, "sihd2").params


def test_default_tuning_chooses_the_method_when_none_is_given():
    """Without --method: the best of SIHD-2/3/4 by the criterion; with --derivatives 2 one of SIHD-3/4."""
    y = _signal(900, 3)["y"][:, None]
    method, params, info = default_tuning(None, y, H)
    want = tune_reference_free(y, H, startup=True)
    assert (method, params) == (want.method, dict(want.params))
    assert "the best of sihd2, sihd3, sihd4" in info["criterion"]
    method2, _, info2 = default_tuning(None, y, H, derivatives=2)
    assert method2 == tune_reference_free(y, H, methods=("sihd3", "sihd4"), startup=True).method
    assert "the best of sihd3, sihd4" in info2["criterion"]


def test_default_tuning_refuses_an_unknown_method():
    """An unknown name is an error naming the known methods, not "no parameters to tune"."""
    y = _signal(900, 3)["y"][:, None]
    with pytest.raises(ValueError, match=r"method='nope' is unknown: choose one of \[.*'sihd2'"):
        default_tuning("nope", y, H)
    # a known method without parameters still runs with its defaults
    assert default_tuning("zero", y, H)[:2] == ("zero", {})


def test_default_tuning_checks_the_shape_of_y():
    """A 1-D y is one channel (the same tuning as its column); any other shape names y and its shape."""
    y = _signal(900, 3)["y"]
    method, params, info = default_tuning("sihd2", y, H)
    want = default_tuning("sihd2", y[:, None], H)
    assert (method, params) == want[:2]
    assert (info["first"], info["last"], info["of"]) == (0, 899, 900)
    with pytest.raises(ValueError, match=r"y must have shape \(n,\) or \(n, m\), got shape \(900, 1, 1\)"):
        default_tuning("sihd2", y[:, None, None], H)
    with pytest.raises(ValueError, match=r"y is empty \(shape \(0, 1\)\)"):
        default_tuning(None, y[:0, None], H)
    with pytest.raises(TypeError, match="y must hold real numbers"):
        default_tuning("sihd2", y.astype(complex), H)
    with pytest.raises(TypeError, match=r"y is a masked array with masked samples: pass y.filled\(np.nan\)"):
        default_tuning("sihd2", np.ma.masked_greater(y, 0.9), H)


def test_default_tuning_checks_derivatives():
    """derivatives beyond the orders SIHD-2/3/4 estimate, or below 1, names the value and the orders."""
    y = _signal(900, 3)["y"][:, None]
    with pytest.raises(ValueError, match=r"derivatives=9 is out of range: derivatives must be an integer in "
                                         r"\[1, 3\] \(the orders estimated: sihd2 up to 1, sihd3 up to 2, "
                                         r"sihd4 up to 3\)"):
        default_tuning(None, y, H, derivatives=9)
    with pytest.raises(ValueError, match=r"derivatives=0 is out of range"):
        default_tuning("sihd2", y, H, derivatives=0)
    with pytest.raises(TypeError, match=r"derivatives=1.5 \(float\) is not an integer"):
        default_tuning(None, y, H, derivatives=1.5)
    method, _, info = default_tuning(None, y, H, derivatives=3)  # the highest order: SIHD-4 alone
    assert method == "sihd4" and "the best of" not in info["criterion"]


# ------------------------------------------------------------------ several inputs
def test_many_inputs_equal_single_runs_bit_for_bit(tmp_path, files, capsys):
    d = str(tmp_path / "many")
    assert main(["differentiate", *files, "-c", "y", "--h", str(H), "-o", d, "-q"]) == 0
    names = sorted(os.listdir(d))
    assert names == ["r0_derivative.csv", "r0_derivative.params.toml", "r1_derivative.csv",
                     "r1_derivative.params.toml", "r2_derivative.npz", "r2_derivative.params.toml"]
    for i, src in enumerate(files):
        one = str(tmp_path / f"one{i}{os.path.splitext(src)[1]}")
        assert main(["differentiate", src, "-c", "y", "--h", str(H), "-o", one, "-q"]) == 0
        _same_table(_out(d, src), one)  # tuned on its own file: the same parameters, the same output
        assert load_params(os.path.join(d, f"r{i}_derivative.params.toml")) == load_params(
            str(tmp_path / f"one{i}.params.toml"))
    # each file is tuned on its own: the parameters differ between the records
    p = [load_params(os.path.join(d, f"r{i}_derivative.params.toml"))[1] for i in range(3)]
    assert p[0] != p[1] and p[1] != p[2]


def test_jobs_2_equals_jobs_1_and_given_parameters_apply_to_all(tmp_path, files):
    d1, d2 = str(tmp_path / "j1"), str(tmp_path / "j2")
    argv = ["-c", "y", "--h", str(H), "--param", "theta1=0.9", "--param", "theta2=0.4", "-q"]
    assert main(["differentiate", *files, *argv, "-o", d1, "--jobs", "1"]) == 0
    assert main(["differentiate", *files, *argv, "-o", d2, "--jobs", "2"]) == 0
    assert sorted(os.listdir(d1)) == sorted(os.listdir(d2)) == ["r0_derivative.csv", "r1_derivative.csv",
                                                                 "r2_derivative.npz"]
    for src in files:
        if src.endswith(".csv"):
            assert _bytes(_out(d1, src)) == _bytes(_out(d2, src))
        else:
            _same_table(_out(d1, src), _out(d2, src))
        y = read_table(src)["y"]
        np.testing.assert_array_equal(read_table(_out(d2, src))["y_derivative"],
                                      sihd.make("sihd2", H, theta1=0.9, theta2=0.4).process(y).x2)


def test_jobs_2_with_default_tuning_equals_jobs_1(tmp_path, files):
    d1, d2 = str(tmp_path / "j1"), str(tmp_path / "j2")
    assert main(["differentiate", *files[:2], "-c", "y", "--h", str(H), "-o", d1, "-q"]) == 0
    assert main(["differentiate", *files[:2], "-c", "y", "--h", str(H), "-o", d2, "-q", "-j", "2"]) == 0
    for name in os.listdir(d1):
        assert _bytes(os.path.join(d1, name)) == _bytes(os.path.join(d2, name)), name


def test_one_failed_file_is_reported_and_the_others_are_written(tmp_path, files, capsys):
    bad = str(tmp_path / "in" / "bad.csv")
    with open(bad, "w") as fh:
        fh.write("t,y\n0,1\n1,oops\n")
    for jobs in ("1", "2"):
        d = str(tmp_path / f"out{jobs}")
        rc = main(["differentiate", files[0], bad, files[1], "-c", "y", "--h", str(H), "--raw", "-o", d, "-j", jobs])
        assert rc == 2
        err = capsys.readouterr().err
        assert "bad.csv, line 3, column 2 ('y'): not a number: 'oops'" in err and "Traceback" not in err
        assert "2 of 3 input(s) written" in err and "1 failed" in err
        assert sorted(os.listdir(d)) == ["r0_derivative.csv", "r1_derivative.csv"]
        y = read_table(files[1])["y"]
        np.testing.assert_array_equal(read_table(os.path.join(d, "r1_derivative.csv"))["y_derivative"],
                                      sihd.SIHD2(h=H).process(y).x2)


def test_many_no_clobber_without_force(tmp_path, files, capsys):
    d = str(tmp_path / "o")
    assert main(["differentiate", *files, "-c", "y", "--h", str(H), "--raw", "-o", d, "-q"]) == 0
    target = _out(d, files[1])
    with open(target, "w") as fh:
        fh.write("t,y\n0,1\n")
    before = {n: _bytes(os.path.join(d, n)) for n in os.listdir(d)}
    os.remove(_out(d, files[0]))
    assert main(["differentiate", *files, "-c", "y", "--h", str(H), "--raw", "-o", d, "-q"]) == 2
    err = capsys.readouterr().err
    assert f"{target}: already exists (use --force to replace it)" in err
    assert len([ln for ln in err.splitlines() if "already exists" in ln]) == 2
    assert _bytes(target) == before[os.path.basename(target)]   # untouched
    assert os.path.isfile(_out(d, files[0]))                     # the missing one was written
    assert main(["differentiate", *files, "-c", "y", "--h", str(H), "--raw", "-o", d, "-q", "--force"]) == 0
    assert list(read_table(target)) == ["t", "y", "y_value", "y_derivative"]


def test_directory_and_glob_inputs(tmp_path, files, capsys):
    src_dir = os.path.dirname(files[0])
    d1 = str(tmp_path / "from_dir")
    assert main(["differentiate", src_dir, "-c", "y", "--h", str(H), "--raw", "-o", d1, "-q"]) == 0
    assert sorted(os.listdir(d1)) == ["r0_derivative.csv", "r1_derivative.csv", "r2_derivative.npz"]
    d2 = str(tmp_path / "from_glob")
    assert main(["differentiate", os.path.join(src_dir, "*.csv"), "-c", "y", "--h", str(H), "--raw",
                 "-o", d2, "-q"]) == 0
    assert sorted(os.listdir(d2)) == ["r0_derivative.csv", "r1_derivative.csv"]
    for name in os.listdir(d2):
        assert _bytes(os.path.join(d1, name)) == _bytes(os.path.join(d2, name))
    # outputs written beside the inputs are not taken as inputs by a later run
    assert main(["differentiate", src_dir, "-c", "y", "--h", str(H), "--raw", "-o", src_dir, "-q"]) == 0
    assert main(["differentiate", src_dir, "-c", "y", "--h", str(H), "--raw", "-o", src_dir, "-q", "--force"]) == 0
    assert not any("_derivative_derivative" in n for n in os.listdir(src_dir))
    assert main(["differentiate", os.path.join(src_dir, "*.nothing"), "-c", "y", "--h", "1", "-o", d2]) == 2
    assert "matches no input file" in capsys.readouterr().err


@pytest.mark.parametrize("case, msg", [
    ("file", "is not one"),
    ("nested", "does not exist"),
    ("stdout", "give -o DIR"),
    ("missing-input", "no such file"),
    ("plot", "--plot draws one input"),
    ("stdin", "standard input"),
])
def test_many_inputs_argument_errors_exit_2_before_any_work(tmp_path, files, capsys, case, msg):
    outs = {"file": str(tmp_path / "in" / "r0.csv"), "nested": str(tmp_path / "a" / "b"), "stdout": "-"}
    inputs = list(files)
    extra = []
    if case == "missing-input":
        inputs.append(str(tmp_path / "typo.csv"))
    if case == "plot":
        extra = ["--plot", str(tmp_path / "p.png")]
    if case == "stdin":
        inputs.append("-")
    out = outs.get(case, str(tmp_path / "o"))
    before = sorted(os.listdir(tmp_path))
    assert main(["differentiate", *inputs, "-c", "y", "--h", str(H), "--raw", "-o", out, *extra]) == 2
    err = capsys.readouterr().err
    assert msg in err and "Traceback" not in err
    assert len([ln for ln in err.splitlines() if ln.strip()]) == 1
    assert sorted(os.listdir(tmp_path)) == before


def test_same_stem_twice_is_refused(tmp_path, files, capsys):
    other = tmp_path / "other"
    other.mkdir()
    twin = str(other / "r0.csv")
    write_table(twin, _signal(300, 9))
    assert main(["differentiate", files[0], twin, "-c", "y", "--h", str(H), "--raw", "-o", str(tmp_path / "o")]) == 2
    assert "would both be written to" in capsys.readouterr().err
    assert not os.path.exists(str(tmp_path / "o"))


def test_one_input_into_an_existing_directory(tmp_path, files):
    d = tmp_path / "dest"
    d.mkdir()
    assert main(["differentiate", files[2], "-c", "y", "--h", str(H), "--raw", "-o", str(d), "-q"]) == 0
    assert os.listdir(d) == ["r2_derivative.npz"]


def test_help_states_the_exit_codes(capsys):
    with pytest.raises(SystemExit):
        main(["differentiate", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "2 for a bad argument or input, and with several inputs when any of them failed" in out
    assert "--jobs" in out and "--raw" in out


# ------------------------------------------------------------------ --reference and --plot
def test_plot_and_reference(tmp_path, files, capsys):
    src = files[0]
    png = str(tmp_path / "fig.png")
    out = str(tmp_path / "o.csv")
    argv = ["differentiate", src, "-c", "y", "--h", str(H), "--param", "theta1=0.9", "--reference", "dy",
            "--plot", png, "-o", out]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert _bytes(png)[:8] == b"\x89PNG\r\n\x1a\n"
    tab = read_table(src)
    x2 = sihd.make("sihd2", H, theta1=0.9).process(tab["y"]).x2
    rmse = np.sqrt(np.mean((x2[350:] - tab["dy"][350:]) ** 2))
    assert f"y_derivative against dy: RMS error {rmse:.4g} over samples 350..699" in err
    assert list(read_table(out)) == ["t", "y", "y_value", "y_derivative"]  # the reference is not an output
    # no clobber of the figure: nothing is written
    os.remove(out)
    before = _bytes(png)
    assert main(argv + ["-q"]) == 2
    assert "fig.png: already exists" in capsys.readouterr().err
    assert _bytes(png) == before and not os.path.exists(out)
    assert main(argv + ["-q", "--force"]) == 0
    assert not [n for n in os.listdir(tmp_path) if n.endswith(".tmp")]


# ------------------------------------------------------------------ export-c: the same -o policy
def test_export_c_output_directory_policy(tmp_path, capsys):
    argv = ["export-c", "--method", "sihd2", "--h", "1e-3", "-q"]
    nested = tmp_path / "a" / "b"
    assert main(argv + ["-o", str(nested)]) == 2
    err = capsys.readouterr().err
    assert f"the parent directory {tmp_path / 'a'} does not exist" in err
    assert not (tmp_path / "a").exists()
    assert main(argv + ["-o", str(tmp_path / "a")]) == 0        # a missing directory whose parent exists
    assert sorted(os.listdir(tmp_path / "a")) == ["sihd_sihd2.c", "sihd_sihd2.h"]
    f = tmp_path / "file"
    f.write_text("x")
    assert main(argv + ["-o", str(f)]) == 2
    assert "exists and is not a directory" in capsys.readouterr().err


def test_default_tuning_to_stdout_saves_no_file(tmp_path, files, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["differentiate", files[0], "-c", "y", "--h", str(H), "-o", "-"]) == 0
    cap = capsys.readouterr()
    assert cap.out.splitlines()[0] == "t,y,y_value,y_derivative" and len(cap.out.splitlines()) == 701
    assert "parameters not saved (the output is standard output)" in cap.err
    assert sorted(os.listdir(tmp_path)) == ["in"]


def test_jobs_must_be_positive(tmp_path, files, capsys):
    assert main(["differentiate", *files, "-c", "y", "--h", str(H), "--raw", "-o", str(tmp_path / "o"), "-j", "0"]) == 2
    assert "--jobs 0: give an integer >= 1" in capsys.readouterr().err
    assert not os.path.exists(str(tmp_path / "o"))


def test_default_tuning_of_an_irregular_record_says_which_period(tmp_path, capsys):
    rng = np.random.default_rng(5)
    t = np.cumsum(H * (1 + 0.2 * rng.uniform(-1, 1, 800)))
    p = str(tmp_path / "irr.csv")
    write_table(p, {"t": t, "y": np.sin(2 * np.pi * 10.3 * t)})
    out = str(tmp_path / "o.csv")
    assert main(["differentiate", p, "-c", "y", "--time-column", "t", "-o", out]) == 0
    assert "at the median sampling period" in capsys.readouterr().err
    method, params = load_params(str(tmp_path / "o.params.toml"))
    h = params.pop("h")
    tab = read_table(p)
    # the median step, as the input gives it, taken in its 12-significant-digit form when that is
    # as near (decimal timestamps k*h): within half a unit of the 12th digit, 5e-12 relative
    assert h == pytest.approx(float(np.median(np.diff(tab["t"]))), rel=5e-12, abs=0)
    np.testing.assert_array_equal(read_table(out)["y_derivative"],
                                  sihd.make(method, h, **params).process(tab["y"], tab["t"]).x2)


def test_a_chosen_start_up_fit_is_written_and_repeats_the_run(tmp_path, capsys):
    """A ramp plus a little noise: the default tuning starts from the start-up fit; the parameter file
    holds init, init_samples and init_noise, so --params repeats the run bit for bit; export-c refuses that start."""
    rng = np.random.default_rng(3)
    n = 400
    t = H * np.arange(n)
    y = 20.0 * t - 4.0 * t * t + 1e-4 * rng.standard_normal(n)
    src = str(tmp_path / "ramp.csv")
    np.savetxt(src, np.c_[t, y], delimiter=",", header="t,y", comments="")
    out, out2 = str(tmp_path / "o.csv"), str(tmp_path / "o2.csv")
    assert main(["differentiate", src, "-c", "y", "--time-column", "t", "-o", out]) == 0
    err = capsys.readouterr().err
    pfile = str(tmp_path / "o.params.toml")
    method, params = load_params(pfile)
    assert params["init"] == "fit" and isinstance(params["init_samples"], int) and params["init_samples"] >= 3
    assert 0.0 < params["init_noise"] < 1e-3  # the record's noise level (1e-4 and the curvature's share)
    assert f"init=fit, init_samples={params['init_samples']}, init_noise=" in err
    assert main(["differentiate", src, "-c", "y", "--time-column", "t", "--params", pfile, "-o", out2, "-q"]) == 0
    assert _bytes(out) == _bytes(out2)
    est = sihd.make(method, params.pop("h"), **params).process(y, t)
    np.testing.assert_array_equal(read_table(out)["y_derivative"], est.x2)
    assert main(["export-c", "--params", pfile, "-o", str(tmp_path / "c")]) == 2
    assert "init='fit' cannot be exported to C" in capsys.readouterr().err
    assert main(["tune", src, "-c", "y", "--time-column", "t", "--params", pfile, "-o", str(tmp_path / "t.toml")]) == 2
    assert "init, init_noise, init_samples set the stream's start" in capsys.readouterr().err


def test_channels_starting_in_different_rows_start_from_their_first_sample(tmp_path, capsys):
    """The start-up fit is one for all channels of a stream: when the channels' first samples are in
    different rows, the default tuning keeps each channel's start at its first sample (and the run works)."""
    rng = np.random.default_rng(4)
    n = 400
    t = H * np.arange(n)
    a = 20.0 * t - 4.0 * t * t + 1e-4 * rng.standard_normal(n)
    b = 15.0 * t - 3.0 * t * t + 1e-4 * rng.standard_normal(n)
    b[:3] = np.nan
    src = str(tmp_path / "two.csv")
    np.savetxt(src, np.c_[t, a, b], delimiter=",", header="t,a,b", comments="")
    out = str(tmp_path / "o.csv")
    assert main(["differentiate", src, "--time-column", "t", "-c", "a", "-c", "b", "--nan-policy", "predict",
                 "-o", out]) == 0
    assert "its start chosen: from the first sample" in capsys.readouterr().err
    method, params = load_params(str(tmp_path / "o.params.toml"))
    assert "init" not in params
    got = np.genfromtxt(out, delimiter=",", names=True)
    assert np.all(np.isnan(got["b_derivative"][:3])) and np.all(np.isfinite(got["b_derivative"][3:]))
    # the same records with the fit allowed pick the fit (a ramp starts from it): what was held back is real
    ok = np.isfinite(b)
    _, p_fit, _ = default_tuning(None, np.c_[a, b][ok], H)
    assert p_fit.get("init") == "fit"


def test_band_runs_an_event_triggered_column_as_the_library_does(tmp_path, capsys):
    from sihd.signals.events import send_on_delta

    n = 500
    t = H * np.arange(n)
    y = np.sin(2 * np.pi * 2.0 * t)
    grid = send_on_delta(y, 0.05, h=H).grid()  # NaN where the sensor sent nothing
    src = str(tmp_path / "events.csv")
    np.savetxt(src, np.c_[t, grid], delimiter=",", header="t,y", comments="")
    prm = ["--param", "alpha=0.8", "--param", "mu=3", "--param", "theta1=0.5", "--param", "theta2=0.5"]
    out = str(tmp_path / "o.csv")
    assert main(["differentiate", src, "--h", str(H), "-c", "y", "--method", "sihd2", *prm,
                 "--nan-policy", "predict", "--band", "0.05", "-o", out, "--quiet"]) == 0
    got = np.genfromtxt(out, delimiter=",", names=True)["y_derivative"]
    want = sihd.SIHD2(h=H, alpha=0.8, mu=3.0, theta1=0.5, theta2=0.5, nan_policy="predict", band=0.05).process(
        grid).x2
    np.testing.assert_array_equal(got, want)
    plain = sihd.SIHD2(h=H, alpha=0.8, mu=3.0, theta1=0.5, theta2=0.5, nan_policy="predict").process(grid).x2
    assert not np.array_equal(got, plain)
    # checked where the library checks it, when the differentiator is made (a NaN cell without
    # --nan-policy predict is refused when the column is read, first): exit 2 and the message
    import re

    for argv, msg in ((["--band", "0.05"], r"nan.policy.predict"),
                      (["--nan-policy", "predict", "--band", "-1"], r"band=-1\.0 is out of range"),
                      (["--nan-policy", "predict", "--band", "0.05", "--method", "butterworth_lowpass_difference",
                        "--raw"], r"does not take band=")):
        base = ["differentiate", src, "--h", str(H), "-c", "y", "-o", str(tmp_path / "x.csv")]
        if "--method" not in argv:
            base += ["--method", "sihd2", *prm]
        assert main(base + argv) == 2
        assert re.search(msg, capsys.readouterr().err)
