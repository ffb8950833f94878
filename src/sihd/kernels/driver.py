"""Numba loops that run a scheme's step over blocks of samples.

Plain floats and arrays in, arrays out; no validation, no allocation inside
the loops. The Python objects of :mod:`sihd.schemes` validate and call these.

The loops are built once per scheme by :func:`make_kernels`, with the
scheme a compile-time constant so that its step function is inlined: a loop
that dispatched on the scheme at every sample would run three to four times
slower. Numba caches each specialisation on disk (``cache=True``).

Status codes returned by the loops (with the index of the offending sample):

- ``OK``: every sample used;
- ``BAD_NAN``: a NaN sample with ``nan_predict`` false;
- ``BAD_INF``: an infinite sample (always an error);
- ``BAD_OVERFLOW``: the state overflowed to a non-finite value.

On any status other than ``OK`` the state array is left untouched.
"""

import math
from types import SimpleNamespace

import numba as nb
import numpy as np

from . import steps as S
from .cachekey import KEY

OK = 0
BAD_NAN = 1
BAD_INF = 2
BAD_OVERFLOW = 3

_BIG = 1.7976931348623157e308


@nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _period(k, t, t_prev, h0):
    """Period of the step that uses sample ``k`` (see :func:`make_kernels`)."""
    if k > 0:
        return t[k] - t[k - 1]
    if t_prev == t_prev:
        return t[0] - t_prev
    return h0


@nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _sample(code, c, x1, x2, yk, nan_predict):
    """One sample with the NaN/inf policy and the overflow check."""
    if abs(yk) <= _BIG:
        x1, x2 = S.step_any(code, c, x1, x2, yk)
    elif yk != yk and nan_predict:
        x1 = x1 + c[0] * x2
    elif yk != yk:
        return BAD_NAN, x1, x2
    else:
        return BAD_INF, x1, x2
    if abs(x1) <= _BIG and abs(x2) <= _BIG:
        return OK, x1, x2
    return BAD_OVERFLOW, x1, x2


@nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _irregular_period(code, p, c0, c, k, t, t_prev, hl):
    """Period of the step using sample ``k``; refreshes the constants ``c``
    when it differs from ``hl``, the period they were computed for."""
    hk = _period(k, t, t_prev, c0[0])
    if hk != hl:
        S.compute_consts(code, p, hk, c)
    return hk


@nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _run_one(code, prior, p, c0, c, y, t, t_prev, h_prev, w, i, j, nan_predict, out1, out2):
    """Channel ``j`` of ``y`` from state row ``w[i]``; returns ``(status, k)``."""
    irregular = t.shape[0] > 0
    c[:] = c0
    hl = c0[0]
    hp = h_prev
    x1, x2 = w[i, 0], w[i, 1]
    for k in range(y.shape[0]):
        if irregular:
            hk = hl = _irregular_period(code, p, c0, c, k, t, t_prev, hl)
            if prior and hk != hp:
                x1 += (hk - hp) * x2
            hp = hk
        s, x1, x2 = _sample(code, c, x1, x2, y[k, j], nan_predict)
        if s:
            return s, k
        out1[k, j] = x1
        out2[k, j] = x2
    w[i, 0], w[i, 1] = x1, x2
    return OK, -1


@nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _run_four(code, prior, p, c0, c, y, t, t_prev, h_prev, w, i, j, nan_predict, out1, out2):
    """Channels ``j..j+3`` interleaved, from state rows ``w[i..i+3]``;
    returns ``(status, k, channel)``."""
    irregular = t.shape[0] > 0
    c[:] = c0
    hl = c0[0]
    hp = h_prev
    a1, a2 = w[i, 0], w[i, 1]
    b1, b2 = w[i + 1, 0], w[i + 1, 1]
    d1, d2 = w[i + 2, 0], w[i + 2, 1]
    e1, e2 = w[i + 3, 0], w[i + 3, 1]
    for k in range(y.shape[0]):
        if irregular:
            hk = hl = _irregular_period(code, p, c0, c, k, t, t_prev, hl)
            if prior and hk != hp:
                a1 += (hk - hp) * a2
                b1 += (hk - hp) * b2
                d1 += (hk - hp) * d2
                e1 += (hk - hp) * e2
            hp = hk
        sa, a1, a2 = _sample(code, c, a1, a2, y[k, j], nan_predict)
        sb, b1, b2 = _sample(code, c, b1, b2, y[k, j + 1], nan_predict)
        sd, d1, d2 = _sample(code, c, d1, d2, y[k, j + 2], nan_predict)
        se, e1, e2 = _sample(code, c, e1, e2, y[k, j + 3], nan_predict)
        if sa | sb | sd | se:
            if sa:
                return sa, k, j
            if sb:
                return sb, k, j + 1
            if sd:
                return sd, k, j + 2
            return se, k, j + 3
        out1[k, j] = a1
        out2[k, j] = a2
        out1[k, j + 1] = b1
        out2[k, j + 1] = b2
        out1[k, j + 2] = d1
        out2[k, j + 2] = d2
        out1[k, j + 3] = e1
        out2[k, j + 3] = e2
    w[i, 0], w[i, 1] = a1, a2
    w[i + 1, 0], w[i + 1, 1] = b1, b2
    w[i + 2, 0], w[i + 2, 1] = d1, d2
    w[i + 3, 0], w[i + 3, 1] = e1, e2
    return OK, -1, -1


@nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _run_grouped(code, prior, p, c0, y, t, t_prev, h_prev, state, nan_predict, out1, out2, j0, j1):
    """Channels ``j0:j1`` four at a time (the rest one by one); commits
    ``state[j0:j1]`` only on success. Returns ``(status, k, channel)``."""
    c = c0.copy()
    w = state[j0:j1].copy()
    j = j0
    while j < j1:
        if j + 4 <= j1:
            s, k, jj = _run_four(code, prior, p, c0, c, y, t, t_prev, h_prev, w, j - j0, j, nan_predict, out1, out2)
            if s:
                return s, k, jj
            j += 4
        else:
            s, k = _run_one(code, prior, p, c0, c, y, t, t_prev, h_prev, w, j - j0, j, nan_predict, out1, out2)
            if s:
                return s, k, j
            j += 1
    state[j0:j1] = w
    return OK, -1, -1


def make_kernels(code, prior):
    """Build the loops of scheme ``code`` (a constant of :mod:`.steps`).

    The loops are closures over ``code`` and ``prior`` only (plain constants,
    so numba folds the dispatch of :func:`sihd.kernels.steps.step_any` away and
    can cache the compiled loops on disk; a closure over a compiled function
    would be recompiled in every process).

    ``prior`` says that the scheme's x1 after a step is a prediction of the
    next sample over one period (SIHD-1, SIHD-2, explicit: ``x1 <- ... +
    h*x2``); with irregular sampling, a step of period ``h_k`` following one
    of period ``h_prev`` first moves that prediction to the new horizon,
    ``x1 <- x1 + (h_k - h_prev)*x2``, so that each step predicts across the
    interval that actually elapsed (a ramp is then followed exactly whatever
    the jitter). The implicit schemes keep the corrected x1 of the current
    sample and predict inside the step: they need no such move.

    Returns a namespace with:

    ``run(p, c0, y, t, t_prev, h_prev, state, nan_predict, out1, out2, j0, j1)``
        Run channels ``j0:j1`` of ``y`` (n, m) from ``state`` (m, 2: x1, x2),
        writing the estimates after each sample to ``out1``/``out2`` (n, m)
        and the final state back to ``state``. ``c0`` holds the constants at
        the nominal period. ``t`` is empty for regular sampling; otherwise the
        step that uses sample ``k`` has period ``t[k] - t[k-1]``
        (``t[0] - t_prev`` for the first one, the nominal period when
        ``t_prev`` is NaN) and the constants are recomputed for it;
        ``h_prev`` is the period of the step before this block.
        Channels are run one after the other. Returns ``(status, k, j)``.
    ``run_grouped(...)``
        The same, with the channels four at a time, so that their independent
        recursions overlap in the processor (bit for bit the result of
        ``run``; a larger kernel, compiled only for multi-channel streams).
        The loops release the GIL (``nogil``): :class:`sihd.schemes` runs
        groups of channels on Python threads, one ``run_grouped`` call each.
    ``step_once(c, state, y)``
        One sample of a single-channel stream, ``state`` = [x1, x2]; returns
        ``(status, x1, x2)``.
    ``sse_population(P, y, ref, h, i0, out)``
        Score parameter rows ``P`` (npop, 6) in parallel: for each row, each
        record (column) of ``y`` (n, r) is differentiated from the default
        initial state and ``out[i]`` gets the mean over records of
        ``mean((x2[i0:] - ref[i0:])**2)`` (the paper's SSE, footnote 2);
        +inf when the state overflows.
    """

    key = KEY  # closed over by each loop below: see sihd.kernels.cachekey

    @nb.njit(cache=True, nogil=True, error_model="numpy")
    def run(p, c0, y, t, t_prev, h_prev, state, nan_predict, out1, out2, j0, j1):
        key  # the source key, hashed into numba's cache index
        c = c0.copy()
        w = state[j0:j1].copy()
        for j in range(j0, j1):
            s, k = _run_one(code, prior, p, c0, c, y, t, t_prev, h_prev, w, j - j0, j, nan_predict, out1, out2)
            if s:
                return s, k, j
        state[j0:j1] = w
        return OK, -1, -1

    @nb.njit(cache=True, nogil=True, error_model="numpy")
    def run_grouped(p, c0, y, t, t_prev, h_prev, state, nan_predict, out1, out2, j0, j1):
        key  # the source key, hashed into numba's cache index
        return _run_grouped(code, prior, p, c0, y, t, t_prev, h_prev, state, nan_predict, out1, out2, j0, j1)

    @nb.njit(cache=True, nogil=True, error_model="numpy")
    def step_once(c, state, y):
        key  # the source key, hashed into numba's cache index
        s, x1, x2 = _sample(code, c, state[0], state[1], y, False)
        if s == OK:
            state[0] = x1
            state[1] = x2
            return OK, x1, x2
        return s, state[0], state[1]

    @nb.njit(cache=True, nogil=True, parallel=True, error_model="numpy")
    def sse_population(P, y, ref, h, i0, out):
        key  # the source key, hashed into numba's cache index
        npop = P.shape[0]
        n = y.shape[0]
        r = y.shape[1]
        for i in nb.prange(npop):
            c = np.empty(S.N_CONSTS)
            S.compute_consts(code, P[i], h, c)
            total = 0.0
            for j in range(r):
                x1 = y[0, j]
                x2 = 0.0
                acc = 0.0
                for k in range(n):
                    x1, x2 = S.step_any(code, c, x1, x2, y[k, j])
                    if k >= i0:
                        d = x2 - ref[k, j]
                        acc += d * d
                if not (abs(x1) <= _BIG and abs(x2) <= _BIG and acc <= _BIG):
                    total = math.inf
                    break
                total += acc / (n - i0)
            out[i] = total / r if total <= _BIG else math.inf

    return SimpleNamespace(
        code=code, prior=prior, run=run, run_grouped=run_grouped, step_once=step_once,
        sse_population=sse_population,
    )


@nb.njit(cache=True, nogil=True, error_model="numpy")
def predict_once(c, state):
    """Advance a single-channel state without correction (a missing sample)."""
    x1 = state[0] + c[0] * state[1]
    if not abs(x1) <= _BIG:
        return BAD_OVERFLOW, state[0], state[1]
    state[0] = x1
    return OK, x1, state[1]


#: the loops of each scheme, by scheme code
KERNELS = {
    S.EXPLICIT: make_kernels(S.EXPLICIT, True),
    S.SIHD1: make_kernels(S.SIHD1, True),
    S.SIHD2: make_kernels(S.SIHD2, True),
    S.IMPLICIT_LEVANT: make_kernels(S.IMPLICIT_LEVANT, False),
    S.IMPLICIT_HOMOGENEOUS: make_kernels(S.IMPLICIT_HOMOGENEOUS, False),
}


def sse_population(code, P, y, ref, h, i0, out):
    """Score a population of parameter rows for scheme ``code``.

    ``P`` is (npop, 6) with rows ``[alpha, mu, lambda1, lambda2, theta1,
    theta2]``; ``y``/``ref`` are (n, r) float64 (r records), ``out`` (npop,).
    See :func:`make_kernels` for the score.
    """
    KERNELS[code].sse_population(P, y, ref, h, i0, out)
