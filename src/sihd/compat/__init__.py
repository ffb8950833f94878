"""Adapters to other numerical-differentiation ecosystems.

Both run every method of :data:`sihd.METHODS` (a method registered later
included):

- :mod:`sihd.compat.pynumdiff`: PyNumDiff-style functions
  ``method(x, dt, **params) -> (x_hat, dxdt_hat)``, usable with
  ``pynumdiff.optimize`` for the methods that declare a PyNumDiff search
  space (``SEARCH_SPACES``).
- :mod:`sihd.compat.derivative`: a differentiation object for PySINDy
  (``__call__(x, t)``, ``smoothed_x_``) and the ``derivative`` package
  (``d``/``x`` methods, kind ``"sihd"`` for ``derivative.dxdt``).

Their default (``causal=False``) is the zero-phase estimate of a whole
record, for offline fits; ``causal=True`` gives the online estimates, each
from the samples and times up to its own, and needs the method's
parameters.

Neither PyNumDiff nor ``derivative`` is needed to import these modules; the
registration helpers import them on demand.
"""

__all__ = ["pynumdiff", "derivative"]
