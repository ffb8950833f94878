"""End to end: sihd differentiate / tune / export-c on tiny files."""

import io
import os
import subprocess
import sys

import numpy as np
import pytest

import sihd
from sihd.cli import main
from sihd.io import read_table, write_table
from sihd.params_io import load_params

H = 1e-3


@pytest.fixture()
def signal_csv(tmp_path):
    t = np.arange(600) * H
    rng = np.random.default_rng(0)
    cols = {"time": t, "a": np.sin(2 * np.pi * 2 * t) + 1e-3 * rng.standard_normal(t.size),
            "b": t**2, "da": 4 * np.pi * np.cos(4 * np.pi * t)}
    p = str(tmp_path / "in.csv")
    write_table(p, cols)
    return p, cols


def test_differentiate_channels_match_api(tmp_path, signal_csv):
    src, cols = signal_csv
    before = open(src, "rb").read()
    out = str(tmp_path / "out.csv")
    rc = main(["differentiate", src, "--column", "a", "--column", "b", "--h", str(H), "--method", "sihd2",
               "--param", "theta1=0.5", "--param", "theta2=0.25", "-o", out, "-q"])
    assert rc == 0
    assert open(src, "rb").read() == before
    got = read_table(out)
    assert list(got) == ["t", "a", "a_value", "a_derivative", "b", "b_value", "b_derivative"]
    for c in ("a", "b"):
        est = sihd.make("sihd2", H, theta1=0.5, theta2=0.25).process(cols[c])
        np.testing.assert_array_equal(got[f"{c}_derivative"], est.x2)
        np.testing.assert_array_equal(got[f"{c}_value"], est.x1)
        np.testing.assert_array_equal(got[c], cols[c])
    np.testing.assert_array_equal(got["t"], np.arange(600) * H)  # k*h, written as repr(): the same bits
    # existing output: exit 2 and untouched; --force replaces it
    mtime = os.path.getmtime(out)
    assert main(["differentiate", src, "-c", "a", "--h", str(H), "-o", out, "-q"]) == 2
    assert os.path.getmtime(out) == mtime
    assert main(["differentiate", src, "-c", "a", "--h", str(H), "--raw", "-o", out, "-q", "--force"]) == 0
    assert list(read_table(out)) == ["t", "a", "a_value", "a_derivative"]


def test_differentiate_time_column_npz_and_stdio(tmp_path, signal_csv, monkeypatch, capsys):
    src, cols = signal_csv
    out = str(tmp_path / "o.npz")
    assert main(["differentiate", src, "-c", "b", "--time-column", "time", "--raw", "-o", out, "-q"]) == 0
    z = np.load(out)
    est = sihd.make("sihd2", H).process(cols["b"], cols["time"])
    np.testing.assert_array_equal(z["b_derivative"], est.x2)
    monkeypatch.setattr(sys, "stdin", io.StringIO(open(src).read()))
    assert main(["differentiate", "-", "-c", "a", "--h", str(H), "-o", "-", "-q"]) == 0
    text = capsys.readouterr().out
    assert text.splitlines()[0] == "t,a,a_value,a_derivative" and len(text.splitlines()) == 601


@pytest.mark.parametrize("args,msg", [
    (["-c", "zz", "--h", "1e-3"], "no column named 'zz'"),
    (["-c", "a"], "sampling period is unknown"),
    (["-c", "a", "--h", "1e-3", "--param", "bogus=1"], "unknown parameter"),
    (["-c", "a", "--h", "1e-3", "--param", "alpha=x"], "not a number"),
    (["-c", "a", "--h", "1e-3", "--param", "alpha=3"], "alpha=3 is out of range"),
    (["-c", "a", "--h", "1e-3", "--param", "alpha=3.0"], "alpha=3.0 is out of range"),
    (["-c", "a", "--h", "1e-3", "--method", "butterworth_lowpass_difference", "--param", "order=2.0"],
     "order=2.0 (float) is not an integer"),
    (["-c", "a", "--h", "-1"], "h=-1.0 is out of range"),
    (["-c", "a", "--h", "1e-3", "--method", "nope"], "unknown"),
])
def test_differentiate_bad_arguments_exit_2(tmp_path, signal_csv, capsys, args, msg):
    src, _ = signal_csv
    out = str(tmp_path / "o.csv")
    assert main(["differentiate", src, *args, "-o", out]) == 2
    err = capsys.readouterr().err
    assert msg in err and "Traceback" not in err
    assert not os.path.exists(out)


def test_malformed_file_exit_2_names_row_and_column(tmp_path, capsys):
    p = tmp_path / "bad.csv"
    p.write_text("t,y\n0,1\n1,oops\n")
    assert main(["differentiate", str(p), "-c", "y", "--h", "1", "-o", str(tmp_path / "o.csv")]) == 2
    assert "bad.csv, line 3, column 2 ('y'): not a number: 'oops'" in capsys.readouterr().err


@pytest.mark.parametrize("values,policy,msg", [
    ([1.0, np.inf, 2.0], "raise", "row 2 (sample 1), column 'y': non-finite value 'inf'; infinite samples are always rejected"),
    ([1.0, np.inf, 2.0], "predict", "row 2 (sample 1), column 'y': non-finite value 'inf'; infinite samples"),
    ([1.0, np.nan, 2.0], "raise", "row 2 (sample 1), column 'y': non-finite value 'nan'; use --nan-policy predict"),
    ([np.nan, np.nan, np.nan], "predict", "rows 1-3, column 'y': every value is missing (NaN): the column has no sample"),
])
def test_nonfinite_npz_names_file_row_column(tmp_path, capsys, values, policy, msg):
    p = str(tmp_path / "bad.npz")
    np.savez(p, y=np.array(values))
    before = sorted(os.listdir(tmp_path))
    out = str(tmp_path / "o.csv")
    assert main(["differentiate", p, "-c", "y", "--h", "1e-3", "--nan-policy", policy, "-o", out]) == 2
    err = capsys.readouterr().err
    assert f"{p}, {msg}" in err and "Traceback" not in err and "np.float64" not in err
    assert sorted(os.listdir(tmp_path)) == before


def test_nonfinite_csv_cell_under_predict_and_in_tune(tmp_path, capsys):
    p = tmp_path / "bad.csv"
    p.write_text("# a comment line\ny\n1\n2\ninf\nnan\n")
    out = str(tmp_path / "o")
    assert main(["differentiate", str(p), "-c", "y", "--h", "1", "--nan-policy", "predict", "-o", out]) == 2
    assert "bad.csv, line 5 (sample 2), column 'y': non-finite value 'inf'" in capsys.readouterr().err
    p.write_text("y\n1\n2\nnan\n" + "3\n" * 20)
    assert main(["tune", str(p), "-c", "y", "--h", "1", "-o", out]) == 2
    err = capsys.readouterr().err
    assert "bad.csv, line 4 (sample 2), column 'y': non-finite value 'nan'; use --nan-policy predict" in err
    assert not os.path.exists(out)


@pytest.mark.parametrize("times,msg", [
    ("0\n1\n2\n3\ninf", "line 6 (sample 4), column 't': non-finite value 'inf'; every timestamp must be a finite"),
    ("-inf\n1\n2\n3\n4", "line 2 (sample 0), column 't': non-finite value '-inf'"),
    ("-1e308\n1e308\n1.5e308\n1.6e308\n1.7e308", "column 't', row 1: the step t[1] - t[0] = 1e+308 - -1e+308 overflows"),
])
@pytest.mark.parametrize("command", ["differentiate", "tune"])
def test_bad_timestamps_name_the_file_and_place(tmp_path, capsys, times, msg, command):
    import warnings

    p = tmp_path / "t.csv"
    p.write_text("t,y\n" + "".join(f"{t},{i}\n" for i, t in enumerate(times.split("\n"))))
    out = str(tmp_path / "o")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow warning on the way
        assert main([command, str(p), "-c", "y", "--time-column", "t", "-o", out]) == 2
    err = capsys.readouterr().err
    assert f"t.csv{':' if msg.startswith('column') else ','} {msg}" in err and "np.float64" not in err
    assert not os.path.exists(out)


def test_tune_with_and_without_reference_then_reuse(tmp_path, signal_csv, capsys):
    src, cols = signal_csv
    p_ref = str(tmp_path / "ref.toml")
    png = str(tmp_path / "fit.png")
    assert main(["tune", src, "-c", "a", "--h", str(H), "--reference", "da", "-m", "sihd2", "-o", p_ref,
                 "--maxiter", "4", "--popsize", "5", "--plot", png]) == 0
    out = capsys.readouterr().out
    assert "SSE vs reference" in out and "quality: RMS error" in out
    method, params = load_params(p_ref)
    assert method == "sihd2" and params["h"] == H and params["lambda1"] == 1e6
    assert open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    # the written parameters reproduce the printed criterion
    crit = float(out.split("SSE vs reference: ")[1].split()[0])
    h = params.pop("h")
    x2 = sihd.make(method, h, **params).process(cols["a"]).x2
    # the criterion is printed with 6 significant digits (half a unit of the 6th: 5e-6 relative); the
    # mean of every sample's square (the default start, 0) summed in another order adds (600 + 4)*eps
    rel = 5e-6 + 604 * float(np.finfo(np.float64).eps)
    assert np.mean((x2 - cols["da"]) ** 2) == pytest.approx(crit, rel=rel, abs=0)
    # reference-free
    p_free = str(tmp_path / "free.toml")
    assert main(["tune", src, "-c", "a", "--time-column", "time", "-m", "sihd2", "-o", p_free, "--maxiter", "3",
                 "--popsize", "5", "-q", "--fix", "alpha=0.8"]) == 0
    m2, pr2 = load_params(p_free)
    assert pr2["alpha"] == 0.8 and pr2["h"] == H
    # the file feeds differentiate and export-c
    assert main(["differentiate", src, "-c", "a", "--params", p_free, "-o", str(tmp_path / "d.csv"), "-q"]) == 0
    assert main(["export-c", "--params", p_free, "-o", str(tmp_path / "c"), "-q"]) == 0
    assert sorted(os.listdir(tmp_path / "c")) == ["sihd_sihd2.c", "sihd_sihd2.h"]
    assert main(["export-c", "--params", p_free, "-o", str(tmp_path / "c"), "-q"]) == 2
    assert main(["export-c", "--params", p_free, "--method", "sihd1", "-o", str(tmp_path / "c2")]) == 2
    assert main(["tune", src, "-c", "a", "--h", str(H), "-o", p_free, "-q", "--maxiter", "2"]) == 2


def test_export_c_with_a_band(tmp_path, capsys):
    out = tmp_path / "c"
    assert main(["export-c", "--method", "sihd2", "--h", "1e-3", "--band", "0.01", "-o", str(out), "-q"]) == 0
    header = (out / "sihd_sihd2.h").read_text()
    assert "sent;" in header and "within\n * 0.01 of the last one received" in header
    assert main(["export-c", "--method", "sihd2", "--h", "1e-3", "--band", "-1", "-o", str(tmp_path / "d")]) == 2
    assert "band=-1.0 is out of range" in capsys.readouterr().err
    assert not os.path.exists(tmp_path / "d")
    assert main(["export-c", "--method", "sihd2", "--h", "1e-3", "-o", str(tmp_path / "e"), "-q"]) == 0
    assert "sent" not in (tmp_path / "e" / "sihd_sihd2.h").read_text()


def test_export_c_with_timestamps(tmp_path, capsys):
    out = tmp_path / "c"
    assert main(["export-c", "--method", "sihd3", "--h", "1e-3", "--timestamps", "-o", str(out), "-q"]) == 0
    header = (out / "sihd_sihd3.h").read_text()
    assert "double sihd_sihd3_step_at(sihd_sihd3_state *s, double y, double t);" in header
    assert "sihd_sihd3_consts(" in (out / "sihd_sihd3.c").read_text()
    assert main(["export-c", "--method", "kalman_ca", "--h", "1e-3", "--timestamps", "-o", str(tmp_path / "d")]) == 2
    assert "method 'kalman_ca' needs regular sampling" in capsys.readouterr().err
    assert not os.path.exists(tmp_path / "d")
    assert main(["export-c", "--method", "implicit_homogeneous", "--h", "1e-3", "--timestamps",
                 "-o", str(tmp_path / "e")]) == 2
    assert "written by hand with the constants of one period" in capsys.readouterr().err
    assert not os.path.exists(tmp_path / "e" / "sihd_implicit_homogeneous.h")


def test_tune_bad_arguments(tmp_path, signal_csv, capsys):
    src, _ = signal_csv
    o = str(tmp_path / "p.toml")
    assert main(["tune", src, "-c", "a", "-c", "b", "--h", "1e-3", "-r", "da", "-o", o]) == 2
    assert "one --reference per --column" in capsys.readouterr().err
    assert main(["tune", src, "-c", "a", "--h", "1e-3", "--fix", "nope=1", "-o", o]) == 2
    assert not os.path.exists(o)


def test_console_script_exit_codes(tmp_path, signal_csv):
    src, _ = signal_csv
    r = subprocess.run([sys.executable, "-m", "sihd.cli", "differentiate", src, "-c", "nope", "--h", "1e-3",
                        "-o", "-"], capture_output=True, text=True)
    assert r.returncode == 2 and "no column named 'nope'" in r.stderr and "Traceback" not in r.stderr
    assert r.stdout == ""
    r = subprocess.run([sys.executable, "-m", "sihd.cli", "differentiate", src, "-c", "a"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr


def test_closed_pipe_on_stdout_is_not_an_error(tmp_path):
    # `sihd differentiate ... -o - | head`: the reader leaves early; sihd stops quietly
    n = 200_000
    path = tmp_path / "big.csv"
    write_table(path, {"t": np.arange(n) * 1e-3, "y": np.sin(np.arange(n) * 1e-3)})
    p = subprocess.Popen([sys.executable, "-m", "sihd.cli", "differentiate", str(path), "-c", "y", "--h", "1e-3",
                          "--raw", "-o", "-"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert p.stdout.readline().startswith(b"t,")
    p.stdout.close()
    err = p.stderr.read().decode()
    p.wait(timeout=120)
    assert p.returncode == 141, err
    assert err == ""


# ------------------------------------------------------------------ the CLI package
_PROBE = """
import json, sys
from sihd.cli import main
try:
    code = main(sys.argv[1:])
except SystemExit as exc:
    code = exc.code
print(json.dumps({"code": code, "modules": sorted(sys.modules)}), file=sys.stderr)
"""

#: modules no help text needs: the experiments, the tuner, the theory, the figures
# the tuner (the search spaces, sihd.space, are a leaf the method classes build theirs from)
_HEAVY = ("sihd.experiments", "sihd.plots", "sihd.tuning.registry", "sihd.tuning.objectives",
          "sihd.tuning.optimizer", "sihd.tuning.criteria", "sihd.tuning.sensitivity", "sihd.theory",
          "sihd.export_c",
          "scipy.optimize", "matplotlib")


def _imported_by(*argv):
    import json

    r = subprocess.run([sys.executable, "-c", _PROBE, *argv], capture_output=True, text=True, timeout=120)
    got = json.loads(r.stderr.strip().splitlines()[-1])
    return got["code"], r.stdout, set(got["modules"])


@pytest.mark.parametrize("argv, own", [(("--help",), None), (("differentiate", "--help"), "sihd.cli.differentiate")])
def test_help_imports_only_the_command_asked_for(argv, own):
    """``sihd --help`` imports no sub-command module, ``sihd differentiate --help`` only its own and the
    shared helpers: neither imports the experiments, the tuner, scipy.optimize or matplotlib."""
    from sihd.cli import COMMANDS

    code, out, modules = _imported_by(*argv)
    assert code == 0 and out.startswith("usage: sihd")
    heavy = sorted(m for m in modules if m.startswith(_HEAVY))
    assert heavy == [], heavy
    commands = {mod for mod, _ in COMMANDS.values()}
    assert {m for m in modules if m in commands} == ({own} if own else set())
    if own is None:
        assert not any(m.startswith("sihd.cli.") for m in modules)
        for name, (_, helptext) in COMMANDS.items():  # every command is listed with its one-line help
            assert name in out and helptext.split()[0] in out


def test_every_command_parses_and_the_full_parser_builds():
    """The parser of one command (what ``main`` builds) and the parser of all agree on each command."""
    from sihd.cli import COMMANDS, build_parser

    parser = build_parser()
    for name in COMMANDS:
        one = build_parser([name]).parse_args([name] + _MINIMAL[name])
        assert one.command == name and vars(one) == vars(parser.parse_args([name] + _MINIMAL[name]))


_MINIMAL = {"reproduce": [], "theory": [], "bench": [], "differentiate": ["x.csv", "-c", "y", "-o", "o.csv"],
            "tune": ["x.csv", "-c", "y", "-o", "p.toml"], "export-c": ["-o", "d"]}


@pytest.mark.parametrize("with_reference", [False, True])
def test_tune_without_method_refuses_a_params_file_without_one(tmp_path, signal_csv, capsys, with_reference):
    # the file's parameters are one method's: without --method (and none in the file) they are refused, with a
    # reference as without one, before anything is tuned
    src, _ = signal_csv
    pf = tmp_path / "p.toml"
    pf.write_text("[params]\nalpha = 0.8\n")
    out = tmp_path / "o.toml"
    argv = ["tune", src, "--column", "a", "--time-column", "time", "--params", str(pf), "-o", str(out)]
    assert main(argv + (["--reference", "da"] if with_reference else [])) == 2
    assert "parameter(s) ['alpha'] are one method's: give --method" in capsys.readouterr().err
    assert not out.exists()
