"""numba's on-disk cache follows the kernel sources (sihd.kernels.cachekey).

numba keys a cached function on its own file only: a loop that inlines a step
from another file would keep the old step after that file alone changed (a
reinstall that keeps the package's __pycache__). These tests check that each
cached function that calls into another file carries the source key (a closure
value, or its name for the loops compiled per scheme), and, end to end, that
editing the file of the steps alone changes what a cached loop computes.
"""

import importlib
import inspect
import os
import pkgutil
import shutil
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest
from numba.core.registry import CPUDispatcher

import sihd
from sihd import kernels
from sihd.kernels import cachekey


def _sihd_file(obj):
    try:
        f = inspect.getsourcefile(obj)
    except TypeError:  # a built-in (no source file): not one of sihd's
        return None
    if f is None:
        return None
    f = Path(f).resolve()
    root = Path(sihd.__file__).resolve().parent
    return f if root in f.parents else None


def _cached_dispatchers():
    """Every cache=True numba function of the package, closures included."""
    from sihd import kernels

    found = {}

    def add(obj):
        if isinstance(obj, CPUDispatcher) and _sihd_file(obj.py_func) is not None:
            if type(obj._cache).__name__ != "NullCache":
                found[id(obj)] = obj

    for mod in pkgutil.walk_packages(sihd.__path__, "sihd."):
        m = importlib.import_module(mod.name)
        for v in vars(m).values():
            add(v)
            if isinstance(v, dict):
                for w in v.values():
                    add(w)
                    if isinstance(w, types.SimpleNamespace):
                        for u in vars(w).values():
                            add(u)
    for kern in kernels.KERNELS.values():
        for u in vars(kernels.kernels_for(kern)).values():
            add(u)
    return list(found.values())


def _reachable_files(d):
    """The sihd files of every numba function ``d`` calls, directly or not."""
    seen, files, todo = set(), set(), [d.py_func]
    while todo:
        f = todo.pop()
        if id(f) in seen:
            continue
        seen.add(id(f))
        files.add(_sihd_file(f))
        g = f.__globals__
        cells = [c.cell_contents for c in (f.__closure__ or ())]
        names = f.__code__.co_names
        cand = [g[n] for n in names if n in g] + cells
        for obj in list(cand):
            if isinstance(obj, types.ModuleType):
                cand += [getattr(obj, n) for n in names if hasattr(obj, n)]
        for obj in cand:
            if isinstance(obj, CPUDispatcher) and _sihd_file(obj.py_func) is not None:
                todo.append(obj.py_func)
    files.discard(None)
    return files


def test_the_survey_finds_the_cached_loops():
    names = {d.py_func.__qualname__ for d in _cached_dispatchers()}
    tails = {name: f"k{kernels.KERNELS[name].code}_{name}_{kernels.KERNELS[name].key:014x}"
             for name in ("sihd2", "backward_difference", "alpha_beta_gamma", "zero")}
    tail = tails["sihd2"]
    for expected in (f"run_{tail}", f"run_grouped_{tail}", f"population_sse_{tail}",
                     f"population_sensitivity_{tail}", f"run_{tails['backward_difference']}",
                     f"run_{tails['alpha_beta_gamma']}", f"run_grouped_{tails['zero']}", "fir_pair",
                     "paper_consts", "iterate_kernel"):
        assert expected in names


@pytest.mark.parametrize("d", _cached_dispatchers(), ids=lambda d: d.py_func.__qualname__)
def test_cached_functions_that_call_other_files_close_over_the_key(d):
    if d.targetoptions.get("inline") == "always":
        # inlined as IR into each caller when the caller compiles, from the
        # current source: only the callers' cache entries can go stale
        return
    own = _sihd_file(d.py_func)
    others = _reachable_files(d) - {own}
    if not others:
        return
    sources = {Path(p).resolve() for p in cachekey.SOURCES}
    assert others <= sources, f"{d.py_func.__qualname__} inlines {sorted(map(str, others - sources))}, not in SOURCES"
    cells = [c.cell_contents for c in (d.py_func.__closure__ or ())]
    # numba names its cache files after the qualified name: a kernel's loops carry its key, a hash of KEY
    # and of the kernel's own sources (test_kernel_keys_follow_key_and_sources)
    named = any(d.py_func.__qualname__.endswith(f"_{k.name}_{k.key:014x}") for k in kernels.KERNELS.values())
    assert named or any(c is cachekey.KEY or (type(c) is int and c == cachekey.KEY) for c in cells), (
        f"{d.py_func.__qualname__} calls into {sorted(p.name for p in others)} but does not carry KEY"
    )


def test_the_key_changes_with_every_source_byte(tmp_path):
    a = tmp_path / "a.py"
    b = tmp_path / "b.py"
    a.write_bytes(b"x = 1\n")
    b.write_bytes(b"y = 2\n")
    k = cachekey.source_key([a, b])
    assert k == cachekey.source_key([a, b])
    assert 0 <= k < 2**56
    a.write_bytes(b"x = 2\n")
    assert cachekey.source_key([a, b]) != k
    a.write_bytes(b"x = 1\n")
    assert cachekey.source_key([b, a]) != k  # order and boundaries count
    assert cachekey.source_key([tmp_path / "a.p", tmp_path / "yb.py"]) != k


_PROBE = """
import sys
import numpy as np
import sihd
assert sihd.__file__.startswith(sys.argv[1]), sihd.__file__
t = np.arange(400) * 0.01
d = sihd.ExplicitHomogeneous(h=0.01, alpha=0.7, mu=2.0, lambda1=3.0, lambda2=1.5)
np.save(sys.argv[2], d.process(np.sin(3 * t) + 0.01 * np.cos(40 * t)).x2)
"""

_OLD = "        nx1 = x1 + c[0] * x2 + c[5] * spow(e, a)\n        nx2 = x2 + c[6] * spow(e, c[9])\n"
_NEW = "        nx1 = x1 + c[0] * x2 + c[5] * spow(e, a)\n        nx2 = x2 + 2.0 * c[6] * spow(e, c[9])\n"


def test_editing_steps_alone_recompiles_the_cached_loops(tmp_path):
    """Run a cached loop from a copy of the package, edit only paper.py, the file of
    the steps (loops.py keeps its stamp, as after a reinstall over a kept
    __pycache__), run again: the loop must use the new step. Doubling the x2
    correction of the explicit step is, bit for bit, the scheme with lambda2 doubled."""
    src = Path(sihd.__file__).resolve().parent
    pkg = tmp_path / "pkg"
    shutil.copytree(src, pkg / "sihd", ignore=shutil.ignore_patterns("__pycache__"))
    steps = pkg / "sihd" / "kernels" / "paper.py"
    text = steps.read_text()
    assert text.count(_OLD) == 1, "the explicit step moved: update _OLD in this test"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["PYTHONPATH"] = str(pkg)
    probe = tmp_path / "probe.py"
    probe.write_text(_PROBE)

    def run(name):
        out = tmp_path / name
        subprocess.run([sys.executable, str(probe), str(pkg), str(out)], env=env, check=True,
                       cwd=tmp_path, timeout=300)
        return np.load(out)

    before = run("before.npy")
    assert any((pkg / "sihd" / "kernels" / "__pycache__").glob("loops.*.nbc")), "nothing was cached"
    driver = pkg / "sihd" / "kernels" / "loops.py"
    stamp = driver.stat().st_mtime_ns
    steps.write_text(text.replace(_OLD, _NEW))
    after = run("after.npy")
    assert driver.stat().st_mtime_ns == stamp

    t = np.arange(400) * 0.01
    y = np.sin(3 * t) + 0.01 * np.cos(40 * t)
    mk = dict(h=0.01, alpha=0.7, mu=2.0)
    np.testing.assert_array_equal(before, sihd.ExplicitHomogeneous(**mk, lambda1=3.0, lambda2=1.5).process(y).x2)
    assert not np.array_equal(after, before), "the cached loop kept the old step"
    np.testing.assert_array_equal(after, sihd.ExplicitHomogeneous(**mk, lambda1=3.0, lambda2=3.0).process(y).x2)



def test_every_compiled_function_of_the_loops_has_a_name_of_its_own_scheme():
    """numba names a compiled function's symbol after its qualified name and a per-process counter,
    and a loop loaded from the disk cache carries the symbols of the process that compiled it.
    Two schemes' helpers of the same name could then share a symbol when their loops, compiled in
    different processes, are loaded into one (a loop of SIHD-1 calling SIHD-2's helper). So every
    function the loops call (not inline), the scheme's step and prediction included, carries the
    kernel's code, name and key in its name."""
    from numba.core.registry import CPUDispatcher

    from sihd.kernels import loops

    seen = {}
    # the paper's schemes, a generated step whose state the loops call (SIHD-3, Levant's of width 4)
    # and one they inline (SIHD-5)
    names = ("explicit", "sihd1", "sihd2", "linear_observer", "sihdn3", "levant2_1", "sihdn5")
    for kern in (kernels.KERNELS[n] for n in names):
        code = kern.code
        ns = loops.make_kernels(kern)
        g = ns.run.py_func.__globals__
        four = g["_run_four"].py_func.__globals__  # the interleaved loop's own namespace
        assert four is not g
        # the helpers made for this kernel: those of the loops' own namespace and of the interleaved
        # loop's, and the step and the prediction (their globals are the scheme's) where they are called
        called = [v for k, v in {**four, **g}.items() if isinstance(v, CPUDispatcher)
                  and not v.targetoptions.get("inline")
                  and (v.py_func.__globals__ in (g, four) or k in ("STEP", "PREDICT"))]
        assert {d.py_func.__name__ for d in called} >= {"_run_one", "_run_four", "_score_sse", "_score_sensitivity"}
        step_called = kern.width <= loops.CALLED_STEP_WIDTH
        for k in ("STEP", "PREDICT"):
            assert (g[k] in called) == step_called, (kern.name, k)
            assert four[k] is getattr(kern, k.lower())  # inlined in numba's IR there
        assert len(called) == len({id(d) for d in called}) == 4 + 2 * step_called
        for d in called + [ns.run, ns.population_sse]:
            name = d.py_func.__qualname__
            assert name.endswith(f"_k{code}_{kern.name}_{kern.key:014x}"), name
            assert name not in seen, (name, seen.get(name))
            seen[name] = code


@pytest.mark.parametrize("name", ["sihd2", "sihdn4", "levant3_0", "alpha_beta_gamma"])
def test_llvm_inlines_the_step_the_loops_call(name):
    """Where the single-channel loops call the step rather than inline it in numba's IR, LLVM inlines
    it: no call to the step or the prediction is left in the optimized code of the running and the
    scoring loop (a call per sample would cost more than a short step). Compiled afresh (not from the
    disk cache, which keeps no IR)."""
    import re

    import numba as nb

    from sihd.kernels import loops

    kern = kernels.KERNELS[name]
    assert kern.width <= loops.CALLED_STEP_WIDTH
    ns = loops.make_kernels(kern)
    step, predict = (ns.run.py_func.__globals__[k].py_func.__qualname__ for k in ("STEP", "PREDICT"))
    W, n = kern.width, 8
    run = nb.njit(nogil=True, error_model="numpy")(ns.run.py_func)
    run(np.zeros(64), np.full(kern.nconst, 1e-3), np.zeros((n, 1)), np.empty(0), np.nan, 1e-3, np.zeros((1, W)),
        False, np.inf, np.empty((0, 0)), np.zeros((n, 1, kern.nout)), 0, 1)
    score = nb.njit(nogil=True, error_model="numpy")(ns.population_sse.py_func)
    score(np.zeros((1, 64)), kern.nconst, np.zeros((n, 1)), np.zeros((n, 1)), np.empty((0, 0)), 1e-3, 0, 1,
          np.zeros(1))
    for d in (run, score):
        ir = d.inspect_llvm(d.signatures[0])
        called = re.findall(r"call [^@\n]*@\"?([^\"(\s]+)", ir)
        assert called, "no call at all: the pattern no longer matches numba's IR"
        assert not [c for c in called if step in c or predict in c], (name, d.py_func.__name__)


def test_kernel_keys_follow_key_and_sources(monkeypatch):
    """A kernel's key hashes KEY (every source file of the package) and the captured sources of its
    own functions: the paper's kernels share their functions' file but not their steps, and every
    key is distinct; the key of the same record changes with KEY."""
    from sihd.kernels import registry

    keys = {k.key for k in kernels.KERNELS.values()}
    assert len(keys) == len(kernels.KERNELS) >= 41
    sihd2 = kernels.KERNELS["sihd2"]
    sources = [kernels.capture_source(f) for f in (sihd2.step, sihd2.predict, sihd2.consts, sihd2.move)]
    assert registry._key(sihd2, sources) == sihd2.key
    monkeypatch.setattr(registry, "KEY", cachekey.KEY ^ 1)
    assert registry._key(sihd2, sources) != sihd2.key
