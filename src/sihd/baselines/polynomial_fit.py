"""Polynomial fits: the causal Savitzky-Golay differentiator.

The least-squares polynomial over a trailing window, evaluated (and
differentiated) at the newest sample: two FIR filters whose taps are designed
in :mod:`sihd.baselines.design` (:func:`~sihd.baselines.design.sg_end_taps`)
and run by the numba loop of :mod:`sihd.kernels.fir`.
"""

from __future__ import annotations

import numpy as np

from .._validation import Range, check_real
from ..kernels.fir import fir_pair
from ..space import Param, SearchSpace
from ._base import _RegularFilter
from .design import SG_GAIN_MAX, SG_MOMENT_TOL, sg_end_taps, sg_max_degree

__all__ = ["SavitzkyGolayCausal"]

class SavitzkyGolayCausal(_RegularFilter):
    """Causal Savitzky-Golay: polynomial fit over a trailing window, at its end.

    At each sample, the least-squares polynomial of degree ``polyorder``
    through the last ``window`` samples ``y(k-window+1), ..., y(k)`` is
    evaluated at the newest one: ``x1(k)`` is its value and ``x2(k)`` its
    slope (unit/s). Both are FIR filters (the taps of
    :func:`scipy.signal.savgol_coeffs` with ``pos=window-1``, computed here
    by a well-conditioned fit: abscissae scaled to [-1, 1], Legendre basis,
    QR, see :func:`sg_end_taps`), run by a numba kernel over a trailing
    buffer of the last ``window - 1`` samples (each output is summed in a
    fixed order, which :func:`scipy.signal.lfilter` does not guarantee
    across block boundaries for FIR filters). Polynomials up to degree
    ``polyorder`` are reproduced exactly, up to rounding (so a ramp has the
    exact slope, no lag); the price is a large noise gain at the window's
    end. Blocks give the same result, bit for bit, as the whole record.

    Before the first sample the window is filled with the ramp
    ``x1 + x2*(t - t0)`` (defaults: the first sample, slope 0).

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    window : int
        Window length in samples, 2 to 100001. Default 11.
    polyorder : int
        Polynomial degree, ``1 <= polyorder <= max_polyorder(window)``
        (which is ``< window``). Default 2.
    nan_policy : {"raise", "predict"}
        See the module's notes.

    Raises
    ------
    ValueError
        If ``polyorder`` exceeds :meth:`max_polyorder` of ``window``.

    Notes
    -----
    The derivative taps at the window's end grow quickly with the degree
    (their noise gain, the sum of their absolute values, measured per unit
    of the half window). Beyond a gain of 1e6 float64 rounding no longer
    gives an accurate fit, so such degrees are rejected:
    ``max_polyorder(window)`` is ``window - 1`` up to window 20, then

    ======  ===  ===  ===  ===  ====  ====  =====  ======
    window   30  101  201  501  1001  2001  10001  100001
    max      24   45   61   91   121   160    281     303
    ======  ===  ===  ===  ===  ====  ====  =====  ======

    Within the limit, polynomials of degree <= polyorder are reproduced to
    about 1e-10 (value and slope, relative to the signal's size).
    """

    method = "savitzky_golay_causal"
    label = "causal Savitzky-Golay"
    search_space = SearchSpace((Param("window", 3, 400, log=True, integer=True), Param("polyorder", 1, 4, integer=True)))
    param_ranges = {"window": Range(2, 100001, integer=True), "polyorder": Range(1, 100000, integer=True)}
    defaults = {"window": 11, "polyorder": 2}

    @staticmethod
    def max_polyorder(window) -> int:
        """The highest ``polyorder`` accepted with this ``window`` (see the class notes).

        Parameters
        ----------
        window : int
            Window length in samples, 2 to 100001.

        Returns
        -------
        int
            The largest degree whose end-point derivative taps, and those of
            every lower degree, have a noise gain of at most 1e6 (per unit of
            the half window); at most ``window - 1``.
        """
        w = check_real("window", window, SavitzkyGolayCausal.param_ranges["window"])
        return sg_max_degree(w, w - 1)

    def _setup(self):
        w = int(self._params["window"])
        p = int(self._params["polyorder"])
        if not p < w:
            raise ValueError(
                f"polyorder={p} is out of range: savitzky_golay_causal needs 1 <= polyorder < window={w}"
            )
        top = sg_max_degree(w, p)
        if top < p:
            raise ValueError(
                f"polyorder={p} is out of range for window={w}: savitzky_golay_causal needs "
                f"1 <= polyorder <= {top} at window={w} (a higher degree gives end-point derivative taps with "
                f"a noise gain above {SG_GAIN_MAX:g}, too large to fit accurately in float64; "
                "see SavitzkyGolayCausal.max_polyorder)"
            )
        self._w = w
        # b[i] multiplies y(k - i); b1 is the derivative per sample (the kernel divides by h)
        self._b0, self._b1, err = sg_end_taps(w, p)
        if not err <= SG_MOMENT_TOL:
            raise ValueError(
                f"window={w}, polyorder={p}: the least-squares taps reproduce polynomials of degree <= {p} only "
                f"to a relative error of {err:.3g} (> {SG_MOMENT_TOL:g}); use a lower polyorder"
            )

    def _width(self):
        return 2 + self._w - 1

    def _init_state(self, y0, x1, x2):
        c, v = self._ramp(y0, x1, x2)
        lags = np.arange(-(self._w - 1), 0, dtype=np.float64)  # the w-1 past samples, oldest first
        hist = c[:, None] + (v * self.h)[:, None] * lags[None, :]
        # polynomials of degree >= 1 are reproduced exactly: at n = -1 the estimates are the ramp's
        return np.concatenate([(c - v * self.h)[:, None], v[:, None], hist], axis=1)

    def _filter(self, y, st):
        n, m = y.shape
        x1 = np.empty((n, m))
        x2 = np.empty((n, m))
        new = st.copy()
        fir_pair(y, self._b0, self._b1, self.h, new, x1, x2)
        return x1, x2, new
