"""The pair of FIR sums of the causal Savitzky-Golay filter.

Not a kernel of the table (:mod:`sihd.kernels.registry`): a kernel step is a
recursion on a small state, and this is a finite impulse response over a
window of ``w`` samples, two weighted sums of the same history. It has its
own loop, which :class:`sihd.baselines.SavitzkyGolayCausal` runs on finite
samples (it replaces a NaN sample by its prediction before).
"""

import numba as nb


@nb.njit(cache=True, nogil=True)
def fir_pair(y, b0, b1, h, st, out1, out2):
    """Two FIR filters sharing one input; ``st`` (m, 2 + w - 1) = (x1, x2, history).

    ``out1[k] = sum_i b0[i]*y(k - i)`` and ``out2[k] = (sum_i b1[i]*y(k - i)) / h``
    (``b1`` is a derivative per sample; dividing by ``h`` last keeps it
    independent of the size of ``h``); the history holds the last ``w - 1``
    inputs, oldest first. Finite input only (the caller handles NaN).
    Updates ``st`` in place.
    """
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
