"""Whether timestamps are regular sampling: :func:`sampling_steps` and its tolerance :data:`REGULAR_RTOL`."""

from __future__ import annotations

import numpy as np

__all__ = ["sampling_steps", "REGULAR_RTOL"]

#: relative spread of the steps of a time column around their median within which sampling counts as regular
REGULAR_RTOL = 1e-3


def sampling_steps(t, rtol: float = REGULAR_RTOL) -> tuple[float, bool, int]:
    """The median step of timestamps ``t`` and whether every step is within ``rtol`` of it.

    Parameters
    ----------
    t : array_like, shape (n,), n >= 2
        Strictly increasing timestamps in seconds.
    rtol : float
        Tolerance relative to the median step (default :data:`REGULAR_RTOL`).

    Returns
    -------
    h : float
        The median of ``t[k] - t[k-1]`` (s).
    regular : bool
        ``max_k |t[k] - t[k-1] - h| <= rtol * h``: loggers' timestamps, with
        their rounding and small jitter, count as regular sampling at ``h``.
    k : int
        The row of the step farthest from ``h`` (``t[k] - t[k-1]``).
    """
    a = np.asarray(t, dtype=np.float64)
    dt = np.diff(a)
    if dt.size == 0:
        raise ValueError("sampling_steps needs at least two timestamps")
    h = float(np.median(dt))
    dev = np.abs(dt - h)
    k = int(np.argmax(dev))
    return h, bool(dev[k] <= rtol * h), k + 1
