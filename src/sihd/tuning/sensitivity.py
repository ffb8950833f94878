"""One-ulp sensitivity of a differentiator's output to a single input sample.

Some admissible parameter sets make the recursions of the paper's schemes
(e.g. SIHD-2 (35)-(37) with theta1 close to 1 and projector N2 saturating on
noisy input) chaotic: every single step is computed to a few ulp, yet a change
of one input sample by one unit in the last place (ulp) changes later outputs
by an amount comparable to the output itself (docs/core.md, the reading of
the paper). Individual output samples of such a parameter set are then not
reproducible across machines, compilers or block sizes that round differently,
although their statistics (the SSE of footnote 2) are.

This module measures the effect directly: sample ``y[k]`` is replaced by
``numpy.nextafter(y[k], +inf)`` (the next double up) and both streams are run
from the same initial state; the score is the largest change of the later
derivative estimates x2, absolute (unit of y per second) and relative to the
RMS of x2 over the same samples.

- :func:`ulp_sensitivity` measures one method + parameters on a signal (any
  registered method, kernel schemes and baselines alike);
- :func:`sensitivity_population` scores a whole population of parameter rows
  ``[alpha, mu, lambda1, lambda2, theta1, theta2]`` of a kernel scheme in one
  parallel numba call (no allocation per row), the layout of
  :func:`sihd.kernels.sse_population`, so that a tuner can use it as a
  tie-break between candidates of equal SSE.

A linear, stable recursion maps a 1-ulp change ``u`` of one sample to a
change of at most ``G*u/h`` of x2, with a gain G of order one (the backward
difference has G = 1): relative changes of order 1e-16 .. 1e-12. A relative
change above :data:`ROBUST_RTOL` (1e-6) means that the recursion amplifies
rounding errors by more than ten orders of magnitude; a change of order one
means that individual output samples are determined by rounding (chaos).

Examples
--------
>>> import numpy as np
>>> from sihd.tuning.sensitivity import ulp_sensitivity
>>> h = 1e-3
>>> y = np.sin(np.arange(4000) * h * 10.0)
>>> r = ulp_sensitivity("sihd2", {"alpha": 0.75, "mu": 1.0}, y, h)
>>> r.robust
True
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .. import kernels as K
from ..methods import get_method, make
from .registry import KERNEL_CODES

__all__ = ["ROBUST_RTOL", "Sensitivity", "ulp_sensitivity", "sensitivity_population", "prefer_insensitive"]

#: relative change (max |dx2| / RMS(x2)) above which a parameter set is called sensitive
ROBUST_RTOL = 1e-6


class Sensitivity(NamedTuple):
    """Result of :func:`ulp_sensitivity`.

    Attributes
    ----------
    k : int
        Index of the perturbed sample (the largest change over all the
        perturbed positions is reported; ``k`` is where it occurred).
    abs_x1 : float
        Largest |change| of the later x1 estimates (unit of y).
    abs_x2 : float
        Largest |change| of the later x2 estimates (unit of y per second).
    rms_x2 : float
        RMS of the unperturbed x2 over the samples compared.
    rel_x2 : float
        ``abs_x2 / rms_x2`` (inf if the RMS is 0 and the change is not).
    robust : bool
        ``rel_x2 <= ROBUST_RTOL``.
    """

    k: int
    abs_x1: float
    abs_x2: float
    rms_x2: float
    rel_x2: float
    robust: bool


def _rel(a: float, rms: float) -> float:
    if a == 0.0:
        return 0.0
    return a / rms if rms > 0.0 else math.inf


def _rms(a: np.ndarray) -> float:
    m = float(np.max(np.abs(a)))
    return m * math.sqrt(float(np.mean((a / m) ** 2))) if m > 0.0 else 0.0


def ulp_sensitivity(method: str, params: dict, y, h: float, k=None, *, direction: float = math.inf) -> Sensitivity:
    """Perturb one sample by one ulp and report the largest later output change.

    Parameters
    ----------
    method : str
        A name of :data:`sihd.METHODS`.
    params : dict
        The method's parameters (``h`` excluded; an ``h`` entry is ignored).
    y : array_like, shape (n,)
        The signal (finite), one channel.
    h : float
        Sampling period in seconds.
    k : int or sequence of int, optional
        Index (or indices, each tried separately) of the perturbed sample.
        Default ``n//4, n//2, 3n//4``: the state has settled, the change has
        time to grow, and a chaotic set is not missed because one 1-ulp
        change happened to be absorbed by the rounding of its own step.
    direction : float, default +inf
        ``y[k]`` becomes ``numpy.nextafter(y[k], direction)``.

    Returns
    -------
    Sensitivity
        The largest changes over samples ``k..n-1`` (the perturbed one
        included) and over all the positions tried.
    """
    yy = np.array(y, dtype=np.float64)
    if yy.ndim != 1 or yy.shape[0] < 2:
        raise ValueError(f"y must be a 1-D signal of at least 2 samples, got shape {yy.shape}")
    if not np.all(np.isfinite(yy)):
        raise ValueError("y must be finite")
    n = yy.shape[0]
    ks = _positions(k, n)
    prm = {key: v for key, v in params.items() if key != "h"}
    base = make(method, h, **prm).process(yy)
    best = None
    for kk in (int(v) for v in ks):
        yp = yy.copy()
        yp[kk] = np.nextafter(yp[kk], direction)
        pert = make(method, h, **prm).process(yp)
        d1 = float(np.max(np.abs(pert.x1[kk:] - base.x1[kk:])))
        d2 = float(np.max(np.abs(pert.x2[kk:] - base.x2[kk:])))
        rms = _rms(base.x2[kk:])
        rel = _rel(d2, rms)
        if best is None or rel > best.rel_x2:
            best = Sensitivity(kk, d1, d2, rms, rel, rel <= ROBUST_RTOL)
    return best


def _positions(k, n: int) -> np.ndarray:
    ks = np.array([n // 4, n // 2, (3 * n) // 4] if k is None else np.atleast_1d(k))
    if ks.ndim != 1 or ks.size == 0 or not np.all(ks == np.floor(ks)) or not np.all((ks >= 0) & (ks < n)):
        raise ValueError(f"k={k!r} is out of range: k must be integers in [0, {n - 1}]")
    return np.ascontiguousarray(np.unique(ks.astype(np.int64)))


def sensitivity_population(method: str, P, y, h: float, k=None) -> np.ndarray:
    """Score the 1-ulp sensitivity of many parameter rows at once (numba, parallel).

    Parameters
    ----------
    method : str
        A kernel scheme: a key of :data:`sihd.tuning.KERNEL_CODES`.
    P : array_like, shape (npop, p)
        Parameter rows in the layout of the method's kernel (its class's
        ``kernel_params``; for the paper's schemes ``[alpha, mu, lambda1,
        lambda2, theta1, theta2]``); the entries a class fixes (alpha of
        ``explicit_levant``...) are overwritten with the fixed value, unused
        ones are ignored. Rows are not validated: pass admissible values (see
        each class's ``param_ranges``).
    y : array_like, shape (n,) or (n, r)
        Signal(s), finite; with r records the worst record counts.
    h : float
        Sampling period in seconds.
    k : int or sequence of int, optional
        Perturbed sample(s), each tried separately, the worst counting.
        Default ``n//4, n//2, 3n//4``: a single position can miss a
        chaotic set, because a 1-ulp change is sometimes absorbed by the
        rounding of the very step that receives it.

    Returns
    -------
    ndarray, shape (npop, 2)
        Column 0: relative change ``max |dx2| / RMS(x2)`` over samples
        ``k..n-1``; column 1: the absolute change (unit of y per second).
        ``inf`` for a row whose state overflows.

    Notes
    -----
    Each row and position costs ``2n - k`` steps of the recursion. For one
    record and one ``k`` the absolute change equals that of
    :func:`ulp_sensitivity` bit for bit; the RMS is accumulated in another
    order (rounding-level differences).
    """
    if method not in KERNEL_CODES:
        raise ValueError(f"method={method!r} has no population kernel: choose one of {sorted(KERNEL_CODES)}")
    cls = get_method(method)
    PP = np.array(P, dtype=np.float64, ndmin=2)
    width = len(cls.kernel_params)
    if PP.ndim != 2 or PP.shape[1] != width:
        raise ValueError(f"P must have shape (npop, {width}), got {np.shape(P)}")
    for name, value in cls.fixed.items():  # what the class fixes overrides the rows
        PP[:, cls.kernel_params.index(name)] = value
    yy = np.array(y, dtype=np.float64)
    if yy.ndim == 1:
        yy = yy[:, np.newaxis]
    if yy.ndim != 2 or yy.shape[0] < 2:
        raise ValueError(f"y must have shape (n,) or (n, r) with n >= 2, got {np.shape(y)}")
    if not np.all(np.isfinite(yy)):
        raise ValueError("y must be finite")
    ks = _positions(k, yy.shape[0])
    if not (isinstance(h, (int, float)) and math.isfinite(h) and h > 0):
        raise ValueError(f"h={h!r} must be a positive finite number of seconds")
    row = dict(zip(cls.kernel_params, PP[0])) if PP.shape[0] else {}
    return K.sensitivity_population_scores(cls.kernel_for(row), np.ascontiguousarray(PP), cls.kernel_sizes(row),
                                           np.ascontiguousarray(yy), float(h), ks)


def prefer_insensitive(method: str, P, scores, y, h: float, *, rtol: float = 1e-6, k=None) -> int:
    """Index of the row of ``P`` a tuner should return: the best score, ties broken by sensitivity.

    Among the rows whose score is within ``rtol`` (relative) of the lowest
    finite score, the one with the smallest 1-ulp sensitivity
    (:func:`sensitivity_population`, column 0) wins; a further tie keeps the
    lowest score, then the first row.

    Parameters
    ----------
    method : str
        A key of :data:`sihd.tuning.KERNEL_CODES`.
    P : array_like, shape (npop, p)
        Candidate rows in the layout of the method's kernel (see
        :func:`sensitivity_population`).
    scores : array_like, shape (npop,)
        Their scores (e.g. the SSE of footnote 2), lower is better.
    y : array_like, shape (n,) or (n, r)
        The tuning record(s).
    h : float
        Sampling period in seconds.
    rtol : float, default 1e-6
        Scores within ``best*(1 + rtol)`` count as equal.
    k : int, optional
        Perturbed sample(s) (default ``n//4, n//2, 3n//4``).

    Returns
    -------
    int
        The chosen row's index.
    """
    sc = np.asarray(scores, dtype=np.float64)
    PP = np.array(P, dtype=np.float64, ndmin=2)
    if sc.ndim != 1 or sc.shape[0] != PP.shape[0] or sc.shape[0] == 0:
        raise ValueError(f"scores must have shape ({PP.shape[0]},), got {sc.shape}")
    finite = np.isfinite(sc)
    if not finite.any():
        return 0
    best = float(np.min(sc[finite]))
    tied = np.flatnonzero(finite & (sc <= best + abs(best) * rtol))
    if tied.size == 1:
        return int(tied[0])
    sens = sensitivity_population(method, PP[tied], y, h, k=k)[:, 0]
    order = np.lexsort((np.arange(tied.size), sc[tied], sens))
    return int(tied[order[0]])
