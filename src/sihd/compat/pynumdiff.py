"""PyNumDiff-style entry points: ``method(x, dt, **params) -> (x_hat, dxdt_hat)``.

One function per method of :data:`METHODS`, which is every method of
:data:`sihd.METHODS` (SIHD-1, SIHD-2, SIHD-3..8, SIHD-n, Levant's
differentiators, the linear observer, the baselines, and a method
registered later, whose function is made when it is first looked up),
taking the Python API's parameters as keywords, in PyNumDiff 0.3's calling
convention::

    x_hat, dxdt_hat = sihd2(x, dt, axis=0, causal=False, init="fit", init_samples=None,
                            nan_policy="raise", **params)

- ``x``: samples, any number of dimensions, time along ``axis``, any unit;
- ``dt``: the sampling period (s, a scalar > 0) or the sample times (s, an
  array as long as ``x`` along ``axis``, strictly increasing, at least
  two);
- ``x_hat``: the estimate of x at each sample time, ``dxdt_hat`` of dx/dt
  (unit of x per second), both shaped like ``x``;
- given parameters are used as they are. Without parameters, ``sihd2`` and
  ``linear_observer`` zero-phase with ``init="fit"`` give
  :func:`sihd.offline.zero_phase_alpha_beta`'s estimate with
  ``criterion="derivative", passes=2, ends="adaptive"`` (two cascaded
  zero-phase alpha-beta passes, exact for cubics, the bandwidth chosen on
  ``x`` for ``dxdt_hat``, the least estimated mean squared error of dx/dt,
  and each end's fit chosen on ``x``, since PyNumDiff scores every sample;
  ``x_hat`` the antiderivative of ``dxdt_hat``;
  ``python benchmarks/studies/offline_suite.py --seeds 0-2 --cache DIR``
  compares it with PyNumDiff's smoothers on PyNumDiff's problems); the other methods with a search space are tuned on ``x``
  by the reference-free criterion (:func:`sihd.tune`); a method without
  parameters (``backward_difference``, ``zero``) runs as it is;
- ``causal=False`` (default): the zero-phase forward-backward estimate of
  :func:`sihd.offline.estimate`, for offline use only; ``causal=True``: the
  online estimate, each at its own sample and a function of the samples and
  times up to it only, bit for bit. It needs the parameters: choosing them
  on ``x`` would read the whole record, so a method that has parameters
  raises ValueError without them (tune on a training record:
  ``from sihd.tuning import default_tuning``;
  ``_, params, _ = default_tuning(method, x_train, dt)``);
- ``init="fit"`` (default): zero-phase, each pass starts from a
  least-squares fit of its first ``init_samples`` samples; with
  ``causal=True``, the classes' causal start-up fit (each of the first
  ``init_samples`` samples started from the fit of the samples so far);
  ``"first"``: from the first sample, zero derivatives;
- ``dt`` as times: zero-phase, the nominal period is their median step;
  with ``causal=True``, their first step, the samples up to the first step
  not within 1e-9 (relative) of it running as regular sampling at it and
  the rest with their times. Times whose steps all lie within 1e-9 of the
  nominal period are regular sampling;
- ``nan_policy="predict"`` (with parameters): each column starts from its
  own first non-NaN sample (and, zero-phase, ends at its last; NaN
  estimates outside), with either ``init``, and a NaN sample inside is
  predicted over; ``"raise"`` (default): a NaN sample raises ValueError.

:mod:`sihd.compat.derivative` (the module notes) gives these rules in full.

With PyNumDiff 0.3 installed, :func:`register` adds the search spaces of
:data:`SEARCH_SPACES`, the classes that declare ``pynumdiff_space``, to
``pynumdiff.optimize.method_params_and_bounds`` so that::

    import pynumdiff.optimize as po
    from sihd.compat import pynumdiff as spd
    spd.register()
    params, value = po.optimize(spd.sihd2, x, dt, dxdt_truth=ref)   # or bandlimit=f_c

Search space (seed values as lists, bounds as (lo, hi); lambda1 = lambda2 =
1e6 held at their defaults):

======================  =========================================  ====================================
method                  seeds                                      bounds
======================  =========================================  ====================================
sihd2                   alpha [0.6, 0.75, 0.9],                    alpha (0.5, 0.999),
                        mu [0.1, 1, 10],                           mu (1e-4, 1e5),
                        theta1, theta2 [0.5, 0.9]                  theta (0, 0.999999)
sihd1                   alpha, mu as sihd2; theta1 [0.5, 0.9]      as sihd2
implicit_homogeneous    alpha [0.6, 0.75, 0.9], mu [0.01, 0.1, 1]  alpha (0.501, 0.999), mu (1e-4, 1e5)
implicit_levant         mu [0.01, 0.1, 1, 10]                      mu (1e-4, 1e5)
explicit_homogeneous    alpha [0.6, 0.8, 1],                       alpha (0.5, 1), mu (1e-7, 1e4)
                        mu [1e-6, 1e-5, 1e-4, 1e-3]
explicit_levant,        mu [1e-6, 1e-5, 1e-4, 1e-3]                mu (1e-7, 1e4)
high_gain
linear_observer         theta1, theta2 [0.5, 0.9, 0.99]            theta (0, 0.999999)
======================  =========================================  ====================================

The other methods have no PyNumDiff search space (:func:`register` says
so): tune them with :func:`sihd.tune` and pass the parameters. PyNumDiff's
optimizer (Nelder-Mead from every seed combination) works on the raw value
of ``mu``; the log-scaled differential evolution of :func:`sihd.tuning.tune`
explores it better.
"""

from __future__ import annotations

import sys

import numpy as np

from ..methods import RegistryNames, RegistryView
from .derivative import _period, run

#: method name -> (seed search space, bounds) in PyNumDiff's format, as each class declares it
#: (``pynumdiff_space``); a live view of the registry
SEARCH_SPACES = RegistryView(lambda cls: cls.pynumdiff_space, keep=lambda cls: cls.pynumdiff_space is not None)

#: the methods offered in PyNumDiff's calling convention: every registered method (a live view of the registry:
#: the function of a method registered after import is made when it is first looked up, ``spd.<method>``)
METHODS = RegistryNames()


def _run(method: str, x, dt, axis, causal, init, init_samples, nan_policy, params: dict):
    a = np.asarray(x, dtype=np.float64)
    if a.ndim < 1:
        raise ValueError(f"x must have at least one dimension (time along axis), got shape {a.shape}")
    try:
        moved = np.moveaxis(a, axis, 0)
    except (np.exceptions.AxisError, TypeError) as exc:
        raise ValueError(f"axis={axis!r} is not an axis of x with shape {a.shape}: {exc}") from None
    n = moved.shape[0]
    h, times = _period(dt, n, "dt", causal)
    flat = moved.reshape(n, -1)
    # PyNumDiff's users score dxdt_hat sample by sample, every sample: the zero-phase default is built for that
    # (the bandwidth chosen for dx/dt, two cascaded passes, each end's fit chosen by its noise and curvature)
    x_hat, dxdt_hat, _ = run(method, flat if a.ndim > 1 else flat[:, 0], h, times, params, causal, init,
                             init_samples, nan_policy=nan_policy, criterion="derivative", passes=2, ends="adaptive")
    back = lambda v: np.moveaxis(np.reshape(v, moved.shape), 0, axis)  # noqa: E731
    return back(x_hat), back(dxdt_hat)


_DOC = """{method} in PyNumDiff's calling convention: ``(x_hat, dxdt_hat)`` of ``x`` along ``axis``.

Parameters
----------
x : array_like, any shape with at least one dimension
    Samples, time along ``axis``, any unit.
dt : float or array_like of shape (x.shape[axis],)
    The sampling period in seconds (> 0), or the sample times (s, strictly
    increasing, at least two): zero-phase the nominal period is their median
    step; with ``causal=True`` their first step, the samples up to the first
    step not within 1e-9 (relative) of it run as regular sampling and the
    rest with their times.
axis : int
    The time axis of x (default 0); the other axes are independent columns.
causal : bool
    False (default): the zero-phase forward-backward estimate, offline only
    (:func:`sihd.offline.estimate`). True: the online estimate at each
    sample, from the samples and times up to it only; it needs the
    parameters (ValueError without them for a method that has some).
init : {{'fit', 'first'}}
    ``'fit'`` (default): zero-phase, each pass from a least-squares fit of
    its first ``init_samples`` samples; causal, the classes' start-up fit,
    each of those samples started from the fit of the samples so far.
    ``'first'``: from the first sample, zero derivatives.
init_samples : int, optional
    Length of that fit, >= 1 (default ``10 * n_estimates``).
nan_policy : {{'raise', 'predict'}}
    ``'raise'`` (default): a NaN sample raises ValueError. ``'predict'``
    (with parameters): each column starts from its first non-NaN sample
    (zero-phase, ends at its last; NaN estimates outside) and a NaN sample
    is predicted over.
**params
    Parameters of ``sihd.make({method!r}, h, ...)`` (``h`` excluded). None
    given: chosen on x (the module notes), or none to choose.

Returns
-------
x_hat, dxdt_hat : ndarray, shaped like x
    Estimates of x (unit of x) and dx/dt (unit of x per second) at the
    sample times.

Raises
------
ValueError
    A bad ``dt``, ``axis``, ``init`` or ``nan_policy``, ``causal=True``
    without parameters, or a non-finite sample the policy does not allow.
TypeError
    A parameter ``{method}`` does not have.

Notes
-----
Causal: the stream's estimates ``x_k`` after sample k, moved to the sample
for a method whose state predicts the next one,
``x(t_k) = Phi(-p_k) x_k`` with ``Phi(tau)_ij = tau**(j-i)/(j-i)!`` and
``p_k`` the period of the step into sample k (for two estimates
``x1 - p_k*x2``; :func:`sihd.offline.at_samples`). Zero-phase: the forward
pass ``f`` and the pass ``b`` over the time-reversed record, averaged,
``x_(q+1)(t_k) = (f_q(k) + (-1)**q * b_q(n-1-k)) / 2``.
"""


def _make(method: str):
    def fn(x, dt, axis=0, causal=False, init="fit", init_samples=None, nan_policy="raise", **params):
        return _run(method, x, dt, axis, causal, init, init_samples, nan_policy, params)

    fn.__name__ = method
    fn.__qualname__ = method
    fn.__module__ = __name__
    fn.__doc__ = _DOC.format(method=method)
    return fn


for _m in METHODS:
    globals()[_m] = _make(_m)

# the functions of the methods registered at import; a later one is made by __getattr__
__all__ = [*METHODS, "SEARCH_SPACES", "register", "METHODS"]


def __getattr__(name):
    # a method registered after this module was imported: its function, made once
    if name in METHODS:
        fn = globals()[name] = _make(name)
        return fn
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def register(methods=None) -> None:
    """Add the search spaces of ``methods`` to ``pynumdiff.optimize.method_params_and_bounds``.

    Parameters
    ----------
    methods : iterable of str, optional
        Names of :data:`SEARCH_SPACES` (default all of them: the classes
        that declare ``pynumdiff_space``).

    Raises
    ------
    ImportError
        PyNumDiff is not installed (or has no such table).
    ValueError
        A name without a PyNumDiff search space; nothing is added then.
    TypeError
        ``methods`` is a single string (give a list of names).

    Notes
    -----
    Idempotent. ``pynumdiff.optimize.optimize(spd.<method>, x, dt, ...)``
    then searches that method.
    """
    if isinstance(methods, (str, bytes)):
        raise TypeError(f"methods={methods!r} is one string: give a list of names, e.g. register([{methods!r}])")
    import pynumdiff.optimize as po

    table = getattr(po, "method_params_and_bounds", None)
    if table is None:  # pragma: no cover - other PyNumDiff versions
        raise ImportError("this PyNumDiff has no optimize.method_params_and_bounds (PyNumDiff 0.3 is supported)")
    names = list(SEARCH_SPACES if methods is None else methods)
    for name in names:
        if name not in SEARCH_SPACES:
            raise ValueError(f"{name!r} declares no PyNumDiff search space (pynumdiff_space); the methods that do "
                             f"are {sorted(SEARCH_SPACES)}. Tune {name} with sihd.tune (or sihd.tuning.default_tuning) "
                             f"and pass the parameters to sihd.compat.pynumdiff.{name}")
    for name in names:
        seeds, bounds = SEARCH_SPACES[name]
        table[getattr(sys.modules[__name__], name)] = ({k: list(v) for k, v in seeds.items()}, dict(bounds))
