"""The per-sample loops of the baselines that scipy does not run.

The backward difference, the alpha-beta-gamma tracker (which also runs the
steady-state Kalman filter of a constant-acceleration model), the pair of FIR
sums of the causal Savitzky-Golay filter and the zero estimator. Each loop
takes the state ``st`` (m, W) of its channels and writes the estimates
(``out1``: the signal, ``out2``: its derivative) after every sample; it
returns ``(status, k, j)`` (:mod:`sihd.kernels.sample`) and updates ``st``
only on success.
"""

import numba as nb

from .cachekey import KEY
from .loops import period
from .sample import BAD_OVERFLOW, BAD_STEP, FINITE, MISSING, OK, classify, finite

#: periods a tracking filter can use: h**2 and 1/h**2 then stay far from the float64 limits
H_MIN, H_MAX = 1e-150, 1e150


def _make(key):
    """The loops, made here so that they close over ``key`` (see :mod:`sihd.kernels.cachekey`)."""

    @nb.njit(cache=True, nogil=True)
    def backward_difference(y, t, t_prev, h, st, predict, out1, out2):
        """Backward difference over a block; ``st`` (m, 2) = (last value, last slope).

        ``x2(k) = (y(k) - x1(k-1)) / h_k`` and ``x1(k) = y(k)``; ``h_k`` is the
        nominal ``h`` or, when ``t`` is not empty, ``t[k] - t[k-1]``. A missing
        sample gives ``x1 <- x1 + h_k*x2``, x2 held. (Every ``h_k`` is finite:
        timestamps whose difference overflows are refused before.)
        """
        key  # the source key, hashed into numba's cache index
        n, m = y.shape
        irregular = t.shape[0] > 0
        w = st.copy()
        for k in range(n):
            hk = period(k, t, t_prev, h) if irregular else h
            for j in range(m):
                yk = y[k, j]
                kind = classify(yk, predict)
                if kind == FINITE:
                    x2 = (yk - w[j, 0]) / hk
                    x1 = yk
                elif kind == MISSING:
                    x2 = w[j, 1]
                    x1 = w[j, 0] + hk * x2
                else:
                    return kind, k, j
                if not (finite(x1) and finite(x2)):
                    return BAD_OVERFLOW, k, j
                w[j, 0] = x1
                w[j, 1] = x2
                out1[k, j] = x1
                out2[k, j] = x2
        st[:, :] = w
        return OK, -1, -1

    @nb.njit(cache=True, nogil=True)
    def alpha_beta_gamma(y, t, t_prev, h, ga, gb, gg, st, predict, out1, out2):
        """Alpha-beta-gamma filter over a block; ``st`` (m, 3) = (x, v, a) per channel.

        Per sample, with period ``h_k`` (``h``, or ``t[k] - t[k-1]`` when ``t`` is
        not empty)::

            prediction  xp = x + h_k*v + h_k^2/2*a,  vp = v + h_k*a,  ap = a
            residual    r  = y(k) - xp
            correction  x = xp + ga*r,  v = vp + gb*r/h_k,  a = ap + 2*gg*r/h_k^2

        A missing sample keeps the prediction. The steady-state Kalman filter
        of a constant-acceleration model is this filter with
        ``(ga, gb, gg) = (K0, K1*h, K2*h^2/2)``. A step ``h_k`` outside
        [H_MIN, H_MAX] returns ``(BAD_STEP, k, -1)``.
        """
        key  # the source key, hashed into numba's cache index
        n, m = y.shape
        irregular = t.shape[0] > 0
        w = st.copy()
        for k in range(n):
            hk = period(k, t, t_prev, h) if irregular else h
            if not (H_MIN <= hk <= H_MAX):
                return BAD_STEP, k, -1
            cb = gb / hk
            cg = 2.0 * gg / (hk * hk)
            for j in range(m):
                yk = y[k, j]
                x = w[j, 0]
                v = w[j, 1]
                a = w[j, 2]
                xp = x + hk * v + 0.5 * hk * hk * a
                vp = v + hk * a
                kind = classify(yk, predict)
                if kind == FINITE:
                    r = yk - xp
                    x = xp + ga * r
                    v = vp + cb * r
                    a = a + cg * r
                elif kind == MISSING:
                    x = xp
                    v = vp
                else:
                    return kind, k, j
                if not (finite(x) and finite(v) and finite(a)):
                    return BAD_OVERFLOW, k, j
                w[j, 0] = x
                w[j, 1] = v
                w[j, 2] = a
                out1[k, j] = x
                out2[k, j] = v
        st[:, :] = w
        return OK, -1, -1

    @nb.njit(cache=True, nogil=True)
    def fir_pair(y, b0, b1, h, st, out1, out2):
        """Two FIR filters sharing one input; ``st`` (m, 2 + w - 1) = (x1, x2, history).

        ``out1[k] = sum_i b0[i]*y(k - i)`` and ``out2[k] = (sum_i b1[i]*y(k - i)) / h``
        (``b1`` is a derivative per sample; dividing by ``h`` last keeps it
        independent of the size of ``h``); the history holds the last ``w - 1``
        inputs, oldest first. Finite input only (the caller handles NaN).
        Updates ``st`` in place.
        """
        key  # the source key, hashed into numba's cache index
        n, m = y.shape
        w = b0.shape[0]
        for k in range(n):
            for j in range(m):
                yk = y[k, j]
                s0 = b0[0] * yk
                s1 = b1[0] * yk
                for i in range(1, w):
                    v = st[j, 2 + w - 1 - i]
                    s0 += b0[i] * v
                    s1 += b1[i] * v
                s1 = s1 / h
                for i in range(2, 2 + w - 2):
                    st[j, i] = st[j, i + 1]
                if w > 1:
                    st[j, 2 + w - 2] = yk
                st[j, 0] = s0
                st[j, 1] = s1
                out1[k, j] = s0
                out2[k, j] = s1

    @nb.njit(cache=True, nogil=True)
    def zero(y, st, predict, out1, out2):
        """The zero estimator: x1 = y(k) (held over a missing sample), x2 = 0."""
        key  # the source key, hashed into numba's cache index
        n, m = y.shape
        w = st.copy()
        for k in range(n):
            for j in range(m):
                yk = y[k, j]
                kind = classify(yk, predict)
                if kind == FINITE:
                    w[j, 0] = yk
                elif kind != MISSING:
                    return kind, k, j
                w[j, 1] = 0.0
                out1[k, j] = w[j, 0]
                out2[k, j] = 0.0
        st[:, :] = w
        return OK, -1, -1

    return backward_difference, alpha_beta_gamma, fir_pair, zero


backward_difference, alpha_beta_gamma, fir_pair, zero = _make(KEY)
