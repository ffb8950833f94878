"""The registry of differentiators by name, and the one-line entry points.

The registry is the one table of methods: it lists the classes, and
everything the package knows about a method (its parameters, kernel, search
spaces, C export, label) is read from its class. The tuner
(:mod:`sihd.tuning`), the benchmark, the C export (:mod:`sihd.export_c`), the
adapters (:mod:`sihd.compat`) and the contract test derive from it, through
live views (:class:`RegistryView`, :class:`RegistryNames`): a class given to
:func:`register` after import is in every one of them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from . import kernels as K
from .base import Differentiator
from .baselines import BASELINES
from .schemes import SCHEMES, SIHD_N_CLASSES, SIHDN, Levant, LevantFiltering, LinearObserver

#: method name -> class, in display order: the paper's schemes, then the baselines
REGISTRY: dict[str, type[Differentiator]] = {}


def register(cls: type[Differentiator]) -> type[Differentiator]:
    """Add a differentiator class to the registry under ``cls.method``, and its kernel if it is new.

    The class must be a :class:`~sihd.base.Differentiator` with a
    ``method`` name not yet registered; it is then known to :func:`make`,
    :func:`from_state`, :data:`sihd.METHODS`, the tuner, the benchmark, the
    C export and the adapters. When ``cls.kernel`` is a
    :class:`~sihd.kernels.Kernel` record that is not registered yet (built
    with ``Kernel(...)`` and not given to :func:`sihd.kernels.register`), it
    is registered first and ``cls.kernel`` becomes the registered record,
    so that a kernel method is its kernel functions, its class with
    ``kernel = Kernel(...)`` and this one call.

    Parameters
    ----------
    cls : type
        A subclass of :class:`~sihd.base.Differentiator`.

    Returns
    -------
    type
        ``cls`` itself (so that ``register`` can decorate the class).

    Raises
    ------
    TypeError
        ``cls`` is not a Differentiator subclass, its ``kernel`` is neither
        None nor a ``Kernel`` record (or its functions are not numba
        functions), or it declares ``tune_nested`` without ``from_nested``.
    ValueError
        ``cls.method`` is empty or already registered, or the kernel is
        refused by :func:`sihd.kernels.register` (a name already taken, a
        layout out of range, a step outside the step contract); nothing is
        registered then.
    """
    if not (isinstance(cls, type) and issubclass(cls, Differentiator)):
        raise TypeError(f"register() takes a Differentiator subclass, got {cls!r}")
    if not isinstance(cls.method, str) or not cls.method:
        raise ValueError(f"{cls.__name__}.method must be a non-empty name")
    if cls.method in REGISTRY:
        raise ValueError(f"a method named {cls.method!r} is already registered ({REGISTRY[cls.method].__name__}); "
                         f"choose another name for {cls.__name__}.method")
    kernel = cls.kernel
    if kernel is not None and not isinstance(kernel, K.Kernel):
        raise TypeError(f"{cls.__name__}.kernel={kernel!r} must be a Kernel record (sihd.kernels.Kernel) or None")
    if cls.tune_nested is not None and not callable(cls.from_nested):
        raise TypeError(f"{cls.__name__}.tune_nested={cls.tune_nested!r} needs from_nested, the map of the "
                        "simpler method's tuned parameters into this method's search space")
    if isinstance(kernel, K.Kernel) and K.KERNELS.get(kernel.name) != kernel:
        cls.kernel = K.register(kernel)
    REGISTRY[cls.method] = cls
    return cls


#: every method of the package, in display order: a new method is one more entry
CLASSES = (*SCHEMES, *SIHD_N_CLASSES, SIHDN, Levant, LevantFiltering, LinearObserver, *BASELINES)

for _cls in CLASSES:
    register(_cls)


class RegistryView(Mapping):
    """A read-only table derived from the registry: ``name -> value(cls)`` for the classes ``keep(cls)`` accepts.

    It is computed on each access, so that a class registered later is in it.
    """

    def __init__(self, value, keep=lambda cls: True):
        self._value = value
        self._keep = keep

    def _all(self) -> dict:
        return {m: self._value(cls) for m, cls in REGISTRY.items() if self._keep(cls)}

    def __getitem__(self, method):
        return self._all()[method]

    def __iter__(self):
        return iter(self._all())

    def __len__(self):
        return len(self._all())

    def __repr__(self):
        return f"{type(self).__name__}({sorted(self._all())})"


class RegistryNames(Sequence):
    """A read-only tuple of method names derived from the registry: those whose class ``keep(cls)`` accepts.

    The names are in registration order and are read on each access, so
    that a class registered later is in the view. It compares equal to the
    tuple (or list) of the same names.
    """

    def __init__(self, keep=lambda cls: True):
        self._keep = keep

    def _all(self) -> tuple[str, ...]:
        return tuple(m for m, cls in REGISTRY.items() if self._keep(cls))

    def __getitem__(self, i):
        return self._all()[i]

    def __len__(self):
        return len(self._all())

    def __iter__(self):
        return iter(self._all())

    def __contains__(self, method):
        cls = REGISTRY.get(method) if isinstance(method, str) else None
        return cls is not None and bool(self._keep(cls))

    def __eq__(self, other):
        if isinstance(other, (RegistryNames, tuple, list)):
            return self._all() == tuple(other)
        return NotImplemented

    __hash__ = None

    def __repr__(self):
        return repr(self._all())


def get_method(method: str) -> type[Differentiator]:
    """Return the class registered under ``method`` (ValueError if unknown)."""
    if not isinstance(method, str) or method not in REGISTRY:
        raise ValueError(f"method={method!r} is unknown: choose one of {sorted(REGISTRY)}")
    return REGISTRY[method]


def make(method: str, h: float, **params) -> Differentiator:
    """Build the differentiator ``method`` with period ``h`` (s) and ``params``."""
    return get_method(method)(h=h, **params)


def differentiate(y, h: float | None = None, method: str = "sihd2", t=None, **params):
    """Differentiate samples in one call.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, m), or pandas.Series / pandas.DataFrame
        Samples, m independent channels (a DataFrame: one per column).
    h : float, optional
        Sampling period in seconds, > 0. Required unless the timestamps
        give it (``t`` of datetimes, or a pandas input's ``DatetimeIndex``
        or datetime column): then, for regular datetimes, it defaults to
        their median step and, when given, must agree with it within 1e-3
        (relative); for irregular ones see the notes.
    method : str
        One of :data:`sihd.METHODS` (default ``"sihd2"``).
    t : array_like, shape (n,), optional
        Timestamps in seconds for irregular sampling, or datetimes
        (``datetime64``, a ``DatetimeIndex``), read as seconds after the
        first one.
    **params
        The method's parameters (e.g. ``alpha``, ``mu``, ``theta1``...).

    Returns
    -------
    ndarray, pandas.Series or pandas.DataFrame
        The derivative estimate (x2), float64, shaped like ``y``, in the unit
        of y per second; for pandas input the same kind of object with the
        same index and column names (a DataFrame's datetime column is kept
        as it is).

    Notes
    -----
    Datetimes whose steps are within 1e-3 (relative) of their median are
    regular sampling at ``h``. Irregular ones go to the method as
    timestamps when it takes them. A method that needs regular sampling
    refuses them (ValueError, with the range of the steps) unless ``h`` is
    given: it then runs at ``h``, the samples taken as ``h`` apart, with a
    :class:`UserWarning`. It never runs at their median step, which would
    make every estimate depend on the timestamps still to come.

    Examples
    --------
    >>> import numpy as np, sihd
    >>> sihd.differentiate(np.array([0.0, 0.1, 0.4]), h=0.1)
    array([0., 1., 3.])
    """
    from . import _frames  # light: pandas is never imported here

    kind = None
    if _frames.is_pandas(y):
        y, t, kind = _frames.split(y, t)
    if _frames.is_datetime(t):
        sec, _ = _frames.seconds_since(t)
        irregular_ok = get_method(method).supports_irregular
        if h is None and not irregular_ok:
            _refuse_irregular(sec, method)
        h, t, note = _frames.time_plan(sec, h, irregular_ok, strict=False)
        if note:
            import warnings

            warnings.warn(note, UserWarning, stacklevel=2)
    if h is None:
        raise TypeError("differentiate() needs h, the sampling period in seconds (or datetimes that give it)")
    x2 = make(method, h, **params).process(y, t).x2
    return x2 if kind is None else _frames.wrap_like(kind, x2)


def _refuse_irregular(sec: np.ndarray, method: str) -> None:
    """Raise ValueError when the timestamps ``sec`` (s) are irregular: ``method`` needs regular sampling at a given h.

    A period read from the timestamps (their median step) would depend on
    all of them, the later ones included, and the derivative would be off
    by the ratio of each step to it; the caller decides instead.
    """
    from .io import sampling_steps

    if sec.shape[0] < 2:
        return  # one timestamp: the period is unknown, which time_plan says
    med, regular, k = sampling_steps(sec)
    if regular:
        return
    steps = np.diff(sec)
    raise ValueError(
        f"the timestamps are not regular: their steps range from {float(steps.min()):.6g} s to "
        f"{float(steps.max()):.6g} s (median {med:.6g} s; the step at row {k} is {float(steps[k - 1]):.6g} s), and "
        f"{method} needs regular sampling: resample the record to a regular grid, pass h= (the samples are then "
        "taken as h apart, and each derivative is off by the ratio of its true step to h), or choose a method "
        "that takes timestamps (such as 'sihd2')"
    )


def from_state(state: dict) -> Differentiator:
    """Rebuild any differentiator from its ``.state`` (see :meth:`Differentiator.from_state`)."""
    if not isinstance(state, dict) or "method" not in state:
        raise TypeError("state must be a dict as returned by the .state property")
    return get_method(state["method"]).from_state(state)
