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

from numba.core.registry import CPUDispatcher

from .python import _body, _function_def, _single_expression

__all__ = ["CannotEmit", "KernelC", "MATH", "helper", "literal"]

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
    consts : sequence of float
        The constants ``c`` baked in (those of one sampling period).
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
        self.consts = [float(v) for v in consts]
        self.width = width
        fdef = _function_def(fn)
        self.args = [a.arg for a in fdef.args.args]
        if self.args not in (["c", "s", "y"], ["c", "s"]):
            raise CannotEmit(f"{self.name} takes ({', '.join(self.args)}), not (c, s, y) or (c, s)")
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
        if "y" in self.args and "y" not in self.used:
            lines.append("    (void)y;\n")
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
        if len(pairs) <= 1 or all(isinstance(v, _State) for _, v in pairs):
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
        if isinstance(e, (_State, _MinMax)):
            for a in getattr(e, "args", ()):
                self._real(a)
            return REAL
        if isinstance(e, ast.Constant):
            return BOOL if type(e.value) is bool else REAL
        if isinstance(e, ast.Name):
            if e.id == "y":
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
        if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and self.glb.get(f.value.id) is math:
            if f.attr in MATH:
                return _Math(f.attr, args)
            if f.attr in _MATH_TESTS:
                return _Math(_MATH_TESTS[f.attr], args)
            self.refuse(node, f"the function math.{f.attr}")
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


def _copy(node):
    """A deep copy of an expression (the nodes made here included)."""
    if isinstance(node, _State):
        return _State(node.index)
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
    if isinstance(e, _State):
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
