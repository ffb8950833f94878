"""Kinks of a sampled signal: the samples where its slope changes abruptly.

A kink is a discontinuity of the first derivative of the signal, not of the
signal itself: a square wave switching an RC circuit (the capacitor voltage
is continuous, its derivative jumps at each edge), the corners of a triangle
wave. The reference-free tuning leaves the samples around kinks out of its
criterion, because a polynomial proxy fitted across one is wrong there
whatever the differentiator does.

One difference ``y[k] - y[k-1]`` compared with the noise is a poor detector:
when the switch falls between two samples the slope change is split over two
differences, and with many samples per time constant the change per sample
is smaller than the noise of one difference. :func:`find_kinks` compares
instead the slopes of least-squares lines (or parabolas) fitted to the
``L`` samples on each side of each sample, for several ``L``, which averages
the noise out while keeping the jump whole.
"""

from __future__ import annotations

import numpy as np

from .._validation import as_signal

#: (polynomial degree, samples per side) of the fits compared by :func:`find_kinks`. Degree 1 over long
#: sides resolves a small slope change in noise (many samples per time constant); degree 2 absorbs the
#: curvature of a fast exponential (a time constant of a few samples). Degree 2 over 12 or more samples is
#: left out: on a chirp it takes the curvature of the fast end, against the spread of the slow part, for kinks.
KINK_SETTINGS: tuple[tuple[int, int], ...] = ((1, 4), (1, 6), (1, 8), (1, 12), (1, 16), (2, 4), (2, 6), (2, 8))
#: robust standard deviations (1.4826 x MAD of the slope jump over the record) a kink must exceed
KINK_THRESHOLD = 8.0
#: marks of different settings at most this many samples apart are one kink (the strongest is kept)
KINK_MERGE = 2
#: a mark's |J| must exceed this many times the |J| L samples before and after it (a kink's J is 0 there)
KINK_SIDE_RATIO = 2.0
#: a mark's |J| must not exceed this many times that of the fits over L/2 samples (equal for a kink, 2 or 4 times
#: smaller for a smooth curvature)
KINK_GROWTH = 1.5


def _side_slope_weights(L: int, degree: int) -> np.ndarray:
    """FIR weights on ``y[k .. k+L-1]`` giving the slope, per sample, at ``t = k - 1/2`` of their LS fit."""
    t = np.arange(L) + 0.5  # sample times counted from k - 1/2
    return np.linalg.pinv(np.vander(t, degree + 1, increasing=True))[1]


def slope_jump(y, L: int, degree: int = 1) -> np.ndarray:
    r"""Jump of the local slope at each sample: right-hand fit minus left-hand fit.

    .. math::

        J[k] = \hat s_+(k) - \hat s_-(k), \qquad
        \hat s_\pm(k) = \frac{d p_\pm}{dt}\Big|_{t = k - 1/2},

    where :math:`p_+` is the least-squares polynomial of degree ``degree``
    through ``y[k], ..., y[k+L-1]`` and :math:`p_-` that through
    ``y[k-L], ..., y[k-1]``: the change of slope between samples ``k - 1``
    and ``k``. Both slopes are FIR filters of ``y`` (one convolution each).
    A straight line (degree 1) or a parabola (degree 2) gives J = 0 exactly
    (up to rounding); a kink of slope change ``D`` between ``k - 1`` and
    ``k`` gives ``J[k] = D``.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, r)
        Samples (any unit), finite; r independent records.
    L : int
        Samples per side, >= degree + 1.
    degree : int
        Degree of the fits, 1 or 2.

    Returns
    -------
    ndarray, shape like ``y``
        J in units of ``y`` per sample; 0 where a side has fewer than ``L``
        samples (``k < L`` or ``k > n - L``).
    """
    Y, one_d = _signal(y)
    if degree not in (1, 2):
        raise ValueError(f"degree must be 1 or 2, got {degree!r}")
    if int(L) != L or L < degree + 1:
        raise ValueError(f"L must be an integer >= degree + 1 = {degree + 1}, got {L!r}")
    L = int(L)
    J = _jump(Y, L, degree)
    return J[:, 0] if one_d else J


def _signal(y):
    Y, one_d = as_signal(y, "y")
    if not np.all(np.isfinite(Y)):
        i, j = (int(k) for k in np.argwhere(~np.isfinite(Y))[0])
        raise ValueError(f"y[{i}, {j}]={float(Y[i, j])!r} is not finite")
    return Y, one_d


def _jump(Y: np.ndarray, L: int, degree: int) -> np.ndarray:
    n, r = Y.shape
    J = np.zeros((n, r))
    if n < 2 * L:
        return J
    wr = _side_slope_weights(L, degree)
    for j in range(r):
        right = np.convolve(Y[:, j], wr[::-1], mode="valid")  # right[i] = slope at i - 1/2 of y[i : i+L]
        # the fit to y[i : i+L] seen from its right end (t = i + L - 1/2): the time-reversed weights, negated
        left = -np.convolve(Y[:, j], wr, mode="valid")
        J[L: n - L + 1, j] = right[L:] - left[: n - 2 * L + 1]
    return J


def find_kinks(y, threshold: float = KINK_THRESHOLD) -> np.ndarray:
    r"""Mark the kinks of ``y``: the first sample after each abrupt change of its slope.

    For each setting (degree, L) of :data:`KINK_SETTINGS` (degree 1 with
    L = 4, 6, 8, 12, 16 samples, degree 2 with L = 4, 6, 8), the slope jump
    :math:`J[k]` of :func:`slope_jump` (the slope of the fit to the L samples
    from ``k`` on minus that to the L samples before ``k``) marks sample
    ``k`` where

    .. math::

        |J[k]| > \mathrm{threshold} \cdot 1.4826\,
                 \mathrm{median}_i\,|J[i] - \mathrm{median}\,J|
        \quad\text{and}\quad
        |J[k]| = \max_{|i - k| \le L} |J[i]|,

    the median taken over the samples with L on each side, per record, and
    where J has the shape of a kink rather than of a smooth curvature: a
    kink's J is a pulse 2 L samples wide whose height does not depend on L,
    a smooth signal's J varies slowly and grows as
    :math:`L^{\mathrm{degree}+1}`, so a mark also needs

    .. math::

        |J[k]| > 2 \max(|J[k - L]|, |J[k + L]|)
        \quad\text{and}\quad
        |J[k]| \le 1.5\, |J_{L/2}[k]|

    (:data:`KINK_SIDE_RATIO`, :data:`KINK_GROWTH`; the second where the
    setting (degree, L/2) is one of them: L = 8, 12, 16 for degree 1 and
    L = 8 for degree 2). The
    marks of all settings are merged: marks at most :data:`KINK_MERGE`
    samples apart are one kink, marked where
    :math:`|J| / (1.4826\,\mathrm{MAD})` is largest. A record with
    fewer than ``2 L`` samples for every setting (fewer than 8 samples) has
    no kink. A noiseless record whose J is zero on most samples (a
    piecewise-linear signal) is judged against a floor of rounding error,
    ``1e-9`` times the largest ``|y|``, per sample.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, r)
        Samples at a uniform period (any unit), finite; r independent
        records, each searched on its own.
    threshold : float
        Robust standard deviations of J a kink must exceed, > 0.

    Returns
    -------
    ndarray of bool, shape like ``y``
        True at the first sample after each kink (a kink between samples
        ``k - 1`` and ``k`` marks ``k``).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(40.0)
    >>> np.flatnonzero(find_kinks(np.abs(t - 19.5))).tolist()
    [20]
    """
    Y, one_d = _signal(y)
    threshold = float(threshold)
    if not np.isfinite(threshold) or threshold <= 0:
        raise ValueError(f"threshold must be a finite number > 0, got {threshold!r}")
    n, r = Y.shape
    strength = np.zeros((n, r))  # the largest |J| / scale of the settings that mark each sample, 0 elsewhere
    # (r,): above the rounding error of J on a noiseless record (a few ulps of the largest |y| per weight
    # of the fits, which sum to a few units); 1000 ulps leaves the noise of any real record above it
    floor = 1e3 * np.finfo(np.float64).eps * np.max(np.abs(Y), axis=0)
    jumps = {}
    for degree, L in KINK_SETTINGS:
        if n < 2 * L:
            continue
        J = jumps[degree, L] = _jump(Y, L, degree)
        a = np.abs(J)
        core = J[L: n - L + 1]  # the samples with L on each side
        scale = np.maximum(1.4826 * np.median(np.abs(core - np.median(core, axis=0)), axis=0), floor)
        # a local maximum over +-L samples (the edges padded with 0: J is 0 there anyway)
        padded = np.pad(a, ((L, L), (0, 0)))
        local = np.lib.stride_tricks.sliding_window_view(padded, 2 * L + 1, axis=0).max(axis=-1)
        # a kink's J is a pulse 2L wide (zero L samples away); a smooth curvature's J varies slowly: the J L
        # samples on each side must be well below the peak
        side = np.zeros_like(a)
        side[L: n - L] = np.maximum(a[: n - 2 * L], a[2 * L:])
        z = np.divide(a, scale, out=np.zeros_like(a), where=scale > 0)  # a constant record: no kink
        keep = (z > threshold) & (a >= local) & (a > 0) & (a > KINK_SIDE_RATIO * side)
        if (degree, L // 2) in jumps and L % 2 == 0:
            # a kink's J does not depend on L; a smooth signal's grows as L^(degree + 1) (its curvature, or its
            # third derivative for parabolas): the fits over half as many samples must see about the same jump
            keep &= a <= KINK_GROWTH * np.abs(jumps[degree, L // 2])
        strength = np.where(keep, np.maximum(strength, z), strength)
    out = np.zeros((n, r), dtype=bool)
    for j in range(r):
        ks = np.flatnonzero(strength[:, j])
        if ks.size:
            # clusters of marks KINK_MERGE or fewer samples apart: one kink each, at its strongest mark
            cluster = np.cumsum(np.concatenate(([True], np.diff(ks) > KINK_MERGE))) - 1
            z = strength[ks, j]
            order = np.lexsort((-z, cluster))  # by cluster, the strongest first
            head = np.concatenate(([True], np.diff(cluster[order]) > 0))
            out[ks[order[head]], j] = True
    return out[:, 0] if one_d else out

