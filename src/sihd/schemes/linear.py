"""The linear observer that SIHD-2 is inside its sliding domain, as a method of its own."""

from __future__ import annotations

from ..kernels.linear import LINEAR_OBSERVER
from .._validation import THETA
from ..space import THETA_MAX, Param, SearchSpace
from ._kernel import KernelScheme

__all__ = ["LinearObserver"]


class LinearObserver(KernelScheme):
    """Second-order linear observer: SIHD-2 inside both thresholds of its projectors.

    With ``e = y(k) - x1``::

        x2 <- x2 + (1-theta2)*e/h
        x1 <- y(k) - theta1*e + h*x2_new

    SIHD-2 (35)-(37) runs exactly this while ``|e|`` stays below both
    thresholds (the set SD and N2 unsaturated, docs/core.md): bit for bit the
    same operations. It is a linear tracker with two gains, like the
    alpha-beta filter; comparing it with SIHD-2 on a record shows what the
    homogeneous corrections outside SD change. x1 is the estimate of the next
    sample; theta1 = theta2 = 0 is the backward difference.

    The error of the noise-free estimate of a signal with constant slope
    obeys a linear recursion whose matrix has trace ``theta1 + theta2`` and
    determinant ``theta1``: stable for every theta in [0, 1).

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    theta1, theta2 : float
        Relaxations of the x1 and x2 corrections, in [0, 1). Default 0.5.
    nan_policy : {"raise", "predict"}
        See :class:`sihd.base.Differentiator`.

    See Also
    --------
    SIHD2 : the same inside SD, homogeneous corrections outside.

    Examples
    --------
    >>> import numpy as np, sihd
    >>> d = sihd.LinearObserver(h=0.5, theta1=0.0, theta2=0.0)   # the backward difference
    >>> d.process(np.array([1.0, 2.0, 4.0])).x2
    array([0., 2., 4.])
    """

    method = "linear_observer"
    label = "linear observer"
    kernel = LINEAR_OBSERVER
    kernel_params = ("theta1", "theta2")
    const_names = ("h", "k2", "theta1")
    param_ranges = {"theta1": THETA, "theta2": THETA}
    defaults = {"theta1": 0.5, "theta2": 0.5}
    search_space = SearchSpace((Param("theta1", 0.0, THETA_MAX), Param("theta2", 0.0, THETA_MAX)))
    pynumdiff_space = ({"theta1": [0.5, 0.9, 0.99], "theta2": [0.5, 0.9, 0.99]},
                       {"theta1": (0.0, 0.999999), "theta2": (0.0, 0.999999)})
    c_export = True

