"""PyNumDiff's side of the suite: its problems, its Kalman filter as a causal peer, its optimizer.

PyNumDiff 0.3 is imported on first use only (an optional dependency).

- :func:`simulate` draws one record of a problem of ``pynumdiff.utils.simulate``.
- :func:`kalman_forward` is the causal peer: ``pynumdiff.kalman_smooth.kalman_filter``
  run forward with the constant-acceleration model ``rtsdiff`` builds for
  ``order=2``, its filtered (not smoothed) estimate.
- :func:`cutoff_frequency` picks the bandlimit that PyNumDiff 0.3's optimizer
  turns into its smoothness weight ``tvgamma`` (van Breugel et al., 2020).
- :func:`optimize` calls ``pynumdiff.optimize.optimize`` with a suite's budget.
"""

from __future__ import annotations

import contextlib
import importlib.util
import math
import warnings

import numpy as np

__all__ = ["simulate", "kalman_forward", "kalman_matrices", "KALMAN_SPACE", "cutoff_frequency", "tvgamma",
           "optimize", "search_space", "smoother", "cvxpy_available", "CUTOFF_POWER_RATIO"]

#: rtsdiff's search space for ``log_qr_ratio`` in PyNumDiff 0.3 (seeds, bounds), the Kalman peer's
KALMAN_SPACE = ({"log_qr_ratio": [float(k) for k in range(-9, 10, 2)] + [12.0, 16.0]},
                {"log_qr_ratio": (-10.0, 20.0)})

#: a periodogram bin above this multiple of the noise floor holds signal (see :func:`cutoff_frequency`)
CUTOFF_POWER_RATIO = 30.0


def _pynumdiff():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import pynumdiff  # optional dependency: imported only when the suite runs
        import pynumdiff.optimize  # noqa: F401
        import pynumdiff.utils.evaluate  # noqa: F401
        import pynumdiff.utils.simulate  # noqa: F401
    return pynumdiff


def cvxpy_available() -> bool:
    """Whether cvxpy, which ``pynumdiff.tvrdiff`` needs, is importable."""
    return importlib.util.find_spec("cvxpy") is not None


def simulate(problem: str, dt: float, sigma: float, seed: int, duration: float = 4.0):
    """One record of PyNumDiff's problem ``problem``.

    Calls ``pynumdiff.utils.simulate.<problem>(duration=duration, dt=dt,
    noise_type='normal', noise_parameters=[0, sigma], random_seed=seed)``.

    Returns
    -------
    (x, x_truth, dxdt_truth) : three float64 arrays of shape (n,)
        The noisy samples, the noise-free signal and its exact derivative
        (unit of x per second), n = duration / dt samples.
    """
    pnd = _pynumdiff()
    fn = getattr(pnd.utils.simulate, problem)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        x, xt, dx = fn(duration=duration, dt=dt, noise_type="normal", noise_parameters=[0, sigma],
                       random_seed=int(seed))
    return (np.asarray(x, dtype=np.float64).ravel(), np.asarray(xt, dtype=np.float64).ravel(),
            np.asarray(dx, dtype=np.float64).ravel())


def kalman_matrices(dt: float, log_qr_ratio: float):
    """The discrete constant-acceleration model of ``rtsdiff(order=2)`` at period ``dt``.

    The continuous model is x' = A_c x + w with A_c the 3 x 3 shift
    (position, velocity, acceleration) and white noise of intensity q on the
    acceleration; with M = [[A_c, Q_c], [0, -A_c^T]] and E = exp(M dt),
    A_d = E[:3, :3] and Q_d = E[:3, 3:] A_d^T (Van Loan's method). As in
    rtsdiff, q = 10^int(log_qr_ratio / 2) and r = q / 10^log_qr_ratio.

    Returns
    -------
    (A_d, Q_d, C, R) : ndarrays of shapes (3, 3), (3, 3), (1, 3), (1, 1)
    """
    from scipy.linalg import expm  # scipy is a dependency; imported where it is used

    q = 10.0 ** int(log_qr_ratio / 2)
    r = q / 10.0 ** log_qr_ratio
    A_c = np.diag(np.ones(2), 1)
    Q_c = np.zeros((3, 3))
    Q_c[2, 2] = q
    M = np.block([[A_c, Q_c], [np.zeros((3, 3)), -A_c.T]])
    E = expm(M * dt)
    A_d = E[:3, :3]
    Q_d = E[:3, 3:] @ A_d.T
    C = np.zeros((1, 3))
    C[0, 0] = 1.0
    return A_d, Q_d, C, np.array([[r]])


def kalman_forward(x, dt, log_qr_ratio):
    """The causal peer: PyNumDiff's Kalman filter, forward pass only, in PyNumDiff's calling convention.

    ``pynumdiff.kalman_smooth.kalman_filter`` with the model of
    :func:`kalman_matrices`, P0 = 100 I and xhat0 = (x[0], 0, 0) (rtsdiff's
    start); the estimate at sample k is the filtered state x_{k|k}, a
    function of x[0..k] only.

    Parameters
    ----------
    x : array_like, shape (n,)
        Samples.
    dt : float
        Sampling period (s).
    log_qr_ratio : float
        log10 of the ratio of process to measurement noise.

    Returns
    -------
    (x_hat, dxdt_hat) : ndarrays of shape (n,)
        Filtered position and velocity (unit of x per second).
    """
    pnd = _pynumdiff()
    x = np.asarray(x, dtype=np.float64)
    A, Q, C, R = kalman_matrices(float(dt), float(log_qr_ratio))
    xhat0 = np.array([x[0], 0.0, 0.0])
    post = pnd.kalman_smooth.kalman_filter(x, xhat0, 100.0 * np.eye(3), A, Q, C, R, save_P=False)
    return post[:, 0].copy(), post[:, 1].copy()


def cutoff_frequency(x, dt: float) -> float:
    """The bandlimit (Hz) of a record, read from its periodogram without any reference.

    The record minus its least-squares line, Hann windowed, gives the
    periodogram P(f); the noise floor is the median of P over the upper half
    of the frequencies (white noise dominates there); the bandlimit is the
    highest frequency whose bin exceeds :data:`CUTOFF_POWER_RATIO` times that
    floor (a white-noise bin does so with probability exp(-30 ln 2), about
    1e-9), at least the lowest nonzero frequency 1 / (n dt).
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.size
    t = np.arange(n, dtype=np.float64)
    coef = np.polyfit(t, x, 1)
    r = (x - np.polyval(coef, t)) * np.hanning(n)
    P = np.abs(np.fft.rfft(r)) ** 2
    f = np.fft.rfftfreq(n, dt)
    floor = float(np.median(P[f >= f[-1] / 2]))
    above = np.flatnonzero(P[1:] > CUTOFF_POWER_RATIO * floor) + 1
    return float(max(f[above[-1]] if above.size else f[1], f[1]))


def tvgamma(bandlimit: float, dt: float) -> float:
    """The smoothness weight PyNumDiff 0.3's optimizer derives from ``bandlimit`` (Hz) and ``dt`` (s).

    gamma = exp(-5.1) bandlimit^-1.6 dt^-0.71 (van Breugel, Kutz and Brunton,
    IEEE Access 2020); recorded with each run, computed again inside
    ``pynumdiff.optimize.optimize(..., bandlimit=...)``.
    """
    return float(bandlimit ** -1.6 * dt ** -0.71 * math.exp(-5.1))


def smoother(name: str):
    """PyNumDiff's function ``name`` (``rtsdiff``, ``savgoldiff``, ``butterdiff``, ``splinediff``, ``tvrdiff``)."""
    return getattr(_pynumdiff(), name)


def _thin(values: list, budget: str) -> list:
    if budget == "pynumdiff" or len(values) <= 2:
        return list(values)
    out = list(values[::2])
    out = out if out[-1] == values[-1] else out + [values[-1]]
    # "quick": the bounded list thinned once more
    return out if budget == "bounded" else _thin(out, "bounded")


def search_space(func, budget: str) -> dict:
    """The ``search_space_updates`` of a budget: each list of seeds of ``func``'s space thinned.

    ``"pynumdiff"`` changes nothing; ``"bounded"`` keeps every other seed
    (the first and the last always); ``"quick"`` thins the bounded list once more.
    Categorical choices (sets) and fixed values are left as PyNumDiff has them.
    """
    pnd = _pynumdiff()
    space = KALMAN_SPACE[0] if func is kalman_forward else pnd.optimize.method_params_and_bounds[func][0]
    return {k: _thin(v, budget) for k, v in space.items() if isinstance(v, list) and budget != "pynumdiff"}


@contextlib.contextmanager
def _registered(func):
    """PyNumDiff's optimizer reads a function's space from ``method_params_and_bounds``: the Kalman peer is
    entered there with rtsdiff's space for ``log_qr_ratio`` while the optimizer runs, removed afterwards."""
    table = _pynumdiff().optimize.method_params_and_bounds
    added = func not in table
    if added:
        table[func] = KALMAN_SPACE
    try:
        yield
    finally:
        if added:
            table.pop(func, None)


def optimize(func, x, dt: float, *, dxdt_truth=None, bandlimit=None, budget: str = "pynumdiff",
             maxiter: int = 10) -> tuple[dict, float]:
    """``pynumdiff.optimize.optimize`` on one record: with ``dxdt_truth`` (its RMSE minimized) or ``bandlimit``.

    Serial (``parallel=False``), padding 0, Nelder-Mead with ``maxiter``
    iterations from every start of the budget's space (:func:`search_space`).
    Returns PyNumDiff's (params, objective value).
    """
    pnd = _pynumdiff()
    with _registered(func), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return pnd.optimize.optimize(func, x, dt, dxdt_truth=dxdt_truth, bandlimit=bandlimit,
                                     search_space_updates=search_space(func, budget), maxiter=maxiter,
                                     parallel=False)
