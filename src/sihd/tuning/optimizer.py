"""The tuner: seeded differential evolution over a method's search space.

The paper (Section VI) obtains theta1, theta2, alpha and mu "thanks to an
optimization procedure" minimizing the SSE of footnote 2 against the measured
reference, with lambda1 = lambda2 = 1e6 fixed. :func:`tune` is that
procedure, written once for every method of :data:`sihd.METHODS`: scipy's
differential evolution (seeded, vectorized, deferred updating) on an
objective (:class:`~sihd.tuning.SSEObjective`, or without a reference the
criterion of :mod:`sihd.tuning.criteria`), returning a :class:`TuneResult`.
Against a reference the SSE is scored by default over the whole record, the
start-up transient included; ``start=n // 2`` scores the paper's second half.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from .. import metrics
from .._validation import POSITIVE, check_int, check_real
from ..space import SearchSpace
from ._search import TuneResult, _errors, _nested_search, _seeded_init, _tune_one, want_progress
from .objectives import (AmplitudeObjective, Objective, RecoveryObjective, SSEObjective, edge_objectives,
                         exclusion_note)
from .options import DEOptions, Scoring, as_options
from .reference_free import reference_free_options, tune_reference_free

__all__ = ["TuneResult", "tune", "want_progress", "DEOptions", "Scoring"]


def tune(method: str, y, h: float, reference=None, *, weights=None, space: SearchSpace | None = None,
         fixed: dict | None = None, start: int | None = None, objective: Objective | None = None,
         scoring: Scoring | dict | None = None, options: DEOptions | dict | None = None,
         progress: bool | None = False) -> TuneResult:
    """Tune ``method``'s parameters on records ``y`` by differential evolution.

    Parameters
    ----------
    method : str
        A name of :data:`sihd.METHODS`.
    y : array_like, shape (n,) or (n, r)
        Signal, r records at period ``h``.
    h : float
        Sampling period in seconds.
    reference : array_like like ``y``, optional
        Reference derivative: minimize the SSE (:class:`SSEObjective`). When
        None (and no ``objective``), tune as
        :func:`sihd.tuning.tune_reference_free` with ``method`` does (what
        ``sihd differentiate`` runs on a file given without parameters): the
        reference-free criterion of :mod:`sihd.tuning.criteria`, its window
        chosen from the signal (:func:`sihd.tuning.choose_window`), the
        samples around kinks of the signal left out; the result's ``window``
        and ``excluded`` say which.
    weights : array_like like ``y``, optional
        With a reference: the weight of each sample's squared error, finite
        and >= 0; 0 leaves a sample out (each record's score is the weighted
        mean, :func:`sihd.metrics.sse`).
    space : SearchSpace, optional
        Default: ``SPACES[method]`` (lambda1 = lambda2 = 1e6 fixed as in the
        paper, mu on a log scale, theta in [0, 1 - 1e-9], alpha in (0.5, 1)).
    fixed : dict, optional
        Parameters to hold fixed (removed from the search). Every key must be
        a parameter of ``method`` and every value a real number inside its
        range (the messages of the method's constructor); the resulting
        parameter set must be accepted by the constructor
        (see :func:`get_space` and :class:`SSEObjective`).
    start : int, optional
        First scored sample, an integer >= 0 and below the number of scored
        samples. With a reference at most n - 1, default 0: every sample,
        the start-up transient included, so that the parameters suit the
        whole record (the first sample holds the initial state's derivative,
        0, for every candidate: it changes no choice); the paper's protocol
        (Section VI, the SSE of footnote 2 over the second half) is
        ``start=n // 2``. Without a reference it is passed to the
        reference-free criterion, at most n - window - 1 (default n // 10).
    objective : Objective, optional
        Minimize this instead (its ``space`` is used). It then holds the
        data, the search space and the scored samples: giving ``reference``,
        ``space``, ``fixed`` or ``start`` with it raises ValueError.
    scoring : Scoring or dict, optional
        With a reference: what is minimized beyond the plain SSE (edges of
        the reference left out, the Huber loss, several amplitudes); a dict
        holds :class:`Scoring`'s fields. Default: the SSE.
    options : DEOptions or dict, optional
        The search: generations, population, seed, mutation, crossover, the
        pick among equal scores and the nested search; a dict holds
        :class:`DEOptions`'s fields, e.g. ``{"maxiter": 20, "seed": 1}``.
        Default: ``DEOptions()`` (60 generations, popsize 16, seed 0) with a
        reference or ``objective``; without,
        :data:`sihd.tuning.reference_free.REFERENCE_FREE_OPTIONS` (40
        generations, popsize 12, seed 0), a dict replacing its fields.
    progress : bool, None or a progress bar
        Show a tqdm bar labelled ``tuning <method>`` (None: only when stderr
        is a terminal). An object with an ``update(n)`` method (e.g. a tqdm
        bar shared by several runs) is advanced by 1 per generation instead,
        and not closed.

    Returns
    -------
    TuneResult
        Its ``score`` is always finite; ``start`` the first scored sample.

    Raises
    ------
    TypeError, ValueError
        For a bad argument, with a message naming it, its value and the
        allowed range (integer arguments must be a Python or numpy integer,
        not a bool or a float); ``weights`` or a non-default ``scoring``
        without a reference (or with ``objective``).
    RuntimeError
        If no candidate gave a finite score below 1e150 (e.g. samples so
        large that the squared error overflows).

    See Also
    --------
    DEOptions : the search's settings.
    Scoring : the changes to the SSE against a reference.
    sihd.tuning.tune_reference_free : tuning without a reference, the
        criterion's window and the method chosen from the data.
    scipy.optimize.differential_evolution : the optimizer.

    Examples
    --------
    A sine of 10 rad/s sampled at 1 ms, its derivative as the reference:

    >>> import numpy as np
    >>> from sihd.tuning import tune
    >>> k = np.arange(2000)
    >>> r = tune("sihd1", np.sin(0.01 * k), 1e-3, reference=10 * np.cos(0.01 * k), options={"maxiter": 5, "popsize": 6})
    >>> sorted(r.params), r.nit
    (['alpha', 'lambda1', 'lambda2', 'mu', 'theta1'], 5)
    """
    t0 = time.perf_counter()
    if objective is None and reference is None:
        opts = reference_free_options(options)
    else:
        opts = as_options(options, DEOptions, "options")
    sc = as_options(scoring, Scoring, "scoring")
    if start is not None:
        start = check_int("start", start, 0)  # a Python int from here (a numpy integer is accepted)
    if objective is not None or reference is None:
        if weights is not None or sc.changed:
            given = ["weights="] if weights is not None else []
            if sc.changed:
                fields = [f"{k}={getattr(sc, k)!r}" for k, default in
                          (("exclude_edges", None), ("loss", "sse"), ("amplitudes", None))
                          if getattr(sc, k) != default]
                given.append(f"scoring= ({', '.join(fields)})")
            lack = "objective= was given" if objective is not None else "no reference= was given"
            verb, it = ("needs", "it changes") if len(given) == 1 else ("need", "they change")
            raise ValueError(f"{' and '.join(given)} {verb} reference= and no objective= ({lack}): {it} "
                             "the SSE against the reference")
        if objective is None:
            # the path of tune_reference_free (and so of sihd differentiate without parameters): the
            # criterion's window chosen from the signal, the samples around kinks of the signal left out
            return tune_reference_free(y, h, method, options=options, start=start, progress=progress,
                                       fixed=fixed, space=space)
        return _tune_one(method, y, h, reference, space=space, fixed=fixed, start=start, objective=objective,
                         options=opts, progress=progress)
    h = check_real("h", h, POSITIVE)
    # every sample scored by default, the start-up transient included (the paper's second half would leave a
    # short record's start-up out of the score and let the tuner choose a slow one). Sample 0 holds the
    # initial state's derivative for every candidate started from it, so it changes no choice.
    base = SSEObjective(method, y, h, reference, 0 if start is None else start, space=space, fixed=fixed)
    if weights is not None:
        base = SSEObjective(method, base.y, h, base.reference, base.start, space=base.space, weights=weights)
    amps = (1.0,) if sc.amplitudes is None else sc.amplitudes
    obj = base if sc.amplitudes is None else AmplitudeObjective(base, amps)
    run_opts, plain, notes = opts, None, []
    if sc.exclude_edges is not None:
        obj, recovery, n_edges = edge_objectives(base, sc.exclude_edges, sc.amplitudes)
        base = obj.base if isinstance(obj, AmplitudeObjective) else obj
        if recovery is not None:
            # tuned first without exclusion: its error over the 2W samples after each window bounds the masked
            # tuning's, so that no transient hides in the windows (RecoveryObjective); the masked search starts
            # from the plain optimum, which meets the bound
            plain = tune(method, y, h, reference, weights=weights, space=space, fixed=fixed, start=start,
                         scoring=replace(sc, exclude_edges=None), options=opts, progress=progress)
            obj = RecoveryObjective(obj, recovery, plain.point)
            init = opts.initial_population()
            if isinstance(init, str):
                init = _seeded_init(obj.space, opts.popsize, opts.seed, [plain.point])
            else:
                init[0] = obj.internal_row()
            run_opts = replace(opts, population=init)
    res = _tune_one(method, None, h, objective=obj, options=run_opts, progress=progress)
    if opts.nested and space is None and fixed is None:
        res = _nested_search(method, obj, res, run_opts, progress, notes)
    delta = None
    if sc.loss == "huber":
        delta = sc.huber_delta
        for _ in range(2):
            err = _errors(method, h, res.params, base.y, base.reference)
            if delta is None:
                e = err[base.start:][base.weights[base.start:] > 0] if base.weights is not None else err[base.start:]
                med = float(np.median(e))
                delta = 1.345 * 1.4826 * float(np.median(np.abs(e - med)))
                if not delta > 0.0:
                    delta = metrics.rms(e, 0) if e.size > 1 else 1.0
                    delta = delta if delta > 0.0 else 1.0
            wh = np.minimum(1.0, delta / np.maximum(np.abs(err), 1e-300))
            wt = wh if base.weights is None else wh * base.weights
            if isinstance(obj, RecoveryObjective):
                inner = obj.with_weights(wt)
            else:
                inner = SSEObjective(method, base.y, h, base.reference, base.start, space=base.space, weights=wt)
                inner = inner if sc.amplitudes is None else AmplitudeObjective(inner, amps)
            # with edges left out the plain optimum is seeded too: it meets the recovery bound, so the minimum does
            seeds = [res.point] if plain is None else [res.point, plain.point]
            start_pop = _seeded_init(inner.space, opts.popsize, opts.seed, seeds)
            res = _tune_one(method, None, h, objective=inner, options=replace(opts, population=start_pop),
                            progress=progress)
        err = _errors(method, h, res.params, base.y, base.reference)[base.start:]
        a = np.abs(err)
        rho = np.where(a <= delta, err * err, 2.0 * delta * a - delta * delta)
        ws = np.ones_like(rho) if base.weights is None else base.weights[base.start:]
        den = ws.sum(axis=0)
        res.score = float(np.mean(np.divide((ws * rho).sum(axis=0), den, out=np.zeros_like(den), where=den > 0)))
        notes.append(f"Huber loss with delta = {delta:.6g}")
    if sc.exclude_edges is not None:
        notes.append(exclusion_note(sc.exclude_edges, n_edges, obj, res.params))
    if plain is not None:
        res.nfev += plain.nfev
        res.nit += plain.nit
    res.excluded = base.excluded
    res.excluded_fraction = base.excluded / base.scored
    res.loss, res.huber_delta, res.amplitudes, res.notes = sc.loss, delta, amps, notes
    res.start = base.start
    res.elapsed = time.perf_counter() - t0
    return res

