"""Dependency-free C99 code for one differentiator with its parameters baked in.

:func:`generate_c` turns a differentiator into a header/source pair. It covers
every method whose class declares C support (``c_export = True`` with a
``c_step``): the kernel schemes of :mod:`sihd.schemes`, the paper's, SIHD-n
of every order and Levant's among them. :data:`EXPORTABLE` is derived from
the classes, and :func:`exportable` lists its names::

    python -c "import sihd.export_c as e; print(e.exportable())"

For a method with K estimates (K = 2 for the paper's schemes, n for SIHD-n
and Levant's) the pair declares::

    typedef struct { double x1, ..., xK; /* internal states */ int started; } PREFIX_state;
    void   PREFIX_init(PREFIX_state *s);                           /* like reset()            */
    void   PREFIX_init_at(PREFIX_state *s, double x1, ..., double xK); /* reset(x1, ..., xK) */
    double PREFIX_step(PREFIX_state *s, double y);                 /* like step(): returns x2  */

``PREFIX_step`` has the semantics of :meth:`sihd.base.Differentiator.step`:
the first sample after ``init`` starts the state at ``x1 = y``, the
derivatives 0, and is then processed; afterwards the state holds ``x1``
(estimate of y), ``x2`` (estimate of dy/dt, unit of y per second) and, for
K > 2, the higher derivatives ``x3 .. xK`` (unit of y per s^(q-1)); the
filter states of Levant's filtering differentiator follow as internal
states. The step's body comes from the method's class (``c_step``, written
with a :class:`CTarget`) and mirrors its numba step function of
:mod:`sihd.kernels` operation by operation. The constants (thresholds of the
projectors, gains) are the object's ``consts`` printed with 17 significant
digits, so in double precision the C code reproduces Python to rounding. The
unsaturated branches of SIHD-1/SIHD-2 use no power function (the exact
simplifications of docs/core.md).

Differences from Python, by design for embedded use: a non-finite sample
(NaN or infinity) is treated as missing, as with ``nan_policy="predict"``
(the state advanced by the method's model, ``x1 += h*x2`` for two
estimates), instead of raising; overflow of the state is not checked. Only
regular sampling at the baked-in period ``h``.
"""

from __future__ import annotations

import math
import os
import re
from .errors import OutputExistsError
from .io import atomic_write_text
from .methods import RegistryView

__all__ = ["generate_c", "EXPORTABLE", "exportable", "write_c", "CTarget"]


#: the methods whose step can be exported (derived from the classes' ``c_export``)
EXPORTABLE = RegistryView(lambda cls: cls, keep=lambda cls: cls.c_export)


def exportable() -> list[str]:
    """The names of the methods that export to C, sorted."""
    return sorted(EXPORTABLE)

_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _lit(v: float, single: bool) -> str:
    """A C literal for ``v`` with 17 significant digits (``f`` suffix in float)."""
    if math.isinf(v):
        return ("HUGE_VALF" if single else "HUGE_VAL") if v > 0 else ("(-HUGE_VALF)" if single else "(-HUGE_VAL)")
    if math.isnan(v):  # pragma: no cover - consts are never NaN
        raise ValueError("cannot export a NaN constant")
    if single and abs(v) > 3.4028234663852886e38:  # rounds to +-inf in float, as the conversion would
        return "HUGE_VALF" if v > 0 else "(-HUGE_VALF)"
    s = f"{v:.17g}"
    if not any(ch in s for ch in ".en"):
        s += ".0"
    if single:
        s += "f"
    return "(" + s + ")" if s.startswith("-") else s


def _what(q: int) -> str:
    if q == 0:
        return "the signal"
    if q == 1:
        return "its derivative (unit of y per second)"
    return f"its derivative of order {q}"


class CTarget:
    """What a method's C step is written with: the arithmetic type and its functions.

    A method class that exports to C (``c_export = True``) implements
    ``c_step(self, c)`` and returns ``(helpers, body)``: C text of helper
    functions (or ``""``) and the body of the step, which reads ``y`` and the
    estimates ``x1``, ``x2``, ... (``n_estimates`` of them) and declares and
    sets ``nx1``, ``nx2``, ..., with its constants written by :meth:`lit`.
    It may also give ``c_predict(self, c)`` (the body of a missing sample,
    without ``y``; default ``x1 + h*x2``) and ``c_init_at(self, c)`` (the
    state from the arguments of ``init_at``; default: as given).

    Attributes
    ----------
    single : bool
        ``float`` arithmetic instead of ``double``.
    T : str
        The C type, ``"float"`` or ``"double"``.
    fabs, pow, sqrt, hypot, copysign, exp, exp2, log2 : str
        The <math.h> functions of that type.
    """

    def __init__(self, single: bool):
        self.single = single
        self.T = "float" if single else "double"
        suffix = "f" if single else ""
        for name in ("fabs", "pow", "sqrt", "hypot", "copysign", "exp", "exp2", "log2"):
            setattr(self, name, name + suffix)

    def lit(self, v) -> str:
        """A C literal for the number ``v`` (17 significant digits; ``f`` suffix in float)."""
        return _lit(float(v), self.single)

    def spow(self) -> str:
        """The helper ``spow_(e, a)``: ``[e]^a`` as the kernels compute it (:mod:`sihd.kernels.power`)."""
        T = self.T
        return (
            f"static {T} spow_({T} e, {T} a)\n{{\n"
            f"    /* [e]^a = |e|^a sign(e) as copysign(exp2(a*log2|e|), e); exactly 0 at e = 0 */\n"
            f"    {T} ae = {self.fabs}(e);\n"
            f"    if (ae == 0) return 0;\n"
            f"    return {self.copysign}({self.exp2}(a * {self.log2}(ae)), e);\n}}\n"
        )

    def sign(self) -> str:
        """The helper ``sgn_(e)``: -1, 0 or 1."""
        T = self.T
        return f"static {T} sgn_({T} e)\n{{\n    return (e > 0) ? ({T})1 : ((e < 0) ? ({T})-1 : ({T})0);\n}}\n"


def generate_c(diff, *, prefix: str | None = None, single: bool = False,
               header_name: str | None = None, comment: str = "") -> tuple[str, str]:
    """C99 header and source for the differentiator object ``diff``.

    Parameters
    ----------
    diff : sihd.base.Differentiator
        An instance of a method of :data:`EXPORTABLE`; its parameters and
        period ``h`` (s) are baked in.
    prefix : str, optional
        C identifier prefix (default ``"sihd_" + method``).
    single : bool
        Generate ``float`` arithmetic (``--float``) instead of ``double``.
    header_name : str, optional
        File name the source includes (default ``prefix + ".h"``).
    comment : str
        Extra line(s) for the files' leading comment.

    Returns
    -------
    header, source : str

    Raises
    ------
    ValueError
        The method cannot be exported or ``prefix`` is not a C identifier.
    """
    method = getattr(diff, "method", None)
    if not getattr(diff, "c_export", False):
        raise ValueError(f"method {method!r} cannot be exported to C; exportable: {sorted(exportable())}")
    prefix = prefix or f"sihd_{method}"
    if not _IDENT.match(prefix):
        raise ValueError(f"prefix={prefix!r} is not a C identifier")
    header_name = header_name or prefix + ".h"
    c = diff.consts
    T = "float" if single else "double"
    helpers, body = diff.c_step(CTarget(single))
    guard = re.sub(r"[^A-Z0-9_]", "_", prefix.upper()) + "_H_INCLUDED"
    params = ", ".join(f"{k}={v!r}" for k, v in diff.params.items())
    lead = (
        f"/* {prefix}: {type(diff).__name__}({params})\n"
        f" * generated by sihd (sihd export-c); C99, {T} arithmetic, no dependencies beyond <math.h>.\n"
        + "".join(f" * {ln}\n" for ln in comment.splitlines() if ln)
        + " */\n"
    )
    K = diff.n_estimates
    est = [f"x{q}" for q in range(1, K + 1)]
    extra = list(diff.c_extra_state()) if hasattr(diff, "c_extra_state") else []  # internal states beyond them
    xs = est + extra
    fields = "".join(
        f"    {T} {x};{' ' * max(1, 6 - len(x))}/* estimate of {_what(q)} */\n" for q, x in enumerate(est))
    fields += "".join(f"    {T} {x};{' ' * max(1, 6 - len(x))}/* internal state */\n" for x in extra)
    args = ", ".join(f"{T} {x}" for x in est)
    predict = diff.c_predict(CTarget(single)) if hasattr(diff, "c_predict") else (
        f"    {T} nx1 = x1 + {_lit(float(c['h']), single)} * x2;\n    {T} nx2 = x2;\n")
    init_at = diff.c_init_at(CTarget(single)) if hasattr(diff, "c_init_at") else \
        "".join(f"    s->{x} = {x};\n" for x in est) + "".join(f"    s->{x} = 0;\n" for x in extra)
    load = "".join(f"    {x} = s->{x};\n" for x in xs)
    store = "".join(f"        s->{x} = n{x};\n" for x in xs)
    header = (
        lead
        + f"#ifndef {guard}\n#define {guard}\n\n"
        + "#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n"
        + "/* sampling period the constants were computed for, in seconds */\n"
        + f"#define {prefix.upper()}_PERIOD {_lit(float(c['h']), single)}\n\n"
        + "typedef struct {\n" + fields
        + f"    int started; /* 0 until the first sample */\n}} {prefix}_state;\n\n"
        + "/* Start a new stream: the next sample sets x1 = y, the derivatives 0 (like reset()). */\n"
        + f"void {prefix}_init({prefix}_state *s);\n\n"
        + f"/* Start a new stream from the given estimates (like reset({', '.join(x + '=' for x in est)})). */\n"
        + f"void {prefix}_init_at({prefix}_state *s, {args});\n\n"
        + f"/* Use one sample y taken {_lit(float(c['h']), False)} s after the previous one;\n"
        + " * returns the new derivative estimate x2 (s->x1 holds the signal estimate).\n"
        + " * A NaN or infinite y is treated as missing: the estimate is advanced by the model. */\n"
        + f"{T} {prefix}_step({prefix}_state *s, {T} y);\n\n"
        + "#ifdef __cplusplus\n}\n#endif\n\n"
        + f"#endif /* {guard} */\n"
    )
    indent = lambda text: "".join("    " + ln + "\n" for ln in text.rstrip("\n").split("\n"))  # noqa: E731
    source = (
        lead
        + f"#include <math.h>\n#include \"{header_name}\"\n\n"
        + (helpers + "\n" if helpers else "")
        + f"void {prefix}_init({prefix}_state *s)\n{{\n" + "".join(f"    s->{x} = 0;\n" for x in xs)
        + "    s->started = 0;\n}\n\n"
        + f"void {prefix}_init_at({prefix}_state *s, {args})\n{{\n" + init_at + "    s->started = 1;\n}\n\n"
        + f"{T} {prefix}_step({prefix}_state *s, {T} y)\n{{\n"
        + f"    {T} {', '.join(xs)};\n"
        + "    if (!isfinite(y)) {          /* missing sample: predict */\n"
        + "        if (s->started) {\n"
        + indent(load) + "            {\n" + indent(indent(indent(predict)))
        + indent(store) + "            }\n"
        + "        }\n        return s->x2;\n    }\n"
        + "    if (!s->started) {\n        s->x1 = y;\n" + "".join(f"        s->{x} = 0;\n" for x in xs[1:])
        + "        s->started = 1;\n    }\n"
        + load
        + "    {\n" + indent(body) + store + "    }\n"
        + "    return s->x2;\n}\n"
    )
    return header, source


def write_c(diff, directory, *, prefix: str | None = None, single: bool = False, force: bool = False,
            comment: str = "") -> tuple[str, str]:
    """Write ``PREFIX.h`` and ``PREFIX.c`` into ``directory`` (created if absent), atomically.

    Returns the two paths. Neither file is written if either exists and
    ``force`` is False (:class:`sihd.errors.OutputExistsError`).
    """
    prefix = prefix or f"sihd_{getattr(diff, 'method', '')}"
    header, source = generate_c(diff, prefix=prefix, single=single, comment=comment)
    directory = os.fspath(directory)
    if os.path.exists(directory) and not os.path.isdir(directory):
        raise OutputExistsError(f"{directory}: exists and is not a directory")
    hpath = os.path.join(directory, prefix + ".h")
    cpath = os.path.join(directory, prefix + ".c")
    if not force:
        for p in (hpath, cpath):
            if os.path.lexists(p):
                raise OutputExistsError(f"{p}: already exists (use --force to replace it)")
    os.makedirs(directory, exist_ok=True)
    atomic_write_text(hpath, header, force=force)
    atomic_write_text(cpath, source, force=force)
    return hpath, cpath
