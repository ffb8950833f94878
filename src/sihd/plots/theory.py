"""Figures of ``sihd theory``: Figs. 1-3 of the paper, the theorem checks and the arbitrary-order analysis.

Every function takes the results dict of
:func:`sihd.experiments.theory.run` (with its ``"series"``) and a
path or binary file, and draws; nothing is recomputed here. Matplotlib runs
on the Agg backend.
"""

from __future__ import annotations

import numpy as np

from ._mpl import pyplot, save

__all__ = ["fig1", "fig2", "fig3", "fig_theorem_vs_h", "fig_theorem_vs_theta", "fig_in_domain_map", "fig_accuracy",
           "fig_filtering"]

_COLORS = {"SIHD2": "tab:blue", "SIHD1": "tab:green", "Explicit": "tab:red", "ImplicitLevant": "tab:purple"}
_MARKERS = {"SIHD2": "o", "SIHD1": "s", "Explicit": "^", "ImplicitLevant": "v"}
#: floor drawn for errors at rounding level (log axes cannot show 0)
_FLOOR = 1e-16


def _quarters(ax, lim):
    """Shade the quarters cut by the diagonals (red lines) and number them."""
    s = np.array([-lim, lim])
    ax.plot(s, s, color="red", lw=1.0)
    ax.plot(s, -s, color="red", lw=1.0)
    unstable = dict(color="tab:red", alpha=0.07, lw=0)
    stable = dict(color="tab:green", alpha=0.07, lw=0)
    ax.fill([0, -lim, lim], [0, lim, lim], **unstable)  # 1: top
    ax.fill([0, -lim, -lim], [0, lim, -lim], **stable)  # 2: left
    ax.fill([0, -lim, lim], [0, -lim, -lim], **unstable)  # 3: bottom
    ax.fill([0, lim, lim], [0, -lim, lim], **stable)  # 4: right
    for q, (x, y), kind in ((1, (0, 0.8), "unstable"), (2, (-0.8, 0), "stable"),
                            (3, (0, -0.8), "unstable"), (4, (0.8, 0), "stable")):
        ax.text(x * lim, y * lim, f"quarter {q}\n{kind}", ha="center", va="center", fontsize=7, color="0.3")


def _map_figure(s):
    """A square figure of the curve z+(z) of (5) from the series ``s``, over the quarters; (fig, ax, lim).

    ``lim`` is the largest |z| of the curve, the half-width of both axes.
    """
    lim = float(np.max(np.abs(s["z"])))
    fig, ax = pyplot().subplots(figsize=(5.2, 5.2), layout="constrained")
    _quarters(ax, lim)
    ax.plot(s["z"], s["zp"], color="tab:blue", lw=1.5, label="z+ (5)")
    return fig, ax, lim


def _map_save(fig, ax, lim, title, target, dpi):
    """Axes of :func:`_map_figure` with the zero lines, the title and the legend; write the figure."""
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.axhline(0, color="0.6", lw=0.5)
    ax.axvline(0, color="0.6", lw=0.5)
    ax.set_xlabel("z")
    ax.set_ylabel("z+")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    save(fig, target, dpi=dpi, format="png")


def fig1(res: dict, target, dpi: int = 110) -> None:
    """Fig. 1: z+ versus z of (5) for alpha = 0.75, quarters, limit cycle and orbit from z0."""
    r, s = res["fig1"], res["series"]["fig1"]
    fig, ax, lim = _map_figure(s)
    orb = s["orbit"]
    ax.plot(orb[:-1], orb[1:], "o:", color="0.3", lw=0.6, ms=2.5, label="orbit (z_k, z_k+1) from z0")
    ax.plot([orb[0]], [orb[1]], "o", color="k", ms=6, label=f"z0 = {r['z0']:g}")
    ax.plot([r["z_os1"]], [r["z_os2"]], "D", color="green", ms=7, label=f"z_os1 = {r['z_os1']:.4f}")
    ax.plot([r["z_os2"]], [r["z_os1"]], "D", color="magenta", ms=7, label=f"z_os2 = {r['z_os2']:.4f}")
    _map_save(fig, ax, lim, f"Fig. 1: h*a = {r['ha']:g}, h*b = {r['hb']:g}, alpha = {r['alpha']:g}\n"
                            f"limit cycle of period {r['period']}, amplitude {r['amplitude']:.4f}", target, dpi)


def fig2(res: dict, target, dpi: int = 110) -> None:
    """Fig. 2: z versus t from z(0) = 1, with bound (9) and the measured amplitude."""
    plt = pyplot()
    r, s = res["fig2"], res["series"]["fig2"]
    fig, ax = plt.subplots(figsize=(6.4, 3.4), layout="constrained")
    ax.plot(s["t"], s["z"], ".-", color="tab:blue", lw=0.8, ms=3, label="z (5)")
    for sign in (1, -1):
        ax.axhline(sign * r["bound9"], color="tab:orange", ls="--", lw=1,
                   label="bound (9)" if sign > 0 else None)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("z")
    ax.set_title(f"Fig. 2: z(0) = {r['z0']:g}; measured amplitude {r['amplitude']:.4f}, "
                 f"bound (9) = {r['bound9']:.4f}, bound (10) = {r['bound10']:.3g}", fontsize=8)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    save(fig, target, dpi=dpi, format="png")


def fig3(res: dict, target, dpi: int = 110) -> None:
    """Fig. 3: z+ versus z for alpha = 2, the diamonds of the attraction domain, two orbits."""
    r, s = res["fig3"], res["series"]["fig3"]
    fig, ax, lim = _map_figure(s)
    ax.plot([r["z_minus"]], [-r["z_minus"]], "D", color="green", ms=7, label=f"diamond z = {r['z_minus']:.4f}")
    ax.plot([r["z_plus"]], [-r["z_plus"]], "D", color="magenta", ms=7, label=f"diamond z = {r['z_plus']:.4f}")
    for key, color, lab in (("inside_orbit", "0.2", "from inside: converges"),
                            ("outside_orbit", "tab:red", "from outside: diverges")):
        orb = s[key][np.isfinite(s[key])]
        ax.plot(orb[:-1], orb[1:], "o:", color=color, ms=3, lw=0.7, label=lab)
    _map_save(fig, ax, lim, f"Fig. 3: alpha = {r['alpha']:g}; e_eq stable (slope {r['slope']:.3f}),\n"
                            f"converges for |z| < {r['inner']:.3f}, diverges for |z| > {r['outer']:.3f}", target, dpi)


def _floor(v):
    a = np.array([np.nan if x is None else x for x in v], dtype=np.float64)
    return np.where(a > _FLOOR, a, _FLOOR)


def fig_theorem_vs_h(res: dict, target, dpi: int = 110) -> None:
    """Steady-state max|e1|, max|e2| versus h on log-log axes, with Theorem 1/2 bounds."""
    plt = pyplot()
    rows = res["theorem2"]
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 5.4), layout="constrained")
    for ax, k, unit in ((axes[0], "e1", "unit of y"), (axes[1], "e2", "unit of y / s")):
        h = np.asarray(rows["SIHD2"]["h"])
        bottom = 1e-3 * float(np.min(rows["SIHD2"][f"bound_{k}"]))
        for key, row in rows.items():
            v = _floor(row[f"max_{k}"])
            if np.all(v <= 1e-8 * np.asarray(row[f"bound_{k}"])):
                # exact up to rounding: drawn on the bottom edge, the true values in the label
                lab = f"{row['label']}: exact on (13), max {np.max(v):.1e} (rounding), drawn at the axis"
                ax.loglog(np.asarray(row["h"]), np.full(v.size, 1.3 * bottom), marker=_MARKERS[key],
                          color=_COLORS[key], lw=0, ms=5, label=lab, clip_on=False)
            else:
                ax.loglog(np.asarray(row["h"]), v, marker=_MARKERS[key], color=_COLORS[key], lw=1, ms=4,
                          label=row["label"])
        ax.set_ylim(bottom=bottom)
        ax.loglog(h, rows["SIHD2"][f"bound_{k}"], "k--", lw=1.2,
                  label=f"Theorem 2: {'h^2' if k == 'e1' else 'h'}*p_M (slope {2 if k == 'e1' else 1})")
        s1 = rows["SIHD1"]
        ax.loglog(h, s1[f"bound_{k}"], color="tab:green", ls="-.", lw=1, label="Theorem 1, exponents restored")
        if f"bound_{k}_printed" in s1:
            ax.loglog(h, s1[f"bound_{k}_printed"], color="tab:green", ls=":", lw=1,
                      label="Theorem 1 as printed (22)-(23)")
        ax.set_xlabel("h (s)")
        ax.set_ylabel(f"steady-state max|{k}| ({unit})")
        ax.grid(alpha=0.3, which="both")
    handles, labels = axes[0].get_legend_handles_labels()
    labels = [lab.replace("h^2*p_M (slope 2)", "h^2*p_M (left, slope 2), h*p_M (right, slope 1)") for lab in labels]
    h2, l2 = axes[1].get_legend_handles_labels()
    labels = [lab.replace("ImplicitLevant:", "ImplicitLevant e1:") for lab in labels]
    for hd, lab in zip(h2, l2):  # the rounding-level values differ between panels
        if "exact on (13)" in lab:
            labels.append(lab.replace("ImplicitLevant:", "ImplicitLevant e2:"))
            handles.append(hd)
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=7)
    cfg = res["config"]
    fig.suptitle(f"Errors on the double integrator (13), p(t) = {cfg['p']}, p_M = {cfg['p_M']:g}\n"
                 f"SIHD: alpha = {cfg['alpha']:g}, lambda1 = {cfg['lambda1']:g}, lambda2 = {cfg['lambda2']:g}, "
                 f"theta = 0, mu = {cfg['mu']:g} (SIHD-2), {cfg['mu_sihd1']:g} (SIHD-1); "
                 f"Levant gains {cfg['levant_gains']['lambda1']:.3g}, {cfg['levant_gains']['lambda2']:.3g}",
                 fontsize=8)
    save(fig, target, dpi=dpi, format="png")


def fig_theorem_vs_theta(res: dict, target, dpi: int = 110) -> None:
    """Noise/convergence trade-off of Section V: noisy steady-state errors and clean settling time vs theta."""
    plt = pyplot()
    th = res["theta"]
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.9), layout="constrained")
    for key in ("SIHD2", "SIHD1"):
        row = th[key]
        x = np.asarray(row["theta"])
        c, m = _COLORS[key], _MARKERS[key]
        axes[0].semilogy(x, _floor(row["max_e1"]), marker=m, color=c, lw=1, label=row["label"])
        axes[1].semilogy(x, _floor(row["max_e2"]), marker=m, color=c, lw=1, label=f"{row['label']}: max")
        axes[1].semilogy(x, _floor(row["rms_e2"]), marker=m, color=c, lw=1, ls="--", label=f"{row['label']}: rms")
        st = np.array([np.nan if v is None else v for v in row["settling_time"]], dtype=np.float64)
        axes[2].plot(x, st, marker=m, color=c, lw=1, label=row["label"])
    axes[0].axhline(th["bound_e1"], color="k", ls="--", lw=1, label="h^2*p_M (Theorem 2, theta = 0, clean)")
    axes[1].axhline(th["bound_e2"], color="k", ls="--", lw=1, label="h*p_M (Theorem 2, theta = 0, clean)")
    axes[0].set_ylabel("noisy steady-state max|e1|")
    axes[1].set_ylabel("noisy steady-state |e2|")
    axes[2].set_ylabel("clean settling time (s)")
    for ax in axes:
        ax.set_xlabel("theta")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6.5)
    axes[2].set_title("missing point: not settled within the run", fontsize=7)
    fig.suptitle(f"Section V trade-off at h = {th['h']:g} s, noise std {th['noise_std']:g}", fontsize=9)
    save(fig, target, dpi=dpi, format="png")


def _plain_log_axes(ax):
    """Major grid only and no minor ticks on log axes: the minor tick locators of log axes cost more than the
    rest of these figures together."""
    ax.minorticks_off()
    ax.grid(alpha=0.3, which="major")


def _radius_panel(ax, sl, s):
    """The spectral radius over a coefficient plane, its unit level (the stable set's edge) and the deadbeat point."""
    a, b, R = s["a"], s["b"], s["radius"]
    img = ax.imshow(np.minimum(R, 2.0), origin="lower", extent=(a[0], a[-1], b[0], b[-1]), aspect="auto",
                    cmap="viridis", vmin=0.0, vmax=2.0, interpolation="nearest")
    ax.contour(a, b, R, levels=[1.0], colors="white", linewidths=1.5)
    na, nb = sl["axes"]
    idx = {f"c{q + 1}": q for q in range(sl["n"])}
    dead = sl["deadbeat"]
    ax.plot([dead[idx[na]]], [dead[idx[nb]]], "*", color="red", ms=11, label="deadbeat")
    ax.set_xlabel(na)
    ax.set_ylabel(nb)
    fixed = ", ".join(f"{k} = {v:g}" for k, v in sl["fixed"].items())
    ax.set_title(f"n = {sl['n']}{': ' + fixed if fixed else ''}; white line: radius 1, stable inside "
                 f"({100 * sl['stable_fraction']:.1f} % of the plane)", fontsize=8)
    return img


def fig_in_domain_map(res: dict, target, dpi: int = 110) -> None:
    """SIHD-n's in-domain map: its spectral radius over the n = 2 plane and an n = 3 slice; stable fractions vs n."""
    plt = pyplot()
    r, s = res["in_domain"], res["series"]["in_domain"]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), gridspec_kw={"width_ratios": [1, 1, 1.1]})
    fig.subplots_adjust(left=0.05, right=0.98, bottom=0.12, top=0.86, wspace=0.3)
    for ax, key in zip(axes[:2], ("2", "3")):
        sl = r["slices"][key]
        img = _radius_panel(ax, sl, s[key])
        tri = np.array(sl["stable_triangle"] + sl["stable_triangle"][:1])
        ax.plot(tri[:, 0], tri[:, 1], "k--", lw=1, label=f"Jury: {sl['stable_set']}")
        ax.legend(fontsize=7, loc="upper right")
    fig.colorbar(img, ax=axes[:2], label="spectral radius of M(c) (clipped at 2)", shrink=0.9, pad=0.02)
    ax = axes[2]
    n = np.array([o["n"] for o in r["orders"]])
    floor = 0.5 / r["box_samples"]
    for key, lab, m in (("box_fraction", f"box 0 <= c <= {r['box_scale']:g} c_deadbeat", "o"),
                        ("theta_cube_fraction", "theta cube, c = (1 - theta) c_deadbeat", "s")):
        v = np.array([o[key] for o in r["orders"]], dtype=np.float64)
        line, = ax.semilogy(n, np.where(v > 0, v, np.nan), marker=m, lw=1, label=f"stable fraction of the {lab}")
        if np.any(v == 0):
            ax.semilogy(n[v == 0], np.full(int(np.sum(v == 0)), floor), marker=m, lw=0, mfc="none",
                        color=line.get_color(), label=f"none of {r['box_samples']} samples stable (drawn at "
                                                      f"{floor:.1g})")
    ax.semilogy(n, [o["theta_limit"] for o in r["orders"]], "k^-", lw=1,
                label="theta limit: a common theta below it is stable")
    ax.set_xlabel("model order n")
    ax.set_ylabel("fraction / theta")
    _plain_log_axes(ax)
    ax.legend(fontsize=6.5, loc="lower left")
    ax.set_title("the stable set shrinks with n", fontsize=8)
    fig.suptitle("In-domain error map of SIHD-n, M(c) = P (I - c e_1^T): its spectrum does not depend on h "
                 f"(largest deviation over h in [{min(r['hs']):g}, {max(r['hs']):g}] s: "
                 f"{max(o['spectrum_h_deviation'] for o in r['orders']):.1e})", fontsize=9)
    save(fig, target, dpi=dpi, format="png")


_ACC_STYLE = {"Levant": ("tab:red", "o"), "SIHDN_deadbeat": ("tab:blue", "s"), "SIHDN_poles05": ("tab:cyan", "D"),
              "SIHDN_default": ("tab:green", "^"), "SIHDN_tuned": ("tab:purple", "v")}


def _slope_text(v):
    return "n/a" if v is None else f"{v:.2f}"


def fig_accuracy(res: dict, target, dpi: int = 110) -> None:
    """Errors of y' and y'' on sin t versus h (noise-free) and versus the noise amplitude, Levant and SIHD-n."""
    plt = pyplot()
    acc = res["accuracy"]
    fig, axes = plt.subplots(2, 2, figsize=(11.5, 9.0))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.17, top=0.94, wspace=0.22, hspace=0.28)
    handles = []
    for key, row in acc["rows"].items():
        color, m = _ACC_STYLE.get(key, ("0.3", "x"))
        vs_h, vs_eps = [], []
        for i, (k, name) in enumerate((("d1", "y'"), ("d2", "y''"))):
            if f"err_{k}_h" in row:
                axes[i, 0].loglog(row["h"], _floor(row[f"err_{k}_h"]), marker=m, color=color, lw=1)
                vs_h.append(f"{name} {_slope_text(row[f'slope_{k}_h'])}")
            line, = axes[i, 1].loglog(row["eps"], _floor(row[f"err_{k}_eps"]), marker=m, color=color, lw=1)
            vs_eps.append(f"{name} {_slope_text(row[f'slope_{k}_eps'])}")
        slopes = (f"vs h {', '.join(vs_h)}; " if vs_h else "") + f"vs eps {', '.join(vs_eps)}"
        line.set_label(f"{row['label']}; slopes {slopes}")
        handles.append(line)
    for i, name in enumerate(("y'", "y''")):
        axes[i, 0].set_xlabel("h (s), noise-free")
        axes[i, 1].set_xlabel(f"noise amplitude eps (uniform), h = {acc['h_noise']:g} s")
        for ax in axes[i]:
            ax.set_ylabel(f"steady-state max error of {name}")
            _plain_log_axes(ax)
    fig.legend(handles=handles, loc="lower center", ncol=1, fontsize=7.5, frameon=False)
    fig.suptitle(f"Accuracy on y = {acc['signal']}, n = {acc['n']} states, started on the true state; Levant's "
                 f"estimates compared at t_(k+1), SIHD-n's at t_k", fontsize=9)
    save(fig, target, dpi=dpi, format="png")


def fig_filtering(res: dict, target, dpi: int = 110) -> None:
    """Levant's filtering differentiator: y' and y'' errors versus the noise amplitude for each filtering order."""
    plt = pyplot()
    fl = res["filtering"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.24, top=0.91, wspace=0.22)
    handles = []
    for row in fl["rows"].values():
        lab = "Levant's differentiator (nf = 0)" if row["nf"] == 0 else f"filtering, nf = {row['nf']}"
        for (k, name), ax in zip((("d1", "y'"), ("d2", "y''")), axes):
            line, = ax.loglog(fl["eps"], _floor(row[f"err_{k}"]), marker="o^sv"[row["nf"] % 4], lw=1,
                              color=f"C{row['nf']}")
        line.set_label(f"{lab}; slopes: y' {_slope_text(row['slope_d1'])}, y'' {_slope_text(row['slope_d2'])}")
        handles.append(line)
    for (k, name), ax in zip((("d1", "y'"), ("d2", "y''")), axes):
        ax.set_xlabel("noise amplitude eps (uniform)")
        ax.set_ylabel(f"steady-state max error of {name}")
        _plain_log_axes(ax)
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=7.5, frameon=False)
    fig.suptitle(f"Filtering differentiator, n = {fl['n']}, L = {fl['L']:g}, h = {fl['h']:g} s, y = sin t + noise",
                 fontsize=9)
    save(fig, target, dpi=dpi, format="png")
