"""The kernels' step functions as plain Python, for one sample at a time.

Calling a numba function from Python costs more than the arithmetic of one
step (argument typing and boxing, about a microsecond with array arguments),
so :meth:`sihd.base.Differentiator.step` runs the step as ordinary Python
instead, in one of two forms:

- :func:`python_version`: the dispatcher's own code object
  (``py_func.__code__``, the bytecode numba compiles) as a Python function,
  its references to other kernel functions resolved to their Python versions;
- :func:`one_sample_step`: the step's source rewritten into one closure per
  object (constants and state as closure variables, the signed power
  inlined), the path ``step()`` takes.

The rewriting needs a source, and it must be the source of the code numba
compiled. So the source of every kernel function it reads (the step, and every
kernel function the step calls, whether inlined like the signed power or kept
as a call) is captured when the kernel is defined (:func:`capture_source`):
read with :func:`inspect.getsource` as the kernel is registered
(:mod:`.registry`) for the functions written in files, and kept as the text
itself for the SIHD-n and Levant steps, which are generated and ``exec``'d.
Before its first use the captured source is compiled again and its code object
compared with the dispatcher's ``py_func.__code__``: bytecode, constants (of
their exact type and bits), names, variables, flags and argument counts, nested
code objects included (only line numbers and the file name may differ). The
rewriting reads nothing else: no file, no :mod:`linecache` entry, so editing or
removing a source after import cannot make ``step()`` differ from ``process()``.
A kernel whose source could not be had at its definition (an install without
``.py`` files) or does not compile to the code numba compiled (its file changed
while it was imported) has no one-sample path: ``step()`` then goes through
``process()``, with the same results, and a WARNING record of the logger
``sihd.kernels`` says so once per kernel.

The results are the same bits as the compiled loops: both evaluate the same
IEEE-754 operations in the same order (numba compiles without fast-math, so
nothing is reassociated or fused), and the only library calls (``exp2``,
``log2``, ``exp``, ``log``, ``sqrt``, ``hypot``, ``pow`` of :mod:`math`)
are the C library's in both. ``tests/test_kernels.py`` checks it on every
scheme and branch, from random states; ``tests/test_step_source.py`` checks
the capture and the check of the sources.
"""

import __future__
import ast
import builtins
import functools
import inspect
import linecache
import logging
import math
import struct
import textwrap
import types

from numba.core.registry import CPUDispatcher

_CACHE: dict = {}

#: the logger of the record that a kernel's step() goes through process()
LOG = logging.getLogger("sihd.kernels")


def python_version(fn):
    """The plain-Python function with the code of the numba function ``fn``.

    Its code object is ``fn.py_func.__code__``, the bytecode numba compiles
    (no source is read). Globals of ``fn`` that are numba functions are replaced by their Python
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
    """Register the source of generated code under ``filename`` for tracebacks; returns it.

    Only tracebacks and :mod:`inspect` read this :mod:`linecache` entry, which
    :func:`linecache.clearcache` removes: the one-sample path reads the text
    kept by :func:`capture_source` instead.
    """
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    return source


# --------------------------------------------------------------------------
# The sources the one-sample path is made from: captured when a kernel is
# defined, checked against the code numba compiled, never read again.

class Unsupported(Exception):
    """The step's source uses a form :func:`one_sample_step` does not rewrite."""


class SourceProblem(Unsupported):
    """No source of the step (or of a kernel function it calls) was captured at its
    definition, or the captured source is not that of the code numba compiled."""


#: the flags of ``from __future__`` imports that a code object carries in ``co_flags``
#: (the features with a flag of their own; the low bits are ordinary code flags)
_FUTURE_FLAGS = 0
for _name in __future__.all_feature_names:
    if getattr(__future__, _name).compiler_flag > 0xFFFF:
        _FUTURE_FLAGS |= getattr(__future__, _name).compiler_flag

#: the attributes of a code object that decide what it computes (co_consts is compared
#: apart, by type and bits, and recursively); line numbers and the file name are left out
_CODE_FIELDS = ("co_name", "co_argcount", "co_posonlyargcount", "co_kwonlyargcount", "co_flags",
                "co_nlocals", "co_stacksize", "co_code", "co_names", "co_varnames", "co_freevars",
                "co_cellvars", "co_exceptiontable")


def code_difference(a: types.CodeType, b: types.CodeType) -> str | None:
    """The first attribute in which code objects ``a`` and ``b`` differ, or None if they compute the same.

    Compares the attributes of :data:`_CODE_FIELDS` (those a build of the
    interpreter lacks are skipped) and the constants, each of the same type
    and, for floats and complex numbers, the same bits (``0.0`` and ``-0.0``,
    ``1`` and ``1.0`` and ``True`` are different constants); nested code
    objects (a comprehension, an inner function) are compared the same way.
    The answer names the attribute, prefixed by the names of the nested code
    objects that lead to it (``"f.<listcomp>.co_code"``).
    """
    for field in _CODE_FIELDS:
        if getattr(a, field, None) != getattr(b, field, None):
            return f"{a.co_name}.{field}"
    if len(a.co_consts) != len(b.co_consts):
        return f"{a.co_name}.co_consts"
    for x, y in zip(a.co_consts, b.co_consts):
        if isinstance(x, types.CodeType) and isinstance(y, types.CodeType):
            inner = code_difference(x, y)
            if inner is not None:
                return f"{a.co_name}.{inner}"
        elif not _same_constant(x, y):
            return f"{a.co_name}.co_consts"
    return None


def _same_constant(x, y) -> bool:
    if type(x) is not type(y):
        return False
    if isinstance(x, float):
        return struct.pack("<d", x) == struct.pack("<d", y)  # the bits: -0.0 is not 0.0, nor one NaN another
    if isinstance(x, complex):
        return _same_constant(x.real, y.real) and _same_constant(x.imag, y.imag)
    if isinstance(x, tuple):
        return len(x) == len(y) and all(_same_constant(u, v) for u, v in zip(x, y))
    if isinstance(x, frozenset):
        key = lambda v: (type(v).__name__, repr(v))  # noqa: E731
        return sorted(map(key, x)) == sorted(map(key, y))
    if isinstance(x, types.CodeType):
        return code_difference(x, y) is None
    return x == y


class KernelSource:
    """The source of a numba kernel function, captured at its definition.

    Parameters
    ----------
    fn : numba dispatcher
        The kernel function (``@numba.njit``), defined at the top level of a
        module or of a generated text.
    text : str, optional
        The text ``fn`` was made from, when it was generated and ``exec``'d
        (it may hold other definitions too). Without it the source of ``fn``'s
        module is read now with :func:`inspect.getsource`: build the record
        when the function is defined, never later.

    Attributes
    ----------
    fn : numba dispatcher
    text : str or None
        The captured source: the whole module (or generated text), since the
        code Python compiles for a function depends on its module (a name bound
        by an ``import`` there is compiled differently); None if none could be read.
    callees : tuple of KernelSource
        The records of the kernel functions ``fn`` calls (the globals its code
        names that are numba functions), captured with it.

    Notes
    -----
    :meth:`problem` compiles ``text`` once, on first use, and compares the code
    object it holds for ``fn`` (the top-level definition of that name that
    starts on ``fn``'s first line) with ``fn.py_func.__code__``
    (:func:`code_difference`).
    """

    __slots__ = ("fn", "text", "callees", "_unread", "_checked")

    def __init__(self, fn, text: str | None = None):
        if not isinstance(fn, CPUDispatcher):
            raise TypeError(f"fn={fn!r} is not a numba function (a dispatcher of numba.njit)")
        self.fn = fn
        self._unread = None
        if text is None:
            try:
                module = inspect.getmodule(fn.py_func)
                if module is None:
                    raise TypeError(f"no module of {fn.py_func.__qualname__} is imported")
                text = inspect.getsource(module)
            except (OSError, TypeError) as exc:
                self._unread = f"{type(exc).__name__}: {exc}"
        self.text = text
        self._checked = None
        self.callees = ()

    @property
    def name(self) -> str:
        """The function's name."""
        return self.fn.py_func.__name__

    def __repr__(self) -> str:
        return f"<KernelSource of {self.name}: {self.problem() or 'checked'}>"

    def problem(self) -> str | None:
        """None if the source is that of the code numba compiled, for ``fn`` and every callee;
        else why not (a sentence fragment naming the function)."""
        return self._problem(set())

    def _problem(self, seen: set) -> str | None:
        if self._checked is None:
            self._checked = self._check()
        own = self._checked[0]
        if own is not None:
            return own
        seen.add(id(self))
        for callee in self.callees:
            if id(callee) not in seen:
                got = callee._problem(seen)
                if got is not None:
                    return got
        return None

    def definition(self) -> ast.FunctionDef:
        """A fresh copy of the checked definition of ``fn``, its decorators removed.

        Raises
        ------
        SourceProblem
            If :meth:`problem` is not None.
        """
        why = self.problem()
        if why is not None:
            raise SourceProblem(why)
        # parsed again from the definition's own text, its decorators left out: a fresh tree, as a
        # deep copy of the checked one would be, at a fraction of the cost (the kernels are checked
        # as they are registered, at import)
        return ast.parse(self._checked[2]).body[0]

    def parsed_definition(self) -> ast.FunctionDef:
        """A fresh tree of ``fn``'s definition parsed from the captured text, its code not compared
        with numba's (:meth:`definition` compares it): what the step contract is checked on when a
        kernel is registered, at import, where compiling every captured text would cost time.

        Raises
        ------
        SourceProblem
            Without a captured text, or with no definition of ``fn`` on its first line.
        """
        py = self.fn.py_func
        name, first = py.__name__, py.__code__.co_firstlineno
        if self.text is None:
            raise SourceProblem(f"no source of {name} could be read when it was defined ({self._unread})")
        quick = _quick_definition(self.text, name, first)
        if quick is not None:
            return quick
        defs = _definitions(_parsed(self.text, py.__code__.co_filename), name, first)
        if len(defs) != 1:
            raise SourceProblem(f"the source captured at the definition of {name} has no definition of it "
                                f"on line {first}")
        return ast.parse(_segment(self.text, defs[0])).body[0]

    def _check(self):
        """``(problem, definition, its text)``: the captured text compiled, and its code of ``fn``
        compared with the code numba compiled (``(problem, None)`` when there is a problem)."""
        py = self.fn.py_func
        name, first = py.__name__, py.__code__.co_firstlineno
        if self.text is None:
            return f"no source of {name} could be read when it was defined ({self._unread})", None
        try:
            tree, module = _compiled(self.text, py.__code__.co_filename, py.__code__.co_flags & _FUTURE_FLAGS)
        except (SyntaxError, ValueError) as exc:
            return f"the source captured at the definition of {name} does not compile ({exc})", None
        # the definition of that name starting on the function's first line (its first decorator's)
        defs = _definitions(tree, name, first)
        codes = [c for c in module.co_consts
                 if isinstance(c, types.CodeType) and c.co_name == name and c.co_firstlineno == first]
        if len(defs) != 1 or len(codes) != 1:
            return (f"the source captured at the definition of {name} has no definition of it "
                    f"on line {first}"), None
        diff = code_difference(codes[0], py.__code__)
        if diff is not None:
            return (f"the source of {name} captured at its definition does not compile to the code "
                    f"numba compiled ({diff} differs)"), None
        return None, defs[0], _segment(self.text, defs[0])


@functools.lru_cache(maxsize=8)
def _compiled(text: str, filename: str, flags: int):
    """``(syntax tree, module code)`` of ``text`` (the functions of one module share them)."""
    tree = _parsed(text, filename)
    return tree, compile(tree, filename, "exec", flags=flags, dont_inherit=True)


@functools.lru_cache(maxsize=64)
def _parsed(text: str, filename: str) -> ast.Module:
    """The syntax tree of a captured text (read only: callers parse a definition again to change it)."""
    return ast.parse(text, filename)


@functools.lru_cache(maxsize=64)
def _lines(text: str) -> list:
    return text.splitlines(True)


def _definitions(tree: ast.Module, name: str, first: int) -> list:
    """The top-level definitions of ``name`` whose first line (their first decorator's) is ``first``."""
    return [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == name
            and min([n.lineno] + [d.lineno for d in n.decorator_list]) == first]


def _quick_definition(text: str, name: str, first: int):
    """The definition of ``name`` starting on line ``first`` parsed from its lines alone, or None.

    Its lines run from its ``def`` (after any decorators) to the line before the next one that
    starts at the first column and is neither blank nor a comment. None when that text is not one
    definition of ``name`` (a body line at the first column, say): the caller then parses the
    whole text, which costs more for the long generated texts.
    """
    lines = _lines(text)
    i = first - 1
    while i < len(lines) and lines[i].startswith("@"):
        i += 1
    j = i + 1
    while j < len(lines) and (lines[j][:1] in (" ", "\t", "\n", "#") or not lines[j].strip()):
        j += 1
    try:
        body = ast.parse("".join(lines[i:j])).body
    except SyntaxError:
        return None
    if len(body) != 1 or not isinstance(body[0], ast.FunctionDef) or body[0].name != name:
        return None
    return body[0]


def _segment(text: str, fdef: ast.FunctionDef) -> str:
    """The text of a top-level definition, from its ``def`` line (decorators left out) to its end."""
    return "".join(_lines(text)[fdef.lineno - 1:fdef.end_lineno])


#: numba kernel function -> its :class:`KernelSource`, made by :func:`capture_source`
CAPTURED: dict = {}


def capture_source(fn, text: str | None = None) -> KernelSource:
    """Capture the source of the numba function ``fn`` and of the kernel functions it calls.

    Call it where ``fn`` is defined: with ``text``, the text a generated
    function was ``exec``'d from, else the source is read now
    (:class:`KernelSource`). The records go to :data:`CAPTURED`, where
    :func:`one_sample_step` finds them; a function already captured keeps
    its first record (a source is never read twice). Returns ``fn``'s record.
    """
    got = CAPTURED.get(fn)
    if got is not None:
        return got
    rec = CAPTURED[fn] = KernelSource(fn, text)  # registered first: a function may call itself
    rec.callees = tuple(capture_source(g) for g in _kernel_callees(fn.py_func))
    return rec


def _kernel_callees(py) -> list:
    """The numba functions among the globals that ``py``'s code (nested code included) names."""
    names, todo = [], [py.__code__]
    while todo:
        code = todo.pop()
        names += code.co_names
        todo += [c for c in code.co_consts if isinstance(c, types.CodeType)]
    out = []
    for name in dict.fromkeys(names):
        v = py.__globals__.get(name)
        if isinstance(v, CPUDispatcher) and v not in out:
            out.append(v)
    return out


# --------------------------------------------------------------------------
# The one-sample path of step(): the step's source specialized to one object.
#
# A Python call costs about as much as a step's arithmetic, so the path is one
# function: the step's body with the constants ``c[i]`` and the state as
# variables of a closure, single-expression kernel functions (the signed power)
# inlined with their arguments substituted, ``math.f`` and the other global names
# bound once. Every operation is the compiled step's, in the same order, so the
# bits are the same; a kernel the rewriting does not cover keeps the plain call.

def _function_def(fn) -> ast.FunctionDef:
    """The definition of the kernel function ``fn``, from the source captured at its definition."""
    rec = CAPTURED.get(fn)
    if rec is None:
        raise SourceProblem(f"no source of {fn.py_func.__name__} was captured when it was defined")
    return rec.definition()


def _body(fdef: ast.FunctionDef) -> list:
    """The statements of a function without its docstring."""
    body = list(fdef.body)
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        body = body[1:]
    return body


def _single_expression(fn):
    """``(parameter names, expression)`` of a kernel function that is one ``return``, else None.

    Read once per function (the callers copy the expression before they rewrite it).
    """
    if fn in _SINGLE:
        return _SINGLE[fn]
    fdef = _function_def(fn)
    body = _body(fdef)
    got = None
    if len(body) == 1 and isinstance(body[0], ast.Return) and body[0].value is not None:
        got = [a.arg for a in fdef.args.args], body[0].value
    _SINGLE[fn] = got
    return got


_SINGLE: dict = {}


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
        # any other attribute is another module's or object's, which numba's nopython types, plain
        # Python and the C export do not evaluate alike
        raise Unsupported(f"an attribute {ast.unparse(node)}: a step calls math functions and kernel "
                          "functions by their bare names only")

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

    Parameters
    ----------
    fn : numba dispatcher
        The kernel step ``(c, s, y) -> s`` (:func:`sihd.kernels.register`).
    consts : sequence of float
        The kernel's constants ``c`` for the object's period.
    state : tuple of float
        The state to start from; its length is the kernel's state width.
    k : int
        The number of estimates ``step`` returns (the first ``k`` values of the state).
    fallback : callable
        ``fallback(y)``, called for a non-finite sample or result, or an
        exception of Python's float arithmetic (an overflow), in place of the step.
    general : callable
        ``general(y, t)``, called for any other call (a timestamp, a value that
        is not a Python float).

    Returns
    -------
    step : callable
        ``step(y, t=None)``: ``fn``'s source run on the closure's state for a
        finite float ``y`` without ``t``; returns the first ``k`` values of the new state.
    state_getter : callable
        ``state_getter()``: the current state, a tuple of ``len(state)`` floats.

    Raises
    ------
    Unsupported
        For a source it does not rewrite; :class:`SourceProblem` (a subclass)
        when ``fn``'s source, or that of a kernel function it calls, was not
        captured at its definition or is not that of the code numba compiled
        (:func:`capture_source`). Either way the caller's ``step()`` goes
        through ``process()``; a :class:`SourceProblem` is logged once per kernel.
    """
    width = len(state)
    key = (fn, width, k)
    made = _MADE.get(key)
    if made is None:
        try:
            made = _factory(fn, width, k)
        except Unsupported as exc:
            made = exc
            if isinstance(exc, SourceProblem):
                _log_once(fn, exc)
        _MADE[key] = made
    if isinstance(made, Unsupported):
        raise made
    make, const_index, bound = made
    return make(fallback, general, *(float(v) for v in state), *(float(consts[i]) for i in const_index), *bound)


#: (kernel step, state width, estimates) -> (factory, indices of the constants it takes, bound values):
#: the source is rewritten and compiled once per kernel, the constants and state bound per object
_MADE: dict = {}

#: the kernel steps whose SourceProblem has been logged
_LOGGED: set = set()


def _log_once(fn, exc: SourceProblem) -> None:
    # WARNING, not INFO: the results stay those of process(), but step() then costs a compiled
    # call per sample (several times slower), and the cause (a build without .py sources, or
    # sources that changed while the package was imported) is one the user would want to know
    # and fix; once per kernel, so that a stream of step() calls does not repeat it
    if fn in _LOGGED:
        return
    _LOGGED.add(fn)
    # named by the step function (``step_sihd2``): this module sits below the kernel table
    LOG.warning("the kernel step %s has no one-sample path; step() runs through process() (the same results, slower): %s",
                fn.py_func.__name__, exc)


def check_step_contract(fn, width: int) -> None:
    """Raise :class:`Unsupported`, naming the construct, if the step ``fn``'s source is not one
    :func:`one_sample_step` rewrites for a state of ``width`` values (the rules of
    :mod:`sihd.kernels.registry`), read from the text captured at its definition as parsed
    (:meth:`KernelSource.parsed_definition`); :class:`SourceProblem` if no text was captured."""
    rec = CAPTURED.get(fn)
    if rec is None:
        raise SourceProblem(f"no source of {fn.py_func.__name__} was captured when it was defined")
    _rewritten(fn, width, width, rec.parsed_definition())


def _rewritten(fn, width: int, k: int, fdef=None):
    """``(rewriter, body)``: the step's statements specialized (see :class:`_Specialize`), from its
    checked definition unless ``fdef`` is given."""
    py = fn.py_func
    spec = _Specialize(py.__globals__, width, k)
    fdef = _function_def(fn) if fdef is None else fdef
    if [a.arg for a in fdef.args.args] != ["c", "s", "y"]:
        raise Unsupported(f"{py.__name__} does not take (c, s, y)")
    return spec, [spec.visit(s) for s in _body(fdef)]


def _factory(fn, width: int, k: int):
    py = fn.py_func
    spec, body = _rewritten(fn, width, k)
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
