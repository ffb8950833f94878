"""What the tuner minimizes: the paper's SSE against a reference.

An *objective* is any object with a :class:`~sihd.space.SearchSpace`
attribute ``space`` and a ``score_population(X) -> ndarray`` method (lower is
better) scoring a whole population of candidates at once.
:class:`SSEObjective` is the paper's SSE (footnote 2), evaluated for the
methods run by the numba loops by one parallel call per population (the
population loop of :mod:`sihd.kernels.loops`), and for any other method by
building and running each candidate. The reference-free criterion of
:mod:`sihd.tuning.criteria` wraps it. :class:`RecoveryObjective` is the SSE
with the edges of a square-wave reference left out (:func:`edge_weights`),
bounded after each of them by the error of the plain tuning
(``Scoring(exclude_edges=W)``, :func:`edge_objectives`).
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

__all__ = ["Objective", "SSEObjective", "candidate_params", "AmplitudeObjective", "RecoveryObjective", "records", "edge_samples",
           "edge_weights", "recovery_weights", "edge_objectives", "exclusion_note",
           "EDGE_THRESHOLD"]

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


def candidate_params(cls, space: SearchSpace, x: Sequence[float]) -> dict:
    """The constructor parameters of ``cls`` for the point ``x`` of ``space`` (its searched coordinates
    mapped by ``cls.from_search``, fixed values included, names that are not parameters left out)."""
    d = cls.from_search(space.as_dict(x))
    return {k: v for k, v in d.items() if k in cls.param_ranges}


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
        return candidate_params(self.cls, self.space, x)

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


def edge_samples(reference, threshold: float = EDGE_THRESHOLD) -> list:
    """The discontinuities of each record of ``reference``: the first sample after each jump.

    A step ``d_k = reference[k] - reference[k-1]`` of record j is a jump
    (between samples k - 1 and k) when

    - ``|d_k - median(d)| > threshold * s``, where ``s`` is the robust
      standard deviation of the record's steps, ``1.4826 * MAD(d)`` (MAD, the
      median absolute deviation), raised to the reference's resolution (its
      smallest non-zero ``|d_k - median(d)|``) when that resolution is under
      ``1/threshold`` of the record's range: the steps of one level of a
      quantized reference are not jumps, while every step of a
      piecewise-constant one (a square wave, whose smallest step is its
      range) is;
    - ``|d_k| > 0`` and ``|d_k|`` is not below either neighbouring step (the
      largest of a run: the decay after a jump, e.g. an RC circuit's, is not
      a jump of its own);
    - ``k >= 2``: the record's first step has no step before it, so it cannot
      be told from the decay the record starts in, and is never a jump.

    A smooth reference (a sine, a chirp) has steps within a few robust
    standard deviations of their median: no jump. A jump smaller than about
    ``threshold`` times the sample-to-sample noise of a noisy reference is
    not found.

    Parameters
    ----------
    reference : array_like, shape (n,) or (n, r)
        Reference derivative, finite, any unit.
    threshold : float
        Robust standard deviations a step must exceed, > 0.

    Returns
    -------
    list of ndarray
        One int64 array per record: the samples ``k`` (in ``2 .. n - 1``,
        increasing) that follow a jump.

    Examples
    --------
    >>> edge_samples([0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0])[0].tolist()
    [3, 6]
    """
    ref = records(reference, "reference")
    threshold = check_real("threshold", threshold, POSITIVE)
    out = []
    for j, dj in enumerate(np.diff(ref, axis=0).T):
        med = float(np.median(dj))
        dev = np.abs(dj - med)
        scale = 1.4826 * float(np.median(dev))
        nonzero = dev[dev > 0.0]
        if nonzero.size:
            resolution = float(nonzero.min())
            span = float(np.ptp(ref[:, j]))
            # a quantized reference: its steps of one level are its resolution, not jumps
            if resolution * threshold < span:
                scale = max(scale, resolution)
        # a scale of 0 (a piecewise-constant reference): every non-zero deviation is a jump
        big = (dev > threshold * scale) & (np.abs(dj) > 0.0) if scale > 0.0 else (dev > 0.0)
        # only the largest step of a run: the decay that follows a jump (an RC's exponential) is not one
        a = np.abs(dj)
        peak = np.ones(a.size, dtype=bool)
        peak[1:] &= a[1:] >= a[:-1]
        peak[:-1] &= a[:-1] >= a[1:]
        peak[:1] = False  # the first step: nothing before it tells a jump from a decay
        out.append((np.flatnonzero(big & peak) + 1).astype(np.int64))
    return out


def edge_weights(reference, window: int, threshold: float = EDGE_THRESHOLD) -> np.ndarray:
    """Weights that leave out ``window`` samples on each side of each discontinuity of ``reference``.

    A jump between samples ``k - 1`` and ``k`` (:func:`edge_samples`) leaves
    out the ``window`` samples before it and the ``max(window, 1)`` after
    it, samples ``k - window .. k + max(window, 1) - 1``: every sample left
    out is within ``window`` samples of the switching instant
    (``k - 1/2``), and ``window=0`` leaves out the first sample after the
    jump only. Those samples get weight 0, the others 1. A smooth reference
    (a sine, a chirp) has no jump, and nothing is left out.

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

    Examples
    --------
    >>> edge_weights([0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0], 2)[:, 0].tolist()
    [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0]
    """
    ref = records(reference, "reference")
    window = check_int("exclude_edges", window, 0)
    n, r = ref.shape
    w = np.ones((n, r))
    for j, ks in enumerate(edge_samples(ref, threshold)):
        for k in ks:
            w[max(0, k - window): min(n, k + max(window, 1)), j] = 0.0
    return w


def recovery_weights(reference, window: int, threshold: float = EDGE_THRESHOLD) -> np.ndarray:
    """Weights 1 on the ``2 * window`` samples that follow each window of :func:`edge_weights`, 0 elsewhere.

    For a jump between samples ``k - 1`` and ``k`` (:func:`edge_samples`):
    samples ``k + window .. k + 3 * window - 1``, those ``window`` to
    ``3 * window`` samples after the switching instant, but none of another
    jump's window. Where the estimate must have recovered from the jump
    (:class:`RecoveryObjective`).

    Parameters
    ----------
    reference : array_like, shape (n,) or (n, r)
        Reference derivative, finite.
    window : int
        The window of :func:`edge_weights`, an integer >= 0 (0: no sample).
    threshold : float
        Robust standard deviations a step must exceed, > 0.

    Returns
    -------
    ndarray, shape (n, r)
        0.0 or 1.0 per sample.
    """
    ref = records(reference, "reference")
    window = check_int("exclude_edges", window, 0)
    n, r = ref.shape
    w = np.zeros((n, r))
    for j, ks in enumerate(edge_samples(ref, threshold)):
        for k in ks:
            w[min(n, k + window): min(n, k + 3 * window), j] = 1.0
    if window:
        w *= edge_weights(ref, window, threshold)
    return w


class RecoveryObjective:
    """The SSE outside the edges' windows, for estimates that have recovered from the edges by their end.

    ``masked`` scores the SSE with the windows of :func:`edge_weights` left
    out (an :class:`SSEObjective` or :class:`AmplitudeObjective` weighted by
    them), ``recovery`` the SSE over the ``2W`` samples that follow each
    window (:func:`recovery_weights`), the same kind of objective. With
    ``S0`` and ``R0`` the two scores of the parameters tuned on the plain SSE
    (nothing left out), a candidate scores

    ``S``                              if ``R <= R0`` (it has recovered),
    ``2 * max(S, S0) * (1 + (R - R0) / R0)``   otherwise,

    so that every candidate that has not recovered as well as the plain
    tuning scores above ``S0``, the score of the plain tuning's parameters,
    which have: the minimum is a candidate that has recovered (the search
    starts from those parameters), so the tuned estimate cannot hide a slow
    transient in the windows, since after them its error is at most that of
    the plain tuning, and among the estimates that recover so, it is the
    most accurate outside the windows. ``R`` and
    ``R0`` are mean squared errors (the squared RMS error after the windows).

    Parameters
    ----------
    masked, recovery : SSEObjective or AmplitudeObjective
        Over the same records, search space and scored samples.
    plain_point : dict
        The plain tuning's result in the search space's coordinates
        (``TuneResult.point``), scored by ``score_population`` as the
        optimizer scores it, for ``S0`` and ``R0``.

    Notes
    -----
    The optimizer's population should hold ``plain_point``: then the result
    is at least as good as it on both counts. The objective has no
    ``with_space``: a method's first stage (``tune_first``) would replace
    that population.
    """

    def __init__(self, masked, recovery, plain_point: dict):
        if masked.space.names != recovery.space.names:
            raise ValueError(f"masked and recovery objectives search different spaces: {masked.space.names} "
                             f"and {recovery.space.names}")
        self.masked, self.recovery = masked, recovery
        self.plain_point = dict(plain_point)
        self.method, self.cls, self.h, self.space = masked.method, masked.cls, masked.h, masked.space
        self.y, self.reference, self.start, self.weights = masked.y, masked.reference, masked.start, masked.weights
        self.excluded, self.scored = masked.excluded, masked.scored
        x0 = self._as_optimizer_sees(self.plain_point)
        self.plain_score = float(masked.score_population(x0)[0])
        self.plain_recovery = float(recovery.score_population(x0)[0])
        if not (math.isfinite(self.plain_score) and math.isfinite(self.plain_recovery)):
            raise ValueError(f"the plain tuning's parameters {plain_point} do not give a finite score")

    def internal_row(self, point: dict | None = None) -> np.ndarray:
        """``point`` (default the plain tuning's) as a row of the optimizer's population, shape (d,).

        In the search space's internal scale (a log-scaled parameter by its
        logarithm), clipped to its bounds: the row to seed the search with.
        """
        sp = self.space
        point = self.plain_point if point is None else point
        u = sp.to_internal(np.array([point[nm] for nm in sp.names], dtype=np.float64))
        lo = np.array([b[0] for b in sp.internal_bounds()])
        hi = np.array([b[1] for b in sp.internal_bounds()])
        return np.clip(u, lo, hi)

    def _as_optimizer_sees(self, point: dict) -> np.ndarray:
        # the point as the optimizer scores it (its row taken back to the natural scale), so that the limits
        # are bit for bit the scores of the seeded row
        return self.space.to_natural(self.internal_row(point)[None, :])

    @property
    def nfev(self) -> int:
        return self.masked.nfev

    def with_method(self, method: str) -> "RecoveryObjective":
        """The same data, windows and limits ``S0``, ``R0`` for another method (its default space).

        The plain tuning's point does not exist in another method's space:
        the limits are kept as numbers.
        """
        out = object.__new__(RecoveryObjective)
        out.__dict__.update(self.__dict__)
        out.masked, out.recovery = self.masked.with_method(method), self.recovery.with_method(method)
        out.method, out.cls, out.space = out.masked.method, out.masked.cls, out.masked.space
        out.plain_point = {}
        return out

    def with_weights(self, weights) -> "RecoveryObjective":
        """The same recovery samples and limit ``R0``, the SSE outside the windows weighted by ``weights``.

        ``S0`` is the plain tuning's score under the new weights (when its
        point is in this objective's space), so that a candidate that has
        not recovered still scores above it.
        """
        m = self.masked
        base = m.base if isinstance(m, AmplitudeObjective) else m
        nb = SSEObjective(base.method, base.y, base.h, base.reference, base.start, space=base.space,
                          weights=weights)
        out = object.__new__(RecoveryObjective)
        out.__dict__.update(self.__dict__)
        out.masked = AmplitudeObjective(nb, m.amplitudes) if isinstance(m, AmplitudeObjective) else nb
        out.weights = out.masked.weights
        if out.plain_point:
            s0 = float(out.masked.score_population(self._as_optimizer_sees(out.plain_point))[0])
            out.plain_score = s0 if math.isfinite(s0) else self.plain_score
        return out

    def params_of(self, x):
        return self.masked.params_of(x)

    def _combine(self, s: np.ndarray, r: np.ndarray) -> np.ndarray:
        s0, r0 = self.plain_score, self.plain_recovery
        with np.errstate(over="ignore", invalid="ignore"):
            excess = (r - r0) / max(r0, np.finfo(np.float64).tiny)
            out = np.where(r <= r0, s, 2.0 * np.maximum(s, s0) * (1.0 + excess))
        return np.where(np.isnan(out), math.inf, out)

    def score_population(self, X) -> np.ndarray:
        """The score above of each candidate of ``X`` ((npop, d) or list of dicts); +inf if unusable."""
        X = self.space.as_matrix(X)
        return self._combine(self.masked.score_population(X), self.recovery.score_population(X))

    def score_params(self, candidates) -> np.ndarray:
        """The score above of each candidate given by its constructor parameters (a list of dicts)."""
        return self._combine(self.masked.score_params(candidates), self.recovery.score_params(candidates))

    def recovered(self, candidates) -> np.ndarray:
        """The mean squared error over the recovery samples of each candidate (constructor parameters)."""
        return self.recovery.score_params(candidates)


def exclusion_note(window: int, edges: int, objective, params: dict) -> str:
    """What ``Scoring(exclude_edges=window)`` did, as a sentence for :attr:`TuneResult.notes`.

    ``objective`` is the one tuned (a :class:`RecoveryObjective` when the
    recovery after the windows was bounded), ``params`` the tuned
    parameters.
    """
    if edges == 0:
        return "exclude_edges: no edge found in the scored part of the reference, nothing left out"
    head = f"exclude_edges: {edges} edge(s) of the reference, {window} sample(s) left out on each side"
    if not isinstance(objective, RecoveryObjective):
        return head
    r = float(objective.recovered([params])[0])
    return (f"{head}; RMS error {math.sqrt(r):.4g} over the {2 * window} samples after each window, at most the "
            f"{math.sqrt(objective.plain_recovery):.4g} of the tuning without exclusion")


def edge_objectives(base: SSEObjective, window: int, amplitudes=None, threshold: float = EDGE_THRESHOLD):
    """The objectives of ``Scoring(exclude_edges=window)``: ``(masked, recovery, edges)``.

    Parameters
    ----------
    base : SSEObjective
        The plain SSE (its ``weights``, if any, are the caller's and multiply
        both objectives' weights).
    window : int
        Samples left out on each side of each jump, an integer >= 0.
    amplitudes : sequence of float, optional
        The factors of :class:`AmplitudeObjective`; None: the record only.
    threshold : float
        Robust standard deviations a step must exceed (:func:`edge_samples`).

    Returns
    -------
    masked : SSEObjective or AmplitudeObjective
        The SSE with the windows of :func:`edge_weights` left out.
    recovery : SSEObjective or AmplitudeObjective or None
        The SSE over the samples of :func:`recovery_weights` (the ``2 *
        window`` samples after each window), or None when no scored sample
        is one (no jump, ``window=0``, or only jumps before ``base.start``).
    edges : int
        Jumps found whose window reaches the scored samples (``>=
        base.start``), over all records.
    """
    window = check_int("exclude_edges", window, 0)
    user = np.ones_like(base.y) if base.weights is None else base.weights
    ks = edge_samples(base.reference, threshold)
    edges = int(sum(int(np.sum(k + max(window, 1) > base.start)) for k in ks))

    def objective(w):
        o = SSEObjective(base.method, base.y, base.h, base.reference, base.start, space=base.space, weights=w)
        return o if amplitudes is None else AmplitudeObjective(o, amplitudes)

    we = edge_weights(base.reference, window, threshold)
    if np.all(we[base.start:] == 1.0):  # nothing left out: the plain objective itself, bit for bit
        masked = base if amplitudes is None else AmplitudeObjective(base, amplitudes)
        return masked, None, edges
    masked = objective(we * user)
    wr = recovery_weights(base.reference, window, threshold) * user
    recovery = objective(wr) if np.any(wr[base.start:] > 0.0) else None
    return masked, recovery, edges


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
