"""The settings of :func:`sihd.tuning.tune` that are not data: how it searches, and how it scores.

:class:`DEOptions` holds the search (differential evolution's budget, seed,
initial population, mutation and crossover, and how the result is picked
from its final population); :class:`Scoring` holds the changes to the SSE
against a reference (edges left out, the Huber loss, several amplitudes).
Both are frozen, validated once when built, and ``tune`` also accepts a dict
of their fields (``options={"maxiter": 20}``), converted by :func:`as_options`.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Callable

import numpy as np

from .._validation import POSITIVE, Range, check_int, check_real

__all__ = ["DEOptions", "Scoring", "POPULATION_INITS", "as_options"]

#: the initial populations differential evolution builds itself (scipy's ``init`` strings)
POPULATION_INITS = ("latinhypercube", "sobol", "halton", "random")

#: the mutation constant's range (scipy's: a dither pair or a constant in [0, 2))
_MUTATION = Range(0.0, 2.0, hi_closed=False)


def _check_bool(name: str, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {value!r} ({type(value).__name__})")
    return bool(value)


def _check_population(value):
    """A name of :data:`POPULATION_INITS`, or the rows of an initial population as a tuple of tuples of floats."""
    if isinstance(value, str):
        if value not in POPULATION_INITS:
            raise ValueError(f"population={value!r} is not allowed: population must be one of "
                             f"{list(POPULATION_INITS)} or an array of shape (S, d), S >= 5")
        return value
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"population must be one of {list(POPULATION_INITS)} or an array of real numbers, "
                        f"got {type(value).__name__}") from None
    if a.ndim != 2 or a.shape[0] < 5 or a.shape[1] < 1:
        raise ValueError(f"population of shape {a.shape} is not allowed: an initial population is an array of "
                         "shape (S, d), S >= 5 rows of the d searched coordinates")
    if not np.all(np.isfinite(a)):
        i, j = (int(k) for k in np.argwhere(~np.isfinite(a))[0])
        raise ValueError(f"population[{i}, {j}]={float(a[i, j])!r} is not finite")
    # rows as tuples of floats: the options stay hashable and comparable, and float() of a float64 is exact
    return tuple(tuple(float(v) for v in row) for row in a)


def _check_mutation(value):
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise TypeError(f"mutation must be a real number or a pair of them, got {value!r} ({type(value).__name__})")
    if isinstance(value, numbers.Real) or (isinstance(value, np.ndarray) and value.ndim == 0):
        return check_real("mutation", value, _MUTATION)
    try:
        items = list(value)
    except TypeError:
        raise TypeError(f"mutation must be a real number or a pair of them, got {value!r} "
                        f"({type(value).__name__})") from None
    if len(items) != 2:
        raise ValueError(f"mutation={value!r} is not allowed: a dithered mutation is a pair (low, high) of "
                         f"numbers {_MUTATION}")
    return tuple(check_real(f"mutation[{i}]", v, _MUTATION) for i, v in enumerate(items))


@dataclass(frozen=True)
class DEOptions:
    """How :func:`sihd.tuning.tune` searches: differential evolution and the pick of its result.

    Every field is checked when the options are built (TypeError or
    ValueError naming the field, its value and its range); integers must be
    Python or numpy integers, not bools or floats.

    Parameters
    ----------
    maxiter : int
        Generations, an integer >= 1.
    popsize : int
        Population size multiplier, an integer >= 2: the population holds
        ``popsize * d`` candidates for ``d`` searched parameters.
    seed : int
        Seed of the optimizer, an integer >= 0; the same inputs and seed
        give the same result. ``None`` (an unseeded run) is rejected with a
        TypeError: a tuning run is always reproducible, pass another integer
        for another run.
    tol : float
        Relative convergence tolerance of the population (scipy's ``tol``),
        >= 0; 0 runs every generation.
    population : str or array_like, shape (S, d)
        The initial population: one of :data:`POPULATION_INITS` (scipy's
        ``init`` strings; the default, a Latin hypercube, spreads
        ``popsize * d`` candidates over the search box), or ``S >= 5`` rows of
        the ``d`` searched coordinates in the search space's internal scale
        (:meth:`sihd.space.SearchSpace.to_internal`: a log-scaled parameter
        by its logarithm), in ``space.names`` order. Not the start-up
        ``init`` of a differentiator (``init="first"`` or ``"fit"``), which
        the tuner does not change.
    mutation : float or (float, float)
        Differential weight in [0, 2), or a pair ``(low, high)`` in [0, 2)
        drawn from anew each generation (dithering).
    recombination : float
        Crossover probability in [0, 1].
    tie_break : callable, optional
        ``tie_break(params) -> float``: among the final-population
        candidates whose score is within ``tie_rtol`` (relative) of the
        best, return the one with the smallest ``tie_break`` value (e.g. a
        sensitivity measure).
    tie_rtol : float
        Relative score margin counted as a tie by ``tie_break``, >= 0.
    prefer_insensitive : bool
        For a method scored through its kernel's population loop (a class
        with ``tune_by_kernel`` True; not the trackers, which are scored
        through ``process()``), when no ``tie_break`` is given: among the
        final-population candidates whose score equals the best to 1e-6
        (relative), return the one whose output is least changed by a 1-ulp
        change of one input sample
        (:func:`sihd.tuning.sensitivity.prefer_insensitive`; some admissible
        parameter sets make the recursion chaotic, see docs/robustness.md).
        An objective whose ``prefers_insensitive`` attribute is False (the
        event streams' :class:`~sihd.tuning.EventObjective`, whose candidates
        do not run on regular records) is not tie-broken this way.
    nested : bool
        With a reference and the method's default space, for a method whose
        class names a simpler method it nearly contains
        (:attr:`sihd.Differentiator.tune_nested`: SIHD-2 contains SIHD-1's
        behaviour): also tune the simpler method and, when this method's
        score exceeds it by more than 1 %, search again from its optimum
        mapped into this method's space
        (:attr:`sihd.Differentiator.from_nested`), keeping the new result if
        it is more than 0.1 % better.

    See Also
    --------
    sihd.tuning.tune : the tuner these options drive.
    Scoring : what is minimized against a reference.
    scipy.optimize.differential_evolution : the optimizer (strategy
        ``best1bin``, deferred updating, vectorized, no polishing).

    Examples
    --------
    >>> from sihd.tuning import DEOptions
    >>> DEOptions(maxiter=20, popsize=8).maxiter
    20
    >>> DEOptions(recombination=1.5)
    Traceback (most recent call last):
        ...
    ValueError: recombination=1.5 is out of range: recombination must be in [0, 1]
    """

    maxiter: int = 60
    popsize: int = 16
    seed: int = 0
    tol: float = 0.0
    population: str | tuple = "latinhypercube"
    mutation: float | tuple = (0.5, 1.0)
    recombination: float = 0.7
    tie_break: Callable[[dict], float] | None = None
    tie_rtol: float = 1e-3
    prefer_insensitive: bool = True
    nested: bool = True

    def __post_init__(self) -> None:
        checked = {
            "maxiter": check_int("maxiter", self.maxiter, 1),
            "popsize": check_int("popsize", self.popsize, 2),
            "seed": check_int("seed", self.seed, 0),
            "tol": check_real("tol", self.tol, Range(0.0, math.inf)),
            "population": _check_population(self.population),
            "mutation": _check_mutation(self.mutation),
            "recombination": check_real("recombination", self.recombination, Range(0.0, 1.0)),
            "tie_rtol": check_real("tie_rtol", self.tie_rtol, Range(0.0, math.inf)),
            "prefer_insensitive": _check_bool("prefer_insensitive", self.prefer_insensitive),
            "nested": _check_bool("nested", self.nested),
        }
        if self.tie_break is not None and not callable(self.tie_break):
            raise TypeError(f"tie_break must be callable or None, got {self.tie_break!r} "
                            f"({type(self.tie_break).__name__})")
        for name, value in checked.items():  # the checked values (an int for a numpy integer, ...)
            object.__setattr__(self, name, value)

    def initial_population(self):
        """``population`` as scipy's ``init`` takes it: the string, or a float64 (S, d) array."""
        if isinstance(self.population, str):
            return self.population
        return np.array(self.population, dtype=np.float64)


@dataclass(frozen=True)
class Scoring:
    """What :func:`sihd.tuning.tune` minimizes against a reference, beyond the paper's SSE.

    Each field changes the SSE of the derivative estimate against the
    reference (footnote 2 of the paper); the defaults leave it as it is.
    Only with a reference: ``tune`` raises ValueError for a non-default
    scoring without one. Checked when built (messages name the field, its
    value and its range).

    Parameters
    ----------
    exclude_edges : int, optional
        Leave out W (this value, an integer >= 0) samples on each side of
        every jump of the reference (a step beyond 8 robust standard
        deviations of its steps, :func:`sihd.tuning.objectives.edge_samples`;
        the samples :func:`sihd.tuning.objectives.edge_weights` sets to 0),
        so that a few samples at the edges of a square wave do not decide
        the parameters, but not so that a slow transient can hide in them:
        ``tune`` first tunes without leaving anything out, and the RMS error
        of that result over the 2W samples after each window (samples W to
        3W - 1 after the switch, :func:`~sihd.tuning.objectives.recovery_weights`)
        bounds the masked tuning's. Among the parameters whose error there
        is at most that bound, the SSE outside the windows is minimized
        (:class:`~sihd.tuning.objectives.RecoveryObjective`); the search
        starts from the plain optimum, which meets the bound, so the result
        is at least as accurate outside the windows and has recovered at
        least as well after them. This runs two tunings. The result's
        ``notes`` give the edges found and both errors after the windows.
        Combined by product with the ``weights`` of ``tune``. With no jump
        in the scored part of the reference (a sine, a chirp) nothing is
        left out and the result is the plain tuning's.
    loss : {"sse", "huber"}
        "sse" (the paper's SSE) or "huber", the mean Huber loss ``e**2``
        for ``|e| <= delta``, ``2*delta*|e| - delta**2`` beyond, minimized by
        iteratively reweighted SSE (two reweighting rounds of weights
        ``min(1, delta/|e|)``, each search started from the last optimum).
        The reported ``score`` is then that loss.
    huber_delta : float, optional
        With ``loss="huber"``: the threshold ``delta`` (unit of the
        reference), > 0; default 1.345 robust standard deviations
        (1.4826 * MAD) of the errors of the SSE optimum.
    amplitudes : sequence of float, optional
        Minimize ``mean_a SSE(a*y, a*reference)/a**2`` over these factors
        (each > 0), e.g. ``(0.5, 1, 2)``, for parameters that stay good
        when the signal's amplitude changes between tuning and use
        (:class:`~sihd.tuning.objectives.AmplitudeObjective`). The reported
        ``score`` is that mean.

    See Also
    --------
    sihd.tuning.tune : the tuner that minimizes it.
    DEOptions : how the minimum is searched.
    sihd.metrics.sse : the SSE (weighted or not) these change.

    Examples
    --------
    >>> from sihd.tuning import Scoring
    >>> Scoring(loss="huber", amplitudes=[0.5, 1, 2]).amplitudes
    (0.5, 1.0, 2.0)
    """

    exclude_edges: int | None = None
    loss: str = "sse"
    huber_delta: float | None = None
    amplitudes: tuple | None = None

    def __post_init__(self) -> None:
        if self.exclude_edges is not None:
            object.__setattr__(self, "exclude_edges", check_int("exclude_edges", self.exclude_edges, 0))
        if not isinstance(self.loss, str) or self.loss not in ("sse", "huber"):
            raise ValueError(f"loss={self.loss!r} is not allowed: loss must be 'sse' or 'huber'")
        if self.huber_delta is not None:
            object.__setattr__(self, "huber_delta", check_real("huber_delta", self.huber_delta, POSITIVE))
            if self.loss != "huber":
                raise ValueError(f"huber_delta={self.huber_delta!r} is the threshold of loss='huber': it does "
                                 f"not apply with loss={self.loss!r}")
        if self.amplitudes is not None:
            if isinstance(self.amplitudes, (str, bytes)) or not hasattr(self.amplitudes, "__iter__"):
                raise TypeError(f"amplitudes must be a sequence of numbers > 0, got {self.amplitudes!r}")
            amps = tuple(check_real("amplitudes", a, POSITIVE) for a in self.amplitudes)
            if not amps:
                raise ValueError("amplitudes must hold at least one factor > 0")
            object.__setattr__(self, "amplitudes", amps)

    @property
    def changed(self) -> bool:
        """Whether the score differs from the plain SSE against the reference (a field not at its default)."""
        return self.exclude_edges is not None or self.loss != "sse" or self.amplitudes is not None


def as_options(value, cls, name: str):
    """``value`` as an instance of ``cls`` (:class:`DEOptions` or :class:`Scoring`).

    None gives the defaults, an instance is returned as it is, and a mapping
    is passed as keyword arguments (its keys must be fields of ``cls``).

    Raises
    ------
    TypeError
        For another kind of value, or a mapping with a key that is not a
        field (the message lists the fields).
    """
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    if isinstance(value, Mapping):
        allowed = [f.name for f in fields(cls)]
        unknown = sorted(str(k) for k in value if k not in allowed)
        if unknown:
            raise TypeError(f"{name} has unknown key(s) {unknown}: the fields of {cls.__name__} are {allowed}")
        return cls(**value)
    raise TypeError(f"{name} must be a {cls.__name__}, a dict of its fields or None, got {value!r} "
                    f"({type(value).__name__})")
