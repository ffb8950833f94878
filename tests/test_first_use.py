"""First use after installation: what compiles, and what the user is told.

Each test runs a new Python process with an empty numba cache, as after
``pip install``: a stream of ``step()`` calls compiles no loop (the step runs
as Python); the first ``process()`` compiles its loop and says so in an INFO
record of ``sihd.kernels``; the command line prints that record on stderr the
first time and is silent once numba has cached the loop, and with ``--quiet``.
"""

import os
import subprocess
import sys

import numpy as np

_STEPS_ONLY = """
import numpy as np
from numba.core import event
import sihd
with event.install_recorder("numba:compile") as rec:
    for cls in (sihd.SIHD2, sihd.SIHD1, sihd.SIHDN, sihd.Levant):
        d = cls(h=1e-3)
        for y in np.sin(np.arange(50) * 1e-2):
            d.step(float(y))
names = {ev.data["dispatcher"].py_func.__qualname__ for _, ev in rec.buffer if ev.is_start}
# the constants are computed by compiled functions (at construction); no loop is compiled
print(sorted(n for n in names if "_code" in n))
"""

_PROCESS = """
import logging, sys
import numpy as np
import sihd
logging.basicConfig(level=logging.INFO, stream=sys.stdout, format="%(name)s %(levelname)s %(message)s")
sihd.LinearObserver(h=1e-3, theta1=0.5, theta2=0.5).process(np.arange(10.0))
"""


def _run(args, cache, **kw):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    return subprocess.run(args, env=env, capture_output=True, text=True, timeout=300, **kw)


def test_a_stream_of_steps_compiles_no_loop(tmp_path):
    r = _run([sys.executable, "-c", _STEPS_ONLY], tmp_path / "cache")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"


def test_the_first_process_logs_that_it_compiles_and_the_second_does_not(tmp_path):
    cache = tmp_path / "cache"
    first = _run([sys.executable, "-c", _PROCESS], cache)
    assert first.returncode == 0, first.stderr
    assert "sihd.kernels INFO compiling the process() loop of linear observer" in first.stdout
    second = _run([sys.executable, "-c", _PROCESS], cache)
    assert second.returncode == 0, second.stderr
    assert "compiling" not in second.stdout


def test_the_command_line_says_when_it_compiles(tmp_path):
    y = np.sin(np.arange(200) * 1e-2)
    src = tmp_path / "in.csv"
    np.savetxt(src, np.column_stack([np.arange(200) * 1e-2, y]), delimiter=",", header="t,y", comments="")
    cache = tmp_path / "cache"
    cmd = [sys.executable, "-m", "sihd.cli", "differentiate", str(src), "--column", "y", "--h", "0.01",
           "--method", "linear_observer", "--param", "theta1=0.5", "--param", "theta2=0.5", "--force"]
    quiet = _run(cmd + ["-o", str(tmp_path / "q.csv"), "--quiet"], tmp_path / "cache_quiet")
    assert quiet.returncode == 0 and quiet.stderr == "", quiet.stderr
    first = _run(cmd + ["-o", str(tmp_path / "a.csv")], cache)
    assert first.returncode == 0, first.stderr
    lines = first.stderr.splitlines()
    assert lines[0] == ("sihd: compiling the process() loop of linear observer "
                        "(first use after installation; numba caches it)")
    second = _run(cmd + ["-o", str(tmp_path / "b.csv")], cache)
    assert second.returncode == 0 and "compiling" not in second.stderr
