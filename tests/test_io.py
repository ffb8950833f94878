"""sihd.io: table reading with located errors, atomic writes."""

import io
import os
import sys

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from sihd.errors import InputError, OutputExistsError
from sihd.io import atomic_open, atomic_write_bytes, atomic_write_text, read_table, write_table


def _write(p, text):
    p.write_text(text, encoding="utf-8")
    return str(p)


def test_csv_roundtrip_exact(tmp_path):
    rng = np.random.default_rng(0)
    cols = {"t": np.arange(50) * 1e-3, "y": rng.standard_normal(50) * 1e5, "z": rng.standard_normal(50) * 1e-300}
    p = str(tmp_path / "a.csv")
    write_table(p, cols)
    back = read_table(p)
    assert list(back) == ["t", "y", "z"]
    for k in cols:
        np.testing.assert_array_equal(back[k], cols[k])  # 17 significant digits: exact


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False, width=64), min_size=1, max_size=30))
def test_csv_roundtrip_property(tmp_path_factory, values):
    p = str(tmp_path_factory.mktemp("rt") / "v.csv")
    write_table(p, {"v": np.array(values)})
    np.testing.assert_array_equal(read_table(p, ["v"])["v"], np.array(values))


def test_npz_and_mat(tmp_path):
    import scipy.io

    p = str(tmp_path / "a.npz")
    write_table(p, {"a": [1.0, 2.0], "b": [3.0, 4.0]})
    assert read_table(p, ["b"])["b"].tolist() == [3.0, 4.0]
    m = str(tmp_path / "a.mat")
    scipy.io.savemat(m, {"col": np.arange(5.0)[:, None], "row": np.arange(5.0)[None, :], "s": "text"})
    d = read_table(m)
    assert d["col"].shape == (5,) and d["row"].shape == (5,) and "s" not in d
    with pytest.raises(InputError, match=r"a\.mat.*'s'.*not a non-empty real numeric"):
        read_table(m, ["s"])
    with pytest.raises(InputError, match=r"a\.mat: no variable named 'zz'"):
        read_table(m, ["zz"])


@pytest.mark.parametrize("text,match", [
    ("t,y\n1,2\n3,abc\n", r"bad\.csv, line 3, column 2 \('y'\): not a number: 'abc'"),
    ("t,y\n1,2\n3\n", r"bad\.csv, line 3: ragged row with 1 cell"),
    ("t,y\n1,2\n3,\n", r"line 3, column 2 \('y'\): empty cell"),
    ("", r"bad\.csv: empty file"),
    ("# only a comment\n\n", r"bad\.csv: empty file"),
    ("t,y\n", r"no data rows"),
    ("t,t\n1,2\n", r"appears twice"),
    ("t,y\n1,inf\n", r"line 2, column 2 \('y'\): non-finite"),
])
def test_csv_errors_name_file_row_column(tmp_path, text, match):
    p = _write(tmp_path / "bad.csv", text)
    before = open(p, "rb").read()
    with pytest.raises(InputError, match=match):
        read_table(p)
    assert open(p, "rb").read() == before  # the input is never modified


def test_npz_and_mat_nonfinite_name_file_row_column(tmp_path):
    import scipy.io

    p = str(tmp_path / "bad.npz")
    np.savez(p, y=np.array([1.0, 2.0, np.inf, 4.0]), ok=np.arange(4.0))
    before = open(p, "rb").read()
    with pytest.raises(InputError, match=r"bad\.npz, row 3 \(sample 2\), column 'y': non-finite value 'inf'"):
        read_table(p)
    assert read_table(p, ["ok"])["ok"].tolist() == [0.0, 1.0, 2.0, 3.0]  # only requested columns are checked
    assert np.isinf(read_table(p, allow_nonfinite=True)["y"][2])
    m = str(tmp_path / "bad.mat")
    scipy.io.savemat(m, {"v": np.array([[1.0, 2.0], [np.nan, 3.0]])})
    with pytest.raises(InputError, match=r"bad\.mat, index \(1, 0\), column 'v': non-finite value 'nan'"):
        read_table(m)
    assert open(p, "rb").read() == before


def test_missing_column_and_file(tmp_path):
    p = _write(tmp_path / "a.csv", "t,y\n1,2\n")
    with pytest.raises(InputError, match=r"no column named 'q'; the header has 't', 'y'"):
        read_table(p, ["q"])
    with pytest.raises(InputError, match="no such file"):
        read_table(str(tmp_path / "none.csv"))
    with pytest.raises(InputError, match="not a readable .npz.*no zip signature"):
        read_table(_write(tmp_path / "x.npz", "not a zip"))


def test_comments_bom_and_stdin(tmp_path, monkeypatch):
    p = tmp_path / "b.csv"
    p.write_bytes("\ufeff# comment\nt, y\n\n0,1\n1,2\n".encode("utf-8"))
    assert read_table(str(p))["y"].tolist() == [1.0, 2.0]
    monkeypatch.setattr(sys, "stdin", io.StringIO("a\n5\n"))
    assert read_table("-")["a"].tolist() == [5.0]


def test_atomic_no_clobber_and_force(tmp_path):
    p = str(tmp_path / "o.txt")
    atomic_write_text(p, "one")
    with pytest.raises(OutputExistsError):
        atomic_write_text(p, "two")
    assert open(p).read() == "one"
    atomic_write_bytes(p, b"three", force=True)
    assert open(p).read() == "three"
    assert os.listdir(tmp_path) == ["o.txt"]


@pytest.mark.parametrize("exc", [RuntimeError, KeyboardInterrupt])
def test_atomic_interrupted_leaves_nothing(tmp_path, exc):
    p = str(tmp_path / "o.csv")
    with pytest.raises(exc):
        with atomic_open(p) as fh:
            fh.write("partial")
            raise exc()
    assert os.listdir(tmp_path) == []
    # an existing file survives an interrupted forced rewrite
    atomic_write_text(p, "kept")
    with pytest.raises(exc):
        with atomic_open(p, force=True) as fh:
            fh.write("partial")
            raise exc()
    assert open(p).read() == "kept" and os.listdir(tmp_path) == ["o.csv"]


def test_file_appearing_during_write_is_not_clobbered(tmp_path):
    p = str(tmp_path / "o.txt")
    with pytest.raises(OutputExistsError):
        with atomic_open(p) as fh:
            fh.write("mine")
            with open(p, "w") as other:
                other.write("theirs")
    assert open(p).read() == "theirs" and sorted(os.listdir(tmp_path)) == ["o.txt"]


def test_write_table_validation_and_stdout(tmp_path, capsys):
    with pytest.raises(ValueError, match="has 1 values"):
        write_table(str(tmp_path / "x.csv"), {"a": [1.0, 2.0], "b": [1.0]})
    with pytest.raises(ValueError, match="1-D"):
        write_table(str(tmp_path / "x.csv"), {"a": [[1.0]]})
    with pytest.raises(ValueError, match="header cell"):
        write_table(str(tmp_path / "x.csv"), {"a,b": [1.0]})
    write_table("-", {"a": [0.5]})
    assert capsys.readouterr().out == "a\n0.5\n"
    assert os.listdir(tmp_path) == []


def test_csv_line_numbers_of_the_data_rows(tmp_path):
    """read_table(lines=...) gives the file line of each data row, comments and blank lines counted,
    so a later check (e.g. a time going backwards) names the line as the reader's own errors do."""
    p = _write(tmp_path / "c.csv", "# made by hand\nt,y\n0,1\n\n1,2\n# note\n2,3\n")
    lines = []
    cols = read_table(p, lines=lines)
    assert lines == [3, 5, 7] and list(cols["t"]) == [0.0, 1.0, 2.0]
    npz = str(tmp_path / "c.npz")
    np.savez(npz, t=np.arange(3.0), y=np.ones(3))
    untouched = []
    read_table(npz, lines=untouched)
    assert untouched == []


def test_check_vectors_names_file_and_column():
    from sihd.io import check_vectors

    cols = {"t": np.arange(4.0), "y": np.ones(4), "m": np.ones((2, 2)), "s": np.ones(3)}
    assert check_vectors("f.csv", cols, ["t", "y"]) == 4
    with pytest.raises(InputError, match=r"f\.csv: column 'm' must be 1-D, got shape \(2, 2\)"):
        check_vectors("f.csv", cols, ["t", "m"])
    with pytest.raises(InputError, match=r"f\.csv: column 's' has 3 rows, column 't' has 4"):
        check_vectors("f.csv", cols, ["t", "y", "s"])
    with pytest.raises(InputError, match=r"f\.csv: no column 'q'"):
        check_vectors("f.csv", cols, ["t", "q"])


# ------------------------------------------------------------------ JSON and output directories
def test_json_is_strict_with_one_rule():
    """Non-finite -> null, NumPy scalars -> Python numbers, arrays -> null, no NaN/Infinity tokens."""
    import json

    from sihd.io import json_ready, json_text

    obj = {"nan": float("nan"), "inf": np.float64("inf"), "f": np.float64(0.1), "i": np.int64(3),
           "b": np.bool_(True), "arr": np.arange(3.0), "t": (1.5, float("-inf")), "s": "x", "n": None,
           "nested": [{"x": np.float32(0.5)}], "ok": True}
    text = json_text(obj)
    assert "NaN" not in text and "Infinity" not in text and text.endswith("\n")
    back = json.loads(text)
    assert back == {"nan": None, "inf": None, "f": 0.1, "i": 3, "b": True, "arr": None, "t": [1.5, None],
                    "s": "x", "n": None, "nested": [{"x": 0.5}], "ok": True}
    assert type(json_ready(np.int64(3))) is int and type(json_ready(np.float64(2.0))) is float
    assert json_text({"a": 1.0}, indent=2) == '{\n  "a": 1.0\n}\n'
    with pytest.raises(TypeError):
        json_text({"x": object()})


def _never_ours(path):
    return "it is not ours"


def _ours(path):
    return "" if sorted(os.listdir(path)) == ["a.txt"] else "it holds other files"


def _write_run(out, text="new", force=False, check=_ours):
    from sihd.io import output_directory

    with output_directory(str(out), force, not_previous_run=check, command="sihd x") as tmp:
        assert os.path.isdir(tmp) and os.listdir(tmp) == [] and os.path.dirname(tmp) == os.path.dirname(str(out))
        with open(os.path.join(tmp, "a.txt"), "w") as fh:
            fh.write(text)


def test_output_directory_is_built_beside_and_renamed(tmp_path):
    out = tmp_path / "out"
    _write_run(out, "one")
    assert (out / "a.txt").read_text() == "one" and os.listdir(tmp_path) == ["out"]
    # an empty existing directory is accepted without force
    (tmp_path / "empty").mkdir()
    _write_run(tmp_path / "empty", "two")
    assert (tmp_path / "empty" / "a.txt").read_text() == "two"
    assert sorted(os.listdir(tmp_path)) == ["empty", "out"]


def test_output_directory_force_replaces_only_an_earlier_run(tmp_path):
    out = tmp_path / "out"
    _write_run(out, "one")
    with pytest.raises(OutputExistsError, match="already exists and is not empty.*--force"):
        _write_run(out, "two")
    assert (out / "a.txt").read_text() == "one"
    _write_run(out, "two", force=True)  # an earlier run's output: replaced
    assert (out / "a.txt").read_text() == "two" and os.listdir(tmp_path) == ["out"]
    (out / "notes.txt").write_text("precious")  # now a directory of other files too
    with pytest.raises(OutputExistsError, match=r"--force replaces only the output of an earlier sihd x run.*"
                                                r"not one \(it holds other files\)"):
        _write_run(out, "three", force=True)
    assert (out / "notes.txt").read_text() == "precious" and (out / "a.txt").read_text() == "two"
    assert os.listdir(tmp_path) == ["out"]


def test_output_directory_refuses_links_files_the_current_directory_and_missing_parents(tmp_path, monkeypatch):
    from sihd.io import check_output_directory

    def check(out, force=True):
        check_output_directory(str(out), force, not_previous_run=_ours, command="sihd x")

    target = tmp_path / "target"
    target.mkdir()
    (tmp_path / "link").symlink_to(target)
    with pytest.raises(OutputExistsError, match="symbolic link"):
        check(tmp_path / "link")
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputExistsError, match="not a directory"):
        check(tmp_path / "file")
    with pytest.raises(InputError, match="empty string"):
        check("")
    with pytest.raises(InputError, match="parent directory"):
        check(tmp_path / "missing" / "out")
    monkeypatch.chdir(target)
    with pytest.raises(OutputExistsError, match="current directory"):
        check(".")
    with pytest.raises(OutputExistsError, match="current directory"):
        check(tmp_path)  # it contains the current directory
    assert sorted(os.listdir(tmp_path)) == ["file", "link", "target"] and os.listdir(target) == []


@pytest.mark.parametrize("exc", [RuntimeError, KeyboardInterrupt])
def test_output_directory_interrupted_leaves_the_old_one(tmp_path, exc):
    from sihd.io import output_directory

    out = tmp_path / "out"
    with pytest.raises(exc):
        with output_directory(str(out), not_previous_run=_ours, command="sihd x") as tmp:
            with open(os.path.join(tmp, "a.txt"), "w") as fh:
                fh.write("partial")
            raise exc()
    assert os.listdir(tmp_path) == []
    _write_run(out, "kept")
    with pytest.raises(exc):
        with output_directory(str(out), True, not_previous_run=_ours, command="sihd x") as tmp:
            raise exc()
    assert (out / "a.txt").read_text() == "kept" and os.listdir(tmp_path) == ["out"]


def test_output_directory_appearing_during_the_run_is_checked_again(tmp_path):
    from sihd.io import output_directory

    out = tmp_path / "out"
    with pytest.raises(OutputExistsError, match="not empty"):
        with output_directory(str(out), not_previous_run=_ours, command="sihd x") as tmp:
            out.mkdir()
            (out / "theirs.txt").write_text("theirs")
            (open(os.path.join(tmp, "a.txt"), "w")).close()
    assert os.listdir(out) == ["theirs.txt"] and os.listdir(tmp_path) == ["out"]
    with pytest.raises(OutputExistsError, match="not one"):
        with output_directory(str(tmp_path / "o2"), True, not_previous_run=_never_ours, command="sihd x"):
            (tmp_path / "o2").mkdir()
            (tmp_path / "o2" / "a.txt").write_text("theirs")
    assert (tmp_path / "o2" / "a.txt").read_text() == "theirs" and sorted(os.listdir(tmp_path)) == ["o2", "out"]
