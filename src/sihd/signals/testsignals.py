"""Test signals of the benchmark, each with its exact derivative.

Every generator returns a :class:`TestSignal`: noisy samples ``y`` (what a
differentiator sees), the noiseless signal and its exact derivative (the
reference), all at period ``h``, every random draw from ``seed``.

- :func:`chirp`: a linear chirp ``A sin(2 pi (f0 t + (f1 - f0) t^2 / (2 T)))``;
- :func:`double_integrator`: the double integrator (13) of Theorem 2,
  ``x'' = p`` with ``p`` a square wave of amplitude ``p_M`` (bounded,
  discontinuous second derivative), integrated exactly;
- :func:`rc_square`: the paper's RC circuit driven by a square wave (hard
  transients), integrated exactly;
- :func:`rc_sine`: the paper's sine-driven RC circuit, from
  :func:`sihd.signals.rc.rc_experiment`;
- :func:`noise_only`: white noise alone (zero derivative), for noise gains;
- :func:`noise_step` and :func:`growing_chirp`: records whose noise level or
  motion changes half-way, for differentiators that adapt.

Discontinuities of the square waves fall half-way between two samples, so
the reference derivative at every sample time is unambiguous.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validation import POSITIVE, Range, check_real
from .rc import rc_experiment

__all__ = ["TestSignal", "chirp", "double_integrator", "rc_square", "rc_sine", "noise_only", "noise_step",
           "growing_chirp"]

NONNEG = Range(0.0, math.inf)


@dataclass
class TestSignal:
    """A benchmark record.

    Attributes
    ----------
    name : str
        Identifier saying what it is (e.g. ``chirp_h1e-3_noise0.05``).
    h : float
        Sampling period (s).
    y : ndarray (n,)
        Samples given to the differentiator (signal unit).
    reference : ndarray (n,)
        Derivative to estimate (signal unit per second).
    clean : ndarray (n,) or None
        Noiseless signal (None for a real recording).
    noise_std : float
        Standard deviation of the added noise (signal unit); NaN if unknown.
    config : dict
        Every input that determined the record.
    """

    __test__ = False  # not a pytest test class

    name: str
    h: float
    y: np.ndarray
    reference: np.ndarray
    clean: np.ndarray | None = None
    noise_std: float = math.nan
    config: dict = field(default_factory=dict)

    @property
    def t(self) -> np.ndarray:
        """Sample times ``k*h`` (s)."""
        return np.arange(self.y.shape[0]) * self.h


def _n(h, duration):
    h = check_real("h", h, POSITIVE)
    duration = check_real("duration", duration, POSITIVE)
    n = int(round(duration / h))
    if n < 8:
        raise ValueError(f"duration={duration} s at h={h} s gives {n} samples; need at least 8")
    return h, n


def _noisy(x, noise_std, seed):
    s = check_real("noise_std", noise_std, NONNEG)
    rng = np.random.default_rng(int(seed))
    return x + s * rng.standard_normal(x.shape), s


def _fmt(v: float) -> str:
    """Compact number for names: 0.0002 -> '2e-4', 0.05 -> '0.05'."""
    if v != 0 and (abs(v) < 1e-2 or abs(v) >= 1e4):
        mant, exp = f"{v:e}".split("e")
        mant = mant.rstrip("0").rstrip(".")
        return f"{mant}e{int(exp)}"
    return f"{v:g}"


def _chirp_phase(h, n, f0, f1):
    """``(f0, f1, t, phi, phi')`` of the linear chirp over ``n`` samples, the frequencies checked (Hz, below Nyquist).

    ``phi = 2 pi (f0 t + (f1 - f0) t^2 / (2 T))`` with ``T = n h``.
    """
    f0 = check_real("f0", f0, NONNEG)
    f1 = check_real("f1", f1, NONNEG)
    for name, f in (("f0", f0), ("f1", f1)):
        if not f < 0.5 / h:
            raise ValueError(f"{name}={f} Hz must be below the Nyquist frequency 1/(2h) = {0.5 / h:g} Hz")
    t = np.arange(n) * h
    T = n * h
    phi = 2.0 * math.pi * (f0 * t + (f1 - f0) * t * t / (2.0 * T))
    dphi = 2.0 * math.pi * (f0 + (f1 - f0) * t / T)
    return f0, f1, t, phi, dphi


def chirp(h: float, *, duration: float = 2.0, f0: float = 0.5, f1: float = 20.0, amplitude: float = 1.0,
          noise_std: float = 0.01, seed: int = 0) -> TestSignal:
    """Linear chirp from ``f0`` to ``f1`` Hz over ``duration`` seconds.

    ``x(t) = A sin(phi(t))``, ``phi = 2 pi (f0 t + (f1 - f0) t^2 / (2 T))``,
    ``x'(t) = A phi'(t) cos(phi(t))``, ``phi' = 2 pi (f0 + (f1 - f0) t / T)``.

    Parameters
    ----------
    h : float
        Sampling period (s), > 0.
    duration, f0, f1, amplitude : float
        Length T (s), start and end frequencies (Hz, >= 0), peak.
    noise_std : float
        White Gaussian noise standard deviation (signal unit), >= 0.
    seed : int
        Seed of the noise.
    """
    h, n = _n(h, duration)
    f0, f1, t, phi, dphi = _chirp_phase(h, n, f0, f1)
    A = check_real("amplitude", amplitude, POSITIVE)
    x = A * np.sin(phi)
    y, s = _noisy(x, noise_std, seed)
    return TestSignal(f"chirp_h{_fmt(h)}_noise{_fmt(s)}", h, y, A * dphi * np.cos(phi), x, s,
                      dict(kind="chirp", h=h, duration=duration, f0=f0, f1=f1, amplitude=A, noise_std=s, seed=seed))


def _square_levels(n, period_samples):
    """Square wave +1/-1 constant on half-sample-shifted intervals.

    Level ``q[k]`` holds on ``(t_k - h/2, t_k + h/2)``: switches happen at
    ``t = (j*P/2 - 1/2) h``, half-way between samples.
    """
    k = np.arange(n)
    half = period_samples // 2
    return np.where((k // half) % 2 == 0, 1.0, -1.0)


def _period_samples(h, period):
    period = check_real("period", period, POSITIVE)
    P = int(round(period / h))
    if P < 4 or P % 2:
        P = max(4, P + (P % 2))
    return P


def double_integrator(h: float, *, duration: float = 2.0, p_max: float = 10.0, period: float = 0.2,
                      noise_std: float = 0.001, seed: int = 0) -> TestSignal:
    """The double integrator (13) of Theorem 2 driven by a square ``p``.

    ``x'' = p(t)``, ``p = +-p_max`` a square wave of period ``period``
    (rounded to an even number of samples), switching half-way between
    samples; ``x'(0) = -p_max*period/4`` so that x' is a zero-mean triangle
    wave and x is periodic. Integrated exactly (piecewise quadratics, two
    half-steps per sample). The second derivative is bounded by ``p_max``
    and discontinuous: Theorem 2 gives ``|e2| <= h*p_max`` for SIHD-2 at
    theta = 0 without noise.

    Parameters
    ----------
    h : float
        Sampling period (s), > 0.
    duration, p_max, period : float
        Length (s), bound of |x''| (unit/s^2, > 0), square-wave period (s).
    noise_std : float
        White Gaussian noise on x (signal unit), >= 0.
    seed : int
    """
    h, n = _n(h, duration)
    pm = check_real("p_max", p_max, POSITIVE)
    P = _period_samples(h, period)
    q = pm * _square_levels(n + 1, P)
    x = np.empty(n)
    v = np.empty(n)
    xk, vk = 0.0, -pm * P * h / 4.0
    hh = 0.5 * h
    for k in range(n):
        x[k], v[k] = xk, vk
        # (t_k, t_k + h/2) at level q[k], then (t_k + h/2, t_{k+1}) at level q[k+1]
        for a in (q[k], q[k + 1]):
            xk = xk + hh * vk + 0.5 * hh * hh * a
            vk = vk + hh * a
    y, s = _noisy(x, noise_std, seed)
    return TestSignal(f"double_integrator_h{_fmt(h)}_noise{_fmt(s)}", h, y, v, x, s,
                      dict(kind="double_integrator", h=h, duration=duration, p_max=pm, period=P * h,
                           noise_std=s, seed=seed))


def rc_square(h: float, *, duration: float = 0.5, R: float = 100.0, C: float = 100e-6, amplitude: float = 5.0,
              frequency: float = 10.0, noise_std: float = 0.05, seed: int = 0) -> TestSignal:
    """The RC circuit of Section VI driven by a square wave: hard transients.

    ``RC v_c' = v_in - v_c``, ``v_in = +-amplitude`` switching half-way
    between samples, ``v_c(0) = 0``; exact exponential steps. The reference
    is ``v_c' = (v_in - v_c)/(RC)`` at each sample time (V/s).

    Parameters
    ----------
    h : float
        Sampling period (s), > 0.
    duration : float
        Length (s).
    R, C : float
        Resistance (ohm) and capacitance (F), > 0.
    amplitude, frequency : float
        Square-wave peak (V) and frequency (Hz, period rounded to an even
        number of samples).
    noise_std : float
        Scope noise on v_c (V), >= 0.
    seed : int
    """
    h, n = _n(h, duration)
    R = check_real("R", R, POSITIVE)
    C = check_real("C", C, POSITIVE)
    A = check_real("amplitude", amplitude, POSITIVE)
    f = check_real("frequency", frequency, POSITIVE)
    P = _period_samples(h, 1.0 / f)
    tau = R * C
    vin = A * _square_levels(n + 1, P)
    ed = math.exp(-0.5 * h / tau)
    vc = np.empty(n)
    d = np.empty(n)
    z = 0.0
    for k in range(n):
        vc[k] = z
        d[k] = (vin[k] - z) / tau
        z = vin[k] + (z - vin[k]) * ed
        z = vin[k + 1] + (z - vin[k + 1]) * ed
    y, s = _noisy(vc, noise_std, seed)
    return TestSignal(f"rc_square_h{_fmt(h)}_noise{_fmt(s)}", h, y, d, vc, s,
                      dict(kind="rc_square", h=h, duration=duration, R=R, C=C, amplitude=A, frequency=P and 1.0 / (P * h),
                           noise_std=s, seed=seed))


def rc_sine(h: float, *, duration: float = 1.0, noise_std: float = 0.05, seed: int = 0) -> TestSignal:
    """The paper's sine-driven RC circuit (Section VI), noisy v_c, exact dv_c/dt.

    From :func:`sihd.signals.rc.rc_experiment` (default circuit and source);
    the reference is the noiseless derivative ``reference_true`` (39), so the
    score measures the differentiator, not the reference's own noise.
    """
    rec = rc_experiment(h, duration=duration, noise_std=noise_std, seed=int(seed))
    s = float(noise_std)
    return TestSignal(f"rc_h{_fmt(h)}_noise{_fmt(s)}", float(h), rec.v_c, rec.reference_true, rec.v_c_true, s,
                      dict(kind="rc", h=h, duration=duration, noise_std=s, seed=seed))


def noise_only(h: float, *, n: int = 20000, noise_std: float = 1.0, seed: int = 0) -> TestSignal:
    """Zero-mean white Gaussian noise alone (the reference derivative is 0)."""
    h = check_real("h", h, POSITIVE)
    n = int(check_real("n", n, Range(8, math.inf, integer=True)))
    s = check_real("noise_std", noise_std, POSITIVE)
    y, _ = _noisy(np.zeros(n), s, seed)
    return TestSignal(f"noise_h{_fmt(h)}", h, y, np.zeros(n), np.zeros(n), s,
                      dict(kind="noise", h=h, n=n, noise_std=s, seed=seed))


def noise_step(h: float, *, duration: float = 4.0, amplitude: float = 1.0, noise_std: float = 0.005,
               factor: float = 10.0, seed: int = 0) -> TestSignal:
    """Two sines whose noise steps by ``factor`` half-way through the record.

    ``x(t) = A (sin(2 pi t) + 0.5 sin(2 pi 2.3 t + 1))``, exact derivative
    ``x'(t) = 2 pi A (cos(2 pi t) + 1.15 cos(2 pi 2.3 t + 1))``; white Gaussian
    noise of standard deviation ``noise_std`` on the first ``n // 2`` samples
    and ``factor * noise_std`` on the others (one draw of ``n`` standard
    normals from ``seed``, scaled).

    Parameters
    ----------
    h : float
        Sampling period (s), > 0.
    duration, amplitude : float
        Length (s) and the scale A (signal unit), > 0.
    noise_std : float
        Noise standard deviation of the first half (signal unit), >= 0.
    factor : float
        Ratio of the second half's noise to the first's, > 0.
    seed : int
        Seed of the noise.
    """
    h, n = _n(h, duration)
    A = check_real("amplitude", amplitude, POSITIVE)
    s = check_real("noise_std", noise_std, NONNEG)
    f = check_real("factor", factor, POSITIVE)
    t = np.arange(n) * h
    w = 2.0 * math.pi
    x = A * (np.sin(w * t) + 0.5 * np.sin(w * 2.3 * t + 1.0))
    dx = A * w * (np.cos(w * t) + 1.15 * np.cos(w * 2.3 * t + 1.0))
    level = np.where(np.arange(n) < n // 2, s, f * s)
    y = x + level * np.random.default_rng(int(seed)).standard_normal(n)
    return TestSignal(f"noise_step_h{_fmt(h)}_noise{_fmt(s)}x{_fmt(f)}", h, y, dx, x, s,
                      dict(kind="noise_step", h=h, duration=duration, amplitude=A, noise_std=s, factor=f,
                           seed=seed))


def growing_chirp(h: float, *, duration: float = 4.0, f0: float = 0.5, f1: float = 4.0, amplitude: float = 1.0,
                  growth: float = 3.0, noise_std: float = 0.01, seed: int = 0) -> TestSignal:
    """A linear chirp whose amplitude grows by ``growth`` around the middle of the record.

    ``x(t) = A(t) sin(phi(t))`` with the phase of :func:`chirp` and the
    envelope ``A(t) = A (1 + (growth - 1) s(t))``, ``s`` the smooth step
    ``(1 + tanh((t - T/2) / tau)) / 2`` with ``tau = T / 40``; exact
    derivative ``A'(t) sin(phi) + A(t) phi'(t) cos(phi)``. The first half's
    motion is about ``1/growth`` of the second's.

    Parameters
    ----------
    h : float
        Sampling period (s), > 0.
    duration, f0, f1, amplitude : float
        Length T (s), start and end frequencies (Hz, >= 0, below Nyquist),
        the first half's peak A (signal unit, > 0).
    growth : float
        Ratio of the final to the initial amplitude, > 0.
    noise_std : float
        White Gaussian noise standard deviation (signal unit), >= 0.
    seed : int
        Seed of the noise.
    """
    h, n = _n(h, duration)
    f0, f1, t, phi, dphi = _chirp_phase(h, n, f0, f1)
    A = check_real("amplitude", amplitude, POSITIVE)
    g = check_real("growth", growth, POSITIVE)
    T = n * h
    tau = T / 40.0
    th = np.tanh((t - 0.5 * T) / tau)
    env = A * (1.0 + (g - 1.0) * 0.5 * (1.0 + th))
    denv = A * (g - 1.0) * 0.5 * (1.0 - th * th) / tau
    x = env * np.sin(phi)
    y, s = _noisy(x, noise_std, seed)
    dx = denv * np.sin(phi) + env * dphi * np.cos(phi)
    return TestSignal(f"growing_chirp_h{_fmt(h)}_noise{_fmt(s)}x{_fmt(g)}", h, y, dx, x, s, dict(kind="growing_chirp", h=h, duration=duration, f0=f0, f1=f1, amplitude=A, growth=g,
                                 noise_std=s, seed=seed))

