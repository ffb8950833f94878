"""Numba loops that run a scheme's step over blocks of samples.

Plain floats and arrays in, arrays out; no validation, no allocation inside
the loops. The Python objects of :mod:`sihd.schemes` validate and call these.

Status codes returned by the loops (with the index of the offending sample):

- ``OK``: every sample used;
- ``BAD_NAN``: a NaN sample with ``nan_predict`` false;
- ``BAD_INF``: an infinite sample (always an error);
- ``BAD_OVERFLOW``: the state overflowed to a non-finite value.

On any status other than ``OK`` the state array is left untouched.
"""

import math

import numba as nb
import numpy as np

from .steps import N_CONSTS, compute_consts, step_any

OK = 0
BAD_NAN = 1
BAD_INF = 2
BAD_OVERFLOW = 3

_BIG = 1.7976931348623157e308


@nb.njit(cache=True, nogil=True)
def _run_range(code, p, c0, y, t, t_prev, state, nan_predict, out1, out2, j0, j1):
    """Run channels ``j0:j1`` of ``y`` (n, m) through scheme ``code``.

    ``c0`` holds the constants at the nominal period. ``t`` is empty for
    regular sampling; otherwise the step before sample ``k`` uses
    ``t[k] - t[k-1]`` (``t[0] - t_prev`` for the first one, or the nominal
    period when ``t_prev`` is NaN) and the constants are recomputed for it.
    ``state`` is (m, 2): column 0 is x1, column 1 is x2; it is updated at the end.
    """
    n = y.shape[0]
    irregular = t.shape[0] > 0
    c = np.empty(N_CONSTS)
    c[:] = c0
    hk_last = c0[0]
    # work on local copies so that an error leaves the state untouched
    w = np.empty((j1 - j0, 2))
    for j in range(j0, j1):
        w[j - j0, 0] = state[j, 0]
        w[j - j0, 1] = state[j, 1]
    for k in range(n):
        if irregular:
            if k > 0:
                hk = t[k] - t[k - 1]
            elif t_prev == t_prev:
                hk = t[0] - t_prev
            else:
                hk = c0[0]
            if hk != hk_last:
                compute_consts(code, p, hk, c)
                hk_last = hk
        for j in range(j0, j1):
            yk = y[k, j]
            x1 = w[j - j0, 0]
            x2 = w[j - j0, 1]
            if abs(yk) <= _BIG:
                x1, x2 = step_any(code, c, x1, x2, yk)
            elif yk != yk and nan_predict:
                x1 = x1 + c[0] * x2
            elif yk != yk:
                return BAD_NAN, k, j
            else:
                return BAD_INF, k, j
            if not (abs(x1) <= _BIG and abs(x2) <= _BIG):
                return BAD_OVERFLOW, k, j
            w[j - j0, 0] = x1
            w[j - j0, 1] = x2
            out1[k, j] = x1
            out2[k, j] = x2
    for j in range(j0, j1):
        state[j, 0] = w[j - j0, 0]
        state[j, 1] = w[j - j0, 1]
    return OK, -1, -1


@nb.njit(cache=True, nogil=True)
def run_serial(code, p, c0, y, t, t_prev, state, nan_predict, out1, out2):
    """Run every channel of ``y`` in one thread (see :func:`_run_range`)."""
    return _run_range(code, p, c0, y, t, t_prev, state, nan_predict, out1, out2, 0, y.shape[1])


@nb.njit(cache=True, nogil=True, parallel=True)
def run_parallel(code, p, c0, y, t, t_prev, state, nan_predict, out1, out2, nchunks):
    """Run the channels of ``y`` split into ``nchunks`` groups, one per thread.

    Channels are independent, so the result is bit for bit that of
    :func:`run_serial`. The state is only committed when every group
    succeeded; otherwise the first error (smallest sample index) is returned.
    """
    m = y.shape[1]
    st = np.empty((nchunks, 3), dtype=np.int64)
    work = state.copy()
    for g in nb.prange(nchunks):
        j0 = (g * m) // nchunks
        j1 = ((g + 1) * m) // nchunks
        s, k, j = _run_range(code, p, c0, y, t, t_prev, work, nan_predict, out1, out2, j0, j1)
        st[g, 0] = s
        st[g, 1] = k
        st[g, 2] = j
    best = -1
    for g in range(nchunks):
        if st[g, 0] != OK and (best < 0 or st[g, 1] < st[best, 1]):
            best = g
    if best >= 0:
        return st[best, 0], st[best, 1], st[best, 2]
    state[:, :] = work
    return OK, -1, -1


@nb.njit(cache=True, nogil=True)
def step_once(code, c, state, y):
    """One sample through a single-channel scheme; ``state`` = [x1, x2].

    Returns ``(status, x1, x2)``; the state is updated only when status is OK.
    Same arithmetic as the block loops (the same inlined step function).
    """
    x1 = state[0]
    x2 = state[1]
    if not abs(y) <= _BIG:
        return (BAD_NAN if y != y else BAD_INF), x1, x2
    x1, x2 = step_any(code, c, x1, x2, y)
    if not (abs(x1) <= _BIG and abs(x2) <= _BIG):
        return BAD_OVERFLOW, state[0], state[1]
    state[0] = x1
    state[1] = x2
    return OK, x1, x2


@nb.njit(cache=True, nogil=True)
def predict_once(c, state):
    """Advance a single-channel state without correction (a missing sample)."""
    x1 = state[0] + c[0] * state[1]
    if not abs(x1) <= _BIG:
        return BAD_OVERFLOW, state[0], state[1]
    state[0] = x1
    return OK, x1, state[1]


@nb.njit(cache=True, nogil=True, parallel=True)
def sse_population(code, P, y, ref, h, i0, out):
    """Score a population of parameter vectors in parallel.

    ``P`` is (npop, 6), rows ``[alpha, mu, lambda1, lambda2, theta1, theta2]``;
    ``y`` and ``ref`` are (n, r): r records of the signal and of the reference
    derivative, all sampled at period ``h``. For each row, every record is
    differentiated from the default initial state (x1 = y[0], x2 = 0) and
    ``out[i]`` receives the mean over records of the SSE of x2 against
    ``ref`` over samples ``i0:`` (the paper's footnote 2 with ``i0 = n//2``).
    A candidate whose state overflows scores +inf.
    """
    npop = P.shape[0]
    n = y.shape[0]
    r = y.shape[1]
    for i in nb.prange(npop):
        c = np.empty(N_CONSTS)
        compute_consts(code, P[i], h, c)
        total = 0.0
        for j in range(r):
            x1 = y[0, j]
            x2 = 0.0
            acc = 0.0
            for k in range(n):
                x1, x2 = step_any(code, c, x1, x2, y[k, j])
                if k >= i0:
                    d = x2 - ref[k, j]
                    acc += d * d
            if not (abs(x1) <= _BIG and abs(x2) <= _BIG and acc <= _BIG):
                total = math.inf
                break
            total += acc / (n - i0)
        out[i] = total / r if total <= _BIG else math.inf
