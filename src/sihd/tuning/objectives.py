"""What the tuner minimizes: the paper's SSE against a reference.

An *objective* is any object with a :class:`~sihd.tuning.SearchSpace`
attribute ``space`` and a ``score_population(X) -> ndarray`` method (lower is
better) scoring a whole population of candidates at once.
:class:`SSEObjective` is the paper's SSE (footnote 2), evaluated for the
methods run by the numba loops by one parallel call per population (the
population loop of :mod:`sihd.kernels.loops`), and for any other method by
building and running each candidate. The reference-free criterion of
:mod:`sihd.criteria` wraps it.
"""

from __future__ import annotations

import math
from typing import Protocol, Sequence

import numpy as np

from .. import kernels as K
from .. import metrics
from .._validation import POSITIVE, as_signal, check_int, check_real
from ..methods import get_method
from .registry import check_admissible, get_space
from .spaces import SearchSpace

__all__ = ["Objective", "SSEObjective", "records"]


class Objective(Protocol):
    """What :func:`sihd.tuning.tune` minimizes.

    ``space`` is the :class:`SearchSpace` the candidates live in;
    ``score_population(X)`` takes an (npop, d) matrix (columns
    ``space.names``) or a list of parameter dicts and returns an (npop,)
    float64 array, lower is better, ``+inf`` for an unusable candidate.
    """

    space: SearchSpace

    def score_population(self, X) -> np.ndarray: ...


def records(a, name: str) -> np.ndarray:
    """``a`` as a finite float64 (n, r) array of r records, n >= 2 (errors name ``name``)."""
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
        Search space; default the method's (:func:`sihd.tuning.get_space`).
    fixed : dict, optional
        Extra parameters held fixed, checked as by :func:`sihd.tuning.get_space`.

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
    (x1 = y[0], x2 = 0). For a method with a ``kernel`` (the schemes of
    :mod:`sihd.schemes`) a population is scored by one call of the population
    loop, parallel over candidates. Any other method is built and run by
    ``process`` once per candidate; a candidate whose parameters are rejected
    or whose estimate overflows scores ``+inf``. Both give
    :func:`sihd.metrics.sse` of each record, averaged over records.
    """

    def __init__(self, method: str, y, h: float, reference, start: int | None = None, *,
                 space: SearchSpace | None = None, fixed: dict | None = None):
        self.cls = get_method(method)
        self.method = method
        self.h = check_real("h", h, POSITIVE)
        self.y = records(y, "y")
        self.reference = records(reference, "reference")
        if self.reference.shape != self.y.shape:
            raise ValueError(f"reference shape {self.reference.shape} differs from y shape {self.y.shape}")
        n = self.y.shape[0]
        self.start = n // 2 if start is None else check_int("start", start, 0, n - 1)
        self.space = get_space(method, space, fixed, h=self.h)
        check_admissible(self.cls, method, self.h, self.space)
        ranges = {**self.cls.param_ranges, **self.cls.search_ranges}
        self._ranges = [ranges[nm] for nm in self.space.names]
        self.nfev = 0

    def with_space(self, space: SearchSpace) -> "SSEObjective":
        """The same objective (data, reference, scored samples) over another search space."""
        return SSEObjective(self.method, self.y, self.h, self.reference, self.start, space=space)

    def params_of(self, x: Sequence[float]) -> dict:
        """Full keyword parameters of one candidate, in the Python API's names."""
        d = self.cls.from_search(self.space.as_dict(x))
        return {k: v for k, v in d.items() if k in self.cls.param_ranges}

    def score_population(self, X) -> np.ndarray:
        """SSE of each candidate of ``X`` ((npop, d) or list of dicts); +inf if unusable.

        A candidate outside its method's parameter ranges scores +inf on both
        paths (the kernels do not check their parameters).
        """
        X = self.space.as_matrix(X)
        self.nfev += X.shape[0]
        if self.cls.kernel is not None:
            out = self._score_kernel(X)
        else:
            out = np.array([self._score_one(x) for x in X], dtype=np.float64)
        return np.where(np.isnan(out), math.inf, out)

    def score_params(self, candidates) -> np.ndarray:
        """SSE of each candidate given by its constructor parameters (a list of dicts, e.g. tuned ones).

        The search space is not involved: a candidate may hold parameters the
        space derives (the coefficients of SIHD-n from its poles). +inf if unusable.
        """
        out = np.empty(len(candidates))
        for i, prm in enumerate(candidates):
            prm = {k: v for k, v in prm.items() if k != "h"}
            if self.cls.kernel is not None:
                try:
                    self.cls(h=self.h, **prm)  # validates what the kernel does not check
                except (ValueError, TypeError, OverflowError):
                    out[i] = math.inf
                    continue
                P = self.cls.kernel_rows(prm, 1)
                out[i] = K.sse_population(self.cls.kernel_code(prm), P, self.cls.kernel_sizes(prm), self.y,
                                          self.reference, self.h, self.start)[0]
            else:
                out[i] = self._score_params_one(prm)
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
        cols = dict(self.space.fixed)
        cols.update({nm: X[ok, j] for j, nm in enumerate(self.space.names)})
        P = self.cls.kernel_rows(cols, int(ok.sum()))
        out[ok] = K.sse_population(self.cls.kernel_code(cols), P, self.cls.kernel_sizes(cols), self.y,
                                   self.reference, self.h, self.start)
        return out

    def _score_one(self, x) -> float:
        return self._score_params_one(self.params_of(x))

    def _score_params_one(self, prm) -> float:
        try:
            d = self.cls(h=self.h, **prm)
            est = d.process(self.y).x2
        except (ValueError, OverflowError, FloatingPointError, ZeroDivisionError):
            return math.inf
        v = metrics.sse(np.asarray(est, dtype=np.float64).reshape(self.y.shape), self.reference, self.start)
        return v if math.isfinite(v) else math.inf
