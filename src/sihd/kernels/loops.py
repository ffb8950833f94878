"""The loops that run a scheme's step over blocks, channels and candidate populations.

Plain floats and arrays in, arrays out; no validation, no allocation inside
the sample loops. The Python objects of :mod:`sihd.schemes` validate and call
these.

The loops are written once, below, and compiled for one scheme at a time by
:func:`make_kernels`: each is given the scheme's step, prediction, constants
and state layout (its :class:`~sihd.kernels.registry.Kernel` record) as global
names, so that it inlines the one step it runs. A loop that dispatched on the
scheme at every sample would run three to four times slower, and a loop that
inlined every scheme's step and kept one would take minutes to compile.
numba caches each specialisation on disk.

Compilation time is what the structure below is for. For the states of up
to :data:`CALLED_STEP_WIDTH` values the step and the prediction are compiled
once per scheme, as functions of their own, and the loops of one channel
(running, scoring, the sensitivity) call them: LLVM inlines each into its
caller, where inlining them in numba's IR would compile them again in every
loop (``tests/test_cachekey.py`` checks that no call is left). Longer steps,
which LLVM's inliner would leave as a call per sample, are inlined in
numba's IR. The function that handles one sample, ``_sample``, is inlined
(numba IR) into the per-channel loop; the loops over channels and records
call those compiled helpers instead of inlining them again. The four-channel
interleaved loop inlines its four steps in numba's IR, so that they are
scheduled together; it is made only for the two-state schemes, whose
recursions are latency bound (an n-state step has independent arithmetic of
its own to overlap).

State layout: ``state`` is (m, W), one row per channel; a loop carries it in
registers as a tuple of W floats (the schemes of the paper: (x1, x2)).
Estimates go to ``out`` (n, m, K):
``out[k, j, q]`` is the q-th estimate (the signal, its derivative, ...)
after sample ``k`` of channel ``j``.

Status codes (:mod:`sihd.kernels.sample`), returned with the index of the
offending sample: ``OK``, ``BAD_NAN`` (a NaN with ``nan_predict`` false),
``BAD_INF`` (an infinite sample), ``BAD_OVERFLOW`` (the state overflowed).
On any status other than ``OK`` the state array is left untouched.
"""

# ruff: noqa: F821 - the templates below use the globals each specialisation is given (make_kernels)
import math
import types
from types import SimpleNamespace

import numba as nb
import numpy as np

from .sample import BAD_OVERFLOW, BIG, FINITE, MISSING, OK, classify, finite

_INLINE = dict(nogil=True, inline="always", error_model="numpy")
_CALLED = dict(nogil=True, error_model="numpy")


@nb.njit(cache=True, **_INLINE)
def period(k, t, t_prev, h0):
    """Period (s) of the step that uses sample ``k`` of timestamps ``t``.

    ``t[k] - t[k-1]``; for ``k = 0``, ``t[0] - t_prev`` (the last timestamp
    of the previous block), or the nominal ``h0`` when ``t_prev`` is NaN.
    """
    if k > 0:
        return t[k] - t[k - 1]
    if t_prev == t_prev:
        return t[0] - t_prev
    return h0


@nb.njit(cache=True, **_INLINE)
def _copy_into(src, dst):
    """``dst[:] = src`` for 1-D arrays, as a loop (numba compiles slice assignment slowly)."""
    for q in range(src.shape[0]):
        dst[q] = src[q]


@nb.njit(cache=True, **_INLINE)
def _rows(st, j0, j1):
    """A copy of rows ``j0:j1`` of the state."""
    w = np.empty((j1 - j0, st.shape[1]))
    for i in range(j1 - j0):
        for q in range(st.shape[1]):
            w[i, q] = st[j0 + i, q]
    return w


@nb.njit(cache=True, **_INLINE)
def _commit(st, j0, w):
    """Rows ``j0:j0 + len(w)`` of the state from the working copy ``w``."""
    for i in range(w.shape[0]):
        for q in range(w.shape[1]):
            st[j0 + i, q] = w[i, q]


# ---------------------------------------------------------------------------
# Templates: compiled per scheme by make_kernels, with the globals STEP,
# PREDICT, CONSTS, MOVE (the scheme's functions), CODE and PRIOR, and the
# state helpers of its width (_state_source). They pass CONSTS the code as
# ``CODE + 0``, an int64 like the code given from Python: the global itself
# is typed as a literal and would compile CONSTS a second time.
# ---------------------------------------------------------------------------
def _state_source(width: int, nout: int, nconst: int) -> str:
    """The helpers that move a state of ``width`` values (a tuple, in registers) in and out of arrays.

    ``nout`` of them are the estimates written to ``out``; ``_as_tuple`` gives
    the ``nconst`` constants as a tuple, which the steps read: passing the
    array itself into the inlined steps leaves a reference count inside the
    sample loop, which costs more than a step. Written out per width so that
    numba keeps every value in a register.
    """
    idx = range(width)
    tup = ", ".join(f"w[i, {q}]" for q in idx)
    return (
        f"def _as_tuple(c):\n    return ({', '.join(f'c[{q}]' for q in range(nconst))},)\n\n"
        f"def _load(w, i):\n    return ({tup},)\n\n"
        f"def _save(w, i, s):\n" + "".join(f"    w[i, {q}] = s[{q}]\n" for q in idx) + "\n"
        "def _emit(out, k, j, s):\n" + "".join(f"    out[k, j, {q}] = s[{q}]\n" for q in range(nout)) + "\n"
        "def _finite_state(s):\n    return " + " and ".join(f"finite(s[{q}])" for q in idx) + "\n\n"
        f"def _start(y0):\n    \"\"\"The default initial state: the signal, every derivative 0.\"\"\"\n"
        f"    return (y0, {', '.join(['0.0'] * (width - 1))},)\n"
    )


def _move(c, s, dh):
    """Move a one-period-ahead prediction to a horizon longer by ``dh`` (s)."""
    return MOVE(c, s, dh)


def _sample(c, s, yk, nan_predict):
    """One sample with the NaN/inf policy and the overflow check: ``(status, state)``."""
    # each branch returns on its own: merging them first leaves a reference count of ``c``
    # inside the sample loop, which costs more than a short step
    kind = classify(yk, nan_predict)
    if kind == FINITE:
        r = STEP(c, s, yk)
        if _finite_state(r):
            return OK, r
        return BAD_OVERFLOW, r
    if kind == MISSING:
        r = PREDICT(c, s)
        if _finite_state(r):
            return OK, r
        return BAD_OVERFLOW, r
    return kind, s


def _within(c, s, v, band):
    """The sample a step takes where none came but the signal is known to be within ``band`` of ``v``
    (the last sample sent): NaN (predicted, no correction) while the step's own prediction of it is
    strictly inside ``[v - band, v + band]``, else that prediction clipped to the band (a band of 0:
    ``v``)."""
    z1 = s[0] if PRIOR else PREDICT(c, s)[0]
    if v - band < z1 < v + band:
        return math.nan
    return min(max(z1, v - band), v + band)


def _run_one(p, c0, c, y, t, t_prev, h_prev, w, i, j, nan_predict, band, last, out):
    """Channel ``j`` of ``y`` from state row ``w[i]``; returns ``(status, k)``."""
    irregular = t.shape[0] > 0
    banded = last.shape[0] > 0
    _copy_into(c0, c)
    ct = _as_tuple(c)
    hl = c0[0]
    hp = h_prev
    s = _load(w, i)
    for k in range(y.shape[0]):
        if irregular:
            hk = period(k, t, t_prev, c0[0])
            if hk != hl:  # the constants of this step's own period
                CONSTS(CODE + 0, p, hk, c)
                ct = _as_tuple(c)
                hl = hk
            if PRIOR and hk != hp:
                s = _move(ct, s, hk - hp)
            hp = hk
        yk = y[k, j]
        if banded and yk != yk and nan_predict:
            yk = _within(ct, s, last[k, j], band)
        st, s = _sample(ct, s, yk, nan_predict)
        if st:
            return st, k
        _emit(out, k, j, s)
    _save(w, i, s)
    return OK, -1


def _run_four(p, c0, c, y, t, t_prev, h_prev, w, i, j, nan_predict, band, last, out):
    """Channels ``j..j+3`` interleaved, from state rows ``w[i..i+3]``;
    returns ``(status, k, channel)``."""
    irregular = t.shape[0] > 0
    banded = last.shape[0] > 0
    _copy_into(c0, c)
    ct = _as_tuple(c)
    hl = c0[0]
    hp = h_prev
    sa = _load(w, i)
    sb = _load(w, i + 1)
    sd = _load(w, i + 2)
    se = _load(w, i + 3)
    for k in range(y.shape[0]):
        if irregular:
            hk = period(k, t, t_prev, c0[0])
            if hk != hl:
                CONSTS(CODE + 0, p, hk, c)
                ct = _as_tuple(c)
                hl = hk
            if PRIOR and hk != hp:
                sa = _move(ct, sa, hk - hp)
                sb = _move(ct, sb, hk - hp)
                sd = _move(ct, sd, hk - hp)
                se = _move(ct, se, hk - hp)
            hp = hk
        ya = y[k, j]
        yb = y[k, j + 1]
        yd = y[k, j + 2]
        ye = y[k, j + 3]
        if banded and nan_predict:
            if ya != ya:
                ya = _within(ct, sa, last[k, j], band)
            if yb != yb:
                yb = _within(ct, sb, last[k, j + 1], band)
            if yd != yd:
                yd = _within(ct, sd, last[k, j + 2], band)
            if ye != ye:
                ye = _within(ct, se, last[k, j + 3], band)
        ra, sa = _sample(ct, sa, ya, nan_predict)
        rb, sb = _sample(ct, sb, yb, nan_predict)
        rd, sd = _sample(ct, sd, yd, nan_predict)
        re, se = _sample(ct, se, ye, nan_predict)
        if ra | rb | rd | re:
            if ra:
                return ra, k, j
            if rb:
                return rb, k, j + 1
            if rd:
                return rd, k, j + 2
            return re, k, j + 3
        _emit(out, k, j, sa)
        _emit(out, k, j + 1, sb)
        _emit(out, k, j + 2, sd)
        _emit(out, k, j + 3, se)
    _save(w, i, sa)
    _save(w, i + 1, sb)
    _save(w, i + 2, sd)
    _save(w, i + 3, se)
    return OK, -1, -1


def _score_sse(c, y, ref, wt, i0, col, j):
    """Mean of ``wt*(estimate - ref)**2`` over samples ``i0..`` of record ``j``
    (``wt`` empty: unweighted, the SSE of footnote 2); +inf on overflow."""
    n = y.shape[0]
    weighted = wt.shape[0] > 0
    s = _start(y[0, j])
    acc = 0.0
    wsum = 0.0
    for k in range(n):
        s = STEP(c, s, y[k, j])
        if k >= i0:
            d = s[col] - ref[k, j]
            if weighted:
                acc += wt[k, j] * (d * d)
                wsum += wt[k, j]
            else:
                acc += d * d
    if not (_finite_state(s) and finite(acc)):
        return math.inf
    if weighted:
        return acc / wsum if wsum > 0.0 else 0.0
    return acc / (n - i0)


def _score_sensitivity(c, y, k, col, j):
    """Largest change of the later estimates when ``y[k, j]`` moves up one ulp:
    ``(relative to their RMS, absolute)``; ``(inf, inf)`` on overflow."""
    n = y.shape[0]
    a = _start(y[0, j])
    for q in range(k):
        a = STEP(c, a, y[q, j])
    # fork at sample k: a (unperturbed) and b (y[k] one ulp up); at k = 0
    # the perturbed stream also starts from its own first sample
    yp = np.nextafter(y[k, j], np.inf)
    b = _start(yp) if k == 0 else a
    a = STEP(c, a, y[k, j])
    b = STEP(c, b, yp)
    da = a[col]
    dmax = abs(da - b[col])
    # RMS of the estimate by a scaled sum of squares (no overflow of the squares)
    scale = abs(da)
    ssq = 1.0 if scale > 0.0 else 0.0
    for q in range(k + 1, n):
        a = STEP(c, a, y[q, j])
        b = STEP(c, b, y[q, j])
        da = a[col]
        d = abs(da - b[col])
        if d > dmax:
            dmax = d
        aa = abs(da)
        if aa > scale:
            ssq = 1.0 + ssq * (scale / aa) * (scale / aa)
            scale = aa
        elif aa > 0.0:
            ssq += (aa / scale) * (aa / scale)
    if not (_finite_state(a) and _finite_state(b) and dmax <= BIG):
        return math.inf, math.inf
    rms = scale * math.sqrt(ssq / (n - k))
    if dmax == 0.0:
        return 0.0, dmax
    if rms > 0.0:
        return dmax / rms, dmax
    return math.inf, dmax


def run(p, c0, y, t, t_prev, h_prev, state, nan_predict, band, last, out, j0, j1):
    c = np.empty(c0.shape[0])
    w = _rows(state, j0, j1)
    for j in range(j0, j1):
        s, k = _run_one(p, c0, c, y, t, t_prev, h_prev, w, j - j0, j, nan_predict, band, last, out)
        if s:
            return s, k, j
    _commit(state, j0, w)
    return OK, -1, -1


def run_grouped(p, c0, y, t, t_prev, h_prev, state, nan_predict, band, last, out, j0, j1):
    c = np.empty(c0.shape[0])
    w = _rows(state, j0, j1)
    j = j0
    while j < j1:
        if j + 4 <= j1:
            s, k, jj = _run_four(p, c0, c, y, t, t_prev, h_prev, w, j - j0, j, nan_predict, band, last, out)
            if s:
                return s, k, jj
            j += 4
        else:
            s, k = _run_one(p, c0, c, y, t, t_prev, h_prev, w, j - j0, j, nan_predict, band, last, out)
            if s:
                return s, k, j
            j += 1
    _commit(state, j0, w)
    return OK, -1, -1


def population_sse(P, nconst, y, ref, wt, h, i0, col, out):
    for i in range(P.shape[0]):
        c = np.empty(nconst)
        CONSTS(CODE + 0, P[i], h, c)
        ct = _as_tuple(c)
        total = 0.0
        for j in range(y.shape[1]):
            v = _score_sse(ct, y, ref, wt, i0, col, j)
            if not v <= BIG:
                total = math.inf
                break
            total += v
        out[i] = total / y.shape[1] if total <= BIG else math.inf


def population_sensitivity(P, nconst, y, h, ks, col, out):
    for i in range(P.shape[0]):
        c = np.empty(nconst)
        CONSTS(CODE + 0, P[i], h, c)
        ct = _as_tuple(c)
        worst = 0.0
        worst_abs = 0.0
        for jk in range(y.shape[1] * ks.shape[0]):
            rel, dabs = _score_sensitivity(ct, y, ks[jk % ks.shape[0]], col, jk // ks.shape[0])
            if not dabs <= BIG:
                worst = math.inf
                worst_abs = math.inf
                break
            if rel > worst:
                worst = rel
            if dabs > worst_abs:
                worst_abs = dabs
        out[i, 0] = worst
        out[i, 1] = worst_abs


@nb.njit(cache=True, **_INLINE)
def _no_move(c, s, dh):
    return s


#: inlined into their callers (numba IR), with the step they call (:func:`make_kernels`)
_INLINED = (_move, _sample, _within)
#: the widest state whose step the single-channel loops call (LLVM inlines it) rather than inline in
#: numba's IR: the steps of wider states are longer than LLVM's inliner takes
CALLED_STEP_WIDTH = 4
#: compiled once each and called: inlining them too would copy every step they hold
#: into every caller, and compilation time grows faster than the code
_CALLED_HELPERS = (_run_one, _run_four, _score_sse, _score_sensitivity)
_LOOPS = (run, run_grouped, population_sse, population_sensitivity)


#: each loop made by :func:`make_kernels` -> ``(template name, kernel record)`` (the compile notices
#: of :mod:`sihd.kernels.notice` name the loop and the kernel from it)
LOOPS_MADE: dict = {}


def make_kernels(spec):
    """Compile-ready loops of the registered kernel ``spec`` (:func:`sihd.kernels.register`).

    Each loop below is the template of this module given the scheme's
    functions and flags as globals. Its name carries the kernel's name and
    its ``key`` (a hash of :data:`sihd.kernels.cachekey.KEY` and of the
    sources of its four functions): numba files the machine code of a cached
    function under its name, so another kernel, or an edit of any kernel
    source, gets its own entry, whatever order the kernels were registered in. Nothing is compiled here: numba
    compiles (or loads from its disk cache) a loop the first time it is
    called with a given kind of arguments.

    When the scheme's state after a step is a prediction of the next sample
    over one period (``prior``: SIHD-1, SIHD-2 and the explicit scheme,
    ``x1 <- ... + h*x2``), then with irregular sampling a step of period
    ``h_k`` following one of period ``h_prev`` first moves that prediction to
    the new horizon, ``x1 <- x1 + (h_k - h_prev)*x2``, so that each step
    predicts across the interval that actually elapsed (a ramp is then
    followed exactly whatever the jitter). The implicit schemes keep the
    corrected x1 of the current sample and predict inside the step.

    Returns a namespace with:

    ``run(p, c0, y, t, t_prev, h_prev, state, nan_predict, band, last, out, j0, j1)``
        Run channels ``j0:j1`` of ``y`` (n, m) from ``state`` (m, W), writing
        the estimates after each sample to ``out`` (n, m, K) and the final
        state back to ``state``. ``c0`` holds the constants at the nominal
        period. ``t`` is empty for regular sampling; otherwise the step that
        uses sample ``k`` has period ``t[k] - t[k-1]`` (``t[0] - t_prev`` for
        the first one, the nominal period when ``t_prev`` is NaN) and the
        constants are recomputed for it; ``h_prev`` is the period of the step
        before this block. A NaN sample with ``nan_predict`` is predicted;
        with ``last`` (n, m) not empty, it is corrected into the band the
        sample is known to lie in: while the step's own prediction of the
        sample is strictly inside ``[last[k, j] - band, last[k, j] + band]``
        the sample is predicted, else the step runs on the prediction clipped
        to the band (``last[k, j]`` the last sample sent, ``band`` >= 0; a band
        of 0 gives ``last[k, j]``). Channels run one after the other.
        Returns ``(status, k, j)``.
    ``run_grouped(...)``
        The same, with the channels four at a time, so that their independent
        recursions overlap in the processor (bit for bit the result of
        ``run``; a larger kernel, compiled only for multi-channel streams).
        For a scheme whose state has more than two values it is ``run``.
        The loops release the GIL (``nogil``): :mod:`sihd.schemes` runs
        groups of channels on Python threads, one ``run_grouped`` call each.
    ``population_sse(P, nconst, y, ref, wt, h, i0, col, out)``
        Score the parameter rows ``P`` (npop, p) one after the other (the
        loop releases the GIL: :func:`sihd.kernels.sse_population` runs slices
        of the rows on several threads), each record
        (column) of ``y`` (n, r) run from the default initial state (the
        first sample, derivatives 0) with ``nconst`` constants: ``out[i]`` is the mean over records of the mean of
        ``(estimate - ref)**2`` over samples ``i0..n-1`` (the paper's SSE,
        footnote 2; weighted by ``wt`` (n, r) when it is not empty), the
        estimate being component ``col`` (1: the derivative); +inf when the
        state overflows.
    ``population_sensitivity(P, nconst, y, h, ks, col, out)``
        For each row, record and perturbed sample ``k`` of ``ks``, ``y[k]`` is
        moved up one ulp: ``out[i, 0]`` is the largest change of the later
        estimates relative to their RMS and ``out[i, 1]`` the largest
        absolute change.
    """
    code = spec.code

    def own(f, g, name=None):
        """``f`` compiled with the globals ``g`` under a name of its own, called (not inlined)."""
        fn = types.FunctionType(f.__code__, g, f.__name__, f.__defaults__, f.__closure__)
        fn.__module__ = f.__module__ or __name__  # a step made from generated source has none
        # numba names a compiled function's symbol after its qualified name and a per-process
        # counter; a loop loaded from the disk cache carries the symbols of the process that
        # compiled it, so without the kernel and its key in the name a helper of another scheme
        # compiled here could get the same symbol and be the one a cached loop calls
        fn.__qualname__ = f"{name or f.__name__}_k{code}_{spec.name}_{spec.key:014x}"
        return nb.njit(**_CALLED)(fn)

    def namespace(step, predict):
        g = dict(globals())
        g.update(STEP=step, PREDICT=predict, CONSTS=spec.consts, CODE=code, PRIOR=spec.prior,
                 MOVE=spec.move if spec.move is not None else _no_move)
        exec(compile(_state_source(spec.width, spec.nout, spec.nconst),
                     f"<sihd.kernels.loops state of {spec.width}>", "exec"), g)
        for name in ("_as_tuple", "_load", "_save", "_emit", "_finite_state", "_start"):
            g[name] = nb.njit(**_INLINE)(g[name])
        for f in _INLINED:
            g[f.__name__] = nb.njit(**_INLINE)(types.FunctionType(f.__code__, g, f.__name__))
        return g

    # One compiled step for the loops of one channel: they call it and LLVM inlines it into each,
    # where inlining it in numba's IR would compile it once per loop. LLVM's inliner leaves a
    # call per sample to the longer steps (SIHD-5 and up), which are inlined in numba's IR
    # instead. The interleaved loop of four channels inlines its steps in numba's IR: its four
    # copies are then scheduled together.
    if spec.width <= CALLED_STEP_WIDTH:
        g = namespace(own(spec.step.py_func, spec.step.py_func.__globals__, "step"),
                      own(spec.predict.py_func, spec.predict.py_func.__globals__, "predict"))
    else:
        g = namespace(spec.step, spec.predict)
    g4 = namespace(spec.step, spec.predict)
    for f in _CALLED_HELPERS:
        g[f.__name__] = own(f, g4 if f is _run_four else g)
    loops = {}
    for f in _LOOPS:
        if f is run_grouped and spec.width > 2:
            # a step of more than two values has independent arithmetic of its own to overlap,
            # and four copies of it cost more to compile than interleaving gains
            loops["run_grouped"] = loops["run"]
            continue
        fn = types.FunctionType(f.__code__, g, f.__name__)
        fn.__qualname__ = f"{f.__name__}_k{code}_{spec.name}_{spec.key:014x}"
        loops[f.__name__] = nb.njit(cache=True, nogil=True, error_model="numpy")(fn)
        LOOPS_MADE[loops[f.__name__]] = (f.__name__, spec)
    return SimpleNamespace(code=code, kernel=spec, prior=spec.prior, **loops)
