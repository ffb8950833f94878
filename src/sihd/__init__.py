"""sihd: online, causal differentiation of noisy sampled signals.

The semi-implicit homogeneous Euler differentiators (SIHD-1, SIHD-2) of
Michel, Ghanes, Plestan, Aoustin and Barbot (IEEE CDC 2021), their explicit
and implicit relatives, and the baselines they are compared with.

>>> import numpy as np, sihd
>>> d = sihd.SIHD2(h=1e-3, alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)
>>> x1, x2 = d.step(0.0)
>>> est = d.process(np.sin(np.arange(1, 100) * 1e-3))
>>> est.x2.shape
(99,)
"""

from .base import Differentiator, Estimate
from .methods import differentiate, from_state, get_method, make, register, _REGISTRY
from .schemes import (
    SIHD1,
    SIHD2,
    ExplicitHomogeneous,
    ExplicitLevant,
    HighGain,
    ImplicitHomogeneous,
    ImplicitLevant,
)

__version__ = "0.1.0"

#: names accepted by :func:`differentiate` and :func:`make`
METHODS = tuple(_REGISTRY)

__all__ = [
    "Differentiator", "Estimate", "differentiate", "from_state", "get_method", "make", "register",
    "SIHD1", "SIHD2", "ExplicitHomogeneous", "ExplicitLevant", "HighGain", "ImplicitHomogeneous",
    "ImplicitLevant", "METHODS", "__version__",
]
