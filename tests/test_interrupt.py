"""Nothing lost: SIGINT during ``sihd differentiate`` (a subprocess) leaves no
partial output under the final name, no temporary file, an existing output
(``--force``) intact and the input byte-identical; the exit code is 130."""

from __future__ import annotations

import glob
import hashlib
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

N = 1_500_000  # samples: writing the CSV takes a few seconds, the window for SIGINT


def _digest(path):
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


@pytest.fixture(scope="module")
def big_input(tmp_path_factory):
    d = tmp_path_factory.mktemp("sigint")
    p = str(d / "in.npz")
    t = np.arange(N) * 1e-4
    np.savez(p, y=np.sin(50 * t) + 1e-3 * np.random.default_rng(0).standard_normal(N))
    return p


def _start(argv, cwd):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    # the child must not inherit an ignored SIGINT (as background jobs of a shell do)
    return subprocess.Popen([sys.executable, "-m", "sihd.cli", *argv], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _wait_for(pred, proc, timeout=120.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if pred():
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.005)
    return False


def _interrupt(proc):
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:  # pragma: no cover - a hang is a failure
        proc.kill()
        proc.communicate()
        pytest.fail("the command did not stop within 60 s of SIGINT")
    return proc.returncode, err


def _temps(directory, name):
    return glob.glob(os.path.join(directory, "." + name + ".*.tmp"))


@pytest.mark.parametrize("existing", [False, True], ids=["new-output", "force-over-existing"])
def test_sigint_while_writing(tmp_path, big_input, existing):
    out = str(tmp_path / "out.csv")
    old = None
    argv = ["differentiate", big_input, "-c", "y", "--h", "1e-4", "--raw", "-o", out, "-q"]
    if existing:
        with open(out, "w") as fh:
            fh.write("t,y\n0,1\n")
        old = _digest(out)
        argv.append("--force")
    before = _digest(big_input)
    proc = _start(argv, str(tmp_path))
    started = _wait_for(lambda: _temps(str(tmp_path), "out.csv") and os.path.getsize(_temps(str(tmp_path), "out.csv")[0]) > 0, proc)
    if not started:
        proc.kill()
        pytest.fail(f"the command ended (rc={proc.returncode}) before writing began: {proc.communicate()[1]}")
    time.sleep(0.2)  # well inside the write
    rc, err = _interrupt(proc)
    assert rc in (130, 1), err
    assert rc == 130 and "interrupted" in err, err
    assert "Traceback" not in err
    assert _digest(big_input) == before
    assert _temps(str(tmp_path), "out.csv") == []
    if existing:
        assert _digest(out) == old  # the previous output is intact
    else:
        assert not os.path.exists(out)
    assert sorted(os.listdir(tmp_path)) == (["out.csv"] if existing else [])


@pytest.mark.parametrize("delay", [0.3, 1.2, 2.5])
def test_sigint_before_writing(tmp_path, big_input, delay):
    """SIGINT while starting, loading or differentiating: nothing at all is written (or,
    where the signal arrives only once the write has begun, the complete output).

    Before ``sihd.cli.main`` runs (interpreter start-up, importing numpy and
    numba) Python itself handles the interrupt: exit code 1 or -SIGINT with its
    own KeyboardInterrupt report; before Python has installed its handler (a
    loaded machine), -SIGINT and nothing printed; inside numpy's or numba's
    C-extension imports, exit code 1 and that module's ImportError. From
    ``main`` on, exit code 130 and one line.
    """
    out = str(tmp_path / "out.csv")
    before = _digest(big_input)
    argv = ["differentiate", big_input, "-c", "y", "--h", "1e-4", "--raw", "-o", out, "-q"]
    # a run that ends before the signal (a fast machine) must have written the whole output;
    # the interrupt is then tried again, earlier, so that the case is always exercised
    for wait in (delay, delay / 4, 0.05):
        proc = _start(argv, str(tmp_path))
        time.sleep(wait)
        if proc.poll() is None:
            break
        _, err = proc.communicate()
        assert proc.returncode == 0, err
        with open(out) as fh:
            assert sum(1 for _ in fh) == N + 1, err
        os.remove(out)
    else:
        pytest.fail(f"the command ended within {wait} s three times: no interrupt was sent")
    rc, err = _interrupt(proc)
    assert _digest(big_input) == before
    if rc == 0:
        # the interrupt was swallowed by a third-party import-time handler and the
        # run went on: then the output must be complete
        with open(out) as fh:
            assert sum(1 for _ in fh) == N + 1, err
        return
    if rc == 130:
        assert "interrupted" in err and "Traceback" not in err, err
    else:
        assert rc in (1, -signal.SIGINT), err
        if not err.strip():  # so early that Python had not installed its SIGINT handler: killed silently
            assert rc == -signal.SIGINT, err
        elif "numpy" in err and err.strip().splitlines()[-1].startswith("Original error was"):
            # inside numpy's C-extension import the interrupt becomes numpy's ImportError
            assert rc == 1 and "ImportError" in err, err
        elif err.strip().splitlines()[-1].startswith("ImportError: numba."):
            # inside one of numba's C-extension imports (numba._devicearray, ...) the interrupt becomes that
            # module's ImportError, chained to the KeyboardInterrupt that caused it
            assert rc == 1 and "KeyboardInterrupt" in err, err
        else:
            assert err.strip().endswith("KeyboardInterrupt"), err
    # On a loaded machine the run can reach the write before the signal arrives; the
    # interrupt is then deferred past the atomic rename, and the output, if it exists,
    # must be complete. A partial output or a temporary file left behind is a failure.
    left = os.listdir(tmp_path)
    if left == ["out.csv"]:
        # 130 from sihd's handler; -SIGINT or 1 when the signal came after main returned
        # (Python's own KeyboardInterrupt at exit)
        assert rc in (130, -signal.SIGINT, 1), err
        with open(out) as fh:
            assert sum(1 for _ in fh) == N + 1, err
    else:
        assert left == [], err


def test_interrupt_inside_generated_code_exits_130(tmp_path, big_input):
    """An interrupt that goes through ``exec`` of a string still exits with 130.

    CPython remembers a KeyboardInterrupt that left ``exec("...")`` (numba,
    dataclasses and namedtuple generate code that way) and, under ``python -m``,
    exits by SIGINT even after ``main`` caught it and returned 130: the CI run of
    2026-12-13 got -2 after sihd's own "interrupted" line. Deterministic form: a
    ``sitecustomize`` replaces the sub-command's ``run`` by one that raises the
    interrupt inside ``exec``.
    """
    hook = tmp_path / "hook"
    hook.mkdir()
    (hook / "sitecustomize.py").write_text(
        "import sihd.cli.differentiate as cmd\n"
        "def run(args):\n"
        "    exec('raise KeyboardInterrupt')\n"
        "cmd.run = run\n")
    work = tmp_path / "work"
    work.mkdir()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(hook), os.environ.get("PYTHONPATH")])))
    r = subprocess.run([sys.executable, "-m", "sihd.cli", "differentiate", big_input, "-c", "y", "--h", "1e-4",
                        "--raw", "-o", str(work / "out.csv"), "-q"], cwd=str(work), env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 130, (r.returncode, r.stderr)
    assert r.stderr.strip() == "sihd differentiate: interrupted; no partial output was left", r.stderr
    assert os.listdir(work) == []


# ------------------------------------------------------------------ sihd reproduce
REPRO = ["reproduce", "--maxiter", "2", "--popsize", "3", "--restarts", "1", "--robust", "1", "--heldout", "1",
         "--duration", "0.2", "--quiet"]


def _tmpdirs(directory, name):
    return glob.glob(os.path.join(directory, "." + name + ".*.tmp")) + \
        glob.glob(os.path.join(directory, "." + name + ".*.old"))


@pytest.mark.parametrize("existing", [False, True], ids=["new-output", "force-over-existing"])
def test_sigint_reproduce_while_writing(tmp_path, existing):
    """SIGINT once ``sihd reproduce`` has started writing its output directory."""
    out = tmp_path / "rep"
    argv = REPRO + ["--out", str(out)]
    if existing:  # what an earlier run left (--force replaces nothing else)
        out.mkdir()
        (out / "results.json").write_text('{"program": "sihd reproduce (earlier run)"}\n')
        (out / "table.md").write_text("previous run\n")
        argv.append("--force")
    proc = _start(argv, str(tmp_path))
    ok = _wait_for(lambda: any(os.listdir(p) for p in _tmpdirs(str(tmp_path), "rep")), proc, timeout=300)
    if not ok:
        proc.kill()
        pytest.fail(f"reproduce ended (rc={proc.returncode}) before writing began: {proc.communicate()[1]}")
    rc, err = _interrupt(proc)
    assert rc == 130 and "interrupted" in err and "Traceback" not in err, err
    assert _tmpdirs(str(tmp_path), "rep") == []
    if existing:
        assert sorted(os.listdir(out)) == ["results.json", "table.md"]
        assert (out / "table.md").read_text() == "previous run\n"
    else:
        assert not out.exists()
    assert sorted(os.listdir(tmp_path)) == (["rep"] if existing else [])


def test_sigint_reproduce_while_computing(tmp_path):
    """SIGINT while simulating/tuning (after start-up, before any output): nothing written."""
    out = tmp_path / "rep"
    # a run that finishes before the signal arrives is repeated with four times the search, so
    # that the interrupt always lands while it computes (or writes, which the last line allows)
    for maxiter in (40, 160, 640):
        proc = _start(REPRO[:1] + ["--maxiter", str(maxiter), "--popsize", "8"] + REPRO[5:] + ["--out", str(out)],
                      str(tmp_path))
        t0 = time.monotonic()
        # start-up takes about 1.5 s; interrupt at 2.5 s unless writing has already begun
        _wait_for(lambda: time.monotonic() - t0 > 2.5 or _tmpdirs(str(tmp_path), "rep"), proc)
        if proc.poll() is None:
            writing = bool(_tmpdirs(str(tmp_path), "rep"))
            rc, err = _interrupt(proc)
            if rc != 0:
                break
        else:
            rc, err = proc.returncode, proc.communicate()[1]
        assert rc == 0, err  # ended by itself, before the signal: then a complete run
        assert (out / "results.json").exists(), err
        shutil.rmtree(out)
    else:
        pytest.fail("reproduce finished before the interrupt three times, up to --maxiter 640")
    assert rc in (130, -signal.SIGINT, 1), err
    if "interrupted" in err:  # sihd's own handler ran: then its exit code, whatever CPython remembers
        assert rc == 130, err
    if rc == 130:
        assert "interrupted" in err and "Traceback" not in err, err
    assert os.listdir(tmp_path) == [], (writing, err)


# ------------------------------------------------------- interrupt windows, in process
# Python raises KeyboardInterrupt between any two bytecodes. These tests put the
# interrupt exactly in the windows a timing test hits only now and then: right after a
# temporary file or directory is created (before its name is bound), and between the two
# renames that swap an old output for the new one. A stress run of this file on
# 2026-12-13 (two busy loops on the two cores) left a `.rep.XXXX.tmp` directory behind
# through the first window, 1 run in 30.

@pytest.fixture
def python_sigint():
    """Python's own SIGINT handler for the test: a background job of a shell (``cmd &``,
    as a CI runner may start pytest) inherits SIGINT ignored."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _interrupt_after(fn):
    """Wrap ``fn``: call it, then deliver SIGINT to this process before returning."""
    def wrapped(*args, **kwargs):
        result = fn(*args, **kwargs)
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(1000):  # some bytecodes: the handler runs between two of them
            pass
        return result
    return wrapped


def test_interrupts_deferred_holds_then_delivers(python_sigint):
    from sihd.io import interrupts_deferred

    reached = []
    with pytest.raises(KeyboardInterrupt):
        with interrupts_deferred():
            _interrupt_after(lambda: None)()
            reached.append(1)
    assert reached == [1]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:  # an ignored interrupt stays ignored
        with interrupts_deferred():
            _interrupt_after(lambda: None)()
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)


def test_interrupts_deferred_outside_the_main_thread_runs_the_block(python_sigint):
    import threading

    from sihd.io import interrupts_deferred

    seen = []

    def body():
        with interrupts_deferred():
            seen.append(signal.getsignal(signal.SIGINT))

    t = threading.Thread(target=body)
    t.start()
    t.join()
    assert seen == [signal.default_int_handler]


@pytest.mark.parametrize("force", [False, True])
def test_atomic_open_interrupted_just_after_creating_its_temporary(tmp_path, monkeypatch, force, python_sigint):
    import tempfile

    from sihd.io import atomic_open

    out = tmp_path / "o.csv"
    if force:
        out.write_text("old\n")
    monkeypatch.setattr(tempfile, "mkstemp", _interrupt_after(tempfile.mkstemp))
    with pytest.raises(KeyboardInterrupt):
        with atomic_open(str(out), force=force) as fh:
            fh.write("new\n")
    assert sorted(os.listdir(tmp_path)) == (["o.csv"] if force else [])
    if force:
        assert out.read_text() == "old\n"


@pytest.mark.parametrize("force", [False, True])
def test_atomic_open_interrupted_at_the_rename(tmp_path, monkeypatch, force, python_sigint):
    from sihd.io import atomic_open

    out = tmp_path / "o.csv"
    if force:
        out.write_text("old\n")
    monkeypatch.setattr(os, "replace" if force else "link", _interrupt_after(os.replace if force else os.link))
    with pytest.raises(KeyboardInterrupt):
        with atomic_open(str(out), force=force) as fh:
            fh.write("new\n")
    assert sorted(os.listdir(tmp_path)) == ["o.csv"]  # the rename happened: the new file, whole
    assert out.read_text() == "new\n"


@pytest.fixture(scope="module")
def tiny_result():
    from sihd.experiments import reproduce as rp

    return rp.run(rp.Config(duration=0.2, maxiter=2, popsize=3, restarts=1, robust=1, heldout=1))


def test_reproduce_outputs_interrupted_just_after_creating_the_directory(tmp_path, monkeypatch, tiny_result,
                                                                          python_sigint):
    import tempfile

    from sihd.experiments import reproduce as rp

    monkeypatch.setattr(tempfile, "mkdtemp", _interrupt_after(tempfile.mkdtemp))
    with pytest.raises(KeyboardInterrupt):
        rp.write_outputs(tiny_result, str(tmp_path / "rep"))
    assert os.listdir(tmp_path) == []


def test_reproduce_outputs_interrupted_between_the_renames(tmp_path, monkeypatch, tiny_result, python_sigint):
    from sihd.experiments import reproduce as rp

    out = tmp_path / "rep"
    rp.write_outputs(tiny_result, str(out))  # an earlier run's output, replaced with --force
    (out / "table.md").write_text("previous run\n")
    monkeypatch.setattr(os, "rename", _interrupt_after(os.rename))
    with pytest.raises(KeyboardInterrupt):
        rp.write_outputs(tiny_result, str(out), force=True)
    monkeypatch.undo()
    assert os.listdir(tmp_path) == ["rep"]  # no `.rep.*.old` nor `.rep.*.tmp` left
    assert (out / "table.md").read_text() != "previous run\n"  # the swap completed: the new run, whole
    again = tmp_path / "again"
    assert sorted(os.listdir(out)) == sorted(os.path.relpath(p, again) for p in rp.write_outputs(tiny_result, again))


# ------------------------------------------------------------------ an interrupt Python swallows
class _InterruptInFinalizer:
    """Raises SIGINT in its own finalizer: Python runs the handler there, and prints and ignores its exception."""

    def __del__(self):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10_000):  # the handler runs at one of these bytecodes, inside the finalizer
            pass


@pytest.fixture
def default_sigint():
    """Python's own SIGINT handler for the test (a test runner may have set another), put back after it."""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


def test_an_interrupt_swallowed_in_a_finalizer_still_stops_the_write(tmp_path, default_sigint, capsys):
    from sihd.io import atomic_write_text, interrupts_recorded, output_directory

    target = tmp_path / "a.txt"
    with interrupts_recorded() as seen:
        _InterruptInFinalizer()  # collected at once: its KeyboardInterrupt is lost, but recorded
        assert seen == [signal.SIGINT]
        with pytest.raises(KeyboardInterrupt):
            atomic_write_text(target, "x")
        with pytest.raises(KeyboardInterrupt):
            with output_directory(tmp_path / "out", not_previous_run=lambda p: "", command="test") as d:
                (tmp_path / d / "f.txt").write_text("y")
    assert os.listdir(tmp_path) == []  # neither output, nor a temporary file or directory
    assert "KeyboardInterrupt" not in capsys.readouterr().err  # not reported as an ignored exception
    # outside the block the record is gone, and the same write succeeds
    atomic_write_text(target, "x")
    assert target.read_text() == "x"


def test_without_the_block_the_finalizers_interrupt_is_only_reported(tmp_path, default_sigint):
    # what Python does on its own: the exception is printed and ignored, and the write goes on (the block above
    # is what makes the interrupt count)
    from sihd.io import atomic_write_text

    seen = []
    before = sys.unraisablehook
    sys.unraisablehook = lambda u: seen.append(u.exc_type)
    try:
        _InterruptInFinalizer()
    finally:
        sys.unraisablehook = before
    assert seen == [KeyboardInterrupt]
    atomic_write_text(tmp_path / "a.txt", "x")
    assert (tmp_path / "a.txt").read_text() == "x"


def test_cli_exits_130_when_the_interrupt_was_swallowed(tmp_path, default_sigint, capsys, monkeypatch):
    # the interrupt lost in a finalizer after the last output: the command still says it was interrupted
    import sihd.cli.differentiate as cmd
    from sihd import cli

    def run(args):
        _InterruptInFinalizer()
        return 0

    monkeypatch.setattr(cmd, "run", run)
    src = tmp_path / "in.csv"
    src.write_text("y\n1\n2\n3\n")
    assert cli.main(["differentiate", str(src), "-c", "y", "--h", "0.1", "--raw", "-o", str(tmp_path / "o.csv")]) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err, err
