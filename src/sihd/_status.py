"""What the status of a loop (:mod:`sihd.kernels.sample`) tells the user: one map, one function.

A loop stops at the first sample it cannot use and returns its status with
the sample's index; the differentiator then raises the exception below,
naming the sample (``y[k]`` for one channel, ``y[k, j]`` for several) and
its value. The start-up of a stream (:mod:`sihd._startup`) raises the same
messages for the samples it refuses before any loop runs.
"""

from __future__ import annotations

import math

import numpy as np

from .kernels.sample import BAD_INF, BAD_NAN, BAD_OVERFLOW, BAD_STEP

__all__ = ["status_error"]

#: status -> (exception class, message); ``{where}`` is ``y[k]`` or ``y[k, j]``, ``{value}`` the
#: sample, ``{overflow}`` the differentiator's own text (it names the method and what to change),
#: ``{which}`` the timestamps differenced, ``{step}`` the step (s) and ``{needs}`` the range it must lie in
MESSAGES = {
    BAD_NAN: (ValueError, "{where}={value!r} is NaN; pass nan_policy='predict' to treat NaN samples as missing"),
    BAD_INF: (ValueError, "{where}={value!r} is infinite; infinite samples are always rejected"),
    BAD_OVERFLOW: (OverflowError, "{overflow}"),
    BAD_STEP: (ValueError, "the step {which} = {step} s is out of range: {needs}"),
}


def status_error(status: int, k: int, j: int, y: np.ndarray, *, overflow: str = "", t=None,
                 t_prev: float = math.nan, needs: str = "") -> Exception:
    """The exception for ``status`` at sample ``k`` of channel ``j`` (returned, for the caller to raise).

    Parameters
    ----------
    status : int
        ``BAD_NAN``, ``BAD_INF``, ``BAD_OVERFLOW`` or ``BAD_STEP``.
    k, j : int
        The sample and the channel the loop stopped at.
    y : ndarray, shape (n, m)
        The block of samples.
    overflow : str
        For ``BAD_OVERFLOW``: the message, which names the method.
    t : ndarray, shape (n,), optional
        For ``BAD_STEP``: the timestamps (s) of the block; the step into
        sample ``k`` is ``t[k] - t[k - 1]``, or ``t[0] - t_prev`` for
        ``k = 0`` (``t_prev``: the last timestamp already processed).
    needs : str
        For ``BAD_STEP``: what the method needs, e.g. ``"AlphaBeta needs
        every step in [1e-150, 1e+150] s"``.

    Returns
    -------
    ValueError or OverflowError
    """
    kind, text = MESSAGES[status]
    if status == BAD_STEP:
        if k > 0:
            a, b, which = float(t[k]), float(t[k - 1]), f"t[{k}] - t[{k - 1}]"
        else:
            a, b, which = float(t[0]), float(t_prev), "t[0] - (the last timestamp already processed)"
        return kind(text.format(which=which, step=f"{a!r} - {b!r} = {a - b!r}", needs=needs))
    where = f"y[{k}]" if y.shape[1] == 1 else f"y[{k}, {j}]"
    return kind(text.format(where=where, value=float(y[k, j]), overflow=overflow))
