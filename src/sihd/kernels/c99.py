"""C99 text of a loop-free kernel function, emitted from the source captured at its definition.

:mod:`sihd.export_c` writes a method's step and its prediction over a
missing sample as C functions. The text is not written by hand: it is
translated from the syntax tree of the kernel function, the same checked
definition that :mod:`sihd.kernels.python` specializes for ``step()``
(:class:`~sihd.kernels.python.KernelSource`), so the C evaluates the same
IEEE-754 operations in the same order as the compiled loops and ``step()``.

What is translated (anything else raises :class:`CannotEmit` naming the construct):

- the arguments ``(c, s, y)`` of a step or ``(c, s)`` of a prediction: ``c[i]``
  with a literal ``i`` becomes the constant's value, printed with 17
  significant digits (the exact double); ``s`` unpacked into names
  (``x1, x2 = s``) or indexed by a literal reads the state;
- assignments (several targets, ``+= -= *= /=``), ``if``/``elif``/``else``,
  ``return`` of a tuple of the state's width (the new state);
- ``+ - * /``, unary ``-``, comparisons (chained ones as ``&&`` of each
  pair), ``and``/``or``/``not`` of truth values, ``a if t else b``;
  ``x ** p`` as ``pow``, with a float exponent only: numba computes a power
  with an integer exponent by multiplications, Python by ``pow``, so no C
  text can equal both;
- ``abs`` as ``fabs``; ``min``/``max`` as Python (and numba) compute them,
  left to right, keeping the first value unless a later one compares
  strictly smaller (larger), so not as ``fmin``/``fmax``, which differ
  with NaN; ``math.f`` of :data:`MATH` as the C function of the same name
  (``math.hypot`` is CPython's own algorithm, the C library's in numba and
  in C: both are correctly rounded in all but rare cases);
- calls of kernel functions that are one ``return`` expression (the signed
  power :func:`sihd.kernels.power.spow`), inlined with their arguments
  substituted, as the specializer of ``step()`` inlines them (the arguments
  have no side effects, so a copy evaluates to the same value);
- numbers of the module's globals (as ``TINY``) and ``math.pi``, ``math.inf``...

Every local is a ``double`` (``float`` in the single-precision variant, with
``f`` literals and the ``f`` functions) or, if only truth values are assigned
to it, an ``int``. Assignments whose value nothing reads are left out (the
values of the state that the C state does not keep, and what only they need).
"""

from __future__ import annotations

import ast
import math
import numbers
import operator
import re

from numba.core.registry import CPUDispatcher

from .python import _body, _function_def, _single_expression

__all__ = ["CannotEmit", "ConstsC", "KernelC", "MATH", "helper", "literal"]

#: the functions of :mod:`math` translated to the <math.h> function of the same name
MATH = ("exp", "exp2", "expm1", "log", "log2", "log10", "log1p", "sqrt", "cbrt", "hypot", "copysign", "pow",
        "fabs", "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "erf", "erfc")
#: the truth-valued functions of :mod:`math` (C99 classification macros)
_MATH_TESTS = {"isnan": "isnan", "isinf": "isinf", "isfinite": "isfinite"}
_MATH_NUMBERS = {"pi": math.pi, "e": math.e, "tau": math.tau, "inf": math.inf}

_BINOPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/"}
_CMPOPS = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!="}
_C_RESERVED = frozenset(
    "auto break case char const continue default do double else enum extern float for goto if inline int long "
    "register restrict return short signed sizeof static struct switch typedef union unsigned void volatile while "
    "min_ max_ NAN HUGE_VAL HUGE_VALF isnan isinf isfinite".split()) | frozenset(MATH) \
    | frozenset(m + "f" for m in MATH)

REAL, BOOL = "real", "bool"


class CannotEmit(ValueError):
    """A kernel function uses a construct the C emitter does not translate (the message names it)."""


def literal(v: float, single: bool) -> str:
    """A C literal for the double ``v``: 17 significant digits (exact), ``f`` suffix in float.

    A value beyond float's range is ``HUGE_VALF`` in float (as the conversion
    would round it), one that the conversion rounds to zero (at most half of
    float's smallest subnormal, 2**-150) a signed ``0.0f``; infinities are
    ``HUGE_VAL``/``HUGE_VALF``, NaN is ``NAN``.
    """
    v = float(v)
    if math.isnan(v):
        return "NAN"
    if math.isinf(v) or (single and abs(v) > 3.4028234663852886e38):
        big = "HUGE_VALF" if single else "HUGE_VAL"
        return big if v > 0 else f"(-{big})"
    if single and v != 0.0 and abs(v) <= 2.0 ** -150:
        return "0.0f" if v > 0 else "(-0.0f)"
    s = f"{v:.17g}"
    if not any(ch in s for ch in ".en"):
        s += ".0"
    if single:
        s += "f"
    return "(" + s + ")" if s.startswith("-") else s


class KernelC:
    """The C translation of one kernel function ``(c, s, y) -> s`` or ``(c, s) -> s``.

    Parameters
    ----------
    fn : numba dispatcher
        A kernel function whose source was captured at its definition
        (:func:`sihd.kernels.python.capture_source`).
    consts : sequence of float or int
        The constants ``c`` baked in (those of one sampling period), or
        their number: ``c[i]`` is then read in C as ``state->c[i]``, the
        constants of the current period (:class:`ConstsC` computes them).
    width : int
        The length of the state tuple ``s``.

    Raises
    ------
    CannotEmit
        The function uses a construct that is not translated (the module notes).
    sihd.kernels.SourceProblem
        No checked source of ``fn`` (or of a function it calls) is available.
    """

    def __init__(self, fn, consts, width: int):
        self.name = fn.py_func.__name__
        self.symbolic = isinstance(consts, numbers.Integral)
        self.consts = [0.0] * int(consts) if self.symbolic else [float(v) for v in consts]
        self.width = width
        fdef = _function_def(fn)
        self.args = [a.arg for a in fdef.args.args]
        if self.args not in (["c", "s", "y"], ["c", "s"], ["c", "s", "dh"]):
            raise CannotEmit(f"{self.name} takes ({', '.join(self.args)}), not (c, s, y), (c, s) or (c, s, dh)")
        #: the real argument after the state (the sample y, the change of horizon dh), if any
        self.real_arg = self.args[2] if len(self.args) == 3 else None
        self.glb = fn.py_func.__globals__
        body = _body(fdef)
        #: the names the function assigns (its locals; any other name it reads is a global)
        self.assigned = {n.id for st in body for n in ast.walk(st) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}
        self.body = [_Prepare(self).visit(st) for st in body]
        self.types: dict[str, str] = {}
        self._check(self.body)

    # ------------------------------------------------------------ what it reads
    def reads(self, live) -> set[int]:
        """The indices of ``s`` the function reads to compute the values of the state in ``live``."""
        used = self._used(set(live))
        out = set()
        kept = [e for st in _statements(self.body) if isinstance(st, ast.Return)
                for j, e in enumerate(st.value.elts) if j in live]
        for node in [*_walk_kept(self.body, used), *(n for e in kept for n in _nodes(e))]:
            if isinstance(node, _State):
                out.add(node.index)
        return out

    def _used(self, live: set) -> set:
        """The names whose values the kept returns or any test need (a fixpoint over the assignments)."""
        used: set = set()
        roots = []
        for st in _statements(self.body):
            if isinstance(st, ast.If):
                roots.append(st.test)
            elif isinstance(st, ast.Return):
                roots += [e for j, e in enumerate(st.value.elts) if j in live]
        for r in roots:
            used |= _loads(r)
        while True:
            more = set(used)
            for st in _statements(self.body):
                if isinstance(st, (ast.Assign, ast.AugAssign)) and _targets(st) & used:
                    more |= _loads(st.value) | (_targets(st) if isinstance(st, ast.AugAssign) else set())
            if more == used:
                return used
            used = more

    # ------------------------------------------------------------ the C text
    def emit(self, names: dict[int, str], single: bool, state: str = "s") -> tuple[str, set[str]]:
        """The C statements of the function's body and the helpers they call.

        ``names`` maps the indices of the state kept in C to their fields
        (``state->field``); the returns store those, the others are left out.
        Returns ``(text, helpers)``, the text indented by four spaces,
        ``helpers`` the names of :func:`helper` functions it calls.
        """
        self.single = single
        self.T = "float" if single else "double"
        self.state = state
        self.fields = names
        self.helpers: set[str] = set()
        self.used = self._used(set(names))
        decl = [n for n in self.types if n in self.used]
        lines = [f"    {'int' if self.types[n] == BOOL else self.T} {_cname(n)} = 0;\n" for n in decl]
        if self.real_arg is not None and self.real_arg not in self.used:
            lines.append(f"    (void){self.real_arg};\n")
        lines += self._block(self.body, 1)
        return "".join(lines), self.helpers

    def _block(self, body, depth) -> list[str]:
        ind = "    " * depth
        out = []
        for st in body:
            if isinstance(st, (ast.Assign, ast.AugAssign)):
                if not _targets(st) & self.used:
                    continue  # nothing reads the value (the expressions have no side effects)
                if isinstance(st, ast.AugAssign):
                    t = st.target.id
                    out.append(f"{ind}{_cname(t)} = {self._expr(ast.BinOp(ast.Name(t, ast.Load()), st.op, st.value))};\n")
                elif len(st.targets) == 1 and isinstance(st.targets[0], ast.Tuple):
                    out += self._unpack(st, ind)
                else:
                    value = self._expr(st.value)
                    first = None
                    for t in st.targets:  # a = b = v: v evaluated once, assigned left to right
                        if t.id in self.used:
                            out.append(f"{ind}{_cname(t.id)} = {value if first is None else _cname(first)};\n")
                            first = first or t.id
            elif isinstance(st, ast.If):
                out.append(f"{ind}if ({self._test(st.test)}) {{\n")
                out += self._block(st.body, depth + 1)
                if st.orelse:
                    out.append(f"{ind}}} else {{\n")
                    out += self._block(st.orelse, depth + 1)
                out.append(f"{ind}}}\n")
            elif isinstance(st, ast.Return):
                for j, e in enumerate(st.value.elts):
                    if j in self.fields:  # every value reads the locals only: stored in turn
                        out.append(f"{ind}{self.state}->{self.fields[j]} = {self._expr(e)};\n")
                out.append(f"{ind}return;\n")
            elif isinstance(st, ast.Pass):
                continue
        return out

    def _unpack(self, st, ind) -> list[str]:
        targets, value = st.targets[0].elts, st.value
        vals = value.elts if isinstance(value, ast.Tuple) else None
        pairs = [(t.id, v) for t, v in zip(targets, vals) if t.id in self.used]
        if len(pairs) <= 1 or all(isinstance(v, (_State, _Const)) for _, v in pairs):
            return [f"{ind}{_cname(t)} = {self._expr(v)};\n" for t, v in pairs]
        # a, b = b, a: every value before any assignment, as Python evaluates it
        tmp = [f"{ind}{{\n"] + [f"{ind}    {self._type(v)} t{k}_ = {self._expr(v)};\n" for k, (_, v) in enumerate(pairs)]
        return tmp + [f"{ind}    {_cname(t)} = t{k}_;\n" for k, (t, _) in enumerate(pairs)] + [f"{ind}}}\n"]

    def _type(self, e) -> str:
        return "int" if self._kind(e) == BOOL else self.T

    def _test(self, e) -> str:
        """``e`` as a C condition: a number is true when it is not zero (NaN included), as in Python."""
        if self._kind(e) == BOOL:
            return self._expr(e)
        return f"({self._expr(e)} != {literal(0.0, self.single)})"

    def _fn(self, name: str) -> str:
        return name + ("f" if self.single else "")

    def _expr(self, e) -> str:
        if isinstance(e, _State):
            return f"{self.state}->{self.fields[e.index]}"
        if isinstance(e, _Const):
            return f"{self.state}->c[{e.index}]"
        if isinstance(e, ast.Constant):
            if type(e.value) is bool:
                return "1" if e.value else "0"
            return literal(e.value, self.single)
        if isinstance(e, ast.Name):
            return _cname(e.id)
        if isinstance(e, ast.BinOp):
            if isinstance(e.op, ast.Pow):
                return f"{self._fn('pow')}({self._expr(e.left)}, {self._expr(e.right)})"
            return f"({self._expr(e.left)} {_BINOPS[type(e.op)]} {self._expr(e.right)})"
        if isinstance(e, ast.UnaryOp):
            if isinstance(e.op, ast.Not):
                return f"(!{self._test(e.operand)})"
            if isinstance(e.op, ast.UAdd):
                return self._expr(e.operand)
            return f"(-{self._expr(e.operand)})"
        if isinstance(e, ast.Compare):
            parts = []
            left = e.left
            for op, right in zip(e.ops, e.comparators):
                parts.append(f"({self._expr(left)} {_CMPOPS[type(op)]} {self._expr(right)})")
                left = right
            return parts[0] if len(parts) == 1 else "(" + " && ".join(parts) + ")"
        if isinstance(e, ast.BoolOp):
            op = " && " if isinstance(e.op, ast.And) else " || "
            return "(" + op.join(self._expr(v) for v in e.values) + ")"
        if isinstance(e, ast.IfExp):
            return f"({self._test(e.test)} ? {self._expr(e.body)} : {self._expr(e.orelse)})"
        if isinstance(e, _MinMax):
            self.helpers.add(e.func)
            out = self._expr(e.args[0])
            for a in e.args[1:]:
                out = f"{e.func}({out}, {self._expr(a)})"
            return out
        if isinstance(e, _Math):
            args = ", ".join(self._expr(a) for a in e.args)
            return f"{e.func}({args})" if e.func in _MATH_TESTS.values() else f"{self._fn(e.func)}({args})"
        raise CannotEmit(f"{self.name}: cannot emit {ast.unparse(e)}")  # pragma: no cover - refused by _Prepare

    # ------------------------------------------------------------ types
    def _check(self, body) -> None:
        """The type of every local (truth value or number), in the order Python assigns them."""
        for st in body:
            if isinstance(st, ast.Assign):
                if len(st.targets) == 1 and isinstance(st.targets[0], ast.Tuple):
                    vals = st.value.elts
                    for t, v in zip(st.targets[0].elts, vals):
                        self._assign(t.id, self._kind(v))
                else:
                    kind = self._kind(st.value)
                    for t in st.targets:
                        self._assign(t.id, kind)
            elif isinstance(st, ast.AugAssign):
                if self._kind(st.value) != REAL or self.types.get(st.target.id) != REAL:
                    raise CannotEmit(f"{self.name}: {ast.unparse(st)} is arithmetic on a truth value")
            elif isinstance(st, ast.If):
                self._kind(st.test)
                self._check(st.body)
                self._check(st.orelse)
            elif isinstance(st, ast.Return):
                for e in st.value.elts:
                    if self._kind(e) != REAL:
                        raise CannotEmit(f"{self.name}: the state returned holds a truth value ({ast.unparse(e)})")

    def _assign(self, name, kind) -> None:
        if self.types.setdefault(name, kind) != kind:
            raise CannotEmit(f"{self.name}: {name} is assigned both a number and a truth value")

    def _kind(self, e) -> str:
        if isinstance(e, (_State, _Const, _MinMax)):
            for a in getattr(e, "args", ()):
                self._real(a)
            return REAL
        if isinstance(e, ast.Constant):
            return BOOL if type(e.value) is bool else REAL
        if isinstance(e, ast.Name):
            if e.id == self.real_arg:
                return REAL
            if e.id not in self.types:
                raise CannotEmit(f"{self.name}: {e.id} is read before it is assigned")
            return self.types[e.id]
        if isinstance(e, ast.BinOp):
            self._real(e.left)
            self._real(e.right)
            return REAL
        if isinstance(e, ast.UnaryOp):
            if isinstance(e.op, ast.Not):
                self._kind(e.operand)
                return BOOL
            self._real(e.operand)
            return REAL
        if isinstance(e, ast.Compare):
            for v in [e.left, *e.comparators]:
                self._real(v)
            return BOOL
        if isinstance(e, ast.BoolOp):
            for v in e.values:
                if self._kind(v) != BOOL:
                    raise CannotEmit(f"{self.name}: {ast.unparse(e)} combines numbers with and/or "
                                     "(Python returns one of them, not a truth value)")
            return BOOL
        if isinstance(e, ast.IfExp):
            self._kind(e.test)
            a, b = self._kind(e.body), self._kind(e.orelse)
            if a != b:
                raise CannotEmit(f"{self.name}: {ast.unparse(e)} has a number in one branch, a truth value in the other")
            return a
        if isinstance(e, _Math):
            for a in e.args:
                self._real(a)
            return BOOL if e.func in _MATH_TESTS.values() else REAL
        raise CannotEmit(f"{self.name}: cannot emit {ast.unparse(e)}")  # pragma: no cover - refused by _Prepare

    def _real(self, e) -> None:
        if self._kind(e) != REAL:
            raise CannotEmit(f"{self.name}: arithmetic on the truth value {ast.unparse(e)}")


def helper(name: str, single: bool) -> str:
    """The C text of the helper ``min_`` or ``max_``: Python's ``min(a, b)``/``max(a, b)``
    (``b`` if it compares strictly smaller/larger, else ``a``: with a NaN, the other
    value or the NaN depending on the order, unlike fmin/fmax)."""
    T = "float" if single else "double"
    op = "<" if name == "min_" else ">"
    return f"static {T} {name}({T} a, {T} b)\n{{\n    return (b {op} a) ? b : a;\n}}\n"


# --------------------------------------------------------------------------
# The syntax tree made ready: constants and state reads resolved, kernel calls inlined,
# anything without a C translation refused.

class _State(ast.expr):
    """A read of the state's value ``index``."""

    _fields = ()

    def __init__(self, index: int):
        super().__init__()
        self.index = index


class _Const(ast.expr):
    """A read of the constant ``index`` of the current period (``state->c[index]``)."""

    _fields = ()

    def __init__(self, index: int):
        super().__init__()
        self.index = index


class _Math(ast.expr):
    """A call of the C function ``func``."""

    _fields = ("args",)

    def __init__(self, func: str, args: list):
        super().__init__()
        self.func = func
        self.args = args


class _MinMax(_Math):
    """Python's ``min``/``max`` (the helper ``min_``/``max_``), folded left to right."""


class _Prepare(ast.NodeTransformer):
    """Resolves ``c[i]``, ``s``, globals and calls of one function (inlined calls recursively)."""

    def __init__(self, owner: KernelC, glb: dict | None = None, sub: dict | None = None):
        self.o = owner
        self.glb = owner.glb if glb is None else glb
        self.sub = sub  # the parameters of an inlined function -> its call's arguments

    def refuse(self, node, what: str):
        raise CannotEmit(f"{self.o.name}: {what} ({ast.unparse(node)}) has no C translation")

    def generic_visit(self, node):
        if isinstance(node, (ast.stmt, ast.expr)) and not isinstance(node, (
                ast.Assign, ast.AugAssign, ast.If, ast.Return, ast.Pass, ast.BinOp, ast.UnaryOp, ast.Compare,
                ast.BoolOp, ast.IfExp, ast.Constant, ast.Tuple)):
            self.refuse(node, f"a statement or expression of kind {type(node).__name__}")
        return super().generic_visit(node)

    # statements
    def visit_Assign(self, node):
        for t in node.targets:
            names = t.elts if isinstance(t, ast.Tuple) else [t]
            if not all(isinstance(n, ast.Name) for n in names) or (isinstance(t, ast.Tuple) and len(node.targets) > 1):
                self.refuse(node, "an assignment to something other than names")
            for n in names:
                self._local(n)
        if isinstance(node.targets[0], ast.Tuple):
            t = node.targets[0]
            if isinstance(node.value, ast.Name) and node.value.id == "s":
                if len(t.elts) != self.o.width:
                    self.refuse(node, f"an unpacking of s into {len(t.elts)} names, not the state's {self.o.width}")
                node.value = ast.Tuple([_State(j) for j in range(self.o.width)], ast.Load())
                return node
            if not isinstance(node.value, ast.Tuple) or len(node.value.elts) != len(t.elts):
                self.refuse(node, "a tuple assignment from something other than a tuple of the same length")
        node.value = self.visit(node.value)
        return node

    def visit_AugAssign(self, node):
        if not isinstance(node.target, ast.Name) or type(node.op) not in _BINOPS:
            self.refuse(node, "an augmented assignment other than name += -= *= /= number")
        self._local(node.target)
        node.value = self.visit(node.value)
        return node

    def visit_Return(self, node):
        if not isinstance(node.value, ast.Tuple) or len(node.value.elts) != self.o.width:
            self.refuse(node, f"a return that is not a tuple of the state's width {self.o.width}")
        node.value.elts = [self.visit(e) for e in node.value.elts]
        return node

    def _local(self, name):
        if name.id in ("c", "s", "y", *self.o.args):
            self.refuse(name, f"an assignment to the argument {name.id}")

    # expressions
    def visit_Constant(self, node):
        if isinstance(node.value, numbers.Real):  # a truth value stays one, an integer becomes a double
            return ast.Constant(node.value if isinstance(node.value, bool) else float(node.value))
        self.refuse(node, "a constant that is not a number")

    def visit_BinOp(self, node):
        if isinstance(node.op, ast.Pow):
            if self._integer(node.right):
                self.refuse(node, "a power with an integer exponent (numba multiplies, Python calls pow: "
                                  "write the exponent as a float)")
        elif type(node.op) not in _BINOPS:
            self.refuse(node, f"the operator {type(node.op).__name__}")
        return self.generic_visit(node)

    def _integer(self, e) -> bool:
        """Whether numba types ``e`` as an integer: an integer literal or global, negated or not."""
        if isinstance(e, ast.UnaryOp) and isinstance(e.op, (ast.USub, ast.UAdd)):
            return self._integer(e.operand)
        if isinstance(e, ast.Constant):
            return type(e.value) is int
        if isinstance(e, ast.Name) and (self.sub is not None or e.id not in self.o.assigned) \
                and (self.sub is None or e.id not in self.sub):
            return type(self.glb.get(e.id)) is int
        return False

    def visit_UnaryOp(self, node):
        if isinstance(node.op, ast.Invert):
            self.refuse(node, "the operator ~")
        return self.generic_visit(node)

    def visit_Compare(self, node):
        if any(type(op) not in _CMPOPS for op in node.ops):
            self.refuse(node, "a comparison other than < <= > >= == !=")
        return self.generic_visit(node)

    def visit_Subscript(self, node):
        v = node.value
        if isinstance(v, ast.Name) and v.id in ("c", "s") and (self.sub is None or v.id not in self.sub):
            i = node.slice
            if not (isinstance(i, ast.Constant) and type(i.value) is int):
                self.refuse(node, f"{v.id} indexed by something other than a literal integer")
            if v.id == "c":
                if not 0 <= i.value < len(self.o.consts):
                    self.refuse(node, f"a constant index beyond the {len(self.o.consts)} constants")
                if self.o.symbolic:
                    return _Const(i.value)
                return ast.Constant(self.o.consts[i.value])
            if not 0 <= i.value < self.o.width:
                self.refuse(node, f"a state index beyond the state's width {self.o.width}")
            return _State(i.value)
        self.refuse(node, "an index of something other than c or s")

    def visit_Name(self, node):
        if self.sub is not None:
            if node.id in self.sub:
                return _copy(self.sub[node.id])
            return self._global(node)  # an inlined function reads only its parameters and globals
        if node.id in ("c", "s"):
            self.refuse(node, f"{node.id} used other than indexed by a literal (or s unpacked)")
        if isinstance(node.ctx, ast.Load) and node.id not in self.o.args and node.id not in self.o.assigned:
            return self._global(node)
        return node

    def _global(self, node):
        v = self.glb.get(node.id)
        if isinstance(v, numbers.Real) and not isinstance(v, bool):
            return ast.Constant(float(v))
        self.refuse(node, f"the name {node.id}, neither a local nor a number of the module")

    def visit_Attribute(self, node):
        if isinstance(node.value, ast.Name) and self.glb.get(node.value.id) is math and node.attr in _MATH_NUMBERS:
            return ast.Constant(_MATH_NUMBERS[node.attr])
        self.refuse(node, "an attribute other than math.pi, math.e, math.tau, math.inf")

    def visit_Call(self, node):
        f = node.func
        if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
            self.refuse(node, "a call with keyword or starred arguments")
        args = [self.visit(a) for a in node.args]
        got = _math_function(f, self.glb)
        if got is not None:
            if not got[0]:
                self.refuse(node, f"the function math.{f.attr}")
            return _Math(got[0], args)
        if isinstance(f, ast.Name):
            v = self.glb.get(f.id)
            if isinstance(v, CPUDispatcher):
                got = _single_expression(v)
                if got is None or len(got[0]) != len(args):
                    self.refuse(node, f"a call of the kernel function {f.id}, which is not one return expression")
                params, expr = got
                inner = _Prepare(self.o, v.py_func.__globals__, dict(zip(params, args)))
                return inner.visit(_copy(expr))
            if v is None and f.id in ("abs", "min", "max", "float"):
                if f.id == "abs" and len(args) == 1:
                    return _Math("fabs", args)
                if f.id == "float" and len(args) == 1:
                    return args[0]  # every number is a float already
                if f.id in ("min", "max") and len(args) >= 2:
                    return _MinMax(f.id + "_", args)
        self.refuse(node, "a call of something other than math.f, abs, min, max or a one-expression kernel function")


def _math_function(f, glb):
    """``(C name, is a test)`` of a call of ``math.<name>``, ``("", False)`` for one without a C
    translation, None when ``f`` is not an attribute of :mod:`math`."""
    if not (isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and glb.get(f.value.id) is math):
        return None
    if f.attr in MATH:
        return f.attr, False
    if f.attr in _MATH_TESTS:
        return _MATH_TESTS[f.attr], True
    return "", False


def _copy(node):
    """A deep copy of an expression (the nodes made here included)."""
    if isinstance(node, (_State, _Const)):
        return type(node)(node.index)
    if isinstance(node, _Math):
        return type(node)(node.func, [_copy(a) for a in node.args])
    if isinstance(node, ast.AST):
        new = type(node)()
        for field, value in ast.iter_fields(node):
            setattr(new, field, [_copy(v) for v in value] if isinstance(value, list) else _copy(value))
        return new
    return node


def _statements(body):
    for st in body:
        yield st
        if isinstance(st, ast.If):
            yield from _statements(st.body)
            yield from _statements(st.orelse)


def _targets(st) -> set:
    if isinstance(st, ast.AugAssign):
        return {st.target.id}
    return {n.id for t in st.targets for n in (t.elts if isinstance(t, ast.Tuple) else [t])}


def _children(e):
    if isinstance(e, _Math):
        return list(e.args)
    if isinstance(e, (_State, _Const)):
        return []
    return list(ast.iter_child_nodes(e))


def _nodes(e):
    yield e
    for ch in _children(e):
        yield from _nodes(ch)


def _loads(e) -> set:
    return {n.id for n in _nodes(e) if isinstance(n, ast.Name)}


def _walk_kept(body, used):
    """The expression nodes of what is kept when only ``used`` names are assigned."""
    for st in _statements(body):
        if isinstance(st, ast.If):
            yield from _nodes(st.test)
        elif isinstance(st, ast.Return):
            continue  # the state the returns read is found through the names they use
        elif isinstance(st, (ast.Assign, ast.AugAssign)):
            if isinstance(st, ast.Assign) and isinstance(st.targets[0], ast.Tuple) and isinstance(st.value, ast.Tuple):
                for t, v in zip(st.targets[0].elts, st.value.elts):
                    if t.id in used:
                        yield from _nodes(v)
            elif _targets(st) & used:
                yield from _nodes(st.value)


def _cname(name: str) -> str:
    """A Python local's name in C (prefixed where it would be a keyword or a function used)."""
    return "v_" + name if name in _C_RESERVED or name.startswith("v_") else name


# --------------------------------------------------------------------------
# The constants of a period, computed in C: a kernel's consts function, evaluated
# as far as the parameters allow when the C is written, the rest emitted.

INT = "int"


class _Stop(Exception):
    """``continue`` (or ``break``) reached in a loop that is unrolled."""

    def __init__(self, kind: str):
        super().__init__(kind)
        self.kind = kind
        self.lines: list[str] = []  # the C of the iteration's statements before it


class _V:
    """A value of the consts function: an integer or truth value known when the C is written
    (``py``), or a number (``REAL``) or truth value (``BOOL``) computed in C (``text``)."""

    __slots__ = ("kind", "py", "text")

    def __init__(self, kind: str, py=None, text: str | None = None):
        self.kind, self.py, self.text = kind, py, text

    @property
    def known(self) -> bool:
        return self.text is None


class ConstsC:
    """The C translation of a kernel's consts function ``(code, p, h, c)``, for one parameter vector.

    What depends on integers only (the model order read from ``p``, loop
    counters, the indices of ``c``) is evaluated now: loops over
    ``range(...)`` are unrolled, tests of integers decided, ``continue``
    taken. Every real number is computed in C, in the order and with the
    operations of the Python source: the parameters are read from the array
    ``p`` and the period from the argument ``h`` at run time, through
    ``volatile`` (a value a C compiler can see may be folded with its own,
    differently rounded, ``exp`` or ``log``; :meth:`function`), and a test
    of real numbers is a C ``if``.
    An integer meeting a real is converted to a double as numba converts it
    (``k * x`` is ``3.0 * x``), and an integer divided by an integer is the
    correctly rounded quotient that numba computes from the two doubles.

    Parameters
    ----------
    fn : numba dispatcher
        The consts function, its source captured at its definition.
    code : int
        The kernel's code (the first argument the loops pass).
    p : sequence of float
        The parameter vector.
    nconst : int
        The number of constants the function fills.

    Raises
    ------
    CannotEmit
        A construct without a translation: a loop over something other
        than ``range`` of integers, an integer assigned or ``continue`` under
        a test of real numbers, an index of ``p`` or ``c`` that is not an
        integer, an integer power, ...
    """

    def __init__(self, fn, code: int, p, nconst: int):
        self.name = fn.py_func.__name__
        self.glb = fn.py_func.__globals__
        self.code = int(code)
        self.p = [float(v) for v in p]
        self.nconst = int(nconst)
        fdef = _function_def(fn)
        self.args = [a.arg for a in fdef.args.args]
        if len(self.args) != 4:
            raise CannotEmit(f"{self.name} takes ({', '.join(self.args)}), not (code, p, h, c)")
        self.body = _body(fdef)

    def emit(self) -> tuple[str, set[int]]:
        """The C statements of the function's body in double (indented by four spaces) and the
        indices of ``c`` they assign. They read ``p`` (the parameters), ``h`` and ``c``; the
        indices of ``p`` they read are then :attr:`params_read`."""
        self.single = False  # the constants are computed in double (:meth:`function` rounds them)
        self.T = "double"
        self.env: dict[str, _V] = {}
        self.reals: dict[str, None] = {}  # the C locals, in the order they are first assigned
        self.kinds: dict[str, str] = {}  # local -> "real" or "known", the kind of its first value
        self.written: set[int] = set()  # the constants assigned on every path
        self.touched: set[int] = set()  # the constants assigned on some path
        self.under_test = 0  # the depth of C ifs the statements are in
        code, p, h, c = self.args
        self.roles = {code: "code", p: "p", h: "h", c: "c"}
        lines = self._block(self.body, 1)
        decl = [f"    {self.T} {_cname(n)} = 0;\n" for n in self.reals]
        missing = sorted(set(range(self.nconst)) - self.written)
        if missing:
            some = " on every path" if set(missing) & self.touched else ""
            raise CannotEmit(f"{self.name}: constants {missing} are not assigned{some}")
        text = "".join(decl + lines)
        #: the indices of ``p`` that the C reads (an int() of a parameter is read now)
        self.params_read = sorted({int(i) for i in re.findall(r"\bp\[(\d+)\]", text)})
        if not re.search(r"\bh\b", text):
            text = "    (void)h;\n" + text
        return text, set(self.written)

    def function(self, name: str, single: bool = False) -> str:
        """The C function ``static void NAME(const volatile double *p, double sihd_period, T *c)``.

        The constants are computed in double (:meth:`emit`) and, with
        ``single``, each rounded to float once into the ``float`` array ``c``.
        The parameters are read through a ``volatile`` pointer and the period
        from a ``volatile`` copy, so that no compiler folds them (the class notes).
        """
        body, _ = self.emit()
        head = ("" if self.params_read else "    (void)p;\n") + \
            "    volatile double sihd_hv = sihd_period;  /* read at run time: never folded */\n" \
            "    double h = sihd_hv;\n"
        if not single:
            return (f"static void {name}(const volatile double *p, double sihd_period, double *c)\n{{\n"
                    + head + body + "}\n")
        return (f"static void {name}(const volatile double *p, double sihd_period, float *sihd_cf)\n{{\n"
                f"    double c[{self.nconst}];\n    int sihd_i;\n" + head + body
                + f"    for (sihd_i = 0; sihd_i < {self.nconst}; ++sihd_i) {{\n"
                "        sihd_cf[sihd_i] = (float)c[sihd_i];\n    }\n}\n")

    # ------------------------------------------------------------ statements
    def _block(self, body, depth) -> list[str]:
        out: list[str] = []
        for st in body:
            try:
                out += self._statement(st, depth)
            except _Stop as stop:
                stop.lines = out + stop.lines
                raise
        return out

    def _statement(self, st, depth) -> list[str]:
        ind = "    " * depth
        if isinstance(st, ast.Assign):
            if len(st.targets) != 1:
                self._refuse(st, "an assignment to several targets")
            return self._store(st.targets[0], self._eval(st.value), ind)
        if isinstance(st, ast.AugAssign):
            t = st.target
            load = ast.Subscript(t.value, t.slice, ast.Load()) if isinstance(t, ast.Subscript) else ast.Name(t.id, ast.Load())
            return self._store(t, self._binop(st.op, self._eval(load), self._eval(st.value), st), ind)
        if isinstance(st, ast.For):
            return self._loop(st, depth)
        if isinstance(st, ast.If):
            test = self._eval(st.test)
            if test.known:
                return self._block(st.body if test.py else st.orelse, depth)
            self.under_test += 1
            before = set(self.written)
            try:
                out = [f"{ind}if ({self._truth(test)}) {{\n"] + self._block(st.body, depth + 1)
                after_body, self.written = self.written, set(before)
                if st.orelse:
                    out += [f"{ind}}} else {{\n"] + self._block(st.orelse, depth + 1)
                self.written = after_body & self.written  # assigned on both paths
            finally:
                self.under_test -= 1
            return out + [f"{ind}}}\n"]
        if isinstance(st, (ast.Continue, ast.Break)):
            if self.under_test:
                self._refuse(st, "a continue or break under a test of real numbers")
            raise _Stop("continue" if isinstance(st, ast.Continue) else "break")
        if isinstance(st, ast.Pass):
            return []
        if isinstance(st, ast.Return) and st.value is None:
            self._refuse(st, "a return inside the constants")  # the loops read every constant after it
        self._refuse(st, f"a statement of kind {type(st).__name__}")

    def _loop(self, st, depth) -> list[str]:
        it = st.iter
        if not (isinstance(it, ast.Call) and isinstance(it.func, ast.Name) and it.func.id == "range"
                and self.glb.get("range") is None and not it.keywords and 1 <= len(it.args) <= 3
                and isinstance(st.target, ast.Name) and not st.orelse):
            self._refuse(st, "a loop other than for name in range(...)")
        if self.under_test:
            self._refuse(st, "a loop under a test of real numbers")
        bounds = [self._int(a) for a in it.args]
        out: list[str] = []
        for v in range(*bounds):
            self.env[st.target.id] = _V(INT, v)
            try:
                out += self._block(st.body, depth)
            except _Stop as stop:
                out += stop.lines
                if stop.kind == "break":
                    break
        return out

    def _store(self, target, v: _V, ind) -> list[str]:
        if isinstance(target, ast.Name):
            if target.id in self.roles:
                self._refuse(target, f"an assignment to the argument {target.id}")
            kind = "real" if v.kind == REAL else "known"
            if self.kinds.setdefault(target.id, kind) != kind:
                # a C local holds reals only, and an integer is known only where it is never a real
                self._refuse(target, f"{target.id} assigned both an integer or truth value and a real number")
            if v.kind == INT or (v.kind == BOOL and v.known):
                if self.under_test:
                    self._refuse(target, f"an integer or truth value ({target.id}) assigned under a test of "
                                         "real numbers")
                self.env[target.id] = v
                return []
            if v.kind == BOOL:
                self._refuse(target, f"a truth value of real numbers assigned to {target.id}")
            self.reals.setdefault(target.id)
            self.env[target.id] = _V(REAL, text=_cname(target.id))
            return [f"{ind}{_cname(target.id)} = {v.text};\n"]
        if isinstance(target, ast.Subscript) and self._role(target.value) == "c":
            i = self._int(target.slice)
            if not 0 <= i < self.nconst:
                self._refuse(target, f"a constant index {i} beyond the {self.nconst} constants")
            self.written.add(i)
            self.touched.add(i)
            return [f"{ind}c[{i}] = {self._real(v, target)};\n"]
        self._refuse(target, "an assignment to something other than a name or c[i]")

    # ------------------------------------------------------------ expressions
    def _role(self, node):
        return self.roles.get(node.id) if isinstance(node, ast.Name) else None

    def _refuse(self, node, what: str):
        raise CannotEmit(f"{self.name}: {what} ({ast.unparse(node)}) has no C translation")

    def _int(self, node) -> int:
        v = self._eval(node)
        if v.kind != INT:
            self._refuse(node, "an index or bound that is not an integer known from the parameters")
        return v.py

    def _lit(self, x: float) -> str:
        return literal(float(x), self.single)

    def _real(self, v: _V, node) -> str:
        """The C text of ``v`` as a real number (an integer converted as numba converts it)."""
        if v.kind == REAL:
            return v.text
        if v.kind == INT:
            return self._lit(v.py)
        self._refuse(node, "arithmetic on a truth value")

    def _truth(self, v: _V) -> str:
        if v.known:
            return "1" if v.py else "0"
        return v.text if v.kind == BOOL else f"({v.text} != {self._lit(0.0)})"

    def _fn(self, name: str) -> str:
        return name + ("f" if self.single else "")

    def _eval(self, e) -> _V:
        if isinstance(e, ast.Constant):
            if type(e.value) is bool:
                return _V(BOOL, e.value)
            if type(e.value) is int:
                return _V(INT, e.value)
            if isinstance(e.value, float):
                return _V(REAL, text=self._lit(e.value))
            self._refuse(e, "a constant that is not a number")
        if isinstance(e, ast.Name):
            role = self.roles.get(e.id)
            if role == "code":
                return _V(INT, self.code)
            if role == "h":
                return _V(REAL, text="h")
            if role in ("p", "c"):
                self._refuse(e, f"{e.id} used other than indexed")
            if e.id in self.env:
                return self.env[e.id]
            g = self.glb.get(e.id)
            if type(g) is int:
                return _V(INT, g)
            if isinstance(g, float):
                return _V(REAL, text=self._lit(g))
            self._refuse(e, f"the name {e.id}, neither a local nor a number of the module")
        if isinstance(e, ast.Subscript):
            role = self._role(e.value)
            if role not in ("p", "c"):
                self._refuse(e, "an index of something other than p or c")
            i = self._int(e.slice)
            if role == "p":
                if not 0 <= i < len(self.p):
                    self._refuse(e, f"a parameter index {i} beyond the {len(self.p)} parameters")
                return _V(REAL, self.p[i], f"p[{i}]")  # py: what int() of it is
            if not 0 <= i < self.nconst:
                self._refuse(e, f"a constant index {i} beyond the {self.nconst} constants")
            return _V(REAL, text=f"c[{i}]")
        if isinstance(e, ast.Attribute):
            if isinstance(e.value, ast.Name) and self.glb.get(e.value.id) is math and e.attr in _MATH_NUMBERS:
                return _V(REAL, text=self._lit(_MATH_NUMBERS[e.attr]))
            self._refuse(e, "an attribute other than math.pi, math.e, math.tau, math.inf")
        if isinstance(e, ast.BinOp):
            return self._binop(e.op, self._eval(e.left), self._eval(e.right), e)
        if isinstance(e, ast.UnaryOp):
            v = self._eval(e.operand)
            if isinstance(e.op, ast.Not):
                return _V(BOOL, not v.py) if v.known and v.kind != REAL else _V(BOOL, text=f"(!{self._truth(v)})")
            if isinstance(e.op, ast.UAdd):
                return v
            if isinstance(e.op, ast.USub):
                return _V(INT, -v.py) if v.kind == INT else _V(REAL, text=f"(-{self._real(v, e)})")
            self._refuse(e, "the operator ~")
        if isinstance(e, ast.Compare):
            vals = [self._eval(x) for x in [e.left, *e.comparators]]
            if any(type(op) not in _CMPOPS for op in e.ops):
                self._refuse(e, "a comparison other than < <= > >= == !=")
            if all(v.kind == INT for v in vals):
                ok = all(_COMPARE[type(op)](a.py, b.py) for op, a, b in zip(e.ops, vals, vals[1:]))
                return _V(BOOL, ok)
            parts = [f"({self._real(a, e)} {_CMPOPS[type(op)]} {self._real(b, e)})"
                     for op, a, b in zip(e.ops, vals, vals[1:])]
            return _V(BOOL, text=parts[0] if len(parts) == 1 else "(" + " && ".join(parts) + ")")
        if isinstance(e, ast.BoolOp):
            vals = [self._eval(x) for x in e.values]
            if any(v.kind not in (BOOL,) for v in vals):
                self._refuse(e, "and/or of something other than truth values")
            if all(v.known for v in vals):
                return _V(BOOL, all(v.py for v in vals) if isinstance(e.op, ast.And) else any(v.py for v in vals))
            op = " && " if isinstance(e.op, ast.And) else " || "
            return _V(BOOL, text="(" + op.join(self._truth(v) for v in vals) + ")")
        if isinstance(e, ast.IfExp):
            t = self._eval(e.test)
            if t.known and t.kind != REAL:
                return self._eval(e.body if t.py else e.orelse)
            a, b = self._eval(e.body), self._eval(e.orelse)
            return _V(REAL, text=f"({self._truth(t)} ? {self._real(a, e)} : {self._real(b, e)})")
        if isinstance(e, ast.Call):
            return self._call(e)
        self._refuse(e, f"an expression of kind {type(e).__name__}")

    def _binop(self, op, a: _V, b: _V, node) -> _V:
        if a.kind == INT and b.kind == INT:
            if isinstance(op, ast.Div):
                if b.py == 0:
                    self._refuse(node, "an integer division by zero")
                return _V(REAL, text=self._lit(float(a.py) / float(b.py)))  # numba divides the two doubles
            fold = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
                    ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod}.get(type(op))
            if fold is None or (type(op) in (ast.FloorDiv, ast.Mod) and b.py == 0):
                self._refuse(node, f"the integer operator {type(op).__name__}")
            return _V(INT, fold(a.py, b.py))
        if isinstance(op, ast.Pow):
            if b.kind == INT:
                self._refuse(node, "a power with an integer exponent (numba multiplies, C calls pow: "
                                   "write the exponent as a float)")
            return _V(REAL, text=f"{self._fn('pow')}({self._real(a, node)}, {self._real(b, node)})")
        if type(op) not in _BINOPS:
            self._refuse(node, f"the operator {type(op).__name__} on real numbers")
        return _V(REAL, text=f"({self._real(a, node)} {_BINOPS[type(op)]} {self._real(b, node)})")

    def _call(self, e) -> _V:
        f = e.func
        if e.keywords or any(isinstance(a, ast.Starred) for a in e.args):
            self._refuse(e, "a call with keyword or starred arguments")
        args = [self._eval(a) for a in e.args]
        got = _math_function(f, self.glb)
        if got is not None:
            name, test = got
            if not name:
                self._refuse(e, f"the function math.{f.attr}")
            text = ", ".join(self._real(a, e) for a in args)
            return _V(BOOL, text=f"{name}({text})") if test else _V(REAL, text=f"{self._fn(name)}({text})")
        if isinstance(f, ast.Name) and self.glb.get(f.id) is None and len(args) == 1:
            (a,) = args
            if f.id == "int":
                if a.kind == INT:
                    return a
                if a.kind == REAL and a.py is not None:  # a parameter: the integer the loops read from it
                    return _V(INT, int(a.py))
                self._refuse(e, "int() of a value computed from the period")
            if f.id == "float":
                return _V(REAL, text=self._real(a, e))
            if f.id == "abs":
                return _V(INT, abs(a.py)) if a.kind == INT else _V(REAL, text=f"{self._fn('fabs')}({self._real(a, e)})")
        self._refuse(e, "a call of something other than math.f, abs, int or float")


_COMPARE = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt, ast.GtE: operator.ge,
            ast.Eq: operator.eq, ast.NotEq: operator.ne}
