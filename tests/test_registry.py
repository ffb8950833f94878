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


@nb.njit(nogil=True, error_model="numpy")
def step_called(c, s, y):
    x1, x2 = s
    return y, x2 + c[2] * (y - x1)


@nb.njit(**_JIT)
def step_numpy(c, s, y):
    x1, x2 = s
    return y, x2 + c[2] * np.tanh(y - x1)


@nb.njit(cache=False, nogil=True, error_model="numpy")
def consts_partial(code, p, h, c):
    c[0] = h
    c[2] = p[1] / h


@nb.njit(**_JIT)
def step_level(c, s, y):
    x1, x2, w = s
    e = y - x1
    return x1 + c[0] * x2 + 0.5 * e, x2 + c[2] * e - 0.125 * w, 0.5 * w + abs(e)


@nb.njit(**_JIT)
def predict_level(c, s):
    x1, x2, w = s
    return x1 + c[0] * x2, x2, w


@nb.njit(**_JIT)
def move_level(c, s, dh):
    # not the paper's move: the level w moves too
    x1, x2, w = s
    return x1 + dh * x2, x2, w + dh


@nb.njit(**_JIT)
def step_flush_left(c, s, y):
    """A docstring whose second line starts at the first column:
that line ends the quick reading of the definition's lines, and the whole text is parsed instead."""
    x1, x2 = s
    return y, x2 + c[2] * (y - x1)


def _kernel(name, step=step_ok, **kw):
    return K.Kernel(name=name, step=step, **{"predict": predict_ok, "consts": consts_ok, "width": 2, "nout": 2,
                                             "nconst": 3, **kw})


@pytest.fixture
def table():
    """The kernel table's names as they are, put back after the test (the codes given meanwhile stay
    taken: a code names its compiled loops for the life of the process)."""
    kernels = dict(registry.KERNELS)
    yield
    registry.KERNELS.clear()
    registry.KERNELS.update(kernels)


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
    ("nout", 3, r"nout=3 must be an integer in \[1, 2\]"),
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


def test_register_refuses_a_step_not_inlined_and_an_attribute_call(table):
    with pytest.raises(ValueError, match=r"step must be compiled with numba.njit\(inline=\"always\"\)"):
        K.register(_kernel("toy_called", step=step_called))
    with pytest.raises(ValueError) as got:
        K.register(_kernel("toy_numpy", step=step_numpy))
    assert str(got.value) == ("kernel 'toy_numpy': its step breaks the step contract: an attribute np.tanh: a step "
                              "calls math functions and kernel functions by their bare names only")


def _scheme(rec, **attrs):
    return type("Toy", (KernelScheme,), {"method": "toy_scheme", "kernel": rec, "kernel_params": ("a", "b"),
                                         "const_names": ("h", "band", "gain"), "param_ranges": {}, "defaults": {},
                                         "fixed": {"a": 0.5, "b": 0.25}, **attrs})


def test_a_class_that_does_not_match_its_kernel_or_leaves_constants_unset_is_refused(table):
    rec = K.register(_kernel("toy_sizes"))
    with pytest.raises(TypeError, match=r"does not match its kernel 'toy_sizes': n_estimates=2 and 1 const_names, "
                                        r"the kernel has nout=2 and nconst=3"):
        _scheme(rec, const_names=("h",))(h=0.01)
    with pytest.raises(TypeError, match=r"n_estimates=3 and 3 const_names, the kernel has nout=2"):
        _scheme(rec, n_estimates=3)(h=0.01)
    partial = K.register(_kernel("toy_partial", consts=consts_partial))
    with pytest.raises(ValueError, match=r"the constants \[1\] of kernel 'toy_partial' are NaN at h=0.01"):
        _scheme(partial)(h=0.01)


def test_a_method_whose_kernel_is_not_a_record_is_refused():
    import sihd

    bad = type("Stale", (KernelScheme,), {"method": "toy_stale", "kernel": 2})
    with pytest.raises(TypeError, match=r"Stale.kernel=2 must be a Kernel record"):
        sihd.register(bad)
    nested = type("Nested", (KernelScheme,), {"method": "toy_nested", "kernel": None, "tune_nested": "sihd1"})
    with pytest.raises(TypeError, match="tune_nested='sihd1' needs from_nested"):
        sihd.register(nested)
    assert "toy_stale" not in sihd.METHODS and "toy_nested" not in sihd.METHODS


def test_a_prior_kernel_is_moved_by_its_own_move_between_blocks(table):
    """A regular block after an irregular one starts by moving the state with the kernel's move (in
    Python); within one block the compiled loop does (MOVE): both give the same bits."""
    rec = K.register(K.Kernel(name="toy_level", step=step_level, predict=predict_level, consts=consts_ok,
                              width=3, nout=2, nconst=3, prior=True, move=move_level))
    cls = _scheme(rec)
    h = 2.0 ** -7  # periods and times that are exact binary fractions: every t[k] - t[k-1] is exact
    n = 60
    t = np.cumsum(np.r_[0.0, np.full(19, 1.5 * h), np.full(n - 20, h)])
    assert np.all(np.diff(t)[19:] == h)
    y = np.sin(3.0 * t)
    whole = cls(h=h).process(y, t).x
    d = cls(h=h)
    first = d.process(y[:20], t[:20]).x
    rest = d.process(y[20:]).x  # regular at h: the period after t[19] is h
    np.testing.assert_array_equal(np.vstack([first, rest]), whole)


def test_a_definition_with_a_line_at_the_first_column_is_read_from_the_whole_text(table):
    from sihd.kernels import python as kpy

    src = K.capture_source(step_flush_left)
    py = step_flush_left.py_func
    assert kpy._quick_definition(src.text, py.__name__, py.__code__.co_firstlineno) is None
    assert kpy._quick_definition(src.text, "step_ok", step_ok.py_func.__code__.co_firstlineno).name == "step_ok"
    rec = K.register(_kernel("toy_flush_left", step=step_flush_left))
    assert src.parsed_definition().name == "step_flush_left" and rec.source.problem() is None
