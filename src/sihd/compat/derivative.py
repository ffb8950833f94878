"""A differentiation object for PySINDy and the ``derivative`` package.

:class:`SIHDDifferentiation` runs one of :data:`sihd.METHODS` over the time
axis of ``x``:

- PySINDy protocol: ``diff(x, t)`` with ``x`` of shape (n,) or
  (n, n_features) and ``t`` an (n,) array of times or a scalar period; it
  returns dx/dt shaped like ``x`` and sets ``smoothed_x_``, the estimate of
  x at the same sample times as the derivative. Pass it as
  ``pysindy.SINDy(differentiation_method=SIHDDifferentiation())``.
- ``derivative`` protocol: ``d(X, t, axis=1)`` and ``x(X, t, axis=1)``;
  :func:`register` adds the kind ``"sihd"`` so that
  ``derivative.dxdt(x, t, kind="sihd", method="sihd2", alpha=...)`` works.
- scikit-learn conventions: ``get_params``/``set_params`` expose the
  options and the method's parameters by name, so that ``sklearn.clone``,
  grid searches and ``SINDy(...).get_params()`` (keys
  ``differentiation_method__alpha``...) work.

Defaults, for offline fits: the estimate is zero-phase (``causal=False``, a
forward and a time-reversed pass averaged, :mod:`sihd.offline`), so that the
regression of dx/dt on x sees no lag, and each pass starts from a
least-squares fit of its first samples. Without parameters, SIHD-2 (the
default method) and the linear observer run
:func:`sihd.offline.zero_phase_alpha_beta`, a zero-phase alpha-beta smoother
of the whole record: SIHD-2's linear map inside its sliding domain (mu large
enough that no projector saturates), run forward and backward, its gains on
the curve where the derivative's gain is flat to fourth order (the
derivative of a cubic is exact), its bandwidth chosen on the data by
generalized cross-validation, the record continued at both ends by
reflection, and ``smoothed_x_`` the antiderivative of the derivative
estimate (x and dx/dt the same filter of the data, docs/core.md). It is the
default because a regression of dx/dt on x averages out the noise but not a
lag, a gain error, an end transient or an over-smoothed bandwidth, and this
estimate has none of them and nothing to tune. On PySINDy's Lorenz fits its
coefficient error is 0.36-0.75 times that of PySINDy's
``SmoothedFiniteDifference`` (docs/tools.md, "Adapters").
Other methods, and every method with ``causal=True`` or ``init="first"``,
are tuned on the data of each call by the reference-free criterion
(:func:`sihd.tune` without a reference; each column scaled to unit RMS
deviation, one parameter set for all columns). ``causal=True`` gives the
online estimates, each at its own sample. Given parameters are used as they
are.
"""

from __future__ import annotations

import sys

import numpy as np

from ..methods import get_method
from .. import offline

__all__ = ["SIHDDifferentiation", "register", "REGISTERED"]

#: the kinds added to the ``derivative`` package by :func:`register`
REGISTERED: set = set()

#: the options of the object (the rest of its parameters are the method's)
_OPTIONS = ("method", "causal", "init", "init_samples", "tune_seed")


class SIHDDifferentiation:
    """Differentiate along the time axis with a sihd method.

    Parameters
    ----------
    method : str
        A name of :data:`sihd.METHODS`, default ``"sihd2"``.
    causal : bool
        False (default): zero-phase forward-backward estimate, for offline
        fits only (:func:`sihd.offline.estimate`). True: the online
        (causal) estimate, each at its own sample.
    init : {"fit", "first"}
        How each pass starts (:func:`sihd.offline.estimate`); default
        ``"fit"``, a least-squares fit of the first ``init_samples`` samples.
    init_samples : int, optional
        Length of that fit (default ``10 * n_estimates``).
    tune_seed : int
        Seed of the tuner when no parameter is given and the tuner runs
        (default 0).
    **params
        The method's parameters (``alpha``, ``mu``, ``theta1``...), without
        ``h``. None given: chosen on the data of each call (the module
        notes: :func:`sihd.offline.zero_phase_alpha_beta` for SIHD-2 and the
        linear observer zero-phase with ``init="fit"``, else the
        reference-free tuner).

    Attributes
    ----------
    smoothed_x_ : ndarray
        The estimate of x at each sample time, from the last call, shaped
        like its ``x``: with parameters given, the method's own (for
        SIHD-1/2, ``x1 - h*x2``: their x1 predicts the next sample,
        docs/core.md); by :func:`sihd.offline.zero_phase_alpha_beta`, the
        antiderivative of the derivative estimate fitted to ``x``.
    tuned_params_ : dict or None
        The parameters chosen at the last call (None when given).
    """

    def __init__(self, method: str = "sihd2", causal: bool = False, init: str = "fit", init_samples=None,
                 tune_seed: int = 0, **params):
        self.method = method
        self.causal = causal
        self.init = init
        self.init_samples = init_samples
        self.tune_seed = tune_seed
        self.params = dict(params)
        self._check()
        self.smoothed_x_ = None
        self.tuned_params_ = None

    def _check(self) -> None:
        cls = get_method(self.method)  # ValueError for an unknown method
        if "h" in self.params:
            raise TypeError("do not pass h: the period comes from t")
        unknown = sorted(set(self.params) - set(cls.param_ranges))
        if unknown:
            raise TypeError(f"{cls.__name__} has no parameter(s) {unknown}; its parameters are "
                            f"{sorted(cls.param_ranges)} and the options {list(_OPTIONS)}")
        if not isinstance(self.causal, (bool, np.bool_)):
            raise TypeError(f"causal={self.causal!r} must be True or False")
        if self.init not in ("fit", "first"):
            raise ValueError(f"init={self.init!r} is not allowed: init must be one of ['first', 'fit']")

    # ---------------------------------------------------------- scikit-learn
    def get_params(self, deep: bool = True) -> dict:
        """The options and the method's parameters, by name (scikit-learn's convention)."""
        return {**{k: getattr(self, k) for k in _OPTIONS}, **self.params}

    def set_params(self, **values) -> "SIHDDifferentiation":
        """Set options or method parameters by name; returns self (scikit-learn's convention)."""
        old = (self.get_params(), dict(self.params))
        for k, v in values.items():
            if k in _OPTIONS:
                setattr(self, k, v)
            else:
                self.params[k] = v
        try:
            self._check()
        except (TypeError, ValueError):
            for k in _OPTIONS:
                setattr(self, k, old[0][k])
            self.params = old[1]
            raise
        return self

    def __repr__(self) -> str:
        args = [f"method={self.method!r}"]
        args += [f"{k}={getattr(self, k)!r}" for k, d in (("causal", False), ("init", "fit"), ("init_samples", None),
                                                          ("tune_seed", 0)) if getattr(self, k) != d]
        args += [f"{k}={v!r}" for k, v in self.params.items()]
        return f"SIHDDifferentiation({', '.join(args)})"

    # -------------------------------------------------------------- PySINDy
    def __call__(self, x, t=1.0):
        """dx/dt along axis 0 of ``x`` (n,) or (n, m); ``t`` times (n,) or a period (s)."""
        a = np.asarray(x, dtype=np.float64)
        if a.ndim not in (1, 2):
            raise ValueError(f"x must have shape (n,) or (n, n_features), got {a.shape}")
        n = a.shape[0]
        if n < 1:
            raise ValueError("x has no samples")
        h, times = _period(t, n, "t")
        self.smoothed_x_, dx, self.tuned_params_ = run(self.method, a, h, times, self.params, self.causal,
                                                        self.init, self.init_samples, self.tune_seed)
        return dx

    def _differentiate(self, x, t):  # PySINDy's BaseDifferentiation hook name
        return self(x, t)

    # ----------------------------------------------------------- derivative
    def d(self, X, t, axis=1):
        """dX/dt along ``axis`` (the ``derivative`` package's convention: default axis 1)."""
        a = np.moveaxis(np.asarray(X, dtype=np.float64), axis, 0) if np.ndim(X) > 1 else np.asarray(X, float)
        shape = a.shape
        out = self(a.reshape(shape[0], -1) if a.ndim > 1 else a, t)
        self._last_x = self.smoothed_x_
        if a.ndim > 1:
            out = np.moveaxis(out.reshape(shape), 0, axis)
            self._last_x = np.moveaxis(self.smoothed_x_.reshape(shape), 0, axis)
        return out

    def x(self, X, t, axis=1):
        """The smoothed signal (the estimate of x at each sample time) along ``axis``."""
        self.d(X, t, axis)
        return self._last_x

    def compute(self, t, x, i):
        """``(dx/dt)[i]`` (computes the whole pass; prefer :meth:`d`)."""
        return float(self(x, t)[i])

    def compute_for(self, t, x, indices):
        dx = self(x, t)
        for i in indices:
            yield float(dx[i])

    def compute_x(self, t, x, i):
        self(x, t)
        return float(self.smoothed_x_[i])

    def compute_x_for(self, t, x, indices):
        self(x, t)
        for i in indices:
            yield float(self.smoothed_x_[i])


def _period(t, n: int, name: str):
    """``(h, times or None)`` from a scalar period or an (n,) time array named ``name``."""
    if np.ndim(t) == 0:
        h = float(t)
        if not (np.isfinite(h) and h > 0):
            raise ValueError(f"{name}={t!r} as a period must be a finite number of seconds > 0")
        return h, None
    times = np.asarray(t, dtype=np.float64)
    if times.shape != (n,):
        raise ValueError(f"{name} must be a period or have shape ({n},), got shape {times.shape}")
    if n < 2:
        raise ValueError(f"one time stamp gives no period; pass {name} as a scalar period")
    dt = np.diff(times)
    if not np.all(dt > 0):
        raise ValueError(f"{name} must be strictly increasing")
    h = float(np.median(dt))
    short = float(f"{h:.12g}")  # times k*h rounded in storage: recover h itself
    if abs(short - h) <= 1e-9 * h:
        h = short
    if np.allclose(dt, h, rtol=1e-9, atol=0.0):
        return h, None  # regular: use the nominal period exactly
    return h, times


def run(method: str, a: np.ndarray, h: float, times, params: dict, causal: bool, init: str, init_samples,
        seed: int = 0):
    """``(x at the samples, dx/dt, chosen parameters or None)`` of ``a`` (n,) or (n, m) along axis 0.

    With ``params`` empty, zero-phase (``causal`` False), ``init="fit"`` and
    ``method`` in :data:`sihd.offline.ALPHA_BETA_METHODS`, the estimate is
    :func:`sihd.offline.zero_phase_alpha_beta`'s. Otherwise, with ``params``
    empty, ``method`` is tuned reference-free
    (:func:`sihd.tune` without a reference, optimizer seed ``seed``) on the
    columns of ``a``, each scaled to zero mean and unit RMS deviation, and
    runs on those scaled columns (the estimates are scaled back): one
    parameter set serves columns of different units.
    """
    tuned = None
    scale = None
    y = a
    if not params and not causal and init == "fit" and method in offline.ALPHA_BETA_METHODS:
        x, dx, tuned = offline.zero_phase_alpha_beta(a, h, method, t=times, init_samples=init_samples)
        return x.reshape(a.shape), dx.reshape(a.shape), tuned
    if not params:
        from ..tuning import DEOptions, tune  # imported here: the tuner imports scipy.optimize

        y2 = a.reshape(a.shape[0], -1)
        mean = y2.mean(axis=0)
        dev = np.sqrt(np.mean((y2 - mean) ** 2, axis=0))
        dev = np.where(dev > 0, dev, 1.0)
        y = ((y2 - mean) / dev).reshape(a.shape)
        scale = (mean.reshape(a.shape[1:]), dev.reshape(a.shape[1:]))
        params = tuned = dict(tune(method, y.reshape(a.shape[0], -1), h, options=DEOptions(seed=seed)).params)
    est = offline.estimate(y, h, method, t=times, causal=causal, init=init, init_samples=init_samples, **params)
    x, dx = est.x1, est.x2
    if scale is not None:
        x = x * scale[1] + scale[0]
        dx = dx * scale[1]
    return x, dx, tuned


def _placeholder(name: str):
    """A stand-in for the kind ``name`` of the ``derivative`` package until :func:`register` is called."""

    def unregistered(**kwargs):
        raise RuntimeError(f"the kind {name!r} of the 'derivative' package is not registered yet: call "
                           f"sihd.compat.derivative.register() (once) before derivative.dxdt(..., kind={name!r})")

    return unregistered


if "derivative" in sys.modules:  # already imported: the kind names what it needs until registered
    try:
        from derivative.differentiation import methods as _methods
    except ImportError:  # pragma: no cover - another package of that name
        _methods = {}
    _methods.setdefault("sihd", _placeholder("sihd"))


def register(name: str = "sihd") -> type:
    """Register the kind ``name`` with the ``derivative`` package (ImportError if absent).

    Returns the registered class, a subclass of both ``derivative.Derivative``
    and :class:`SIHDDifferentiation`. Before it is called (with ``derivative``
    imported before this module), ``derivative.dxdt(..., kind="sihd")``
    raises a RuntimeError saying so.
    """
    try:
        from derivative.differentiation import Derivative, register as _register
    except ImportError as exc:
        raise ImportError(f"sihd.compat.derivative.register() needs the 'derivative' package: {exc}") from None

    cls = type("SIHDDerivative", (SIHDDifferentiation, Derivative), {"__module__": __name__})
    _register(name)(cls)
    REGISTERED.add(name)
    return cls
