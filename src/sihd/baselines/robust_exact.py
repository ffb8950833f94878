"""Optimal robust exact differentiation: the differentiator of Aldana-López, Seeber, Haimovich and Gómez-Gutiérrez.

A first-order differentiator for signals with ``|f''| <= L`` under noise of
unknown amplitude: it estimates the noise from the samples of a trailing
window, differentiates over the window that estimate calls for, and smooths
the result by a sliding-mode filter of bounded increments. Designed in
:mod:`sihd.baselines.design` (:func:`~sihd.baselines.design.ored_memory`,
:func:`~sihd.baselines.design.ored_error_bound`), run by the numba loop of
:mod:`sihd.kernels.ored`.
"""

from __future__ import annotations

import numpy as np

from .._validation import POSITIVE, Range
from ..kernels.ored import ored_filter
from ..space import Param, SearchSpace
from ._base import _RegularFilter
from .design import ored_memory

__all__ = ["OptimalRobustExact"]


class OptimalRobustExact(_RegularFilter):
    r"""Optimal robust exact differentiator with a Lipschitz output (IEEE TAC 2025, arXiv 2404.05863).

    For a signal whose second derivative is bounded by ``L``, measured with
    noise of amplitude at most ``N``, at sample ``k`` (``m(k-i)`` the sample
    ``i`` periods back, ``lmax`` the past samples held, at most the memory
    ``kbar``):

    .. math::

        \hat N_k = \max_{2 \le l \le l_{max},\ 1 \le i < l}
            \tfrac12\Big(\big|m_{k-i} - m_k + (m_k - m_{k-l})\tfrac{i}{l}\big| - \tfrac{L h^2}{2} i (l - i)\Big)^+

        w_k = \min\big(l_{max}, \lceil 2\sqrt{\hat N_k / L}/h \rceil\big) \quad (w_k = 1 \text{ if } \hat N_k = 0),
        \qquad d_k = \frac{m_k - m_{k - w_k}}{w_k h}

        x_2(k) = x_2(k-1) + \operatorname{sat}_{\gamma h}\big(d_k - x_2(k-1)\big), \qquad x_1(k) = m_k

    with ``kbar = ceil(sqrt(2 N/(L h^2)) + 1)`` and ``gamma = gamma_over_L * L``.
    ``N_hat`` is how far a sample lies from the chord across a window beyond
    what the curvature bound explains: with noise of amplitude at most ``N``
    it never exceeds ``N``, and without noise it is 0, so the estimate is the
    backward difference. ``x2`` (unit of y per second) is the filtered
    estimate, whose increments never exceed ``gamma h``; ``x1`` is the
    sample itself (this differentiator does not estimate the signal).

    Guarantees (Aldana-López et al., who show this worst-case error
    optimal): once the memory is full (from sample ``kbar`` on) the
    difference quotient ``d_k`` is within ``2 sqrt(2 N L) + L h / 2`` of
    ``f'(t_k)`` (:func:`sihd.baselines.design.ored_error_bound`; on the
    first samples, with few samples to estimate the noise from, it can be
    far off); without noise it is the backward difference, within
    ``L h / 2``, from the second sample on. The output ``x2`` keeps the
    same bound once it has caught up with the quotient (see
    ``gamma_over_L``). ``N`` only sets how far back
    the windows may reach (the estimate ``N_hat`` chooses them), so
    overestimating it does not loosen the bound: it costs memory and work,
    ``O(kbar**2)`` per sample.

    Relation to SIHD-n: both are exact without noise on the signals they are
    designed for (SIHD-2 on ramps once inside its domains, this one within
    ``L h / 2`` on every signal with ``|f''| <= L``), but this one is not a
    recursion on a state of a few values: it searches a window of past
    samples at every step, so it has no higher-order form here, no
    continuous-time state to reset or predict from, and no C export.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0. Regular sampling only.
    L : float
        Bound on ``|f''|``, unit of y per s^2, > 0. Default 1.
    N : float
        Bound on the noise amplitude, unit of y, >= 0; sets the memory
        ``kbar`` (at most 1000 samples, ValueError beyond). Default 0.1.
    gamma_over_L : float
        The output's Lipschitz constant ``gamma`` in units of ``L``, > 1: the
        output gains at least ``(gamma - L) h`` per sample on a difference
        quotient it lags, so it catches up from a start off by ``e`` within
        ``e / (gamma - L)`` seconds; a larger value follows faster changes of
        the estimate. Default 2.
    nan_policy : {"raise", "predict"}
        With ``"predict"`` a NaN sample is replaced by ``x1 + h*x2``.

    Attributes
    ----------
    memory : int
        ``kbar``, the number of past samples searched.

    See Also
    --------
    sihd.baselines.design.ored_memory, sihd.baselines.design.ored_error_bound
    sihd.Levant : Levant's sliding-mode differentiators, the robust exact differentiators this one improves on.

    Notes
    -----
    The tuner searches ``L`` over ``[1e-9, 10] / h^2``, ``N / L`` over
    ``[1e-3, 5e3] h^2`` (memories of at most 101 samples) and
    ``gamma_over_L`` over [1.01, 100], on log scales.

    The first sample of a stream gives the start's estimates (``reset``'s
    ``x1`` and ``x2``, by default the sample and 0); from the second on the
    differentiator uses only the samples received, never a guessed history.

    Examples
    --------
    >>> import numpy as np, sihd
    >>> h = 0.01
    >>> t = np.arange(400) * h
    >>> d = sihd.baselines.OptimalRobustExact(h=h, L=1.0, N=0.0)   # without noise, the output caught up after 1 s
    >>> err = d.process(np.sin(t)).x2 - np.cos(t)
    >>> bool(np.max(np.abs(err[t >= 1.0])) <= 1.0 * h / 2)
    True
    """

    method = "ored"
    label = "optimal robust exact (Aldana-López et al.)"
    param_ranges = {"L": POSITIVE, "N": Range(0.0, np.inf, hi_closed=False),
                    "gamma_over_L": Range(1.0, np.inf, lo_closed=False, hi_closed=False)}
    defaults = {"L": 1.0, "N": 0.1, "gamma_over_L": 2.0}
    #: the tuner searches L, ``N_over_L = N / L`` (s^2, see :meth:`from_search`) and gamma_over_L; L is
    #: declared per unit of h^-2 and N_over_L of h^2, so that the memory ``sqrt(2 N_over_L)/h + 1`` of a
    #: candidate is at most 101 samples at every h (the work per sample grows as its square)
    search_space = SearchSpace((Param("L", 1e-9, 1e1, log=True), Param("N_over_L", 1e-3, 5e3, log=True),
                                Param("gamma_over_L", 1.01, 100.0, log=True)))
    search_ranges = {"N_over_L": POSITIVE}
    search_stands_for = {"N_over_L": "N"}
    search_period_exponents = {"L": -2, "N_over_L": 2}

    @classmethod
    def from_search(cls, params: dict) -> dict:
        """Constructor parameters of a tuner's candidate: ``N = N_over_L * L`` (an N held fixed is kept)."""
        p = dict(params)
        ratio = p.pop("N_over_L", None)
        if "N" not in p and ratio is not None:
            p["N"] = float(ratio) * float(p.get("L", cls.defaults["L"]))
        return p

    def _setup(self):
        p = self._params
        self.memory = ored_memory(p["N"], p["L"], self.h)
        self._gstep = p["gamma_over_L"] * p["L"] * self.h

    def _width(self):
        return 3 + self.memory

    def _set_state(self, st):
        # the loop reads the count of past samples as an index: a restored state must hold a usable one
        if st is not None and st.ndim == 2 and st.shape[1] == self._width():
            cnt = st[:, 2]
            if not np.all((cnt >= 0) & (cnt <= self.memory) & (cnt == np.floor(cnt))):
                raise ValueError(f"state['internal'][:, 2], the number of past samples held, must be whole numbers "
                                 f"in [0, {self.memory}] (the memory), got {cnt.tolist()!r}")
        super()._set_state(st)

    def _init_state(self, y0, x1, x2):
        c, v = self._ramp(y0, x1, x2)
        st = np.zeros((y0.shape[0], self._width()))
        st[:, 0] = c
        st[:, 1] = v
        return st

    def _filter(self, y, st):
        n, m = y.shape
        x1 = np.empty((n, m))
        x2 = np.empty((n, m))
        new = st.copy()
        ored_filter(y, self._params["L"], self._gstep, self.memory, self.h, new, x1, x2)
        return x1, x2, new
