"""The parameters of a record given without any: reference-free tuning on its longest complete stretch.

:func:`default_tuning` is what ``sihd differentiate`` runs on a file given
without ``--param``, ``--params`` or ``--raw``: the method asked for (or the
best of SIHD-2, SIHD-3 and SIHD-4) tuned by
:func:`~sihd.tuning.reference_free.tune_reference_free` on the record
itself; without a method, the start of each method tuned (from the first
sample, or a start-up fit of ``init="fit"``) is chosen too, by the same
criterion over every sample, and the chosen method's gain is lowered to the
lowest of a few halvings whose criterion stays within the proxy's noise
(:func:`~sihd.tuning.reference_free.lower_gain`).
"""

from __future__ import annotations

import time

import numpy as np

from .._validation import as_signal, check_int
from ..errors import InputError
from ..methods import get_method, make
from .reference_free import REFERENCE_FREE_METHODS, START_FIT_SAMPLES, tune_reference_free
from .registry import get_space

__all__ = ["default_tuning", "MAX_SAMPLES", "MIN_SAMPLES"]

#: at most this many samples (the first ones of the longest complete stretch) are tuned on
MAX_SAMPLES = 50_000

#: fewest samples without a missing value that are tuned on
MIN_SAMPLES = 20


def default_tuning(method: str | None, y: np.ndarray, h: float, *, progress=False,
                   derivatives: int = 1) -> tuple[str, dict, dict]:
    """Choose the parameters of a record given without any: reference-free tuning.

    The samples used are the longest stretch of rows of ``y`` without a
    missing (non-finite) sample, at most its first :data:`MAX_SAMPLES`; the
    criterion is that of :func:`~sihd.tuning.reference_free.tune_reference_free`
    (:mod:`sihd.tuning.criteria`, its window chosen from the signal, the
    samples around kinks of the signal left out), with its default search.

    Parameters
    ----------
    method : str or None
        The method to tune; None: the one of SIHD-2, SIHD-3 and SIHD-4 (those
        of them estimating ``derivatives`` derivatives) of least
        reference-free criterion.
    y : array_like, shape (n,) or (n, m)
        The record's channels, tuned together as records of one signal
        (shape (n,): one channel).
    h : float
        Sampling period in seconds.
    progress : bool or None
        Progress bar of the tuner (None: on a terminal).
    derivatives : int
        The order of the highest derivative the output needs, an integer
        >= 1; with ``method`` None at most the highest order SIHD-2, SIHD-3
        and SIHD-4 estimate (3).

    Returns
    -------
    method : str
        The method to run.
    params : dict
        Its parameters (``h`` excluded); empty when it has none to tune.
        With ``method`` None they may hold ``init="fit"``,
        ``init_samples`` and ``init_noise``: the start chosen by
        :func:`~sihd.tuning.reference_free.choose_start` (each method
        tuned is run from the first sample and from start-up fits of
        several lengths, and the method and start of least criterion over
        every sample, start-up included, are returned), and its gain ``mu``
        is the lowest halving of the tuned one whose criterion stays within
        the proxy's noise (:func:`~sihd.tuning.reference_free.lower_gain`).
    info : dict
        ``criterion`` (what was minimized, as text), ``first``/``last`` (the
        first and last sample tuned on), ``of`` (the samples of the record),
        ``elapsed`` (seconds), ``score`` (the criterion's value); or, for a
        method with no parameters to tune, only ``note`` (a sentence saying
        so) and ``elapsed``.

    Raises
    ------
    ValueError
        When ``method`` is not a name of :data:`sihd.METHODS`,
        ``derivatives`` is out of range, or ``y`` is not of shape (n,) or
        (n, m) with n, m >= 1.
    TypeError
        When ``derivatives`` is not an integer, or ``y`` does not hold real
        numbers or is a masked array with masked samples.
    sihd.errors.InputError
        When fewer than :data:`MIN_SAMPLES` samples in a row have no missing
        value (the message says how many do).

    See Also
    --------
    sihd.tuning.tune_reference_free : the tuning run on the chosen samples.
    sihd.tuning.tune : tuning against a reference derivative.
    """
    t0 = time.perf_counter()
    if method is not None:
        get_method(method)  # an unknown name raises here, naming the known ones
        # the order a given method estimates may depend on its parameters (sihdn, levant): the caller
        # checks it against the differentiator it builds
        check_int("derivatives", derivatives, 1)
    else:
        orders = {m: make(m, h).n_estimates - 1 for m in REFERENCE_FREE_METHODS}
        check_int("derivatives", derivatives, 1, max(orders.values()),
                  note=" (the orders estimated: " + ", ".join(f"{m} up to {k}" for m, k in orders.items()) + ")")
    if isinstance(y, np.ma.MaskedArray) and np.ma.getmaskarray(y).any():
        raise TypeError("y is a masked array with masked samples: pass y.filled(np.nan) (the longest "
                        "stretch without a missing sample is tuned on)")
    y, _ = as_signal(y, "y")  # float64, shape (n, m): a 1-D y is one channel
    space = None
    if method is not None:
        try:
            space = get_space(method)
        except (KeyError, ValueError):
            return method, {}, {"note": f"{method} has no parameters to tune: its defaults are used",
                                "elapsed": time.perf_counter() - t0}
        methods = (method,)
        space = _order_at_least(method, space, derivatives, h)
    else:
        methods = tuple(m for m, k in orders.items() if k >= derivatives)
    has = np.isfinite(y)
    ok = has.all(axis=1)
    first, last = _longest_run(ok)
    last = min(last, first + MAX_SAMPLES - 1)
    n = last - first + 1 if ok.any() else 0
    if n < MIN_SAMPLES:
        raise InputError(f"{n} samples without a missing value are too few to tune on (need at least "
                         f"{MIN_SAMPLES})")
    # without a method, the start is chosen too (the start-up fit or the first sample) and the methods compared
    # over every sample: an estimate is judged over the whole record, start-up included
    # the start-up fit is shared by a stream's channels, which must then start in the same row: when the
    # channels' first samples are in different rows, each starts from its first sample
    starts = {int(k) for k in np.argmax(has, axis=0)[has.any(axis=0)]}
    res = tune_reference_free(y[first:last + 1], h, method, methods=methods, progress=progress, space=space,
                              startup=method is None, start_fits=START_FIT_SAMPLES if len(starts) <= 1 else ())
    tried = "" if len(methods) == 1 else f", the best of {', '.join(methods)}"
    if method is None:
        tried += (" (scored over every sample, its start chosen: "
                  + (f"start-up fit of {res.params['init_samples']} samples"
                     + (f", its derivatives shrunk by the noise level {res.params['init_noise']:.3g})"
                        if "init_noise" in res.params else ")") if res.params.get("init") == "fit"
                     else "from the first sample)"))
    return res.method, dict(res.params), {
        "criterion": f"reference-free criterion, window {res.window} samples chosen from the signal{tried}",
        "first": first, "last": last, "of": int(y.shape[0]), "elapsed": time.perf_counter() - t0,
        "score": res.score,
    }


def _order_at_least(method: str, space, derivatives: int, h: float):
    """``space`` with a searched order ``n`` kept where the method estimates ``derivatives`` derivatives.

    A method whose order is searched (Levant's differentiators: ``n`` states,
    the derivatives up to n - 1) could otherwise be tuned to an order below
    the one the output needs; the orders below are left out of the search.
    Returns ``space`` itself when it searches no order, or when every order
    it searches estimates enough derivatives.
    """
    by_name = {p.name: p for p in space.params}
    p = by_name.get("n")
    if p is None or not p.integer or derivatives <= 1:
        return space
    lo, hi = (int(v) for v in p.natural_bounds)
    enough = [v for v in range(lo, hi + 1) if make(method, h, **{**space.fixed, "n": v}).n_estimates - 1 >= derivatives]
    if not enough:
        raise ValueError(f"derivatives={derivatives} is out of range for {method}: the orders its tuning searches "
                         f"({lo}..{hi}) estimate the derivatives up to order "
                         f"{make(method, h, **{**space.fixed, 'n': hi}).n_estimates - 1}")
    if enough[0] == lo:
        return space
    # the integer parameter is searched on a continuous range and rounded: the new range gives each order kept
    # the same share, as the class's own range does
    return space.with_bounds(n=(enough[0] - 0.5, p.hi))


def _longest_run(ok: np.ndarray) -> tuple[int, int]:
    """First and last index of the longest run of True in ``ok`` (0, -1 when none)."""
    if not ok.any():
        return 0, -1
    edges = np.diff(np.concatenate(([0], ok.astype(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    k = int(np.argmax(ends - starts))
    return int(starts[k]), int(ends[k]) - 1
