"""Error metrics of a derivative estimate against a reference."""

from __future__ import annotations

import numpy as np


def _pair(estimate, reference):
    e = np.asarray(estimate, dtype=np.float64)
    r = np.asarray(reference, dtype=np.float64)
    if e.shape != r.shape:
        raise ValueError(f"estimate shape {e.shape} differs from reference shape {r.shape}")
    if e.ndim != 1 or e.shape[0] < 2:
        raise ValueError(f"estimate must be 1-D with at least 2 samples, got shape {e.shape}")
    return e, r


def sse(estimate, reference, start: int | None = None, weights=None) -> float:
    """The paper's SSE: mean of squared errors over the second half.

    Footnote 2 of the paper: ``SSE = (1/n) * sum(err_l**2)`` over the samples
    ``l`` of the second half of the record (the steady state). The paper calls
    this mean a "sum"; it is a mean square error, in (unit/s)^2. Every SSE of
    sihd (the tuner's objective, ``sihd reproduce``, the benchmark) is this
    function or, in the tuner's population loop, the same sum in numba.

    For ``r`` records of the same length given as the columns of (n, r)
    arrays, the SSE of each column is taken over the same window and the
    result is their mean: ``mean_j mean_l (estimate[l, j] - reference[l, j])**2``.

    Parameters
    ----------
    estimate, reference : array_like, shape (n,) or (n, r)
        Derivative estimate and reference, same unit; r records of n samples.
    start : int, optional
        First sample scored; default ``n // 2``.
    weights : array_like, shape like ``estimate``, optional
        Non-negative finite weight of each sample (0 leaves a sample out).
        Each record's SSE is then the weighted mean
        ``sum_l w_l * err_l**2 / sum_l w_l`` over the scored samples (0 for a
        record whose scored weights are all 0); without weights it is the
        plain mean above.

    Returns
    -------
    float
        ``mean((estimate[start:] - reference[start:])**2)``, averaged over
        the records (columns) when there are several.

    Examples
    --------
    >>> sse([0.0, 0.0, 1.0, 3.0], [0.0, 0.0, 0.0, 0.0])
    5.0
    >>> sse([[0.0, 0.0], [0.0, 0.0], [1.0, 2.0], [3.0, 0.0]], [[0.0, 0.0]] * 4)
    3.5
    """
    e = np.asarray(estimate, dtype=np.float64)
    r = np.asarray(reference, dtype=np.float64)
    if e.shape != r.shape:
        raise ValueError(f"estimate shape {e.shape} differs from reference shape {r.shape}")
    if e.ndim not in (1, 2) or e.shape[0] < 2:
        raise ValueError(f"estimate must have shape (n,) or (n, r) with n >= 2, got shape {e.shape}")
    i0 = _start(e.shape[0], start)
    d = e[i0:] - r[i0:]
    if weights is None:
        with np.errstate(over="ignore"):  # an error beyond 1e154 squares to inf: the SSE is inf, as it should be
            return float(np.mean(np.mean(d * d, axis=0)))
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != e.shape:
        raise ValueError(f"weights shape {w.shape} differs from estimate shape {e.shape}")
    if not (np.all(np.isfinite(w)) and np.all(w >= 0.0)):
        raise ValueError("weights must be finite and >= 0")
    w = w[i0:]
    num = np.sum(w * (d * d), axis=0)
    den = np.sum(w, axis=0)
    per = np.divide(num, den, out=np.zeros_like(num, dtype=np.float64), where=den > 0.0)
    return float(np.mean(per))


def _start(n: int, start) -> int:
    i0 = n // 2 if start is None else int(start)
    if not 0 <= i0 < n:
        raise ValueError(f"start={start!r} must be in [0, {n - 1}]")
    return i0


def rms(x, start: int | None = None) -> float:
    """Root mean square of ``x[start:]`` (default: the second half).

    Parameters
    ----------
    x : array_like, shape (n,), n >= 2
    start : int, optional
        First sample used; default ``n // 2``.

    Examples
    --------
    >>> rms([9.0, 9.0, 3.0, -4.0])
    3.5355339059327378
    """
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1 or a.shape[0] < 2:
        raise ValueError(f"x must be 1-D with at least 2 samples, got shape {a.shape}")
    i0 = _start(a.shape[0], start)
    return float(np.sqrt(np.mean(a[i0:] * a[i0:])))


def finite_rms(x, start: int | None = None) -> float:
    """Root mean square of the finite values of ``x[start:]``, every record pooled.

    The figure the command line reports for a whole file: samples where an
    estimate is missing or overflowed (NaN, +-inf) are left out instead of
    making the result NaN, and the records (columns) of an (n, r) array are
    pooled into one mean (unlike :func:`sse`, which averages per-record
    means).

    Parameters
    ----------
    x : array_like, shape (n,) or (n, r)
        Values (an error, a reference), n >= 1.
    start : int, optional
        First sample used, in [0, n - 1]; default ``n // 2``.

    Returns
    -------
    float
        ``sqrt(mean(v**2))`` over the finite values ``v`` of ``x[start:]``;
        NaN when none is finite.

    See Also
    --------
    rms : the same for a finite 1-D record.
    rmse : the root of the paper's SSE.

    Examples
    --------
    >>> finite_rms([9.0, 9.0, 3.0, float("nan"), -4.0], start=2)
    3.5355339059327378
    >>> finite_rms([[1.0, 1.0], [3.0, 4.0]], start=1)
    3.5355339059327378
    """
    a = np.asarray(x, dtype=np.float64)
    if a.ndim not in (1, 2) or a.shape[0] < 1:
        raise ValueError(f"x must have shape (n,) or (n, r) with n >= 1, got shape {a.shape}")
    seg = a[_start(a.shape[0], start):]
    ok = np.isfinite(seg)
    if not ok.all():
        seg = seg[ok]
    if seg.size == 0:
        return float("nan")
    return float(np.sqrt(np.mean(seg * seg)))


def rmse(estimate, reference, start: int | None = None) -> float:
    """Root mean square error over the second half: ``sqrt(sse(...))``.

    Same scoring window as :func:`sse` (footnote 2 of the paper); unit of
    the derivative (unit/s).

    Examples
    --------
    >>> rmse([0.0, 0.0, 3.0, 4.0], [0.0, 0.0, 0.0, 0.0])
    3.5355339059327378
    """
    return float(np.sqrt(sse(estimate, reference, start)))


def nrmse(estimate, reference, start: int | None = None) -> float:
    """RMSE divided by the RMS of the reference over the same window.

    1.0 is the score of the always-zero estimate; lower is better. Raises
    ValueError if the reference is identically zero there.
    """
    e, r = _pair(estimate, reference)
    den = rms(r, start)
    if not den > 0:
        raise ValueError("the reference is zero over the scoring window: nrmse is undefined")
    return rmse(e, r, start) / den


def peak_error(estimate, reference, start: int | None = None) -> float:
    """Largest absolute error ``max |estimate - reference|`` over ``[start:]``.

    Examples
    --------
    >>> peak_error([0.0, 5.0, 1.0, -2.0], [0.0, 0.0, 0.0, 0.0])
    2.0
    """
    e, r = _pair(estimate, reference)
    i0 = _start(e.shape[0], start)
    return float(np.max(np.abs(e[i0:] - r[i0:])))


def aligned_errors(estimate, reference, max_lag: int, start: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Mean squared error of the estimate against the reference shifted by each lag.

    For every integer lag ``L`` in ``[-max_lag, max_lag]`` this is the mean
    of ``(estimate[k] - reference[k - L])**2`` over the same samples ``k``
    for every lag: ``k`` in ``[max(start, max_lag), n - max_lag)``. A
    positive L means the estimate lags (comes after) the reference.

    Parameters
    ----------
    estimate, reference : array_like, shape (n,)
    max_lag : int
        Largest shift tried, in samples, ``0 <= max_lag`` and
        ``max(start, max_lag) < n - max_lag``.
    start : int, optional
        First sample scored (default ``n // 2``).

    Returns
    -------
    lags : ndarray of int, shape (2*max_lag + 1,)
    mse : ndarray, same shape, (unit/s)^2
    """
    e, r = _pair(estimate, reference)
    n = e.shape[0]
    i0 = _start(n, start)
    if isinstance(max_lag, bool) or not isinstance(max_lag, (int, np.integer)) or max_lag < 0:
        raise ValueError(f"max_lag={max_lag!r} must be a non-negative integer")
    L = int(max_lag)
    k0 = max(i0, L)
    k1 = n - L
    if not k0 < k1:
        raise ValueError(f"max_lag={L} leaves no sample to score (n={n}, start={i0})")
    lags = np.arange(-L, L + 1)
    mse = np.empty(lags.size)
    seg = e[k0:k1]
    for i, lag in enumerate(lags):
        d = seg - r[k0 - lag:k1 - lag]
        mse[i] = np.mean(d * d)
    return lags, mse


def effective_delay(estimate, reference, max_lag: int, start: int | None = None) -> int:
    """Integer lag (samples) that best aligns the estimate with the reference.

    The lag of :func:`aligned_errors` with the smallest mean squared error
    (the smallest absolute lag among ties). Positive: the estimate is late.

    Examples
    --------
    >>> import numpy as np
    >>> ref = np.sin(np.arange(400) * 0.05)
    >>> est = np.concatenate([np.zeros(3), ref[:-3]])   # ref delayed by 3 samples
    >>> effective_delay(est, ref, max_lag=10)
    3
    """
    lags, mse = aligned_errors(estimate, reference, max_lag, start)
    best = np.flatnonzero(mse <= mse.min())
    return int(lags[best[np.argmin(np.abs(lags[best]))]])


def delay_compensated_rmse(estimate, reference, max_lag: int, start: int | None = None) -> tuple[int, float]:
    """The effective delay and the RMSE once the estimate is shifted back by it.

    Returns
    -------
    (lag, rmse) : (int, float)
        ``lag`` as :func:`effective_delay`; ``rmse`` the square root of the
        aligned mean squared error at that lag (unit/s).
    """
    lags, mse = aligned_errors(estimate, reference, max_lag, start)
    best = np.flatnonzero(mse <= mse.min())
    i = best[np.argmin(np.abs(lags[best]))]
    return int(lags[i]), float(np.sqrt(mse[i]))


def noise_gain(output, noise_rms: float, start: int | None = None) -> float:
    """Output RMS on a noise-only input, per unit of input noise RMS.

    Feed a differentiator zero-mean noise alone (no signal); the RMS of its
    derivative estimate over ``[start:]`` divided by the RMS of the noise is
    its noise gain, in 1/s (the backward difference of white noise has
    ``sqrt(2)/h``).

    Parameters
    ----------
    output : array_like, shape (n,)
        Derivative estimate on the noise-only input (unit/s).
    noise_rms : float
        RMS of the input noise (unit), > 0.
    """
    s = float(noise_rms)
    if not (np.isfinite(s) and s > 0):
        raise ValueError(f"noise_rms={noise_rms!r} must be finite and > 0")
    return rms(output, start) / s
