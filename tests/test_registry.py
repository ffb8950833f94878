"""sihd.kernels.register: codes assigned, names checked, duplicates and steps outside the contract refused.

Each test registers its kernels in a snapshot of the kernel table that is put back afterwards, so the
other tests see the package's kernels only.
"""

import logging

import numba as nb
import numpy as np
import pytest

from sihd import kernels as K
from sihd.kernels import registry
from sihd.schemes import KernelScheme

_JIT = dict(nogil=True, inline="always", error_model="numpy")


@nb.njit(**_JIT)
def step_ok(c, s, y):
    x1, x2 = s
    e = y - x1
    if abs(e) < c[1]:
        return y, x2 + c[2] * e
    return x1 + c[0] * x2, x2


@nb.njit(**_JIT)
def step_other(c, s, y):
    x1, x2 = s
    return y, x2 + 0.5 * (y - x1)


@nb.njit(**_JIT)
def predict_ok(c, s):
    x1, x2 = s
    return x1 + c[0] * x2, x2


@nb.njit(cache=False, nogil=True, error_model="numpy")
def consts_ok(code, p, h, c):
    c[0] = h
    c[1] = p[0]
    c[2] = p[1] / h


@nb.njit(**_JIT)
def step_underscore(c, s, y):
    x1, x2 = s
    _e = y - x1
    return y, x2 + c[2] * _e


@nb.njit(**_JIT)
def step_variable_index(c, s, y):
    x1, x2 = s
    i = 1
    return y, x2 + c[i] * (y - x1)


@nb.njit(**_JIT)
def step_narrow(c, s, y):
    x1, x2 = s
    return (y,)


@nb.njit(**_JIT)
def step_renamed(c, state, y):
    x1, x2 = state
    return y, x2


def _kernel(name, step=step_ok, **kw):
    return K.Kernel(name=name, step=step, predict=predict_ok, consts=consts_ok,
                    **{"width": 2, "nout": 2, "nconst": 3, **kw})


@pytest.fixture
def table():
    """The kernel table as it is, put back after the test."""
    kernels, codes = dict(registry.KERNELS), list(registry._BY_CODE)
    yield
    registry.KERNELS.clear()
    registry.KERNELS.update(kernels)
    registry._BY_CODE[:] = codes


def test_register_assigns_the_next_code_the_source_and_a_key_of_its_own(table):
    n = len(K.KERNELS)
    rec = K.register(_kernel("toy_ok"))
    assert rec.code == n and K.by_code(n) is rec and K.KERNELS["toy_ok"] is rec
    assert K.registered(rec) is rec
    assert rec.label == "toy ok"  # the name, for the compile notices, unless a label is given
    assert rec.source is K.capture_source(step_ok) and rec.source.problem() is None
    assert rec.key not in {k.key for k in K.KERNELS.values() if k is not rec}
    other = K.register(_kernel("toy_other", step=step_other))
    assert other.code == n + 1
    assert other.key != rec.key  # same layout and file, another step: another cache entry


def test_register_refuses_a_name_twice(table):
    K.register(_kernel("toy_twice"))
    with pytest.raises(ValueError, match="a kernel named 'toy_twice' is already registered"):
        K.register(_kernel("toy_twice", step=step_other))
    with pytest.raises(ValueError, match="a kernel named 'sihd2' is already registered"):
        K.register(_kernel("sihd2"))


@pytest.mark.parametrize("name", ["", "Toy", "1toy", "toy-one", "toy one", None])
def test_register_refuses_a_malformed_name(table, name):
    with pytest.raises(ValueError, match="must be lower-case letters, digits and '_', starting with a letter"):
        K.register(_kernel(name))


@pytest.mark.parametrize("field, value, message", [
    ("width", 0, r"width=0 must be an integer >= 1"),
    ("nout", 3, r"nout=3 must be an integer \[1, 2\]"),
    ("nconst", 0, r"nconst=0 must be an integer >= 1"),
    ("width", 2.0, r"width=2.0 must be an integer >= 1"),
])
def test_register_refuses_a_layout_out_of_range(table, field, value, message):
    with pytest.raises(ValueError, match=message):
        K.register(_kernel("toy_layout", **{field: value}))


def test_register_refuses_functions_that_are_not_numba_and_a_move_without_prior(table):
    with pytest.raises(TypeError, match="step=.* must be a numba function"):
        K.register(_kernel("toy_plain", step=step_ok.py_func))
    with pytest.raises(ValueError, match="prior=True needs move"):
        K.register(_kernel("toy_prior", prior=True))
    with pytest.raises(ValueError, match="move is used only with prior=True"):
        K.register(_kernel("toy_move", move=predict_ok))
    with pytest.raises(TypeError, match="register\\(\\) takes a Kernel record"):
        K.register({"name": "toy_dict"})
    assert not any(n.startswith("toy_") for n in K.KERNELS)  # nothing refused was registered


@pytest.mark.parametrize("step, construct", [
    (step_underscore, "a name of the step starts with '_': _e"),
    (step_variable_index, "c indexed by a non-constant"),
    (step_narrow, "a return that is not a tuple of the state's width"),
    (step_renamed, "step_renamed does not take (c, s, y)"),
])
def test_register_refuses_a_step_outside_the_contract_naming_the_construct(table, step, construct):
    with pytest.raises(ValueError) as got:
        K.register(_kernel("toy_bad", step=step))
    assert str(got.value) == f"kernel 'toy_bad': its step breaks the step contract: {construct}"
    assert "toy_bad" not in K.KERNELS


def test_an_unregistered_record_is_refused_by_the_loops():
    with pytest.raises(ValueError, match="is not a registered kernel"):
        K.kernels_for(_kernel("toy_unregistered"))
    with pytest.raises(ValueError, match="no kernel is registered with code=-1"):
        K.by_code(-1)


def _without_source():
    """A numba step made from a text that is not kept: no source of it can be read."""
    ns = {}
    exec(compile("def step_gone(c, s, y):\n    x1, x2 = s\n    return y, x2 + c[2] * (y - x1)\n",
                 "<a text not kept>", "exec"), ns)
    return nb.njit(**_JIT)(ns["step_gone"])


def test_a_step_without_source_is_registered_on_the_process_path(table, caplog):
    caplog.set_level(logging.INFO, logger="sihd.kernels")
    rec = K.register(_kernel("toy_gone", step=_without_source()))
    assert rec.source.problem().startswith("no source of step_gone could be read")
    logged = [r.getMessage() for r in caplog.records if r.name == "sihd.kernels"]
    assert logged == [f"kernel toy_gone is registered without a one-sample path (step() runs through "
                      f"process()): {rec.source.problem()}"]

    class Gone(KernelScheme):
        method = "toy_gone_method"
        kernel = rec
        kernel_params = ("a", "b")
        const_names = ("h", "band", "gain")
        param_ranges = {}
        defaults = {}
        fixed = {"a": 0.5, "b": 0.25}

    y = np.sin(np.arange(40) * 0.1)
    whole = Gone(h=0.01).process(y).x
    d = Gone(h=0.01)
    stepped = np.array([d.step(float(v)) for v in y])
    assert "step" not in vars(d)  # no one-sample path was armed: every step() went through process()
    np.testing.assert_array_equal(stepped, whole)
    assert stepped.shape == (40, 2)
