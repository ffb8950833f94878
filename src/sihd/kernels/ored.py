"""The loop of the optimal robust exact differentiator (Aldana-López, Seeber, Haimovich, Gómez-Gutiérrez).

Not a kernel of the table (:mod:`sihd.kernels.registry`): a kernel step is a
recursion on a few values, and this differentiator reads a trailing window
of up to ``kbar`` past samples, searching it anew at every sample. It has
its own loop, which :class:`sihd.baselines.OptimalRobustExact` runs on finite
samples (it replaces a NaN sample by its prediction before).

At sample ``k``, with ``m(k-i)`` the sample ``i`` periods back and ``lmax``
the number of past samples held (at most ``kbar``):

1. the noise estimate: the largest distance of a sample inside a window from
   the chord across it, beyond what a signal with ``|f''| <= L`` explains::

       N_hat = max over 2 <= l <= lmax, 1 <= i < l of
               ( |m(k-i) - m(k) + (m(k) - m(k-l)) i/l|  -  L h^2 i (l-i)/2 ) / 2

   (0 when nothing exceeds the curvature bound);
2. the window: ``w = 1`` if ``N_hat = 0``, else
   ``w = min(lmax, ceil(2 sqrt(N_hat/L) / h))``, and the difference quotient
   ``d = (m(k) - m(k-w)) / (w h)``;
3. the output, a first-order sliding-mode filter with increments of at most
   ``gamma h``: ``x2 <- x2 + sat(d - x2, gamma h)``; ``x1 <- m(k)``.
"""

import math

import numba as nb


@nb.njit(cache=True, nogil=True, error_model="numpy")
def ored_filter(y, L, gstep, kbar, h, st, out1, out2):
    """Run the differentiator over a finite (n, m) block; ``st`` (m, 3 + kbar) is updated in place.

    ``st[j] = (x1, x2, count, m(k-kbar), ..., m(k-1))``: the estimates, the
    number of past samples held (at most ``kbar``) and those samples, oldest
    first. ``L`` bounds ``|f''|`` (unit/s^2), ``gstep = gamma*h`` is the
    largest increment of x2 per sample, ``h`` the period (s). The first
    sample of a stream (count 0) keeps the estimates of the state (its
    start) and enters the window; ``count`` must be a whole number in
    [0, kbar] (the caller checks a restored state). A quotient that overflows
    is written to x2 as it is (non-finite), for the caller to report. Work
    per sample: ``O(kbar**2)``; nothing is allocated.
    """
    n, m = y.shape
    curv = 0.5 * L * h * h
    base = 3 + kbar  # st[j, base - i] is the sample i periods back
    for k in range(n):
        for j in range(m):
            mk = y[k, j]
            cnt = int(st[j, 2])
            x1 = st[j, 0]
            x2 = st[j, 1]
            if cnt > 0:
                lmax = min(cnt, kbar)
                worst = 0.0  # 2 * N_hat
                for ell in range(2, lmax + 1):
                    chord = mk - st[j, base - ell]
                    for i in range(1, ell):
                        q = st[j, base - i] - mk + chord * (i / ell)
                        v = abs(q) - curv * (i * (ell - i))
                        if v > worst:
                            worst = v
                w = 1
                if worst > 0.0:
                    r = 2.0 * math.sqrt(0.5 * worst / L) / h  # compared as a float: it may be huge
                    w = lmax if r >= lmax else max(int(math.ceil(r)), 1)
                d = (mk - st[j, base - w]) / (w * h)
                e = d - x2
                if abs(e) <= gstep or not math.isfinite(d):
                    # an overflowing quotient is passed on, so that the caller reports it, not saturated away
                    x2 = d
                else:
                    x2 = x2 + math.copysign(gstep, e)
                x1 = mk
            for i in range(3, base - 1):
                st[j, i] = st[j, i + 1]
            if kbar > 0:
                st[j, base - 1] = mk
            st[j, 0] = x1
            st[j, 1] = x2
            st[j, 2] = min(cnt + 1, kbar)
            out1[k, j] = x1
            out2[k, j] = x2
