"""Figures of ``sihd bench``, drawn from its results (never recomputing them).

:func:`draw_all` returns PNG bytes per file name; the caller writes them.
"""

from __future__ import annotations

import io
import math

import numpy as np

from ._mpl import pyplot, save

__all__ = ["draw_all", "excerpts", "rmse_vs_noise", "accuracy_vs_delay", "throughput"]


def _png(fig) -> bytes:
    buf = io.BytesIO()
    save(fig, buf, format="png", dpi=110, bbox_inches="tight")
    return buf.getvalue()


def _methods(res):
    return list(res["config"]["methods"])


def _colors(methods):
    plt = pyplot()
    cmap = plt.get_cmap("tab20")
    return {m: cmap(i % 20) for i, m in enumerate(methods)}


def excerpts(res) -> bytes:
    """Estimate versus reference, an excerpt of the first held-out record of each signal."""
    plt = pyplot()
    ex = res["excerpts"]
    names = list(ex)
    rows = {(r["signal"], r["method"]): r for r in res["rows"]}
    ncol = 2 if len(names) > 1 else 1
    nrow = max(1, math.ceil(len(names) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(6.5 * ncol, 2.6 * nrow), squeeze=False)
    wanted = list(res["config"].get("excerpt_methods", ()))
    col = _colors(_methods(res))
    for ax, name in zip(axes.ravel(), names):
        e = ex[name]
        ref = np.asarray(e["reference"])
        n = ref.size
        w = min(n // 4, 400)
        i0 = n // 2
        t = (np.arange(i0, i0 + w)) * e["h"]
        ax.plot(t, ref[i0:i0 + w], color="k", lw=1.6, label="reference")
        best = min((r for (s, _m), r in rows.items() if s == name), key=lambda r: r["rank"])["method"]
        show = [m for m in dict.fromkeys(wanted + [best]) if m in e["estimates"]]
        for m in show:
            ax.plot(t, np.asarray(e["estimates"][m])[i0:i0 + w], lw=0.9, color=col.get(m),
                    label=m + (" (best)" if m == best else ""))
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("t (s)")
        lo, hi = np.min(ref[i0:i0 + w]), np.max(ref[i0:i0 + w])
        pad = 0.5 * (hi - lo) + 1e-12
        ax.set_ylim(lo - pad, hi + pad)
        ax.legend(fontsize=6, loc="upper right")
    for ax in axes.ravel()[len(names):]:
        ax.set_visible(False)
    fig.suptitle("derivative estimate vs reference (held-out record, excerpt)", fontsize=10)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 1.0 - 0.25 / (2.6 * nrow)))
    return _png(fig)


def rmse_vs_noise(res) -> bytes:
    """Held-out RMSE versus noise level on the RC signals, one panel per period."""
    plt = pyplot()
    rc = {n: i for n, i in res["signals"].items() if i["kind"] == "rc"}
    hs = sorted({i["h"] for i in rc.values()})
    fig, axes = plt.subplots(1, max(1, len(hs)), figsize=(5.5 * max(1, len(hs)), 3.6), squeeze=False)
    col = _colors(_methods(res))
    for ax, h in zip(axes.ravel(), hs):
        names = sorted((n for n, i in rc.items() if i["h"] == h), key=lambda n: rc[n]["noise_std"])
        noise = [rc[n]["noise_std"] for n in names]
        for m in _methods(res):
            v = [next((r["rmse"] for r in res["rows"] if r["signal"] == n and r["method"] == m), np.nan)
                 for n in names]
            ls = "-" if m in ("sihd1", "sihd2") else "--"
            ax.plot(noise, v, ls, marker="o", ms=3, color=col[m], label=m, lw=1.8 if ls == "-" else 0.9)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("noise std (V)")
        ax.set_ylabel("held-out RMSE (V/s)")
        ax.set_title(f"RC circuit, h = {h:g} s", fontsize=9)
    if not hs:
        axes[0, 0].text(0.5, 0.5, "no RC signal in this run", ha="center", va="center")
    else:
        axes.ravel()[-1].legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return _png(fig)


def accuracy_vs_delay(res) -> bytes:
    """nRMSE versus effective delay (ms), every (signal, method)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    col = _colors(_methods(res))
    for m in _methods(res):
        rs = [r for r in res["rows"] if r["method"] == m and math.isfinite(r["nrmse"])]
        if rs:
            ax.scatter([1e3 * r["delay_s"] for r in rs], [r["nrmse"] for r in rs], s=22 if m.startswith("sihd") else 12,
                       color=col[m], label=m, marker="o" if m.startswith("sihd") else "x")
    ax.set_yscale("log")
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_xlabel("effective delay (ms, symmetric log scale)")
    ax.set_ylabel("held-out nRMSE")
    ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
    ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title("accuracy vs delay (lower and closer to 0 is better; above the dotted line a method "
                 "is worse than zero and its delay means little)", fontsize=8)
    fig.tight_layout()
    return _png(fig)


def throughput(res) -> bytes:
    """Median throughput (samples/s) per method, single channel."""
    plt = pyplot()
    ms = _methods(res)
    v = []
    for m in ms:
        x = [r["throughput"] for r in res["rows"] if r["method"] == m and math.isfinite(r["throughput"])]
        v.append(float(np.median(x)) if x else np.nan)
    fig, ax = plt.subplots(figsize=(7, 3.8))
    col = _colors(ms)
    ax.barh(range(len(ms)), v, color=[col[m] for m in ms])
    ax.set_yticks(range(len(ms)))
    ax.set_yticklabels(ms, fontsize=7)
    ax.set_xscale("log")
    ax.set_xlabel("samples/s (median over signals, process() on one channel)")
    ax.invert_yaxis()
    fig.tight_layout()
    return _png(fig)


def draw_all(res) -> dict[str, bytes]:
    """Every figure of the benchmark: file name -> PNG bytes."""
    return {"excerpts.png": excerpts(res), "rmse_vs_noise.png": rmse_vs_noise(res),
            "accuracy_vs_delay.png": accuracy_vs_delay(res), "throughput.png": throughput(res)}
