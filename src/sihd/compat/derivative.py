"""A differentiation object for PySINDy and the ``derivative`` package.

:class:`SIHDDifferentiation` runs one of :data:`sihd.METHODS` over the time
axis of ``x``:

- PySINDy protocol: ``diff(x, t)`` with ``x`` of shape (n,) or
  (n, n_features) and ``t`` an (n,) array of times or a scalar period; it
  returns dx/dt shaped like ``x`` and sets ``smoothed_x_`` (the estimate x1).
  Pass it as ``pysindy.SINDy(differentiation_method=SIHDDifferentiation(...))``.
- ``derivative`` protocol: ``d(X, t, axis=1)`` and ``x(X, t, axis=1)``;
  :func:`register` adds the kind ``"sihd"`` so that
  ``derivative.dxdt(x, t, kind="sihd", method="sihd2", alpha=...)`` works.

The estimates are causal (online): unlike the smoothers of those packages, the
derivative at sample k only uses samples 0..k, so it lags. Irregular times are
supported by the schemes (each step uses its own period).
"""

from __future__ import annotations

import numpy as np

from ..methods import get_method, make

__all__ = ["SIHDDifferentiation", "register"]


class SIHDDifferentiation:
    """Differentiate along the time axis with a sihd method.

    Parameters
    ----------
    method : str
        A name of :data:`sihd.METHODS`, default ``"sihd2"``.
    **params
        The method's parameters (``alpha``, ``mu``, ``theta1``...), without ``h``.

    Attributes
    ----------
    smoothed_x_ : ndarray
        The estimate x1 from the last call, shaped like its ``x``.
    """

    def __init__(self, method: str = "sihd2", **params):
        get_method(method)  # ValueError for an unknown method
        if "h" in params:
            raise TypeError("do not pass h: the period comes from t")
        self.method = method
        self.params = dict(params)
        self.smoothed_x_ = None

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"SIHDDifferentiation(method={self.method!r}{', ' if args else ''}{args})"

    # -------------------------------------------------------------- PySINDy
    def __call__(self, x, t=1.0):
        """dx/dt along axis 0 of ``x`` (n,) or (n, m); ``t`` times (n,) or a period."""
        a = np.asarray(x, dtype=np.float64)
        if a.ndim not in (1, 2):
            raise ValueError(f"x must have shape (n,) or (n, n_features), got {a.shape}")
        n = a.shape[0]
        if n < 1:
            raise ValueError("x has no samples")
        if np.ndim(t) == 0:
            h = float(t)
            times = None
        else:
            times = np.asarray(t, dtype=np.float64)
            if times.shape != (n,):
                raise ValueError(f"t must be a period or have shape ({n},), got shape {times.shape}")
            if n < 2:
                raise ValueError("one time stamp gives no period; pass t as a scalar period")
            dt = np.diff(times)
            if not np.all(dt > 0):
                raise ValueError("t must be strictly increasing")
            h = float(np.median(dt))
            short = float(f"{h:.12g}")  # times k*h rounded in storage: recover h itself
            if abs(short - h) <= 1e-9 * h:
                h = short
            if np.allclose(dt, h, rtol=1e-9, atol=0.0):
                times = None  # regular: use the nominal period exactly
        d = make(self.method, h, **self.params)
        est = d.process(a, times)
        self.smoothed_x_ = est.x1
        return est.x2

    def _differentiate(self, x, t):  # PySINDy's BaseDifferentiation hook name
        return self(x, t)

    # ----------------------------------------------------------- derivative
    def d(self, X, t, axis=1):
        """dX/dt along ``axis`` (the ``derivative`` package's convention: default axis 1)."""
        a = np.moveaxis(np.asarray(X, dtype=np.float64), axis, 0) if np.ndim(X) > 1 else np.asarray(X, float)
        shape = a.shape
        out = self(a.reshape(shape[0], -1) if a.ndim > 1 else a, t)
        self._last_x = self.smoothed_x_
        if a.ndim > 1:
            out = np.moveaxis(out.reshape(shape), 0, axis)
            self._last_x = np.moveaxis(self.smoothed_x_.reshape(shape), 0, axis)
        return out

    def x(self, X, t, axis=1):
        """The smoothed signal (estimate x1) along ``axis``."""
        self.d(X, t, axis)
        return self._last_x

    def compute(self, t, x, i):
        """``(dx/dt)[i]`` (computes the whole causal pass; prefer :meth:`d`)."""
        return float(self(x, t)[i])

    def compute_for(self, t, x, indices):
        dx = self(x, t)
        for i in indices:
            yield float(dx[i])

    def compute_x(self, t, x, i):
        self(x, t)
        return float(self.smoothed_x_[i])

    def compute_x_for(self, t, x, indices):
        self(x, t)
        for i in indices:
            yield float(self.smoothed_x_[i])


def register(name: str = "sihd") -> type:
    """Register the kind ``name`` with the ``derivative`` package (ImportError if absent).

    Returns the registered class, a subclass of both ``derivative.Derivative``
    and :class:`SIHDDifferentiation`.
    """
    import derivative as _dv
    from derivative.differentiation import Derivative, register as _register

    cls = type("SIHDDerivative", (SIHDDifferentiation, Derivative), {"__module__": __name__})
    _register(name)(cls)
    _ = _dv
    return cls
