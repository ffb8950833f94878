"""The interface every differentiator of ``sihd`` shares.

A differentiator is a small stateful object (in the manner of filterpy's
filters): parameters are validated once, at construction; ``process`` runs a
block of samples (any number of independent channels) and continues from the
current state; ``step`` runs one sample; ``reset`` and ``state`` manage the
state so that a stream can be stopped and resumed exactly.

A method is one class. Besides the arithmetic (four hooks: ``_setup``,
``_init_state``, ``_run`` and, for the kernel schemes, a plain-Python step),
it declares everything the rest of the package needs to know about it, as
public class attributes: its name and label, its parameters and their
ranges, the kernel that runs it, its search spaces, whether it exports to C.
The registry (:data:`sihd.METHODS`), the tuner, the benchmark, the C export
and the contract test derive from these attributes.

This module holds the interface and its validation; two private mixins of
:class:`Differentiator` hold the rest of the machinery: :mod:`sihd._startup`
how a stream's state starts (from the first sample, from the start-up fit
of ``init="fit"``, each channel from its first non-NaN sample) and
:mod:`sihd._fastpath` the one-sample path of :meth:`Differentiator.step`.
"""

from __future__ import annotations

import math
from typing import Any, Callable, ClassVar

import numpy as np

from . import _frames
from ._fastpath import FastPath
from ._startup import NO_TIMES, StartUp
from ._validation import (POSITIVE, Range, as_real_values, as_signal, as_times, check_choice, check_int, check_param,
                          check_real)

NAN_POLICIES = ("raise", "predict")
#: how a stream starts: from its first sample, or from a least-squares fit of its first samples
INITS = ("first", "fit")


class Estimate:
    """Estimates after each sample: the signal and its time derivatives.

    ``x[..., 0]`` estimates the signal, ``x[..., q]`` its q-th derivative
    (unit of the signal per second**q). An estimate unpacks into its
    components, so ``x1, x2 = d.process(y)`` works for the two-state schemes
    and ``x1, x2, x3 = ...`` for a three-state one.

    Parameters
    ----------
    *components : ndarray
        Either one array ``x`` of shape (n, K) or (n, m, K), or the K
        component arrays (each of shape (n,) or (n, m)), K >= 2.

    Attributes
    ----------
    x : ndarray, shape (n, K) or (n, m, K)
        Every estimate, float64: sample, [channel,] component.
    x1, x2, x3, ... : ndarray, shape (n,) or (n, m)
        Views of ``x[..., 0]``, ``x[..., 1]``, ...: x1 is the estimate of the
        signal (see each method for the time it refers to), x2 of its first
        derivative (unit per second), x3 of the second (unit per s**2) and so
        on, as far as the method estimates.
    """

    __slots__ = ("x",)

    def __init__(self, *components):
        if len(components) == 1:
            x = np.asarray(components[0])
        elif len(components) >= 2:
            x = np.stack([np.asarray(c) for c in components], axis=-1)
        else:
            raise TypeError("Estimate needs an array of estimates or at least two components")
        if x.ndim not in (2, 3) or x.shape[-1] < 2:
            raise ValueError(f"an Estimate holds shape (n, K) or (n, m, K) with K >= 2, got {x.shape}")
        self.x = x

    def __getattr__(self, name):
        if name.startswith("x") and name[1:].isdigit():
            q = int(name[1:])
            if 1 <= q <= self.x.shape[-1]:
                return self.x[..., q - 1]
            raise AttributeError(f"this Estimate has {self.x.shape[-1]} components x1..x{self.x.shape[-1]}; "
                                 f"{name} is not one of them")
        raise AttributeError(f"'Estimate' object has no attribute {name!r}")

    def __len__(self) -> int:
        return self.x.shape[-1]

    def __iter__(self):
        return (self.x[..., q] for q in range(self.x.shape[-1]))

    def __getitem__(self, q):
        return tuple(self)[q]

    def __repr__(self) -> str:
        return f"Estimate(x with shape {self.x.shape})"


class Differentiator(StartUp, FastPath):
    """Base class: validation, state handling and the public interface.

    Parameters
    ----------
    h : float
        Nominal sampling period in seconds, > 0 and finite.
    nan_policy : {"raise", "predict"}, optional
        What a NaN sample does: ``"raise"`` (default) raises ValueError;
        ``"predict"`` advances the estimate without correction for that
        sample (the method's own prediction) and goes on. Infinite samples
        always raise. With ``"predict"`` a stream may also begin with NaN
        samples: each channel's state starts from its first non-NaN sample,
        its estimates before that sample are NaN, and from that sample on
        they are those of a stream started there, bit for bit. With
        ``init="fit"`` the start-up fit is shared by the channels, so they
        must have their first sample in the same row (else ValueError: run
        them as separate streams).
    init : {"first", "fit"}, optional
        How a stream starts: from its first sample with zero derivatives
        (default), or from the causal start-up fit (docs/core.md).
    init_samples : int, optional
        With ``init="fit"``: the length of the start-up fit, >= 1 (default
        ``10 * n_estimates``).
    init_noise : float, optional
        With ``init="fit"``: the standard deviation sigma of the noise of y
        (unit of y, finite, >= 0). Each derivative the fit gives is then
        shrunk toward 0 by its own noise: ``x_q <- x_q * max(0, 1 -
        sigma**2 * |g_q|**2 / x_q**2)``, ``g_q`` the fit's weights of
        derivative q (``x_q = g_q . y``, so that ``sigma**2 |g_q|**2`` is
        the variance the noise gives it); a derivative that does not stand
        out of its noise is 0, as from the first sample. Default None (and
        0): no shrinkage.
    band : float, optional
        With ``nan_policy="predict"``: a NaN sample means that no sample was
        sent because the signal stayed within ``band`` of the last sample
        sent (an event-triggered, send-on-delta sensor, see
        :func:`sihd.signals.events.send_on_delta`). At a NaN sample, while
        the step's own prediction ``z`` of the sample is strictly inside
        ``[v - band, v + band]`` (``v`` the last finite sample of the
        channel) the sample is predicted, as without band; when ``z`` leaves
        the band, the step takes ``min(max(z, v - band), v + band)`` as its
        sample: a correction toward the band's edge (a band of 0: the last
        sample sent, held). Finite, >= 0, in the unit of y; default None:
        the prediction alone. For the kernel schemes (:attr:`supports_band`);
        ``step()`` then runs through :meth:`process`.
    **params
        The method's parameters (see each class); unknown names raise
        TypeError, out-of-range values raise ValueError.

    Attributes
    ----------
    h : float
        The nominal sampling period (s).
    nan_policy : str
    init : str
    init_samples : int or None
        The start-up fit's length (None with ``init="first"``).
    init_noise : float or None
        The noise level the start-up fit's derivatives are shrunk by (None: none).
    params : dict
        The parameters, ``h`` included.
    start : dict
        ``init``, ``init_samples`` (and ``init_noise`` when given) as keyword
        arguments, ``{}`` for the default start from the first sample.
    band : float or None
        The band of a NaN sample (see the parameter), None without.
    state : dict
        A JSON-serialisable snapshot (:meth:`from_state` resumes from it).
    """

    #: name of the method in :data:`sihd.METHODS`
    method: ClassVar[str] = ""
    #: how reports and figures name the method
    label: ClassVar[str] = ""
    #: allowed range of each parameter (``h`` excluded)
    param_ranges: ClassVar[dict[str, Range]] = {}
    #: default value of each parameter (a parameter without one is required)
    defaults: ClassVar[dict[str, Any]] = {}
    #: values of kernel parameters the class fixes and does not expose (e.g. alpha = 1/2)
    fixed: ClassVar[dict[str, float]] = {}
    #: whether ``process(y, t)`` accepts irregular timestamps
    supports_irregular: ClassVar[bool] = True
    #: whether the method takes ``band=`` (the NaN samples of an event-triggered stream, see the class)
    supports_band: ClassVar[bool] = False
    #: the numba kernel that runs the method: its record (:func:`sihd.kernels.register`), or None
    kernel: ClassVar[Any] = None
    #: the default search space of the tuner (:class:`sihd.space.SearchSpace`), or None
    search_space: ClassVar[Any] = None
    #: the space the benchmark searches, when it differs from :attr:`search_space`
    bench_space: ClassVar[Any] = None
    #: ranges of the names a search space may hold besides the parameters (e.g. poles), see :meth:`from_search`
    search_ranges: ClassVar[dict] = {}
    #: searched name of :attr:`search_ranges` -> the parameter it stands for (Levant's ``L_root`` for ``L``):
    #: with that parameter held fixed, the name is not searched (:func:`sihd.tuning.get_space`)
    search_stands_for: ClassVar[dict] = {}
    #: searched name -> exponent k: the bounds of :attr:`search_space` and :attr:`bench_space` are declared
    #: for a period of 1 s and searched times ``h**k`` at period h (a cutoff in Hz: k = -1), so that the
    #: space covers the same filters in units of the sampling period at every h
    search_period_exponents: ClassVar[dict] = {}
    #: ``(seeds, bounds)`` for PyNumDiff's optimizer (:mod:`sihd.compat.pynumdiff`), or None
    pynumdiff_space: ClassVar[Any] = None
    #: whether ``sihd export-c`` can write the method's step in C
    c_export: ClassVar[bool] = False
    #: whether the benchmark ranks the method
    benchmarked: ClassVar[bool] = True
    #: whether the method is one of the semi-implicit homogeneous differentiators (SIHD-1, SIHD-2,
    #: SIHD-n), which the benchmark ranks as the package's own against the other methods
    semi_implicit_homogeneous: ClassVar[bool] = False
    #: number of estimates per sample: the signal and its first ``n_estimates - 1`` derivatives
    n_estimates: ClassVar[int] = 2
    #: the time the values given to :meth:`reset` refer to, in periods from the first sample
    #: processed: 0 (they estimate that sample) or -1 (the state one period before it)
    reset_at: ClassVar[int] = 0

    # ------------------------------------------------- optional hooks (None: not used)
    #: the C export's step written by hand, for a kernel step :mod:`sihd.kernels.c99` cannot emit:
    #: a method ``c_step(self, c)`` of the class, ``c`` a :class:`sihd.export_c.CTarget`, that returns
    #: ``(helpers, body)``: C text of helper functions (or ``""``) and the body of the step, which reads
    #: ``y`` and ``x1``, ``x2``, ... and declares and sets ``nx1``, ``nx2``, ...; None: the step is
    #: emitted from the kernel's step function
    c_step: ClassVar[Callable[..., tuple[str, str]] | None] = None
    #: the tuner's nested search: the name of a simpler method in :data:`sihd.METHODS` whose behaviour
    #: this one contains; the tuner tunes it too and, when this method scores more than 1 % above it,
    #: searches again from its optimum mapped by :attr:`from_nested`; None: no nested search
    tune_nested: ClassVar[str | None] = None
    #: with :attr:`tune_nested`: a classmethod ``from_nested(params, h)`` that maps the simpler
    #: method's tuned parameters (dict) at period ``h`` (s) to a point of this method's search space
    #: (dict of its coordinates; a coordinate left out starts at the middle of its bounds)
    from_nested: ClassVar[Callable[[dict, float], dict] | None] = None
    #: the tuner's first stage: searched name -> value held while a first, smaller search finds the
    #: others (a number, or ``"upper"``/``"lower"``: that end of its interval in the search space);
    #: the full search starts from a population that holds the first stage's best point; None: one stage
    tune_first: ClassVar[dict[str, Any] | None] = None
    #: whether the tuner runs candidates through the kernel's population loops: the SSE of a whole
    #: population in one parallel call (:func:`sihd.kernels.sse_population`), and among candidates
    #: within 1e-6 of the best score the one least sensitive to a 1-ulp change of a sample
    #: (:func:`sihd.tuning.sensitivity.prefer_insensitive`); False: each candidate is built (its
    #: constructor's checks included) and scored by :meth:`process`, as a method without a kernel is
    #: (only methods with a kernel read it)
    tune_by_kernel: ClassVar[bool] = True

    def __init__(self, h: float, *, nan_policy: str = "raise", init: str = "first", init_samples: int | None = None,
                 init_noise: float | None = None, band: float | None = None, **params: Any) -> None:
        self.h = check_real("h", h, POSITIVE)
        self.nan_policy = check_choice("nan_policy", nan_policy, NAN_POLICIES)
        if band is not None:
            band = check_real("band", band, Range(0.0, math.inf, hi_closed=False))
            if not self.supports_band:
                raise ValueError(f"band={band!r}: {type(self).__name__} does not take band= (the kernel schemes "
                                 "do, e.g. sihd.SIHD2)")
            if self.nan_policy != "predict":
                raise ValueError(f"band={band!r} needs nan_policy='predict' (a NaN sample is the one not sent), "
                                 f"got nan_policy={self.nan_policy!r}")
        self.band = band
        self.init = check_choice("init", init, INITS)
        if init_samples is not None:
            if self.init != "fit":
                raise ValueError(f"init_samples={init_samples!r} is not allowed with init={self.init!r}: "
                                 "init_samples is the length of the start-up fit of init='fit'")
            init_samples = check_int("init_samples", init_samples, 1)
        if init_noise is not None:
            if self.init != "fit":
                raise ValueError(f"init_noise={init_noise!r} is not allowed with init={self.init!r}: "
                                 "init_noise is the noise level that shrinks the start-up fit of init='fit'")
            init_noise = check_real("init_noise", init_noise, Range(0.0, math.inf, hi_closed=False))
        self.init_noise = init_noise
        unknown = sorted(set(params) - set(self.param_ranges))
        if unknown:
            raise TypeError(
                f"{type(self).__name__} got unknown parameter(s) {unknown}; "
                f"its parameters are h, nan_policy and {sorted(self.param_ranges)}"
            )
        values = {}
        for name, rng in self.param_ranges.items():
            if name in params:
                values[name] = check_param(name, params[name], rng)
            elif name in self.defaults:
                values[name] = self.defaults[name]
            else:
                raise TypeError(f"{type(self).__name__} requires parameter {name!r} ({name} {rng})")
        self._params = values
        self._fast = None  # the armed one-sample path of step(), see _arm
        self._live = None  # its state getter while armed
        self._state_array = None  # the state as stored; read it through _st, which disarms first
        self._setup()
        if self.init == "fit" and init_samples is None:
            init_samples = 10 * self.n_estimates
        self.init_samples = init_samples
        self.reset()

    # ------------------------------------------------------------------ hooks
    def _setup(self) -> None:
        """Precompute constants from ``self.h`` and ``self._params``."""

    def _init_state(self, y0: np.ndarray, x1, x2, *higher) -> np.ndarray:
        """Return the internal state (float64 array, first axis = channel).

        ``y0`` is the first sample row (m,); ``x1``, ``x2`` (and ``higher``,
        x3... for the methods that estimate more) are the values given to
        :meth:`reset` (None, a scalar or an (m,) array).
        """
        raise NotImplementedError

    def _run(self, y: np.ndarray, t: np.ndarray, t_prev: float):
        """Run a (n, m) block from ``self._st``; update it only on success.

        ``t`` is an empty array for regular sampling, else the (n,)
        timestamps; ``t_prev`` is the timestamp of the previous sample or NaN.
        Returns the estimates, shape (n, m, n_estimates), or the tuple of
        the n_estimates (n, m) arrays.
        """
        raise NotImplementedError

    def start_matrix(self) -> np.ndarray | None:
        """The state :meth:`reset` sets from given estimates, as a matrix, or None.

        ``M`` of shape (state width, :attr:`n_estimates`): the state is
        ``M @ (x1, x2, ...)``, the map the C export's ``init_at`` is emitted
        from. None (the default): the estimates as given, any internal state 0.
        """
        return None

    def _estimates(self, st: np.ndarray) -> np.ndarray:
        """The current estimates per channel, shape (m, n_estimates) (or a tuple of (m,) arrays)."""
        return st[:, : self.n_estimates].copy()

    @classmethod
    def kernel_for(cls, params):
        """The kernel record that runs the method with these parameters (:attr:`kernel` unless it depends on them)."""
        return cls.kernel

    @classmethod
    def from_search(cls, params: dict) -> dict:
        """The constructor's parameters of a tuner's candidate (its search coordinates, fixed values included).

        The identity for most methods; a method whose search space holds other
        coordinates than its parameters (:attr:`search_ranges`) maps them here.
        """
        return dict(params)

    def _python_step(self):
        """``(function, constants, width)``: the step as plain Python, or None (no one-sample path).

        ``function(constants, state, y)`` returns the new state, a tuple of
        ``width`` floats; it must compute exactly what :meth:`_run` computes
        for one regular, finite sample of a one-channel stream. The path
        :meth:`step` takes is :meth:`_specialized_step`, the same source
        specialized to the object.
        """
        return None

    # ---------------------------------------------------------- state access
    @property
    def _st(self):
        # the state array; while step() runs its one-sample path the state lives in
        # that path (Python floats), and reading it here first puts it back
        if self._live is not None:
            self._disarm()
        return self._state_array

    @_st.setter
    def _st(self, st):
        self._set_state(st)

    def _set_state(self, st: np.ndarray | None) -> None:
        self._disarm()
        self._state_array = st

    # ------------------------------------------------------------- interface
    @property
    def params(self) -> dict[str, Any]:
        """The parameters, ``h`` included, as keyword arguments of the class."""
        return {"h": self.h, **self._params}

    @property
    def start(self) -> dict[str, Any]:
        """How the stream starts, as keyword arguments of the class: ``{}`` from the first sample
        (``init="first"``), else ``{"init": "fit", "init_samples": k}`` (with ``"init_noise": sigma``
        when it was given)."""
        if self.init == "first":
            return {}
        noise = {} if self.init_noise is None else {"init_noise": self.init_noise}
        return {"init": self.init, "init_samples": self.init_samples, **noise}

    @property
    def channels(self) -> int | None:
        """Number of channels of the stream, or None before the first sample."""
        st = self._st
        return None if st is None else st.shape[0]

    def reset(self, x1=None, x2=None, **higher) -> None:
        """Restore the initial state.

        Parameters
        ----------
        x1, x2 : float or array_like of shape (m,), optional
            Initial estimates of the signal and of its derivative. By default
            x1 is the first sample processed and x2 is 0 (with ``init="fit"``:
            the start-up fit, which values given here replace).
        **higher
            ``x3=...``, ``x4=...``: initial higher derivatives, for the
            methods that estimate them (default 0).
        """
        names = [f"x{q}" for q in range(3, self.n_estimates + 1)]
        unknown = sorted(set(higher) - set(names))
        if unknown:
            raise TypeError(f"reset() got unknown argument(s) {unknown}: {type(self).__name__} estimates "
                            f"x1..x{self.n_estimates}")
        given = []
        for name, v in (("x1", x1), ("x2", x2), *((n, higher.get(n)) for n in names)):
            a = None if v is None else as_real_values(name, v)
            given.append(None if a is None else (float(a) if a.ndim == 0 else a))
        self._pending = tuple(given)
        # the start-up fit's samples so far: (row, time or None) pairs, None once it is over
        self._fit_buf = [] if self.init == "fit" and all(v is None for v in given) else None
        self._set_state(None)
        self._t_last = math.nan  # timestamp of the last sample, if known
        self._h_last = self.h  # period of the last step
        self._sent = None  # with band: the last finite sample of each channel, (m,)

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

        A ``pandas.Series`` (one channel) or ``DataFrame`` (one channel per
        column) is accepted too; its ``DatetimeIndex`` (or its one datetime
        column, or a ``t`` of datetimes) gives the timestamps, in seconds
        after the first one the stream received. Timestamps whose steps are
        within 1e-3 (relative) of their median are regular sampling: the
        median step must then agree with ``h`` within that tolerance
        (ValueError otherwise) and every step uses ``h``.

        Returns
        -------
        Estimate
            ``x`` of shape (n, K) (or (n, m, K)), with ``x1``, ``x2``, ...
            views: after sample ``y[k]`` has been used, x1[k] estimates the
            signal and x2[k] its derivative (unit of y per second).

        Notes
        -----
        Processing consecutive blocks gives the same result, bit for bit, as
        processing their concatenation.
        """
        if _frames.is_pandas(y) or _frames.is_datetime(t):
            y, t = self._plain_input(y, t)
        y2, one_d = as_signal(y)
        if t is None:
            tt = NO_TIMES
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
        if self._fit_buf is not None:
            x = self._fit_start(y2, tt)
            return Estimate(x[:, 0, :] if one_d else x)
        if self._state_array is not None:
            return self._process_rows(y2, tt, one_d)
        try:
            return self._process_rows(y2, tt, one_d)
        except BaseException:
            # the stream's first block failed: it has not started (the state made from its first row,
            # and the clock, are undone)
            self._set_state(None)
            self._sent = None
            self._t_last = math.nan
            self._h_last = self.h
            raise

    def _process_rows(self, y2: np.ndarray, tt: np.ndarray, one_d: bool) -> Estimate:
        """:meth:`process` of a checked block once the start-up fit is over (or without one)."""
        k0, late = 0, ()
        if self._st is None and self.nan_policy == "predict" and self._pending[0] is None \
                and np.isnan(y2[0]).any():
            started = self._start_at_first_sample(y2)
            if started is None:  # no sample yet: no state, no estimate
                x = np.full((y2.shape[0], y2.shape[1], self.n_estimates), np.nan)
                return Estimate(x[:, 0, :] if one_d else x)
            k0, late = started
        else:
            self._ensure_state(y2)
        if not (k0 or late):
            x = self._block(y2, tt)
            return Estimate(x[:, 0, :] if one_d else x)
        n = y2.shape[0]
        x = self._block(y2[k0:], tt[k0:] if tt.shape[0] else tt)
        full = np.full((n, x.shape[1], x.shape[2]), np.nan)
        full[k0:] = x
        for j, kj in late:  # a channel that starts later: its own stream from its first sample
            full[:kj, j, :] = np.nan
            full[kj:, j, :], self._st[j] = self._channel_from(j, y2[kj:, j], tt[kj:] if tt.shape[0] else None)
        return Estimate(full[:, 0, :] if one_d else full)

    def _sent_rows(self, y2: np.ndarray) -> np.ndarray:
        """(n, m): the last finite sample of each channel at or before each row of the block ``y2``.

        Before the first finite sample of the block, the last one of the
        stream so far (:attr:`_sent`, set when the stream starts: its first
        sample, or the x1 given to :meth:`reset`). The method that runs the
        block keeps the last row as :attr:`_sent` once the block succeeded.
        """
        n, m = y2.shape
        rows = np.where(np.isfinite(y2), np.arange(n)[:, None], -1)
        np.maximum.accumulate(rows, axis=0, out=rows)
        return np.where(rows >= 0, y2[np.maximum(rows, 0), np.arange(m)], self._sent[np.newaxis, :])

    def _block(self, y2: np.ndarray, tt: np.ndarray) -> np.ndarray:
        """Run a checked (n, m) block from the current state and advance the clock; (n, m, K) estimates."""
        x = self._run(y2, tt, self._t_last)
        if isinstance(x, tuple):
            x = np.stack(x, axis=-1)
        self._advance(tt, y2.shape[0])
        return x

    def _advance(self, tt: np.ndarray, n: int) -> None:
        """The clock after ``n`` samples with timestamps ``tt`` (empty: regular sampling)."""
        if tt.shape[0]:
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
                self._t_last += n * self.h


    def _plain_input(self, y, t):
        """pandas input and datetimes as arrays of samples and of seconds (:mod:`sihd._frames`)."""
        if _frames.is_pandas(y):
            y, t, _ = _frames.split(y, t)
        if _frames.is_datetime(t):
            sec, self._t_origin = _frames.seconds_since(t, getattr(self, "_t_origin", None))
            _, t, _ = _frames.time_plan(sec, self.h, self.supports_irregular, strict=True)
        return y, t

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
        tuple of K floats, or of (m,) arrays for a multi-channel stream
            ``(x1, x2, ...)``: the same values, bit for bit, as
            :meth:`process` would give.

        Notes
        -----
        For a one-channel stream without timestamps the kernel schemes run
        their step's own source as plain Python (:mod:`sihd.kernels.python`),
        which is faster than calling compiled code for one sample and gives
        the same bits: the source captured when the kernel was defined and
        checked against the code numba compiled. A kernel without such a
        source goes through :meth:`process` (the same values, slower), and a
        warning of the logger ``sihd.kernels`` says so once.
        """
        fast = self._fast
        if fast is not None and t is None and type(y) is float:
            return fast(y)
        if t is None and type(y) is float:
            if (self._state_array is None and self._fit_buf is None and y - y == 0.0
                    and self._python_step() is not None):
                # the stream's first sample: its state is made here, as process() makes it, so that
                # the one-sample path runs the first step too (nothing compiled for a stream of step())
                self._ensure_state(np.array([[y]]))
            if self._arm():
                return self._fast(y)
        if np.ndim(y) == 0:
            est = self.process(np.reshape(np.asarray(y), (1,)), None if t is None else [t])
            return tuple(float(v) for v in est.x[0])
        est = self.process(np.asarray(y)[np.newaxis, :], None if t is None else [t])
        return tuple(est.x[0, :, q] for q in range(est.x.shape[-1]))

    @property
    def state(self) -> dict:
        """Everything needed to resume the stream exactly (JSON-serialisable).

        Rebuild the object with :meth:`from_state` (or :func:`sihd.from_state`).
        """
        st = self._st
        pending = [None if v is None else np.asarray(v, dtype=np.float64).tolist() for v in self._pending]
        start = self.start  # the keys of the default start are left out: its state is unchanged
        if start:
            start["start_up"] = None if self._fit_buf is None else [[np.asarray(r).tolist(), t]
                                                                    for r, t in self._fit_buf]
        return {
            "method": self.method,
            "params": _jsonable(self.params),
            "nan_policy": self.nan_policy,
            "internal": None if st is None else st.tolist(),
            "t_last": None if math.isnan(self._t_last) else self._t_last,
            "h_last": self._h_last,
            "pending": pending,
            **start,
            **({} if self.band is None else
               {"band": self.band, "sent": None if self._sent is None else self._sent.tolist()}),
        }

    @classmethod
    def from_state(cls, state: dict) -> "Differentiator":
        """Build a differentiator that continues exactly from ``state``."""
        if not isinstance(state, dict) or "params" not in state:
            raise TypeError("state must be a dict as returned by the .state property")
        if state.get("method", cls.method) != cls.method:
            raise ValueError(f"state is for method {state.get('method')!r}, not {cls.method!r}")
        start = {"init": state["init"], "init_samples": state.get("init_samples"),
                 "init_noise": state.get("init_noise")} if "init" in state else {}
        band = {"band": state["band"]} if state.get("band") is not None else {}
        obj = cls(nan_policy=state.get("nan_policy", "raise"), **start, **band, **state["params"])
        pending = list(state.get("pending") or ())
        names = ["x1", "x2"] + [f"x{q}" for q in range(3, obj.n_estimates + 1)]
        obj.reset(**{n: v for n, v in zip(names, pending) if v is not None})
        if obj._fit_buf is not None and state.get("start_up", []) is None:
            obj._fit_buf = None  # the start-up fit was over
        elif obj._fit_buf is not None:
            try:
                obj._fit_buf = [(np.array(r, dtype=np.float64), None if t is None else float(t))
                                for r, t in state["start_up"]]
            except (TypeError, ValueError) as exc:
                raise ValueError(f"state['start_up'] must be a list of [samples, time or None] pairs: {exc}") from None
        if state.get("internal") is not None:
            try:
                st = np.array(state["internal"], dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"state['internal'] must be a finite (channels, width) array: {exc}") from None
            if st.ndim != 2 or st.shape[0] < 1 or not np.all(np.isfinite(st)):
                raise ValueError(f"state['internal'] must be a non-empty finite (channels, width) array, "
                                 f"got shape {st.shape}")
            # the width a stream of this object has: the kernels index it without checks
            want = obj._init_state(np.zeros(st.shape[0]), *((None,) * obj.n_estimates)).shape
            if st.shape != want:
                raise ValueError(f"state['internal'] has shape {st.shape}; {cls.__name__} with these "
                                 f"parameters keeps a state of shape {want} for {st.shape[0]} channel(s)")
            obj._set_state(np.ascontiguousarray(st))
        if state.get("t_last") is not None:
            obj._t_last = check_real("state['t_last']", state["t_last"], Range())
        if state.get("h_last") is not None:
            obj._h_last = check_real("state['h_last']", state["h_last"], POSITIVE)
        if obj.band is not None and obj._st is not None:
            try:
                sent = np.asarray(state.get("sent"), dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"state['sent'] must hold the last sample sent of each channel: {exc}") from None
            if sent.shape != (obj._st.shape[0],) or not np.all(np.isfinite(sent)):
                raise ValueError(f"state['sent'] must hold one finite sample per channel of state['internal'] "
                                 f"({obj._st.shape[0]}), got {state.get('sent')!r}")
            obj._sent = sent
        return obj

    @property
    def estimate(self) -> tuple:
        """The current ``(x1, x2, ...)``: floats for one channel, (m,) arrays otherwise."""
        st = self._st
        if st is None:
            raise RuntimeError("no sample has been processed yet")
        x = self._estimates(st)
        if isinstance(x, tuple):
            x = np.stack(x, axis=-1)
        if x.shape[0] == 1:
            return tuple(float(v) for v in x[0])
        return tuple(x[:, q] for q in range(x.shape[1]))

    def __repr__(self) -> str:
        band = {} if self.band is None else {"nan_policy": self.nan_policy, "band": self.band}
        args = ", ".join(f"{k}={v!r}" for k, v in {**self.params, **self.start, **band}.items())
        return f"{type(self).__name__}({args})"


def _jsonable(params: dict) -> dict:
    """Parameters as JSON values (tuples of numbers as lists)."""
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in params.items()}

