"""Draw and check Section II and Theorems 1-2: Figs. 1-3 and the error bounds versus h and theta.

``sihd theory [--out DIR] [--force] [--quick]``

Writes to DIR (default ``sihd-theory``):

- ``fig1.png``: z+ versus z of (5) for h*a = 1e-3, h*b = 1.7783,
  alpha = 0.75, with the quarters, the limit cycle (diamonds) and the orbit
  from z0 = 0.2 (the paper's Fig. 1);
- ``fig2.png``: z versus t from z(0) = 1 with bound (9) and the measured
  amplitude (Fig. 2);
- ``fig3.png``: the same curve for alpha = 2 with the diamonds bounding the
  attraction domain, one orbit from inside and one from outside (Fig. 3);
- ``theorem_vs_h.png``: steady-state max|e1| and max|e2| of SIHD-2, SIHD-1,
  the explicit scheme (14) and ImplicitLevant on the double integrator (13)
  versus h, with the bounds of Theorems 1 and 2;
- ``theorem_vs_theta.png``: the same errors versus theta on a noisy input,
  and the settling time on a clean one (the trade-off of Section V);
- ``theory.json``: every number behind the figures.

Python API: :func:`theory_report` (used by ``sihd reproduce``),
:func:`compute` (the results, no files) and :class:`TheoryConfig`.
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import json
import math
import os
import sys
from dataclasses import dataclass

import numpy as np

from .. import theory as T
from ..errors import InputError, OutputExistsError
from ..schemes import SIHD1, SIHD2, ExplicitHomogeneous, ImplicitLevant

__all__ = ["TheoryConfig", "compute", "theory_report", "write_outputs", "add_arguments", "run", "FIGURES",
           "OUTPUT_FILES"]

FIGURES = ("fig1.png", "fig2.png", "fig3.png", "theorem_vs_h.png", "theorem_vs_theta.png")
OUTPUT_FILES = FIGURES + ("theory.json",)
DEFAULT_OUT = "sihd-theory"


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


def compute(cfg: TheoryConfig | None = None) -> dict:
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


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    raise TypeError(f"not JSON-serialisable: {type(o).__name__}")


def _clean(o):
    """NaN/inf -> None so that theory.json is strict JSON."""
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    return o


def write_outputs(results: dict, out_dir, *, force: bool = False) -> dict:
    """Draw the figures and write theory.json into ``out_dir`` (atomically).

    Returns
    -------
    dict
        Output name -> path written.
    """
    from ..io import atomic_write_bytes, atomic_write_text
    from ..plots import theory as P

    out_dir = os.fspath(out_dir)
    paths = {name: os.path.join(out_dir, name) for name in OUTPUT_FILES}
    _check_free(paths, force)
    drawers = {"fig1.png": P.fig1, "fig2.png": P.fig2, "fig3.png": P.fig3,
               "theorem_vs_h.png": P.fig_theorem_vs_h, "theorem_vs_theta.png": P.fig_theorem_vs_theta}
    dpi = 80 if results.get("config", {}).get("quick") else 110
    for name, draw in drawers.items():
        buf = io.BytesIO()
        draw(results, buf, dpi=dpi)
        atomic_write_bytes(paths[name], buf.getvalue(), force=force)
    body = {k: v for k, v in results.items() if k != "series"}
    body["figures"] = {name: name for name in FIGURES}
    text = json.dumps(_clean(body), indent=1, default=_json_default, allow_nan=False)
    atomic_write_text(paths["theory.json"], text + "\n", force=force)
    return paths


def _check_free(paths, force):
    if force:
        return
    for p in paths.values():
        if os.path.lexists(p):
            raise OutputExistsError(f"{p}: already exists (use --force to replace it)")


def theory_report(out_dir, quick: bool = False, *, force: bool = False, config: TheoryConfig | None = None) -> dict:
    """Compute and write the theory figures and theory.json (``sihd theory``).

    Parameters
    ----------
    out_dir : str or os.PathLike
        Directory for the outputs; created if missing.
    quick : bool
        The small configuration (:meth:`TheoryConfig.quick_config`): a few seconds
        once the kernels are compiled.
    force : bool
        Replace existing outputs (otherwise OutputExistsError, raised before any
        computation).
    config : TheoryConfig, optional
        Overrides ``quick``.

    Returns
    -------
    dict
        The results (as in theory.json) with ``"files"``: output name -> path.
    """
    cfg = config if config is not None else (TheoryConfig.quick_config() if quick else TheoryConfig())
    out_dir = os.fspath(out_dir)
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise InputError(f"--out {out_dir}: exists and is not a directory")
    _check_free({n: os.path.join(out_dir, n) for n in OUTPUT_FILES}, force)
    results = compute(cfg)
    os.makedirs(out_dir, exist_ok=True)
    files = write_outputs(results, out_dir, force=force)
    body = {k: v for k, v in results.items() if k != "series"}
    body["files"] = files
    return body


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``sihd theory``."""
    parser.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                        help=f"output directory (default {DEFAULT_OUT}; created if missing)")
    parser.add_argument("--force", action="store_true", help="replace existing outputs")
    parser.add_argument("--quick", action="store_true", help="small configuration (a few seconds)")


def run(args) -> int:
    """Run ``sihd theory``; print where the files are and the key numbers."""
    res = theory_report(args.out, quick=args.quick, force=args.force)
    f2, f3 = res["fig2"], res["fig3"]
    lines = [
        f"Fig. 2: limit-cycle amplitude {f2['amplitude']:.6g}, bound (9) {f2['bound9']:.6g}, "
        f"bound (10) {f2['bound10']:.6g}",
        f"Fig. 3: diamonds at z = {f3['z_minus']:.4g}, {f3['z_plus']:.4g}; converges inside: "
        f"{f3['converges_inside']}, diverges outside: {f3['diverges_outside']}",
    ]
    for key, row in res["theorem2"].items():
        s1 = "n/a" if row["slope_e1"] is None else f"{row['slope_e1']:.2f}"
        s2 = "n/a" if row["slope_e2"] is None else f"{row['slope_e2']:.2f}"
        lines.append(f"{row['label']}: slopes of max|e1|, max|e2| vs h: {s1}, {s2}; "
                     f"status {sorted(set(row['status']))}")
    violated = [k for k, row in res["theorem2"].items() if "violated" in row["status"]]
    for ln in lines:
        print(ln)
    print(f"wrote {len(res['files'])} files to {args.out}")
    if violated:
        print(f"warning: simulation outside the theorem's sets for {violated}", file=sys.stderr)
    return 0
