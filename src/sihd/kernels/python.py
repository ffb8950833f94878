"""The kernels' step functions as plain Python, for one sample at a time.

Calling a numba function from Python costs more than the arithmetic of one
step (argument typing and boxing, about a microsecond with array arguments),
so :meth:`sihd.base.Differentiator.step` runs the step's own source as
ordinary Python instead: :func:`python_version` takes a numba dispatcher and
returns a Python function with the same code, whose references to other
kernel functions are resolved to their Python versions too.

The results are the same bits as the compiled loops: both evaluate the same
IEEE-754 operations in the same order (numba compiles without fast-math, so
nothing is reassociated or fused), and the only library calls (``exp2``,
``log2``, ``exp``, ``log``, ``sqrt``, ``hypot``, ``pow`` of :mod:`math`)
are the C library's in both. ``tests/test_kernels.py`` checks it on every
scheme and branch, from random states.
"""

import ast
import builtins
import inspect
import linecache
import math
import textwrap
import types

from numba.core.registry import CPUDispatcher

_CACHE: dict = {}


def python_version(fn):
    """The plain-Python function with the source of the numba function ``fn``.

    Globals of ``fn`` that are numba functions are replaced by their Python
    versions (recursively); everything else (constants, :mod:`math`) is
    shared. Only bare names are resolved: kernel functions call each other by
    name, never as ``module.attribute``.
    """
    if not isinstance(fn, CPUDispatcher):
        return fn
    got = _CACHE.get(fn)
    if got is not None:
        return got
    py = fn.py_func
    glb = dict(py.__globals__)
    out = types.FunctionType(py.__code__, glb, py.__name__, py.__defaults__, py.__closure__)
    _CACHE[fn] = out  # before the recursion: a function may call itself
    for name in py.__code__.co_names:
        v = glb.get(name)
        if isinstance(v, CPUDispatcher):
            glb[name] = python_version(v)
    return out


def remember_source(filename: str, source: str) -> str:
    """Register the source of generated kernel code under ``filename`` (for
    :func:`inspect.getsource`, hence :func:`one_sample_step`, and tracebacks); returns it."""
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    return source


# --------------------------------------------------------------------------
# The one-sample path of step(): the step's source specialized to one object.
#
# A Python call costs about as much as a step's arithmetic, so the path is one
# function: the step's body with the constants ``c[i]`` and the state as
# variables of a closure, single-expression kernel functions (the signed power)
# inlined with their arguments substituted, ``math.f`` and the other global names
# bound once. Every operation is the compiled step's, in the same order, so the
# bits are the same; a kernel the rewriting does not cover keeps the plain call.

class Unsupported(Exception):
    """The step's source uses a form :func:`one_sample_step` does not rewrite."""


def _function_def(py) -> ast.FunctionDef:
    src = textwrap.dedent(inspect.getsource(py))
    for node in ast.parse(src).body:
        if isinstance(node, ast.FunctionDef) and node.name == py.__name__:
            node.decorator_list = []
            return node
    raise Unsupported(f"no definition of {py.__name__} in its source")


def _body(fdef: ast.FunctionDef) -> list:
    """The statements of a function without its docstring."""
    body = list(fdef.body)
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        body = body[1:]
    return body


def _single_expression(fn):
    """``(parameter names, expression)`` of a kernel function that is one ``return``, else None."""
    fdef = _function_def(fn.py_func)
    body = _body(fdef)
    if len(body) == 1 and isinstance(body[0], ast.Return) and body[0].value is not None:
        return [a.arg for a in fdef.args.args], body[0].value
    return None


class _Specialize(ast.NodeTransformer):
    """Rewrites a step's body: ``c[i]`` -> ``_c<i>``, ``s`` -> the state variables,
    ``math.f`` -> ``_m_f``, single-expression kernel calls inlined, returns -> the path's exit."""

    def __init__(self, glb: dict, width: int, k: int):
        self.glb = glb
        self.width = width
        self.k = k
        self.consts: set[int] = set()
        self.names: dict[str, object] = {}  # closure variable -> value

    def visit_Subscript(self, node):
        if isinstance(node.value, ast.Name) and node.value.id == "c":
            if isinstance(node.slice, ast.Constant) and type(node.slice.value) is int:
                self.consts.add(node.slice.value)
                return ast.copy_location(ast.Name(f"_c{node.slice.value}", ast.Load()), node)
            raise Unsupported("c indexed by a non-constant")
        return self.generic_visit(node)

    def visit_Attribute(self, node):
        if isinstance(node.value, ast.Name) and node.value.id == "math":
            name = f"_m_{node.attr}"
            self.names[name] = getattr(math, node.attr)
            return ast.copy_location(ast.Name(name, ast.Load()), node)
        return self.generic_visit(node)

    def visit_Name(self, node):
        if node.id.startswith("_"):
            raise Unsupported(f"a name of the step starts with '_': {node.id}")
        if isinstance(node.ctx, ast.Load):
            if node.id == "c":
                raise Unsupported("c used other than indexed by a constant")
            if node.id == "s":
                return ast.copy_location(
                    ast.Tuple([ast.Name(f"_s{j}", ast.Load()) for j in range(self.width)], ast.Load()), node)
        return node

    def visit_Call(self, node):
        node = self.generic_visit(node)
        f = node.func
        if isinstance(f, ast.Name) and isinstance(self.glb.get(f.id), CPUDispatcher):
            got = _single_expression(self.glb[f.id])
            simple = all(isinstance(a, (ast.Name, ast.Constant)) for a in node.args)
            if got is not None and simple and not node.keywords and len(node.args) == len(got[0]):
                params, expr = got
                inner = _Specialize(self.glb[f.id].py_func.__globals__, 0, 0)
                expr = inner.visit(_copy(expr))
                self.names.update(inner.names)
                return _Substitute(dict(zip(params, node.args))).visit(expr)
            name = f"_f_{f.id}"
            self.names[name] = python_version(self.glb[f.id])
            node.func = ast.copy_location(ast.Name(name, ast.Load()), f)
        return node

    def visit_Return(self, node):
        v = node.value
        if not isinstance(v, ast.Tuple) or len(v.elts) != self.width:
            raise Unsupported("a return that is not a tuple of the state's width")
        w, k = self.width, self.k
        elts = [self.visit(e) for e in v.elts]
        # a returned local is used as it is; any other expression is evaluated once, in order
        names = [e.id if isinstance(e, ast.Name) and not e.id.startswith("_") else f"_r{j}" for j, e in enumerate(elts)]
        if len(set(names)) < w:
            names = [f"_r{j}" for j in range(w)]
        out = [ast.Assign([ast.Name(n, ast.Store())], e) for n, e in zip(names, elts) if n.startswith("_r")]
        # finite results become the state; otherwise the general path reports the sample
        # (x - x is 0 for a finite x, NaN for inf and NaN: one operation per value, cheaper in
        # Python than a chained comparison)
        test = " + ".join(f"({n} - {n})" for n in names) + " == 0.0"
        keep = "; ".join(f"_s{j} = {n}" for j, n in enumerate(names))
        ret = "(" + ", ".join(names[:k]) + ",)"
        out += ast.parse(f"if {test}:\n    {keep}\n    return {ret}\nreturn _fallback(y)").body
        return [ast.copy_location(s, node) for s in out]


class _Substitute(ast.NodeTransformer):
    """Parameters of an inlined function replaced by its call's arguments."""

    def __init__(self, sub: dict):
        self.sub = sub

    def visit_Name(self, node):
        if isinstance(node.ctx, ast.Load) and node.id in self.sub:
            return _copy(self.sub[node.id])
        if node.id in self.sub:
            raise Unsupported("an inlined function assigns its parameter")
        return node


def _copy(node):
    return ast.parse(ast.unparse(node), mode="eval").body


def one_sample_step(fn, consts, state, k: int, fallback, general):
    """The one-sample path of :meth:`sihd.base.Differentiator.step` for the kernel step ``fn``.

    Returns ``(step, state_getter)``. ``step(y, t=None)`` runs ``fn``'s source on
    the closure's state for a finite float ``y`` without ``t`` and returns the
    first ``k`` values of the new state; a non-finite sample or result, or an
    exception of Python's float arithmetic, goes to ``fallback(y)``, any other
    call to ``general(y, t)``. ``state_getter()`` is the current state, a tuple of
    ``len(state)`` floats. Raises :class:`Unsupported` for a source it does not rewrite.
    """
    width = len(state)
    key = (fn, width, k)
    if key not in _MADE:
        try:
            _MADE[key] = _factory(fn, width, k)
        except Unsupported as exc:
            _MADE[key] = exc
    made = _MADE[key]
    if isinstance(made, Unsupported):
        raise made
    make, const_index, bound = made
    return make(fallback, general, *(float(v) for v in state), *(float(consts[i]) for i in const_index), *bound)


#: (kernel step, state width, estimates) -> (factory, indices of the constants it takes, bound values):
#: the source is rewritten and compiled once per kernel, the constants and state bound per object
_MADE: dict = {}


def _factory(fn, width: int, k: int):
    py = fn.py_func
    spec = _Specialize(py.__globals__, width, k)
    fdef = _function_def(py)
    if [a.arg for a in fdef.args.args] != ["c", "s", "y"]:
        raise Unsupported(f"{py.__name__} does not take (c, s, y)")
    body = [spec.visit(s) for s in _body(fdef)]
    body = [s for b in body for s in (b if isinstance(b, list) else [b])]
    free = {n.id for s in body for n in ast.walk(s) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)}
    assigned = {n.id for s in body for n in ast.walk(s) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}
    bound = dict(spec.names)
    for name in sorted(free - assigned - {"y", "_fallback"} - set(bound)):
        if name.startswith(("_c", "_s", "_r")):
            continue
        if name in py.__globals__:
            v = py.__globals__[name]
            bound[name] = python_version(v) if isinstance(v, CPUDispatcher) else v
        elif hasattr(builtins, name):
            bound[name] = getattr(builtins, name)
        else:
            raise Unsupported(f"unknown name {name}")
    state_names = [f"_s{j}" for j in range(width)]
    const_names = [f"_c{i}" for i in sorted(spec.consts)]
    code = textwrap.indent("\n".join(ast.unparse(ast.fix_missing_locations(b)) for b in body), " " * 20)
    args = ", ".join(["_fallback", "_general", *state_names, *const_names, *bound])
    source = (
        f"def make({args}):\n"
        "    def step(y, t=None):\n"
        f"        nonlocal {', '.join(state_names)}\n"
        "        if t is None and type(y) is float:\n"
        "            if y - y == 0.0:\n"
        "                try:\n"
        f"{code}\n"
        "                except (ArithmeticError, ValueError):\n"
        "                    return _fallback(y)\n"
        "            return _fallback(y)\n"
        "        return _general(y, t)\n"
        "    def state():\n"
        f"        return ({', '.join(state_names)},)\n"
        "    return step, state\n"
    )
    filename = f"<sihd one-sample step {py.__name__}>"
    namespace: dict = {}
    exec(compile(remember_source(filename, source), filename, "exec"), namespace)
    return namespace["make"], sorted(spec.consts), tuple(bound.values())
