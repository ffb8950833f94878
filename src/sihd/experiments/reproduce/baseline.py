"""The paper's baseline: a first-order Butterworth high-pass used as a differentiator.

Section VI compares SIHD-1/2 with "a discrete first order high pass
filtering" designed by Matlab's ``butter`` at a cutoff of 100 Hz. A
first-order high-pass ``H(s) = s / (s + wc)`` times ``wc = 2 pi fc`` is
``s wc / (s + wc)``: a derivative followed by a first-order low-pass at fc,
so its output times ``2 pi fc`` estimates the derivative (docs/core.md, the
reading of the paper).
``scipy.signal.butter`` uses the same bilinear design as Matlab's.

The filter itself is the method :class:`sihd.baselines.ButterworthHighpass`;
this module holds the experiment's use of it (the paper's cutoff, a start at
rest as Matlab's ``filter``), beside the experiment rather than among the
signals, so that the data layer does not import the methods.
"""

from __future__ import annotations

import numpy as np

from ...baselines import ButterworthHighpass

__all__ = ["butterworth_coefficients", "butterworth_derivative", "CUTOFF_DEFAULT"]

CUTOFF_DEFAULT = 100.0  # Hz, as in the paper


def butterworth_coefficients(h: float, cutoff: float = CUTOFF_DEFAULT) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients ``(b, a)`` of the first-order digital Butterworth high-pass.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    cutoff : float
        Cutoff frequency in Hz, below the Nyquist frequency 1/(2h).

    Returns
    -------
    b, a : ndarray, shape (2,)
        The filter of :class:`sihd.baselines.ButterworthHighpass`, the design
        of :func:`scipy.signal.butter` at the normalized cutoff ``2*cutoff*h``.
    """
    d = ButterworthHighpass(h=h, cutoff=cutoff)
    return d.coefficients


def butterworth_derivative(y, h: float, cutoff: float = CUTOFF_DEFAULT) -> np.ndarray:
    """Derivative estimate of the paper's baseline: high-pass output times ``2 pi cutoff``.

    Applied causally from a zero initial state, as Matlab's ``filter``: this is
    :class:`sihd.baselines.ButterworthHighpass` started at rest
    (``reset(x1=0, x2=0)``), along the first axis.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, r)
        Samples (unit U) at period ``h``.
    h : float
        Sampling period in seconds.
    cutoff : float
        Cutoff in Hz (default 100).

    Returns
    -------
    ndarray, shaped like ``y``
        Estimate of dy/dt in U/s.

    Examples
    --------
    >>> import numpy as np
    >>> h = 1e-4; t = np.arange(20000) * h
    >>> d = butterworth_derivative(2.0 * t, h)   # a ramp of slope 2
    >>> x = np.pi * 100 * h                        # on a ramp: slope * x / tan(x)
    >>> bool(np.isclose(d[-1], 2.0 * x / np.tan(x)))
    True
    """
    d = ButterworthHighpass(h=h, cutoff=cutoff)
    d.reset(x1=0.0, x2=0.0)
    return d.process(y).x2.copy()
