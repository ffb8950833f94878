"""Configuration of the theory report: Section II (Figs. 1-3), Theorems 1-2 and the arbitrary-order analysis.

:class:`Config` holds every input of a run; :data:`FIGURES` (the
figures of Section II and the theorems, which ``sihd reproduce`` embeds in its
report), :data:`ORDER_FIGURES` (the arbitrary-order figures) and
:data:`OUTPUT_FILES` name the files a run writes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...published import PAPER

__all__ = ["Config", "FIGURES", "ORDER_FIGURES", "OUTPUT_FILES"]

#: the figures of Section II and Theorems 1-2
FIGURES = ("fig1.png", "fig2.png", "fig3.png", "theorem_vs_h.png", "theorem_vs_theta.png")
#: the figures of the arbitrary-order schemes: SIHD-n's in-domain map, accuracy slopes, filtering orders
ORDER_FIGURES = ("in_domain_map.png", "accuracy.png", "filtering.png")
OUTPUT_FILES = FIGURES + ORDER_FIGURES + ("theory.json",)


@dataclass
class Config:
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

    Theorem 1 at the paper's periods: SIHD-1 with the paper's Section VI
    alpha and mu at each period of ``t1_periods`` (s) (:data:`sihd.published.PAPER`,
    theta1 = 0 as Theorem 1 requires, lambda1 = lambda2 = 1e6) on (13) for
    ``t1_duration`` s, with p_M the bound of |d^2 v_c/dt^2| of the RC circuit
    (:mod:`sihd.signals.rc`) over the same duration (its maximum on a 10 us
    grid; the largest value is at t = 0, A omega / RC), and two perturbations:
    the constant ``t1_p_fraction*p_M`` and the circuit's own d^2 v_c/dt^2.

    SIHD-n's in-domain map ``M(c) = P (I - c e_1^T)``: the orders
    ``map_orders``; the n = 2 plane (c1, c2) and the n = 3 slice c1 = 1
    (c2, c3) on ``map_grid`` points per axis; the stable fraction of the box
    ``0 <= c_q <= map_box_scale*c_q^deadbeat`` and of the theta cube
    ``c_q = (1 - theta_q) c_q^deadbeat``, theta in [0, 1)^n, from
    ``map_box_samples`` uniform points (seed ``map_seed``); the spectrum at
    the periods ``map_hs`` (s) against the scaled map's.

    Accuracy on ``y = sin t`` (L = ``acc_L``, ``acc_n`` states, started on the
    true state): noise-free at the periods ``acc_hs`` over
    ``acc_duration_h`` s; with uniform noise of the amplitudes ``acc_eps``
    (seed ``acc_seed``) at ``acc_h_noise`` over ``acc_duration_noise`` s; the
    second half of each record is the steady state. SIHD-n runs with
    deadbeat and default poles on its linear regime (``lambdas =
    acc_lambdas_linear``), with its defaults, and with all poles at ``1 - gap``
    for the best gap of ``acc_pole_gaps`` per noise amplitude. The filtering
    differentiator runs with the filtering orders ``filter_nf`` (0: Levant's
    differentiator itself) on the same noisy records.

    Figures: drawn at ``dpi`` dots per inch.

    The quick configuration (:meth:`quick`) keeps every record length
    and period (the slopes are the same) and reduces the h sweep of the
    theorems to 3 periods, theta to 3 values, the theorem runs to 1 s, the
    noise amplitudes to 5, the pole gaps to 9, the coefficient grids to 81
    points per axis, the box samples to 1000 and the figures to 80 dpi.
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
    t1_periods: tuple = (2e-4, 2e-3)
    t1_duration: float = 1.0
    t1_p_fraction: float = 0.95
    map_orders: tuple = (2, 3, 4, 5, 6, 7, 8)
    map_grid: int = 201
    map_box_scale: float = 2.0
    map_box_samples: int = 20000
    map_hs: tuple = (1e-4, 1e-3, 1e-2, 1e-1, 1.0)
    map_seed: int = 0
    acc_n: int = 3
    acc_L: float = 1.0
    acc_hs: tuple = (1e-2, 3e-3, 1e-3)
    acc_duration_h: float = 20.0
    acc_h_noise: float = 1e-4
    acc_duration_noise: float = 10.0
    acc_eps: tuple = tuple(float(v) for v in np.logspace(-6, -2, 9))
    acc_seed: int = 1
    acc_lambdas_linear: float = 1e12
    acc_pole_gaps: tuple = tuple(float(v) for v in np.logspace(-4, 0, 17))
    filter_nf: tuple = (0, 1, 2)
    dpi: int = 110

    @classmethod
    def quick(cls) -> "Config":
        """A small configuration that runs in a few seconds (see the class docstring for what it reduces)."""
        return cls(hs=(1e-3, 3e-3, 1e-2), thetas=(0.0, 0.5, 0.9), duration=1.0,
                   acc_eps=tuple(float(v) for v in np.logspace(-6, -2, 5)),
                   acc_pole_gaps=tuple(float(v) for v in np.logspace(-4, 0, 9)), map_grid=81, map_box_samples=1000,
                   dpi=80)

    def p(self, t):
        """The perturbation p(t) (unit/s^2) at times ``t`` (s)."""
        return self.p_amp * np.cos(2.0 * np.pi * self.p_freq * np.asarray(t, dtype=np.float64))

    def _check_positive(self, *names: str) -> None:
        """Raise ValueError naming the first of the fields ``names`` that is not a finite number > 0."""
        for name in names:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name}={v!r} must be a finite number > 0")

    def validate(self) -> None:
        """Raise ValueError naming the first inadmissible field."""
        if not 0.0 < self.p_amp < self.p_M:
            raise ValueError(f"p_amp={self.p_amp!r} must be in (0, p_M={self.p_M!r}) (Assumption 1: |p| < p_M)")
        self._check_positive("map_h", "map_b", "duration", "theta_h", "noise_std", "mu", "mu_sihd1", "lambda1",
                             "lambda2", "x2_0")
        if not self.hs or any(not (math.isfinite(h) and h > 0) for h in self.hs):
            raise ValueError(f"hs={self.hs!r} must be periods > 0")
        if any(not 0.0 <= th < 1.0 for th in self.thetas) or not self.thetas:
            raise ValueError(f"thetas={self.thetas!r} must be values in [0, 1)")
        if not 0.5 <= self.alpha < 1.0:
            raise ValueError(f"alpha={self.alpha!r} must be in [0.5, 1)")
        self._check_positive("t1_duration", "map_box_scale", "acc_L", "acc_duration_h", "acc_h_noise",
                             "acc_duration_noise", "acc_lambdas_linear")
        if not 0.0 < self.t1_p_fraction <= 1.0:
            raise ValueError(f"t1_p_fraction={self.t1_p_fraction!r} must be in (0, 1] (Assumption 1: |p| <= p_M)")
        if any(not any(math.isclose(h, hp, rel_tol=1e-12) for hp in PAPER) for h in self.t1_periods):
            raise ValueError(f"t1_periods={self.t1_periods!r} must be periods of the paper's Section VI, "
                             f"{sorted(PAPER)}")
        for name in ("t1_periods", "map_hs", "acc_hs"):
            v = getattr(self, name)
            if len(v) < (2 if name == "acc_hs" else 1) or any(not (math.isfinite(h) and h > 0) for h in v):
                raise ValueError(f"{name}={v!r} must be periods > 0 (at least two for a slope)")
        if len(self.acc_eps) < 2 or any(not (math.isfinite(e) and e > 0) for e in self.acc_eps):
            raise ValueError(f"acc_eps={self.acc_eps!r} must be at least two noise amplitudes > 0")
        if not self.acc_pole_gaps or any(not 0.0 < g <= 1.0 for g in self.acc_pole_gaps):
            raise ValueError(f"acc_pole_gaps={self.acc_pole_gaps!r} must be values in (0, 1]")
        if not self.map_orders or any(n not in range(2, 9) for n in self.map_orders) or 2 not in self.map_orders \
                or 3 not in self.map_orders:
            raise ValueError(f"map_orders={self.map_orders!r} must be orders in 2..8, 2 and 3 among them")
        if self.acc_n not in range(3, 9):
            raise ValueError(f"acc_n={self.acc_n!r} must be an order in 3..8 (y' and y'' are measured)")
        if not self.filter_nf or any(nf not in range(0, 9 - self.acc_n) for nf in self.filter_nf):
            raise ValueError(f"filter_nf={self.filter_nf!r} must be filtering orders in 0..{8 - self.acc_n} "
                             f"(n - 1 + nf at most 7)")
        if not (isinstance(self.map_grid, int) and self.map_grid >= 3):
            raise ValueError(f"map_grid={self.map_grid!r} must be an integer >= 3")
        if not (isinstance(self.map_box_samples, int) and self.map_box_samples >= 1):
            raise ValueError(f"map_box_samples={self.map_box_samples!r} must be an integer >= 1")
        if not (isinstance(self.dpi, int) and 10 <= self.dpi <= 1200):
            raise ValueError(f"dpi={self.dpi!r} must be an integer in [10, 1200] (dots per inch of the figures)")

