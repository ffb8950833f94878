"""The RC circuit of the paper's Section VI, simulated exactly, and the scope.

A series RC circuit (R = 100 ohm, C = 100 uF, so RC = 10 ms) is driven by
``v_in(t) = A sin(omega t)`` (omega = 64.71 rad/s, 10.3 Hz) from rest,
``v_c(0) = 0``. The capacitor voltage obeys the first-order linear ODE

    RC dv_c/dt = v_in - v_c,

whose solution is closed form (:func:`rc_response`):

    v_c(t) = A / (1 + (omega RC)^2) * (sin(omega t) - omega RC cos(omega t)
             + omega RC exp(-t / RC)).

The resistor voltage is ``v_r = v_in - v_c = R i`` and the derivative to be
estimated is ``dv_c/dt = v_r / (RC)``, equation (39) of the paper.

The scope (:func:`scope`) adds to each measured channel white Gaussian noise,
optionally mains hum and ADC quantization, every random draw from a seed.
:func:`rc_experiment` puts both together and returns a record with the
measured channels, the noiseless ones and the two references (noiseless and
measured, as the paper scores against the measured v_r / (RC)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validation import POSITIVE, Range, check_real

__all__ = ["RCRecord", "rc_response", "rc_response_discrete", "scope", "rc_experiment",
           "R_DEFAULT", "C_DEFAULT", "OMEGA_DEFAULT", "AMPLITUDE_DEFAULT", "NOISE_DEFAULT"]

R_DEFAULT = 100.0  # ohm
C_DEFAULT = 100e-6  # farad
OMEGA_DEFAULT = 64.71  # rad/s
AMPLITUDE_DEFAULT = 5.0  # volt, peak
NOISE_DEFAULT = 0.05  # volt, standard deviation on each channel
DURATION_DEFAULT = 1.0  # second

NONNEG = Range(0.0, math.inf)


def rc_response(t, R: float = R_DEFAULT, C: float = C_DEFAULT, omega: float = OMEGA_DEFAULT,
                amplitude: float = AMPLITUDE_DEFAULT) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact response of the series RC circuit to ``A sin(omega t)`` from rest.

    Parameters
    ----------
    t : array_like, shape (n,)
        Times in seconds, >= 0.
    R : float
        Resistance in ohm, > 0.
    C : float
        Capacitance in farad, > 0.
    omega : float
        Source angular frequency in rad/s, >= 0.
    amplitude : float
        Source peak voltage A in volt.

    Returns
    -------
    v_c, v_r, dv_c : ndarray, shape (n,)
        Capacitor voltage (V), resistor voltage ``v_in - v_c`` (V) and the
        exact derivative ``dv_c/dt = v_r/(RC)`` (V/s), equation (39).

    Examples
    --------
    >>> v_c, v_r, d = rc_response([0.0])
    >>> float(v_c[0]), float(d[0])
    (0.0, 0.0)
    """
    R = check_real("R", R, POSITIVE)
    C = check_real("C", C, POSITIVE)
    omega = check_real("omega", omega, NONNEG)
    amplitude = check_real("amplitude", amplitude, Range())
    t = np.asarray(t, dtype=np.float64)
    tau = R * C
    wt = omega * tau
    g = amplitude / (1.0 + wt * wt)
    s = np.sin(omega * t)
    c = np.cos(omega * t)
    v_c = g * (s - wt * c + wt * np.exp(-t / tau))
    v_r = amplitude * s - v_c
    # (39): dv_c/dt = v_r/(RC); the tests check it against differences of the closed form
    return v_c, v_r, v_r / tau


def rc_response_discrete(n: int, h: float, R: float = R_DEFAULT, C: float = C_DEFAULT,
                         omega: float = OMEGA_DEFAULT, amplitude: float = AMPLITUDE_DEFAULT) -> np.ndarray:
    """The same circuit by exact discretization, an independent check of :func:`rc_response`.

    The state ``z = (v_c, sin(omega t), cos(omega t))`` obeys the linear ODE
    ``z' = M z`` exactly; ``z(t + h) = expm(M h) z(t)``. No integration error,
    only rounding (which grows slowly with n).

    Parameters
    ----------
    n : int
        Number of samples, at ``t = k h``, k = 0..n-1.
    h : float
        Sampling period in seconds, > 0.
    R, C, omega, amplitude : float
        As :func:`rc_response`.

    Returns
    -------
    ndarray, shape (n,)
        v_c at the sample times (V).
    """
    from scipy.linalg import expm  # scipy.linalg only when a circuit is simulated

    h = check_real("h", h, POSITIVE)
    tau = R * C
    M = np.array([[-1.0 / tau, amplitude / tau, 0.0], [0.0, 0.0, omega], [0.0, -omega, 0.0]])
    Phi = expm(M * h)
    z = np.array([0.0, 0.0, 1.0])
    out = np.empty(int(n))
    for k in range(int(n)):
        out[k] = z[0]
        z = Phi @ z
    return out


def scope(x, rng: np.random.Generator, *, noise_std: float = NOISE_DEFAULT, t=None,
          hum_amplitude: float = 0.0, hum_frequency: float = 50.0, hum_phase: float | None = None,
          bits: int | None = None, full_scale: float | None = None) -> np.ndarray:
    """What a scope channel records of the voltage ``x``.

    In order: mains hum ``hum_amplitude * sin(2 pi hum_frequency t + phase)``
    (phase drawn uniformly from ``rng`` unless given), additive white Gaussian
    noise of standard deviation ``noise_std`` (V), then ADC quantization to
    ``bits`` bits over ``[-full_scale, full_scale]`` (V): values are rounded to
    the nearest of ``2**bits`` levels spaced ``2*full_scale/(2**bits - 1)`` and
    clipped to the range.

    Parameters
    ----------
    x : array_like, shape (n,)
        True voltage (V).
    rng : numpy.random.Generator
        Source of every random draw (noise first, then the hum phase).
    noise_std : float
        Noise standard deviation in volt, >= 0.
    t : array_like, shape (n,), optional
        Sample times (s); required when ``hum_amplitude`` is not 0.
    hum_amplitude, hum_frequency, hum_phase : float
        Hum peak (V, >= 0), frequency (Hz, > 0) and phase (rad).
    bits : int, optional
        ADC resolution, 2..32; None: no quantization.
    full_scale : float, optional
        ADC range half-width in volt, > 0; required with ``bits``.

    Returns
    -------
    ndarray, shape (n,)
        The measured channel (V), float64.
    """
    noise_std = check_real("noise_std", noise_std, NONNEG)
    hum_amplitude = check_real("hum_amplitude", hum_amplitude, NONNEG)
    x = np.asarray(x, dtype=np.float64)
    y = x + noise_std * rng.standard_normal(x.shape)
    if hum_amplitude > 0.0:
        hum_frequency = check_real("hum_frequency", hum_frequency, POSITIVE)
        if t is None:
            raise ValueError("scope: t is required when hum_amplitude > 0")
        phase = rng.uniform(0.0, 2.0 * math.pi) if hum_phase is None else float(hum_phase)
        y = y + hum_amplitude * np.sin(2.0 * math.pi * hum_frequency * np.asarray(t, dtype=np.float64) + phase)
    if bits is not None:
        bits = int(check_real("bits", bits, Range(2, 32, integer=True)))
        if full_scale is None:
            raise ValueError("scope: full_scale (V) is required with bits")
        full_scale = check_real("full_scale", full_scale, POSITIVE)
        q = 2.0 * full_scale / (2.0**bits - 1.0)
        y = np.clip(np.round((y + full_scale) / q), 0.0, 2.0**bits - 1.0) * q - full_scale
    return y


@dataclass
class RCRecord:
    """One simulated (or loaded) RC recording.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times (s), ``t[k] = k h``.
    h : float
        Sampling period (s).
    v_c, v_r : ndarray, shape (n,)
        Measured capacitor and resistor voltages (V).
    reference : ndarray, shape (n,)
        Measured reference derivative ``v_r / (RC)`` (V/s), (39): what the
        paper scores against.
    v_c_true, v_r_true, reference_true : ndarray or None
        The noiseless signals (None for a real recording).
    R, C : float
        Circuit values (ohm, farad).
    config : dict
        Every input that determined the record.
    """

    t: np.ndarray
    h: float
    v_c: np.ndarray
    v_r: np.ndarray
    reference: np.ndarray
    R: float
    C: float
    v_c_true: np.ndarray | None = None
    v_r_true: np.ndarray | None = None
    reference_true: np.ndarray | None = None
    config: dict = field(default_factory=dict)


def rc_experiment(h: float, *, duration: float = DURATION_DEFAULT, R: float = R_DEFAULT, C: float = C_DEFAULT,
                  omega: float = OMEGA_DEFAULT, amplitude: float = AMPLITUDE_DEFAULT,
                  noise_std: float = NOISE_DEFAULT, noise_std_r: float | None = None,
                  bits: int | None = None, full_scale: float | None = None,
                  hum_amplitude: float = 0.0, hum_frequency: float = 50.0,
                  seed: int | np.random.Generator = 0) -> RCRecord:
    """Simulate the paper's RC experiment sampled at period ``h``.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0 (the paper: 2e-4 and 2e-3).
    duration : float
        Record length in seconds (default 1); ``n = round(duration/h)`` samples.
    R, C, omega, amplitude : float
        Circuit (ohm, farad), source frequency (rad/s) and peak (V).
    noise_std : float
        Scope noise standard deviation on v_c (V), default 0.05.
    noise_std_r : float, optional
        Noise on v_r (V); default the same as ``noise_std``.
    bits, full_scale : optional
        ADC quantization (see :func:`scope`), applied to both channels.
    hum_amplitude, hum_frequency : float
        Mains hum on both channels (V, Hz), independent random phases.
    seed : int or Generator
        Seed of every random draw; same seed, same record.

    Returns
    -------
    RCRecord
    """
    h = check_real("h", h, POSITIVE)
    duration = check_real("duration", duration, POSITIVE)
    n = int(round(duration / h))
    if n < 4:
        raise ValueError(f"duration={duration} s at h={h} s gives {n} samples; need at least 4")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(int(seed))
    t = np.arange(n) * h
    v_c0, v_r0, d0 = rc_response(t, R, C, omega, amplitude)
    nr = noise_std if noise_std_r is None else noise_std_r
    kw = dict(t=t, hum_amplitude=hum_amplitude, hum_frequency=hum_frequency, bits=bits, full_scale=full_scale)
    v_c = scope(v_c0, rng, noise_std=noise_std, **kw)
    v_r = scope(v_r0, rng, noise_std=nr, **kw)
    config = dict(h=h, duration=duration, R=R, C=C, omega=omega, amplitude=amplitude, noise_std=noise_std,
                  noise_std_r=nr, bits=bits, full_scale=full_scale, hum_amplitude=hum_amplitude,
                  hum_frequency=hum_frequency, seed=None if isinstance(seed, np.random.Generator) else int(seed))
    return RCRecord(t=t, h=h, v_c=v_c, v_r=v_r, reference=v_r / (R * C), R=float(R), C=float(C),
                    v_c_true=v_c0, v_r_true=v_r0, reference_true=d0, config=config)
