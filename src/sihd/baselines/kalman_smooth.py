"""Tracking filters: the alpha-beta(-gamma) filter and the steady-state Kalman filter.

Both hold a state (x, v, a) per channel and run the same kernel step
(:func:`sihd.kernels.trackers.step_alpha_beta_gamma`) through the generic
loops; the Kalman filter's gains are those of the stationary filter of a
constant-acceleration model (:func:`sihd.baselines.design.kalman_ca_gain`).
"""

from __future__ import annotations

import numpy as np

from .._validation import POSITIVE, Range
from ..kernels.trackers import ALPHA_BETA_GAMMA, H_MAX, H_MIN
from ..space import Param, SearchSpace
from ._base import _KernelBaseline
from .design import closed_loop, kalman_ca_unit_gain, scale_gain

__all__ = ["AlphaBeta", "KalmanCA"]

#: periods a tracking filter can use: h**2 and 1/h**2 then stay far from the float64 limits
_TRACKER_STEPS = Range(H_MIN, H_MAX)


class _Tracker(_KernelBaseline):
    """State (x, v, a) per channel, run by the kernel :data:`sihd.kernels.trackers.ALPHA_BETA_GAMMA`.

    The kernel's parameter vector is the gains ``(alpha, beta, gamma)`` of
    the alpha-beta-gamma filter; its constants ``h``, ``alpha``, ``beta/h``
    and ``2*gamma/h**2``.
    """

    kernel = ALPHA_BETA_GAMMA
    kernel_params = ("alpha", "beta", "gamma")
    const_names = ("h", "alpha", "beta_h", "gamma_h2")
    steps = _TRACKER_STEPS

    def _check_h(self):
        if not _TRACKER_STEPS.contains(self.h):
            raise ValueError(
                f"h={self.h!r} is out of range: {type(self).__name__} needs h {_TRACKER_STEPS} s "
                "(its recursion uses h**2 and 1/h**2, which must stay far from the float64 limits)"
            )

    c_export = True

    def _init_state(self, y0, x1, x2):
        c, v = self._ramp(y0, x1, x2)
        # state before the first sample, so that the prediction lands on x1
        return np.stack([c - v * self.h, v, np.zeros_like(c)], axis=1)

    def start_matrix(self) -> np.ndarray:
        """``(x1 - h*x2, x2, 0)``: the state one period before the first sample (:meth:`reset`)."""
        return np.array([[1.0, -self.h], [0.0, 1.0], [0.0, 0.0]])


class AlphaBeta(_Tracker):
    """Alpha-beta(-gamma) tracking filter.

    Predict with a constant-velocity (gamma = 0) or constant-acceleration
    model, then correct with the residual ``r = y(k) - x_pred``::

        x <- x_pred + alpha*r;   v <- v_pred + beta*r/h;   a <- a_pred + 2*gamma*r/h^2

    ``x1`` is the filtered position x, ``x2`` the velocity v. With gamma = 0
    the acceleration stays 0 (the alpha-beta filter). Irregular timestamps
    use ``h_k = t(k) - t(k-1)`` in the prediction and in the corrections.

    Parameters
    ----------
    h : float
        Sampling period in seconds, in [1e-150, 1e150] (the recursion uses
        ``h**2`` and ``1/h**2``). Irregular steps must lie in the same range.
    alpha : float
        Position gain, in (0, 2). Default 0.5.
    beta : float
        Velocity gain, in (0, 4). Default 0.1.
    gamma : float
        Acceleration gain, in [0, 4). Default 0 (alpha-beta filter).
    nan_policy : {"raise", "predict"}
        "predict": a NaN sample keeps the prediction (no correction).

    Raises
    ------
    ValueError
        If the gains make the filter unstable (a closed-loop eigenvalue of
        modulus >= 1 in float64; for gamma = 0 stability is ``0 < alpha``,
        ``0 < beta``, ``2*alpha + beta < 4``), if ``h`` is outside
        [1e-150, 1e150], or (from :meth:`process`) if an irregular step is.
    """

    method = "alpha_beta"
    label = "alpha-beta"
    search_space = SearchSpace((Param("alpha", 1e-4, 1.5, log=True), Param("beta", 1e-8, 1.0, log=True)), {"gamma": 0.0})
    param_ranges = {
        "alpha": Range(0.0, 2.0, lo_closed=False, hi_closed=False),
        "beta": Range(0.0, 4.0, lo_closed=False, hi_closed=False),
        "gamma": Range(0.0, 4.0, hi_closed=False),
    }
    defaults = {"alpha": 0.5, "beta": 0.1, "gamma": 0.0}

    def _setup(self):
        self._check_h()
        p = self._params
        A = closed_loop(p["alpha"], p["beta"], p["gamma"], 1.0)
        if p["gamma"] == 0.0:
            A = A[:2, :2]  # the acceleration is not estimated
        rho = float(np.max(np.abs(np.linalg.eigvals(A))))
        if not rho < 1.0:
            raise ValueError(
                f"alpha={p['alpha']!r}, beta={p['beta']!r}, gamma={p['gamma']!r} make the alpha-beta filter "
                f"unstable (closed-loop spectral radius {rho:.6g} >= 1 in float64, which also rejects gains so "
                "small that the radius rounds to 1); for gamma = 0 it needs 2*alpha + beta < 4"
            )
        super()._setup()


class KalmanCA(_Tracker):
    """Steady-state Kalman filter of a constant-acceleration (white-jerk) model.

    Model (see :func:`kalman_ca_gain`): state (x, v, a), jerk a white noise
    of spectral density ``q`` (unit^2/s^5), measurement noise variance ``r``
    (unit^2). The gain ``K`` is that of the stationary filter, from the
    discrete algebraic Riccati equation of the model rescaled to unit period,
    solved by doubling (:func:`kalman_ca_gain`);
    the recursion is ``x_pred = F x``, ``x = x_pred + K (y(k) - x_pred[0])``.
    ``x1`` is the filtered position, ``x2`` the filtered velocity. Only the
    ratio q/r matters; in fact the filter depends on ``q*h**5/r`` alone. The
    gain depends on h, so sampling must be regular
    (``supports_irregular = False``).

    Parameters
    ----------
    h : float
        Sampling period in seconds, in [1e-150, 1e150] (the recursion uses
        ``h**2`` and ``1/h**2``).
    q : float
        Jerk spectral density, > 0. Default 1.
    r : float
        Measurement noise variance, > 0. Default 1.
    nan_policy : {"raise", "predict"}
        "predict": a NaN sample keeps the prediction (no update).

    Raises
    ------
    ValueError
        If ``h`` is out of range, or if ``q*h**5/r < 1e-60``: the gain K0
        (about ``2*(q*h**5/r)**(1/6)``) is then below 2e-10, too small for
        the filter's corrections to survive float64 rounding (its time
        constant would exceed 5e9 samples). For ``q*h**5/r >= 1e30`` the
        gain is its limit for ``r -> 0`` (equal to float64 precision).
    """

    method = "kalman_ca"
    label = "Kalman (constant acceleration)"
    #: q*h**5/r is what the filter depends on: searched over [1e-24, 1e6] (gain K0 from about 2e-4, a time
    #: constant of 5e3 samples, to the r -> 0 limit), in the unit of the signal squared via r = 1
    search_space = SearchSpace((Param("q", 1e-24, 1e6, log=True),), {"r": 1.0})
    search_period_exponents = {"q": -5}
    supports_irregular = False
    param_ranges = {"q": POSITIVE, "r": POSITIVE}
    defaults = {"q": 1.0, "r": 1.0}

    @classmethod
    def kernel_rows(cls, params, npop: int, h: float | None = None) -> np.ndarray:
        """The alpha-beta-gamma gains ``(K0, K1*h, K2*h**2/2)`` of ``npop`` candidates, shape (npop, 3).

        ``params`` maps ``q`` and ``r`` to scalars or (npop,) arrays (the
        defaults fill the rest); the gains depend on the period ``h`` (s),
        which is therefore required. Each candidate's gain is solved in
        NumPy (:func:`~sihd.baselines.design.kalman_ca_unit_gain`, which
        raises ValueError for ``q*h**5/r < 1e-60``).
        """
        if h is None:
            raise TypeError("KalmanCA.kernel_rows needs the period h: the Kalman gains depend on q*h**5/r")
        full = {**cls.defaults, **cls.fixed, **params}
        q = np.broadcast_to(np.asarray(full["q"], dtype=np.float64), (npop,))
        r = np.broadcast_to(np.asarray(full["r"], dtype=np.float64), (npop,))
        P = np.empty((npop, 3))
        for i in range(npop):
            P[i] = _tracker_gains(kalman_ca_unit_gain(h, float(q[i]), float(r[i])))
        return P

    def _kernel_vector(self) -> np.ndarray:
        return np.array(_tracker_gains(self._unit_gain))

    def _setup(self):
        self._check_h()
        p = self._params
        self._unit_gain = kalman_ca_unit_gain(self.h, p["q"], p["r"])
        self.gain = scale_gain(self._unit_gain, self.h)
        super()._setup()


def _tracker_gains(g) -> tuple[float, float, float]:
    """The alpha-beta-gamma gains of the unit-period Kalman gain ``g = (K0, K1*h, K2*h**2)``."""
    return float(g[0]), float(g[1]), float(g[2]) / 2.0
