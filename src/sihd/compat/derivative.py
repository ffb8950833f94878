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
Any method of :data:`sihd.METHODS` runs (the registry's names, a method
registered later included). Given parameters are used as they are. Without
parameters, the other methods with a search space, and SIHD-2 and the linear
observer with ``init="first"``, are tuned on the data of each call by the
reference-free criterion (:func:`sihd.tune` without a reference; each column
scaled to zero mean and unit RMS deviation, one parameter set for all
columns); a method without parameters (``backward_difference``, ``zero``)
runs as it is. Choosing parameters on the record reads the whole record, so
it is refused with ``causal=True`` (ValueError): tune on a training record
(``from sihd.tuning import default_tuning``;
``_, params, _ = default_tuning(method, y_train, dt)``) and pass ``**params``.

``causal=True`` gives the online estimates, each at its own sample and a
function of the samples and times up to it only (``run(x[:k+1])[k] ==
run(x)[k]``, bit for bit): the differentiator's stream with its own start
(``init="fit"``: the classes' growing start-up fit, each of the first
``init_samples`` samples started from the least-squares fit of the samples
so far; :func:`sihd.offline.estimate` with ``causal=True``), each estimate
moved to its own sample (:func:`sihd.offline.at_samples`).

The period. ``t`` a scalar: the sampling period in seconds. ``t`` an array
of times (s, strictly increasing, at least two): zero-phase, the nominal
period ``h`` is the median step, and times whose steps all lie within 1e-9
(relative) of it are regular sampling at ``h``; with ``causal=True``, ``h`` is
the first step ``t[1] - t[0]`` (the only step known at sample 1), the samples
up to the first step not within 1e-9 of it run as regular sampling at ``h``,
and from that sample on the estimates are those of the stream given every
time (each step its own period). Either way ``h`` is rounded to 12
significant digits when that moves it by at most 1e-9 (relative), so that
times ``k*h`` stored with rounding give ``h`` itself.

NaN samples. ``nan_policy="raise"`` (default): a NaN sample raises
ValueError. ``nan_policy="predict"`` (with parameters given, or a method
without any): a NaN sample advances the estimate without correction; each
column starts from its own first non-NaN sample, with either ``init``, and,
zero-phase, ends at its last (the backward pass starts there): the estimates
are NaN outside that span (all of them for a column without a sample) and
inside it are those of the span run as a record of its own at the record's
nominal period, bit for bit. So ``init="fit"`` fits the first samples of
each column's span rather than refusing a NaN first sample. Any non-finite
sample raises ValueError when the parameters are chosen on the record.
"""

from __future__ import annotations

import sys

import numpy as np

from .._validation import check_choice
from ..methods import get_method, make
from .. import offline

__all__ = ["SIHDDifferentiation", "register", "REGISTERED"]

#: the kinds added to the ``derivative`` package by :func:`register`
REGISTERED: set = set()

#: the options of the object (the rest of its parameters are the method's)
_OPTIONS = ("method", "causal", "init", "init_samples", "tune_seed", "nan_policy")


class SIHDDifferentiation:
    """Differentiate along the time axis with a sihd method.

    Parameters
    ----------
    method : str
        A name of :data:`sihd.METHODS`, default ``"sihd2"``.
    causal : bool
        False (default): zero-phase forward-backward estimate, for offline
        fits only (:func:`sihd.offline.estimate`). True: the online
        (causal) estimate, each at its own sample and from the samples and
        times up to it only (the module notes); it needs the method's
        parameters (ValueError at construction without them, for a method
        that has some).
    init : {"fit", "first"}
        How each pass starts; default ``"fit"``: zero-phase, each pass from
        the least-squares fit of its first ``init_samples`` samples
        (:func:`sihd.offline.estimate`); with ``causal=True``, the classes'
        causal start-up fit (each of the first ``init_samples`` samples
        started from the fit of the samples so far). ``"first"``: from the
        first sample, zero derivatives.
    init_samples : int, optional
        Length of that fit, >= 1 (default ``10 * n_estimates``); only with
        ``init="fit"``.
    tune_seed : int
        Seed of the tuner when no parameter is given and the tuner runs
        (default 0).
    nan_policy : {"raise", "predict"}
        What a NaN sample does (the module notes): ``"raise"`` (default)
        raises ValueError; ``"predict"`` predicts over it, each column from
        its first non-NaN sample.
    **params
        The method's parameters (``alpha``, ``mu``, ``theta1``...), without
        ``h``. None given: chosen on the data of each call (the module
        notes: :func:`sihd.offline.zero_phase_alpha_beta` for SIHD-2 and the
        linear observer zero-phase with ``init="fit"``, else the
        reference-free tuner; a method without parameters runs as it is).

    Raises
    ------
    ValueError
        An unknown method, ``init`` or ``nan_policy``, or ``causal=True``
        without parameters for a method that has some.
    TypeError
        ``h``, or a parameter the method does not have, or ``causal`` not a
        bool.

    Attributes
    ----------
    smoothed_x_ : ndarray
        The estimate of x at each sample time, from the last call, shaped
        like its ``x``: with parameters given, the method's own (for
        SIHD-1/2, ``x1 - h*x2``: their x1 predicts the next sample,
        docs/core.md); by :func:`sihd.offline.zero_phase_alpha_beta`, the
        antiderivative of the derivative estimate fitted to ``x``.
    tuned_params_ : dict or None
        The parameters chosen at the last call (None when given, or when
        the method has none).

    Examples
    --------
    >>> import numpy as np
    >>> from sihd.compat.derivative import SIHDDifferentiation
    >>> t = np.arange(200) * 0.01
    >>> d = SIHDDifferentiation("sihd2", causal=True, theta1=0.5, theta2=0.5)
    >>> dx = d(3.0 * t, t)  # a ramp: the start-up fit is exact from the second sample on
    >>> bool(np.allclose(dx[1:], 3.0)) and bool(np.allclose(d.smoothed_x_, 3.0 * t))
    True
    """

    def __init__(self, method: str = "sihd2", causal: bool = False, init: str = "fit", init_samples=None,
                 tune_seed: int = 0, nan_policy: str = "raise", **params):
        self.method = method
        self.causal = causal
        self.init = init
        self.init_samples = init_samples
        self.tune_seed = tune_seed
        self.nan_policy = nan_policy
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
        check_choice("nan_policy", self.nan_policy, ("raise", "predict"))
        if self.causal and not self.params and _tunable(cls):
            raise _causal_without_parameters(self.method)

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
        defaults = (("causal", False), ("init", "fit"), ("init_samples", None), ("tune_seed", 0), ("nan_policy", "raise"))
        args += [f"{k}={getattr(self, k)!r}" for k, d in defaults if getattr(self, k) != d]
        args += [f"{k}={v!r}" for k, v in self.params.items()]
        return f"SIHDDifferentiation({', '.join(args)})"

    # -------------------------------------------------------------- PySINDy
    def __call__(self, x, t=1.0):
        """dx/dt along axis 0 of ``x``; sets :attr:`smoothed_x_` and :attr:`tuned_params_`.

        Parameters
        ----------
        x : array_like, shape (n,) or (n, n_features)
            Samples, time along axis 0, any unit.
        t : float or array_like of shape (n,)
            The sampling period (s, > 0) or the sample times (s, strictly
            increasing, at least two; the module notes say how the period
            is read from them).

        Returns
        -------
        ndarray, shaped like ``x``
            The estimate of dx/dt at each sample time (unit of x per second).
        """
        a = np.asarray(x, dtype=np.float64)
        if a.ndim not in (1, 2):
            raise ValueError(f"x must have shape (n,) or (n, n_features), got {a.shape}")
        n = a.shape[0]
        if n < 1:
            raise ValueError("x has no samples")
        h, times = _period(t, n, "t", self.causal)
        self.smoothed_x_, dx, self.tuned_params_ = run(self.method, a, h, times, self.params, self.causal,
                                                        self.init, self.init_samples, self.tune_seed,
                                                        self.nan_policy)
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


def _round_period(h: float) -> float:
    """``h`` rounded to 12 significant digits when that moves it by at most 1e-9 (relative).

    Times ``k*h`` stored in a file or summed in floating point give steps a
    few ulps away from ``h``; rounding recovers ``h`` itself.
    """
    short = float(f"{h:.12g}")
    return short if abs(short - h) <= 1e-9 * h else h


#: steps within this relative distance of the nominal period run as regular sampling
_REGULAR_RTOL = 1e-9


def _period(t, n: int, name: str, causal: bool = False):
    """``(h, times or None)`` from a scalar period or an (n,) time array named ``name``.

    A scalar is the period (s). From times: with ``causal`` False the
    nominal period ``h`` is their median step, and times whose steps all lie
    within 1e-9 (relative) of it are regular sampling (``times`` None);
    with ``causal`` True ``h`` is the first step ``t[1] - t[0]``, known from
    the second sample on, and ``times`` is None when every step lies within
    1e-9 of it (otherwise :func:`run` runs the samples up to the first step
    that does not as regular sampling, and the rest with their times).
    ``h`` is rounded to 12 significant digits when that moves it by at most
    1e-9 (relative).
    """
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
    if not np.all(np.isfinite(times)):
        raise ValueError(f"{name} must hold finite times (s), got {name}[{int(np.argmax(~np.isfinite(times)))}]="
                         f"{float(times[~np.isfinite(times)][0])!r}")
    dt = np.diff(times)
    if not np.all(dt > 0):
        raise ValueError(f"{name} must be strictly increasing")
    h = _round_period(float(dt[0]) if causal else float(np.median(dt)))
    if _first_irregular(times, h) == n:
        return h, None  # regular: use the nominal period exactly
    return h, times


def _first_irregular(times: np.ndarray, h: float) -> int:
    """The first sample k >= 1 whose step ``times[k] - times[k-1]`` is not within 1e-9 of ``h``; n if none."""
    off = np.abs(np.diff(times) - h) > _REGULAR_RTOL * h
    return int(np.argmax(off)) + 1 if off.any() else times.shape[0]


def _tunable(cls) -> bool:
    """Whether the class has parameters to choose on the data (a search space)."""
    return cls.search_space is not None


def _causal_without_parameters(method: str) -> ValueError:
    return ValueError(
        f"causal=True without parameters: {method} would be tuned on the whole record first, so that every "
        "estimate would depend on later samples. Pass the method's parameters: for example tune them on a "
        f"training record with `from sihd.tuning import default_tuning; _, params, _ = default_tuning({method!r}, "
        "y_train, dt)` and pass **params (or use causal=False, the offline estimate, which tunes on the record)")


def run(method: str, a: np.ndarray, h: float, times, params: dict, causal: bool, init: str, init_samples,
        seed: int = 0, nan_policy: str = "raise", criterion: str = "gcv", passes: int = 1, ends: str = "fixed"):
    """``(x at the samples, dx/dt, chosen parameters or None)`` of ``a`` (n,) or (n, m) along axis 0.

    Parameters
    ----------
    method : str
        A name of :data:`sihd.METHODS`.
    a : ndarray, shape (n,) or (n, m)
        Samples, m channels in any unit.
    h : float
        Nominal sampling period (s), from :func:`_period`.
    times : ndarray, shape (n,), or None
        Sample times (s) when they are not regular at ``h``.
    params : dict
        The method's parameters; empty: chosen on ``a`` (below).
    causal, init, init_samples, nan_policy
        As :class:`SIHDDifferentiation`.
    seed : int
        Seed of the tuner.
    criterion : {"gcv", "derivative"}
        How :func:`sihd.offline.zero_phase_alpha_beta` chooses its bandwidth
        when it gives the estimate (below): for the smoothed signal
        (``"gcv"``, what a regression of dx/dt on x needs) or for dx/dt
        itself (``"derivative"``, what a score of dx/dt sample by sample
        needs).
    passes, ends
        The cascade and the end fits of
        :func:`sihd.offline.zero_phase_alpha_beta` when it gives the
        estimate (defaults 1 and ``"fixed"``, the smoother for a
        regression).

    Returns
    -------
    x, dx : ndarray, shaped like ``a``
        The estimates of the signal and of dx/dt (unit of ``a`` per second)
        at the sample times.
    params : dict or None
        The parameters chosen on ``a``, None when given (or when the method
        has none).

    Notes
    -----
    Without parameters, a method with a search space has them chosen on the
    record (a look-ahead: refused with ``causal=True``, ValueError). With
    ``init="fit"`` zero-phase and ``method`` in
    :data:`sihd.offline.ALPHA_BETA_METHODS` the estimate is
    :func:`sihd.offline.zero_phase_alpha_beta`'s; otherwise ``method`` is
    tuned reference-free (:func:`sihd.tune` without a reference, optimizer
    seed ``seed``) on the columns of ``a``, each scaled to zero mean and
    unit RMS deviation, and runs on those scaled columns (the estimates are
    scaled back): one parameter set serves columns of different units. A
    method without a search space (no parameters) runs as it is.

    ``causal=True`` runs the differentiator as a stream (its own
    ``init``, the start-up fit of ``init="fit"`` included), each estimate
    moved to its sample (:func:`sihd.offline.at_samples`). With ``times``,
    the samples up to the first step that is not within 1e-9 (relative) of
    ``h`` run as regular sampling at ``h``, and from that sample on the
    estimates are those of the stream given every time: each estimate
    depends on the samples and times up to its own.

    With ``nan_policy="predict"`` each channel starts from its first
    non-NaN sample (estimates NaN before it) and, zero-phase, ends at its
    last (NaN after it); in between a NaN sample advances the estimate
    without correction.
    """
    cls = get_method(method)
    if not isinstance(causal, (bool, np.bool_)):
        raise TypeError(f"causal={causal!r} must be True or False")
    init = check_choice("init", init, ("first", "fit"))
    nan_policy = check_choice("nan_policy", nan_policy, ("raise", "predict"))
    n = a.shape[0]
    if n < 1:
        raise ValueError("x has no samples")
    y2 = a.reshape(n, -1)
    tuned = None
    scale = None
    if not params and _tunable(cls):
        if causal:
            raise _causal_without_parameters(method)
        bad = np.argwhere(~np.isfinite(y2))
        if bad.size:
            k, j = (int(v) for v in bad[0])
            raise ValueError(f"x has the non-finite value {float(y2[k, j])!r} at sample {k} (column {j}): without "
                             f"parameters {method} is chosen on x, which needs every sample finite; pass the "
                             "method's parameters (with nan_policy='predict' a NaN sample is then predicted over)")
        if init == "fit" and method in offline.ALPHA_BETA_METHODS:
            x, dx, tuned = offline.zero_phase_alpha_beta(a, h, method, t=times, init_samples=init_samples,
                                                         criterion=criterion, passes=passes, ends=ends)
            return x.reshape(a.shape), dx.reshape(a.shape), tuned
        from ..tuning import tune  # imported here: the tuner imports scipy.optimize

        mean = y2.mean(axis=0)
        dev = np.sqrt(np.mean((y2 - mean) ** 2, axis=0))
        dev = np.where(dev > 0, dev, 1.0)
        y2 = (y2 - mean) / dev
        scale = (mean, dev)
        params = tuned = dict(tune(method, y2, h, options={"seed": seed}).params)
    est = _estimates(method, y2, h, times, params, causal, init, init_samples, nan_policy)
    x, dx = est[..., 0], est[..., 1]
    if scale is not None:
        x = x * scale[1] + scale[0]
        dx = dx * scale[1]
    return x.reshape(a.shape), dx.reshape(a.shape), tuned


def _estimates(method, y2, h, times, params, causal, init, init_samples, nan_policy) -> np.ndarray:
    """The estimates of the (n, m) block ``y2`` at its samples, shape (n, m, K) (see :func:`run`)."""

    def plain(y, ts, h):
        if not causal:
            return offline.estimate(y, h, method, t=ts, init=init, init_samples=init_samples,
                                    nan_policy=nan_policy, **params).x

        def stream(yy, tt):  # the differentiator's stream, its own start, each estimate at its sample
            return offline.estimate(yy, h, method, t=tt, causal=True, init=init, init_samples=init_samples,
                                    nan_policy=nan_policy, **params).x

        j = y.shape[0] if ts is None else _first_irregular(ts, h)
        if j == y.shape[0]:
            return stream(y, None)
        out = stream(y, ts)
        out[:j] = stream(y[:j], None)  # the stream up to the first irregular step: regular sampling
        return out

    if nan_policy != "predict" or (not np.isnan(y2[0]).any() and (causal or not np.isnan(y2[-1]).any())):
        return plain(y2, times, h)
    # each channel from its first sample (and, zero-phase, to its last): channels with the same span together
    n, m = y2.shape
    has = ~np.isnan(y2)
    some = has.any(axis=0)  # a column without a sample has NaN estimates only (none has started)
    first = np.argmax(has, axis=0)
    last = np.full(m, n - 1) if causal else n - 1 - np.argmax(has[::-1], axis=0)
    # the estimates' count from the object (SIHD-n's depends on its order n)
    out = np.full((n, m, make(method, h, **params).n_estimates), np.nan)
    for span in sorted(set(zip(first[some].tolist(), last[some].tolist()))):
        cols = np.flatnonzero(some & (first == span[0]) & (last == span[1]))
        rows = slice(span[0], span[1] + 1)
        # the span as a record of its own at the record's nominal period
        out[rows, cols] = plain(y2[rows, cols], None if times is None else times[rows], h)
    return out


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
