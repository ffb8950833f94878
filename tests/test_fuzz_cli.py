"""Fuzzing the file loaders of :mod:`sihd.io` and the arguments of
``sihd differentiate``, ``sihd tune`` and ``sihd export-c`` (hypothesis).

Every malformed input must give a clear one-line error and exit code 2:
never a traceback, a hang or a partial output file. Missing samples (NaN
cells) follow ``--nan-policy``.

The CLI runs in-process through :func:`sihd.cli.main` (an exception escaping
it would be a traceback; an alarm turns a hang into a failure); a few cases
run as subprocesses to check stderr of the real command.
"""

from __future__ import annotations

import contextlib
import io
import os
import signal
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from conftest import FULL
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import sihd
from sihd.cli import main
from sihd.errors import InputError
from sihd.io import read_table, write_table

def fuzz(n_ci: int, n_full: int):
    return settings(max_examples=n_full if FULL else n_ci)


class Hang(BaseException):  # not caught by the CLI's handlers
    pass


@contextlib.contextmanager
def alarm(seconds: int = 30):
    def handler(signum, frame):
        raise Hang(f"no answer after {seconds} s")

    old = signal.signal(signal.SIGALRM, handler)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def run_cli(argv, capsys=None):
    """Exit code and stderr of ``sihd ARGV`` run in-process (SystemExit from argparse included)."""
    err = io.StringIO()
    out = io.StringIO()
    with alarm(), contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            code = main(list(argv))
        except SystemExit as exc:  # argparse: usage errors, --help
            code = exc.code if isinstance(exc.code, int) else 2
    return code, err.getvalue()


def listing(directory):
    return sorted(os.listdir(directory))


def assert_clean_failure(code, err, directory, before):
    assert code == 2, err
    assert "Traceback" not in err
    assert "error" in err
    # one line of message; argparse prints its usage (first line "usage:", the rest indented) before it
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith(("usage:", " "))]
    assert len(lines) == 1 and "error" in lines[0], err
    # nothing written: no output, no temporary file left behind
    assert listing(directory) == before


# ----------------------------------------------------------------- CSV
TOKENS = st.one_of(
    st.floats(-1e6, 1e6, allow_nan=False).map(repr),
    st.integers(-10**6, 10**6).map(str),
    st.sampled_from(["", " ", "nan", "NaN", "inf", "-inf", "1e400", "abc", "1,2", '"3"', '"x', "0x10",
                     "1_000", "--1", "1e", ".", "#", "\x00", "\ufeff", "é", "1.5.2", "   7  "]),
)


@st.composite
def csv_text(draw):
    ncol = draw(st.integers(1, 4))
    header = draw(st.lists(st.sampled_from(["y", "t", "a", "b", "", "y", " y ", "#c", "é"]),
                           min_size=ncol, max_size=ncol))
    rows = draw(st.lists(st.lists(TOKENS, min_size=max(0, ncol - 1), max_size=ncol + 1), max_size=8))
    sep = draw(st.sampled_from([",", ",", ";", "\t"]))
    eol = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    lines = [sep.join(header)] + [sep.join(r) for r in rows]
    if draw(st.booleans()):
        lines.insert(draw(st.integers(0, len(lines))), draw(st.sampled_from(["# comment", "", "   "])))
    text = eol.join(lines) + draw(st.sampled_from(["", eol]))
    if draw(st.booleans()):
        text = "\ufeff" + text
    return text


def _write(path, data):
    with open(path, "wb") as fh:
        fh.write(data)


def _check_table(tab, allow_nonfinite):
    assert isinstance(tab, dict) and tab
    n = None
    for k, a in tab.items():
        assert isinstance(k, str) and a.dtype == np.float64 and a.ndim >= 1
        if not allow_nonfinite:
            assert np.all(np.isfinite(a))
        if n is None:
            n = a.shape[0]
        assert a.shape[0] == n


@fuzz(150, 3000)
@given(text=csv_text(), allow=st.booleans(), enc=st.sampled_from(["utf-8", "latin-1", "utf-16"]))
def test_csv_loader_fuzz(tmp_path, text, allow, enc):
    p = str(tmp_path / "f.csv")
    try:
        data = text.encode(enc)
    except UnicodeEncodeError:  # latin-1 holds only part of the drawn text: that text as UTF-8 then
        data = text.encode("utf-8")
    _write(p, data)
    with alarm():
        try:
            tab = read_table(p, allow_nonfinite=allow)
        except InputError as exc:
            msg = str(exc)
            assert msg.startswith(p) and "\n" not in msg
            return
    _check_table(tab, allow)


@fuzz(100, 2000)
@given(data=st.binary(max_size=400), suffix=st.sampled_from([".csv", ".npz", ".mat", ".txt"]))
def test_loaders_on_random_bytes(tmp_path, data, suffix):
    p = str(tmp_path / ("f" + suffix))
    _write(p, data)
    with alarm():
        try:
            tab = read_table(p)
        except InputError as exc:
            assert str(exc).startswith(p)
            return
    _check_table(tab, False)


def _valid_npz_bytes(rng):
    buf = io.BytesIO()
    np.savez(buf, y=rng.standard_normal(20), t=np.arange(20) * 1e-3, m=np.ones((3, 4)))
    return buf.getvalue()


def _valid_mat_bytes(rng, fmt="5"):
    import scipy.io

    buf = io.BytesIO()
    scipy.io.savemat(buf, {"y": rng.standard_normal((20, 1)), "t": np.arange(20.0)[None, :] * 1e-3,
                           "s": "text", "c": np.array([1 + 2j])}, format=fmt)
    return buf.getvalue()


@fuzz(120, 2500)
@given(kind=st.sampled_from(["npz", "mat5", "mat4"]), cut=st.floats(0, 1),
       flips=st.lists(st.tuples(st.floats(0, 1), st.integers(0, 255)), max_size=6), seed=st.integers(0, 99))
def test_corrupted_npz_and_mat(tmp_path, kind, cut, flips, seed):
    rng = np.random.default_rng(seed)
    raw = bytearray(_valid_npz_bytes(rng) if kind == "npz" else _valid_mat_bytes(rng, kind[-1]))
    for pos, val in flips:
        raw[int(pos * (len(raw) - 1))] = val
    raw = bytes(raw[: max(0, int(cut * len(raw))) if cut < 0.9 else len(raw)])
    p = str(tmp_path / ("f." + kind[:3]))
    _write(p, raw)
    with alarm():
        try:
            tab = read_table(p, ["y"])
        except InputError as exc:
            assert str(exc).startswith(p)
            return
    _check_table(tab, True)  # a flipped byte may legitimately change a value to nan/inf


@pytest.mark.parametrize("content,msg", [
    ({"y": np.array(["a", "b"])}, "not a non-empty real numeric array"),
    ({"y": np.array([1 + 1j, 2])}, "not a non-empty real numeric array"),
    ({"y": np.array([])}, "not a non-empty real numeric array"),
    ({"z": np.arange(3.0)}, "no variable named 'y'"),
])
def test_npz_bad_variables(tmp_path, content, msg):
    p = str(tmp_path / "f.npz")
    np.savez(p, **content)
    with pytest.raises(InputError, match=msg):
        read_table(p, ["y"])


def test_npz_with_pickled_object_is_refused(tmp_path):
    p = str(tmp_path / "f.npz")
    np.savez(p, y=np.array([{"a": 1}, None], dtype=object))
    with pytest.raises(InputError, match="not a readable .npz"):
        read_table(p, ["y"])


def test_npz_zip_of_other_things(tmp_path):
    p = str(tmp_path / "f.npz")
    with zipfile.ZipFile(p, "w") as z:
        z.writestr("y.npy", b"\x93NUMPY garbage")
        z.writestr("readme.txt", "hello")
    with pytest.raises(InputError):
        read_table(p, ["y"])


# ----------------------------------------------------------------- CLI: differentiate
@fuzz(80, 1500)
@given(text=csv_text(), policy=st.sampled_from(["raise", "predict"]), fmt=st.sampled_from(["csv", "npz"]))
def test_differentiate_on_fuzzed_csv(tmp_path_factory, text, policy, fmt):
    d = str(tmp_path_factory.mktemp("dz"))
    src = os.path.join(d, "in.csv")
    _write(src, text.encode("utf-8"))
    before_bytes = open(src, "rb").read()
    before = listing(d)
    out = os.path.join(d, "out." + fmt)
    code, err = run_cli(["differentiate", src, "-c", "y", "--h", "1e-3", "--nan-policy", policy, "--raw", "-o", out,
                         "-q"])
    assert open(src, "rb").read() == before_bytes  # input untouched
    if code == 0:
        got = read_table(out)
        y = got["y"]
        est = sihd.make("sihd2", 1e-3, nan_policy=policy).process(y)
        assert np.array_equal(got["y_derivative"], est.x2) and np.array_equal(got["y_value"], est.x1)
        if policy == "raise":
            assert np.all(np.isfinite(y))
        assert listing(d) == sorted(before + [os.path.basename(out)])
    else:
        assert_clean_failure(code, err, d, before)


@fuzz(60, 1000)
@given(y=st.lists(st.one_of(st.floats(-100, 100), st.just(float("nan"))), min_size=1, max_size=30),
       policy=st.sampled_from(["raise", "predict"]))
def test_missing_samples_follow_nan_policy(tmp_path_factory, y, policy):
    d = str(tmp_path_factory.mktemp("nan"))
    src = os.path.join(d, "in.csv")
    write_table(src, {"y": np.array(y)})
    out = os.path.join(d, "out.csv")
    before = listing(d)
    code, err = run_cli(["differentiate", src, "-c", "y", "--h", "0.01", "--nan-policy", policy, "--raw", "-o", out,
                         "-q"])
    ya = np.array(y)
    nan = np.isnan(ya)
    if nan.any() and policy == "raise":
        assert_clean_failure(code, err, d, before)
        k = int(np.flatnonzero(nan)[0])
        # the loader names the file, its line, the sample and the column
        assert f"in.csv, line {k + 2} (sample {k}), column 'y': non-finite value 'nan'" in err
        assert ("--nan-policy predict" in err) == (policy == "raise")
        return
    if nan.all():  # predict, and not one sample to start from
        assert_clean_failure(code, err, d, before)
        assert f"in.csv, rows 1-{ya.size}, column 'y': every value is missing (NaN)" in err
        return
    assert code == 0, err
    got = read_table(out, allow_nonfinite=True)
    x1, x2 = got["y_value"], got["y_derivative"]
    k0 = int(np.flatnonzero(~nan)[0])  # the stream starts at the first sample; no estimate before it
    assert np.all(np.isnan(x1[:k0])) and np.all(np.isnan(x2[:k0]))
    assert np.all(np.isfinite(x1[k0:])) and np.all(np.isfinite(x2[k0:]))
    for k in np.flatnonzero(nan[k0:]) + k0:
        # a missing sample: prediction without correction
        assert x2[k] == x2[k - 1] and x1[k] == x1[k - 1] + 0.01 * x2[k - 1]


WORDS = ["--h", "1e-3", "0", "-1", "nan", "inf", "abc", "--time-column", "t", "--column", "-c", "y", "zz",
         "--method", "sihd2", "sihd1", "nope", "high_gain", "--param", "alpha=0.8", "alpha=2", "mu=-1", "theta1=1",
         "foo=1", "alpha", "alpha=x", "mu=inf", "--params", "PARAMS", "BADPARAMS", "--nan-policy", "predict",
         "maybe", "-o", "OUT", "OUTDIR/x.csv", "--force", "-q", "--quiet", "IN", "MISSING", "-", "--", "--bogus",
         "--reference", "r", "--fix", "alpha=0.7", "--maxiter", "2", "--popsize", "3", "-5", "--start", "999",
         "--window", "1", "--degree", "9", "--plot", "PLOT.png", "--float", "--double", "--name", "1bad",
         "ok_name", "--h", "1e400"]


@st.composite
def argv_for(draw, command):
    words = draw(st.lists(st.sampled_from(WORDS), max_size=12))
    if command == "tune":
        # bound the work of an accepted run
        words = words + ["--maxiter", "2", "--popsize", "3"]
    return [command] + words


def _setup_dir(d):
    t = np.arange(200) * 1e-3
    write_table(os.path.join(d, "in.csv"), {"t": t, "y": np.sin(20 * t), "r": 20 * np.cos(20 * t)})
    with open(os.path.join(d, "good.toml"), "w") as fh:
        fh.write('method = "sihd2"\n[params]\nh = 0.001\nalpha = 0.8\nmu = 1.0\n')
    with open(os.path.join(d, "bad.toml"), "w") as fh:
        fh.write('method = "sihd2"\n[params\nh = "x"\n')


def _subst(argv, d):
    m = {"IN": os.path.join(d, "in.csv"), "MISSING": os.path.join(d, "missing.csv"),
         "PARAMS": os.path.join(d, "good.toml"), "BADPARAMS": os.path.join(d, "bad.toml"),
         "OUT": os.path.join(d, "out"), "OUTDIR/x.csv": os.path.join(d, "nodir", "x.csv"),
         "PLOT.png": os.path.join(d, "plot.png")}
    return [m.get(w, w) for w in argv]


@pytest.mark.parametrize("command", ["differentiate", "tune", "export-c"])
def test_cli_argument_fuzz(tmp_path_factory, command):
    @fuzz(40 if command != "tune" else 25, 800)
    @given(argv=argv_for(command))
    def check(argv):
        d = str(tmp_path_factory.mktemp("args"))
        _setup_dir(d)
        before = listing(d)
        src_bytes = open(os.path.join(d, "in.csv"), "rb").read()
        full = _subst(argv, d)
        assume("-" not in argv)  # stdin/stdout are exercised elsewhere
        code, err = run_cli(full)
        assert open(os.path.join(d, "in.csv"), "rb").read() == src_bytes
        assert "Traceback" not in err
        if code == 0:
            return  # a valid command line: it wrote its outputs
        assert code == 2, (full, code, err)
        msg = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith(("usage:", " "))]
        assert len(msg) == 1 and "error" in msg[0], err
        new = set(listing(d)) - set(before)
        # no partial outputs (an export-c run may create its output directory, empty)
        for name in new:
            path = os.path.join(d, name)
            assert os.path.isdir(path) and not os.listdir(path), (full, name, err)
        assert not any(n.endswith(".tmp") for n in listing(d))

    check()


def test_cli_subprocess_clear_errors(tmp_path):
    """The installed command: exit 2, one line, no traceback, for three typical mistakes."""
    _setup_dir(str(tmp_path))
    src = str(tmp_path / "in.csv")
    bad = str(tmp_path / "bad.csv")
    _write(bad, b"y\n1\n2\nabc\n")
    cases = [
        ["differentiate", bad, "-c", "y", "--h", "1e-3", "-o", str(tmp_path / "o.csv")],
        ["differentiate", src, "-c", "y", "--h", "1e-3", "--param", "alpha=2", "-o", str(tmp_path / "o.csv")],
        ["export-c", "--params", str(tmp_path / "bad.toml"), "-o", str(tmp_path / "c")],
    ]
    for argv in cases:
        r = subprocess.run([sys.executable, "-m", "sihd.cli", *argv], capture_output=True, text=True, timeout=120)
        assert r.returncode == 2, r.stderr
        assert "Traceback" not in r.stderr
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "o.csv").exists() and not (tmp_path / "c").exists()
    assert "line 4" in subprocess.run([sys.executable, "-m", "sihd.cli", *cases[0]], capture_output=True,
                                      text=True, timeout=120).stderr


def test_mat_reader_crash_is_an_input_error(tmp_path):
    """scipy 1.17's MAT v5 reader segfaults on this file (one byte changed in a variable's
    header, found by test_corrupted_npz_and_mat); sihd reads .mat files in a child process,
    so the command survives and reports exit code 2."""
    import scipy.io

    buf = io.BytesIO()
    rng = np.random.default_rng(0)
    scipy.io.savemat(buf, {"y": rng.standard_normal((20, 1)), "t": np.arange(20.0)[None, :] * 1e-3,
                           "s": "text", "c": np.array([1 + 2j])}, format="5")
    raw = bytearray(buf.getvalue())
    raw[176] = 165
    p = str(tmp_path / "crash.mat")
    _write(p, bytes(raw))
    try:
        _check_table(read_table(p, ["y"]), True)  # a reader that does not crash may parse it
    except InputError as exc:
        assert str(exc).startswith(p)
    before = listing(str(tmp_path))
    code, err = run_cli(["differentiate", p, "-c", "y", "--h", "1e-3", "-o", str(tmp_path / "o.csv")])
    if code != 0:
        assert_clean_failure(code, err, str(tmp_path), before)
