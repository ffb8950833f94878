"""A new kernel method is its kernel functions, its class and one registration call.

The worked example of docs/core.md ("Adding a method: the worked example") is
written, block after block, into a module ``toy_method.py`` in a temporary
folder; with no file of the package edited, a script imports it and runs the
toy through the registry's live views, ``sihd.tune`` with a reference
derivative, the benchmark (its method list and a tiny run), ``sihd export-c``
(the command line's ``main()`` in the same process), the contract test
(``tests/test_contract.py``'s checks on the toy class), and then registers a
second toy of the same layout whose step computes something else: each runs
its own step. The C the command wrote is compiled and compared with
``step()``, bit for bit in double.

The toys run in a process of their own: nothing is ever unregistered (a
kernel's code indexes its compiled loops), and this process's registry is
the package's.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import sihd
from test_export_c import CC, _driver, _recorded_input, _start, needs_cc

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs" / "core.md"
SECTION = "## Adding a method: the worked example"

_BLOCK = re.compile(r"^( *)```python\n(.*?)^\1```$", re.M | re.S)


def worked_example() -> str:
    """The python blocks of the worked example of docs/core.md, in order, as one module's text."""
    text = DOCS.read_text(encoding="utf-8")
    start = text.index(SECTION)
    end = text.index("\n## ", start + len(SECTION))
    blocks = []
    for m in _BLOCK.finditer(text[start:end]):
        indent = len(m.group(1))
        blocks.append("".join(ln[indent:] if ln.strip() else "\n" for ln in m.group(2).splitlines(True)))
    assert len(blocks) == 3, "the worked example is three python blocks: the kernel functions, the class, the call"
    return "\n\n".join(blocks)


#: a second toy registered after the first: the same layout, another step (another error level and
#: the branches the other way round)
TOY2 = '''
import numba as nb

import sihd
from sihd.kernels import Kernel
from sihd.kernels.power import spow

from toy_method import Toy, toy_consts, toy_predict


@nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def step_toy2(c, s, y):
    x1, x2, w = s
    xp = x1 + c[0] * x2
    e = y - xp
    nw = c[5] * w + c[6] * (e * e)
    if nw < c[4]:
        nx2 = x2 + c[2] * spow(e, c[3])
    else:
        nx2 = x2 + c[2] * e
    return xp + c[1] * e, nx2, nw


class Toy2(Toy):
    method = "toy2"
    label = "second toy tracker"
    kernel = Kernel(name="toy2", step=step_toy2, predict=toy_predict, consts=toy_consts,
                    width=3, nout=2, nconst=7)


sihd.register(Toy2)
'''

#: the script run in a process of its own, in the folder of the two modules; it prints one JSON line
SCRIPT = r'''
import json
import math
import sys

import numpy as np

import sihd
import sihd.kernels as K
from sihd.kernels.python import python_version

assert "toy" not in sihd.METHODS
methods_view = sihd.METHODS  # a view taken before the registration: it sees the toy too
import toy_method
from toy_method import Toy

out = {}
# ---- registered: the class and its kernel, by the one call
assert sihd.get_method("toy") is Toy and "toy" in methods_view and methods_view[-1] == "toy"
assert K.registered(Toy.kernel) is Toy.kernel and K.KERNELS["toy"] is Toy.kernel
assert Toy.kernel.code == len(K.KERNELS) - 1 and Toy.kernel.source.problem() is None
assert Toy.kernel.label == "toy"
from sihd.export_c import EXPORTABLE
from sihd.tuning import KERNEL_CODES, SPACES
assert EXPORTABLE["toy"] is Toy and KERNEL_CODES["toy"][0] is Toy.kernel and SPACES["toy"] is Toy.search_space

# ---- sihd.tune with a reference derivative (a small search: few samples, a small population)
h = 1e-3
t = np.arange(600) * h
y = np.sin(2 * np.pi * 3.0 * t) + 0.01 * np.random.default_rng(0).standard_normal(t.size)
ref = 2 * np.pi * 3.0 * np.cos(2 * np.pi * 3.0 * t)
half = t.size // 2
r = sihd.tune("toy", y, h, reference=ref, start=half, options=dict(maxiter=3, popsize=4, seed=0))
assert math.isfinite(r.score) and set(r.params) <= set(Toy.param_ranges), r
tuned = Toy(h=h, **r.params).process(y).x2
default = Toy(h=h).process(y).x2
mse = lambda x2: float(np.mean((x2[half:] - ref[half:]) ** 2))  # noqa: E731
# the score is the kernel loop's: the same x2 as process() (one step source), its squared errors summed
# one sample after the other from the first scored one, over their count (one record: the mean over
# records is that value); summed in that order here, it is the same float
acc = 0.0
for e2 in (tuned[half:] - ref[half:]) ** 2:
    acc += float(e2)
assert acc / (t.size - half) == r.score, (acc / (t.size - half), r.score)
out["tuned"] = r.params
out["tuned_mse"], out["default_mse"] = mse(tuned), mse(default)

# ---- the benchmark: its method list, and a tiny run with the toy
from sihd.experiments import bench as B
from sihd.experiments.bench.config import METHODS as BENCH_METHODS, SignalSpec
from sihd.experiments.bench.spaces import BASELINE_SPACES, space_for
assert "toy" in BENCH_METHODS and "toy" in B.Config.quick().methods and "toy" in B.Config.full().methods
assert "toy" in BASELINE_SPACES and space_for("toy", 2e-3).names == Toy.search_space.names
cfg = B.Config(signals=[SignalSpec("rc", dict(h=2e-3, noise_std=0.05, duration=0.4))], methods=("toy", "zero"),
               maxiter=1, popsize=2, heldout_seeds=(1,), throughput_samples=200, offline=False)
res = B.run(cfg.validate())
rows = [row for row in res["rows"] if row["method"] == "toy"]
assert len(rows) == 1 and math.isfinite(rows[0]["rmse"]), res["rows"]
out["bench_methods"] = list(B.Config.quick().methods)

# ---- sihd export-c, the command line in this process
import test_contract as C

# the typical parameters, with the threshold inside the range of the error level w on this record
# (about its median), so that the record compared in C takes both branches of the step
prm = {**C.typical(Toy), "thr": 0.65}
record = json.loads(open("record.json").read())
hc, yc = record["h"], np.array([math.nan if v is None else v for v in record["y"]])
from sihd.cli import main

argv = ["export-c", "--method", "toy", "--h", repr(hc), "-o", "c", "--quiet"]
for k, v in prm.items():
    argv += ["--param", f"{k}={v!r}"]
assert main(argv) == 0
d = Toy(h=hc, nan_policy="predict", **prm)
steps = np.array([d.step(float(v)) for v in yc])  # one sample at a time, as the C is called
assert "step" in d.__dict__  # the one-sample path: the step's source specialized to the object
np.save("python_steps.npy", steps)
out["exported"] = prm
# both branches of the step are taken on the record (w above and below thr)
step, predict, c = python_version(toy_method.step_toy), python_version(toy_method.toy_predict), tuple(d._c.tolist())
s, above, finite = (float(yc[0]), 0.0, 0.0), 0, 0
for v in yc:
    if math.isnan(v):
        s = predict(c, s)
        continue
    s = step(c, s, float(v))
    above, finite = above + (s[2] > c[4]), finite + 1
out["above_thr"] = [above, finite]

# ---- the contract test, every check on the toy class
C.check_all(Toy)

# ---- a second toy registered after it runs its own step
first = Toy(h=h).process(y).x
import toy2_method
from toy2_method import Toy2

assert sihd.METHODS[-2:] == ("toy", "toy2") and Toy2.kernel.code == Toy.kernel.code + 1
assert Toy2.kernel.key != Toy.kernel.key
for cls in (Toy, Toy2):  # each kernel's loops are named by its own key
    loops = K.kernels_for(cls.kernel)
    assert loops.run.py_func.__qualname__.endswith(f"_{cls.kernel.name}_{cls.kernel.key:014x}")
assert K.kernels_for(Toy2.kernel).run is not K.kernels_for(Toy.kernel).run


def plain(step, c, y):
    # the step as plain Python from the default start (x1 = the first sample, the rest 0)
    s, xs = (float(y[0]), 0.0, 0.0), []
    for v in y:
        s = step(c, s, float(v))
        xs.append(s[:2])
    return np.array(xs)


second = Toy2(h=h).process(y).x
d2 = Toy2(h=h)
np.testing.assert_array_equal(np.array([d2.step(float(v)) for v in y]), second)
np.testing.assert_array_equal(second, plain(python_version(toy2_method.step_toy2), tuple(d2._c.tolist()), y))
np.testing.assert_array_equal(first, plain(python_version(toy_method.step_toy), tuple(Toy(h=h)._c.tolist()), y))
np.testing.assert_array_equal(Toy(h=h).process(y).x, first)  # the first toy's results are unchanged
assert not np.array_equal(first, second)
C.check_declares_itself(Toy2, C.typical(Toy2))

# ---- a name registered twice is refused, and a refused class leaves nothing registered
from sihd.kernels import Kernel

try:
    K.register(Kernel(name="toy", step=toy_method.step_toy, predict=toy_method.toy_predict,
                      consts=toy_method.toy_consts, width=3, nout=2, nconst=7))
    raise AssertionError("a second kernel named 'toy' was registered")
except ValueError as exc:
    assert "'toy' is already registered" in str(exc), exc
try:
    sihd.register(type("Again", (Toy,), {}))
    raise AssertionError("a second method named 'toy' was registered")
except ValueError as exc:
    assert "'toy' is already registered" in str(exc), exc
n_kernels = len(K.KERNELS)
try:
    sihd.register(type("Toy3", (Toy,), {"method": "toy3", "kernel": Kernel(
        name="toy2", step=toy2_method.step_toy2, predict=toy_method.toy_predict, consts=toy_method.toy_consts,
        width=3, nout=2, nconst=7)}))
    raise AssertionError("a kernel named 'toy2' was registered twice")
except ValueError as exc:
    assert "'toy2' is already registered" in str(exc), exc
assert "toy3" not in sihd.METHODS and len(K.KERNELS) == n_kernels
print(json.dumps(out))
'''


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory):
    """The script's folder and what it printed, after it ran to the end."""
    d = tmp_path_factory.mktemp("toy")
    (d / "toy_method.py").write_text(worked_example(), encoding="utf-8")
    (d / "toy2_method.py").write_text(TOY2, encoding="utf-8")
    (d / "run_toys.py").write_text(SCRIPT, encoding="utf-8")
    h, y = _recorded_input()
    (d / "record.json").write_text(json.dumps({"h": h, "y": [None if np.isnan(v) else float(v) for v in y]}))
    src = str(Path(sihd.__file__).resolve().parent.parent)  # the sihd this process imported
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([src, str(Path(__file__).resolve().parent), str(d)])
    env.setdefault("NUMBA_NUM_THREADS", "2")
    r = subprocess.run([sys.executable, "run_toys.py"], cwd=d, env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, f"the toy script failed:\n{r.stdout}\n{r.stderr}"
    return d, json.loads(r.stdout.strip().splitlines()[-1]), (h, y)


def test_the_worked_example_is_the_toy_and_one_call_registers_it():
    text = worked_example()
    assert text.count("sihd.register(") == 1 and text.rstrip().endswith("sihd.register(Toy)")
    assert "kernel = Kernel(name=\"toy\"" in text and "spow(" in text and "if nw > c[4]:" in text
    # this process's registry is the package's: the toys ran in their own process
    assert "toy" not in sihd.METHODS and "toy" not in sihd.kernels.KERNELS
    assert sihd.METHODS == tuple(sihd.methods.REGISTRY) and sihd.METHODS[0] == "sihd2"
    with pytest.raises(ValueError, match="a method named 'sihd2' is already registered"):
        sihd.register(sihd.SIHD2)  # a built-in class is registered once


def test_toy_runs_through_the_tuner_the_benchmark_the_export_and_the_contract(toy_run):
    d, out, _ = toy_run
    assert set(out["tuned"]) >= {"k1", "k2", "alpha", "thr"}
    assert out["tuned_mse"] <= out["default_mse"]  # the search found better than the defaults
    assert "toy" in out["bench_methods"] and "toy2" not in out["bench_methods"]
    assert (d / "c" / "sihd_toy.h").is_file() and (d / "c" / "sihd_toy.c").is_file()
    source = (d / "c" / "sihd_toy.c").read_text()
    assert "emitted from step_toy (sihd.kernels)" in source and "emitted from toy_predict" in source
    assert "double x3;" in (d / "c" / "sihd_toy.h").read_text()  # the level w, an internal state
    above, finite = out["above_thr"]
    assert min(above, finite - above) > finite // 5  # the record compared in C takes both branches of the step


@needs_cc
def test_toy_c_export_is_bit_exact_against_step(toy_run):
    d, _, (h, y) = toy_run
    # the driver runs the export from init and from init_at; the stream from init is compared here
    (d / "c" / "drv.c").write_text(_driver(["sihd_toy"], {"sihd_toy": _start(2)}))
    # the flags of tests/test_export_c.py: C99, no floating-point contraction
    cmd = [CC, "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-pedantic", "-Werror", "-DREAL=double",
           "drv.c", "sihd_toy.c", "-lm", "-o", "drv"]
    r = subprocess.run(cmd, cwd=d / "c", capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    text = "\n".join("nan" if np.isnan(v) else f"{v:.17g}" for v in y)
    printed = subprocess.run([str(d / "c" / "drv")], input=text, capture_output=True, text=True, check=True).stdout
    c = np.array([ln.split() for ln in printed.splitlines()], dtype=np.float64)[:, :2]
    py = np.load(d / "python_steps.npy")
    assert c.shape == py.shape == (y.size, 2) and np.all(np.isfinite(py))
    assert c.view(np.int64).tolist() == py.view(np.int64).tolist()
