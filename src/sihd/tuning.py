"""Tuning a differentiator's parameters: search spaces, objectives, optimizer.

The paper (Section VI) obtains theta1, theta2, alpha and mu "thanks to an
optimization procedure" minimizing the SSE of footnote 2 against the measured
reference, with lambda1 = lambda2 = 1e6 fixed. This module is that procedure,
written once for every method of :data:`sihd.METHODS`:

- a :class:`SearchSpace` says which parameters are searched, over which
  bounds, on a linear or a log scale, and which are held fixed; the registry
  :data:`SPACES` holds one per method (:func:`register_space` adds more);
- an *objective* is any object with ``score_population(X) -> ndarray`` (lower
  is better) scoring a whole population of candidates at once;
  :class:`SSEObjective` is the paper's SSE, evaluated for the kernel schemes
  by one parallel numba call per population
  (:func:`sihd.kernels.sse_population`) and for any other
  :class:`~sihd.base.Differentiator` by building and running each candidate;
- :func:`tune` runs scipy's differential evolution (seeded, vectorized,
  deferred updating) on it and returns a :class:`TuneResult`.

Without a reference, :func:`tune` asks :mod:`sihd.criteria` for a
reference-free objective.

Examples
--------
>>> import numpy as np
>>> from sihd.tuning import tune
>>> h = 1e-3
>>> t = np.arange(2000) * h
>>> y = np.sin(2 * np.pi * 2 * t) + 1e-3 * np.random.default_rng(0).standard_normal(t.size)
>>> r = tune("sihd2", y, h, reference=4 * np.pi * np.cos(4 * np.pi * t), maxiter=5, popsize=6)
>>> sorted(r.params)
['alpha', 'lambda1', 'lambda2', 'mu', 'theta1', 'theta2']
>>> r.params["lambda1"]
1000000.0
"""

from __future__ import annotations

import math
import numbers
import sys
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol, Sequence

import numpy as np

from . import kernels as K
from ._validation import POSITIVE, Range, as_signal, check_real
from .schemes import SCHEMES

__all__ = [
    "Param", "SearchSpace", "SPACES", "register_space", "get_space", "Objective",
    "SSEObjective", "TuneResult", "tune", "KERNEL_CODES",
]

#: methods evaluated by :func:`sihd.kernels.sse_population`, with their kernel code
#: and the parameters their class fixes (not exposed to the user)
KERNEL_CODES: dict[str, tuple[int, dict[str, float]]] = {
    cls.method: (cls._code, dict(cls._fixed)) for cls in SCHEMES
}

#: order of the kernels' parameter vector (see :mod:`sihd.kernels.steps`)
KERNEL_PARAMS = ("alpha", "mu", "lambda1", "lambda2", "theta1", "theta2")

#: score given to the optimizer for an unusable candidate (squares stay finite)
_HUGE = 1e150

#: largest theta searched: theta must stay in [0, 1) (the projectors divide by 1 - theta)
THETA_MAX = 1.0 - 1e-9


def _check_int(name: str, value, lo: int, hi: float = math.inf, note: str = "") -> int:
    """Return ``value`` as an int if it is an integer in ``[lo, hi]``.

    Only a Python int or a numpy integer is an integer here: a bool, a float
    (even a whole one) or a string raises TypeError, so that ``2.9`` is never
    truncated to 2. The messages name the argument, its value and the range
    (``note`` is appended to the range, e.g. to say where ``hi`` comes from).
    """
    allowed = f"an integer in [{lo}, {'inf)' if hi == math.inf else f'{hi}]'}{note}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}={value!r} ({type(value).__name__}) is not an integer: {name} must be {allowed}")
    v = int(value)
    if not lo <= v <= hi:
        raise ValueError(f"{name}={value!r} is out of range: {name} must be {allowed}")
    return v


def _finite_real(name: str, value) -> float:
    """``value`` as a float if it is a finite real number (TypeError/ValueError otherwise)."""
    return check_real(name, value, Range())


# --------------------------------------------------------------------------- spaces
@dataclass(frozen=True)
class Param:
    """One searched parameter.

    Parameters
    ----------
    name : str
        Name as in the Python API (``alpha``, ``mu``, ``theta1``...).
    lo, hi : float
        Closed search bounds, ``lo < hi``; both > 0 when ``log``.
    log : bool
        Search ``log10(value)`` uniformly instead of ``value``.
    integer : bool
        The parameter takes whole values (a filter order, a window length):
        candidates are rounded to the nearest integer.
    """

    name: str
    lo: float
    hi: float
    log: bool = False
    integer: bool = False

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise TypeError(f"name of a searched parameter must be a non-empty string, got {self.name!r}")
        for which in ("lo", "hi"):
            v = getattr(self, which)
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
                raise TypeError(f"search bound {which} of {self.name!r} must be a real number, "
                                f"got {v!r} ({type(v).__name__})")
            object.__setattr__(self, which, float(v))
        for which in ("log", "integer"):
            v = getattr(self, which)
            if not isinstance(v, (bool, np.bool_)):
                raise TypeError(f"{which} of {self.name!r} must be True or False, got {v!r} ({type(v).__name__})")
            object.__setattr__(self, which, bool(v))
        if not (math.isfinite(self.lo) and math.isfinite(self.hi) and self.lo < self.hi):
            raise ValueError(f"search bounds of {self.name!r} must be finite with lo < hi, got [{self.lo}, {self.hi}]")
        if self.log and self.lo <= 0:
            raise ValueError(f"log-scale bounds of {self.name!r} must be > 0, got lo={self.lo}")
        if self.integer and math.ceil(self.lo) > math.floor(self.hi):
            raise ValueError(f"integer parameter {self.name!r} has no whole value in its search bounds "
                             f"[{self.lo}, {self.hi}]")

    @property
    def natural_bounds(self) -> tuple[float, float]:
        """Smallest and largest value a candidate can take (whole ones for an integer parameter)."""
        if self.integer:
            return float(math.ceil(self.lo)), float(math.floor(self.hi))
        return self.lo, self.hi

    @property
    def internal_bounds(self) -> tuple[float, float]:
        """Bounds in the optimizer's coordinate (log10 for a log-scale parameter)."""
        if self.log:
            return math.log10(self.lo), math.log10(self.hi)
        return self.lo, self.hi


@dataclass(frozen=True)
class SearchSpace:
    """Parameters searched for one method, and those held fixed.

    Parameters
    ----------
    params : sequence of Param
        The searched parameters, in the order of the columns of a candidate
        matrix.
    fixed : dict, optional
        Parameters held at a value (e.g. ``lambda1 = lambda2 = 1e6`` as in the
        paper); reported in every result. Values must be finite real numbers
        (a string, a bool, NaN or inf raises); whether they are admissible
        for a method is checked when an objective is built for it
        (:class:`SSEObjective`).

    Raises
    ------
    TypeError
        If a parameter is not a :class:`Param`, or a fixed name or value is
        not a string / a real number.
    ValueError
        If a name repeats, is both searched and fixed, or a fixed value is
        not finite.

    Examples
    --------
    >>> s = SPACES["sihd2"]
    >>> s.names
    ('alpha', 'mu', 'theta1', 'theta2')
    >>> s.with_fixed(alpha=0.75).names
    ('mu', 'theta1', 'theta2')
    """

    params: tuple[Param, ...]
    fixed: dict[str, float] = field(default_factory=dict)

    def __post_init__(self):
        if isinstance(self.params, (str, bytes, Param, Mapping)) or not isinstance(self.params, Iterable):
            raise TypeError(f"params must be a sequence of Param, got {type(self.params).__name__}")
        object.__setattr__(self, "params", tuple(self.params))
        for p in self.params:
            if not isinstance(p, Param):
                raise TypeError(f"params must hold Param objects, got {p!r} ({type(p).__name__})")
        if not isinstance(self.fixed, Mapping):
            raise TypeError(f"fixed must be a dict of parameter values, got {self.fixed!r} "
                            f"({type(self.fixed).__name__})")
        for k in self.fixed:
            if not isinstance(k, str):
                raise TypeError(f"fixed parameter names must be strings, got {k!r} ({type(k).__name__})")
        object.__setattr__(self, "fixed", {k: _finite_real(k, v) for k, v in self.fixed.items()})
        names = [p.name for p in self.params]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate parameter names in search space: {names}")
        both = sorted(set(names) & set(self.fixed))
        if both:
            raise ValueError(f"parameters {both} are both searched and fixed")

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the searched parameters (columns of a candidate matrix)."""
        return tuple(p.name for p in self.params)

    @property
    def dim(self) -> int:
        return len(self.params)

    def internal_bounds(self) -> list[tuple[float, float]]:
        return [p.internal_bounds for p in self.params]

    def to_natural(self, U: np.ndarray) -> np.ndarray:
        """Map optimizer coordinates (..., d) to parameter values (..., d)."""
        X = np.array(U, dtype=np.float64, copy=True)
        for j, p in enumerate(self.params):
            if p.log:
                X[..., j] = 10.0 ** X[..., j]
            if p.integer:
                X[..., j] = np.round(X[..., j])
            # 10**log10(hi) may round past hi; rounding may leave [lo, hi] when a bound is not whole
            X[..., j] = np.clip(X[..., j], *p.natural_bounds)
        return X

    def to_internal(self, X: np.ndarray) -> np.ndarray:
        """Map parameter values (..., d) to optimizer coordinates."""
        U = np.array(X, dtype=np.float64, copy=True)
        for j, p in enumerate(self.params):
            if p.log:
                U[..., j] = np.log10(U[..., j])
        return U

    def as_dict(self, x: Sequence[float]) -> dict[str, float]:
        """One candidate (d,) as a full parameter dict, fixed values included."""
        return {**self.fixed, **{n: float(v) for n, v in zip(self.names, x)}}

    def as_matrix(self, candidates) -> np.ndarray:
        """A population as an (npop, d) matrix of searched values.

        ``candidates`` is an (npop, d) array (columns :attr:`names`) or a list
        of dicts holding at least the searched names. Values must be finite
        real numbers (TypeError/ValueError otherwise, naming the candidate).
        """
        if isinstance(candidates, np.ndarray) or (
            len(candidates) and not isinstance(candidates[0], Mapping)
        ):
            A = np.asarray(candidates)
            if A.dtype.kind not in "fiu":
                raise TypeError(f"candidates must hold real numbers, got dtype {A.dtype}")
            X = np.atleast_2d(A.astype(np.float64))
            if X.ndim != 2 or X.shape[1] != self.dim:
                raise ValueError(f"candidate matrix must have {self.dim} columns {self.names}, got shape {X.shape}")
            bad = np.argwhere(~np.isfinite(X))
            if bad.size:
                i, j = bad[0]
                raise ValueError(f"candidate {int(i)}: {self.names[j]}={float(X[i, j])!r} is not finite")
            return X
        rows = []
        for i, c in enumerate(candidates):
            if not isinstance(c, Mapping):
                raise TypeError(f"candidate {i} must be a dict like the others, got {c!r}")
            missing = [n for n in self.names if n not in c]
            if missing:
                raise ValueError(f"candidate {c!r} lacks searched parameter(s) {missing}")
            rows.append([_finite_real(f"candidate {i}: {n}", c[n]) for n in self.names])
        return np.array(rows, dtype=np.float64).reshape(len(rows), self.dim)

    def on_bound(self, x: Sequence[float], rtol: float = 1e-3) -> list[str]:
        """Names of the parameters within ``rtol`` of the search span from a bound."""
        u = self.to_internal(np.asarray(x, dtype=np.float64))
        out = []
        for j, p in enumerate(self.params):
            lo, hi = p.internal_bounds
            tol = rtol * (hi - lo)
            if u[j] <= lo + tol or u[j] >= hi - tol:
                out.append(p.name)
        return out

    def with_fixed(self, **values: float) -> "SearchSpace":
        """A copy where the named parameters are fixed (searched ones are removed).

        Each value must be a finite real number (TypeError for a string or a
        bool, ValueError for NaN/inf). A name the space neither searches nor
        fixes is added as a fixed value: a space does not know its method's
        parameters, :func:`get_space` and :class:`SSEObjective` check them.
        """
        params = tuple(p for p in self.params if p.name not in values)
        return SearchSpace(params, {**self.fixed, **{k: _finite_real(k, v) for k, v in values.items()}})

    def with_bounds(self, **bounds: tuple[float, float]) -> "SearchSpace":
        """A copy with new bounds ``(lo, hi)`` (real numbers) for the named searched parameters."""
        names = set(self.names)
        unknown = sorted(set(bounds) - names)
        if unknown:
            raise ValueError(f"{unknown} are not searched parameters of this space {sorted(names)}")
        pairs = {}
        for k, b in bounds.items():
            if isinstance(b, (str, bytes)) or not isinstance(b, (Sequence, np.ndarray)) or len(b) != 2:
                raise TypeError(f"bounds of {k!r} must be a pair (lo, hi) of real numbers, got {b!r}")
            pairs[k] = (b[0], b[1])
        params = tuple(
            Param(p.name, pairs[p.name][0], pairs[p.name][1], p.log, p.integer)
            if p.name in pairs else p
            for p in self.params
        )
        return SearchSpace(params, self.fixed)


_MU = Param("mu", 1e-4, 1e5, log=True)
_MU_EXPLICIT = Param("mu", 1e-7, 1e4, log=True)  # explicit schemes need h*lambda1*mu < 2
_ALPHA = Param("alpha", 0.5 + 1e-9, 1.0 - 1e-9)
_THETA1 = Param("theta1", 0.0, THETA_MAX)
_THETA2 = Param("theta2", 0.0, THETA_MAX)
_LAMBDAS = {"lambda1": 1e6, "lambda2": 1e6}

#: method name -> default search space (see :func:`register_space`)
SPACES: dict[str, SearchSpace] = {}


def register_space(method: str, space: SearchSpace) -> SearchSpace:
    """Register (or replace) the default search space of ``method``."""
    if not isinstance(method, str) or not method:
        raise TypeError(f"method must be a non-empty string, got {method!r} ({type(method).__name__})")
    if not isinstance(space, SearchSpace):
        raise TypeError(f"space must be a SearchSpace, got {type(space).__name__}")
    SPACES[method] = space
    return space


register_space("sihd1", SearchSpace((_ALPHA, _MU, _THETA1), _LAMBDAS))
register_space("sihd2", SearchSpace((_ALPHA, _MU, _THETA1, _THETA2), _LAMBDAS))
register_space("explicit_homogeneous", SearchSpace((Param("alpha", 0.5, 1.0), _MU_EXPLICIT), _LAMBDAS))
register_space("explicit_levant", SearchSpace((_MU_EXPLICIT,), _LAMBDAS))
register_space("high_gain", SearchSpace((_MU_EXPLICIT,), _LAMBDAS))
register_space("implicit_levant", SearchSpace((Param("mu", 1e-4, 1e5, log=True),), _LAMBDAS))
register_space("implicit_homogeneous", SearchSpace((_ALPHA, _MU), _LAMBDAS))
# the baselines of sihd.baselines; a cutoff is clipped below Nyquist by get_space(h=...)
_CUTOFF = Param("cutoff", 0.5, 5000.0, log=True)
register_space("butterworth_highpass", SearchSpace((_CUTOFF,)))
register_space("butterworth_lowpass_difference", SearchSpace((Param("order", 1, 8, integer=True), _CUTOFF)))
register_space("savitzky_golay_causal", SearchSpace(
    (Param("window", 3, 400, log=True, integer=True), Param("polyorder", 1, 4, integer=True))))
register_space("kalman_ca", SearchSpace((Param("q", 1e-6, 1e18, log=True),), {"r": 1.0}))
register_space("alpha_beta", SearchSpace(
    (Param("alpha", 1e-4, 1.5, log=True), Param("beta", 1e-8, 1.0, log=True)), {"gamma": 0.0}))

#: highest cutoff searched, as a fraction of the sampling rate (Nyquist is 0.5)
CUTOFF_MAX = 0.45


def get_space(method: str, space: SearchSpace | None = None, fixed: dict | None = None,
              h: float | None = None) -> SearchSpace:
    """The search space to use: ``space`` or the registered one, with ``fixed`` applied.

    Parameters
    ----------
    method : str
        The method searched.
    space : SearchSpace, optional
        Default: the one registered for ``method`` (:data:`SPACES`).
    fixed : dict, optional
        Parameters to hold fixed (removed from the search). When ``method``
        is a name of :data:`sihd.METHODS` every key must be one of its
        parameters (``param_ranges``) and every value inside that
        parameter's range, with the messages of the method's constructor;
        otherwise every key must be searched or fixed by ``space``, and every
        value finite. A string, a bool or any other non-real value raises
        TypeError.
    h : float, optional
        Sampling period (s), > 0. A ``cutoff`` searched in Hz is then kept
        below ``CUTOFF_MAX/h`` (the Nyquist frequency is ``0.5/h``).

    Returns
    -------
    SearchSpace

    Raises
    ------
    TypeError, ValueError
        As described above; the message names the argument, its value and
        what is allowed.
    """
    if space is None:
        if not isinstance(method, str) or method not in SPACES:
            raise ValueError(
                f"no search space registered for method={method!r}; pass space= or call "
                f"sihd.tuning.register_space (registered: {sorted(SPACES)})"
            )
        space = SPACES[method]
    elif not isinstance(space, SearchSpace):
        raise TypeError(f"space must be a SearchSpace, got {space!r} ({type(space).__name__})")
    if h is not None:
        h = check_real("h", h, POSITIVE)
    if fixed is not None:
        fixed = _check_fixed(method, fixed, space)
    if fixed:
        space = space.with_fixed(**fixed)
    if h is not None and "cutoff" in space.names:
        p = space.params[space.names.index("cutoff")]
        hi = min(p.hi, CUTOFF_MAX / h)
        space = space.with_bounds(cutoff=(min(p.lo, hi / 100.0), hi))
    return space


def _method_class(method):
    """The class registered under ``method``, or None."""
    from .methods import _REGISTRY

    return _REGISTRY.get(method) if isinstance(method, str) else None


def _check_fixed(method, fixed, space: SearchSpace) -> dict[str, float]:
    """Validate the ``fixed=`` argument against ``method``'s parameters (see :func:`get_space`)."""
    if not isinstance(fixed, Mapping):
        raise TypeError(f"fixed must be a dict of parameter values, got {fixed!r} ({type(fixed).__name__})")
    cls = _method_class(method)
    if cls is not None:
        ranges = dict(cls.param_ranges)
        whose = f"method={method!r}"
    else:
        ranges = {n: Range() for n in (*space.names, *space.fixed)}
        whose = "this search space"
    unknown = [k for k in fixed if not isinstance(k, str) or k not in ranges]
    if unknown:
        raise ValueError(f"fixed={dict(fixed)!r} names unknown parameter(s) {unknown}: "
                         f"the parameters of {whose} are {sorted(ranges)}")
    return {k: float(check_real(k, v, ranges[k])) for k, v in fixed.items()}


def _check_admissible(cls, method: str, h: float, space: SearchSpace) -> None:
    """Check that ``space`` only holds parameters of ``cls`` with admissible values.

    Every searched name and fixed name must be one of ``cls.param_ranges``;
    every fixed value and both (natural) bounds of every searched parameter
    must lie in its range (so that every candidate does); and the
    constructor must accept at least one of the middle of the search box and
    its two extreme corners (it also checks relations between parameters,
    e.g. a cutoff below the Nyquist frequency or polyorder < window).
    """
    ranges = cls.param_ranges
    allowed = sorted(ranges)
    bad = [n for n in space.names if n not in ranges]
    if bad:
        raise ValueError(f"searched parameter(s) {bad} are not parameters of method={method!r}: "
                         f"its parameters are {allowed}")
    bad = [n for n in space.fixed if n not in ranges]
    if bad:
        raise ValueError(f"fixed parameter(s) {bad} are not parameters of method={method!r}: "
                         f"its parameters are {allowed}")
    for k, v in space.fixed.items():
        check_real(k, v, ranges[k])
    for p in space.params:
        for which, v in zip(("lo", "hi"), p.natural_bounds):
            if not ranges[p.name].contains(v):
                raise ValueError(f"search bound {which} of {p.name!r} = {v!r} is out of range: "
                                 f"{p.name} must be {ranges[p.name]}")
    lo = np.array([b[0] for b in space.internal_bounds()])
    hi = np.array([b[1] for b in space.internal_bounds()])
    first = None
    for u in ((lo + hi) / 2.0, lo, hi):
        try:
            cls(h=h, **space.as_dict(space.to_natural(u)))
            return
        except (ValueError, TypeError, OverflowError, ZeroDivisionError, FloatingPointError) as exc:
            first = first or exc
    raise ValueError(
        f"method={method!r} rejects the parameters of this search at the middle and at both ends of the "
        f"search bounds (fixed: {space.fixed}, searched: {list(space.names)}): {first}"
    ) from None


# ------------------------------------------------------------------- objectives
class Objective(Protocol):
    """What :func:`tune` minimizes.

    ``space`` is the :class:`SearchSpace` the candidates live in;
    ``score_population(X)`` takes an (npop, d) matrix (columns
    ``space.names``) or a list of parameter dicts and returns an (npop,)
    float64 array, lower is better, ``+inf`` for an unusable candidate.
    """

    space: SearchSpace

    def score_population(self, X) -> np.ndarray: ...


def _records(a, name: str) -> np.ndarray:
    arr, _ = as_signal(a, name)  # real dtype (no string conversion), shape (n,) or (n, r)
    if arr.shape[0] < 2:
        raise ValueError(f"{name} must have shape (n,) or (n, r) with n >= 2, got shape {np.shape(a)}")
    if not np.all(np.isfinite(arr)):
        i, j = (int(k) for k in np.argwhere(~np.isfinite(arr))[0])
        raise ValueError(f"{name}[{i}, {j}]={float(arr[i, j])!r} is not finite")
    return np.ascontiguousarray(arr)


class SSEObjective:
    """The paper's SSE (footnote 2) against a reference, averaged over records.

    Parameters
    ----------
    method : str
        A name of :data:`sihd.METHODS`.
    y : array_like, shape (n,) or (n, r)
        Signal samples: r independent records of n samples at period ``h``.
    h : float
        Sampling period in seconds, > 0.
    reference : array_like, shape like ``y``
        Reference derivative of each record, in unit of y per second.
    start : int, optional
        First scored sample, an integer in [0, n - 1]; default ``n // 2``
        (the second half).
    space : SearchSpace, optional
        Search space; default the registered one of ``method``.
    fixed : dict, optional
        Extra parameters held fixed, checked as by :func:`get_space`.

    Raises
    ------
    TypeError, ValueError
        For a bad argument, with a message naming it. Also when the search
        space names a parameter ``method`` does not have, holds a fixed
        value or a search bound outside the parameter's range, or when the
        method's constructor rejects the middle and both extreme corners of
        the search box (e.g. a fixed cutoff above the Nyquist frequency).

    Notes
    -----
    Every record is differentiated from the default initial state
    (x1 = y[0], x2 = 0). For the kernel schemes (:data:`KERNEL_CODES`) a
    population is scored by one call of :func:`sihd.kernels.sse_population`,
    parallel over candidates. Any other method is built with ``make`` and run
    by ``process`` once per candidate; a candidate whose parameters are
    rejected or whose estimate overflows scores ``+inf``.
    """

    def __init__(self, method: str, y, h: float, reference, start: int | None = None, *,
                 space: SearchSpace | None = None, fixed: dict | None = None):
        from .methods import get_method

        self.cls = get_method(method)
        self.method = method
        self.h = check_real("h", h, POSITIVE)
        self.y = _records(y, "y")
        self.reference = _records(reference, "reference")
        if self.reference.shape != self.y.shape:
            raise ValueError(f"reference shape {self.reference.shape} differs from y shape {self.y.shape}")
        n = self.y.shape[0]
        self.start = n // 2 if start is None else _check_int("start", start, 0, n - 1)
        self.space = get_space(method, space, fixed, h=self.h)
        _check_admissible(self.cls, method, self.h, self.space)
        self._ranges = [self.cls.param_ranges[nm] for nm in self.space.names]
        self.nfev = 0
        self._kernel = KERNEL_CODES.get(method) if method in KERNEL_CODES else None
        if self._kernel is not None:
            code, cls_fixed = self._kernel
            base = {**self.cls.defaults, **cls_fixed, **self.space.fixed}
            self._base = np.array([float(base.get(k, 0.0)) for k in KERNEL_PARAMS])
            self._cols = [KERNEL_PARAMS.index(nm) for nm in self.space.names]

    def params_of(self, x: Sequence[float]) -> dict[str, float]:
        """Full keyword parameters of one candidate, in the Python API's names."""
        d = self.space.as_dict(x)
        return {k: v for k, v in d.items() if k in self.cls.param_ranges}

    def score_population(self, X) -> np.ndarray:
        """SSE of each candidate of ``X`` ((npop, d) or list of dicts); +inf if unusable.

        A candidate outside its method's parameter ranges scores +inf on both
        paths (the kernels do not check their parameters).
        """
        X = self.space.as_matrix(X)
        self.nfev += X.shape[0]
        if self._kernel is not None:
            out = self._score_kernel(X)
        else:
            out = np.array([self._score_one(x) for x in X], dtype=np.float64)
        return np.where(np.isnan(out), math.inf, out)

    def _score_kernel(self, X: np.ndarray) -> np.ndarray:
        ok = np.ones(X.shape[0], dtype=bool)
        for j, r in enumerate(self._ranges):  # Range.contains, one column at a time
            v = X[:, j]
            ok &= np.isfinite(v)
            ok &= (v >= r.lo) if r.lo_closed else (v > r.lo)
            ok &= (v <= r.hi) if r.hi_closed else (v < r.hi)
            if r.integer:
                ok &= v == np.trunc(v)
        out = np.full(X.shape[0], math.inf)
        if not ok.any():
            return out
        P = np.empty((int(ok.sum()), len(KERNEL_PARAMS)))
        P[:] = self._base
        P[:, self._cols] = X[ok]
        part = np.empty(P.shape[0])
        K.sse_population(self._kernel[0], P, self.y, self.reference, self.h, self.start, part)
        out[ok] = part
        return out

    def _score_one(self, x) -> float:
        try:
            d = self.cls(h=self.h, **self.params_of(x))
            est = d.process(self.y).x2
        except (ValueError, OverflowError, FloatingPointError, ZeroDivisionError):
            return math.inf
        err = np.asarray(est, dtype=np.float64).reshape(self.y.shape)[self.start:] - self.reference[self.start:]
        v = float(np.mean(np.mean(err * err, axis=0)))
        return v if math.isfinite(v) else math.inf


def _kernel_row(method: str, params: dict) -> list[float]:
    """The kernels' parameter row of a kernel scheme's keyword parameters."""
    from .methods import get_method

    cls = get_method(method)
    full = {**cls.defaults, **KERNEL_CODES[method][1], **params}
    return [float(full.get(k, 0.0)) for k in KERNEL_PARAMS]


# ----------------------------------------------------------------------- tuner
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

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly summary."""
        return {
            "method": self.method, "params": dict(self.params), "score": self.score,
            "on_bound": list(self.on_bound), "nfev": self.nfev, "nit": self.nit,
            "elapsed_s": self.elapsed, "seed": self.seed, "message": self.message,
        }


def _want_progress(progress) -> bool:
    if progress is None:
        try:
            return sys.stderr.isatty()
        except (AttributeError, ValueError):
            return False
    return bool(progress)


def tune(method: str, y, h: float, reference=None, *, space: SearchSpace | None = None,
         fixed: dict | None = None, maxiter: int = 60, popsize: int = 16, seed: int = 0,
         start: int | None = None, progress: bool | None = False, objective: Objective | None = None,
         tol: float = 0.0, init: str | np.ndarray = "latinhypercube", mutation=(0.5, 1.0),
         recombination: float = 0.7, tie_break: Callable[[dict], float] | None = None,
         tie_rtol: float = 1e-3, prefer_insensitive: bool = True, desc: str | None = None) -> TuneResult:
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
        None, the reference-free criterion of
        ``sihd.criteria.reference_free_objective`` is minimized.
    space : SearchSpace, optional
        Default: ``SPACES[method]`` (lambda1 = lambda2 = 1e6 fixed as in the
        paper, mu on a log scale, theta in [0, 1 - 1e-9], alpha in (0.5, 1)).
    fixed : dict, optional
        Parameters to hold fixed (removed from the search). Every key must be
        a parameter of ``method`` and every value a real number inside its
        range (the messages of the method's constructor); the resulting
        parameter set must be accepted by the constructor
        (see :func:`get_space` and :class:`SSEObjective`).
    maxiter : int
        Differential-evolution generations, an integer >= 1.
    popsize : int
        Population size multiplier, an integer >= 2 (the population holds
        ``popsize * d`` candidates).
    seed : int
        Seed of the optimizer, an integer >= 0; same inputs and seed give the
        same result. ``None`` (an unseeded run) is rejected with a TypeError:
        a tuning run is always reproducible, pass another integer for
        another run.
    start : int, optional
        First scored sample, an integer >= 0 and below the number of scored
        samples: at most n - 1 with a reference (default n // 2); without
        one it is passed to the reference-free criterion, at most
        n - window - 1 (default n // 10).
    progress : bool, None or a progress bar
        Show a tqdm bar (None: only when stderr is a terminal). An object
        with an ``update(n)`` method (e.g. a tqdm bar shared by several
        runs) is advanced by 1 per generation instead, and not closed.
    objective : Objective, optional
        Minimize this instead (its ``space`` is used). It then holds the
        data, the search space and the scored samples: giving ``reference``,
        ``space``, ``fixed`` or ``start`` with it raises ValueError.
    tol : float
        Relative convergence tolerance of the population (scipy's ``tol``),
        >= 0; 0 runs every generation.
    init, mutation
        Passed to :func:`scipy.optimize.differential_evolution`.
    recombination : float
        Crossover probability in [0, 1], passed to scipy.
    tie_break : callable, optional
        ``tie_break(params) -> float``: among final-population candidates whose
        score is within ``tie_rtol`` (relative) of the best, return the one
        with the smallest ``tie_break`` value (e.g. a sensitivity measure).
    prefer_insensitive : bool
        For the kernel schemes, when no ``tie_break`` is given: among the
        final-population candidates whose score equals the best to 1e-6
        (relative), return the one whose output is least changed by a 1-ulp
        change of one input sample (:func:`sihd.sensitivity.prefer_insensitive`;
        some admissible parameter sets make the recursion chaotic, see
        docs/robustness.md).
    tie_rtol : float
        Relative score margin counted as a tie, >= 0.
    desc : str, optional
        Label of the progress bar.

    Returns
    -------
    TuneResult
        Its ``score`` is always finite.

    Raises
    ------
    TypeError, ValueError
        For a bad argument, with a message naming it, its value and the
        allowed range (integer arguments must be a Python or numpy integer,
        not a bool or a float).
    RuntimeError
        If no candidate gave a finite score below 1e150 (e.g. samples so
        large that the squared error overflows).
    """
    from scipy.optimize import differential_evolution

    t0 = time.perf_counter()
    maxiter = _check_int("maxiter", maxiter, 1)
    popsize = _check_int("popsize", popsize, 2)
    seed = _check_int("seed", seed, 0)
    if start is not None:
        start = _check_int("start", start, 0)  # the objective checks the upper end (it knows n)
    h = check_real("h", h, POSITIVE)
    tol = check_real("tol", tol, Range(0.0, math.inf))
    recombination = check_real("recombination", recombination, Range(0.0, 1.0))
    tie_rtol = check_real("tie_rtol", tie_rtol, Range(0.0, math.inf))
    if tie_break is not None and not callable(tie_break):
        raise TypeError(f"tie_break must be callable or None, got {tie_break!r} ({type(tie_break).__name__})")
    if desc is not None and not isinstance(desc, str):
        raise TypeError(f"desc must be a string or None, got {desc!r} ({type(desc).__name__})")
    if objective is None:
        if reference is None:
            from . import criteria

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
        if not isinstance(getattr(objective, "space", None), SearchSpace) or not callable(
                getattr(objective, "score_population", None)):
            raise TypeError(f"objective must have a SearchSpace attribute space and a score_population(X) "
                            f"method, got {type(objective).__name__}")
    sp = objective.space
    if sp.dim == 0:
        raise ValueError(f"nothing to tune for {method!r}: every parameter is fixed")

    count = [0]

    def func(U):  # U: (d, S) in internal coordinates
        count[0] += np.shape(U)[1] if np.ndim(U) == 2 else 1
        X = sp.to_natural(np.asarray(U, dtype=np.float64).T)
        f = np.asarray(objective.score_population(X), dtype=np.float64)
        return np.where(np.isfinite(f) & (f < _HUGE), f, _HUGE)

    bar = None
    shared = progress is not None and not isinstance(progress, bool) and callable(getattr(progress, "update", None))
    if shared:
        bar = progress
    elif _want_progress(progress):
        try:
            from tqdm.auto import tqdm
        except ImportError:  # the bar is a convenience: run without it
            tqdm = None
        if tqdm is not None:
            bar = tqdm(total=maxiter, desc=desc or f"tuning {method}", leave=False, file=sys.stderr)

    def callback(intermediate_result=None, *a):
        if bar is not None:
            bar.update(1)
        return False

    kw = dict(
        strategy="best1bin", maxiter=maxiter, popsize=popsize, tol=tol, atol=0.0, mutation=mutation,
        recombination=recombination, init=init, polish=False, updating="deferred", vectorized=True,
        callback=callback,
    )
    import inspect

    if "rng" in inspect.signature(differential_evolution).parameters:
        kw["rng"] = np.random.default_rng(seed)
    else:  # pragma: no cover - older scipy
        kw["seed"] = seed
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
            + ("" if reference is None else " and of the reference") + " and the search space"
        )
    if tie_break is not None:
        pop = sp.to_natural(np.asarray(res.population))
        en = np.asarray(res.population_energies, dtype=np.float64)
        ok = np.flatnonzero(en <= score * (1.0 + tie_rtol) + 0.0)
        keys = []
        for i in ok:
            cand = sp.as_dict(pop[i])
            k = tie_break(cand)
            if isinstance(k, (bool, np.bool_)) or not isinstance(k, numbers.Real) or not math.isfinite(k):
                raise ValueError(f"tie_break returned {k!r} for {cand}: it must return a finite real number")
            keys.append(float(k))
        i = ok[int(np.argmin(keys))]
        x, score = pop[i], float(en[i])
    elif prefer_insensitive and method in KERNEL_CODES and hasattr(objective, "params_of"):
        from .sensitivity import prefer_insensitive as _prefer

        pop = sp.to_natural(np.asarray(res.population))
        en = np.asarray(res.population_energies, dtype=np.float64)
        rows = np.array([_kernel_row(method, objective.params_of(p)) for p in pop])
        records = getattr(objective, "y", None)
        i = _prefer(method, rows, np.where(en < _HUGE, en, np.inf), y if records is None else records, h)
        if en[i] <= score * (1.0 + 1e-6):
            x, score = pop[i], float(en[i])
    params = sp.as_dict(x)
    if hasattr(objective, "params_of"):
        params = objective.params_of(x)
    return TuneResult(
        method=method, params=params, score=score, on_bound=sp.on_bound(x), nfev=count[0],
        nit=int(res.nit), elapsed=time.perf_counter() - t0, seed=seed, space=sp,
        message=str(res.message),
    )
