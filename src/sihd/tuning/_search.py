"""The search engine of the tuner: seeded differential evolution on an objective, and its result.

:func:`sihd.tuning.tune` (:mod:`sihd.tuning.optimizer`) and
:func:`sihd.tuning.tune_reference_free` (:mod:`sihd.tuning.reference_free`)
both run their objectives through :func:`_tune_one`; it lives here, below
both, so that the front functions may call each other's modules without a
cycle.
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
from . import sensitivity
from .._validation import POSITIVE, check_int, check_real
from ..methods import get_method
from .objectives import AmplitudeObjective, Objective, SSEObjective
from .options import DEOptions
from ..space import SearchSpace

#: score given to the optimizer for an unusable candidate (squares stay finite)
_HUGE = 1e150
#: a method scoring more than this (relative) above the simpler method it contains is searched again
_NESTED_TRIGGER = 1e-2
#: and the second search replaces the first when it is better by more than this (relative)
_NESTED_RTOL = 1e-3


@dataclass
class TuneResult:
    """Outcome of :func:`~sihd.tuning.tune`.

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
        :func:`~sihd.tuning.tune`).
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
    """One differential-evolution search with ``options`` (see :func:`~sihd.tuning.tune`, which adds weights, the scoring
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
    elif (options.prefer_insensitive and getattr(objective, "prefers_insensitive", True)
          and _kernel_of(method) is not None and params_of is not None):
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
