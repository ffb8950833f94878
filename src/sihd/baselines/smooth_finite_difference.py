"""Smoothing, then differentiating: the Butterworth filters.

The paper's baseline, a first-order Butterworth high-pass scaled by
``2*pi*fc`` (:class:`ButterworthHighpass`), and a Butterworth low-pass of any
order followed by a backward difference
(:class:`ButterworthLowpassDifference`). Both are designed by
:func:`scipy.signal.butter` (:func:`sihd.baselines.design.butterworth_design`)
and run by :func:`scipy.signal.lfilter` / :func:`scipy.signal.sosfilt`, their
state ``zi`` kept per channel.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import POSITIVE, Range
from ..space import Param, SearchSpace
from ._base import _RegularFilter
from .design import butterworth_design, check_steady_state, ramp_steady_state, sos_ramp_state

__all__ = ["ButterworthHighpass", "ButterworthLowpassDifference"]

_BIG = 1.7976931348623157e308
#: a cutoff searched in cycles per sample, i.e. in Hz at h = 1 s (search_period_exponents scales it by 1/h; 0.45 is
#: 0.9 times the Nyquist frequency, and sihd.tuning.get_space keeps it below CUTOFF_MAX/h)
_CUTOFF = Param("cutoff", 1e-4, 0.45, log=True)
_PER_PERIOD = {"cutoff": -1}


class ButterworthHighpass(_RegularFilter):
    """First-order Butterworth high-pass scaled by 2*pi*fc: the paper's baseline.

    Section VI compares SIHD with ``butter(1, fc, 'high')`` at fc = 100 Hz,
    its output scaled by ``2*pi*fc`` to read as a derivative: for
    frequencies well below fc, ``s/(s + wc) * wc ~ s``. The digital filter is
    :func:`scipy.signal.butter` (bilinear transform with prewarping, as
    Matlab's ``butter``) run by :func:`scipy.signal.lfilter`.

    Estimates: ``x2 = 2*pi*fc * HP(y)``; ``x1 = y - HP(y)``, which is the
    first-order Butterworth low-pass of y at the same cutoff (the two
    bilinear designs sum to 1), so that x2 is the derivative of x1's
    continuous-time prototype. On a ramp of slope v, x2 settles on
    ``v * (pi*fc*h) / tan(pi*fc*h)`` (the prewarped gain; 0.97 v at
    fc*h = 0.1), not exactly v.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    cutoff : float
        Cutoff frequency fc in Hz, ``1e-9 <= fc*h <= 0.5 - 1e-9`` (below
        the Nyquist frequency 1/(2h); nearer to 0 or to Nyquist the float64
        coefficients cannot realize the pole), and ``2*pi*fc`` finite.
        Default 100 (the paper).
    nan_policy : {"raise", "predict"}
        See the module's notes.
    """

    method = "butterworth_highpass"
    label = "Butterworth"
    search_space = SearchSpace((_CUTOFF,))
    search_period_exponents = _PER_PERIOD
    param_ranges = {"cutoff": POSITIVE}
    defaults = {"cutoff": 100.0}

    @property
    def coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """``(b, a)`` of the digital high-pass (:func:`scipy.signal.butter`, ``output="ba"``)."""
        return self._b.copy(), self._a.copy()

    def _setup(self):
        fc = self._params["cutoff"]
        self._b, self._a = butterworth_design(type(self).__name__, self.h, fc, 1, "high", "ba")
        self._wc = 2.0 * math.pi * fc
        if not math.isfinite(self._wc):
            raise ValueError(f"cutoff={fc!r} Hz is out of range: 2*pi*cutoff must be finite (cutoff <= "
                             f"{_BIG / (2.0 * math.pi):g} Hz)")
        check_steady_state(type(self).__name__, self.h, fc, lambda: ramp_steady_state(self._b, self._a, 1.0, 1.0))

    def _width(self):
        return 3

    def _init_state(self, y0, x1, x2):
        c, v = self._ramp(y0, x1, x2)
        zi, C, V = ramp_steady_state(self._b, self._a, c, v * self.h)
        # x1, x2 as they would be at the sample before the first one (n = -1)
        hp = C - V
        return np.stack([c - v * self.h - hp, self._wc * hp, zi[0]], axis=1)

    def _filter(self, y, st):
        from scipy.signal import lfilter

        hp, zf = lfilter(self._b, self._a, y, axis=0, zi=st[:, 2][np.newaxis, :])
        x1 = y - hp
        x2 = self._wc * hp
        new = np.stack([x1[-1], x2[-1], zf[0]], axis=1)
        return x1, x2, new


class ButterworthLowpassDifference(_RegularFilter):
    """Butterworth low-pass of chosen order, then a backward difference.

    ``x1 = LP(y)``, the Butterworth low-pass of order ``order`` and cutoff
    ``cutoff`` (:func:`scipy.signal.butter`, run as second-order sections by
    :func:`scipy.signal.sosfilt`, each section's numerator scaled to unit
    DC gain so that internal signals keep the size of y);
    ``x2(k) = (x1(k) - x1(k-1)) / h``. The
    derivative is delayed by the filter's group delay (about
    ``0.225*order/cutoff`` s at low frequency for small orders) plus h/2.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    order : int
        Filter order, 1 to 8. Default 2.
    cutoff : float
        Cutoff frequency in Hz, below the Nyquist frequency 1/(2h):
        ``m <= cutoff*h <= 0.5 - m`` with ``m = 1e-9`` for order 1 and
        ``1e-5`` for higher orders (nearer to 0 or to Nyquist the float64
        coefficients cannot realize the poles). Default 100.
    nan_policy : {"raise", "predict"}
        See the module's notes.
    """

    method = "butterworth_lowpass_difference"
    label = "Butterworth low-pass + difference"
    search_space = SearchSpace((Param("order", 1, 8, integer=True), _CUTOFF))
    search_period_exponents = _PER_PERIOD
    param_ranges = {"order": Range(1, 8, integer=True), "cutoff": POSITIVE}
    defaults = {"order": 2, "cutoff": 100.0}

    def _setup(self):
        fc = self._params["cutoff"]
        sos = butterworth_design(type(self).__name__, self.h, fc, int(self._params["order"]), "low", "sos")
        # unit DC gain in every section (scipy puts the whole gain, about (pi*cutoff*h)**order, in the
        # first one): internal signals stay of the size of y, which keeps tiny signals out of the
        # subnormal range, and the DC gain is 1 to rounding whatever the coefficients' rounding
        for sec in sos:
            sec[:3] *= math.fsum(sec[3:]) / math.fsum(sec[:3])
        self._sos = sos
        self._nsec = self._sos.shape[0]
        check_steady_state(type(self).__name__, self.h, fc, lambda: sos_ramp_state(self._sos, np.ones(1), np.ones(1)))

    def _width(self):
        return 2 + 2 * self._nsec

    def _init_state(self, y0, x1, x2):
        c, v = self._ramp(y0, x1, x2)
        zi, C, V = sos_ramp_state(self._sos, c, v * self.h)
        m = y0.shape[0]
        prev = C - V  # LP output at n = -1
        return np.concatenate([prev[:, None], (V / self.h)[:, None], zi.reshape(-1, m).T], axis=1)

    def _filter(self, y, st):
        from scipy.signal import sosfilt

        m = y.shape[1]
        zi = st[:, 2:].T.reshape(self._nsec, 2, m)
        x1, zf = sosfilt(self._sos, y, axis=0, zi=zi)
        x2 = np.empty_like(x1)
        x2[0] = (x1[0] - st[:, 0]) / self.h
        x2[1:] = (x1[1:] - x1[:-1]) / self.h
        new = np.concatenate([x1[-1][:, None], x2[-1][:, None], zf.reshape(-1, m).T], axis=1)
        return x1, x2, new
