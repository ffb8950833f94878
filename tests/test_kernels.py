"""The kernels' steps run as plain Python give the compiled steps' bits, one step from drawn states.

``step()`` runs each kernel's step as Python (sihd.kernels.python); ``process()``
runs it compiled, inlined into a loop. For every kernel of the table (every
SIHD-n order, every Levant order with and without filter states), from states
of the kernel's own width, the plain-Python step, the one-sample path of
``step()`` and the compiled step itself (its numba dispatcher, called from
Python) must agree bit for bit in every branch of the step; for a few
representative kernels the compiled loop of ``process()`` is compared with the
compiled step as well (the loop of every code would take minutes to compile).

Which branch a step took is read from a copy of the plain-Python step whose
source is instrumented here (a probe call at the head of every ``if`` and
``else`` block and of both arms of every conditional expression); the draws
are built so that every block is reached (the thresholds are set through the
gains), and each test asserts how many finite states it compared and how many
reached each block.
"""

import ast
import inspect
import math
import os
import signal
import types
from collections import Counter

import numpy as np
import pytest
from conftest import FULL
from hypothesis import given, settings
from hypothesis import strategies as st

import sihd
from sihd import baselines as B
from sihd import kernels as K
from sihd.kernels import levant as levant_kernels
from sihd.kernels import sihdn as sihdn_kernels
from sihd.kernels.paper import TINY
from sihd.methods import REGISTRY

KERNEL_CLASSES = [c for c in REGISTRY.values() if c.kernel is not None]
CODES = list(K.KERNELS)  # the kernels' names, in registration order
SIHDN_CODES = {sihdn_kernels.BY_ORDER[n].name: n for n in range(2, sihdn_kernels.N_MAX + 1)}
LEVANT_CODES = {levant_kernels.BY_ORDER[o].name: o for o in levant_kernels.ORDERS}

#: finite states compared per kernel, and reaching each block of its step, at the least
MIN_COMPARED = 50
MIN_PER_BLOCK = 5
#: hypothesis examples per kernel; each example draws one state per region of the step
EXAMPLES = 100 if FULL else 20


def _name(code: str) -> str:
    if code in SIHDN_CODES:
        return f"sihd-n{SIHDN_CODES[code]}"
    if code in LEVANT_CODES:
        return "levant-{}-{}".format(*LEVANT_CODES[code])
    return code.replace("_", "-")


# --------------------------------------------------------------------------
# The probe: the plain-Python step with a call at the head of every block

def _step_source(code: str) -> str:
    """The text the step of ``code`` was compiled from: its module's file, or the generated text of
    the SIHD-n and Levant steps."""
    if code in SIHDN_CODES:
        return sihdn_kernels._source(SIHDN_CODES[code])
    if code in LEVANT_CODES:
        return levant_kernels._source(*LEVANT_CODES[code])
    return inspect.getsource(inspect.getmodule(K.KERNELS[code].step.py_func))


def _definition(code: str) -> tuple[list, ast.FunctionDef]:
    """The module-level imports of the step's text and the step's definition (decorators removed)."""
    py = K.KERNELS[code].step.py_func
    tree = ast.parse(_step_source(code))
    imports = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    (fdef,) = [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == py.__name__]
    fdef.decorator_list = []
    return imports, fdef


def _compile_def(imports: list, fdef: ast.FunctionDef, glb: dict, filename: str):
    """The function ``fdef`` compiled as its module compiles it, with the globals ``glb``.

    The imports are compiled with it, never run: CPython 3.11 compiles ``math.f(x)`` of an
    imported module ``math`` to another bytecode (LOAD_ATTR) than of any other global (LOAD_METHOD).
    """
    module = compile(ast.fix_missing_locations(ast.Module([*imports, fdef], [])), filename, "exec",
                     dont_inherit=True)
    (code,) = [c for c in module.co_consts if isinstance(c, types.CodeType) and c.co_name == fdef.name]
    return types.FunctionType(code, glb, fdef.name)


class _Probe(ast.NodeTransformer):
    """Inserts ``_probe(i)`` at the head of every block; ``blocks[i]`` describes block i."""

    def __init__(self):
        self.blocks: list[str] = []

    def _call(self, node, what: str) -> ast.Call:
        self.blocks.append(f"line {node.lineno}: {what}")
        return ast.Call(ast.Name("_probe", ast.Load()), [ast.Constant(len(self.blocks) - 1)], [])

    def visit_If(self, node):
        self.generic_visit(node)
        test = ast.unparse(node.test)
        node.body.insert(0, ast.Expr(self._call(node, f"if {test}")))
        if node.orelse:
            node.orelse.insert(0, ast.Expr(self._call(node, f"else of if {test}")))
        return node

    def visit_IfExp(self, node):
        self.generic_visit(node)
        test = ast.unparse(node.test)
        # ``_probe(i) or x`` is x (the probe returns None): the arm's arithmetic is unchanged
        node.body = ast.BoolOp(ast.Or(), [self._call(node, f"{ast.unparse(node.body)} if {test}"), node.body])
        node.orelse = ast.BoolOp(ast.Or(), [self._call(node, f"else {ast.unparse(node.orelse)} of {test}"),
                                            node.orelse])
        return node


class Instrumented:
    """The plain-Python step of kernel ``code`` with a probe in every block.

    ``run(c, s, y)`` returns ``(new state, Counter of the blocks that ran)``;
    :attr:`blocks` names every block of the step.
    """

    def __init__(self, code: str):
        py = K.python_version(K.KERNELS[code].step)
        imports, plain = _definition(code)
        # the text is that of the code numba compiled (the same bytecode and names), so the
        # blocks probed are the branches of the step that runs
        again = _compile_def(imports, plain, dict(py.__globals__), py.__code__.co_filename)
        assert again.__code__.co_code == py.__code__.co_code
        assert again.__code__.co_names == py.__code__.co_names
        probe = _Probe()
        fdef = probe.visit(_definition(code)[1])
        self.blocks = probe.blocks
        self._ran: list[int] = []
        self._fn = _compile_def(imports, fdef, {**py.__globals__, "_probe": self._ran.append},
                                f"<probed {py.__name__}>")

    def run(self, c, s, y):
        self._ran.clear()
        out = self._fn(c, s, y)
        return out, Counter(self._ran)


def test_the_probe_sees_every_block_of_sihd2():
    """SIHD-2's step has four blocks: inside thr1 (and there inside thr2 or not), outside thr1
    (the signed power it calls is a function of its own, not a block of the step)."""
    ins = Instrumented("sihd2")
    names = [b.split(": ", 1)[1] for b in ins.blocks]
    assert sorted(names) == sorted(["if ae < c[1]", "else of if ae < c[1]", "if ae < c[2]", "else of if ae < c[2]"])
    d = sihd.SIHD2(h=2e-4, alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)
    c = tuple(d._c.tolist())
    thr1, thr2 = c[1], c[2]
    assert thr2 < thr1
    seen = [sorted(names[i] for i in ins.run(c, (0.3, 1.0), 0.3 + e)[1]) for e in (0.5 * thr2, 2.0 * thr2, 2.0 * thr1)]
    assert seen == [["if ae < c[1]", "if ae < c[2]"], ["else of if ae < c[2]", "if ae < c[1]"], ["else of if ae < c[1]"]]


# --------------------------------------------------------------------------
# The draws: per kernel, differentiators whose thresholds are set through their gains, and
# one state and sample per region of the step. Every region is aimed at with a margin of a
# factor 10**0.1 or more from the thresholds (which the constants compute from logarithms,
# within a few ulps of the targets); the probe records the branch actually taken.

def _logu(draw, lo, hi):
    return 10.0 ** draw(st.floats(lo, hi))


def _signed(draw, mag):
    return mag * draw(st.sampled_from([-1.0, 1.0]))


def _value(draw, lo=-3.0, hi=3.0):
    """A state value: 0 or a signed magnitude in [10**lo, 10**hi]."""
    return draw(st.sampled_from([0.0, 1.0, 1.0, 1.0])) * _signed(draw, _logu(draw, lo, hi))


def _period(draw):
    return _logu(draw, -5.0, -1.0)


def _error_aims(draw, thresholds):
    """Errors in every region the decreasing ``thresholds`` cut [0, inf) into, 0 included."""
    out = [0.0, _signed(draw, thresholds[-1] * 10.0 ** -draw(st.floats(0.1, 4.0)))]
    for hi, lo in zip(thresholds, thresholds[1:]):
        out.append(_signed(draw, lo * (hi / lo) ** draw(st.floats(0.1, 0.9))))
    out.append(_signed(draw, thresholds[0] * 10.0 ** draw(st.floats(0.1, 3.0))))
    return out


def _decreasing(draw, n, lo=-4.0, hi=2.0):
    """n thresholds, each smaller than the last by a factor 10**0.25 or more."""
    t = [_logu(draw, lo, hi)]
    for _ in range(n - 1):
        t.append(t[-1] * 10.0 ** -draw(st.floats(0.25, 1.5)))
    return t


def _paper_common(draw):
    h = _period(draw)
    mu = _logu(draw, -2.0, 2.0)
    return h, mu


@st.composite
def _explicit(draw):
    h, mu = _paper_common(draw)
    gains = dict(mu=mu, lambda1=_logu(draw, -1.0, 6.0), lambda2=_logu(draw, -1.0, 6.0))
    alphas = [1.0, draw(st.sampled_from([0.5, draw(st.floats(0.5, 0.999))]))]
    out = []
    for alpha in alphas:  # the linear branch (alpha = 1) and the homogeneous one
        d = sihd.ExplicitHomogeneous(h=h, alpha=alpha, **gains)
        for _ in range(3):
            x1 = _value(draw)
            out.append((d, (x1, _value(draw, -3.0, 5.0)), x1 + _value(draw, -12.0, 3.0)))
    return out


def _sihd_gains(alpha, mu, h, thr1, thr2, theta1, theta2):
    """lambda1, lambda2 whose projector thresholds are thr1, thr2 (the formulas of paper_consts)."""
    l1 = thr1 ** (1.0 - alpha) * (1.0 - theta1) / (mu * h)
    l2 = thr2 ** (2.0 - 2.0 * alpha) * (1.0 - theta2) / (mu * h) ** 2
    return l1, l2


@st.composite
def _sihd12(draw, cls):
    h, mu = _paper_common(draw)
    alpha = draw(st.floats(0.5, 0.95))
    theta1, theta2 = draw(st.floats(0.0, 0.99)), draw(st.floats(0.0, 0.99))
    thr = _decreasing(draw, 2, -6.0, 2.0)
    l1, l2 = _sihd_gains(alpha, mu, h, *thr, theta1, theta2)
    prm = dict(h=h, alpha=alpha, mu=mu, lambda1=l1, lambda2=l2, theta1=theta1)
    if cls is sihd.SIHD2:
        prm["theta2"] = theta2
    d = cls(**prm)
    out = []
    for e in _error_aims(draw, thr):
        x1 = _value(draw)
        out.append((d, (x1, _value(draw, -3.0, 5.0)), x1 + e))
    return out


@st.composite
def _implicit_levant(draw):
    h, mu = _paper_common(draw)
    dead = _logu(draw, -8.0, 1.0)  # h**2*lambda2*mu**2, the dead zone of b
    d = sihd.ImplicitLevant(h=h, mu=mu, lambda1=_logu(draw, -1.0, 6.0), lambda2=dead / (h * mu) ** 2)
    out = []
    # b = y - x1 - h*x2 within the dead zone, outside it (both signs), and beyond 1e300 (the
    # root taken with hypot); y is formed from the state so that b lands in the region
    for b in (*_error_aims(draw, [dead]), _signed(draw, _logu(draw, 300.1, 307.0))):
        x1, x2 = _value(draw), _value(draw, -3.0, 5.0)
        out.append((d, (x1, x2), (x1 + h * x2) + b))
    return out


@st.composite
def _implicit_homogeneous(draw):
    h, mu = _paper_common(draw)
    out = []
    # a general alpha, with b = y - x1 - h*x2 on either side of h**2*lambda2*mu**2 (the root is a normal double)
    alpha = draw(st.floats(0.55, 0.95))
    h2l2 = _logu(draw, -8.0, 1.0)
    d = sihd.ImplicitHomogeneous(h=h, alpha=alpha, mu=mu, lambda1=_logu(draw, -1.0, 6.0), lambda2=h2l2 / (h * mu) ** 2)
    x2 = _value(draw, -3.0, 5.0)
    out.append((d, (0.0, x2), h * x2))  # b = 0 exactly
    for b in _error_aims(draw, [h2l2])[1:]:
        x1, x2 = _value(draw), _value(draw, -3.0, 5.0)
        out.append((d, (x1, x2), (x1 + h * x2) + b))
    # alpha near 1/2 and |b| below h**2*lambda2*mu**2: the root u = r is below the normal doubles
    # (about (|b|/(h**2*lambda2*mu**2))**(1/(2 alpha - 1))), x2 from the equation's rest t2 > 0
    near = 0.5 + _logu(draw, -4.0, -3.0)
    d = sihd.ImplicitHomogeneous(h=h, alpha=near, mu=mu, lambda1=_logu(draw, -1.0, 6.0), lambda2=h2l2 / (h * mu) ** 2)
    for _ in range(2):
        out.append((d, (0.0, 0.0), _signed(draw, h2l2 * 10.0 ** -draw(st.floats(1.0, 3.0)))))
    # a subnormal root where the lambda1 term alone balances b (h**2*lambda2*mu**2 far below the
    # rounding of b): the rest t2 is at the level of that rounding, positive or not (then x2 is held)
    a = draw(st.floats(0.6, 0.95))
    hl1 = _logu(draw, -3.0, 3.0)  # h*lambda1*mu
    u = _logu(draw, -322.0, -309.0)
    dd = sihd.ImplicitHomogeneous(h=h, alpha=a, mu=mu, lambda1=hl1 / (h * mu),
                                  lambda2=hl1 * u ** (1.0 - a) * _logu(draw, -30.0, -18.0) / (h * mu) ** 2)
    for _ in range(4):
        out.append((dd, (0.0, 0.0), _signed(draw, hl1 * u ** a * 10.0 ** draw(st.floats(-0.3, 0.3)))))
    assert TINY == 2.2250738585072014e-308  # the root's threshold the draws above are built around
    return out


@st.composite
def _linear(draw):
    d = sihd.LinearObserver(h=_period(draw), theta1=draw(st.floats(0.0, 0.99)), theta2=draw(st.floats(0.0, 0.99)))
    out = []
    for _ in range(5):
        x1 = _value(draw)
        out.append((d, (x1, _value(draw, -3.0, 5.0)), x1 + _value(draw, -12.0, 3.0)))
    return out


def _prediction0(c, s):
    """z_0 of SIHD-n's prediction, the sum formed as the step forms it."""
    z = s[0]
    for j in range(1, len(s)):
        z = z + c[sihdn_kernels.TAY + j] * s[j]
    return z


@st.composite
def _sihdn(draw, n):
    h = _period(draw)
    lo = 1.0 - 1.0 / n
    alpha = lo + draw(st.floats(0.0, 0.9)) * (1.0 - lo)
    mu = _logu(draw, -2.0, 2.0)
    coef = sihd.SIHDN(h=h, n=n).coefficients
    # row q (k = q + 1) saturates beyond thr_k = (l_k (mu h)^k / |c_k|)^(1/(k(1-alpha))): thresholds
    # that decrease with k make every row the first saturated one for some error
    thr = _decreasing(draw, n)
    lambdas = [t ** (k * (1.0 - alpha)) * abs(cq) / (mu * h) ** k for k, (t, cq) in enumerate(zip(thr, coef), 1)]
    d = sihd.SIHDN(h=h, n=n, alpha=alpha, mu=mu, lambdas=lambdas, gate=draw(st.sampled_from(["E1", "none"])))
    c = tuple(d._c.tolist())
    out = []
    for e in _error_aims(draw, thr):
        s = tuple(_value(draw) for _ in range(n))
        out.append((d, s, _prediction0(c, s) + e))
    return out


@st.composite
def _levant(draw, nd, nf):
    h = _period(draw)
    n = nd + 1
    d = sihd.Levant(h=h, n=n, L=_logu(draw, -3.0, 6.0)) if nf == 0 else \
        sihd.LevantFiltering(h=h, n=n, nf=nf, L=_logu(draw, -3.0, 6.0))
    m = nd + 1 + nf
    c = [float(v) for v in d._c]
    out = []
    # sigma = z_0 - y (nf = 0) or w_1 (nf >= 1): zero, or of any magnitude, subnormal included
    for mag in (0.0, _logu(draw, -320.0, -300.0), _logu(draw, -12.0, 3.0), _logu(draw, -3.0, 3.0)):
        sigma = _signed(draw, mag)
        s = [_value(draw) for _ in range(m)]
        if nf == 0:
            # z_0, the prediction Phi(h) xhat of the state, summed left to right as the step sums it
            z0 = s[0]
            for j in range(1, nd + 1):
                z0 = z0 + c[levant_kernels.TAY + j] * s[j]
            y = z0 - sigma
            if mag == 0.0:
                y = z0
        else:
            s[nd + 1] = sigma
            y = _value(draw)
        out.append((d, tuple(s), y))
    return out


@st.composite
def _trackers(draw, code):
    """The recursive baselines' steps (sihd.kernels.trackers): no branch; states and samples of any size."""
    h = _period(draw)
    if code == "alpha_beta_gamma":
        # stable gains, well inside the region (beta below alpha**2/2, gamma below beta**2/(4 alpha),
        # 0 included: the two-gain tracker), and the Kalman filter's gains
        alpha = draw(st.floats(0.05, 0.9))
        beta = alpha * alpha * draw(st.floats(0.05, 0.5))
        gamma = beta * beta / (2.0 * alpha) * draw(st.sampled_from([0.0, draw(st.floats(0.01, 0.5))]))
        ds = [B.AlphaBeta(h=h, alpha=alpha, beta=beta, gamma=gamma),
              B.KalmanCA(h=h, q=_logu(draw, -20.0, 6.0) / h ** 5)]
    else:
        ds = [sihd.make(code, h)]
    out = []
    for d in ds:
        for _ in range(3):
            s = tuple(_value(draw) for _ in range(d.kernel.width))
            out.append((d, s, s[0] + _value(draw, -12.0, 3.0)))
    return out


def _cases(code: str):
    if code in ("backward_difference", "alpha_beta_gamma", "zero"):
        return _trackers(code)
    if code in SIHDN_CODES:
        return _sihdn(SIHDN_CODES[code])
    if code in LEVANT_CODES:
        return _levant(*LEVANT_CODES[code])
    return {"explicit": _explicit(), "sihd1": _sihd12(sihd.SIHD1), "sihd2": _sihd12(sihd.SIHD2),
            "implicit_levant": _implicit_levant(), "implicit_homogeneous": _implicit_homogeneous(),
            "linear_observer": _linear()}[code]


# --------------------------------------------------------------------------
# The comparisons

#: the kernels whose compiled loop (process) is compared with the compiled step as well: the two-state
#: schemes the paper tunes, both implicit ones, one SIHD-n order and Levant's with and without filter
#: states. The loop inlines the same step (numba IR, no fast-math: the same IEEE operations), so the
#: others are covered by the step comparison; compiling a loop per code would cost minutes with a
#: cold cache. The tests of the C export compile these loops too (their NaN sample runs process()).
PROCESS_CODES = ("sihd1", "sihd2", "implicit_levant", "implicit_homogeneous", sihdn_kernels.BY_ORDER[3].name,
                 levant_kernels.BY_ORDER[2, 0].name, levant_kernels.BY_ORDER[2, 2].name)


def _process(d, state, y):
    """The state after ``process`` of the one sample ``y`` from ``state`` (the full width), or None
    when it overflows (process then raises OverflowError and keeps the state)."""
    obj = type(d).from_state({**d.state, "internal": [list(state)]})
    try:
        obj.process(np.array([y]))
    except OverflowError:
        assert obj.state["internal"] == [list(state)]
        return None
    return tuple(obj.state["internal"][0])


def _bits(values) -> list[str]:
    return [float(v).hex() for v in values]


def _finite(values) -> bool:
    return all(math.isfinite(v) for v in values)


def _short_blocks(probe: Instrumented, reached: Counter) -> dict:
    return {b: reached[i] for i, b in enumerate(probe.blocks) if reached[i] < MIN_PER_BLOCK}


@pytest.mark.parametrize("code", CODES, ids=_name)
def test_python_step_is_the_compiled_step(code):
    """The plain-Python step, the compiled step (the numba dispatcher called from Python) and the
    one-sample path of step() give the same bits."""
    kern = K.KERNELS[code]
    probe = Instrumented(code)
    plain = K.python_version(kern.step)
    reached: Counter = Counter()
    tally = Counter()

    @settings(max_examples=EXAMPLES)
    @given(cases=_cases(code))
    def check(cases):
        for d, state, y in cases:
            assert d.kernel.name == code and len(state) == kern.width
            fn, c, width = d._python_step()
            assert fn is plain and width == kern.width and len(c) == kern.nconst
            want = kern.step(c, state, y)
            assert len(want) == kern.width
            try:
                got = fn(c, state, y)
            except OverflowError:
                # Python's float power and exp2 raise where the compiled step gets an infinity (an
                # intermediate of the bracket of the implicit root, say): step() then goes through
                # process
                got = None
            if got is not None:
                run, blocks = probe.run(c, state, y)
                assert _bits(run) == _bits(got)  # the probe does not change the arithmetic
                assert _bits(got) == _bits(want)  # infinities and NaN included
            fallback = lambda y: "fallback"  # noqa: E731
            step, live = K.one_sample_step(kern.step, d._c, state, kern.nout, fallback, None)
            if got is not None and _finite(got):
                assert _bits(step(float(y))) == _bits(want[:kern.nout])
                assert _bits(live()) == _bits(want)
                tally["finite"] += 1
                reached.update(blocks)
            else:
                # no finite state from the plain step (it overflowed or raised): step() reaches
                # process through its fallback, and keeps the state
                assert step(float(y)) == "fallback" and live() == state
                tally["through process"] += 1

    check()
    assert kern.step.signatures  # compiled by numba, not run as Python
    assert tally["finite"] >= MIN_COMPARED, tally
    short = _short_blocks(probe, reached)
    assert not short, f"blocks reached fewer than {MIN_PER_BLOCK} times: {short} ({tally})"


@pytest.mark.parametrize("code", PROCESS_CODES, ids=_name)
def test_compiled_loop_is_the_compiled_step(code):
    """process() of one sample (the step inlined into the compiled loop) gives the compiled step's
    bits, and raises OverflowError, keeping the state, exactly where that step's state is not finite."""
    kern = K.KERNELS[code]
    probe = Instrumented(code)
    reached: Counter = Counter()
    tally = Counter()

    @settings(max_examples=EXAMPLES)
    @given(cases=_cases(code))
    def check(cases):
        for d, state, y in cases:
            assert d.kernel.name == code and len(state) == kern.width
            c = tuple(d._c.tolist())
            want = kern.step(c, state, y)
            got = _process(d, state, y)
            if not _finite(want):
                assert got is None
                tally["overflow"] += 1
                continue
            assert got is not None and _bits(got) == _bits(want)
            tally["finite"] += 1
            try:
                reached.update(probe.run(c, state, y)[1])
            except OverflowError:
                # the plain step refuses what the compiled arithmetic gives (see above): the
                # comparison stands, its branch is not read
                tally["branch not read"] += 1

    check()
    assert tally["finite"] >= MIN_COMPARED, tally
    short = _short_blocks(probe, reached)
    assert not short, f"blocks reached fewer than {MIN_PER_BLOCK} times: {short} ({tally})"


@pytest.mark.parametrize("cls", KERNEL_CLASSES, ids=lambda c: c.method)
def test_every_kernel_step_is_specialized(cls):
    """The one-sample path of every kernel scheme is the rewritten source (one Python call), not the
    general closure, and step() is then an attribute of the instance until a call that reads the
    state disarms it (the state then holds what the path computed)."""
    d = cls(h=1e-3)
    for y in (0.0, 0.1, 0.3):
        last = d.step(y)
    assert "step" in vars(d)
    internal = d.state["internal"]
    assert "step" not in vars(d)
    assert _bits(internal[0][:len(last)]) == _bits(last)
    d.step(0.2)
    assert "step" in vars(d)
    if d.kernel.name in PROCESS_CODES:  # a loop compiled above anyway; the other codes' loops are not compiled here
        d.process(np.array([0.4]))
        assert "step" not in vars(d)


def test_process_codes_cover_the_families():
    """The loops compared are among the kernel table's codes: an SIHD-n order and a Levant order
    with and without filter states among them."""
    assert set(PROCESS_CODES) <= set(CODES) and len(set(PROCESS_CODES)) == len(PROCESS_CODES) == 7
    assert any(c in SIHDN_CODES for c in PROCESS_CODES)
    assert {LEVANT_CODES[c][1] == 0 for c in PROCESS_CODES if c in LEVANT_CODES} == {True, False}


def test_every_code_is_drawn():
    """The parametrization above covers the whole kernel table: every SIHD-n order and every Levant order."""
    assert set(CODES) == {"explicit", "sihd1", "sihd2", "implicit_levant", "implicit_homogeneous", "linear_observer",
                          *SIHDN_CODES, *LEVANT_CODES, "backward_difference", "alpha_beta_gamma", "zero"}
    assert len(SIHDN_CODES) == 7 and len(LEVANT_CODES) == len(levant_kernels.ORDERS) == 28


def test_python_version_resolves_nested_kernel_functions():
    from sihd.kernels.paper import step_sihd2

    py = K.python_version(step_sihd2)
    assert py is K.python_version(step_sihd2)  # made once
    assert not hasattr(py, "py_func")  # plain Python, down to the power it calls
    assert py.__globals__["spow"] is K.python_version(py.__globals__["spow"])
    assert not hasattr(py.__globals__["spow"], "py_func")


def test_population_slices_on_threads_equal_one_serial_call(monkeypatch):
    """sse_population and sensitivity_population_scores split the rows over threads: each row
    gets bit for bit what one serial call of the loop gives it, diverging rows (inf) included."""
    cls = sihd.methods.get_method("explicit_homogeneous")  # it diverges at large gains: +inf rows
    kernel = cls.kernel
    sizes = cls.kernel_sizes({})
    rng = np.random.default_rng(5)
    n = 3000
    y = np.sin(np.arange(n) * 1e-3 * 7.0)[:, None] + 1e-3 * rng.standard_normal((n, 1))
    ref = (7.0 * np.cos(np.arange(n) * 1e-3 * 7.0))[:, None]
    P = cls.kernel_rows({"alpha": rng.uniform(0.55, 0.99, 64), "mu": 10.0 ** rng.uniform(-2, 3, 64),
                         "theta1": rng.uniform(0, 0.99, 64), "theta2": rng.uniform(0, 0.99, 64)}, 64)
    P[::9, cls.kernel_params.index("mu")] = 1e200  # gains whose chattering overflows the SSE: +inf rows
    ks = np.array([10, 1500], dtype=np.int64)

    # three threads whatever the machine has, and every slice counted, so the split path is the one taken
    slices = []
    pool = K.thread_pool("population")
    monkeypatch.setattr(K, "thread_count", lambda: 3)
    monkeypatch.setattr(K, "thread_pool", lambda name: types.SimpleNamespace(
        submit=lambda fn, P_, *a: (slices.append(P_.shape[0]), pool.submit(fn, P_, *a))[1]))
    threaded = K.sse_population(kernel, P, sizes, y, ref, 1e-3, 0)
    threaded_sens = K.sensitivity_population_scores(kernel, P, sizes, y, 1e-3, ks)
    assert len(slices) == 24 and sum(slices) == 2 * P.shape[0]
    monkeypatch.setattr(K, "thread_count", lambda: 1)
    serial = K.sse_population(kernel, P, sizes, y, ref, 1e-3, 0)
    serial_sens = K.sensitivity_population_scores(kernel, P, sizes, y, 1e-3, ks)
    assert len(slices) == 24  # one call each, on this thread
    assert np.isinf(serial).sum() >= 7 and np.isfinite(serial).sum() >= 50
    np.testing.assert_array_equal(threaded, serial)
    np.testing.assert_array_equal(threaded_sens, serial_sens)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="no fork() on this platform")
def test_population_threads_work_in_a_forked_child(monkeypatch):
    """A child of fork() inherits the pool object without its threads: it gets a pool of its own, and the
    same scores, instead of waiting for threads that do not exist."""
    monkeypatch.setattr(K, "thread_count", lambda: 3)  # a pool on any machine, one core included
    cls = sihd.methods.get_method("sihd2")
    n = 3000
    y = np.sin(np.arange(n) * 7e-3)[:, None]
    ref = (7.0 * np.cos(np.arange(n) * 7e-3))[:, None]
    rng = np.random.default_rng(0)
    P = cls.kernel_rows({"alpha": rng.uniform(0.55, 0.99, 64), "mu": 10.0 ** rng.uniform(-1, 1, 64)}, 64)
    assert P.shape[0] * n >= K._PARALLEL_MIN_WORK
    parent = K.sse_population(cls.kernel, P, cls.kernel_sizes({}), y, ref, 1e-3, 0)
    assert "population" in K._POOLS  # the parent ran on its pool: the child inherits the pool object
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: at most 60 s, then its result through the pipe
        try:
            signal.alarm(60)
            got = K.sse_population(cls.kernel, P, cls.kernel_sizes({}), y, ref, 1e-3, 0)
            os.write(write, b"same" if np.array_equal(got, parent) else b"differ")
        finally:
            os._exit(0)
    os.close(write)
    _, status = os.waitpid(pid, 0)
    with os.fdopen(read, "rb") as fh:
        said = fh.read()
    assert status == 0 and said == b"same"
