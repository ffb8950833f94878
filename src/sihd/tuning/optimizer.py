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

import inspect
import math
import numbers
import sys
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from . import criteria
from .. import metrics
from . import sensitivity
from .._validation import POSITIVE, check_int, check_real
from ..methods import get_method
from .objectives import (AmplitudeObjective, Objective, RecoveryObjective, SSEObjective, edge_objectives,
                         exclusion_note)
from .options import DEOptions, Scoring, as_options
from ..space import SearchSpace

__all__ = ["TuneResult", "tune", "want_progress", "DEOptions", "Scoring"]

#: score given to the optimizer for an unusable candidate (squares stay finite)
_HUGE = 1e150
#: a method scoring more than this (relative) above the simpler method it contains is searched again
_NESTED_TRIGGER = 1e-2
#: and the second search replaces the first when it is better by more than this (relative)
_NESTED_RTOL = 1e-3


@dataclass
class TuneResult:
    """Outcome of :func:`tune`.

    Attributes
    ----------
    method : str
    params : dict
        Keyword parameters for ``sihd.make(method, h, **params)`` (Python API
        names, fixed values such as lambda1/lambda2 included; ``h`` excluded).
    score : float
        Objective at ``params`` (SSE in (unit/s)^2 for :class:`SSEObjective`).
    on_bound : list of str
        Searched parameters that ended on (within 1e-3 of the span of) a bound
        of their search range: widen the range if one is listed.
    nfev : int
        Candidates evaluated.
    nit : int
        Generations run.
    elapsed : float
        Wall-clock seconds.
    seed : int
    space : SearchSpace
    message : str
        The optimizer's stopping message.
    point : dict
        The result in the search space's coordinates (the searched names).
    excluded : int
        Scored samples (over all records) of weight 0: left out by
        ``weights`` or ``exclude_edges``.
    excluded_fraction : float
        ``excluded`` over the number of scored samples, in [0, 1].
    loss : {"sse", "huber"}
        The loss tuned.
    huber_delta : float or None
        The Huber threshold used (unit of the reference), with ``loss="huber"``.
    amplitudes : tuple of float
        Factors the record was scaled by in the objective ((1.0,): the record only).
    window : int or None
        Reference-free tuning: the criterion's window in samples.
    start : int or None
        The first scored sample (None: set by the objective given to
        :func:`tune`).
    notes : list of str
        What the tuner did beyond one search (a nested method's optimum tried, ...).
    """

    method: str
    params: dict[str, float]
    score: float
    on_bound: list[str]
    nfev: int
    nit: int
    elapsed: float
    seed: int
    space: SearchSpace
    message: str = ""
    point: dict = field(default_factory=dict)
    excluded: int = 0
    excluded_fraction: float = 0.0
    loss: str = "sse"
    huber_delta: float | None = None
    amplitudes: tuple = (1.0,)
    window: int | None = None
    start: int | None = None
    notes: list = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly summary."""
        return {
            "method": self.method, "params": dict(self.params), "score": self.score,
            "on_bound": list(self.on_bound), "nfev": self.nfev, "nit": self.nit,
            "elapsed_s": self.elapsed, "seed": self.seed, "message": self.message,
            "excluded": self.excluded, "excluded_fraction": self.excluded_fraction, "loss": self.loss,
            "huber_delta": self.huber_delta, "amplitudes": list(self.amplitudes), "window": self.window,
            "start": self.start, "notes": list(self.notes),
        }


def want_progress(progress) -> bool:
    """Whether to show a progress bar: ``progress``, or (None) whether stderr is a terminal."""
    if progress is None:
        try:
            return sys.stderr.isatty()
        except (AttributeError, ValueError):
            return False
    return bool(progress)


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
        from .reference_free import reference_free_options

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
            from .reference_free import tune_reference_free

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
            start_pop = _seeded_init(inner.space, opts.popsize, opts.seed, [res.point])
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


def _errors(method, h, params, y, reference) -> np.ndarray:
    """Derivative estimate minus reference of ``method`` with ``params`` on records ``y`` (n, r)."""
    with np.errstate(all="ignore"):
        est = np.asarray(get_method(method)(h=h, **params).process(y).x2, dtype=np.float64).reshape(y.shape)
    err = est - reference
    return np.where(np.isfinite(err), err, 0.0)


def _nested_search(method, obj, res, opts, progress, notes):
    """SIHD-2 after SIHD-1: when this method scores more than 1 % above the simpler one (``tune_nested``),
    search again from the simpler one's optimum mapped into this method's space (``from_nested``), and keep
    the new result if it is more than 0.1 % better."""
    cls = get_method(method)
    simpler = cls.tune_nested
    if simpler is None:
        return res
    sub = obj.with_method(simpler)
    # a population given as rows is one of this method's space: the simpler method's search starts from its own
    sub_opts = opts if isinstance(opts.population, str) else replace(opts, population="latinhypercube")
    rs = _tune_one(simpler, None, obj.h, objective=sub, options=sub_opts, progress=progress)
    # a search that ends within 1 % of the simpler method's score has found its basin (the two schemes differ,
    # SIHD-2 cannot reach every SIHD-1 estimate): searching again would only move along a flat valley
    if not res.score > rs.score * (1.0 + _NESTED_TRIGGER):
        return res
    sp = obj.space
    mapped = cls.from_nested(rs.params, obj.h)
    x = np.array([mapped.get(nm, (p.natural_bounds[0] + p.natural_bounds[1]) / 2) for nm, p in
                  zip(sp.names, sp.params)], dtype=np.float64)
    for j, p in enumerate(sp.params):
        x[j] = min(max(x[j], p.natural_bounds[0]), p.natural_bounds[1])
    seeds = [{n: float(v) for n, v in zip(sp.names, x)}, res.point]
    pop = _seeded_init(sp, opts.popsize, opts.seed, seeds)
    r2 = _tune_one(method, None, obj.h, objective=obj, options=replace(opts, population=pop), progress=progress)
    notes.append(f"{simpler} scored {rs.score:.6g} below {method}'s {res.score:.6g}: searched again from "
                 f"{simpler}'s optimum mapped into {method}'s space, score {r2.score:.6g}")
    # the second search replaces the first only if it gains more than 0.1 % (the same margin): a smaller gain is
    # a move along a flat valley, not a better basin
    best = r2 if r2.score < res.score * (1.0 - _NESTED_RTOL) else res
    best.nfev = res.nfev + rs.nfev + r2.nfev
    best.nit = res.nit + rs.nit + r2.nit
    return best


def _tune_one(method: str, y, h: float, reference=None, *, space: SearchSpace | None = None,
              fixed: dict | None = None, start: int | None = None, objective: Objective | None = None,
              options: DEOptions, progress: bool | None = False) -> TuneResult:
    """One differential-evolution search with ``options`` (see :func:`tune`, which adds weights, the scoring
    and the nested search)."""
    from scipy.optimize import differential_evolution  # imported here: scipy.optimize is slow to import

    t0 = time.perf_counter()
    if start is not None:
        start = check_int("start", start, 0)  # the objective checks the upper end (it knows n)
    h = check_real("h", h, POSITIVE)
    if objective is None:
        if reference is None:
            kw = {} if start is None else {"start": start}
            objective = criteria.reference_free_objective(method, y, h, space=space, fixed=fixed, **kw)
        else:
            objective = SSEObjective(method, y, h, reference, start, space=space, fixed=fixed)
    else:
        given = [k for k, v in (("reference", reference), ("space", space), ("fixed", fixed), ("start", start))
                 if v is not None]
        if given:
            raise ValueError(f"{', '.join(given)} cannot be given with objective=: the objective holds its own "
                             "data, search space and scored samples (build it with them instead)")
        # an objective is duck-typed (any object with these two members): check them before the search
        if not isinstance(getattr(objective, "space", None), SearchSpace) or not callable(
                getattr(objective, "score_population", None)):
            raise TypeError(f"objective must have a SearchSpace attribute space and a score_population(X) "
                            f"method, got {type(objective).__name__}")
    sp = objective.space
    if sp.dim == 0:
        raise ValueError(f"nothing to tune for {method!r}: every parameter is fixed")
    init = options.initial_population()
    if not isinstance(init, str) and init.shape[1] != sp.dim:
        raise ValueError(f"population of shape {init.shape} does not fit the search space: it needs {sp.dim} "
                         f"columns, one per searched parameter {list(sp.names)}")

    count = [0]
    seeds = _first_stage(method, objective, options, count)
    if seeds:
        init = _seeded_init(sp, options.popsize, options.seed, seeds)

    def func(U):  # U: (d, S) in internal coordinates
        count[0] += np.shape(U)[1] if np.ndim(U) == 2 else 1
        X = sp.to_natural(np.asarray(U, dtype=np.float64).T)
        f = np.asarray(objective.score_population(X), dtype=np.float64)
        return np.where(np.isfinite(f) & (f < _HUGE), f, _HUGE)

    bar = None
    # a shared bar is any object with update(n) (duck-typed: tqdm, or the caller's own)
    shared = progress is not None and not isinstance(progress, bool) and callable(getattr(progress, "update", None))
    if shared:
        bar = progress
    elif want_progress(progress):
        try:
            from tqdm.auto import tqdm
        except ImportError:  # the bar is a convenience: run without it
            tqdm = None
        if tqdm is not None:
            bar = tqdm(total=options.maxiter, desc=f"tuning {method}", leave=False, file=sys.stderr)

    def callback(intermediate_result=None, *a):
        if bar is not None:
            bar.update(1)
        return False

    kw = dict(
        strategy="best1bin", maxiter=options.maxiter, popsize=options.popsize, tol=options.tol, atol=0.0,
        mutation=options.mutation, recombination=options.recombination, init=init, polish=False,
        updating="deferred", vectorized=True, callback=callback,
    )
    if "rng" in inspect.signature(differential_evolution).parameters:
        kw["rng"] = np.random.default_rng(options.seed)
    else:  # pragma: no cover - older scipy
        kw["seed"] = options.seed
    try:
        res = differential_evolution(func, sp.internal_bounds(), **kw)
    finally:
        if bar is not None and not shared:
            bar.close()
    x = sp.to_natural(np.asarray(res.x))
    score = float(res.fun)
    if not score < _HUGE:  # every candidate was mapped to _HUGE by func
        what = {"SSEObjective": "SSE vs reference", "ReferenceFreeObjective": "reference-free criterion"}.get(
            type(objective).__name__, "score")
        raise RuntimeError(
            f"no candidate of {method!r} gave a finite {what} on this signal ({count[0]} candidates, "
            f"every score +inf, NaN or >= {_HUGE:g}): check the scale of the samples"
            + ("" if not isinstance(objective, (SSEObjective, AmplitudeObjective)) else " and of the reference")
            + " and the search space"
        )
    # params_of (a candidate's full parameters) is optional on an objective: without it the search
    # space's coordinates are the parameters, and the sensitivity tie-break (which needs them) is skipped
    params_of = getattr(objective, "params_of", None)
    if options.tie_break is not None:
        pop = sp.to_natural(np.asarray(res.population))
        en = np.asarray(res.population_energies, dtype=np.float64)
        ok = np.flatnonzero(en <= score * (1.0 + options.tie_rtol) + 0.0)
        keys = []
        for i in ok:
            cand = sp.as_dict(pop[i])
            k = options.tie_break(cand)
            if isinstance(k, (bool, np.bool_)) or not isinstance(k, numbers.Real) or not math.isfinite(k):
                raise ValueError(f"tie_break returned {k!r} for {cand}: it must return a finite real number")
            keys.append(float(k))
        i = ok[int(np.argmin(keys))]
        x, score = pop[i], float(en[i])
    elif options.prefer_insensitive and _kernel_of(method) is not None and params_of is not None:
        cls = get_method(method)
        pop = sp.to_natural(np.asarray(res.population))
        en = np.asarray(res.population_energies, dtype=np.float64)
        rows = np.vstack([cls.kernel_rows(params_of(p), 1) for p in pop])
        # the records the objective scores (an SSE objective's, possibly scaled); an objective without
        # them (``y`` is optional too) is scored on the records given to the tuner
        records = getattr(objective, "y", None)
        i = sensitivity.prefer_insensitive(method, rows, np.where(en < _HUGE, en, np.inf),
                                           y if records is None else records, h)
        if en[i] <= score * (1.0 + 1e-6):
            x, score = pop[i], float(en[i])
    params = sp.as_dict(x)
    if params_of is not None:
        params = _complete(method, h, params_of(x))
    return TuneResult(
        method=method, params=params, score=score, on_bound=sp.on_bound(x), nfev=count[0],
        nit=int(res.nit), elapsed=time.perf_counter() - t0, seed=options.seed, space=sp,
        message=str(res.message), point={n: float(v) for n, v in zip(sp.names, x)},
    )


def _first_stage(method, objective, options, count) -> list:
    """The best point of the method's first stage (``tune_first``), to seed the full search; or [].

    A class declares ``tune_first``, values to hold while a first, smaller
    search finds the rest (SIHD-n: mu at its upper bound, so that every row
    stays inside its domain and the first stage places the poles of the
    linear in-domain map). The full search then starts from a population
    that holds that point, so its result is at least as good.
    """
    try:
        cls = get_method(method)
    except ValueError:  # a name outside the registry, tuned through its own objective: no class, no hook
        return []
    first = cls.tune_first
    sp = objective.space
    # with_space (the same objective over another space) is optional on an objective: without it there is
    # no first stage
    with_space = getattr(objective, "with_space", None)
    if not first or with_space is None or not set(first) <= set(sp.names):
        return []
    values = {}
    for name, v in first.items():
        p = sp.params[sp.names.index(name)]
        values[name] = p.natural_bounds[1] if v == "upper" else p.natural_bounds[0] if v == "lower" else v
    inner = with_space(sp.with_fixed(**values))
    # the first stage's own search: the same budget and seed, a fresh Latin hypercube (the given population
    # is for the full space), no tie-break
    stage = replace(options, population="latinhypercube", tie_break=None, prefer_insensitive=False)
    r = _tune_one(method, None, objective.h, objective=inner, options=stage, progress=False)
    count[0] += r.nfev
    return [{**r.point, **values}]


def _seeded_init(sp, popsize: int, seed: int, seeds: list) -> np.ndarray:
    """A Latin-hypercube population (popsize * d rows, optimizer coordinates) whose first rows are ``seeds``."""
    from scipy.stats import qmc  # imported here, as scipy.optimize

    d = sp.dim
    lo = np.array([b[0] for b in sp.internal_bounds()])
    hi = np.array([b[1] for b in sp.internal_bounds()])
    pop = lo + qmc.LatinHypercube(d=d, seed=np.random.default_rng([seed, 1])).random(max(5, popsize * d)) * (hi - lo)
    for i, s in enumerate(seeds[: pop.shape[0]]):
        pop[i] = np.clip(sp.to_internal(np.array([s[n] for n in sp.names], dtype=np.float64)), lo, hi)
    return pop


def _complete(method, h, params: dict) -> dict:
    """``params`` as the method's object holds them (its defaults and the parameters it derives
    included, e.g. the order of SIHD-n), in their order first: what rebuilds the tuned object."""
    try:
        full = get_method(method)(h=h, **params).params
    except (ValueError, TypeError, OverflowError):
        return params
    full.pop("h", None)
    return {**{k: full.get(k, v) for k, v in params.items()}, **{k: v for k, v in full.items() if k not in params}}


def _kernel_of(method):
    """The kernel record the tuner scores ``method``'s candidates with, or None: an unknown name, a method
    without kernel, or one whose class tunes through :meth:`process` (``tune_by_kernel`` False)."""
    try:
        cls = get_method(method)
    except ValueError:
        return None
    # tune_by_kernel is declared by KernelScheme, the class of every method with a kernel
    return cls.kernel if cls.kernel is not None and cls.tune_by_kernel else None
