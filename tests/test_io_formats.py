"""sihd.io's CSV engines (pyarrow and the reader in Python), missing cells, Parquet, progress bars."""

import math
import os
import sys

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import sihd.io as sio
from sihd.errors import InputError
from sihd.io import read_table, write_table


@pytest.fixture(params=["pyarrow", "python"])
def engine(request, monkeypatch):
    """Every CSV test runs with pyarrow and with the reader and writer in Python."""
    if request.param == "pyarrow":
        import pyarrow  # noqa: F401  # a test dependency: absent, the test fails rather than skips
    else:
        monkeypatch.setitem(sys.modules, "pyarrow", None)  # as if pyarrow were not installed
    return request.param


def _bits(a):
    return np.asarray(a, dtype=np.float64).view(np.int64)


EDGES = np.array([0.1, 1 / 3, 1e-5, 1e16, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, -0.0, 0.0,
                  -2.5e-310, 123456789012345678.0, 1e22, 9007199254740993.0, 0.30000000000000004])


def test_round_trip_is_bitwise(tmp_path, engine):
    rng = np.random.default_rng(3)
    cols = {"t": np.arange(1000) * 1e-3, "y": rng.standard_normal(1000) * 10.0 ** rng.integers(-300, 300, 1000),
            "e": np.resize(EDGES, 1000)}
    p = str(tmp_path / "a.csv")
    write_table(p, cols)
    back = read_table(p)
    assert list(back) == ["t", "y", "e"]
    for k in cols:
        np.testing.assert_array_equal(_bits(back[k]), _bits(cols[k]))  # -0.0 and subnormals included


def test_blocks_written_in_parallel_keep_their_order(tmp_path, engine, monkeypatch):
    """Blocks of rows are formatted on several threads, written in order: the file is the same bytes
    as one block would give, and reads back bit for bit."""
    rng = np.random.default_rng(4)
    n = 2500
    cols = {"k": np.arange(n, dtype=np.float64), "y": rng.standard_normal(n) * 10.0 ** rng.integers(-30, 30, n)}
    whole = str(tmp_path / "whole.csv")
    write_table(whole, cols)
    monkeypatch.setattr(sio._writer, "_WRITE_BLOCK", 97)  # 26 blocks, more than the threads formatting them
    blocks = str(tmp_path / "blocks.csv")
    write_table(blocks, cols)
    with open(whole, "rb") as a, open(blocks, "rb") as b:
        assert a.read() == b.read()
    back = read_table(blocks)
    for k in cols:
        np.testing.assert_array_equal(_bits(back[k]), _bits(cols[k]))


def test_round_trip_non_finite(tmp_path, engine):
    v = np.array([1.0, np.nan, np.inf, -np.inf, -0.0])
    p = str(tmp_path / "nf.csv")
    write_table(p, {"v": v})
    back = read_table(p, allow_nonfinite=True)["v"]
    assert np.isnan(back[1]) and np.array_equal(_bits(back[[0, 2, 3, 4]]), _bits(v[[0, 2, 3, 4]]))


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False, width=64), min_size=1, max_size=40))
def test_round_trip_property_both_engines(tmp_path_factory, values):
    v = np.array(values)
    for arrow in (True, False):
        p = str(tmp_path_factory.mktemp("rt") / "v.csv")
        with pytest.MonkeyPatch.context() as mp:
            if not arrow:
                mp.setitem(sys.modules, "pyarrow", None)  # as if pyarrow were not installed
            write_table(p, {"v": v, "w": v[::-1]})
            back = read_table(p)
        assert np.array_equal(_bits(back["v"]), _bits(v)) and np.array_equal(_bits(back["w"]), _bits(v[::-1]))


def _significant(text: str) -> int:
    mant = text.lower().lstrip("+-").split("e")[0].replace(".", "").lstrip("0").rstrip("0")
    return max(1, len(mant))


def test_numbers_written_in_shortest_form(tmp_path, engine):
    rng = np.random.default_rng(1)
    v = np.concatenate([EDGES, rng.standard_normal(200), np.arange(200) * 1e-3])
    p = str(tmp_path / "s.csv")
    write_table(p, {"v": v})
    cells = open(p).read().split("\n")[1:-1]
    assert len(cells) == v.size
    for cell, x in zip(cells, v):
        assert float(cell) == x
        assert _significant(cell) <= _significant(repr(float(x)))  # never more digits than needed
    assert cells[0] == "0.1" and cells[EDGES.size + 200 + 1] == "0.001"
    # 17 significant digits would be needed by none of 0.1, 0.001, ...: the file is shorter than with %.17g
    assert os.path.getsize(p) < sum(len(f"{x:.17g}") + 1 for x in v) + 2


@pytest.mark.parametrize("text,match", [
    ("t,y\n1,2\n3,abc\n", r"bad\.csv, line 3, column 2 \('y'\): not a number: 'abc'"),
    ("t,y\n1,2\n3\n", r"bad\.csv, line 3: ragged row with 1 cell"),
    ("t,y\n1,2\n3,\n", r"line 3, column 2 \('y'\): empty cell"),
    ("t,y\n1,2\n3,NA\n", r"line 3, column 2 \('y'\): missing value 'NA'"),
    ("t,y\n1,2\n3,nan\n", r"line 3, column 2 \('y'\): non-finite value 'nan'"),
    ("t,y\n1,2\n\n3,4\n4,x\n", r"line 5, column 2 \('y'\): not a number: 'x'"),
    ("t,y\n1,2\n3,4,5\n", r"line 3: ragged row with 3 cell"),
    ("t,y\n1,inf\n", r"line 2, column 2 \('y'\): non-finite"),
    ("t,y\n", r"no data rows"),
    ("t,t\n1,2\n", r"appears twice"),
    ("t,,y\n1,2,3\n", r"line 1: header cell 2 is empty"),
])
def test_both_engines_give_the_same_located_errors(tmp_path, engine, text, match):
    p = str(tmp_path / "bad.csv")
    with open(p, "w") as fh:
        fh.write(text)
    with pytest.raises(InputError, match=match):
        read_table(p)


@pytest.mark.parametrize("cell", ["", "NA", "N/A", "NaN", "nan", "null", "-nan"])
def test_missing_cells_read_as_nan(tmp_path, engine, cell):
    p = str(tmp_path / "m.csv")
    with open(p, "w") as fh:
        fh.write(f"t,y\n0,{cell}\n1,2\n2,{cell}\n3,4\n")
    got = read_table(p, allow_nonfinite=True)
    assert np.isnan(got["y"][[0, 2]]).all() and got["y"][[1, 3]].tolist() == [2.0, 4.0]
    assert got["t"].tolist() == [0.0, 1.0, 2.0, 3.0]


def test_pandas_index_column_is_left_out(tmp_path, engine):
    import pandas as pd  # a test dependency: absent, the test fails rather than skips
    df = pd.DataFrame({"t": np.arange(5) * 0.1, "y": [np.nan, 1.0, np.nan, 3.0, 4.5]})
    p = str(tmp_path / "pd.csv")
    df.to_csv(p)  # header ",t,y"; missing values as empty cells
    assert open(p).readline().startswith(",t,y")
    got = read_table(p, allow_nonfinite=True)
    assert list(got) == ["t", "y"]
    np.testing.assert_array_equal(_bits(got["t"]), _bits(df["t"].to_numpy()))
    np.testing.assert_array_equal(got["y"], df["y"].to_numpy())  # NaN where pandas wrote an empty cell
    df.to_csv(p, na_rep="NA")
    np.testing.assert_array_equal(read_table(p, ["y"], allow_nonfinite=True)["y"], df["y"].to_numpy())
    with pytest.raises(InputError, match=r"no column named ''"):
        read_table(p, [""], allow_nonfinite=True)


def test_lines_of_the_rows_with_either_engine(tmp_path, engine):
    p = str(tmp_path / "l.csv")
    with open(p, "w") as fh:
        fh.write("t,y\n0,1\n1,2\n2,3\n")
    lines = []
    read_table(p, lines=lines)
    assert lines == [2, 3, 4]
    with open(p, "w") as fh:
        fh.write("# note\nt,y\n0,1\n\n1,2\n")
    lines = []
    read_table(p, lines=lines)
    assert lines == [3, 5]


def test_crlf_bom_and_spaces(tmp_path, engine):
    p = tmp_path / "w.csv"
    p.write_bytes(b"\xef\xbb\xbft , y\r\n0, 1.5\r\n1 ,2.5\r\n")
    got = read_table(str(p))
    assert got["t"].tolist() == [0.0, 1.0] and got["y"].tolist() == [1.5, 2.5]


def test_parquet_round_trip(tmp_path):
    import pyarrow  # noqa: F401  # a test dependency: absent, the test fails rather than skips
    rng = np.random.default_rng(0)
    cols = {"t": np.arange(100) * 1e-3, "y": rng.standard_normal(100), "e": np.resize(EDGES, 100)}
    cols["y"][3] = np.nan
    p = str(tmp_path / "a.parquet")
    write_table(p, cols)
    back = read_table(p, allow_nonfinite=True)
    for k in cols:
        np.testing.assert_array_equal(_bits(back[k]), _bits(cols[k]))
    with pytest.raises(InputError, match=r"a\.parquet, row 4 \(sample 3\), column 'y': non-finite value 'nan'"):
        read_table(p, ["y"])
    with pytest.raises(InputError, match=r"no column named 'zz'"):
        read_table(p, ["zz"])


def test_parquet_nulls_integers_and_timestamps(tmp_path):
    import pyarrow as pa  # a test dependency: absent, the test fails rather than skips
    import pyarrow.parquet as pq

    base = np.datetime64("2024-03-01T12:00:00", "ns")
    stamps = base + np.array([0, 1_000_000, 2_000_000, 3_000_001], dtype="timedelta64[ns]")
    table = pa.table({"when": pa.array(stamps), "n": pa.array([1, 2, None, 4], pa.int64()),
                      "label": pa.array(["a", "b", "c", "d"])})
    p = str(tmp_path / "x.parquet")
    pq.write_table(table, p)
    got = read_table(p, ["when", "n"], allow_nonfinite=True)
    assert got["when"].tolist() == [0.0, 0.001, 0.002, 0.003000001]  # seconds after the first timestamp
    assert got["n"][[0, 1, 3]].tolist() == [1.0, 2.0, 4.0] and np.isnan(got["n"][2])
    assert list(read_table(p, allow_nonfinite=True)) == ["when", "n"]  # the text column is no numeric column
    with pytest.raises(InputError, match=r"'label' is not a non-empty real numeric array"):
        read_table(p, ["label"])


def test_parquet_without_pyarrow_names_the_package(tmp_path, monkeypatch):
    p = str(tmp_path / "a.parquet")
    with open(p, "wb") as fh:
        fh.write(b"PAR1")
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # as if pyarrow were not installed
    with pytest.raises(InputError, match=r"a\.parquet: reading \.parquet files needs the package pyarrow"):
        read_table(p)
    with pytest.raises(InputError, match=r"writing \.parquet files needs the package pyarrow"):
        write_table(str(tmp_path / "o.parquet"), {"a": [1.0]})
    assert not os.path.exists(tmp_path / "o.parquet")


def test_progress_bars_for_large_tables(tmp_path, engine, monkeypatch, capsys):
    for where in (sio._formats, sio._readers):  # the bar, and the reader that sizes it from the bytes
        monkeypatch.setattr(where, "_BAR_MIN_ROWS", 1000)
    n = 3000
    p = str(tmp_path / "big.csv")
    write_table(p, {"t": np.arange(n) * 1.0, "y": np.ones(n)}, progress=True)
    assert "writing big.csv" in capsys.readouterr().err
    got = read_table(p, progress=True)
    err = capsys.readouterr().err
    assert got["t"].shape == (n,)
    if engine == "pyarrow":  # the reader in Python parses the whole text at once
        assert "reading big.csv" in err
    write_table(str(tmp_path / "small.csv"), {"y": np.ones(10)}, progress=True)
    read_table(str(tmp_path / "small.csv"), progress=True)
    assert capsys.readouterr().err == ""  # no bar for a small table
    write_table(str(tmp_path / "quiet.csv"), {"y": np.ones(n)})
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("rel,regular", [(0.9e-3, True), (1.1e-3, False)])
def test_sampling_steps_tolerance(rel, regular):
    h = 1e-3
    dt = np.full(100, h)
    dt[37] = h * (1 + rel)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    med, reg, k = sio.sampling_steps(t)
    # each step of the cumulated times is off by up to one ulp of max t (two rounded times)
    rtol = 2 * np.spacing(t[-1]) / h
    assert med == pytest.approx(h, rel=rtol, abs=0) and reg is regular and k == 38
    assert sio.REGULAR_RTOL == 1e-3
    assert sio.sampling_steps(np.arange(50) * 0.01)[1] is True
    assert not math.isnan(med)


def test_plain_files_are_parsed_by_pyarrow(tmp_path, monkeypatch):
    import pyarrow  # noqa: F401  # a test dependency: absent, the test fails rather than skips
    p = str(tmp_path / "plain.csv")
    write_table(p, {"t": np.arange(20) * 0.5, "y": np.arange(20) ** 2.0})

    def no_python_reader(*args, **kwargs):
        raise AssertionError("the reader in Python was used for a plain file")

    monkeypatch.setattr(sio._readers, "_read_csv_text", no_python_reader)
    got = read_table(p)
    assert got["y"].tolist() == (np.arange(20) ** 2.0).tolist()
    with open(p, "a") as fh:
        fh.write("21,NA\n")
    assert np.isnan(read_table(p, allow_nonfinite=True)["y"][-1])  # missing cells: still pyarrow
    with open(p, "a") as fh:
        fh.write("# a comment\n")
    with pytest.raises(AssertionError, match="reader in Python"):
        read_table(p, allow_nonfinite=True)


def test_time_columns_of_dates_and_times(tmp_path, engine):
    p = str(tmp_path / "dt.csv")
    with open(p, "w") as fh:
        fh.write("when,y\n2024-05-01 08:00:00,1\n2024-05-01 08:00:00.001,2\n2024-05-01T08:00:00.002500001,4\n")
    got = read_table(p, times=["when"])
    assert got["when"].tolist() == [0.0, 0.001, 0.002500001] and got["y"].tolist() == [1.0, 2.0, 4.0]
    with pytest.raises(InputError, match=r"line 2, column 1 \('when'\): not a number: '2024-05-01 08:00:00'"):
        read_table(p)  # dates only where asked for
    with open(p, "w") as fh:  # offsets: the same instant in two spellings is one step of 0.001 s
        fh.write("when,y\n2024-05-01T08:00:00Z,1\n2024-05-01T10:00:00.001+02:00,2\n")
    assert read_table(p, times=["when"])["when"].tolist() == [0.0, 0.001]
    with open(p, "w") as fh:
        fh.write("when,y\n2024-05-01 08:00:00,1\nlater,2\n")
    with pytest.raises(InputError, match=r"line 3, column 1 \('when'\): not a date and time like the first row's: "
                                         r"'later'"):
        read_table(p, times=["when"])
    with open(p, "w") as fh:  # numbers in a time column stay numbers
        fh.write("when,y\n10.5,1\n11.5,2\n")
    assert read_table(p, times=["when"])["when"].tolist() == [10.5, 11.5]


def test_reading_and_writing_do_not_import_pandas(tmp_path):
    """pyarrow's own conversions from and to NumPy import pandas (slower than reading a large file): CSV input
    and output and Parquet output use none of them."""
    import pyarrow  # noqa: F401  # a test dependency: absent, the test fails rather than skips
    import subprocess
    import sys

    code = ("import sys, numpy as np, sihd.io as io\n"
            f"d = {str(tmp_path)!r}\n"
            "io.write_table(d + '/a.csv', {'t': np.arange(5.0), 'y': np.ones(5)})\n"
            "io.write_table(d + '/a.parquet', {'t': np.arange(5.0), 'y': np.ones(5)})\n"
            "open(d + '/b.csv', 'w').write('t,y\\n2024-01-01 00:00:00,NA\\n2024-01-01 00:00:01,2\\n')\n"
            "io.read_table(d + '/a.csv')\n"
            "print(io.read_table(d + '/b.csv', times=['t'], allow_nonfinite=True)['t'].tolist(), 'pandas' in sys.modules)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.split() == ["[0.0,", "1.0]", "False"]
