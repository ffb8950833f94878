"""Theorem 2 of the paper (SIHD-2): the sets SD'_1, SD'_2 of its dead-beat regime."""

from __future__ import annotations

from .._validation import POSITIVE, check_real
from .theorem1 import Bounds

__all__ = ["theorem2_bounds"]


def theorem2_bounds(h, p_M):
    """Theorem 2 (SIHD-2, theta = 0): ``SD'_1 = {|e1| <= h^2*p_M}``, ``SD'_2 = {|e2| <= h*p_M}``.

    On the linear regime of SIHD-2 (e1 in SD, N2 unsaturated) the step is
    dead-beat: e2 = h*p(k+1) and e1 = h^2*p(k+1) exactly (the end of the
    proof of Theorem 2), so the bounds are attained by a constant p = +-p_M.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    p_M : float
        |p| <= p_M, unit/s^2.

    Returns
    -------
    Bounds

    Examples
    --------
    >>> b = theorem2_bounds(0.01, 3.0)
    >>> round(b.e1, 12), round(b.e2, 12)
    (0.0003, 0.03)
    """
    h = check_real("h", h, POSITIVE)
    p_M = check_real("p_M", p_M, POSITIVE)
    return Bounds(h * h * p_M, h * p_M, "Theorem 2", "printed")

