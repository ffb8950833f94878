"""Formatting of the theory report's results: the summary ``sihd theory`` prints.

Every function here takes the results of :func:`~.experiment.run` and
returns text; nothing is computed.
"""

from __future__ import annotations

import os

from .._text import summary_report
from .config import OUTPUT_FILES

__all__ = ["report", "summary_lines", "in_domain_lines", "accuracy_lines", "filtering_lines", "theorem1_paper_lines"]


def _s(v, fmt=".2f"):
    return "n/a" if v is None else format(v, fmt)


@summary_report(out="The output directory: a last line says how many files were written there.")
def report(results: dict, *, out=None) -> str:
    """The summary ``sihd theory`` prints at the end of a run: :func:`summary_lines`, one per line."""
    lines = summary_lines(results)
    if out is not None:
        lines.append(f"wrote {len(OUTPUT_FILES)} files to {os.fspath(out)}")
    return "\n".join(lines)


def summary_lines(res: dict) -> list[str]:
    """The key numbers of a run, one line each: Figs. 2-3, the slopes of the h sweep, then the parts below."""
    f2, f3 = res["fig2"], res["fig3"]
    lines = [
        f"Fig. 2: limit-cycle amplitude {f2['amplitude']:.6g}, bound (9) {f2['bound9']:.6g}, "
        f"bound (10) {f2['bound10']:.6g}",
        f"Fig. 3: diamonds at z = {f3['z_minus']:.4g}, {f3['z_plus']:.4g}; converges inside: "
        f"{f3['converges_inside']}, diverges outside: {f3['diverges_outside']}",
    ]
    for row in res["theorem2"].values():
        lines.append(f"{row['label']}: slopes of max|e1|, max|e2| vs h: {_s(row['slope_e1'])}, {_s(row['slope_e2'])}; "
                     f"status {sorted(set(row['status']))}")
    parts = (("theorem1_paper", theorem1_paper_lines), ("in_domain", in_domain_lines),
             ("accuracy", accuracy_lines), ("filtering", filtering_lines))
    for key, part in parts:
        if key in res:
            lines += part(res)
    return lines


def theorem1_paper_lines(res: dict) -> list[str]:
    """Theorem 1 as printed (22)-(23) against SIHD-1 at the paper's periods, one line per case."""
    t1 = res["theorem1_paper"]
    c = t1["circuit"]
    lines = [f"Theorem 1 at the paper's periods: RC circuit p_M = max|d^2 v_c/dt^2| = {c['p_M']:.6g} V/s^2 "
             f"(at t = {c['t_of_p_M']:g} s; steady-state amplitude {c['steady_amplitude']:.6g})"]
    for r in t1["rows"]:
        lines.append(f"  h = {r['h']:g} s, alpha = {r['alpha']:g}, mu = {r['mu']:g}, p = {r['p']}: conditions "
                     f"{'hold' if r['conditions_hold'] else 'FAIL'}; max|e2| = {r['max_e2']:.4g} V/s, printed bound "
                     f"{r['bound_e2_printed']:.4g} (x{r['ratio_e2_printed']:.3f}), restored {r['bound_e2_eq10']:.4g} "
                     f"(x{r['ratio_e2_eq10']:.3f})")
    return lines


def in_domain_lines(res: dict) -> list[str]:
    """SIHD-n's in-domain map: deadbeat coefficients, radii, stable fractions, one line per order."""
    r = res["in_domain"]

    def pct(f):
        return f"{100 * f:.3g} %" if f > 0 else f"none of {r['box_samples']} samples"

    lines = [f"SIHD-n in-domain map M(c) = P (I - c e_1^T); stable fractions of the box 0 <= c <= "
             f"{r['box_scale']:g} c_deadbeat and of the theta cube [0, 1)^n:"]
    for o in r["orders"]:
        lines.append(f"  n = {o['n']}: deadbeat c = ({', '.join(f'{v:.4g}' for v in o['deadbeat'])}), radius "
                     f"{o['radius_deadbeat']:.1e} (max|M^n| {o['nilpotency']:.1e}); stable: "
                     f"{pct(o['box_fraction'])} of the box, {pct(o['theta_cube_fraction'])} of the "
                     f"theta cube, common theta < {o['theta_limit']:.4g}; spectrum over h within "
                     f"{o['spectrum_h_deviation']:.1e}")
    for sl in r["slices"].values():
        fixed = "".join(f", {k} = {v:g}" for k, v in sl["fixed"].items())
        lines.append(f"  n = {sl['n']} plane ({', '.join(sl['axes'])}{fixed}): {100 * sl['stable_fraction']:.2f} % "
                     f"of the grid stable (exact {100 * sl['exact_fraction']:.2f} %: {sl['stable_set']})")
    return lines


def accuracy_lines(res: dict) -> list[str]:
    """The log-log slopes of the y' and y'' errors on sin t, one line per scheme."""
    acc = res["accuracy"]
    lines = [f"Accuracy on {acc['signal']} (n = {acc['n']}): slopes of the y', y'' errors"]
    for row in acc["rows"].values():
        vs_h = (f"vs h {_s(row['slope_d1_h'])}, {_s(row['slope_d2_h'])}; " if "slope_d1_h" in row else "")
        lines.append(f"  {row['label']}: {vs_h}vs eps {_s(row['slope_d1_eps'])}, {_s(row['slope_d2_eps'])}")
    return lines


def filtering_lines(res: dict) -> list[str]:
    """The filtering differentiator's y' error against the noise amplitude: a table, one row per amplitude."""
    fl = res["filtering"]
    keys = list(fl["rows"])
    lines = [f"Filtering differentiator (n = {fl['n']}, h = {fl['h']:g} s): max|y' error| vs eps",
             "  eps       " + "".join(f"nf = {fl['rows'][k]['nf']:<8d}" for k in keys)]
    for i, e in enumerate(fl["eps"]):
        lines.append(f"  {e:<9.2g} " + "".join(f"{fl['rows'][k]['err_d1'][i]:<13.4g}" for k in keys))
    lines.append("  slopes    " + "".join(f"{_s(fl['rows'][k]['slope_d1']):<13s}" for k in keys))
    return lines

