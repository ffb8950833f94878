"""Adapters to other numerical-differentiation ecosystems.

- :mod:`sihd.compat.pynumdiff`: PyNumDiff-style functions
  ``method(x, dt, **params) -> (x_hat, dxdt_hat)`` usable with
  ``pynumdiff.optimize`` (search spaces in ``SEARCH_SPACES``).
- :mod:`sihd.compat.derivative`: a differentiation object for PySINDy
  (``__call__(x, t)``, ``smoothed_x_``) and the ``derivative`` package
  (``d``/``x`` methods, kind ``"sihd"`` for ``derivative.dxdt``).

Neither PyNumDiff nor ``derivative`` is needed to import these modules; the
registration helpers import them on demand.
"""

__all__ = ["pynumdiff", "derivative"]
