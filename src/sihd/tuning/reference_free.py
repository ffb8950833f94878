"""Tuning without a reference, with the criterion's window and the method chosen from the data.

The reference-free criterion of :mod:`sihd.tuning.criteria` compares a candidate's
causal estimate with a future-only proxy: the derivative of the degree-3
least-squares polynomial through the next ``window`` samples. Its error
against the true derivative has two parts: the proxy's noise, of variance
``sigma**2 * ||w_W||**2 / h**2`` (``w_W`` the proxy's weights,
:func:`sihd.tuning.criteria.proxy_weights`), which falls as ``W**-3``; and its
polynomial bias, which grows as ``W**3`` for a smooth signal. A window of 10
samples suits a signal that changes over tens of samples; on an oversampled
one (thousands of samples per period) its noise swamps the differences
between candidates and the tuner fits the noise.

:func:`choose_window` estimates both parts from the signal and returns the
window of least proxy error. :func:`tune_reference_free` tunes each method of
a short list with that window and returns the best by the criterion (the
criterion is the same function of the same proxy for every method, so the
scores compare). With ``startup=True`` (what :func:`sihd.tuning.default_tuning`
runs without a method) :func:`choose_start` also chooses each tuned method's
start, from the first sample or from a start-up fit, by the criterion over
every sample, the methods are compared over every sample, and
:func:`lower_gain` lowers the chosen method's gain while the criterion stays
within the proxy's noise (``python benchmarks/studies/causal_suite.py``
measures the result against PyNumDiff's Kalman filter).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from .. import metrics
from . import criteria
from .._validation import POSITIVE, Range, as_signal, check_int, check_real
from ..methods import get_method
from ._search import _tune_one
from .kinks import find_kinks
from .objectives import SSEObjective, records
from .options import DEOptions, as_options

__all__ = ["choose_window", "choose_start", "lower_gain", "tune_reference_free", "REFERENCE_FREE_METHODS",
           "REFERENCE_FREE_OPTIONS", "WINDOW_MAX", "START_FIT_SAMPLES", "reference_free_options", "start_noise"]

#: the methods :func:`tune_reference_free` tries when ``method`` is None, in this order
REFERENCE_FREE_METHODS = ("sihd2", "sihd3", "sihd4")
#: the search of :func:`tune_reference_free` when ``options`` is None: 40 generations of 12 candidates per
#: searched parameter, seed 0 (fewer than :class:`DEOptions`'s 60 of 16: up to three methods are tuned)
REFERENCE_FREE_OPTIONS = DEOptions(maxiter=40, popsize=12, seed=0)
#: largest window :func:`choose_window` returns, in samples
WINDOW_MAX = 4096
#: the lengths of the start-up fit (``init="fit"``, ``init_samples``) :func:`choose_start` tries beside the
#: start from the first sample, those up to a tenth of the record (longer fits, up to 400 samples, were never
#: chosen on PyNumDiff's problems at dt = 0.001 s: ``python benchmarks/studies/causal_suite.py --dts 0.001``)
START_FIT_SAMPLES = (3, 4, 5, 6, 8, 10, 15, 20, 30)
#: :func:`lower_gain`: the gain ``mu`` is halved up to this many times
GAIN_HALVINGS = 10
#: :func:`lower_gain`: a lower gain is kept while its criterion exceeds the tuned one's by less than this many
#: standard deviations of the proxy's noise term (0.25 on PyNumDiff's problems at dt = 0.01 s, seeds 0-2:
#: 0.1 left the noisiest records as tuned, 0.5 lowered the gain of some at noise 0.1 too far)
GAIN_BAND = 0.25


def _proxy_noise_gain(window: int, degree: int) -> np.ndarray:
    return criteria.proxy_weights(window, degree)


def _convolve_valid(a, b):
    """The convolution of ``a`` (n,) with ``b`` (k,), k <= n, where they overlap fully, (n - k + 1,).

    Computed as ``scipy.signal.fftconvolve(a, b, mode="valid")`` computes it
    for k >= 2 (the product of real FFTs of the next fast length), with
    :mod:`scipy.fft` alone: importing :mod:`scipy.signal` takes about a second.
    """
    from scipy import fft

    n, k = a.shape[0], b.shape[0]
    full = n + k - 1
    size = fft.next_fast_len(full, True)
    out = fft.irfftn(fft.rfftn(a, [size], axes=[0]) * fft.rfftn(b, [size], axes=[0]), [size], axes=[0])
    return out[k - 1: n]


def choose_window(y, h: float, degree: int = criteria.DEGREE_DEFAULT, *, max_window: int | None = None) -> int:
    """The window (samples) of least estimated proxy error for the reference-free criterion.

    The criterion's error has two parts that depend on the window W. The
    proxy's noise adds a constant to every candidate's score; what it changes
    between candidates is its sampling fluctuation, of order
    ``F(W) = sigma**2 * ||w_W||**2 / h**2 * W / m`` (m scored samples,
    correlated over W). The proxy's polynomial bias ``b(W)`` is correlated
    with a candidate's lag, and shifts the optimum. The window returned
    minimizes ``F(W) + b(W)**2`` over a doubling grid from 10 up to
    ``min(WINDOW_MAX, n // 20)``, where

        b(W)**2 ~ (8/7)**2 * (mean((d_W - d_{W/2})**2) - sigma**2 * ||w_W - w_{W/2}||**2 / h**2)

    (``d_W`` the proxy of window W, :func:`sihd.tuning.criteria.future_derivative_proxy`;
    ``sigma`` the noise standard deviation, :func:`sihd.tuning.criteria.noise_std`;
    the subtracted term is the exact noise variance of the difference; the
    bias of a degree-3 extrapolation grows as ``W**3``, so ``d_{W/2}``'s is
    1/8 of ``d_W``'s). The bias is resolved at the first window where that
    excess stands out of twice its sampling fluctuation; below it, it is
    extrapolated as ``W**6``. When no bias is resolved, the largest window
    of the grid is returned.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, r)
        Signal, finite.
    h : float
        Sampling period in seconds, > 0.
    degree : int
        Degree of the proxy's polynomial (the criterion's), 1 to 5.
    max_window : int, optional
        Upper limit of the grid, an integer >= 10 (default
        ``min(WINDOW_MAX, n // 20)``).

    Returns
    -------
    int
        A window in samples, >= 10 (the criterion's default when the signal
        is too short for a longer one).
    """
    arr, _ = as_signal(y, "y")
    if not np.all(np.isfinite(arr)):
        raise ValueError("y must be finite to choose the window of the reference-free criterion")
    h = check_real("h", h, POSITIVE)
    degree = check_int("degree", degree, 1, 5)
    Y = arr.reshape(arr.shape[0], -1)
    n = Y.shape[0]
    top = min(WINDOW_MAX, n // 20)
    if max_window is not None:
        top = min(top, check_int("max_window", max_window, criteria.WINDOW_DEFAULT))
    base = criteria.WINDOW_DEFAULT
    if top < 2 * base:
        return base
    sigma = criteria.noise_std(Y, base, degree)
    grid = [base]
    while grid[-1] * 2 <= top:
        grid.append(grid[-1] * 2)

    def proxy(W):
        w = _proxy_noise_gain(W, degree)
        m = n - W
        # d[j] = sum_i w[i] * y[j + 1 + i] / h, j = 0 .. n - W - 1
        out = np.stack([_convolve_valid(Y[1:, c], w[::-1])[:m] for c in range(Y.shape[1])], axis=1)
        return out / h, w

    prev_d, prev_w = proxy(grid[0])
    fluct = {grid[0]: sigma * sigma * float(np.dot(prev_w, prev_w)) / (h * h) * grid[0] / prev_d.shape[0]}
    first_sig = None  # (W, bias**2) of the smallest window whose bias stands out of its noise
    for W in grid[1:]:
        d, w = proxy(W)
        m = d.shape[0]
        wp = np.zeros(W)
        wp[: prev_w.size] = prev_w
        noise_diff = sigma * sigma * float(np.dot(w - wp, w - wp)) / (h * h)
        fluct[W] = sigma * sigma * float(np.dot(w, w)) / (h * h) * W / m
        excess = metrics.sse(d, prev_d[:m], start=0) - noise_diff  # mean square difference of the proxies
        # the mean of diff**2 fluctuates by about noise_diff*sqrt(2*W/m) (m samples, correlated over W)
        if excess > 2.0 * noise_diff * math.sqrt(2.0 * W / m):
            first_sig = (W, (8.0 / 7.0) ** 2 * excess)
            break
        prev_d, prev_w = d, w
    if first_sig is None:  # no bias resolved up to the largest window: the least noisy
        return int(max(fluct))
    W1, b1 = first_sig

    def cost(W):  # the criterion's sampling fluctuation plus the squared bias, extrapolated as W**6
        return fluct[W] + b1 * (W / W1) ** 6

    return int(min((W for W in fluct if W < W1), key=cost, default=grid[0]))


def _whole_record_criterion(method, y, h, proxy, weights, degree):
    """What :func:`choose_start` and :func:`lower_gain` score with: ``(Y, run, crit, noise)``.

    ``run(kwargs)`` is the estimate x2 (m, r) of ``method`` built with
    ``kwargs`` on the records ``Y`` (None when it fails or is not finite);
    ``crit(x2)`` the criterion over every sample,
    ``mean_j w_j (x2[j] - d[j])**2 / mean_j w_j``; ``noise(x2, x_ref)`` the
    standard deviation of the proxy's noise term in the difference of two
    such criteria, ``2 * sqrt(s2 * D * window / m)`` (``D`` the weighted mean
    square of ``x2 - x_ref``, ``s2`` the proxy's noise variance).
    """
    Y = records(y, "y")
    h = check_real("h", h, POSITIVE)
    d = np.asarray(proxy, dtype=np.float64)
    d = d.reshape(d.shape[0] if d.ndim else 0, -1)
    m = d.shape[0]
    window = Y.shape[0] - m
    if d.shape[1] != Y.shape[1] or not 1 <= window < Y.shape[0]:
        raise ValueError(f"proxy has shape {d.shape} for y of shape {Y.shape}: it must be (n - window, r), "
                         "the criterion's proxy of y (sihd.tuning.criteria.future_derivative_proxy)")
    w = np.ones_like(d) if weights is None else records(weights, "weights")[:m]
    wsum = float(np.sum(w))
    s2 = criteria.proxy_noise_variance(Y, h, window, degree)
    cls = get_method(method)

    def run(kwargs):
        try:
            with np.errstate(all="ignore"):
                x2 = np.asarray(cls(h=h, **kwargs).process(Y).x2, dtype=np.float64).reshape(Y.shape)[:m]
        except (ValueError, OverflowError, FloatingPointError, ZeroDivisionError, np.linalg.LinAlgError):
            return None
        return x2 if np.all(np.isfinite(x2)) else None

    def crit(x2):
        return float(np.sum(w * (x2 - d) ** 2) / wsum)

    def noise(x2, x_ref):
        return 2.0 * math.sqrt(s2 * float(np.sum(w * (x2 - x_ref) ** 2) / wsum) * window / m)

    return Y, run, crit, noise


def start_noise(y) -> float:
    """The noise level :func:`choose_start` shrinks its fits' derivatives by (``init_noise``), unit of y.

    :func:`sihd.tuning.criteria.noise_std` of the records ``y`` (n, r), one
    for all channels: the quietest channel's, so that no channel loses
    derivatives its own noise would leave it; 0 for fewer samples than the
    estimate's window.
    """
    Y = records(y, "y")
    if Y.shape[0] < criteria.WINDOW_DEFAULT:
        return 0.0
    return min(criteria.noise_std(Y[:, j]) for j in range(Y.shape[1]))


def choose_start(method: str, params: dict, y, h: float, proxy, weights=None, *,
                 degree: int = criteria.DEGREE_DEFAULT, fit_samples=START_FIT_SAMPLES,
                 init_noise: float | None = None) -> tuple[dict, float]:
    """The start of a tuned method of least reference-free criterion over every sample.

    The tuning scores the criterion from ``n // 10`` on, after the start-up;
    an RMSE over the whole record counts the start-up too, where a method
    started from the first sample (``init="first"``: derivatives 0) may be
    far off for tens of samples. The candidates are that start and the
    start-up fit (``init="fit"``) of each length of ``fit_samples``, its
    derivatives shrunk by the record's noise level (``init_noise`` =
    :func:`sihd.tuning.criteria.noise_std` of ``y``, of its quietest channel
    when it has several: the first estimates of
    a growing fit are fits of 2, 3, ... noisy samples, whose derivatives
    carry the noise divided by h, h^2, ...). Each is
    run on ``y`` and scored by the criterion from sample 0,

        c = mean_j w_j * (x2[j] - d[j])**2 / mean_j w_j ,   j = 0 .. n - window - 1

    (``d`` the proxy, ``w`` the weights). A fit start differs from the first
    start in its first samples only, where the proxy's own noise (variance
    ``s2``, the noise standard deviation of ``y`` times the proxy's gain)
    makes the difference of the two criteria fluctuate by about
    ``2 * sqrt(s2 * D * window / m)`` (``D`` the mean square difference of
    the two estimates, ``m`` the scored samples, the proxy correlated over
    ``window`` samples). That term is added to a fit start's criterion: a
    fit start is kept only when its gain stands out of the proxy's noise
    (otherwise a realisation of the noise decides, and a noisy record is
    then often given the fit's noisy first samples).

    Parameters
    ----------
    method : str
        A name of :data:`sihd.METHODS`.
    params : dict
        Its parameters (``h`` excluded), e.g. a tuning's.
    y : ndarray, shape (n, r)
        The tuned records.
    h : float
        Sampling period in seconds, > 0.
    proxy : ndarray, shape (n - window, r)
        The criterion's proxy (:func:`sihd.tuning.criteria.future_derivative_proxy`).
    weights : ndarray, shape (n, r), optional
        Weight >= 0 of each sample (0: left out of the criterion).
    degree : int
        The proxy's polynomial degree.
    fit_samples : sequence of int
        The lengths of the start-up fit tried (those up to a tenth of the
        record, at least the first, are run).
    init_noise : float, optional
        The noise level the fits' derivatives are shrunk by (unit of y,
        >= 0); default :func:`start_noise` of ``y``.

    Returns
    -------
    (start, score) : (dict, float)
        ``start`` the keyword arguments of the start (``{}`` for the first
        sample, ``{"init": "fit", "init_samples": k, "init_noise": sigma}``,
        without ``init_noise`` for a record without noise); ``score`` its
        criterion over every sample, penalty included, in (unit of y / s)^2
        (+inf when no candidate is finite).
    """
    fit_samples = [check_int("fit_samples[]", k, 1) for k in fit_samples]
    Y, run, crit, noise = _whole_record_criterion(method, y, h, proxy, weights, degree)
    sigma = start_noise(Y) if init_noise is None else check_real("init_noise", init_noise,
                                                                 Range(0.0, math.inf, hi_closed=False))
    shrink = {"init_noise": sigma} if sigma > 0.0 else {}

    first = run(params)
    best = ({}, math.inf)
    fit_samples = [k for k in fit_samples if k <= max(min(fit_samples, default=0), Y.shape[0] // 10)]
    if first is not None:
        best = ({}, crit(first))
    for k in fit_samples:
        start = {"init": "fit", "init_samples": int(k), **shrink}
        x2 = run({**params, **start})
        if x2 is None:
            continue
        c = crit(x2)
        if first is not None:
            c += noise(x2, first)
        if c < best[1]:
            best = (start, c)
    return best


def lower_gain(method: str, params: dict, y, h: float, proxy, weights=None, *,
               degree: int = criteria.DEGREE_DEFAULT, band: float = GAIN_BAND,
               halvings: int = GAIN_HALVINGS) -> tuple[dict, float]:
    """The lowest gain ``mu`` (halved from the tuned one) whose criterion is within the proxy's noise of it.

    On a noisy record the criterion is mostly the proxy's noise: the tuned
    optimum is that of one realisation of it and its gain is too high (its
    estimate follows the noise). The gains of the paper's schemes are
    ``lambda1 * mu`` and ``lambda2 * mu**2``: a lower ``mu`` is a lower
    bandwidth. Each halving ``mu / 2**k`` (k = 1 .. ``halvings``) is run on
    ``y`` (the other parameters, start included, kept) and scored by the
    criterion over every sample; the lowest ``mu`` whose criterion exceeds
    the tuned one's by at most ``band`` times the standard deviation of the
    noise term of the difference, ``2 * sqrt(s2 * D * window / m)`` (as in
    :func:`choose_start`), is returned.

    Parameters
    ----------
    method, params, y, h, proxy, weights, degree
        As :func:`choose_start`; ``params`` hold ``mu`` (else they are
        returned as they are).
    band : float
        Width of the band, in standard deviations, >= 0.
    halvings : int
        Number of halvings tried, >= 0.

    Returns
    -------
    (params, score) : (dict, float)
        The parameters with the ``mu`` kept and its criterion over every
        sample, in (unit of y / s)^2.
    """
    band = check_real("band", band, Range(0.0, math.inf, hi_closed=False))
    halvings = check_int("halvings", halvings, 0)
    _, run, crit, noise = _whole_record_criterion(method, y, h, proxy, weights, degree)
    base = run(params) if "mu" in params else None
    if base is None:
        return params, math.inf if "mu" in params else math.nan
    c0 = crit(base)
    best = (params, c0)
    for k in range(1, halvings + 1):
        prm = {**params, "mu": params["mu"] * 0.5 ** k}
        x2 = run(prm)
        if x2 is None:
            continue
        c = crit(x2)
        if c <= c0 + band * noise(x2, base):
            best = (prm, c)
    return best


def tune_reference_free(y, h: float, method: str | None = None, *, methods=REFERENCE_FREE_METHODS,
                        window: int | None = None, degree: int = criteria.DEGREE_DEFAULT,
                        options: DEOptions | dict | None = None, start: int | None = None, progress=False,
                        fixed: dict | None = None, space=None, exclude_edges: int | None = 5,
                        max_samples: int | None = None, startup: bool = False, start_fits=START_FIT_SAMPLES):
    """Tune without a reference: the criterion's window chosen from the data, the method too.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, r)
        Signal, r records at period ``h``, finite.
    h : float
        Sampling period in seconds, > 0.
    method : str, optional
        The method to tune; default None: each of ``methods``, returning the
        one of least criterion.
    methods : sequence of str
        Methods tried when ``method`` is None (default ``("sihd2", "sihd3", "sihd4")``).
    window : int, optional
        The criterion's window in samples; default :func:`choose_window`.
    degree : int
        The proxy's polynomial degree (3).
    options : DEOptions or dict, optional
        The search of each method, as in :func:`sihd.tuning.tune` (a dict
        holds :class:`sihd.tuning.DEOptions`'s fields, the others those of
        :data:`REFERENCE_FREE_OPTIONS`); default :data:`REFERENCE_FREE_OPTIONS`,
        40 generations of 12 candidates per searched parameter, seed 0.
    start : int, optional
        First scored sample, an integer in [0, n - window - 1]; default
        ``n // 10`` (:class:`sihd.tuning.criteria.ReferenceFreeObjective`).
    progress
        As :func:`sihd.tuning.tune`.
    fixed : dict, optional
        Parameters held fixed, as :func:`sihd.tuning.tune`; only with one
        ``method``.
    space : SearchSpace, optional
        The search space, as :func:`sihd.tuning.tune`; only with one
        ``method``. Default: the method's.
    exclude_edges : int or None
        Leave out of the criterion the samples around each kink of the
        signal (a jump of its slope, e.g. a square wave's edge seen through
        an RC circuit): the ``window + exclude_edges`` before it (whose
        proxy fits reach across it) and the kink; the ``exclude_edges``
        after it are scored with weights rising from 0 to 1, so that the
        recovery counts, or left out too where the kinks are at most
        ``2 * (window + exclude_edges + 1)`` samples apart; a kink whose
        stretch would reach the first sample is not left out (the
        start-up is scored). The kinks are found by :func:`sihd.tuning.kinks.find_kinks`
        (a jump between the least-squares slopes fitted on each side of a
        sample, beyond 8 robust standard deviations, with the shape of a
        kink): it finds every switching edge of a square-wave-driven RC
        circuit sampled at 5 to 50 samples per time constant, and none on
        the smooth test signals. None leaves nothing out. Default 5.
    max_samples : int, optional
        Tune on the first ``max_samples`` samples only (an integer >= 100),
        to bound the time on a long record; default: every sample.
    startup : bool
        Also choose each tuned method's start (:func:`choose_start`: from
        the first sample, or the start-up fit of ``init="fit"`` of some
        length), by the criterion over every sample, start-up included; the
        method returned is then the one of least such criterion and its
        ``params`` hold ``init``, ``init_samples`` and ``init_noise`` when a
        fit start is chosen; the chosen method's gain ``mu`` is then lowered while the
        criterion stays within the proxy's noise (:func:`lower_gain`).
        Default False: the start from the first sample, the methods
        compared by the criterion after the start-up (from ``start``).

    Returns
    -------
    TuneResult
        ``method`` the chosen method, ``params`` its parameters,
        ``window`` the criterion's window used, ``elapsed`` the seconds
        taken in all (window choice and every method tried), ``notes`` the
        score of each method tried, ``excluded`` / ``excluded_fraction`` the
        scored samples left out around kinks.

    Examples
    --------
    >>> import numpy as np
    >>> from sihd.tuning import tune_reference_free
    >>> h = 1e-3
    >>> t = np.arange(4000) * h
    >>> y = np.sin(2 * np.pi * 2 * t) + 1e-3 * np.random.default_rng(0).standard_normal(t.size)
    >>> r = tune_reference_free(y, h, "sihd2", options={"maxiter": 5, "popsize": 5})
    >>> r.method, r.window >= 10
    ('sihd2', True)
    """
    t0 = time.perf_counter()
    h = check_real("h", h, POSITIVE)
    options = reference_free_options(options)  # checked before the window is chosen
    if start is not None:
        start = check_int("start", start, 0)  # the criterion checks the upper end (it knows n and the window)
    if max_samples is not None:
        max_samples = check_int("max_samples", max_samples, 100)
        y = np.asarray(y)[:max_samples]
    if window is None:
        window = choose_window(y, h, degree)
    names = (method,) if method is not None else tuple(methods)
    if not names:
        raise ValueError("methods must name at least one method")
    if fixed and len(names) > 1:
        raise ValueError("fixed= holds one method's parameters: give method= with it")
    if space is not None and len(names) > 1:
        raise ValueError("space= is one method's search space: give method= with it")
    results = []
    weights = None
    noise = start_noise(y) if startup else None  # one record: the same for every method's starts
    if exclude_edges is not None:
        exclude_edges = check_int("exclude_edges", exclude_edges, 0)
        weights = _kink_weights(y, int(window), exclude_edges)
    for m in names:
        obj = criteria.reference_free_objective(m, y, h, window=window, degree=degree, start=start, fixed=fixed,
                                                space=space)
        proxy, yy = obj.proxy, obj.y  # the same for every method (one record, one window)
        if weights is not None:
            # the same criterion (the SSE against the proxy), with the samples around kinks left out
            inner = SSEObjective(m, obj.y[: obj.proxy.shape[0]], h, obj.proxy, obj.start, space=obj.space,
                                 weights=weights[: obj.proxy.shape[0]])
            excluded, scored = inner.excluded, inner.scored
            obj = inner
        else:
            excluded, scored = 0, 1
        res = _tune_one(m, None, h, objective=obj, options=options, progress=progress)
        if startup:
            begin, res.score = choose_start(m, res.params, yy, h, proxy, weights, degree=degree,
                                            fit_samples=start_fits, init_noise=noise)
            res.params = {**res.params, **begin}
        results.append(res)
    best = min(results, key=lambda r: r.score)
    if startup and "mu" in best.params:
        best.params, best.score = lower_gain(best.method, best.params, yy, h, proxy, weights, degree=degree)
    best.window = int(window)
    best.start = int(obj.start)
    best.excluded, best.excluded_fraction = excluded, excluded / scored
    def began(r):
        if not startup:
            return ""
        if r.params.get("init") == "fit":
            shrunk = (f", its derivatives shrunk by the noise level {r.params['init_noise']:.3g}"
                      if "init_noise" in r.params else "")
            return f" over every sample, from a start-up fit of {r.params['init_samples']} samples{shrunk}"
        return " over every sample, from the first sample"

    best.notes = [f"criterion window {window} samples"] + [
        f"{r.method}: criterion {r.score:.6g}{began(r)}" for r in results] if len(results) > 1 else [
        f"criterion window {window} samples"] + ([f"{best.method}: criterion {best.score:.6g}{began(best)}"]
                                                 if startup else [])
    if startup:
        best.start = 0
    best.elapsed = time.perf_counter() - t0
    if not math.isfinite(best.score):  # pragma: no cover - tune raises first
        raise RuntimeError("no method gave a finite criterion")
    return best


def reference_free_options(options) -> DEOptions:
    """The search of a reference-free tuning: ``options`` as a :class:`DEOptions`.

    None gives :data:`REFERENCE_FREE_OPTIONS`; an instance is returned as
    it is; a dict replaces those of its fields in :data:`REFERENCE_FREE_OPTIONS`
    (TypeError for a key that is not a field, the field's own ValueError for
    a value out of range).
    """
    if options is None:
        return REFERENCE_FREE_OPTIONS
    if isinstance(options, DEOptions):
        return options
    as_options(options, DEOptions, "options")  # the keys and values checked, with DEOptions's messages
    return replace(REFERENCE_FREE_OPTIONS, **options)


#: the weight of the i-th sample after a kink, of ``after``, is ``(i / (after + 1)) ** RECOVERY_POWER``
RECOVERY_POWER = 3.0


def _kink_weights(y, window: int, after: int):
    """Weights (n, r) of the criterion around the kinks of ``y`` (:func:`sihd.tuning.kinks.find_kinks`), or None.

    Weight 0 from ``window + after`` samples before each kink to the kink
    (the proxy's fits reach across it there), and over the ``after``
    samples that follow it a weight rising from 0 to 1 as
    ``(i / (after + 1)) ** 3`` (sample i after the kink): the estimator's
    recovery is scored, lightly at first, so that its transient cannot hide
    in the stretch left out. Where the kinks are at most twice
    ``window + after + 1`` samples apart (a kink whose nearer neighbour
    left out is that close), the few samples between two kinks are
    all recovery, and scoring them would ask for an estimator that follows
    every edge at once, noisy everywhere else: those ``after`` samples keep
    weight 0. Weight 1 elsewhere. A kink whose stretch would reach the
    first sample (within the first ``window + after + 1`` samples) is not
    left out: the start-up, which :func:`choose_start` and
    :func:`lower_gain` judge by the criterion over every sample, would not
    be scored at all (the fastest turn of a record that starts moving fast
    can be taken for a kink there).
    """
    Y = records(y, "y")
    found = find_kinks(Y)
    start = window + after + 1  # a kink before this sample would leave out sample 0
    if not found[start:].any():
        return None
    n = Y.shape[0]
    w = np.ones((n, Y.shape[1]))
    ramp = (np.arange(1, after + 1) / (after + 1)) ** RECOVERY_POWER
    dense = 2 * (window + after + 1)
    for j in range(Y.shape[1]):
        ks = np.flatnonzero(found[start:, j]) + start  # the kinks left out (those of the start-up are not)
        for i, k in enumerate(ks):
            k = int(k)
            w[k - window - after: k + 1, j] = 0.0
            # the distance to the nearer neighbouring kink left out (none: no limit)
            gap = min(int(ks[i + 1]) - k if i + 1 < ks.size else math.inf,
                      k - int(ks[i - 1]) if i > 0 else math.inf)
            tail = w[k + 1: min(n, k + after + 1), j]
            if gap > dense:
                tail[:] = np.minimum(tail, ramp[: tail.size])
            else:
                tail[:] = 0.0
    return w
