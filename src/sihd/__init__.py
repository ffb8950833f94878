"""sihd: online, causal differentiation of noisy sampled signals.

The semi-implicit homogeneous Euler differentiators (SIHD-1, SIHD-2) of
Michel, Ghanes, Plestan, Aoustin and Barbot (IEEE CDC 2021), their explicit
and implicit relatives, and the baselines they are compared with.

The reading of the paper that the code implements (its typos fixed) is in
docs/core.md; the docstrings give the paper's equation numbers.

>>> import numpy as np, sihd
>>> d = sihd.SIHD2(h=1e-3, alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)
>>> x1, x2 = d.step(0.0)
>>> est = d.process(np.sin(np.arange(1, 100) * 1e-3))
>>> est.x2.shape
(99,)
"""

from .base import Differentiator, Estimate
from .methods import RegistryNames, differentiate, from_state, get_method, make, register
from .schemes import (
    SIHD1,
    SIHD2,
    ExplicitHomogeneous,
    ExplicitLevant,
    HighGain,
    ImplicitHomogeneous,
    ImplicitLevant,
    Levant,
    LevantFiltering,
    LinearObserver,
    SIHDN,
)

__version__ = "0.9.0"

#: names accepted by :func:`differentiate` and :func:`make`, in registration order: a live view of
#: the registry (a tuple of names read on each access), so a class given to :func:`register` is in it
METHODS = RegistryNames()

#: attributes imported on first use, to keep ``import sihd`` light
_LAZY = {
    "tune": ("sihd.tuning", "tune"),
    "differentiate_many": ("sihd.batch", "differentiate_many"),
    "load_params": ("sihd.params_io", "load_params"),
    "theory": ("sihd.theory", None),
    "metrics": ("sihd.metrics", None),
}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        modname, attr = _LAZY[name]
        mod = importlib.import_module(modname)
        value = mod if attr is None else getattr(mod, attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'sihd' has no attribute {name!r}")


__all__ = [
    "Differentiator", "Estimate", "differentiate", "from_state", "get_method", "make", "register",
    "SIHD1", "SIHD2", "ExplicitHomogeneous", "ExplicitLevant", "HighGain", "ImplicitHomogeneous",
    "ImplicitLevant", "Levant", "LevantFiltering", "LinearObserver", "SIHDN", "METHODS", "tune", "differentiate_many", "load_params", "theory", "metrics", "__version__",
]
