"""The interface every differentiator of ``sihd`` shares.

A differentiator is a small stateful object (in the manner of filterpy's
filters): parameters are validated once, at construction; ``process`` runs a
block of samples (any number of independent channels) and continues from the
current state; ``step`` runs one sample; ``reset`` and ``state`` manage the
state so that a stream can be stopped and resumed exactly.

Subclasses provide the arithmetic through four hooks (``_setup``,
``_init_state``, ``_run`` and, optionally, ``_step1``); everything else
(shapes, timestamps, NaN policy, serialisation) is handled here once.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, NamedTuple

import numpy as np

from ._validation import POSITIVE, Range, as_real_values, as_signal, as_times, check_choice, check_real

NAN_POLICIES = ("raise", "predict")


class Estimate(NamedTuple):
    """Estimates after each sample.

    Attributes
    ----------
    x1 : ndarray
        Estimate of the signal (the state x1 of the scheme), shaped like the
        input, float64, in the signal's unit.
    x2 : ndarray
        Estimate of its time derivative (the state x2, z2 of (12)), shaped like
        the input, float64, in the signal's unit per second.
    """

    x1: np.ndarray
    x2: np.ndarray


class Differentiator:
    """Base class: validation, state handling and the public interface.

    Parameters
    ----------
    h : float
        Nominal sampling period in seconds, > 0 and finite.
    nan_policy : {"raise", "predict"}, optional
        What a NaN sample does: ``"raise"`` (default) raises ValueError;
        ``"predict"`` advances the estimate without correction for that
        sample (x1 <- x1 + h*x2, x2 unchanged) and goes on. Infinite samples
        always raise.
    **params
        The scheme's parameters (see each class); unknown names raise
        TypeError, out-of-range values raise ValueError.
    """

    #: name of the method in :data:`sihd.METHODS`
    method: ClassVar[str] = ""
    #: allowed range of each parameter (``h`` excluded)
    param_ranges: ClassVar[dict[str, Range]] = {}
    #: default value of each parameter (a parameter without one is required)
    defaults: ClassVar[dict[str, float]] = {}
    #: whether ``process(y, t)`` accepts irregular timestamps
    supports_irregular: ClassVar[bool] = True

    def __init__(self, h: float, *, nan_policy: str = "raise", **params: Any) -> None:
        self.h = check_real("h", h, POSITIVE)
        self.nan_policy = check_choice("nan_policy", nan_policy, NAN_POLICIES)
        unknown = sorted(set(params) - set(self.param_ranges))
        if unknown:
            raise TypeError(
                f"{type(self).__name__} got unknown parameter(s) {unknown}; "
                f"its parameters are h, nan_policy and {sorted(self.param_ranges)}"
            )
        values = {}
        for name, rng in self.param_ranges.items():
            if name in params:
                values[name] = check_real(name, params[name], rng)
            elif name in self.defaults:
                values[name] = self.defaults[name]
            else:
                raise TypeError(f"{type(self).__name__} requires parameter {name!r} ({name} in {rng})")
        self._params = values
        self._setup()
        self.reset()

    # ------------------------------------------------------------------ hooks
    def _setup(self) -> None:
        """Precompute constants from ``self.h`` and ``self._params``."""

    def _init_state(self, y0: np.ndarray, x1, x2) -> np.ndarray:
        """Return the internal state (float64 array, first axis = channel).

        ``y0`` is the first sample row (m,); ``x1``/``x2`` are the values
        given to :meth:`reset` (None, a scalar or an (m,) array).
        """
        raise NotImplementedError

    def _run(self, y: np.ndarray, t: np.ndarray, t_prev: float) -> tuple[np.ndarray, np.ndarray]:
        """Run a (n, m) block from ``self._st``; update it only on success.

        ``t`` is an empty array for regular sampling, else the (n,)
        timestamps; ``t_prev`` is the timestamp of the previous sample or NaN.
        """
        raise NotImplementedError

    def _step1(self, y: float) -> tuple[float, float]:
        """One regular sample of a single-channel stream (fast path)."""
        est = self._run(np.array([[y]]), _NO_TIMES, math.nan)
        return float(est[0][0, 0]), float(est[1][0, 0])

    def _estimates(self, st: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The current (x1, x2) per channel, read from the internal state."""
        return st[:, 0].copy(), st[:, 1].copy()

    # ------------------------------------------------------------- interface
    @property
    def params(self) -> dict[str, float]:
        """The parameters, ``h`` included, as keyword arguments of the class."""
        return {"h": self.h, **self._params}

    @property
    def channels(self) -> int | None:
        """Number of channels of the stream, or None before the first sample."""
        return None if self._st is None else self._st.shape[0]

    def reset(self, x1=None, x2=None) -> None:
        """Restore the initial state.

        Parameters
        ----------
        x1, x2 : float or array_like of shape (m,), optional
            Initial estimates of the signal and of its derivative. By default
            x1 is the first sample processed and x2 is 0.
        """
        given = []
        for name, v in (("x1", x1), ("x2", x2)):
            given.append(None if v is None else as_real_values(name, v))
        self._pending = tuple(None if a is None else (float(a) if a.ndim == 0 else a) for a in given)
        self._set_state(None)
        self._t_last = math.nan  # timestamp of the last sample, if known
        self._h_last = self.h  # period of the last step

    def process(self, y, t=None) -> Estimate:
        """Differentiate a block of samples, continuing from the current state.

        Parameters
        ----------
        y : array_like, shape (n,) or (n, m)
            Samples (m independent channels), in any unit.
        t : array_like, shape (n,), optional
            Timestamps in seconds, strictly increasing. Each step then uses
            its own period ``t[k] - t[k-1]``; the first step of the stream
            uses the nominal ``h``. Without ``t`` every step uses ``h``.

        Returns
        -------
        Estimate
            ``(x1, x2)`` float64 arrays shaped like ``y``: after sample
            ``y[k]`` has been used, x1[k] estimates the signal and x2[k] its
            derivative (unit of y per second).

        Notes
        -----
        Processing consecutive blocks gives the same result, bit for bit, as
        processing their concatenation.
        """
        y2, one_d = as_signal(y)
        if t is None:
            tt = _NO_TIMES
        else:
            if not self.supports_irregular:
                raise ValueError(f"{type(self).__name__} needs regular sampling: pass t=None")
            tt = as_times(t, y2.shape[0])
            if not math.isnan(self._t_last):
                if not tt[0] > self._t_last:
                    raise ValueError(
                        f"t[0]={tt[0]!r} must be after the last timestamp already processed ({self._t_last!r})"
                    )
                if math.isinf(float(tt[0]) - self._t_last):
                    raise ValueError(
                        f"t[0] - (the last timestamp already processed) = {float(tt[0])!r} - {self._t_last!r} "
                        "overflows float64: a sampling step must be a finite number of seconds")
        self._ensure_state(y2)
        x1, x2 = self._run(y2, tt, self._t_last)
        if t is not None:
            if tt.shape[0] > 1:
                self._h_last = float(tt[-1] - tt[-2])
            elif not math.isnan(self._t_last):
                self._h_last = float(tt[0] - self._t_last)
            else:
                self._h_last = self.h
            self._t_last = float(tt[-1])
        else:
            self._h_last = self.h
            if not math.isnan(self._t_last):
                self._t_last += y2.shape[0] * self.h
        if one_d:
            return Estimate(x1[:, 0], x2[:, 0])
        return Estimate(x1, x2)

    def step(self, y, t=None):
        """Differentiate one sample.

        Parameters
        ----------
        y : float or array_like of shape (m,)
            The new sample (one value per channel).
        t : float, optional
            Its timestamp in seconds (see :meth:`process`).

        Returns
        -------
        (x1, x2) : floats, or (m,) arrays for a multi-channel stream
            The same values, bit for bit, as :meth:`process` would give.
        """
        if t is None and isinstance(y, float) and self._row is not None and self._t_last != self._t_last:
            return self._step1(y)  # a regular one-channel stream (no timestamp to advance)
        if np.ndim(y) == 0:
            est = self.process(np.reshape(np.asarray(y), (1,)), None if t is None else [t])
            return float(est.x1[0]), float(est.x2[0])
        est = self.process(np.asarray(y)[np.newaxis, :], None if t is None else [t])
        return est.x1[0], est.x2[0]

    @property
    def state(self) -> dict:
        """Everything needed to resume the stream exactly (JSON-serialisable).

        Rebuild the object with :meth:`from_state` (or :func:`sihd.from_state`).
        """
        pending = [None if v is None else np.asarray(v, dtype=np.float64).tolist() for v in self._pending]
        return {
            "method": self.method,
            "params": self.params,
            "nan_policy": self.nan_policy,
            "internal": None if self._st is None else self._st.tolist(),
            "t_last": None if math.isnan(self._t_last) else self._t_last,
            "h_last": self._h_last,
            "pending": pending,
        }

    @classmethod
    def from_state(cls, state: dict) -> "Differentiator":
        """Build a differentiator that continues exactly from ``state``."""
        if not isinstance(state, dict) or "params" not in state:
            raise TypeError("state must be a dict as returned by the .state property")
        if state.get("method", cls.method) != cls.method:
            raise ValueError(f"state is for method {state.get('method')!r}, not {cls.method!r}")
        obj = cls(nan_policy=state.get("nan_policy", "raise"), **state["params"])
        pending = state.get("pending") or (None, None)
        obj.reset(*pending)
        if state.get("internal") is not None:
            try:
                st = np.array(state["internal"], dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"state['internal'] must be a finite (channels, width) array: {exc}") from None
            if st.ndim != 2 or st.shape[0] < 1 or not np.all(np.isfinite(st)):
                raise ValueError(f"state['internal'] must be a non-empty finite (channels, width) array, "
                                 f"got shape {st.shape}")
            # the width a stream of this object has: the kernels index it without checks
            want = obj._init_state(np.zeros(st.shape[0]), None, None).shape
            if st.shape != want:
                raise ValueError(f"state['internal'] has shape {st.shape}; {cls.__name__} with these "
                                 f"parameters keeps a state of shape {want} for {st.shape[0]} channel(s)")
            obj._set_state(np.ascontiguousarray(st))
        if state.get("t_last") is not None:
            obj._t_last = check_real("state['t_last']", state["t_last"], Range())
        if state.get("h_last") is not None:
            obj._h_last = check_real("state['h_last']", state["h_last"], POSITIVE)
        return obj

    @property
    def estimate(self) -> tuple:
        """The current (x1, x2): floats for one channel, (m,) arrays otherwise."""
        if self._st is None:
            raise RuntimeError("no sample has been processed yet")
        x1, x2 = self._estimates(self._st)
        if x1.shape[0] == 1:
            return float(x1[0]), float(x2[0])
        return x1, x2

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"{type(self).__name__}({args})"

    # -------------------------------------------------------------- private
    def _ensure_state(self, y2: np.ndarray) -> None:
        m = y2.shape[1]
        if self._st is not None:
            if self._st.shape[0] != m:
                raise ValueError(
                    f"y has {m} channel(s) but this stream has {self._st.shape[0]}; "
                    "call reset() to start a stream with another channel count"
                )
            return
        x1, x2 = self._pending
        for name, v in (("x1", x1), ("x2", x2)):
            if v is not None and np.ndim(v) == 1 and np.shape(v)[0] != m:
                raise ValueError(f"reset({name}=...) has {np.shape(v)[0]} values but y has {m} channel(s)")
        y0 = y2[0]
        if x1 is None:
            bad = np.flatnonzero(~np.isfinite(y0))
            if bad.size:
                raise ValueError(
                    f"the first sample y[0] (channel {bad[0]}) is {float(y0[bad[0]])!r}: the state starts "
                    "from the first sample, so it must be finite (or call reset(x1=...) first)"
                )
        self._set_state(np.ascontiguousarray(self._init_state(y0, x1, x2), dtype=np.float64))

    def _set_state(self, st: np.ndarray | None) -> None:
        # _row: the single channel's state row, a view used by fast step() paths
        self._st = st
        self._row = st[0] if st is not None and st.shape[0] == 1 else None


_NO_TIMES = np.empty(0, dtype=np.float64)
