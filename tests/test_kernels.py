"""The kernels' steps run as plain Python give the compiled loops' bits, one step from random states.

``step()`` runs each scheme's step as Python (sihd.kernels.python); the loops
run it compiled. Both must agree bit for bit in every branch: inside and
outside each projector's threshold, at e = 0, near alpha = 1/2 and 1.
"""

import math

import numpy as np
import pytest
from conftest import FULL
from hypothesis import given, settings
from hypothesis import strategies as st

import sihd
from sihd import kernels as K
from sihd.methods import REGISTRY

KERNEL_CLASSES = [c for c in REGISTRY.values() if c.kernel is not None]


def _params(cls, draw):
    sp = cls.search_space
    out = {}
    for p in sp.params:
        u = draw(st.floats(0.0, 1.0))
        lo, hi = p.internal_bounds
        v = lo + u * (hi - lo)
        out[p.name] = 10.0**v if p.log else v
    out = {**sp.fixed, **out}
    return {k: v for k, v in out.items() if k in cls.param_ranges}


@st.composite
def cases(draw, cls):
    prm = _params(cls, draw)
    h = 10.0 ** draw(st.floats(-5.0, -1.0))
    try:
        d = cls(h=h, **prm)
    except (ValueError, OverflowError):
        return None
    x1 = draw(st.floats(-1e3, 1e3, allow_nan=False))
    x2 = draw(st.floats(-1e5, 1e5, allow_nan=False))
    # errors spread over the thresholds' scales, e = 0 included
    mag = draw(st.sampled_from([0.0] + [10.0**k for k in range(-12, 4)]))
    e = mag * draw(st.sampled_from([-1.0, 1.0])) * draw(st.floats(0.5, 2.0))
    return d, x1, x2, x1 + e


def _one_step_compiled(d, x1, x2, y):
    d.reset(x1=x1, x2=x2)
    est = d.process(np.array([y]))
    return tuple(float(v) for v in est.x[0])


def _one_step_python(d, x1, x2, y):
    fn, c, pair = d._python_step()
    assert pair
    return tuple(fn(c, (x1, x2), y))


@pytest.mark.parametrize("cls", KERNEL_CLASSES, ids=lambda c: c.method)
def test_python_step_is_the_compiled_step(cls):
    @settings(max_examples=2000 if FULL else 200)
    @given(case=cases(cls))
    def check(case):
        if case is None:
            return
        d, x1, x2, y = case
        try:
            want = _one_step_compiled(d, x1, x2, y)
        except OverflowError:
            return  # the state overflows: process raises, step does the same (through process)
        try:
            got = _one_step_python(d, x1, x2, y)
        except (ArithmeticError, ValueError):
            return  # Python refuses an overflow the kernel turns into inf: step() goes through process
        assert got == want or all(math.isnan(a) and math.isnan(b) for a, b in zip(got, want))
        # the one-sample path step() takes: the same source with the constants bound
        fin = all(math.isfinite(v) for v in want)
        fallback = lambda y: "fallback"  # noqa: E731
        step, state = K.one_sample_step(K.KERNELS[d.kernel].step, d._c, (x1, x2), 2, fallback, None)
        assert step(y) == (want if fin else "fallback")
        assert state() == (want if fin else (x1, x2))

    check()


@pytest.mark.parametrize("cls", KERNEL_CLASSES, ids=lambda c: c.method)
def test_every_kernel_step_is_specialized(cls):
    """The one-sample path of every kernel scheme is the rewritten source (one Python call), not the
    general closure, and step() is then an attribute of the instance until another call disarms it."""
    d = cls(h=1e-3)
    for y in (0.0, 0.1, 0.3):
        d.step(y)
    assert "step" in vars(d)
    d.process(np.array([0.4]))
    assert "step" not in vars(d)


def test_every_branch_is_reached_and_compared():
    """SIHD-2 at the paper's h1 parameters: the samples below cover the three branches of (35)-(37)."""
    d = sihd.SIHD2(h=2e-4, alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)
    c = d.consts
    x1, x2 = 0.3, 1.0
    for e in (0.0, 0.5 * c["thr2"], 2.0 * c["thr2"], 2.0 * c["thr1"], -0.7 * c["thr2"]):
        assert _one_step_python(d, x1, x2, x1 + e) == _one_step_compiled(d, x1, x2, x1 + e)
    assert c["thr2"] < c["thr1"] < math.inf


def test_python_version_resolves_nested_kernel_functions():
    from sihd.kernels.paper import step_sihd2

    py = K.python_version(step_sihd2)
    assert py is K.python_version(step_sihd2)  # made once
    assert not hasattr(py, "py_func")  # plain Python, down to the power it calls
    assert py.__globals__["spow"] is K.python_version(py.__globals__["spow"])
    assert not hasattr(py.__globals__["spow"], "py_func")
