"""The schemes run by the numba loops of :mod:`sihd.kernels`, one class each.

==========================  ======================================================================
class (``method``)          what it is
==========================  ======================================================================
``SIHD2`` (sihd2)           semi-implicit homogeneous Euler differentiator, (35)-(37)
``SIHD1`` (sihd1)           the same with one projector, (17)-(20)
``ExplicitHomogeneous``     explicit Euler (14) of the homogeneous differentiator (12)
``ExplicitLevant``          (14) with alpha = 1/2, the explicit super-twisting differentiator
``HighGain``                (14) with alpha = 1, a linear high-gain observer
``ImplicitLevant``          implicit Euler super-twisting differentiator (reference [8])
``ImplicitHomogeneous``     fully implicit Euler scheme (15) at a general alpha
``LinearObserver``          the linear observer SIHD-2 is inside its sliding domain
``SIHDN`` (sihdn, sihd3..)  SIHD-n, order 2 to 8, every derivative out
``Levant`` (levant)         Levant's arbitrary-order differentiator (explicit Euler, Taylor terms)
``LevantFiltering``         Levant and Livne's filtering differentiator
==========================  ======================================================================
"""

from ._kernel import KernelScheme
from .levant import Levant, LevantFiltering
from .linear import LinearObserver
from .sihdn import SIHD_N_CLASSES, SIHDN
from .paper import (
    SCHEMES,
    SIHD1,
    SIHD2,
    ExplicitHomogeneous,
    ExplicitLevant,
    HighGain,
    ImplicitHomogeneous,
    ImplicitLevant,
)

__all__ = ["KernelScheme", "SIHD1", "SIHD2", "ExplicitHomogeneous", "ExplicitLevant", "HighGain",
           "ImplicitHomogeneous", "ImplicitLevant", "LinearObserver", "Levant", "LevantFiltering", "SIHDN", "SIHD_N_CLASSES", "SCHEMES"]
