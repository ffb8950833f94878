"""Figures 4-8 of the paper, redrawn from the results of ``sihd reproduce``.

Every function takes the results dict of
:func:`sihd.experiments.reproduce.run` (with its ``"series"``) and
draws; nothing is recomputed here. Matplotlib runs on the Agg backend.
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..methods import get_method
from ._mpl import pyplot, save

__all__ = ["draw_all", "fig_signal", "fig_estimates", "fig_bars", "LABELS"]

_COLORS = {"butterworth": "tab:orange", "sihd1": "tab:green", "sihd2": "tab:blue", "sihd3": "tab:purple",
           "sihd4": "tab:red", "alpha_beta": "tab:brown"}
#: the paper's curves first, then those beyond the paper (dashed, and in a grey band of the bar charts)
_ORDER = ("butterworth", "sihd1", "sihd2", "sihd3", "sihd4", "alpha_beta")
#: rows not named by their method class's ``label``: the paper's Butterworth baseline is not a registered
#: method, and the tracker's row searches the acceleration gain its class fixes at 0
_OWN_LABELS = {"butterworth": "Butterworth", "alpha_beta": "alpha-beta-gamma"}
#: the name of each row in the figures and in the reports of ``sihd reproduce``
LABELS = {m: _OWN_LABELS[m] if m in _OWN_LABELS else get_method(m).label for m in _ORDER}
_BEYOND_NOTE = " (beyond the paper)"


def _beyond(rows: list, h: float) -> set:
    """Methods whose row at ``h`` is marked ``beyond_paper``."""
    return {r["method"] for r in rows if r.get("beyond_paper") and math.isclose(r["h"], h, rel_tol=1e-12)}


def fig_signal(series: dict, path: str) -> None:
    """Fig. 4: the measured v_c versus time, and a 10 ms zoom on the noise."""
    plt = pyplot()
    t, v = series["t"], series["v_c"]
    fig, (ax, az) = plt.subplots(2, 1, figsize=(7, 5), layout="constrained", height_ratios=(2, 1))
    ax.plot(t, v, lw=0.6, color="k")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("v_c (V)")
    ax.set_title(f"Fig. 4: measured v_c, h = {series['h']:g} s")
    ax.grid(alpha=0.3)
    n = t.size
    k0 = int(0.75 * n)
    k1 = min(n, k0 + max(20, int(round(0.01 / series["h"]))))
    az.plot(t[k0:k1], v[k0:k1], ".-", ms=2, lw=0.5, color="k")
    az.set_xlabel("time (s)")
    az.set_ylabel("v_c (V)")
    az.set_title("zoom: the scope noise", fontsize=9)
    az.grid(alpha=0.3)
    save(fig, path, dpi=110)


def _crest(ref: np.ndarray) -> int:
    n = ref.size
    i0 = n // 2
    return i0 + int(np.argmax(ref[i0:]))


def fig_estimates(series: dict, rows: list, path: str, number: int) -> None:
    """Figs. 5-6: the reference derivative and the three estimates, with a zoom."""
    plt = pyplot()
    t, ref = series["t"], series["reference"]
    h = series["h"]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.5, 6.5), layout="constrained")
    a1.plot(t, ref, color="k", lw=0.8, label="reference v_r/(RC)")
    sse = {r["method"]: r["normalized_sse"] for r in rows if math.isclose(r["h"], h, rel_tol=1e-12)}
    beyond = _beyond(rows, h)
    methods = [m for m in _ORDER if m in series["estimates"]]
    for m in methods:
        a1.plot(t, series["estimates"][m], lw=0.7, color=_COLORS[m], alpha=0.85, ls="--" if m in beyond else "-",
                label=f"{LABELS[m]} (normalized SSE {sse.get(m, float('nan')):.3g})"
                + (_BEYOND_NOTE if m in beyond else ""))
    a1.set_xlabel("time (s)")
    a1.set_ylabel("dv_c/dt (V/s)")
    a1.set_title(f"Fig. {number}: differentiated signals, h = {h:g} s")
    a1.legend(fontsize=7 if not beyond else 6, loc="upper right", ncol=1 if not beyond else 2)
    a1.grid(alpha=0.3)
    k = _crest(ref)
    w = max(10, int(round(0.02 / h)))
    sl = slice(max(0, k - w), min(t.size, k + w))
    a2.plot(t[sl], ref[sl], ".-", color="k", lw=0.8, ms=2, label="reference")
    if "reference_true" in series:
        a2.plot(t[sl], series["reference_true"][sl], "--", color="0.5", lw=0.8, label="noiseless dv_c/dt")
    for m in methods:
        a2.plot(t[sl], series["estimates"][m][sl], lw=1.0, color=_COLORS[m], ls="--" if m in beyond else "-",
                label=LABELS[m] + (_BEYOND_NOTE if m in beyond else ""))
    a2.set_xlabel("time (s)")
    a2.set_ylabel("dv_c/dt (V/s)")
    a2.set_title("zoom on a crest in the second half (the scored part)")
    a2.legend(fontsize=7)
    a2.grid(alpha=0.3)
    save(fig, path, dpi=110)


def fig_bars(rows: list, h: float, path: str, number: int) -> None:
    """Figs. 7-8: normalized SSE bars, in-sample and held-out, with the paper's values.

    The rows beyond the paper come last, in a grey band labelled "beyond the
    paper", their bars edged in black and cross-hatched.
    """
    plt = pyplot()
    rs = [r for r in rows if math.isclose(r["h"], h, rel_tol=1e-12)]
    rs = [r for r in rs if not r.get("beyond_paper")] + [r for r in rs if r.get("beyond_paper")]
    nb = sum(1 for r in rs if r.get("beyond_paper"))
    fig, ax = plt.subplots(figsize=(6 + 0.9 * nb, 3.8), layout="constrained")
    x = np.arange(len(rs))
    ins = [r["normalized_sse"] for r in rs]
    ho = [r["heldout_normalized_sse"] for r in rs]
    b1 = ax.bar(x - 0.2, ins, 0.38, color=[_COLORS[r["method"]] for r in rs], label="in-sample (paper protocol)")
    b2 = ax.bar(x + 0.2, ho, 0.38, color=[_COLORS[r["method"]] for r in rs], alpha=0.45, hatch="//",
                label="held-out (robust tuning)")
    for bars in (b1, b2):
        for b, r in zip(bars, rs):
            if r.get("beyond_paper"):
                b.set_hatch(b.get_hatch() + "xx" if b.get_hatch() else "xx")
                b.set_edgecolor("k")
    if nb:
        ax.axvspan(len(rs) - nb - 0.5, len(rs) - 0.5, color="0.9", zorder=0)
        ax.text(len(rs) - nb / 2 - 0.5, 1.0, "beyond the paper", transform=ax.get_xaxis_transform(), ha="center",
                va="top", fontsize=8, style="italic")
    for bars, vals in ((b1, ins), (b2, ho)):
        for b, v in zip(bars, vals):
            ax.text(b.get_x() + b.get_width() / 2, v, f"{v:.3g}", ha="center", va="bottom", fontsize=7)
    pap = [r.get("paper_normalized_sse") for r in rs]
    if any(p is not None for p in pap):
        ax.scatter([xi for xi, p in zip(x, pap) if p is not None], [p for p in pap if p is not None],
                   marker="D", color="k", zorder=3, label="paper")
    ax.set_xticks(x, [LABELS[r["method"]] for r in rs])
    ax.set_ylabel("SSE / SSE(Butterworth)")
    ax.set_title(f"Fig. {number}: normalized SSE, h = {h:g} s")
    ax.set_ylim(0, 1.15 * max(max(ins), max(ho), 1.0))
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, axis="y")
    save(fig, path, dpi=110)


def draw_all(res: dict, out_dir: str) -> list[str]:
    """Draw fig4..fig8 into ``out_dir``; return the file names.

    Fig. 4 uses the first sampling period; Figs. 5/7 the first and 6/8 the
    second. With a single period (a recording too short to decimate) Figs. 6
    and 8 are not drawn.
    """
    series = res["series"]
    rows = res["rows"]
    s1 = series[0]
    fig_signal(s1, os.path.join(out_dir, "fig4.png"))
    fig_estimates(s1, rows, os.path.join(out_dir, "fig5.png"), 5)
    fig_bars(rows, s1["h"], os.path.join(out_dir, "fig7.png"), 7)
    names = ["fig4.png", "fig5.png", "fig7.png"]
    if len(series) > 1:
        s2 = series[1]
        fig_estimates(s2, rows, os.path.join(out_dir, "fig6.png"), 6)
        fig_bars(rows, s2["h"], os.path.join(out_dir, "fig8.png"), 8)
        names += ["fig6.png", "fig8.png"]
    return sorted(names)
