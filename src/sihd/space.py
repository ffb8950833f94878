"""Search spaces: which parameters a tuner searches, over which bounds, on which scale.

A :class:`SearchSpace` is a tuple of searched :class:`Param` and a dict of
fixed values. Each method class declares its own (``search_space``, and
``bench_space`` where the benchmark searches differently): see
:mod:`sihd.tuning.registry` for the space of a method by name. A
:class:`Range` is the interval a class allows a parameter (``param_ranges``),
which its constructor checks.

This module is a leaf (it imports nothing of sihd but the validation
helpers): the method classes build their spaces from it at import, and the
tuner reads them, without either package importing the other.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ._validation import Range, check_real

__all__ = ["Param", "SearchSpace", "Range", "THETA_MAX", "CUTOFF_MAX"]

#: largest theta searched: theta must stay in [0, 1) (the projectors divide by 1 - theta)
THETA_MAX = 1.0 - 1e-9

#: highest cutoff searched, as a fraction of the sampling rate (Nyquist is 0.5)
CUTOFF_MAX = 0.45


def _finite_real(name: str, value):
    """``value`` if it is a finite real number (an int stays an int), TypeError/ValueError otherwise."""
    if isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_)):
        check_real(name, float(value) if abs(int(value)) < 2**1023 else value, Range())
        return int(value)
    return check_real(name, value, Range())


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
        (:class:`sihd.tuning.SSEObjective`).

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
    >>> s = SearchSpace((Param("alpha", 0.5, 0.99), Param("mu", 1e-4, 1e5, log=True)), {"lambda1": 1e6})
    >>> s.names
    ('alpha', 'mu')
    >>> s.with_fixed(alpha=0.75).names
    ('mu',)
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
        """One candidate (d,) as a full parameter dict, fixed values included.

        Integer parameters are given as ints (the candidate's value rounded).
        """
        out = dict(self.fixed)
        for p, v in zip(self.params, x):
            out[p.name] = int(round(float(v))) if p.integer else float(v)
        return out

    def middle(self) -> dict[str, float]:
        """The middle of the space, as :meth:`as_dict` gives a candidate: fixed values included.

        Each searched parameter is at the midpoint of its interval in the
        optimizer's coordinate: ``(lo + hi)/2``, or ``sqrt(lo*hi)`` on a log
        scale (an integer rounded).
        """
        lo = np.array([b[0] for b in self.internal_bounds()])
        hi = np.array([b[1] for b in self.internal_bounds()])
        return self.as_dict(self.to_natural(lo + 0.5 * (hi - lo)))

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
        parameters, :func:`sihd.tuning.get_space` and :class:`sihd.tuning.SSEObjective` check them.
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

