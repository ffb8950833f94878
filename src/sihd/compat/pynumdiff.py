"""PyNumDiff-style entry points: ``method(x, dt, **params) -> (x_hat, dxdt_hat)``.

One function per kernel scheme of :mod:`sihd.schemes` (``sihd2``,
``sihd1``, ``explicit_homogeneous``, ``explicit_levant``, ``high_gain``,
``implicit_levant``, ``implicit_homogeneous``), taking the Python API's
parameters as keywords. ``x_hat`` is the estimate x1 and ``dxdt_hat`` the
causal derivative estimate x2 (unit of x per second), both of shape (n,).

With PyNumDiff 0.3 installed, :func:`register` adds the search spaces of
:data:`SEARCH_SPACES` to ``pynumdiff.optimize.method_params_and_bounds`` so that::

    import pynumdiff.optimize as po
    from sihd.compat import pynumdiff as spd
    spd.register()
    params, value = po.optimize(spd.sihd2, x, dt, dxdt_truth=ref)   # or bandlimit=f_c

Search space (seed values as lists, bounds as (lo, hi); lambda1 = lambda2 =
1e6 held fixed as in the paper):

=====================  =================================  =========================
method                 seeds                              bounds
=====================  =================================  =========================
sihd2                  alpha [0.6, 0.75, 0.9],            alpha (0.5, 0.999),
                       mu [0.1, 1, 10],                   mu (1e-4, 1e5),
                       theta1, theta2 [0.5, 0.9]          theta (0, 0.999999)
sihd1                  alpha, mu as sihd2; theta1 [0.5, 0.9]  as sihd2
implicit_homogeneous   alpha [0.6, 0.75, 0.9], mu [0.01, 0.1, 1]  alpha (0.501, 0.999), mu (1e-4, 1e5)
implicit_levant        mu [0.01, 0.1, 1, 10]              mu (1e-4, 1e5)
explicit_* / high_gain mu [1e-6, 1e-5, 1e-4, 1e-3]        mu (1e-7, 1e4)
=====================  =================================  =========================

PyNumDiff's optimizer (Nelder-Mead from every seed combination) works on the
raw value of ``mu``; the log-scaled differential evolution of
:func:`sihd.tuning.tune` explores it better.
"""

from __future__ import annotations

import numpy as np

from ..methods import REGISTRY, make

#: method name -> (seed search space, bounds) in PyNumDiff's format, as each class declares it
SEARCH_SPACES = {m: cls.pynumdiff_space for m, cls in REGISTRY.items() if cls.pynumdiff_space is not None}

#: the methods offered in PyNumDiff's calling convention
METHODS = tuple(SEARCH_SPACES)


def _run(method: str, x, dt, params: dict):
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"x must be 1-D (PyNumDiff convention), got shape {a.shape}")
    est = make(method, dt, **params).process(a)
    return est.x1, est.x2


def _make(method: str):
    def fn(x, dt, **params):
        return _run(method, x, dt, params)

    fn.__name__ = method
    fn.__qualname__ = method
    fn.__module__ = __name__
    fn.__doc__ = (
        f"{method} in PyNumDiff's calling convention.\n\n"
        f"Parameters\n----------\nx : array_like, shape (n,)\n    Samples at period ``dt``.\n"
        f"dt : float\n    Sampling period in seconds, > 0.\n**params\n    Parameters of "
        f"``sihd.make({method!r}, ...)`` (e.g. alpha, mu, theta1).\n\n"
        f"Returns\n-------\nx_hat, dxdt_hat : ndarray, shape (n,)\n    Causal estimates of x and dx/dt (x per second).\n"
    )
    return fn


for _m in METHODS:
    globals()[_m] = _make(_m)

__all__ = [*METHODS, "SEARCH_SPACES", "register", "METHODS"]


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
        table[globals()[name]] = ({k: list(v) for k, v in seeds.items()}, dict(bounds))
