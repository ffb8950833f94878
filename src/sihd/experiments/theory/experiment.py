"""The computations of the theory report: every number behind Figs. 1-3 and the theorem figures.

:func:`run` takes a :class:`~.config.TheoryConfig` and returns the results
(the content of ``theory.json`` plus the arrays the figures draw); it writes
nothing and formats nothing.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ... import theory as T
from ...schemes import SIHD1, SIHD2, ExplicitHomogeneous, ImplicitLevant
from .config import TheoryConfig

__all__ = ["run", "compute"]


def _levant_gains(cfg):
    L = cfg.levant_L_factor * cfg.p_M
    return {"mu": 1.0, "lambda1": 1.5 * math.sqrt(L), "lambda2": 1.1 * L}


def _schemes(cfg, h):
    """The four schemes of the h sweep, as (key, label, instance)."""
    core = {"alpha": cfg.alpha, "lambda1": cfg.lambda1, "lambda2": cfg.lambda2}
    lev = _levant_gains(cfg)
    return (
        ("SIHD2", "SIHD-2", SIHD2(h=h, mu=cfg.mu, **core)),
        ("SIHD1", "SIHD-1", SIHD1(h=h, mu=cfg.mu_sihd1, **core)),
        ("Explicit", "explicit (14), alpha=1/2", ExplicitHomogeneous(h=h, alpha=0.5, **lev)),
        ("ImplicitLevant", "ImplicitLevant", ImplicitLevant(h=h, **lev)),
    )


def _slope(hs, v):
    """Least-squares slope of log v against log h (None if a value is not positive)."""
    v = np.asarray(v, dtype=np.float64)
    if v.size < 2 or np.any(~(v > 0)):
        return None
    return float(np.polyfit(np.log(hs), np.log(v), 1)[0])


def _section2(cfg):
    """Figs. 1-3: curves, limit cycle, bounds, attraction domain."""
    h, a, b = cfg.map_h, cfg.map_a, cfg.map_b
    lc = T.limit_cycle(h, a, b, cfg.alpha_osc, z0=cfg.z0_fig1)
    b9, b10 = T.bound9(h, a, b, cfg.alpha_osc), T.bound10(h, a, b, cfg.alpha_osc)
    z1 = np.linspace(-1.2, 1.2, 1201)
    zp1 = T.shifted_map(z1, h, a, b, cfg.alpha_osc)
    q1 = T.quarter(z1, zp1)
    orbit1 = T.iterate_map(cfg.z0_fig1, h, a, b, cfg.alpha_osc, 12)
    z2 = T.iterate_map(cfg.z0_fig2, h, a, b, cfg.alpha_osc, cfg.n_fig2)
    lc2 = T.limit_cycle(h, a, b, cfg.alpha_osc, z0=cfg.z0_fig2)

    dom = T.attraction_domain(h, a, b, cfg.alpha_att)
    lim = 1.3 * dom.outer
    z3 = np.linspace(-lim, lim, 1201)
    zp3 = T.shifted_map(z3, h, a, b, cfg.alpha_att)
    near = dom.z_plus if dom.z_plus < -dom.z_minus else dom.z_minus  # the diamond closer to 0
    far = dom.z_minus if near == dom.z_plus else dom.z_plus
    starts = {"inside": [-0.98 * dom.inner, -0.5 * dom.inner, 0.5 * dom.inner, 0.98 * dom.inner],
              # inner < |z0| < outer: the outcome depends on the start (reported, not claimed)
              "between": [1.02 * near, math.copysign(0.5 * (dom.inner + dom.outer), far), 0.99 * far],
              "outside": [1.02 * -dom.outer, 1.02 * dom.outer]}
    fates = {}
    for where, zs in starts.items():
        res = []
        for z0 in zs:
            orb = T.iterate_map(z0, h, a, b, cfg.alpha_att, 2000)
            diverged = not np.isfinite(orb[-1])
            res.append({"z0": float(z0), "diverged": bool(diverged),
                        "final": None if diverged else float(orb[-1])})
        fates[where] = res
    inside_orbit = T.iterate_map(0.9 * dom.z_plus, h, a, b, cfg.alpha_att, 8)
    outside_orbit = T.iterate_map(1.02 * dom.outer, h, a, b, cfg.alpha_att, 3)
    results = {
        "fig1": {
            "h": h, "a": a, "b": b, "ha": h * a, "hb": h * b, "alpha": cfg.alpha_osc, "z0": cfg.z0_fig1,
            "e_eq": T.equilibrium(a, b, cfg.alpha_osc), "z_os1": lc.z_os1, "z_os2": lc.z_os2,
            "amplitude": lc.amplitude, "max_abs": lc.max_abs, "period": lc.period,
            "quarters": {str(k): ("stable" if v else "unstable") for k, v in T.QUARTER_STABLE.items()},
            "curve_quarters": sorted({int(v) for v in q1 if v}),
        },
        "fig2": {
            "z0": cfg.z0_fig2, "n": cfg.n_fig2, "amplitude": lc2.amplitude, "max_abs": lc2.max_abs,
            "z_os1": lc2.z_os1, "z_os2": lc2.z_os2, "bound9": b9, "bound10": b10,
            "amplitude_over_bound9": lc2.amplitude / b9, "transient_steps": lc2.transient,
        },
        "fig3": {
            "alpha": cfg.alpha_att, "e_eq": T.equilibrium(a, b, cfg.alpha_att), "z_minus": dom.z_minus,
            "z_plus": dom.z_plus, "inner": dom.inner, "outer": dom.outer, "slope": dom.slope, "stable": dom.stable,
            "starts": fates,
            "converges_inside": all(not r["diverged"] and abs(r["final"]) < 1e-9 for r in fates["inside"]),
            "diverges_outside": all(r["diverged"] for r in fates["outside"]),
        },
    }
    series = {
        "fig1": {"z": z1, "zp": zp1, "orbit": orbit1},
        "fig2": {"t": np.arange(z2.size) * h, "z": z2},
        "fig3": {"z": z3, "zp": zp3, "inside_orbit": inside_orbit, "outside_orbit": outside_orbit},
    }
    return results, series


def _h_sweep(cfg):
    """Steady-state errors of the four schemes versus h, with the theorems' bounds."""
    out = {}
    hs = [float(h) for h in cfg.hs]
    for h in hs:
        n = max(8, int(round(cfg.duration / h)))
        for key, label, d in _schemes(cfg, h):
            r = T.simulate_error_dynamics(d, cfg.p, cfg.p_M, n)
            row = out.setdefault(key, {"label": label, "params": {k: v for k, v in d.params.items() if k != "h"},
                                       "alignment": r.alignment, "h": [], "max_e1": [], "max_e2": [],
                                       "bound_e1": [], "bound_e2": [], "status": [], "entry_time": []})
            if key == "SIHD1":
                b = r.bounds
                pr = T.theorem1_bounds(h, cfg.lambda1, cfg.lambda2, cfg.mu_sihd1, cfg.alpha, cfg.p_M, "printed")
                e9 = T.theorem1_bounds(h, cfg.lambda1, cfg.lambda2, cfg.mu_sihd1, cfg.alpha, cfg.p_M, "eq9")
                row.setdefault("bound_e1_printed", []).append(pr.e1)
                row.setdefault("bound_e2_printed", []).append(pr.e2)
                row.setdefault("bound_e2_eq9", []).append(e9.e2)
                row["theorem"] = "Theorem 1 (eq10 reading)"
            else:
                b = T.theorem2_bounds(h, cfg.p_M)
                row["theorem"] = "Theorem 2" if key == "SIHD2" else "none (Theorem 2 bounds drawn for reference)"
            row["h"].append(h)
            row["max_e1"].append(r.max_e1)
            row["max_e2"].append(r.max_e2)
            row["bound_e1"].append(b.e1)
            row["bound_e2"].append(b.e2)
            row["status"].append(r.status)
            row["entry_time"].append(r.entry_time)
    for row in out.values():
        row["slope_e1"] = _slope(row["h"], row["max_e1"])
        row["slope_e2"] = _slope(row["h"], row["max_e2"])
        row["within_bounds"] = [bool(m1 <= b1 * (1 + 1e-9) and m2 <= b2 * (1 + 1e-9)) for m1, m2, b1, b2 in
                                zip(row["max_e1"], row["max_e2"], row["bound_e1"], row["bound_e2"])]
    return out


def _theta_sweep(cfg):
    """Noisy steady state and clean settling time of SIHD-1/SIHD-2 versus theta."""
    h = cfg.theta_h
    n = max(8, int(round(cfg.duration / h)))
    noise = np.random.default_rng(cfg.seed).normal(0.0, cfg.noise_std, n)
    core = {"alpha": cfg.alpha, "lambda1": cfg.lambda1, "lambda2": cfg.lambda2}
    out = {}
    for key, label in (("SIHD2", "SIHD-2 (theta1 = theta2 = theta)"), ("SIHD1", "SIHD-1 (theta1 = theta)")):
        row = {"label": label, "theta": [], "max_e1": [], "max_e2": [], "rms_e2": [], "clean_max_e2": [],
               "settling_time": [], "status_clean": []}
        for th in cfg.thetas:
            extra = {"theta1": th, "theta2": th} if key == "SIHD2" else {"theta1": th}
            if key == "SIHD2":
                d = SIHD2(h=h, mu=cfg.mu, **core, **extra)
            else:
                d = SIHD1(h=h, mu=cfg.mu_sihd1, **core, **extra)
            noisy = T.simulate_error_dynamics(d, cfg.p, cfg.p_M, n, noise=noise)
            clean = T.simulate_error_dynamics(d, cfg.p, cfg.p_M, n, x0=(0.0, cfg.x2_0), xhat0=(0.0, 0.0))
            level = cfg.settle_fraction * abs(cfg.x2_0) + clean.max_e2
            inside = np.abs(clean.e2) <= level
            bad = np.flatnonzero(~inside)
            k = None if not inside[-1] else (int(bad[-1] + 1) if bad.size else 0)
            row["theta"].append(float(th))
            row["max_e1"].append(noisy.max_e1)
            row["max_e2"].append(noisy.max_e2)
            row["rms_e2"].append(float(np.sqrt(np.mean(noisy.e2[noisy.steady_start:] ** 2))))
            row["clean_max_e2"].append(clean.max_e2)
            row["settling_time"].append(None if k is None else float(clean.t[k]))
            row["status_clean"].append(clean.status)
        out[key] = row
    b = T.theorem2_bounds(h, cfg.p_M)
    return {"h": h, "noise_std": cfg.noise_std, "bound_e1": b.e1, "bound_e2": b.e2, **out}


def run(cfg: TheoryConfig | None = None) -> dict:
    """Run every computation of ``sihd theory`` and return the results.

    Parameters
    ----------
    cfg : TheoryConfig, optional
        Default: the full configuration.

    Returns
    -------
    dict
        JSON-serialisable results (the content of theory.json) plus the key
        ``"series"`` with the arrays the figures draw (not serialised).
    """
    cfg = TheoryConfig() if cfg is None else cfg
    cfg.validate()
    res, series = _section2(cfg)
    res["theorem2"] = _h_sweep(cfg)
    res["theta"] = _theta_sweep(cfg)
    res["config"] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(cfg).items()}
    res["config"]["p"] = f"{cfg.p_amp:g}*cos(2*pi*{cfg.p_freq:g}*t)"
    res["config"]["levant_gains"] = _levant_gains(cfg)
    res["series"] = series
    return res



#: the name :func:`run` has in the public API of :mod:`sihd.experiments.theory_report`
compute = run
