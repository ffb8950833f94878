"""pandas input: sihd.differentiate returns the same kind with the same index; process takes Series and DataFrames."""

import subprocess
import sys
import warnings

import numpy as np
import pandas as pd  # a test dependency: absent, this module fails rather than skips
import pytest

import sihd

H = 1e-3
P = dict(theta1=0.5, theta2=0.25)


def _y(n=300):
    k = np.arange(n)
    return np.sin(2 * np.pi * 3 * k * H) + 0.2 * k * H


def test_import_sihd_imports_neither_pandas_nor_pyarrow():
    code = "import sys, sihd; sihd.differentiate([0.0, 1.0, 2.0], h=1.0); " \
           "print('pandas' in sys.modules, 'pyarrow' in sys.modules)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.split() == ["False", "False"]


def test_series_keeps_index_and_name():
    y = _y()
    idx = pd.Index(np.arange(y.size) * 10 + 7, name="k")
    s = pd.Series(y, index=idx, name="angle")
    d = sihd.differentiate(s, H, **P)
    assert isinstance(d, pd.Series) and d.name == "angle" and d.index.equals(idx)
    np.testing.assert_array_equal(d.to_numpy(), sihd.differentiate(y, H, **P))
    with pytest.raises(TypeError, match="needs h"):
        sihd.differentiate(s)  # no time in a numeric index: h is required


def test_dataframe_one_column_per_input_column():
    y = _y()
    df = pd.DataFrame({"a": y, "b": 2 * y, "c": y ** 2}, index=pd.RangeIndex(5, 5 + y.size))
    d = sihd.differentiate(df, H, **P)
    assert isinstance(d, pd.DataFrame) and list(d.columns) == ["a", "b", "c"] and d.index.equals(df.index)
    for c in "abc":
        np.testing.assert_array_equal(d[c].to_numpy(), sihd.differentiate(df[c].to_numpy(), H, **P))


def test_regular_datetime_index_gives_h_and_checks_it():
    y = _y()
    idx = pd.date_range("2024-05-01 08:00", periods=y.size, freq="1ms")
    s = pd.Series(y, index=idx)
    d = sihd.differentiate(s, **P)  # h from the index
    assert d.index.equals(idx)
    np.testing.assert_array_equal(d.to_numpy(), sihd.make("sihd2", H, **P).process(y).x2)
    np.testing.assert_array_equal(sihd.differentiate(s, H * (1 + 5e-4), **P).to_numpy(),
                                  sihd.make("sihd2", H * (1 + 5e-4), **P).process(y).x2)
    with pytest.raises(ValueError, match=r"h=0\.002 s disagrees with the median step of the timestamps, 0\.001 s"):
        sihd.differentiate(s, 2e-3)
    # a linear baseline runs on a regular index
    got = sihd.differentiate(s, method="butterworth_lowpass_difference")
    np.testing.assert_array_equal(got.to_numpy(), sihd.make("butterworth_lowpass_difference", H).process(y).x2)


def test_datetime_index_as_seconds_after_the_first():
    y = _y(200)
    rng = np.random.default_rng(0)
    ns = np.cumsum(np.r_[0, rng.integers(500_000, 1_500_000, y.size - 1)])  # irregular, whole nanoseconds
    idx = pd.DatetimeIndex(np.datetime64("2023-01-01T00:00:00", "ns") + ns.astype("timedelta64[ns]"), tz="UTC")
    s = pd.Series(y, index=idx)
    t = ns / 1e9  # the seconds the index stands for
    d = sihd.differentiate(s, **P)
    h = float(np.median(np.diff(t)))
    np.testing.assert_array_equal(d.to_numpy(), sihd.make("sihd2", float(f"{h:.12g}"), **P).process(y, t).x2)
    # a method that needs regular sampling: no period is read from the irregular timestamps, h must be given
    with pytest.raises(ValueError, match="the timestamps are not regular"):
        sihd.differentiate(s, method="kalman_ca")
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        b = sihd.differentiate(s, h, method="kalman_ca")
    assert any("needs regular sampling and runs at h" in str(w.message) for w in got)
    assert b.index.equals(idx)
    # datetime64 timestamps given as t
    np.testing.assert_array_equal(sihd.differentiate(y, t=idx.tz_localize(None).to_numpy(), **P), d.to_numpy())


def test_process_takes_series_and_dataframes():
    y = _y()
    est = sihd.make("sihd2", H, **P).process(pd.Series(y))
    assert isinstance(est, sihd.Estimate)
    np.testing.assert_array_equal(est.x2, sihd.make("sihd2", H, **P).process(y).x2)
    df = pd.DataFrame({"a": y, "b": -y})
    est = sihd.make("sihd2", H, **P).process(df)
    assert est.x.shape == (y.size, 2, 2)
    np.testing.assert_array_equal(est.x2[:, 1], sihd.make("sihd2", H, **P).process(-y).x2)
    with pytest.raises(TypeError, match="column 'c' of the DataFrame must hold real numbers"):
        sihd.make("sihd2", H).process(pd.DataFrame({"a": y[:3], "c": ["x", "y", "z"]}))
    idx = pd.date_range("2024-01-01", periods=y.size, freq="2ms")
    with pytest.raises(ValueError, match=r"h=0\.001 s disagrees with the median step"):
        sihd.make("sihd2", H).process(pd.Series(y, index=idx))


def test_process_blocks_of_an_irregular_datetime_index_continue_the_stream():
    y = _y(400)
    rng = np.random.default_rng(2)
    ns = np.cumsum(np.r_[0, rng.integers(700_000, 1_300_000, y.size - 1)])
    idx = pd.DatetimeIndex(np.datetime64("2022-06-01", "ns") + ns.astype("timedelta64[ns]"))
    s = pd.Series(y, index=idx)
    whole = sihd.make("sihd2", H, **P).process(s).x2
    d = sihd.make("sihd2", H, **P)
    parts = np.concatenate([d.process(s.iloc[:150]).x2, d.process(s.iloc[150:]).x2])
    np.testing.assert_array_equal(parts, whole)
    np.testing.assert_array_equal(whole, sihd.make("sihd2", H, **P).process(y, ns / 1e9).x2)


def test_dataframe_datetime_column_is_the_time_and_is_kept():
    y = _y()
    when = pd.date_range("2024-02-02", periods=y.size, freq="1ms")
    df = pd.DataFrame({"when": when, "y": y})
    d = sihd.differentiate(df, **P)
    assert list(d.columns) == ["when", "y"] and d["when"].equals(df["when"])
    np.testing.assert_array_equal(d["y"].to_numpy(), sihd.make("sihd2", H, **P).process(y).x2)
    with pytest.raises(TypeError, match="2 datetime columns"):
        sihd.differentiate(df.assign(other=when), **P)


def test_missing_values_in_pandas_follow_nan_policy():
    y = _y()
    s = pd.Series(y, dtype="Float64")
    s.iloc[0] = pd.NA
    s.iloc[10] = pd.NA
    with pytest.raises(ValueError):
        sihd.differentiate(s, H, **P)
    d = sihd.differentiate(s, H, nan_policy="predict", **P)
    assert np.isnan(d.iloc[0]) and np.isfinite(d.iloc[1:].to_numpy()).all()
    yy = y.copy()
    yy[10] = np.nan
    np.testing.assert_array_equal(d.iloc[1:].to_numpy(dtype=float),
                                  sihd.make("sihd2", H, nan_policy="predict", **P).process(yy[1:]).x2)
