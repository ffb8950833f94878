"""sihd differentiate / tune on users' files: missing data, time columns, the sampling period, Parquet."""

import os
import sys

import numpy as np
import pytest

import sihd
from sihd.cli import main
from sihd.io import read_table, write_table
from sihd.params_io import dump_params

H = 1e-3


def _csv(path, text):
    with open(path, "w") as fh:
        fh.write(text)
    return str(path)


def _signal(n=400):
    t = np.arange(n) * H
    return t, np.sin(2 * np.pi * 3 * t) + 0.5 * t


# ------------------------------------------------------------------ missing data
def test_missing_cells_raise_names_column_and_line(tmp_path, capsys):
    p = _csv(tmp_path / "m.csv", "t,y\n0,1\n0.001,\n0.002,3\n")
    out = str(tmp_path / "o.csv")
    assert main(["differentiate", "--raw", p, "-c", "y", "--h", "1e-3", "-o", out]) == 2
    err = capsys.readouterr().err
    assert "m.csv, line 3 (sample 1), column 'y': non-finite value 'nan'; use --nan-policy predict" in err
    assert not os.path.exists(out)


@pytest.mark.parametrize("cell", ["", "NA", "N/A", "NaN", "nan"])
def test_missing_samples_under_predict(tmp_path, cell):
    t, y = _signal()
    y_in = y.copy()
    rows = [f"{float(t[k])!r},{cell if k in (0, 1, 50, 51, 200) else repr(float(y[k]))}" for k in range(t.size)]
    y_in[[0, 1, 50, 51, 200]] = np.nan
    p = _csv(tmp_path / "m.csv", "t,y\n" + "\n".join(rows) + "\n")
    out = str(tmp_path / "o.csv")
    prm = ["--param", "theta1=0.5", "--param", "theta2=0.25"]
    assert main(["differentiate", p, "-c", "y", "--h", "1e-3", "--nan-policy", "predict", *prm, "-o", out, "-q"]) == 0
    got = read_table(out, allow_nonfinite=True)
    np.testing.assert_array_equal(got["y"], y_in)
    # a leading NaN: the state starts from the first sample, the estimates before it are NaN ...
    assert np.isnan(got["y_derivative"][:2]).all() and np.isnan(got["y_value"][:2]).all()
    # ... and from there on it is the stream started at that sample, bit for bit (inner NaNs: predicted)
    fresh = sihd.make("sihd2", H, nan_policy="predict", theta1=0.5, theta2=0.25).process(y_in[2:])
    np.testing.assert_array_equal(got["y_derivative"][2:], fresh.x2)
    assert np.isfinite(got["y_derivative"][2:]).all()


def test_pandas_csv_with_index_column_and_na(tmp_path):
    import pandas as pd  # a test dependency: absent, the test fails rather than skips
    t, y = _signal(100)
    df = pd.DataFrame({"t": t, "y": y})
    df.loc[0, "y"] = np.nan
    df.loc[40, "y"] = np.nan
    p = str(tmp_path / "pd.csv")
    df.to_csv(p, na_rep="NA")
    out = str(tmp_path / "o.csv")
    assert main(["differentiate", "--raw", p, "-c", "y", "--time-column", "t", "--nan-policy", "predict", "-o", out, "-q"]) == 0
    got = read_table(out, allow_nonfinite=True)
    assert np.isnan(got["y_derivative"][0]) and np.isfinite(got["y_derivative"][1:]).all()
    np.testing.assert_array_equal(got["t"], t)


def test_all_missing_column_is_refused(tmp_path, capsys):
    p = _csv(tmp_path / "m.csv", "y\nNA\n\nNaN\n")
    assert main(["differentiate", "--raw", p, "-c", "y", "--h", "1", "--nan-policy", "predict", "-o",
                 str(tmp_path / "o.csv")]) == 2
    assert "column 'y': every value is missing (NaN)" in capsys.readouterr().err


def test_tune_with_missing_samples(tmp_path, capsys):
    t, y = _signal(600)
    y[[0, 1, 100, 599]] = np.nan
    p = str(tmp_path / "m.csv")
    write_table(p, {"t": t, "y": y})
    out = str(tmp_path / "p.toml")
    args = ["tune", p, "-c", "y", "--h", "1e-3", "-o", out, "--maxiter", "2", "--popsize", "5"]
    assert main(args) == 2
    assert "line 2 (sample 0), column 'y': non-finite value 'nan'; use --nan-policy predict" in capsys.readouterr().err
    assert main([*args, "--nan-policy", "predict"]) == 0
    err = capsys.readouterr().err
    assert "tuning on rows 3..599 (dropped 2 leading and 1 trailing row(s) with missing samples); 1 missing" in err
    assert os.path.exists(out)


# ------------------------------------------------------------- time columns
def _jittered(rel, n=400):
    dt = np.full(n - 1, H)
    dt[123] = H * (1 + rel)
    dt[124] = H * (1 - rel)
    return np.concatenate([[0.0], np.cumsum(dt)])


@pytest.mark.parametrize("rel,regular", [(0.9e-3, True), (1.1e-3, False)])
def test_time_column_regular_within_tolerance_for_linear_baselines(tmp_path, capsys, rel, regular):
    t = _jittered(rel)
    y = np.sin(2 * np.pi * 3 * t)
    p = str(tmp_path / "j.csv")
    write_table(p, {"t": t, "y": y})
    out = str(tmp_path / "o.csv")
    method = "butterworth_lowpass_difference"
    assert main(["differentiate", "--raw", p, "-c", "y", "--time-column", "t", "-m", method, "-o", out]) == 0
    err = capsys.readouterr().err
    assert ("note:" in err) is (not regular)
    if not regular:
        assert "row 124" in err and f"{method} needs regular sampling and runs at the median period" in err
    got = read_table(out)
    h = float(np.median(np.diff(t)))
    h = float(f"{h:.12g}")
    np.testing.assert_array_equal(got["y_derivative"], sihd.make(method, h).process(y).x2)
    np.testing.assert_array_equal(got["t"], t)  # the file's own timestamps


def test_time_column_irregular_methods_get_the_timestamps(tmp_path):
    t = _jittered(5e-2)
    y = np.sin(2 * np.pi * 3 * t)
    p = str(tmp_path / "j.csv")
    write_table(p, {"t": t, "y": y})
    out = str(tmp_path / "o.csv")
    assert main(["differentiate", "--raw", p, "-c", "y", "--time-column", "t", "-o", out, "-q"]) == 0
    h = float(f"{float(np.median(np.diff(t))):.12g}")
    np.testing.assert_array_equal(read_table(out)["y_derivative"], sihd.make("sihd2", h).process(y, t).x2)


@pytest.mark.parametrize("rel,regular", [(0.9e-3, True), (1.1e-3, False)])
def test_tune_accepts_logger_jitter(tmp_path, capsys, rel, regular):
    t = _jittered(rel, 300)
    p = str(tmp_path / "j.csv")
    write_table(p, {"t": t, "y": np.sin(2 * np.pi * 3 * t)})
    out = str(tmp_path / "p.toml")
    assert main(["tune", p, "-c", "y", "--time-column", "t", "-o", out, "--maxiter", "2", "--popsize", "5"]) == 0
    err = capsys.readouterr().err
    assert ("tuning runs at the median period" in err) is (not regular)
    # the median step of the cumulated steps is H up to the rounding of the cumulated times
    # (spacing(0.4)/H = 6e-14 relative), and its 12-significant-digit form is H itself
    assert sihd.load_params(out)[1]["h"] == H


# --------------------------------------------------------- the sampling period
@pytest.fixture()
def params_2ms(tmp_path):
    p = str(tmp_path / "p.toml")
    dump_params(p, "sihd2", {"h": 2e-3, "theta1": 0.5, "theta2": 0.25})
    return p


def test_params_h_against_h_is_refused_unless_asked(tmp_path, capsys, params_2ms):
    t, y = _signal()
    src = str(tmp_path / "in.csv")
    write_table(src, {"t": t, "y": y})
    out = str(tmp_path / "o.csv")
    assert main(["differentiate", src, "-c", "y", "--h", "1e-3", "--params", params_2ms, "-o", out]) == 2
    err = capsys.readouterr().err
    assert f"the sampling period disagrees: the parameter file {params_2ms} gives h = 0.002 s but --h is 0.001 s" in err
    assert "--use-params-h" in err and not os.path.exists(out)
    assert main(["differentiate", src, "-c", "y", "--h", "1e-3", "--params", params_2ms, "--use-params-h",
                 "-o", out, "-q"]) == 0
    want = sihd.make("sihd2", 2e-3, theta1=0.5, theta2=0.25).process(y).x2
    np.testing.assert_array_equal(read_table(out)["y_derivative"], want)
    # --param h=... beside --h
    assert main(["differentiate", src, "-c", "y", "--h", "1e-3", "--param", "h=0.0005", "-o", out, "--force"]) == 2
    assert "--param gives h = 0.0005 s but --h is 0.001 s" in capsys.readouterr().err
    # agreeing values are fine
    assert main(["differentiate", src, "-c", "y", "--h", "0.002", "--params", params_2ms, "-o", out, "--force",
                 "-q"]) == 0


def test_params_h_against_time_column(tmp_path, capsys, params_2ms):
    t, y = _signal()
    src = str(tmp_path / "in.csv")
    write_table(src, {"t": t, "y": y})
    out = str(tmp_path / "o.csv")
    assert main(["differentiate", src, "-c", "y", "--time-column", "t", "--params", params_2ms, "-o", out]) == 2
    err = capsys.readouterr().err
    assert f"{params_2ms} gives h = 0.002 s but the time column 't' has a median step of 0.001 s" in err
    assert "off by their ratio (2)" in err
    assert main(["tune", src, "-c", "y", "--time-column", "t", "--params", params_2ms, "-o",
                 str(tmp_path / "t.toml")]) == 2
    assert "the time column 't' has a median step of 0.001 s" in capsys.readouterr().err
    assert main(["differentiate", src, "-c", "y", "--time-column", "t", "--params", params_2ms, "--use-params-h",
                 "-o", out, "-q"]) == 0
    want = sihd.make("sihd2", 2e-3, theta1=0.5, theta2=0.25).process(y, t).x2
    np.testing.assert_array_equal(read_table(out)["y_derivative"], want)
    # within the time column's tolerance: the column's period is used
    ok = str(tmp_path / "ok.toml")
    dump_params(ok, "sihd2", {"h": 1e-3 * (1 + 5e-4), "theta1": 0.5})
    assert main(["differentiate", src, "-c", "y", "--time-column", "t", "--params", ok, "-o", out, "--force",
                 "-q"]) == 0
    assert main(["differentiate", src, "-c", "y", "--h", "1e-3", "--use-params-h", "-o", out, "--force"]) == 2
    assert "--use-params-h: no h to use" in capsys.readouterr().err


# ------------------------------------------------------------------ Parquet
def test_parquet_in_and_out(tmp_path):
    import pyarrow  # noqa: F401  # a test dependency: absent, the test fails rather than skips
    t, y = _signal()
    src = str(tmp_path / "in.parquet")
    write_table(src, {"t": t, "y": y})
    out = str(tmp_path / "o.parquet")
    assert main(["differentiate", "--raw", src, "-c", "y", "--time-column", "t", "-o", out, "-q"]) == 0
    got = read_table(out)
    assert list(got) == ["t", "y", "y_value", "y_derivative"]
    np.testing.assert_array_equal(got["y_derivative"], sihd.make("sihd2", H).process(y, t).x2)


def test_parquet_without_pyarrow_exit_2_before_any_work(tmp_path, capsys, monkeypatch):
    t, y = _signal()
    src = str(tmp_path / "in.csv")
    write_table(src, {"t": t, "y": y})
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # as if pyarrow were not installed
    out = str(tmp_path / "o.parquet")
    assert main(["differentiate", "--raw", src, "-c", "y", "--h", "1e-3", "-o", out]) == 2
    err = capsys.readouterr().err
    assert "o.parquet: writing .parquet files needs the package pyarrow, which is not installed" in err
    assert "Traceback" not in err and not os.path.exists(out)
    pq = tmp_path / "in.parquet"
    pq.write_bytes(b"PAR1")
    assert main(["differentiate", "--raw", str(pq), "-c", "y", "--h", "1e-3", "-o", str(tmp_path / "o.csv")]) == 2
    assert "reading .parquet files needs the package pyarrow" in capsys.readouterr().err


def test_compiled_code_loaded_while_a_large_file_is_read_changes_nothing(tmp_path, monkeypatch):
    import sihd.cli._common as common

    t, y = _signal()
    src = str(tmp_path / "in.csv")
    write_table(src, {"t": t, "y": y})
    outs = []
    for limit in (1 << 40, 0):  # never, always
        monkeypatch.setattr(common, "_WARM_MIN_BYTES", limit)
        out = str(tmp_path / f"o{limit}.csv")
        assert main(["differentiate", src, "-c", "y", "--time-column", "t", "--param", "theta1=0.5", "-o", out,
                     "-q"]) == 0
        outs.append(open(out, "rb").read())
    assert outs[0] == outs[1]
    # parameters the method refuses: the warm-up stays silent, the command reports them once
    assert main(["differentiate", src, "-c", "y", "--h", "1e-3", "--param", "alpha=7", "-o",
                 str(tmp_path / "bad.csv")]) == 2


def test_time_column_of_dates_and_times(tmp_path):
    t, y = _signal(300)
    stamps = np.datetime64("2024-05-01T08:00:00", "ns") + (np.arange(t.size) * 1_000_000).astype("timedelta64[ns]")
    p = _csv(tmp_path / "dt.csv", "when,y\n" + "".join(f"{s},{float(v)!r}\n" for s, v in zip(stamps.astype(str), y)))
    out = str(tmp_path / "o.csv")
    assert main(["differentiate", "--raw", p, "-c", "y", "--time-column", "when", "-o", out, "-q"]) == 0
    got = read_table(out)
    secs = np.arange(t.size) * 1_000_000 / 1e9
    np.testing.assert_array_equal(got["t"], secs)  # seconds after the first timestamp
    np.testing.assert_array_equal(got["y_derivative"], sihd.make("sihd2", H).process(y, secs).x2)
