"""How a stream starts: from its first sample, from the start-up fit, or channel by channel.

Three starts of the state of :class:`~sihd.base.Differentiator`: from the
first sample (the default, ``init="first"``); from a least-squares fit of
the first ``init_samples`` samples (``init="fit"``), each of them run as
the first sample of a stream started from the fit so far; and, with
``nan_policy="predict"``, each channel from its own first non-NaN sample.

A mixin of :class:`~sihd.base.Differentiator`, not module functions: these
are steps of ``process()`` on the object's own state, which call the hooks
a method implements (``_init_state``, ``_run``) and which a method may
extend in turn (``_ensure_state``). The mixin holds no attributes of its
own and no constructor: the stream's state, clock and start-up buffer are
set by the constructor and ``reset()`` of :mod:`sihd.base`.
"""

from __future__ import annotations

import math

import numpy as np

from ._status import status_error
from .kernels.sample import BAD_INF, BAD_NAN

#: the timestamps of a regularly sampled block: none
NO_TIMES = np.empty(0, dtype=np.float64)


class StartUp:
    """The starts of a stream's state: first sample, start-up fit, each channel from its first sample."""

    def _ensure_state(self, y2: np.ndarray) -> None:
        """Start the stream from the first row of the (n, m) block ``y2``, or check its channel count.

        The state is :meth:`_init_state` of that row and of the values given to
        ``reset()``; without a given x1 the row must be finite.
        """
        m = y2.shape[1]
        st = self._st
        if st is not None:
            if st.shape[0] != m:
                raise ValueError(
                    f"y has {m} channel(s) but this stream has {st.shape[0]}; "
                    "call reset() to start a stream with another channel count"
                )
            return
        for q, v in enumerate(self._pending):
            if v is not None and np.ndim(v) == 1 and np.shape(v)[0] != m:
                raise ValueError(f"reset(x{q + 1}=...) has {np.shape(v)[0]} values but y has {m} channel(s)")
        y0 = y2[0]
        if self._pending[0] is None:
            bad = np.flatnonzero(~np.isfinite(y0))
            if bad.size:
                raise ValueError(
                    f"the first sample y[0] (channel {bad[0]}) is {float(y0[bad[0]])!r}: the state starts "
                    "from the first sample, so it must be finite (or call reset(x1=...) first)"
                )
        self._set_state(np.ascontiguousarray(self._init_state(y0, *self._pending), dtype=np.float64))
        if self.band is not None:
            # the last sample sent before the stream's first row: the x1 given to reset(), else that row
            x1 = self._pending[0]
            self._sent = (np.array(y0, dtype=np.float64) if x1 is None
                          else np.broadcast_to(np.asarray(x1, dtype=np.float64), (m,)).copy())

    def _fit_start(self, y2: np.ndarray, tt: np.ndarray) -> np.ndarray:
        """A block while the start-up fit of ``init="fit"`` runs, NaN rows before the first sample first.

        With ``nan_policy="predict"``, rows in which every channel is NaN
        before the stream's first sample get NaN estimates and are not part
        of the fit: from its first sample on, the stream is, bit for bit, one
        started there. Channels whose first samples are in different rows
        are refused (the fit is one for all channels).
        """
        if not (self._st is None and not self._fit_buf and self.nan_policy == "predict"
                and self._pending[0] is None and np.isnan(y2[0]).any()):
            return self._start_up(y2, tt)
        has = ~np.isnan(y2)
        n = y2.shape[0]
        out = np.full((n, y2.shape[1], self.n_estimates), np.nan)
        if not has.any():  # no sample yet: no state, no estimate
            return out
        first = np.where(has.any(axis=0), np.argmax(has, axis=0), n)  # n: no sample in this block
        k0 = int(first.min())
        late = np.flatnonzero(first > k0)
        if late.size:
            j = int(late[0])
            which = f"row {int(first[j])}" if first[j] < n else "no row of this block"
            raise ValueError(
                f"channel {j} of y has its first sample in {which}, channel {int(np.argmin(first))} in row {k0}: "
                "with init='fit' the start-up fit is shared by the channels, so they must start in the same row "
                "(run the channels as separate streams, or use init='first')")
        out[k0:] = self._start_up(y2[k0:], tt[k0:] if tt.shape[0] else tt)
        return out

    def _start_up(self, y2: np.ndarray, tt: np.ndarray) -> np.ndarray:
        """The samples of the start-up fit of ``init="fit"``, then the rest of the block as usual.

        On an exception the stream is left as it was before the call.
        """
        buf = self._fit_buf
        st = self._st
        saved = (len(buf), None if st is None else st.copy(), self._t_last, self._h_last)
        try:
            return self._start_up_block(y2, tt)
        except BaseException:
            n_buf, st, self._t_last, self._h_last = saved
            self._fit_buf = buf[:n_buf]
            self._set_state(st)
            raise

    def _start_up_block(self, y2: np.ndarray, tt: np.ndarray) -> np.ndarray:
        """:meth:`_start_up` without the restore on an exception."""
        self._ensure_state(y2)
        n, m = y2.shape
        buf = self._fit_buf
        n0 = min(n, self.init_samples - len(buf))
        out = np.empty((n, m, self.n_estimates))
        for i in range(n0):
            row = y2[i]
            bad = np.flatnonzero(np.isinf(row) | (np.isnan(row) & (self.nan_policy == "raise")))
            if bad.size:
                j = bad[0]
                raise status_error(BAD_INF if np.isinf(row[j]) else BAD_NAN, i, j, y2)
            buf.append((row.copy(), float(tt[i]) if tt.shape[0] else None))
            vals = start_fit(buf, self.h, self.n_estimates, self.reset_at, sigma=self.init_noise)
            # channel by channel: a channel's state is then the one it has in a stream of its own
            st = np.concatenate([self._init_state(row[j:j + 1], *(v[j:j + 1] for v in vals)) for j in range(m)])
            self._set_state(np.ascontiguousarray(st, dtype=np.float64))
            # the sample is run as the first one of a stream (nominal period), from the fit
            self._h_last = self.h
            x = self._run(row[np.newaxis, :], NO_TIMES, math.nan)
            out[i] = np.stack(x, axis=-1)[0] if isinstance(x, tuple) else x[0]
            if tt.shape[0]:
                self._t_last = float(tt[i])
            elif not math.isnan(self._t_last):
                self._t_last += self.h
        self._h_last = self.h
        if len(buf) == self.init_samples:
            self._fit_buf = None
        if n0 < n:
            out[n0:] = self._block(y2[n0:], tt[n0:] if tt.shape[0] else tt)
        return out

    def _start_at_first_sample(self, y2: np.ndarray):
        """Start a stream whose first rows hold NaN (``nan_policy="predict"``).

        The rule: each channel's state starts from its first non-NaN sample,
        and its estimates before that sample are NaN; from that sample on
        they are, bit for bit, those of a stream started there. Rows in which
        every channel is NaN are skipped (the stream starts at the first row
        with a sample); a channel that starts later is run as a stream of its
        own from its first sample, and its state row taken from it. Returns None when
        the block holds no sample at all (the stream is not started), else
        ``(k0, late)``: the first row with a sample and the ``(channel, row)``
        pairs of the channels that start after it.
        """
        has = ~np.isnan(y2)
        if not has.any():
            return None
        first = np.argmax(has, axis=0)
        empty = np.flatnonzero(~has.any(axis=0))
        if empty.size:
            raise ValueError(f"channel {int(empty[0])} of y has no sample (all NaN) in the first block while other "
                             "channels have: each channel's state starts from its first sample")
        k0 = int(first.min())
        y0 = y2[first, np.arange(y2.shape[1])]
        self._ensure_state(y0[np.newaxis, :])
        late = tuple((j, int(k)) for j, k in enumerate(first) if k > k0)
        return k0, late

    def _channel_from(self, j: int, y: np.ndarray, t):
        """Estimates and final state row of channel ``j`` run as a stream of its own on ``y`` (and ``t``)."""
        sub = type(self)(h=self.h, nan_policy=self.nan_policy, band=self.band, **self._params)
        names = ["x1", "x2"] + [f"x{q}" for q in range(3, self.n_estimates + 1)]
        given = {name: (v[j] if np.ndim(v) == 1 else v) for name, v in zip(names, self._pending) if v is not None}
        sub.reset(**given)
        est = sub.process(y, t)
        return est.x, sub._st[0]


def start_fit(buf, h: float, k: int, at: int, first: bool = False, sigma: float | None = None) -> tuple:
    """The values of the start-up fit: ``k`` (m,) arrays, the fit and its derivatives 1..k-1.

    ``buf`` holds the samples so far as ``(row, time or None)`` pairs (a
    missing time is one period ``h`` from its neighbour). For each channel,
    the least-squares polynomial of degree ``min(k - 1, j)`` through its
    ``j + 1`` finite samples (in the variable ``s = (t - t_last)/(h*span)``,
    span the length of the window in periods, for conditioning) is evaluated
    with its derivatives at ``t_last + at*h`` (``first``: at
    ``t_first + at*h``); derivatives above the degree are 0. With ``sigma``
    (the noise's standard deviation, unit of y), each derivative
    ``x_q = g_q . y`` (q >= 1) is shrunk to
    ``x_q * max(0, 1 - sigma**2 |g_q|**2 / x_q**2)``: its noise variance
    ``sigma**2 |g_q|**2`` is taken off its square (positive part), so that a
    derivative that does not stand out of its noise is 0.
    The sums run in sample order whatever the channel count, so a channel's
    values do not depend on the others.
    """
    times = [t for _, t in buf]
    known = [i for i, t in enumerate(times) if t is not None]
    if known:
        for i in range(len(times)):
            if times[i] is None:
                near = min(known, key=lambda q: abs(q - i))
                times[i] = times[near] + (i - near) * h
    else:
        times = [i * h for i in range(len(times))]
    tau = (np.array(times) - times[-1]) / h
    span = max(1.0, -float(tau[0]))
    s = tau / span
    Y = np.array([r for r, _ in buf])
    finite = np.isfinite(Y)
    m = Y.shape[1]
    out = np.zeros((k, m))
    s_at = (at + (float(tau[0]) if first else 0.0)) / span
    groups = {}
    for j in range(m):
        groups.setdefault(finite[:, j].tobytes(), []).append(j)
    for key, cols in groups.items():
        rows = np.flatnonzero(finite[:, cols[0]])
        deg = min(k - 1, rows.size - 1)
        V = np.vander(s[rows], deg + 1, increasing=True)
        W = np.linalg.pinv(V)  # (deg+1, npts): coefficients = W @ y
        # row q of E: the q-th derivative in t of sum_p c_p s^p at s_at
        E = np.zeros((k, deg + 1))
        for q in range(min(k, deg + 1)):
            for pw in range(q, deg + 1):
                E[q, pw] = math.perm(pw, q) * s_at ** (pw - q) / (span * h) ** q
        G = E @ W
        acc = np.zeros((k, len(cols)))
        for i, r in enumerate(rows):
            acc += G[:, i:i + 1] * Y[r, cols][np.newaxis, :]
        if sigma:
            for q in range(1, min(k, deg + 1)):  # rows above the degree are 0 already
                # r = sigma |g_q| / |x_q|, the noise's share of the value, formed as ratios (no square
                # of sigma or of the weights, which overflow or underflow first)
                g = np.abs(G[q])
                top = float(g.max())
                if top == 0.0:  # the fit does not weigh the samples for this value: it is 0, noiseless
                    continue
                norm = top * math.sqrt(float(np.sum((g / top) ** 2)))
                mag = np.abs(acc[q])
                with np.errstate(divide="ignore", over="ignore"):
                    r = np.where(mag > 0.0, (sigma / np.where(mag > 0.0, mag, 1.0)) * norm, np.inf)
                acc[q] = np.where(r < 1.0, acc[q] * (1.0 - np.minimum(r, 1.0) ** 2), 0.0)
        out[:, cols] = acc
    return tuple(out[q] for q in range(k))


