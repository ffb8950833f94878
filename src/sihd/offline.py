"""Offline estimates of a recorded signal: aligned with the samples, causal or zero-phase.

The online differentiators give, after each sample, the estimates of their
own state; for SIHD-1, SIHD-2, the explicit schemes, the linear observer and
Levant's differentiators that state *predicts the next sample* (x1 after
y(k) estimates x(t_(k+1)), docs/core.md). For a record processed as a
whole (a regression of the derivative on the signal, a plot), the estimates
that belong to each sample are wanted instead. :func:`estimate` gives them:

- ``causal=True``: one forward pass, each estimate moved back to its own
  sample. For a method whose state predicts one period ahead, with K
  estimates ``x1..xK`` after sample k and the period ``p_k`` of the step
  into that sample, the estimates at ``t_k`` are ``Phi(-p_k) x`` with
  ``Phi(tau)_ij = tau**(j-i)/(j-i)!`` (the chain of integrators): for two
  estimates ``x(t_k) = x1 - p_k*x2`` and ``x'(t_k) = x2``. For SIHD-2
  inside its sliding domain that is ``y(k) - theta1*e1``, the corrected
  sample. The other methods already estimate the sample they used.
- ``causal=False``: zero-phase, for offline use only. The same method runs
  forward on ``y`` and forward on the time-reversed record ``y[::-1]``
  (times ``-t[::-1]``); the q-th derivative of the reversed record is
  ``(-1)**q`` times the q-th derivative of ``y`` read backwards. The two
  passes, both at the samples, are averaged::

      x_(q+1)(t_k) = (f_q(k) + (-1)**q * b_q(n-1-k)) / 2

  For a linear method whose derivative estimate has frequency response
  ``i*w*A(w)*exp(-i*w*tau(w))`` (a lag tau), the average has response
  ``i*w*A(w)*cos(w*tau(w))``: no phase error, the lag is turned into an
  attenuation of order ``(w*tau)**2``. Each estimate then uses samples on
  both sides of t_k: it is NOT usable in a control loop or any online
  setting, where only the causal estimates exist.

:func:`differentiate` returns the derivative alone, as
:func:`sihd.differentiate` does for the causal pass.
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import as_signal, as_times, check_choice, check_int
from .base import Differentiator, Estimate, _start_fit
from .kernels.steps import KERNELS
from .methods import make

__all__ = ["estimate", "differentiate", "at_samples", "predicts_next_sample"]


def predicts_next_sample(d: Differentiator) -> bool:
    """Whether the state of ``d`` after sample k estimates the signal at t_(k+1) (SIHD-1/2, explicit, Levant)."""
    code = getattr(d, "kernel", None)
    return code is not None and KERNELS[code].prior


def at_samples(d: Differentiator, x: np.ndarray, t=None) -> np.ndarray:
    """The estimates ``x`` of a fresh stream of ``d`` moved to the times of their samples.

    Parameters
    ----------
    d : Differentiator
        The object that produced ``x`` in one stream from its start (its
        ``h``, ``init`` and ``init_samples`` say which period each step used).
    x : ndarray, shape (n, K) or (n, m, K)
        ``Estimate.x`` of that stream.
    t : array_like, shape (n,), optional
        The timestamps it was given (s); None for regular sampling.

    Returns
    -------
    ndarray, like ``x``
        ``Phi(-p_k) x[k]`` for a method whose state predicts the next sample
        (see the module notes; ``p_k = t_k - t_(k-1)``, the nominal ``h``
        for the first step and for the steps of the start-up fit), else ``x``.
    """
    if not predicts_next_sample(d):
        return x
    n = x.shape[0]
    K = x.shape[-1]
    p = np.full(n, d.h)
    if t is not None:
        tt = np.asarray(t, dtype=np.float64)
        first = 1 if d.init == "first" else d.init_samples
        if first < n:
            p[first:] = np.diff(tt)[first - 1:]
    out = x.copy()
    # Phi(-p) row i: sum_j (-p)**(j-i)/(j-i)! x_j, summed from the highest order down
    shape = (n,) + (1,) * (x.ndim - 2)
    pk = p.reshape(shape)
    for i in range(K - 1):
        acc = np.zeros_like(x[..., i])
        for j in range(K - 1, i, -1):
            acc = acc + (-pk) ** (j - i) / math.factorial(j - i) * x[..., j]
        out[..., i] = x[..., i] + acc
    return out


def estimate(y, h: float, method: str = "sihd2", *, t=None, causal: bool = False, init: str = "fit",
             init_samples: int | None = None, nan_policy: str = "raise", **params) -> Estimate:
    """The estimates of a whole record at its sample times, causal or zero-phase.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, m)
        Samples, m independent channels, in any unit.
    h : float
        Nominal sampling period in seconds, > 0.
    method : str
        One of :data:`sihd.METHODS` (default ``"sihd2"``).
    t : array_like, shape (n,), optional
        Timestamps in seconds, strictly increasing (irregular sampling).
    causal : bool
        False (default): the zero-phase forward-backward combination of the
        module notes, offline only. True: the forward pass alone, each
        estimate at its own sample (what an online differentiator knows at
        t_k).
    init : {"fit", "first"}
        How each pass starts. ``"fit"`` (default): from the least-squares
        polynomial of degree ``n_estimates - 1`` through the pass's first
        ``init_samples`` samples, evaluated with its derivatives at its first
        sample (values given to ``reset``); the record is known in advance,
        so this start looks ahead, unlike ``init="fit"`` of the
        differentiator classes. It removes most of the start-up transient at
        each end of the record. ``"first"``: the classes' default start
        (the first sample, zero derivatives).
    init_samples : int, optional
        Length of that fit, an integer >= 1 (default ``10 * n_estimates``).
    nan_policy : {"raise", "predict"}
    **params
        The method's parameters.

    Returns
    -------
    Estimate
        ``x1`` the signal at t_k, ``x2`` its derivative (unit of y per
        second), and so on, shaped like ``y`` (each component).

    Examples
    --------
    >>> import numpy as np, sihd.offline as so
    >>> t = np.arange(200) * 0.01
    >>> est = so.estimate(3.0 * t, 0.01, theta1=0.5, theta2=0.5)
    >>> bool(np.allclose(est.x2, 3.0)) and bool(np.allclose(est.x1, 3.0 * t))
    True
    """
    if not isinstance(causal, (bool, np.bool_)):
        raise TypeError(f"causal={causal!r} must be True or False")
    init = check_choice("init", init, ("first", "fit"))
    y2, one_d = as_signal(y)
    n = y2.shape[0]
    tt = None if t is None else as_times(t, n)
    d = make(method, h, nan_policy=nan_policy, **params)
    if init_samples is not None:
        if init != "fit":
            raise ValueError(f"init_samples={init_samples!r} is not allowed with init={init!r}: "
                             "init_samples is the length of the start-up fit of init='fit'")
        init_samples = check_int("init_samples", init_samples, 1)
    k = min(n, 10 * d.n_estimates if init_samples is None else init_samples)

    def run(obj, yy, ts):
        if init == "fit":
            if not np.all(np.isfinite(yy[0])):
                raise ValueError(f"the first sample of each pass (y[0] and y[-1]) must be finite, got {yy[0]!r}")
            rows = [(yy[i], None if ts is None else float(ts[i])) for i in range(k)]
            vals = _start_fit(rows, obj.h, obj.n_estimates, obj.reset_at, first=True)
            obj.reset(*vals[:2], **{f"x{q + 1}": vals[q] for q in range(2, len(vals))})
        return at_samples(obj, obj.process(yy, ts).x, ts)

    fwd = run(d, y2, tt)
    if not causal:
        tb = None if tt is None else -tt[::-1]
        bwd = run(make(method, h, nan_policy=nan_policy, **params), y2[::-1], tb)[::-1]
        sign = np.array([(-1.0) ** q for q in range(fwd.shape[-1])])
        fwd = 0.5 * (fwd + sign * bwd)
    return Estimate(fwd[:, 0, :] if one_d else fwd)


def differentiate(y, h: float, method: str = "sihd2", *, t=None, causal: bool = False, **kw) -> np.ndarray:
    """The derivative estimate of a whole record at its samples (``estimate(...).x2``), unit of y per second.

    Zero-phase by default (``causal=False``, offline only); see :func:`estimate`.
    """
    return estimate(y, h, method, t=t, causal=causal, **kw).x2
