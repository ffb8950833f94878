"""What the tuner minimizes: the paper's SSE against a reference.

An *objective* is any object with a :class:`~sihd.space.SearchSpace`
attribute ``space`` and a ``score_population(X) -> ndarray`` method (lower is
better) scoring a whole population of candidates at once.
:class:`SSEObjective` is the paper's SSE (footnote 2), evaluated for the
methods run by the numba loops by one parallel call per population (the
population loop of :mod:`sihd.kernels.loops`), and for any other method by
building and running each candidate. The reference-free criterion of
:mod:`sihd.tuning.criteria` wraps it.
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
from ..space import SearchSpace

__all__ = ["Objective", "SSEObjective", "AmplitudeObjective", "records", "edge_weights", "EDGE_THRESHOLD"]

#: a step of the reference is a discontinuity when it exceeds its median by this many robust standard
#: deviations (1.4826 * the median absolute deviation of the steps)
EDGE_THRESHOLD = 8.0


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
    weights : array_like, shape like ``y``, optional
        Weight of each sample's squared error, finite and >= 0 (0 leaves the
        sample out); each record's score is then the weighted mean of
        :func:`sihd.metrics.sse`. Default: every sample weighs 1.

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
                 space: SearchSpace | None = None, fixed: dict | None = None, weights=None):
        self.cls = get_method(method)
        self.method = method
        self.h = check_real("h", h, POSITIVE)
        self.y = records(y, "y")
        self.reference = records(reference, "reference")
        if self.reference.shape != self.y.shape:
            raise ValueError(f"reference shape {self.reference.shape} differs from y shape {self.y.shape}")
        n = self.y.shape[0]
        self.start = n // 2 if start is None else check_int("start", start, 0, n - 1)
        if weights is None:
            self.weights = None
        else:
            w = records(weights, "weights")
            if w.shape != self.y.shape:
                raise ValueError(f"weights shape {w.shape} differs from y shape {self.y.shape}")
            if np.any(w < 0.0):
                i, j = (int(k) for k in np.argwhere(w < 0.0)[0])
                raise ValueError(f"weights[{i}, {j}]={float(w[i, j])!r} is out of range: weights must be >= 0")
            if not np.any(w[self.start:] > 0.0):
                raise ValueError("weights are 0 on every scored sample: nothing is left to tune on")
            self.weights = w
        self.space = get_space(method, space, fixed, h=self.h)
        check_admissible(self.cls, method, self.h, self.space)
        ranges = {**self.cls.param_ranges, **self.cls.search_ranges}
        self._ranges = [ranges[nm] for nm in self.space.names]
        self.nfev = 0

    def with_space(self, space: SearchSpace) -> "SSEObjective":
        """The same objective (data, reference, scored samples) over another search space."""
        return SSEObjective(self.method, self.y, self.h, self.reference, self.start, space=space,
                            weights=self.weights)

    def with_method(self, method: str) -> "SSEObjective":
        """The same data, reference, weights and scored samples for another method (its default space)."""
        return SSEObjective(method, self.y, self.h, self.reference, self.start, weights=self.weights)

    @property
    def excluded(self) -> int:
        """Scored samples of weight 0 (left out of the score), over all records."""
        return 0 if self.weights is None else int(np.sum(self.weights[self.start:] == 0.0))

    @property
    def scored(self) -> int:
        """Scored samples over all records (``(n - start) * r``)."""
        return int((self.y.shape[0] - self.start) * self.y.shape[1])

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
        if self.cls.kernel is not None and self.cls.tune_by_kernel:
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
            if self.cls.kernel is not None and self.cls.tune_by_kernel:
                try:
                    self.cls(h=self.h, **prm)  # validates what the kernel does not check
                except (ValueError, TypeError, OverflowError):
                    out[i] = math.inf
                    continue
                P = self.cls.kernel_rows(prm, 1)
                out[i] = K.sse_population(self.cls.kernel_for(prm), P, self.cls.kernel_sizes(prm), self.y,
                                          self.reference, self.h, self.start, weights=self.weights)[0]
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
        out[ok] = K.sse_population(self.cls.kernel_for(cols), P, self.cls.kernel_sizes(cols), self.y,
                                   self.reference, self.h, self.start, weights=self.weights)
        return out

    def _score_one(self, x) -> float:
        return self._score_params_one(self.params_of(x))

    def _score_params_one(self, prm) -> float:
        try:
            d = self.cls(h=self.h, **prm)
            est = d.process(self.y).x2
        except (ValueError, OverflowError, FloatingPointError, ZeroDivisionError):
            return math.inf
        v = metrics.sse(np.asarray(est, dtype=np.float64).reshape(self.y.shape), self.reference, self.start,
                        weights=self.weights)
        return v if math.isfinite(v) else math.inf


def edge_weights(reference, window: int, threshold: float = EDGE_THRESHOLD) -> np.ndarray:
    """Weights that leave out ``window`` samples around each discontinuity of ``reference``.

    A step ``d_k = reference[k] - reference[k-1]`` of record j is a
    discontinuity when ``|d_k - median(d)| > threshold * 1.4826 * MAD(d)``
    (MAD, the median absolute deviation of the record's steps: the robust
    standard deviation of a normal sample), ``|d_k| > 0``, and ``|d_k|`` is
    not below either neighbouring step (the largest of a run: the decay after
    a jump, e.g. an RC circuit's, is not a discontinuity of its own). Samples
    ``k - window .. k + window`` of every discontinuity get weight 0, the
    others 1. A smooth reference (a sine, a chirp) has steps within a few
    MADs of their median, and nothing is left out.

    Parameters
    ----------
    reference : array_like, shape (n,) or (n, r)
        Reference derivative, finite.
    window : int
        Samples left out on each side of a discontinuity, an integer >= 0.
    threshold : float
        Robust standard deviations a step must exceed, > 0.

    Returns
    -------
    ndarray, shape (n, r)
        0.0 or 1.0 per sample.
    """
    ref = records(reference, "reference")
    window = check_int("exclude_edges", window, 0)
    threshold = check_real("threshold", threshold, POSITIVE)
    n, r = ref.shape
    w = np.ones((n, r))
    d = np.diff(ref, axis=0)
    for j in range(r):
        dj = d[:, j]
        med = float(np.median(dj))
        mad = 1.4826 * float(np.median(np.abs(dj - med)))
        dev = np.abs(dj - med)
        # a MAD of 0 (a piecewise-constant reference): every non-zero deviation is a jump
        big = (dev > threshold * mad) & (np.abs(dj) > 0.0) if mad > 0.0 else (dev > 0.0)
        # only the largest step of a run: the decay that follows a jump (an RC's exponential) is not one
        a = np.abs(dj)
        peak = np.ones(a.size, dtype=bool)
        peak[1:] &= a[1:] >= a[:-1]
        peak[:-1] &= a[:-1] >= a[1:]
        jump = big & peak
        for k in np.flatnonzero(jump) + 1:
            w[max(0, k - window): min(n, k + window + 1), j] = 0.0
    return w


class AmplitudeObjective:
    """The SSE of the record scaled by several factors, each normalized by its factor squared.

    ``score = mean_a SSE(a*y, a*reference) / a**2`` over the factors ``a``:
    a homogeneous differentiator's response to ``a*y`` is not ``a`` times its
    response to ``y`` (unless mu is rescaled), so this objective prefers
    parameters that stay good when the signal's amplitude changes between
    tuning and use. Built from an :class:`SSEObjective` (its data, weights,
    scored samples and search space).
    """

    def __init__(self, base: SSEObjective, amplitudes: Sequence[float]):
        amps = tuple(float(check_real("amplitudes", a, POSITIVE)) for a in amplitudes)
        if not amps:
            raise ValueError("amplitudes must hold at least one factor > 0")
        self.base = base
        self.amplitudes = amps
        self.method, self.cls, self.h, self.space = base.method, base.cls, base.h, base.space
        self.y, self.reference, self.start, self.weights = base.y, base.reference, base.start, base.weights
        self._parts = [base if a == 1.0 else SSEObjective(base.method, a * base.y, base.h, a * base.reference,
                                                          base.start, space=base.space, weights=base.weights)
                       for a in amps]
        self.excluded, self.scored = base.excluded, base.scored

    @property
    def nfev(self) -> int:
        return self._parts[0].nfev

    def with_space(self, space: SearchSpace) -> "AmplitudeObjective":
        return AmplitudeObjective(self.base.with_space(space), self.amplitudes)

    def with_method(self, method: str) -> "AmplitudeObjective":
        return AmplitudeObjective(self.base.with_method(method), self.amplitudes)

    def params_of(self, x):
        return self.base.params_of(x)

    def score_population(self, X) -> np.ndarray:
        X = self.space.as_matrix(X)
        return sum(p.score_population(X) / (a * a) for p, a in zip(self._parts, self.amplitudes)) / len(self._parts)

    def score_params(self, candidates) -> np.ndarray:
        return sum(p.score_params(candidates) / (a * a) for p, a in zip(self._parts, self.amplitudes)) / len(self._parts)
