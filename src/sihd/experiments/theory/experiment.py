"""The computations of the theory report: every number behind Figs. 1-3, the theorem and the arbitrary-order figures.

:func:`run` takes a :class:`~.config.Config` and returns the results
(the content of ``theory.json`` plus the arrays the figures draw); it writes
nothing and formats nothing.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ... import theory as T
from ...published import PAPER
from ...schemes import SIHD1, SIHD2, SIHDN, ExplicitHomogeneous, ImplicitLevant, Levant, LevantFiltering, design
from ...signals import rc
from .config import Config

__all__ = ["run"]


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


# ---------------------------------------------------------------- Theorem 1 at the paper's periods
def _rc_curvature(t):
    """``d^2 v_c/dt^2`` (V/s^2) of the RC circuit at times ``t`` (s): from ``RC v_c' = v_in - v_c``,
    ``RC v_c'' = A omega cos(omega t) - v_c'``."""
    tau = rc.R_DEFAULT * rc.C_DEFAULT
    _, _, dv = rc.rc_response(t)
    return (rc.AMPLITUDE_DEFAULT * rc.OMEGA_DEFAULT * np.cos(rc.OMEGA_DEFAULT * np.asarray(t)) - dv) / tau


def _paper_period(h):
    return next(hp for hp in PAPER if math.isclose(h, hp, rel_tol=1e-12))


def _theorem1_paper(cfg):
    """Theorem 1 as printed (22)-(23) against SIHD-1 at the paper's periods, with the RC circuit's p_M."""
    tau = rc.R_DEFAULT * rc.C_DEFAULT
    A, w = rc.AMPLITUDE_DEFAULT, rc.OMEGA_DEFAULT
    t = np.linspace(0.0, cfg.t1_duration, int(round(cfg.t1_duration * 1e5)) + 1)  # a 10 us grid
    pp = np.abs(_rc_curvature(t))
    k = int(np.argmax(pp))
    p_M = float(pp[k])
    circuit = {"R": rc.R_DEFAULT, "C": rc.C_DEFAULT, "tau": tau, "omega": w, "amplitude": A,
               "duration": cfg.t1_duration, "p_M": p_M, "t_of_p_M": float(t[k]),
               # v_c'(0) = 0, so v_c''(0) = A omega / RC, the largest value (the start of the transient)
               "p_M_closed_form": A * w / tau,
               "steady_amplitude": A * w * w / math.sqrt(1.0 + (w * tau) ** 2)}
    rows = []
    for h in cfg.t1_periods:
        prm = PAPER[_paper_period(h)]["sihd1"]["params"]
        gains = {"alpha": prm["alpha"], "mu": prm["mu"], "lambda1": cfg.lambda1, "lambda2": cfg.lambda2}
        d = SIHD1(h=h, theta1=0.0, **gains)
        n = int(round(cfg.t1_duration / h))
        for kind, p in (("constant", cfg.t1_p_fraction * p_M), ("circuit", _rc_curvature)):
            sims = {rd: T.simulate_error_dynamics(d, p, p_M, n, reading=rd) for rd in T.THEOREM1_READINGS}
            bnd = {rd: T.theorem1_bounds(h, cfg.lambda1, cfg.lambda2, prm["mu"], prm["alpha"], p_M, reading=rd)
                   for rd in T.THEOREM1_READINGS}
            r = sims["eq10"]
            row = {"h": h, **gains, "theta1": 0.0, "perturbation": kind,
                   "p": (f"{cfg.t1_p_fraction:g} p_M" if kind == "constant" else "d^2 v_c/dt^2 of the circuit"),
                   "n": n, "e2M": r.e2M, "conditions": {c.name: bool(c.holds) for c in r.conditions.conditions},
                   "conditions_hold": bool(r.conditions.holds), "max_e1": r.max_e1, "max_e2": r.max_e2}
            for rd in T.THEOREM1_READINGS:
                row[f"bound_e1_{rd}"] = bnd[rd].e1
                row[f"bound_e2_{rd}"] = bnd[rd].e2
                row[f"ratio_e2_{rd}"] = r.max_e2 / bnd[rd].e2
                row[f"status_{rd}"] = sims[rd].status
            row["exceeds_printed"] = bool(r.max_e2 > bnd["printed"].e2)
            rows.append(row)
    return {"circuit": circuit, "p_fraction": cfg.t1_p_fraction, "rows": rows}


# ---------------------------------------------------------------- SIHD-n's in-domain map
#: the coefficient planes drawn: n = 2 (c1, c2) and n = 3 at c1 = 1 (c2, c3), each axis as (lo, hi)
_SLICES = {2: {"fixed": {}, "axes": (("c1", -0.5, 2.5), ("c2", -0.5, 4.5))},
           3: {"fixed": {"c1": 1.0}, "axes": (("c2", -0.25, 2.25), ("c3", -0.5, 4.5))}}
#: the stable set of each plane, in words and as the triangle's vertices
_STABLE_SETS = {2: ("0 < c1 < 2, c2 > 0, 2 c1 + c2 < 4", [[0.0, 0.0], [2.0, 0.0], [0.0, 4.0]]),
                3: ("c3 > 0, c2 < 2, c3 < 2 c2", [[0.0, 0.0], [2.0, 0.0], [2.0, 4.0]])}


def _slice(n, G):
    spec = _SLICES[n]
    (na, a0, a1), (nb, b0, b1) = spec["axes"]
    a, b = np.linspace(a0, a1, G), np.linspace(b0, b1, G)
    A, B = np.meshgrid(a, b)  # rows: b, columns: a
    C = np.zeros((A.size, n))
    idx = {f"c{q + 1}": q for q in range(n)}
    for name, v in spec["fixed"].items():
        C[:, idx[name]] = v
    C[:, idx[na]], C[:, idx[nb]] = A.ravel(), B.ravel()
    R = T.spectral_radii(C).reshape(G, G)
    dead = design.deadbeat_coefficients(n)
    out = {"n": n, "fixed": spec["fixed"], "axes": [na, nb], "box": [[a0, a1], [b0, b1]], "grid": G,
           "stable_fraction": float(np.mean(R < 1.0)), "deadbeat": dead.tolist(),
           "radius_min": float(np.min(R)), "radius_max": float(np.max(R))}
    # Both stable sets are triangles of area 4 (the Jury conditions on the characteristic polynomial):
    # n = 2: l^2 + (c1 + c2 - 2) l + 1 - c1; n = 3 at c1 = 1: l (l^2 + (c2 + c3/2 - 2) l + 1 - c2 + c3/2)
    out["exact_fraction"] = 4.0 / ((a1 - a0) * (b1 - b0))
    out["stable_set"] = _STABLE_SETS[n][0]
    out["stable_triangle"] = _STABLE_SETS[n][1]
    return out, {"a": a, "b": b, "radius": R}


def _in_domain(cfg):
    """Deadbeat coefficients, spectral radii over the coefficient space, stable fractions, h-independence."""
    orders = []
    for n in cfg.map_orders:
        dead = design.deadbeat_coefficients(n)
        M = design.in_domain_map(dead)
        probe = np.linspace(0.2, 0.8, n)  # distinct real poles: a well-conditioned spectrum
        orders.append({
            "n": n, "deadbeat": dead.tolist(),
            "radius_deadbeat": design.spectral_radius(dead),
            "nilpotency": float(np.max(np.abs(np.linalg.matrix_power(M, n)))),
            "radius_default": design.spectral_radius(design.coefficients_for_poles(np.full(n, 0.5))),
            "box_fraction": T.stable_fraction(np.zeros(n), cfg.map_box_scale * dead, cfg.map_box_samples,
                                              seed=cfg.map_seed + n),
            "theta_cube_fraction": T.stable_fraction(np.zeros(n), dead, cfg.map_box_samples,
                                                     seed=cfg.map_seed + 100 + n),
            "theta_limit": T.theta_limit(n),
            "probe_poles": probe.tolist(),
            "spectrum_h_deviation": T.spectrum_deviation_over_h(design.coefficients_for_poles(probe), cfg.map_hs),
        })
    slices, series = {}, {}
    for n in (2, 3):
        slices[str(n)], series[str(n)] = _slice(n, cfg.map_grid)
    res = {"orders": orders, "slices": slices, "box_scale": cfg.map_box_scale, "box_samples": cfg.map_box_samples,
           "hs": [float(h) for h in cfg.map_hs]}
    return res, series


# ---------------------------------------------------------------- accuracy on sin t
def _sine_run(make, lead, cfg, hs=None, eps=None):
    """Errors of y', y'' (columns) on sin t: noise-free over ``hs`` or noisy over ``eps`` at acc_h_noise."""
    if hs is not None:
        E = [T.sine_errors(make(h), cfg.acc_duration_h, lead=lead)[:2] for h in hs]
    else:
        E = [T.sine_errors(make(cfg.acc_h_noise), cfg.acc_duration_noise, lead=lead, eps=e, seed=cfg.acc_seed)[:2]
             for e in eps]
    return np.array(E)


def _accuracy_row(label, lead, make, cfg, noise_free=True):
    hs, eps = [float(h) for h in cfg.acc_hs], [float(e) for e in cfg.acc_eps]
    d = make(cfg.acc_h_noise)
    row = {"label": label, "lead": lead, "params": {k: v for k, v in d.params.items() if k != "h"}}
    if noise_free:
        Eh = _sine_run(make, lead, cfg, hs=hs)
        row.update({"h": hs, "err_d1_h": Eh[:, 0].tolist(), "err_d2_h": Eh[:, 1].tolist(),
                    "slope_d1_h": _slope(hs, Eh[:, 0]), "slope_d2_h": _slope(hs, Eh[:, 1])})
    En = _sine_run(make, lead, cfg, eps=eps)
    row.update({"eps": eps, "err_d1_eps": En[:, 0].tolist(), "err_d2_eps": En[:, 1].tolist(),
                "slope_d1_eps": _slope(eps, En[:, 0]), "slope_d2_eps": _slope(eps, En[:, 1])})
    return row


def _accuracy(cfg):
    """Levant's differentiator and SIHD-n on sin t: errors and log-log slopes against h and the noise amplitude."""
    n, L, lin = cfg.acc_n, cfg.acc_L, cfg.acc_lambdas_linear
    rows = {
        "Levant": _accuracy_row(f"Levant, n = {n}, L = {L:g}", 0, lambda h: Levant(h=h, n=n, L=L), cfg),
        "SIHDN_deadbeat": _accuracy_row(f"SIHD-{n}, deadbeat, lambdas = {lin:g} (linear)", 0,
                                        lambda h: SIHDN(h=h, n=n, poles=0.0, lambdas=lin), cfg),
        "SIHDN_poles05": _accuracy_row(f"SIHD-{n}, poles 0.5, lambdas = {lin:g} (linear)", 0,
                                       lambda h: SIHDN(h=h, n=n, poles=0.5, lambdas=lin), cfg),
        "SIHDN_default": _accuracy_row(f"SIHD-{n}, defaults (poles 0.5, lambdas 1e6)", 0,
                                       lambda h: SIHDN(h=h, n=n), cfg),
    }
    # poles placed for the noise: all n at 1 - gap, the best gap of the grid per amplitude and derivative
    gaps = [float(g) for g in cfg.acc_pole_gaps]
    eps = [float(e) for e in cfg.acc_eps]
    E = np.array([_sine_run(lambda h, g=g: SIHDN(h=h, n=n, poles=1.0 - g, lambdas=lin), 0, cfg, eps=eps)
                  for g in gaps])  # (gaps, eps, 2)
    best = np.argmin(E, axis=0)  # (eps, 2)
    tuned = {"label": f"SIHD-{n}, all poles at 1 - gap, the best gap per noise amplitude (linear)", "lead": 0,
             "params": {"n": n, "lambdas": lin}, "gaps": gaps, "eps": eps}
    for j, key in ((0, "d1"), (1, "d2")):
        err = E[best[:, j], np.arange(len(eps)), j]
        tuned[f"best_gap_{key}"] = [gaps[i] for i in best[:, j]]
        tuned[f"err_{key}_eps"] = err.tolist()
        tuned[f"slope_{key}_eps"] = _slope(eps, err)
    rows["SIHDN_tuned"] = tuned
    return {"signal": "sin t", "n": n, "L": L, "h_noise": cfg.acc_h_noise, "duration_h": cfg.acc_duration_h,
            "duration_noise": cfg.acc_duration_noise, "seed": cfg.acc_seed, "noise": "uniform in [-eps, eps]",
            "rows": rows}


def _filtering(cfg, acc):
    """Levant's filtering differentiator: the y', y'' errors against the noise amplitude for each filtering order."""
    n, L = cfg.acc_n, cfg.acc_L
    eps = [float(e) for e in cfg.acc_eps]
    rows = {}
    for nf in cfg.filter_nf:
        if nf == 0:  # Levant's differentiator itself, on the same records
            lev = acc["rows"]["Levant"]
            E = np.array([lev["err_d1_eps"], lev["err_d2_eps"]]).T
            gains = Levant(h=cfg.acc_h_noise, n=n, L=L).gains
        else:
            E = _sine_run(lambda h, nf=nf: LevantFiltering(h=h, n=n, L=L, nf=nf), 0, cfg, eps=eps)
            gains = LevantFiltering(h=cfg.acc_h_noise, n=n, L=L, nf=nf).gains
        rows[str(nf)] = {"nf": nf, "gains": list(gains), "err_d1": E[:, 0].tolist(), "err_d2": E[:, 1].tolist(),
                         "slope_d1": _slope(eps, E[:, 0]), "slope_d2": _slope(eps, E[:, 1])}
    i = int(np.argmax(eps))
    base = acc["rows"]["Levant"]["err_d1_eps"][i]
    ratio = {k: r["err_d1"][i] / base for k, r in rows.items()}
    return {"n": n, "L": L, "h": cfg.acc_h_noise, "duration": cfg.acc_duration_noise, "eps": eps, "rows": rows,
            "largest_eps": eps[i], "ratio_d1_at_largest": ratio,
            "better_at_largest": {k: bool(v < 1.0) for k, v in ratio.items() if k != "0"}}


def run(config: Config | None = None) -> dict:
    """Run every computation of ``sihd theory`` and return the results (nothing is written).

    Parameters
    ----------
    config : Config, optional
        Default: the full configuration (:meth:`Config.quick` is the small one).

    Returns
    -------
    dict
        JSON-serialisable results (the content of theory.json) plus the key
        ``"series"`` with the arrays the figures draw (not serialised).
    """
    cfg = Config() if config is None else config
    cfg.validate()
    res, series = _section2(cfg)
    res["theorem2"] = _h_sweep(cfg)
    res["theta"] = _theta_sweep(cfg)
    res["theorem1_paper"] = _theorem1_paper(cfg)
    res["in_domain"], series["in_domain"] = _in_domain(cfg)
    res["accuracy"] = _accuracy(cfg)
    res["filtering"] = _filtering(cfg, res["accuracy"])
    res["config"] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(cfg).items()}
    res["config"]["p"] = f"{cfg.p_amp:g}*cos(2*pi*{cfg.p_freq:g}*t)"
    res["config"]["levant_gains"] = _levant_gains(cfg)
    res["series"] = series
    return res
