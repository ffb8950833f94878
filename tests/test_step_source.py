"""step() is specialized from the source captured when its kernel was defined, checked against numba's code.

The one-sample path of ``step()`` rewrites a kernel step's source
(sihd.kernels.python); ``process()`` runs the code numba compiled at import.
These tests check that the two cannot part: the source is captured at the
kernel's definition and compared with the compiled code object, a file edited
or made unreadable after import changes nothing, and a kernel whose source is
missing or does not match takes the process path, logged once.

Every comparison below is exact (``==`` on floats, ``assert_array_equal``):
the paths evaluate the same IEEE-754 operations in the same order, so any
difference, even one ulp, is a failure.
"""

import importlib
import inspect
import linecache
import logging
import os
import re
import sys
import types

import numba
import numpy as np
import pytest

import sihd
from sihd import kernels as K
from sihd.kernels import python as kpy
from sihd.kernels.levant import BY_ORDER as LEVANT
from sihd.kernels.paper import SIHD2, step_sihd2
from sihd.kernels.power import spow
from sihd.kernels.sihdn import BY_ORDER as SIHDN

H = 1e-3

#: the schemes of the sources-unavailable checks: a file-defined step with an inlined callee
#: (SIHD-2 calls the signed power) and two generated ones (SIHD-3, Levant's of order 2)
SCHEMES = [
    pytest.param(sihd.SIHD2, {}, SIHD2, id="sihd2"),
    pytest.param(sihd.SIHDN, {"n": 3}, SIHDN[3], id="sihdn3"),
    pytest.param(sihd.Levant, {}, LEVANT[2, 0], id="levant"),
]


def _signal(n=200):
    # a sine with a little noise, the same on every run (seeded)
    t = np.arange(n) * H
    return np.sin(7.0 * t) + 1e-3 * np.random.default_rng(0).standard_normal(n)


def _first_use(monkeypatch):
    """Forget the one-sample paths made so far and the kernels already logged, for this test only:
    the next step() rewrites its kernel's source again (its first use)."""
    monkeypatch.setattr(kpy, "_MADE", {})
    monkeypatch.setattr(kpy, "_LOGGED", set())


def _records(caplog):
    return [r for r in caplog.records if r.name == "sihd.kernels" and r.levelno >= logging.WARNING]


def _steps(cls, kw, y):
    d = cls(h=H, **kw)
    out = np.array([d.step(float(v)) for v in y])
    return d, out


# ---------------------------------------------------------------- the captured table

def test_every_kernel_of_the_table_has_a_checked_source():
    """Each record carries the source captured at its definition, and it compiles to numba's code,
    after linecache is cleared (the generated sources do not live there)."""
    linecache.clearcache()
    checked = 0
    for code, spec in K.KERNELS.items():
        assert spec.source is K.capture_source(spec.step), code  # captured once, kept with the record
        assert spec.source.text is not None, code
        assert spec.source.problem() is None, (code, spec.source.problem())
        checked += 1
    # 6 paper/linear, 7 SIHD-n orders, 28 Levant orders, 3 trackers (backward difference, alpha-beta-gamma, zero)
    assert checked == len(K.KERNELS) >= 44
    # the signed power SIHD-2 inlines was captured with it
    assert SIHD2.source.callees == (K.capture_source(spow),)


def test_code_difference_compares_constants_by_type_and_bits_and_recurses():
    def code_of(src, name="f"):
        module = compile(src, "<test>", "exec")
        return next(c for c in module.co_consts if isinstance(c, types.CodeType) and c.co_name == name)

    base = code_of("def f(x):\n    return [v * 2.0 for v in x]\n")
    assert kpy.code_difference(base, code_of("def f(x):\n    return [v * 2.0 for v in x]\n")) is None
    # a constant in the nested comprehension: found by the recursion
    got = kpy.code_difference(base, code_of("def f(x):\n    return [v * 3.0 for v in x]\n"))
    assert got == "f.<listcomp>.co_consts"
    # equal as numbers, different constants: 0.0 and -0.0, 2.0 and 2 (== would call them equal)
    zero = code_of("def f(x):\n    return x + 0.0\n")
    assert kpy.code_difference(zero, code_of("def f(x):\n    return x + -0.0\n")) == "f.co_consts"
    assert kpy.code_difference(code_of("def f(x):\n    return x * 2.0\n"),
                               code_of("def f(x):\n    return x * 2\n")) == "f.co_consts"
    assert kpy.code_difference(zero, code_of("def f(y):\n    return y + 0.0\n")) == "f.co_varnames"


# ---------------------------------------------------------------- (a) a module edited after import

_TOY = '''\
import math

import numba as nb


@nb.njit(inline="always", error_model="numpy")
def toy_gain(e, a):
    return math.copysign(math.exp2(a * math.log2(abs(e))), e) if e != 0.0 else 0.0


@nb.njit(error_model="numpy")
def step_toy(c, s, y):
    x1, x2 = s
    e = y - x1
    nx2 = x2 + c[1] * toy_gain(e, c[2])
    nx1 = x1 + c[0] * nx2 + c[3] * e
    return nx1, nx2
'''

#: edits of the step and of the function it inlines: each changes what the toy computes
_EDITS = [("nx1 = x1 + c[0] * nx2 + c[3] * e", "nx1 = x1 + c[0] * nx2 + 2.0 * c[3] * e"),
          ("math.exp2(a * math.log2", "math.exp2((a + 0.25) * math.log2")]


def test_a_module_edited_after_import_keeps_the_captured_source(tmp_path, monkeypatch):
    path = tmp_path / "sihd_toy_kernel.py"
    path.write_text(_TOY)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "sihd_toy_kernel", raising=False)
    monkeypatch.setattr(kpy, "CAPTURED", dict(kpy.CAPTURED))  # the toy's records leave with the test
    _first_use(monkeypatch)
    mod = importlib.import_module("sihd_toy_kernel")
    rec = K.capture_source(mod.step_toy)  # as the kernel table does at the definition
    assert [r.name for r in rec.callees] == ["toy_gain"]

    # the file changes on disk after import (newer mtime, a fresh linecache)
    edited = _TOY
    for old, new in _EDITS:
        assert edited.count(old) == 1
        edited = edited.replace(old, new)
    path.write_text(edited)
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    linecache.clearcache()
    assert "2.0 * c[3] * e" in inspect.getsource(mod.step_toy)  # what a re-read would now see

    c = np.array([0.01, 3.0, 0.6, 0.5])
    edited_ns: dict = {}
    exec(compile(edited.replace("@nb.njit", "# "), "<edited toy>", "exec"), edited_ns)  # the edit, as Python
    fallback = lambda y: "fallback"  # noqa: E731  (no sample below is non-finite)
    state = (0.2, -1.0)
    step, live = K.one_sample_step(mod.step_toy, c, state, 2, fallback, None)
    y = _signal(50)
    compared = differs = 0
    for v in y:
        want = mod.step_toy(c, state, float(v))  # the code numba compiled at import
        assert step(float(v)) == want
        assert live() == want
        differs += edited_ns["step_toy"](c, state, float(v)) != want
        state = want
        compared += 1
    assert compared == 50
    assert differs == compared  # the edited source would have given other values at every sample


# ---------------------------------------------------------------- (b) sources made unavailable

@pytest.mark.parametrize("cls, kw, code", SCHEMES)
def test_step_equals_process_with_sources_unavailable_after_import(cls, kw, code, monkeypatch, caplog):
    """inspect.getsource raising and linecache cleared before step() is first used: the path is
    still the specialized one, made from the captured source, and gives process()'s bits."""
    calls = []

    def no_source(obj):
        calls.append(obj)
        raise OSError("could not get source code")

    _first_use(monkeypatch)
    monkeypatch.setattr(inspect, "getsource", no_source)
    linecache.clearcache()
    caplog.set_level(logging.INFO, logger="sihd.kernels")
    y = _signal()
    d, stepped = _steps(cls, kw, y)
    assert "step" in vars(d)  # the one-sample path is armed: the source was rewritten
    assert d.kernel == code
    whole = cls(h=H, **kw).process(y).x
    np.testing.assert_array_equal(stepped, whole)
    assert stepped.shape == (200, d.n_estimates)
    assert calls == []
    assert _records(caplog) == []


# ---------------------------------------------------------------- a kernel without a usable source

def _paper_text_with(old, new):
    text = inspect.getsource(sys.modules[step_sihd2.__module__])
    assert text.count(old) == 1, "the SIHD-2 step moved: update this test"
    return text.replace(old, new)  # within one line: the definition keeps its first line


def _sihd2_takes_the_process_path(monkeypatch, caplog, rec, target, reason):
    monkeypatch.setitem(kpy.CAPTURED, target, rec)
    _first_use(monkeypatch)
    caplog.set_level(logging.INFO, logger="sihd.kernels")
    y = _signal()
    streams = 0
    for _ in range(2):  # two streams of the kernel: one record
        d, stepped = _steps(sihd.SIHD2, {}, y)
        assert "step" not in vars(d)  # no one-sample path: each step() went through process()
        np.testing.assert_array_equal(stepped, sihd.SIHD2(h=H).process(y).x)
        streams += 1
    assert streams == 2
    records = _records(caplog)
    assert len(records) == 1, [r.getMessage() for r in records]
    assert records[0].levelno == logging.WARNING
    msg = records[0].getMessage()
    assert msg.startswith("the kernel step step_sihd2 has no one-sample path; step() runs through process() "
                          "(the same results, slower): "), msg
    assert reason in msg, msg
    with pytest.raises(K.SourceProblem, match="^" + re.escape(reason)):
        K.one_sample_step(step_sihd2, sihd.SIHD2(h=H)._c, (0.0, 0.0), 2, None, None)
    assert len(_records(caplog)) == 1  # not logged again


def test_no_source_at_definition_takes_the_process_path_logged_once(monkeypatch, caplog):
    def no_source(obj):
        raise OSError("could not get source code")

    with monkeypatch.context() as m:
        m.setattr(inspect, "getsource", no_source)
        rec = K.KernelSource(step_sihd2)  # as at the definition of an install without .py files
    rec.callees = SIHD2.source.callees
    assert rec.text is None
    _sihd2_takes_the_process_path(monkeypatch, caplog, rec, step_sihd2,
                                  "no source of step_sihd2 could be read when it was defined (OSError")


def test_a_generated_step_needs_its_own_text():
    """A generated step has no module to read it from (and no linecache entry is used):
    without the text it was exec'd from, no source can be had."""
    rec = K.KernelSource(SIHDN[3].step)
    assert rec.text is None
    assert rec.problem() == ("no source of step_n3 could be read when it was defined "
                             "(TypeError: no module of step_n3 is imported)")
    assert SIHDN[3].source.problem() is None  # the record made with the text


@pytest.mark.parametrize("edit, reason", [
    (("nx2 = x2 + c[3] * e", "nx2 = x2 + 2.0 * c[3] * e"), "step_sihd2.co_"),
    (('"""SIHD-2, equations', '"""SIHD-2 (edited), equations'), "step_sihd2.co_consts"),
])
def test_a_mismatching_step_source_takes_the_process_path_logged_once(edit, reason, monkeypatch, caplog):
    rec = K.KernelSource(step_sihd2, _paper_text_with(*edit))
    rec.callees = SIHD2.source.callees
    assert rec.problem().startswith("the source of step_sihd2 captured at its definition does not compile")
    _sihd2_takes_the_process_path(monkeypatch, caplog, rec, step_sihd2,
                                  "the source of step_sihd2 captured at its definition does not compile to "
                                  f"the code numba compiled ({reason}")


def test_a_mismatching_callee_source_takes_the_process_path_logged_once(monkeypatch, caplog):
    """The signed power SIHD-2 inlines, captured from a text that differs from its compiled code."""
    text = inspect.getsource(sys.modules[spow.__module__])
    old = "math.exp2(a * math.log2(abs(e)))"
    assert text.count(old) == 1
    rec = K.KernelSource(spow, text.replace(old, "math.exp2(a * math.log(abs(e)))"))
    assert rec.problem() == ("the source of spow captured at its definition does not compile to the code "
                             "numba compiled (spow.co_names differs)")
    assert SIHD2.source.callees[0].fn is spow
    monkeypatch.setattr(SIHD2.source, "callees", (rec,))
    _sihd2_takes_the_process_path(monkeypatch, caplog, SIHD2.source, step_sihd2,
                                  "the source of spow captured at its definition")


def test_a_step_never_captured_is_not_read(monkeypatch):
    """A numba step with no record is refused without reading its source."""
    calls = []
    monkeypatch.setattr(inspect, "getsource", lambda obj: calls.append(obj))
    _first_use(monkeypatch)

    @numba.njit
    def step_uncaptured(c, s, y):
        return s

    assert step_uncaptured not in kpy.CAPTURED
    with pytest.raises(K.SourceProblem, match="no source of step_uncaptured was captured when it was defined"):
        K.one_sample_step(step_uncaptured, (), (0.0,), 1, None, None)
    assert calls == []
