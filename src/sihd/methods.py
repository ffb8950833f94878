"""The registry of differentiators by name and the one-line entry point."""

from __future__ import annotations

import numpy as np

from .base import Differentiator
from .schemes import SCHEMES

_REGISTRY: dict[str, type[Differentiator]] = {}


def register(cls: type[Differentiator]) -> type[Differentiator]:
    """Add a differentiator class to :data:`METHODS` under ``cls.method``."""
    _REGISTRY[cls.method] = cls
    return cls


for _cls in SCHEMES:
    register(_cls)

try:  # the baselines register themselves when their module exists
    from . import baselines as _baselines  # noqa: F401
except ImportError:  # pragma: no cover - during development only
    pass


def get_method(method: str) -> type[Differentiator]:
    """Return the class registered under ``method`` (ValueError if unknown)."""
    if not isinstance(method, str) or method not in _REGISTRY:
        raise ValueError(f"method={method!r} is unknown: choose one of {sorted(_REGISTRY)}")
    return _REGISTRY[method]


def make(method: str, h: float, **params) -> Differentiator:
    """Build the differentiator ``method`` with period ``h`` (s) and ``params``."""
    return get_method(method)(h=h, **params)


def differentiate(y, h: float, method: str = "sihd2", t=None, **params) -> np.ndarray:
    """Differentiate samples in one call.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, m)
        Samples, m independent channels.
    h : float
        Sampling period in seconds, > 0.
    method : str
        One of :data:`sihd.METHODS` (default ``"sihd2"``).
    t : array_like, shape (n,), optional
        Timestamps in seconds for irregular sampling.
    **params
        The method's parameters (e.g. ``alpha``, ``mu``, ``theta1``...).

    Returns
    -------
    ndarray
        The derivative estimate (x2), float64, shaped like ``y``, in the unit
        of y per second.

    Examples
    --------
    >>> import numpy as np, sihd
    >>> sihd.differentiate(np.array([0.0, 0.1, 0.4]), h=0.1)
    array([0., 1., 3.])
    """
    return make(method, h, **params).process(y, t).x2


def from_state(state: dict) -> Differentiator:
    """Rebuild any differentiator from its ``.state`` (see :meth:`Differentiator.from_state`)."""
    if not isinstance(state, dict) or "method" not in state:
        raise TypeError("state must be a dict as returned by the .state property")
    return get_method(state["method"]).from_state(state)
