"""PyNumDiff-style entry points: ``method(x, dt, **params) -> (x_hat, dxdt_hat)``.

One function per method of :data:`METHODS`, the classes that declare
``pynumdiff_space`` (``sihd2``, ``sihd1``, ``explicit_homogeneous``,
``explicit_levant``, ``high_gain``, ``implicit_levant``,
``implicit_homogeneous``, ``linear_observer``, and a method registered
later), taking the Python API's parameters as keywords, in PyNumDiff 0.3's
calling convention::

    x_hat, dxdt_hat = sihd2(x, dt, axis=0, causal=False, init="fit", **params)

- ``x``: samples, any number of dimensions, time along ``axis``;
- ``dt``: the sampling period (s, a scalar) or the sample times (s, an
  array as long as ``x`` along ``axis``, strictly increasing);
- ``x_hat``: the estimate of x at each sample time, ``dxdt_hat`` of dx/dt
  (unit of x per second), both shaped like ``x``;
- without parameters, ``sihd2`` and ``linear_observer`` zero-phase with ``init="fit"`` give
  :func:`sihd.offline.zero_phase_alpha_beta`'s estimate (a zero-phase
  alpha-beta smoother, exact for cubics, bandwidth chosen on ``x`` by
  generalized cross-validation; ``x_hat`` the antiderivative of
  ``dxdt_hat``), and the other
  cases are tuned on ``x`` by the reference-free criterion
  (:func:`sihd.tune`); given parameters are used as they are;
- ``causal=False`` (default): the zero-phase forward-backward estimate of
  :func:`sihd.offline.estimate`, for offline use only; ``causal=True``: the
  online estimate, each at its own sample;
- ``init="fit"`` (default): each pass starts from a least-squares fit of its
  first ``init_samples`` samples; ``"first"``: from the first sample.

With PyNumDiff 0.3 installed, :func:`register` adds the search spaces of
:data:`SEARCH_SPACES` to ``pynumdiff.optimize.method_params_and_bounds`` so that::

    import pynumdiff.optimize as po
    from sihd.compat import pynumdiff as spd
    spd.register()
    params, value = po.optimize(spd.sihd2, x, dt, dxdt_truth=ref)   # or bandlimit=f_c

Search space (seed values as lists, bounds as (lo, hi); lambda1 = lambda2 =
1e6 held fixed as in the paper):

======================  =========================================  ====================================
method                  seeds                                      bounds
======================  =========================================  ====================================
sihd2                   alpha [0.6, 0.75, 0.9],                    alpha (0.5, 0.999),
                        mu [0.1, 1, 10],                           mu (1e-4, 1e5),
                        theta1, theta2 [0.5, 0.9]                  theta (0, 0.999999)
sihd1                   alpha, mu as sihd2; theta1 [0.5, 0.9]      as sihd2
implicit_homogeneous    alpha [0.6, 0.75, 0.9], mu [0.01, 0.1, 1]  alpha (0.501, 0.999), mu (1e-4, 1e5)
implicit_levant         mu [0.01, 0.1, 1, 10]                      mu (1e-4, 1e5)
explicit_* / high_gain  mu [1e-6, 1e-5, 1e-4, 1e-3]                mu (1e-7, 1e4)
======================  =========================================  ====================================

PyNumDiff's optimizer (Nelder-Mead from every seed combination) works on the
raw value of ``mu``; the log-scaled differential evolution of
:func:`sihd.tuning.tune` explores it better.
"""

from __future__ import annotations

import sys

import numpy as np

from ..methods import RegistryNames, RegistryView
from .derivative import _period, run

#: method name -> (seed search space, bounds) in PyNumDiff's format, as each class declares it
#: (``pynumdiff_space``); a live view of the registry
SEARCH_SPACES = RegistryView(lambda cls: cls.pynumdiff_space, keep=lambda cls: cls.pynumdiff_space is not None)

#: the methods offered in PyNumDiff's calling convention (a live view of the registry: the function of
#: a method registered after import is made when it is first looked up, ``spd.<method>``)
METHODS = RegistryNames(lambda cls: cls.pynumdiff_space is not None)


def _run(method: str, x, dt, axis, causal, init, init_samples, params: dict):
    a = np.asarray(x, dtype=np.float64)
    if a.ndim < 1:
        raise ValueError(f"x must have at least one dimension (time along axis), got shape {a.shape}")
    try:
        moved = np.moveaxis(a, axis, 0)
    except (np.exceptions.AxisError, TypeError) as exc:
        raise ValueError(f"axis={axis!r} is not an axis of x with shape {a.shape}: {exc}") from None
    n = moved.shape[0]
    h, times = _period(dt, n, "dt")
    flat = moved.reshape(n, -1)
    x_hat, dxdt_hat, _ = run(method, flat if a.ndim > 1 else flat[:, 0], h, times, params, causal, init,
                             init_samples)
    back = lambda v: np.moveaxis(np.reshape(v, moved.shape), 0, axis)  # noqa: E731
    return back(x_hat), back(dxdt_hat)


def _make(method: str):
    def fn(x, dt, axis=0, causal=False, init="fit", init_samples=None, **params):
        return _run(method, x, dt, axis, causal, init, init_samples, params)

    fn.__name__ = method
    fn.__qualname__ = method
    fn.__module__ = __name__
    fn.__doc__ = (
        f"{method} in PyNumDiff's calling convention.\n\n"
        f"Parameters\n----------\nx : array_like\n    Samples, time along ``axis``.\n"
        f"dt : float or array_like\n    Sampling period in seconds (> 0), or the sample times (s, strictly "
        f"increasing, as long as x along axis).\naxis : int\n    The time axis of x (default 0).\n"
        f"causal : bool\n    False (default): zero-phase forward-backward estimate (offline only, "
        f":func:`sihd.offline.estimate`); True: the online estimate at each sample.\n"
        f"init : {{'fit', 'first'}}\n    Start of each pass (default a least-squares fit of its first samples).\n"
        f"init_samples : int, optional\n    Length of that fit.\n"
        f"**params\n    Parameters of ``sihd.make({method!r}, ...)`` (e.g. alpha, mu, theta1); none: chosen on x "
        f"(the module notes).\n\n"
        f"Returns\n-------\nx_hat, dxdt_hat : ndarray, shaped like x\n    Estimates of x and dx/dt (x per second) "
        f"at the sample times.\n"
    )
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
    """Add the search spaces of ``methods`` (default all) to ``pynumdiff.optimize``.

    Raises ImportError if PyNumDiff is not installed. Idempotent.
    """
    import pynumdiff.optimize as po

    table = getattr(po, "method_params_and_bounds", None)
    if table is None:  # pragma: no cover - other PyNumDiff versions
        raise ImportError("this PyNumDiff has no optimize.method_params_and_bounds (PyNumDiff 0.3 is supported)")
    for name in (methods or METHODS):
        seeds, bounds = SEARCH_SPACES[name]
        table[getattr(sys.modules[__name__], name)] = ({k: list(v) for k, v in seeds.items()}, dict(bounds))
