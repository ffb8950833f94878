"""Dependency-free C99 code for one differentiator with its parameters baked in.

:func:`generate_c` turns a kernel scheme of :mod:`sihd.schemes` (sihd1,
sihd2, explicit_homogeneous, explicit_levant, high_gain, implicit_levant,
implicit_homogeneous) into a header/source pair::

    typedef struct { double x1, x2; int started; } PREFIX_state;
    void   PREFIX_init(PREFIX_state *s);                      /* like reset()          */
    void   PREFIX_init_at(PREFIX_state *s, double x1, double x2); /* reset(x1=, x2=)  */
    double PREFIX_step(PREFIX_state *s, double y);            /* like step(): returns x2 */

``PREFIX_step`` has the semantics of :meth:`sihd.base.Differentiator.step`:
the first sample after ``init`` starts the state at ``x1 = y, x2 = 0`` and is
then processed; afterwards the state holds ``x1`` (estimate of y) and ``x2``
(estimate of dy/dt, unit of y per second). The arithmetic mirrors the numba
step functions of :mod:`sihd.kernels.steps` operation by operation. The
constants (thresholds of the projectors (36)-(37), gains) are the object's
``consts`` printed with 17 significant digits, so in double precision the C
code reproduces Python to rounding. The unsaturated branches of SIHD-1/SIHD-2
use no power function (NOTES.md simplifications).

Differences from Python, by design for embedded use: a non-finite sample
(NaN or infinity) is treated as missing, as with ``nan_policy="predict"``
(``x1 += h*x2``), instead of raising; overflow of the state is not checked.
Only regular sampling at the baked-in period ``h``.
"""

from __future__ import annotations

import math
import re

__all__ = ["generate_c", "EXPORTABLE", "write_c"]

#: methods whose step can be exported, with their kernel scheme
EXPORTABLE = {
    "explicit_homogeneous": "explicit",
    "explicit_levant": "explicit",
    "high_gain": "explicit",
    "sihd1": "sihd1",
    "sihd2": "sihd2",
    "implicit_levant": "implicit_levant",
    "implicit_homogeneous": "implicit_homogeneous",
}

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


def _body(scheme: str, c: dict, single: bool) -> tuple[str, str]:
    """(helper functions, step body) in C for ``scheme`` with constants ``c``."""
    T = "float" if single else "double"
    L = lambda v: _lit(float(v), single)  # noqa: E731
    fabs = "fabsf" if single else "fabs"
    pw = "powf" if single else "pow"
    sq = "sqrtf" if single else "sqrt"
    hyp = "hypotf" if single else "hypot"
    # below these the squares of the implicit Levant root cannot overflow (as in steps.py)
    big1, big2 = ("1e150", "1e300") if not single else ("1e18f", "1e36f")
    cps = "copysignf" if single else "copysign"
    ex = "expf" if single else "exp"
    ex2 = "exp2f" if single else "exp2"
    lg2 = "log2f" if single else "log2"
    spow = (
        f"static {T} spow_({T} e, {T} a)\n{{\n"
        f"    /* [e]^a = |e|^a sign(e) as copysign(exp2(a*log2|e|), e); exactly 0 at e = 0 */\n"
        f"    {T} ae = {fabs}(e);\n"
        f"    if (ae == 0) return 0;\n"
        f"    return {cps}({ex2}(a * {lg2}(ae)), e);\n}}\n"
    )
    sign = f"static {T} sgn_({T} e)\n{{\n    return (e > 0) ? ({T})1 : ((e < 0) ? ({T})-1 : ({T})0);\n}}\n"
    h = L(c["h"])
    if scheme == "explicit":
        a = float(c["alpha"])
        if a == 1.0:
            body = (
                f"    {T} e = y - x1;\n"
                f"    {T} nx1 = x1 + {h} * x2 + {L(c['hg1'])} * e;\n"
                f"    {T} nx2 = x2 + {L(c['hg2'])} * e;\n"
            )
            return "", body
        corr2 = f"sgn_(e)" if float(c["alpha2m1"]) == 0.0 else f"spow_(e, {L(c['alpha2m1'])})"
        body = (
            f"    {T} e = y - x1;\n"
            f"    {T} nx1 = x1 + {h} * x2 + {L(c['hg1'])} * spow_(e, {L(a)});\n"
            f"    {T} nx2 = x2 + {L(c['hg2'])} * {corr2};\n"
        )
        return spow + (sign if float(c["alpha2m1"]) == 0.0 else ""), body
    if scheme == "sihd1":
        body = (
            f"    {T} e = y - x1;\n"
            f"    {T} ae = {fabs}(e);\n"
            f"    {T} nx1, nx2;\n"
            f"    if (ae < THR1) {{        /* e in SD (20): N1 unsaturated, E = 1 */\n"
            f"        nx2 = x2 + {L(c['q1'])} * spow_(e, {L(c['alpha'])});\n"
            f"        nx1 = (y - {L(c['theta1'])} * e) + {h} * nx2;\n"
            f"    }} else {{               /* N1 saturated, E = 0 */\n"
            f"        nx2 = x2;\n"
            f"        nx1 = x1 + {h} * nx2 + {L(c['hg1'])} * spow_(e, {L(c['alpha'])});\n"
            f"    }}\n"
        )
        return spow, body
    if scheme == "sihd2":
        body = (
            f"    {T} e = y - x1;\n"
            f"    {T} ae = {fabs}(e);\n"
            f"    {T} nx1, nx2;\n"
            f"    if (ae < THR1) {{        /* e in SD (20): N1 unsaturated, E = 1 */\n"
            f"        if (ae < THR2) {{    /* N2 unsaturated: linear observer, no pow */\n"
            f"            nx2 = x2 + {L(c['k2'])} * e;\n"
            f"        }} else {{\n"
            f"            nx2 = x2 + {L(c['hg2'])} * spow_(e, {L(c['alpha2m1'])});\n"
            f"        }}\n"
            f"        nx1 = (y - {L(c['theta1'])} * e) + {h} * nx2;\n"
            f"    }} else {{               /* N1 saturated, E = 0 */\n"
            f"        nx2 = x2;\n"
            f"        nx1 = x1 + {h} * nx2 + {L(c['hg1'])} * spow_(e, {L(c['alpha'])});\n"
            f"    }}\n"
        )
        return spow, body
    if scheme == "implicit_levant":
        hl1 = L(c["hg1"])
        body = (
            f"    {T} b = y - x1 - {h} * x2;\n"
            f"    {T} nx1, nx2;\n"
            f"    if ({fabs}(b) <= {L(c['h2g2'])}) {{   /* dead zone */\n"
            f"        nx1 = y;\n"
            f"        nx2 = (y - x1) / {h};\n"
            f"    }} else {{\n"
            f"        {T} s = (b > 0) ? ({T})1 : ({T})-1;\n"
            f"        {T} cc = {fabs}(b) - {L(c['h2g2'])};\n"
            f"        {T} root = ({hl1} < {big1} && cc < {big2}) ? {sq}({hl1} * {hl1} + ({T})4 * cc)\n"
            f"                                         : {hyp}({hl1}, ({T})2 * {sq}(cc));\n"
            f"        {T} rho = ({T})2 * cc / ({hl1} + root);\n"
            f"        nx2 = x2 + {L(c['hg2'])} * s;\n"
            f"        nx1 = x1 + {h} * nx2 + {hl1} * s * rho;\n"
            f"    }}\n"
        )
        return "", body
    if scheme == "implicit_homogeneous":
        eps = "2.3e-16" if not single else "1.2e-7f"
        tiny = "2.2250738585072014e-308" if not single else "1.17549435e-38f"  # DBL_MIN, FLT_MIN
        narrow = "1e-12" if not single else "1e-5f"
        root = (
            f"static {T} root_({T} bb)\n{{\n"
            f"    /* unique root u in [0, bb] of u + hl1*u^a + h2l2*u^a2 = bb: Newton in log(u), bracketed */\n"
            f"    const {T} hl1 = {L(c['hg1'])}, h2l2 = {L(c['h2g2'])};\n"
            f"    const {T} a = {L(c['alpha'])}, a2 = {L(c['alpha2m1'])};\n"
            f"    {T} hi, lo, u, t;\n"
            f"    int it;\n"
            f"    if (bb <= 0) return 0;\n"
            f"    hi = bb;\n"
            f"    lo = bb / ({T})3;\n"
            f"    if (hl1 > 0) {{\n"
            f"        t = {pw}(bb / hl1, ({T})1 / a); if (t < hi) hi = t;\n"
            f"        t = {pw}(bb / (({T})3 * hl1), ({T})1 / a); if (t < lo) lo = t;\n"
            f"    }}\n"
            f"    if (h2l2 > 0) {{\n"
            f"        t = {pw}(bb / h2l2, ({T})1 / a2); if (t < hi) hi = t;\n"
            f"        t = {pw}(bb / (({T})3 * h2l2), ({T})1 / a2); if (t < lo) lo = t;\n"
            f"    }}\n"
            f"    /* the powers are rounded (error grows like 1/a2): widen hi to stay an upper bound */\n"
            f"    t = hi * (({T})1 + ({T})32 * {eps} / a2); hi = (t < bb) ? t : bb;\n"
            f"    if (hi <= 0) return 0;   /* the root is below the smallest number */\n"
            f"    u = hi;\n"
            f"    for (it = 0; it < 100; ++it) {{\n"
            f"        {T} ua = {pw}(u, a), ua2 = {pw}(u, a2), f, g, un;\n"
            f"        f = u + hl1 * ua + h2l2 * ua2 - bb;\n"
            f"        if (f == 0) return u;\n"
            f"        if (f > 0) hi = u; else lo = u;\n"
            f"        if (hi - lo <= {eps} * hi) break;\n"
            f"        g = u + hl1 * a * ua + h2l2 * a2 * ua2;   /* u f'(u) */\n"
            f"        un = u * {ex}(-f / g);\n"
            f"        if (!(lo < un && un < hi)) {{\n"
            f"            if (hi - lo <= {narrow} * hi) return u;   /* f is at its rounding level */\n"
            f"            un = (lo > 0) ? lo * {sq}(hi / lo) : ({T})0.5 * hi;\n"
            f"        }}\n"
            f"        if ({fabs}(un - u) <= {eps} * u) return un;\n"
            f"        u = un;\n"
            f"    }}\n"
            f"    return u;\n}}\n"
        )
        body = (
            f"    {T} b = y - x1 - {h} * x2;\n"
            f"    {T} nx1, nx2;\n"
            f"    if (b == 0) {{\n"
            f"        nx1 = y;\n"
            f"        nx2 = x2;\n"
            f"    }} else {{\n"
            f"        {T} s = (b > 0) ? ({T})1 : ({T})-1;\n"
            f"        {T} bb = {fabs}(b);\n"
            f"        {T} u = root_(bb);\n"
            f"        if (u >= {tiny}) {{\n"
            f"            nx2 = x2 + {L(c['hg2'])} * s * {pw}(u, {L(c['alpha2m1'])});\n"
            f"        }} else {{   /* u below the normal numbers: the x2 term from the equation */\n"
            f"            {T} t2 = bb - u - {L(c['hg1'])} * {pw}(u, {L(c['alpha'])});\n"
            f"            nx2 = x2 + s * ((t2 > 0) ? t2 : ({T})0) / {h};\n"
            f"        }}\n"
            f"        nx1 = y - s * u;\n"
            f"    }}\n"
        )
        return root, body
    raise ValueError(f"unknown scheme {scheme!r}")  # pragma: no cover


def generate_c(diff, *, prefix: str | None = None, single: bool = False,
               header_name: str | None = None, comment: str = "") -> tuple[str, str]:
    """C99 header and source for the differentiator object ``diff``.

    Parameters
    ----------
    diff : sihd.base.Differentiator
        An instance of one of :data:`EXPORTABLE`'s methods; its parameters and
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
    if method not in EXPORTABLE or not hasattr(diff, "consts"):
        raise ValueError(f"method {method!r} cannot be exported to C; exportable: {sorted(EXPORTABLE)}")
    prefix = prefix or f"sihd_{method}"
    if not _IDENT.match(prefix):
        raise ValueError(f"prefix={prefix!r} is not a C identifier")
    header_name = header_name or prefix + ".h"
    c = diff.consts
    T = "float" if single else "double"
    scheme = EXPORTABLE[method]
    helpers, body = _body(scheme, c, single)
    guard = re.sub(r"[^A-Z0-9_]", "_", prefix.upper()) + "_H_INCLUDED"
    params = ", ".join(f"{k}={v!r}" for k, v in diff.params.items())
    lead = (
        f"/* {prefix}: {type(diff).__name__}({params})\n"
        f" * generated by sihd (sihd export-c); C99, {T} arithmetic, no dependencies beyond <math.h>.\n"
        + "".join(f" * {ln}\n" for ln in comment.splitlines() if ln)
        + " */\n"
    )
    header = (
        lead
        + f"#ifndef {guard}\n#define {guard}\n\n"
        + "#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n"
        + f"/* sampling period the constants were computed for, in seconds */\n"
        + f"#define {prefix.upper()}_PERIOD {_lit(float(c['h']), single)}\n\n"
        + f"typedef struct {{\n    {T} x1;      /* estimate of the signal */\n"
        + f"    {T} x2;      /* estimate of its derivative (unit of y per second) */\n"
        + f"    int started; /* 0 until the first sample */\n}} {prefix}_state;\n\n"
        + f"/* Start a new stream: the next sample sets x1 = y, x2 = 0 (like reset()). */\n"
        + f"void {prefix}_init({prefix}_state *s);\n\n"
        + f"/* Start a new stream from the given estimates (like reset(x1=, x2=)). */\n"
        + f"void {prefix}_init_at({prefix}_state *s, {T} x1, {T} x2);\n\n"
        + f"/* Use one sample y taken {_lit(float(c['h']), False)} s after the previous one;\n"
        + f" * returns the new derivative estimate x2 (s->x1 holds the signal estimate).\n"
        + f" * A NaN or infinite y is treated as missing: x1 += h*x2. */\n"
        + f"{T} {prefix}_step({prefix}_state *s, {T} y);\n\n"
        + "#ifdef __cplusplus\n}\n#endif\n\n"
        + f"#endif /* {guard} */\n"
    )
    thr = ""
    if scheme in ("sihd1", "sihd2"):
        thr += f"/* |e1| below THR1: projector N1 unsaturated, e1 in SD (20), (36) */\n"
        thr += f"#define THR1 {_lit(float(c['thr1']), single)}\n"
        if scheme == "sihd2":
            thr += f"/* |e1| below THR2: projector N2 unsaturated, (37) */\n"
            thr += f"#define THR2 {_lit(float(c['thr2']), single)}\n"
    source = (
        lead
        + f"#include <math.h>\n#include \"{header_name}\"\n\n"
        + thr + ("\n" if thr else "")
        + (helpers + "\n" if helpers else "")
        + f"void {prefix}_init({prefix}_state *s)\n{{\n    s->x1 = 0;\n    s->x2 = 0;\n    s->started = 0;\n}}\n\n"
        + f"void {prefix}_init_at({prefix}_state *s, {T} x1, {T} x2)\n{{\n"
        + f"    s->x1 = x1;\n    s->x2 = x2;\n    s->started = 1;\n}}\n\n"
        + f"{T} {prefix}_step({prefix}_state *s, {T} y)\n{{\n"
        + f"    {T} x1, x2;\n"
        + f"    if (!isfinite(y)) {{          /* missing sample: predict */\n"
        + f"        if (s->started) s->x1 = s->x1 + {_lit(float(c['h']), single)} * s->x2;\n"
        + f"        return s->x2;\n    }}\n"
        + f"    if (!s->started) {{\n        s->x1 = y;\n        s->x2 = 0;\n        s->started = 1;\n    }}\n"
        + f"    x1 = s->x1;\n    x2 = s->x2;\n"
        + f"    {{\n" + "".join("    " + ln + "\n" for ln in body.rstrip("\n").split("\n"))
        + f"        s->x1 = nx1;\n        s->x2 = nx2;\n    }}\n"
        + f"    return s->x2;\n}}\n"
    )
    return header, source


def write_c(diff, directory, *, prefix: str | None = None, single: bool = False, force: bool = False,
            comment: str = "") -> tuple[str, str]:
    """Write ``PREFIX.h`` and ``PREFIX.c`` into ``directory`` (created if absent), atomically.

    Returns the two paths. Neither file is written if either exists and
    ``force`` is False (:class:`sihd.errors.OutputExistsError`).
    """
    import os

    from .errors import OutputExistsError
    from .io import atomic_write_text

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
