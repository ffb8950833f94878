"""Configuration of the theory report: Section II (Figs. 1-3) and Theorems 1-2.

:class:`TheoryConfig` holds every input of a run; :data:`FIGURES` and
:data:`OUTPUT_FILES` name the files a run writes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["TheoryConfig", "FIGURES", "OUTPUT_FILES"]

FIGURES = ("fig1.png", "fig2.png", "fig3.png", "theorem_vs_h.png", "theorem_vs_theta.png")
OUTPUT_FILES = FIGURES + ("theory.json",)


@dataclass
class TheoryConfig:
    """Everything that determines a ``sihd theory`` run.

    Section II-A (Figs. 1-3): the map (5) with period ``map_h`` (s) and
    ``map_a``, ``map_b`` such that h*a = 1e-3 and h*b = 1.7783 (the paper
    gives only the products), exponents ``alpha_osc`` (0.75) and
    ``alpha_att`` (2); ``z0_fig1`` (0.2, the black bullet), ``z0_fig2`` (1)
    and ``n_fig2`` steps for Fig. 2.

    Theorems (double integrator (13)): perturbation
    ``p(t) = p_amp*cos(2*pi*p_freq*t)`` with bound ``p_M``; each run lasts
    ``duration`` s and its second half is the steady state. ``hs`` are the
    periods of the h sweep. SIHD-1/2 use ``alpha``, ``lambda1``, ``lambda2``
    (the paper's lambda1 = lambda2 = 1e6), theta = 0, and ``mu`` (SIHD-2) or
    ``mu_sihd1`` (SIHD-1: its steady error, e_2eq (32) plus the oscillation of
    (29), depends on mu, which the paper sets to 400 for SIHD-1); the
    explicit scheme (14) and ImplicitLevant are the alpha = 1/2 (Levant)
    differentiator with ``lambda1 = 1.5*sqrt(L)``, ``lambda2 = 1.1*L``,
    ``L = levant_L_factor*p_M`` (mu = 1).

    Theta sweep: period ``theta_h``, ``thetas`` (theta1 = theta2 = theta for
    SIHD-2, theta1 = theta for SIHD-1), Gaussian noise ``noise_std`` (unit of
    y) with ``seed``; the settling time is measured on the clean input from an
    initial derivative error ``x2_0`` (true x2(0), estimate 0) as the time after
    which |e2| stays below ``settle_fraction*|x2_0|`` plus the clean
    steady-state max|e2|.
    """

    map_h: float = 1e-3
    map_a: float = 1.0
    map_b: float = 1778.3
    alpha_osc: float = 0.75
    alpha_att: float = 2.0
    z0_fig1: float = 0.2
    z0_fig2: float = 1.0
    n_fig2: int = 60
    p_amp: float = 9.0
    p_freq: float = 1.0
    p_M: float = 10.0
    duration: float = 2.0
    hs: tuple = tuple(float(v) for v in np.logspace(-4, -2, 9))
    alpha: float = 0.75
    mu: float = 1.0
    mu_sihd1: float = 100.0
    lambda1: float = 1e6
    lambda2: float = 1e6
    levant_L_factor: float = 2.0
    theta_h: float = 1e-3
    thetas: tuple = (0.0, 0.2, 0.4, 0.6, 0.8, 0.9, 0.95, 0.98)
    noise_std: float = 1e-4
    seed: int = 0
    x2_0: float = 1.0
    settle_fraction: float = 0.05
    quick: bool = False

    @classmethod
    def quick_config(cls) -> "TheoryConfig":
        """A small configuration that runs in a few seconds (3 periods, 3 thetas)."""
        return cls(hs=(1e-3, 3e-3, 1e-2), thetas=(0.0, 0.5, 0.9), duration=1.0, quick=True)

    def p(self, t):
        """The perturbation p(t) (unit/s^2) at times ``t`` (s)."""
        return self.p_amp * np.cos(2.0 * np.pi * self.p_freq * np.asarray(t, dtype=np.float64))

    def validate(self) -> None:
        """Raise ValueError naming the first inadmissible field."""
        if not 0.0 < self.p_amp < self.p_M:
            raise ValueError(f"p_amp={self.p_amp!r} must be in (0, p_M={self.p_M!r}) (Assumption 1: |p| < p_M)")
        for name in ("map_h", "map_b", "duration", "theta_h", "noise_std", "mu", "mu_sihd1", "lambda1", "lambda2",
                     "x2_0"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name}={v!r} must be a finite number > 0")
        if not self.hs or any(not (math.isfinite(h) and h > 0) for h in self.hs):
            raise ValueError(f"hs={self.hs!r} must be periods > 0")
        if any(not 0.0 <= th < 1.0 for th in self.thetas) or not self.thetas:
            raise ValueError(f"thetas={self.thetas!r} must be values in [0, 1)")
        if not 0.5 <= self.alpha < 1.0:
            raise ValueError(f"alpha={self.alpha!r} must be in [0.5, 1)")

