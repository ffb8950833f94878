"""Dependency-free C99 code for one differentiator with its parameters baked in.

:func:`generate_c` turns a differentiator into a header/source pair. It covers
every kernel method whose class declares C support (``c_export = True``): the
paper's schemes, the linear observer, SIHD-n of every order, Levant's, and
the trackers (the backward difference, the zero differentiator, the
alpha-beta filter and the constant-acceleration Kalman filter).
:data:`EXPORTABLE` is derived from the classes, and :func:`exportable` lists
its names::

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
states (the C state is the part of the kernel's state that the step and the
prediction read). The step and the prediction over a missing sample are
emitted from the kernel's own functions of :mod:`sihd.kernels`, the source
``step()`` is specialized from (:mod:`sihd.kernels.c99`): the same operations
in the same order, so with the constants (thresholds of the projectors,
gains) printed with 17 significant digits, the C code compiled without
floating-point contraction (``-ffp-contract=off``; no fast-math) gives in
double precision the same bits as ``step()``. Only a step the emitter cannot
translate is written by hand in its class (``c_step``, with a
:class:`CTarget`): the implicit homogeneous scheme, whose root is found by
Newton iterations (a loop). The unsaturated branches of SIHD-1/SIHD-2 use
no power function (the exact simplifications of docs/core.md).

Differences from Python, by design for embedded use: a non-finite sample
(NaN or infinity) is treated as missing, as with ``nan_policy="predict"``
(the state advanced by the kernel's prediction, ``x1 += h*x2`` for the
paper's schemes), instead of raising; overflow of the state is not checked.

By default the samples are regular, at the baked-in period ``h``. With
``timestamps=True`` (``sihd export-c --timestamps``; every kernel method that
takes timestamps, but for the implicit homogeneous scheme, whose step is
written by hand) each sample comes with its time::

    double PREFIX_step_at(PREFIX_state *s, double y, double t);  /* like process(y, t) */

and each step uses its own period, the time since the previous sample (the
first one after ``init`` or ``init_at`` the nominal ``h``, as in Python).
The state then holds the parameters and the constants of the current
period; ``PREFIX_consts`` recomputes them when the period changes, emitted
from the kernel's consts function (:class:`sihd.kernels.c99.ConstsC`), and
a kernel whose state predicts the next sample (SIHD-1/2, the explicit
schemes) first moves that prediction to the new horizon with its own
``move``. In double the output equals ``process(y, t)`` bit for bit. Times
are doubles also with ``--float``, and the constants are computed in double
and rounded to float once per period. A sample whose time is not after the
previous one (or not finite) is ignored, where Python raises.

An object with ``band=`` (a send-on-delta sensor's stream) is exported with
it: the state gains ``sent``, the last sample received, and a missing sample
follows the rule of ``band=`` (the step's own prediction of the sample
predicted over while strictly inside ``(sent - band, sent + band)``, else
clipped to it and stepped on), the same operations as
:mod:`sihd.kernels.loops` runs.
"""

from __future__ import annotations

import os
import re

from . import kernels as K
from .errors import OutputExistsError
from .io import atomic_write_text
from .kernels.c99 import CannotEmit, ConstsC, KernelC, helper as c99_helper, literal
from .methods import RegistryView

__all__ = ["generate_c", "EXPORTABLE", "exportable", "write_c", "CTarget"]


#: the methods whose step can be exported (derived from the classes' ``c_export``)
EXPORTABLE = RegistryView(lambda cls: cls, keep=lambda cls: cls.c_export)


def exportable() -> list[str]:
    """The names of the methods that export to C, sorted."""
    return sorted(EXPORTABLE)

_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _what(q: int) -> str:
    if q == 0:
        return "the signal"
    if q == 1:
        return "its derivative (unit of y per second)"
    return f"its derivative of order {q}"


class CTarget:
    """What a hand-written C step is written with: the arithmetic type and its functions.

    Only a step that :mod:`sihd.kernels.c99` cannot emit is written by hand:
    its class implements ``c_step(self, c)`` and returns ``(helpers, body)``,
    C text of helper functions (or ``""``) and the body of the step, which
    reads ``y`` and the estimates ``x1``, ``x2``, ... (``n_estimates`` of
    them) and declares and sets ``nx1``, ``nx2``, ..., with its constants
    written by :meth:`lit`.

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
        return literal(v, self.single)


def _init_at(diff, fields: dict, single: bool) -> str:
    """The statements of ``init_at``: the state from the given estimates ``x1``, ``x2``, ...

    ``s = M x`` with ``M = diff.start_matrix()`` (the map :meth:`~sihd.base.Differentiator.reset`
    applies), row by row: the diagonal term first, then the others in order, zero terms left
    out, the sums and the order of :func:`sihd.schemes.design.apply_start_matrix`, which
    :meth:`reset` evaluates; without a matrix, the estimates as given and the internal states 0.
    """
    K_est = diff.n_estimates
    M = diff.start_matrix()
    lines = ""
    for i, x in fields.items():
        if M is None:
            lines += f"    s->{x} = {x if i < K_est else 0};\n"
            continue
        order = ([i] if i < K_est else []) + [j for j in range(K_est) if j != i]
        terms = [f"x{j + 1}" if M[i, j] == 1.0 else f"{literal(float(M[i, j]), single)} * x{j + 1}"
                 for j in order if M[i, j] != 0.0]
        lines += f"    s->{x} = {' + '.join(terms) if terms else 0};\n"
    if M is not None:
        lines += "".join(f"    (void)x{j + 1}; /* not used by this method's start */\n"
                         for j in range(K_est) if not M[:, j].any())
    return lines


def _functions(diff, prefix: str, single: bool, timed: bool = False):
    """``(helpers, advance, predict, fields)``: the C of the step and of a missing sample.

    The step and the prediction are emitted from the kernel's functions
    (:class:`sihd.kernels.c99.KernelC`), unless the class writes its step by
    hand (``c_step``). The state kept in C is the part of the kernel's state
    that the step or the prediction reads, the estimates first: ``fields``
    maps its indices to the names ``x1``, ``x2``, ...

    With ``timed``, the steps read the constants of the current period from
    the state (``s->c[i]``), ``PREFIX_consts`` computes them from the
    kernel's consts function (:class:`sihd.kernels.c99.ConstsC`) and, for a
    kernel whose state predicts the next sample, ``PREFIX_move`` is emitted
    from its ``move``; they close ``helpers``, which the source puts before the step.
    """
    spec = diff.kernel
    # the kernel's constants at the nominal period, in the kernel's order, or (timed) their number
    consts = spec.nconst if timed else diff._c
    T = "float" if single else "double"
    K_est = diff.n_estimates
    hand = type(diff).c_step
    if timed and hand is not None:
        raise CannotEmit(f"method {diff.method!r}: its C step is written by hand with the constants of one "
                         "period, so it cannot be exported with timestamps; export it without them")
    predict = KernelC(spec.predict, consts, spec.width)
    step = None if hand is not None else KernelC(spec.step, consts, spec.width)
    move = KernelC(spec.move, consts, spec.width) if timed and spec.prior else None
    live = set(range(K_est))
    while True:  # what is read to compute what is kept, until nothing is added
        more = live | predict.reads(live) | (step.reads(live) if step is not None else set())
        if move is not None:
            more |= move.reads(live)
        if more == live:
            break
        live = more
    fields = {j: f"x{j + 1}" for j in sorted(live)}
    text_p, helpers = predict.emit(fields, single)
    timing = ""
    if timed:
        cc = ConstsC(spec.consts, spec.code, diff._p, spec.nconst)
        timing = (f"/* the constants of a period (s), emitted from {spec.consts.py_func.__name__} (sihd.kernels)"
                  + (", in double */\n" if single else " */\n") + cc.function(f"{prefix}_consts", single) + "\n")
        if move is not None:
            text_m, more = move.emit(fields, single)
            helpers = helpers | more
            timing += (f"/* the state's prediction of the next sample moved to a horizon longer by dh (s),\n"
                       f" * emitted from {move.name} (sihd.kernels) */\n"
                       f"static void {prefix}_move({prefix}_state *s, {T} dh)\n{{\n" + text_m + "}\n\n")
    head = f"static void {prefix}_advance({prefix}_state *s, {T} y)\n{{\n"
    if step is not None:
        text_s, more = step.emit(fields, single)
        helpers = helpers | more
        advance = f"/* the step, emitted from {step.name} (sihd.kernels) */\n" + head + text_s + "}\n"
        extra = ""
    else:
        if set(fields) != set(range(K_est)):  # pragma: no cover - a hand-written step keeps the estimates only
            raise ValueError(f"{diff.method}: a hand-written C step keeps the estimates x1..x{K_est} only")
        extra, body = hand(diff, CTarget(single))
        est = [fields[j] for j in range(K_est)]
        advance = (f"/* the step, written by hand ({type(diff).__name__}.c_step) */\n" + head
                   + "".join(f"    {T} {x} = s->{x};\n" for x in est) + "    {\n"
                   + "".join("    " + ln + "\n" for ln in body.rstrip("\n").split("\n"))
                   + "".join(f"        s->{x} = n{x};\n" for x in est) + "    }\n}\n")
    pred = (f"/* a missing sample, emitted from {predict.name} (sihd.kernels) */\n"
            f"static void {prefix}_predict({prefix}_state *s)\n{{\n" + text_p + "}\n")
    helpers = "".join(c99_helper(h, single) + "\n" for h in sorted(helpers)) + (extra + "\n" if extra else "")
    return helpers + timing, advance, pred, fields


def generate_c(diff, *, prefix: str | None = None, single: bool = False,
               header_name: str | None = None, comment: str = "", timestamps: bool = False) -> tuple[str, str]:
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
    timestamps : bool
        Each sample comes with its time (``PREFIX_step_at(s, y, t)``, the
        module notes) and every step uses its own period, as
        ``process(y, t)`` does, instead of ``PREFIX_step(s, y)`` at the
        period ``h``.

    Returns
    -------
    header, source : str

    Raises
    ------
    ValueError
        The method cannot be exported, it starts from the start-up fit
        (``init="fit"``, which the C code does not have), ``prefix`` is
        not a C identifier, or ``timestamps`` for a method that needs
        regular sampling.
    sihd.kernels.c99.CannotEmit
        (a ValueError) The kernel's step uses a construct that has no C
        translation, and its class writes none by hand (with
        ``timestamps``: or its constants cannot be computed in C, or its
        step is written by hand).
    """
    method = getattr(diff, "method", None)
    if not getattr(diff, "c_export", False):
        raise ValueError(f"method {method!r} cannot be exported to C; exportable: {sorted(exportable())}")
    if getattr(diff, "init", "first") != "first":
        raise ValueError(f"init={diff.init!r} cannot be exported to C: the C code starts from the first sample "
                         "(PREFIX_init) or from given estimates (PREFIX_init_at); export the method without "
                         "init/init_samples")
    if timestamps and not diff.supports_irregular:
        raise ValueError(f"method {method!r} needs regular sampling, so it cannot be exported with timestamps; "
                         "export it without them")
    prefix = prefix or f"sihd_{method}"
    if not _IDENT.match(prefix):
        raise ValueError(f"prefix={prefix!r} is not a C identifier")
    header_name = header_name or prefix + ".h"
    h = float(diff.h)
    T = "float" if single else "double"
    helpers, advance, predict, fields = _functions(diff, prefix, single, timestamps)
    guard = re.sub(r"[^A-Z0-9_]", "_", prefix.upper()) + "_H_INCLUDED"
    band = getattr(diff, "band", None)
    prior = diff.kernel.prior
    params = ", ".join(f"{k}={v!r}" for k, v in diff.params.items())
    if band is not None:
        params += f", nan_policy='predict', band={band!r}"
    lead = (
        f"/* {prefix}: {type(diff).__name__}({params})\n"
        f" * generated by sihd (sihd export-c); C99, {T} arithmetic, no dependencies beyond <math.h>.\n"
        + "".join(f" * {ln}\n" for ln in comment.splitlines() if ln)
        + " */\n"
    )
    K_est = diff.n_estimates
    est = [fields[j] for j in range(K_est)]
    xs = list(fields.values())
    extra = xs[K_est:]  # internal states beyond the estimates
    fields_c = "".join(
        f"    {T} {x};{' ' * max(1, 6 - len(x))}/* estimate of {_what(q)} */\n" for q, x in enumerate(est))
    fields_c += "".join(f"    {T} {x};{' ' * max(1, 6 - len(x))}/* internal state */\n" for x in extra)
    if band is not None:
        fields_c += f"    {T} sent;  /* the last sample received (the band's centre) */\n"
    P = f"{prefix.upper()}_PERIOD"
    if timestamps:
        npar, nconst = max(1, len(diff._p)), diff.kernel.nconst  # C has no array of length 0
        fields_c += (f"    double p[{npar}];  /* the parameters, read by the constants */\n"
                     f"    {T} c[{nconst}];  /* the constants of the period hc */\n"
                     "    double hc;     /* the period of the constants, s */\n"
                     + ("    double hp;     /* the period of the last step, s */\n" if prior else "")
                     + "    double t_last; /* the time of the last sample used, s */\n"
                     "    int clocked; /* 1 once t_last holds a time */\n")
    args = ", ".join(f"{T} {x}" for x in est)
    init_at = _init_at(diff, fields, single)
    if timestamps:
        use = (f"/* Use one sample y taken at time t (s, on a clock that increases): the step uses\n"
               " * its own period, t minus the time of the previous sample; the first sample after\n"
               f" * {prefix}_init or {prefix}_init_at steps over {P} (like process(y, t)).\n"
               " * A sample whose t is not after the previous one (or not finite) is ignored.\n"
               " * Returns the new derivative estimate x2 (s->x1 holds the signal estimate;\n"
               " * before the first finite sample after init both are 0).\n")
        api = f"{T} {prefix}_step_at({prefix}_state *s, {T} y, double t);\n\n"
    else:
        use = (f"/* Use one sample y taken {literal(h, False)} s after the previous one;\n"
               " * returns the new derivative estimate x2 (s->x1 holds the signal estimate).\n")
        api = f"{T} {prefix}_step({prefix}_state *s, {T} y);\n\n"
    use += (" * A NaN or infinite y is treated as missing: the estimate is advanced by the model. */\n"
            if band is None else
            " * A NaN or infinite y is a sample not sent because the signal stayed within\n"
            f" * {band!r} of the last one received (send-on-delta): the estimate is advanced by\n"
            " * the model while its prediction of the sample stays strictly inside that band, and\n"
            " * corrected toward the band's edge when it leaves it (like band=). */\n")
    header = (
        lead
        + f"#ifndef {guard}\n#define {guard}\n\n"
        + "#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n"
        + ("/* sampling period the constants were computed for, in seconds */\n" if not timestamps else
           "/* the nominal sampling period, in seconds: the period of a stream's first step */\n")
        + f"#define {P} {literal(h, single and not timestamps)}\n\n"
        + "typedef struct {\n" + fields_c
        + f"    int started; /* 0 until the first sample */\n}} {prefix}_state;\n\n"
        + "/* Start a new stream: the next sample sets x1 = y, the derivatives 0 (like reset()). */\n"
        + f"void {prefix}_init({prefix}_state *s);\n\n"
        + f"/* Start a new stream from the given estimates (like reset({', '.join(x + '=' for x in est)})). */\n"
        + f"void {prefix}_init_at({prefix}_state *s, {args});\n\n"
        + use + api
        + "#ifdef __cplusplus\n}\n#endif\n\n"
        + f"#endif /* {guard} */\n"
    )
    clock = ""
    if timestamps:
        clock = ("".join(f"    s->p[{i}] = {literal(float(v), False)};\n" for i, v in enumerate(diff._p))
                 + ("" if len(diff._p) else "    s->p[0] = 0;\n")
                 + f"    s->hc = {literal(h, False)};\n    {prefix}_consts(s->p, s->hc, s->c);\n"
                 + (f"    s->hp = {literal(h, False)};\n" if prior else "")
                 + "    s->t_last = 0;\n    s->clocked = 0;\n")
    start = ("        s->x1 = y;\n" + "".join(f"        s->{x} = 0;\n" for x in xs[1:])
             + ("" if band is None else "        s->sent = y;\n") + "        s->started = 1;\n")
    missing = (_missing(prefix) if band is None else
               _missing_in_band(prefix, T, literal(band, single), prior))
    if timestamps:
        step = (f"{T} {prefix}_step_at({prefix}_state *s, {T} y, double t)\n{{\n"
                f"    double hk = {literal(h, False)};\n"
                "    if (!s->started) {\n"
                "        if (!isfinite(y) || !isfinite(t)) {  /* no sample yet: nothing to start from */\n"
                "            return s->x2;\n        }\n" + start
                + "    } else if (s->clocked) {\n"
                "        double dt = t - s->t_last;\n"
                "        if (!(dt > 0) || !isfinite(dt)) {  /* not after the previous sample: ignored */\n"
                "            return s->x2;\n        }\n"
                "        hk = dt;\n"
                "    } else if (!isfinite(t)) {\n        return s->x2;\n    }\n"
                "    s->t_last = t;\n    s->clocked = 1;\n"
                f"    if (hk != s->hc) {{  /* the constants of this step's own period */\n"
                f"        {prefix}_consts(s->p, hk, s->c);\n        s->hc = hk;\n    }}\n"
                + (f"    if (hk != s->hp) {{  /* the prediction made for the last period, moved to this one */\n"
                   f"        {prefix}_move(s, ({T})(hk - s->hp));\n    }}\n    s->hp = hk;\n" if prior else "")
                + missing
                + f"    {prefix}_advance(s, y);\n"
                + ("" if band is None else "    s->sent = y;\n")
                + "    return s->x2;\n}\n")
    else:
        step = (f"{T} {prefix}_step({prefix}_state *s, {T} y)\n{{\n" + missing
                + "    if (!s->started) {\n" + start + "    }\n"
                + f"    {prefix}_advance(s, y);\n"
                + ("" if band is None else "    s->sent = y;\n")
                + "    return s->x2;\n}\n")
    source = (
        lead
        + f"#include <math.h>\n#include \"{header_name}\"\n\n"
        + helpers + advance + "\n" + predict + "\n"
        + f"void {prefix}_init({prefix}_state *s)\n{{\n" + "".join(f"    s->{x} = 0;\n" for x in xs)
        + ("" if band is None else "    s->sent = 0;\n")
        + clock + "    s->started = 0;\n}\n\n"
        + f"void {prefix}_init_at({prefix}_state *s, {args})\n{{\n" + init_at
        + ("" if band is None else "    s->sent = x1;\n")
        + clock + "    s->started = 1;\n}\n\n"
        + step
    )
    return header, source


def _missing(prefix: str) -> str:
    """The start of ``PREFIX_step``: a missing sample advances the estimate by the model."""
    return ("    if (!isfinite(y)) {          /* missing sample: predict */\n"
            f"        if (s->started) {{\n            {prefix}_predict(s);\n        }}\n"
            "        return s->x2;\n    }\n")


def _missing_in_band(prefix: str, T: str, band: str, prior: bool) -> str:
    """The start of ``PREFIX_step`` with a band: the operations of ``band=`` (sihd.kernels.loops._within).

    The step's own prediction ``z`` of the sample (``x1`` of a state that predicts the next
    sample, else ``x1`` after the prediction) is predicted over while strictly inside
    ``(sent - band, sent + band)``, else clipped to the band and stepped on, the clip
    ``min(max(z, lo), hi)`` as Python computes it.
    """
    z = ("        z = s->x1;\n" if prior else
         f"        {{\n            {prefix}_state p = *s;\n            {prefix}_predict(&p);\n"
         "            z = p.x1;\n        }\n")
    return ("    if (!isfinite(y)) {          /* not sent: the signal stayed within the band */\n"
            "        if (s->started) {\n"
            f"            {T} z, lo, hi;\n"
            + "".join("    " + ln + "\n" for ln in z.rstrip("\n").split("\n"))
            + f"            lo = s->sent - {band};\n            hi = s->sent + {band};\n"
            f"            if (lo < z && z < hi) {{\n                {prefix}_predict(s);\n            }} else {{\n"
            "                z = (lo > z) ? lo : z;\n                z = (hi < z) ? hi : z;\n"
            f"                {prefix}_advance(s, z);\n            }}\n"
            "        }\n        return s->x2;\n    }\n")


def write_c(diff, directory, *, prefix: str | None = None, single: bool = False, force: bool = False,
            comment: str = "", timestamps: bool = False) -> tuple[str, str]:
    """Write ``PREFIX.h`` and ``PREFIX.c`` of :func:`generate_c` into ``directory`` (created if absent), atomically.

    Returns the two paths. Neither file is written if either exists and
    ``force`` is False (:class:`sihd.errors.OutputExistsError`).
    """
    prefix = prefix or f"sihd_{getattr(diff, 'method', '')}"
    header, source = generate_c(diff, prefix=prefix, single=single, comment=comment, timestamps=timestamps)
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
