"""Formatting of the Section VI results: ``table.md``, ``report.md`` and the printed summary.

Every function here takes the results dict of :func:`~.experiment.run` (and,
for the report, the theory results it may hold) and returns text; nothing is
computed.
"""

from __future__ import annotations

import math
import os

from .._text import summary_report
from .config import LABELS, METHODS, OPTIONS, Config, h_name, restarts_of

__all__ = ["table_markdown", "report_markdown", "report", "command_line"]


def _fmt(v, digits=3) -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return f"{v:.{digits}g}"


def table_markdown(res: dict) -> str:
    """``table.md``: the paper's table beside this run's, then in-sample vs held-out."""
    cfg = res["config"]
    src = f"recording `{cfg['data']}`" if cfg.get("data") else "simulated RC circuit (`sihd.signals.rc`)"
    lines = [
        "# Section VI table: the paper's figures beside this run's",
        "",
        f"Data: {src}; seed {cfg['seed']}; SSE = mean square error over the second half (footnote 2), "
        f"(V/s)^2, against the {'measured v_r/(RC) (39)' if cfg['reference'] == 'measured' else 'noiseless derivative'}; "
        "lambda1 = lambda2 = 1e6.",
        "",
        "| h [s] | method | theta1 (paper / run) | theta2 (paper / run) | alpha (paper / run) | mu (paper / run) "
        "| SSE paper | SSE run | normalized paper | normalized run |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in _paper_rows(res):
        pp = r.get("paper_params") or {}
        p = r["params"] if r["method"] != "butterworth" else {}

        def pair(k):
            a, b = pp.get(k), p.get(k)
            if a is None and b is None:
                return "-"
            return f"{_fmt(a)} / {_fmt(b)}"

        lines.append(
            f"| {h_name(r['h'])} | {LABELS[r['method']]} | {pair('theta1')} | {pair('theta2')} | {pair('alpha')} "
            f"| {pair('mu')} | {_fmt(r.get('paper_sse'))} | {_fmt(r['sse'])} | {_fmt(r.get('paper_normalized_sse'))} "
            f"| {_fmt(r['normalized_sse'])} |"
        )
    lines += [
        "",
        "## In-sample (the paper's protocol) and held-out, normalized SSE (Butterworth = 1)",
        "",
        f"In-sample: tuned and scored on the same record. Held-out: `robust_params`, tuned on {_protocol(res)[0]}, "
        f"scored on {_protocol(res)[1]}, which the tuner never saw; the next column scores the in-sample parameters "
        "on the same held-out data"
        + (" (not available for a recording: its in-sample parameters were tuned on the whole file, held-out half "
           "included)" if cfg.get("data") else "")
        + ". \"Paper's parameters\" runs the paper's printed theta, alpha, mu on this run's record.",
        "",
        "| h [s] | method | paper | in-sample | held-out (robust_params) | held-out (in-sample params) "
        "| paper's parameters on this record |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in _paper_rows(res):
        if r["method"] == "butterworth":
            continue
        lines.append(
            f"| {h_name(r['h'])} | {LABELS[r['method']]} | {_fmt(r.get('paper_normalized_sse'))} "
            f"| {_fmt(r['normalized_sse'])} | {_fmt(r['heldout_normalized_sse'])} "
            f"| {_fmt(r['heldout_normalized_sse_of_params'])} | {_fmt(r.get('paper_params_normalized_sse'))} |"
        )
    bounds = _bounds_text(_paper_rows(res))
    if bounds:
        lines += ["", bounds]
    lines += _beyond_table(res)
    lines += ["", f"Produced by `{command_line(cfg)}` in {res['elapsed_s']:.1f} s.", ""]
    return "\n".join(lines)


def _protocol(res: dict) -> tuple[str, str]:
    """What ``robust_params`` were tuned on and what scored them, in words."""
    p = res.get("protocol") or {}
    cfg = res["config"]
    return (p.get("train", f"{cfg.get('robust')} other noise realizations"),
            p.get("heldout", f"{cfg.get('heldout')} fresh noise realizations"))


def _paper_rows(res: dict) -> list[dict]:
    """The rows of the paper's Section VI (Butterworth, SIHD-1, SIHD-2), in order."""
    return [r for r in res["rows"] if not r.get("beyond_paper")]


def _beyond_rows(res: dict) -> list[dict]:
    """The rows beyond the paper (``"beyond_paper": true``), in order."""
    return [r for r in res["rows"] if r.get("beyond_paper")]


def _params_words(r: dict, key: str = "params") -> str:
    """The tuned parameters of a row beyond the paper, in short (the gains lambdas, fixed, left out)."""
    p = r[key]
    if "coefficients" in p:
        c = ", ".join(_fmt(v) for v in p["coefficients"])
        return f"alpha {_fmt(p['alpha'])}, mu {_fmt(p['mu'])}, c = ({c})"
    return ", ".join(f"{k} {_fmt(v)}" for k, v in p.items() if not isinstance(v, (str, list)))


def _saturated_words(r: dict) -> str:
    """``"0, 100, 100 %"``: the share of scored samples where each row of SIHD-n saturates, or '-'."""
    sat = (r.get("regime") or {}).get("rows_saturated")
    if not sat:
        return "-"
    return ", ".join(f"{100 * v:.0f}" for v in sat) + " %"


def _beyond_table(res: dict) -> list[str]:
    """The lines of the table of the rows beyond the paper (none when the run has none)."""
    rows = _beyond_rows(res)
    if not rows:
        return []
    cfg = res["config"]
    names = ", ".join(dict.fromkeys(LABELS[r["method"]] for r in rows))
    orders = sorted({int(r["params"]["n"]) for r in rows if "n" in r["params"]})

    def runs(m):
        k = restarts_of(cfg, m)
        return f"best of {k} optimizer run{'s' if k != 1 else ''}"

    what = []
    if orders:
        m = next(r["method"] for r in rows if "n" in r["params"])
        what.append(
            f" SIHD-n (`sihd.SIHDN`, n = {' and '.join(str(n) for n in orders)}; {runs(m)}): lambdas = 1e6 fixed, "
            "alpha, mu and the poles of the linear in-domain map searched, the result stored as its coefficients "
            "c; every row corrected (gate 'none'). \"Rows saturated\": the share of scored samples where each "
            "row's projector saturates (in-sample parameters).")
    if any(r["method"] == "alpha_beta" for r in rows):
        what.append(f" alpha-beta-gamma (`alpha_beta` with gamma searched; {runs('alpha_beta')}): the position, "
                    "velocity and acceleration tracker, its three gains searched on a log scale.")
    lines = [
        "",
        f"## Beyond the paper: {names}",
        "",
        ("Not in the paper. The same records, reference, normalization and two protocols as above (in-sample: tuned "
         "and scored on the record; held-out: `robust_params` scored on data the tuner never saw), the same "
         "generations and population." + "".join(what)),
        "",
        ("| h [s] | method | SSE in-sample | in-sample | held-out (robust_params) | held-out (in-sample params) "
         "| rows saturated | in-sample parameters |"),
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {h_name(r['h'])} | {LABELS[r['method']]} | {_fmt(r['sse'])} | {_fmt(r['normalized_sse'])} "
            f"| {_fmt(r['heldout_normalized_sse'])} | {_fmt(r['heldout_normalized_sse_of_params'])} "
            f"| {_saturated_words(r)} | {_params_words(r)} |")
    bounds = _bounds_text(rows, beyond=True)
    if bounds:
        lines += ["", bounds]
    return lines


#: what a bound of the search space means for the rows beyond the paper:
#: (SIHD-n or the tracker, parameter name or prefix, words)
_BEYOND_BOUNDS = (
    ("sihdn", "mu", ("for SIHD-n, mu at its upper bound puts every row's threshold far above the error: the rows "
                     "run their linear in-domain map")),
    ("sihdn", "alpha", "for SIHD-n, alpha at 1 - 1/n is the most nonlinear correction, alpha -> 1 the linear map"),
    ("sihdn", "pole_gap", ("a pole gap at its lower bound is a pole of the in-domain map next to the unit circle, "
                           "at its upper bound a pole at 0")),
    ("sihdn", "pole_real_gap", "the real pole next to the unit circle (lower bound) or at -0.5 (upper bound)"),
    ("sihdn", "pole_angle", "a pole angle at 0 makes a pair of poles real, at pi/2 imaginary"),
    ("tracker", "gamma", ("gamma at its lower bound: no acceleration correction to speak of, the two-gain "
                          "alpha-beta tracker")),
)


def _bounds_text(rows: list, beyond: bool = False) -> str:
    """A sentence naming the parameters of ``rows`` that ended on a bound of the search space, or ''."""
    parts = []
    for r in rows:
        for key, what in (("on_bound", "in-sample"), ("robust_on_bound", "robust")):
            if r.get(key):
                parts.append(f"{LABELS[r['method']]} at h = {h_name(r['h'])} s ({what}): {', '.join(r[key])}")
    if not parts:
        return ""
    if beyond:
        names = {("tracker" if r["method"] == "alpha_beta" else "sihdn", n)
                 for r in rows for key in ("on_bound", "robust_on_bound") for n in r.get(key) or ()}
        why = [w for kind, k, w in _BEYOND_BOUNDS if any(c == kind and n.startswith(k) for c, n in names)]
        return ("Ended on a bound of the search space" + (f" ({'; '.join(why)})" if why else "") + ": "
                + "; ".join(parts) + ".")
    return ("Ended on a bound of the search space (alpha -> 1 is the linear observer, alpha -> 0.5 the "
            "super-twisting limit, theta -> 1 the slowest correction): " + "; ".join(parts) + ".")


def command_line(cfg: dict) -> str:
    """The ``sihd reproduce`` command that gives ``cfg`` (options that differ from the defaults)."""
    d = Config().as_dict()
    parts = ["sihd reproduce"]
    for k, opt in OPTIONS.items():
        if k in cfg and cfg[k] != d.get(k) and k != "methods":
            parts.append(f"--{opt} {cfg[k]}")
    return " ".join(parts)


def _row(res, h, m):
    for r in res["rows"]:
        if math.isclose(r["h"], h, rel_tol=1e-12) and r["method"] == m:
            return r
    return None


def _theory_markdown(th: dict) -> list[str]:
    """The theory section of ``report.md`` (figures of ``sihd theory --quick``)."""
    f2 = th["fig2"]
    L = ["", "## Theory (Section II, Theorems 1-2), checked", "",
         "Drawn by the same code as `sihd theory --quick` into `theory/` (see docs/theory.md for the full "
         "configuration).", "", "![fig1](theory/fig1.png) ![fig2](theory/fig2.png) ![fig3](theory/fig3.png)", ""]
    L.append(
        f"Figs. 1-3: the explicit Euler error map (4)-(5) with h*a = 1e-3, h*b = 1.7783. For alpha = 0.75 the "
        f"iteration settles on a limit cycle of amplitude {f2['amplitude']:.4f}, against bound (9) "
        f"{f2['bound9']:.4f} and the looser bound (10) {f2['bound10']:.3g}; for alpha = 2 it converges from "
        "inside the diamonds of Fig. 3 and diverges from outside."
    )
    L += ["", "![theorem_vs_h](theory/theorem_vs_h.png)", ""]
    parts = []
    for name, r in th["theorem2"].items():
        if r.get("slope_e1") is not None and r.get("slope_e2") is not None:
            parts.append(f"{r.get('label', name)}: slopes {r['slope_e1']:.2f} (e1) and {r['slope_e2']:.2f} (e2)")
    L.append(
        "Steady-state errors on the double integrator (13) versus h, with the Theorem 1/2 bounds "
        "(|e2| <= h p_M, |e1| <= h^2 p_M for SIHD-2): " + "; ".join(parts) + "."
    )
    L += ["", "![theorem_vs_theta](theory/theorem_vs_theta.png)", "",
          "The same errors versus theta on a noisy input: a larger theta damps the noise and slows the "
          "convergence (Section V)."]
    return L


def _scope_words(cfg: dict) -> str:
    s, sr = cfg["noise_std"], cfg.get("noise_std_r")
    if sr is None or sr == s:
        noise = f"white Gaussian noise of {s:g} V (standard deviation) on each channel"
    else:
        noise = f"white Gaussian noise of {s:g} V on v_c and {sr:g} V on v_r (standard deviations)"
    q = f", {cfg['bits']}-bit quantization over +-{cfg['full_scale']:g} V" if cfg.get("bits") else ""
    hm = f", {cfg['hum_amplitude']:g} V of {cfg['hum_frequency']:g} Hz hum" if cfg.get("hum_amplitude") else ""
    return noise + q + hm


def report_markdown(res: dict, theory: dict | None = None) -> str:
    """``report.md``: figures embedded, one paragraph per figure."""
    cfg = res["config"]
    hs = sorted({r["h"] for r in res["rows"]})
    sim = not cfg.get("data")
    L = ["# sihd reproduce: the paper's Section VI redone", ""]
    if sim:
        L.append(f"The signal is a simulated series RC circuit (R = {cfg['R']:g} ohm, C = {cfg['C']:g} F, sine of "
                 f"{cfg['amplitude']:g} V at {cfg['omega']:g} rad/s from rest), measured by a scope model adding "
                 f"{_scope_words(cfg)}; seed {cfg['seed']}.")
    else:
        L.append(f"The signal is the recording `{cfg['data']}` (R = {cfg['R']:g} ohm, C = {cfg['C']:g} F; "
                 f"sampling period{'s' if len(hs) > 1 else ''} "
                 + " and ".join(f"{h_name(h)} s" for h in hs)
                 + (f", the second by keeping every {cfg['decimate']}-th sample" if len(hs) > 1 else "") + ").")
    for w in res.get("warnings", []):
        L += ["", f"Warning: {w}."]
    L += ["", f"Command: `{command_line(cfg)}` ({res['elapsed_s']:.1f} s).", "", "## Fig. 4: the measured signal", "",
          "![fig4](fig4.png)", ""]
    if sim:
        L.append(
            f"The capacitor voltage v_c sampled at h = {h_name(hs[0])} s, the signal every differentiator receives. "
            "It starts from rest, so the first periods carry the circuit's transient (time constant RC); the SSE "
            "is taken over the second half, in steady state. The lower panel shows 10 ms of it: the scope noise.")
    else:
        L.append(
            f"The recorded capacitor voltage v_c at h = {h_name(hs[0])} s, the signal every differentiator "
            "receives; the SSE is taken over the second half of the record. The lower panel shows 10 ms of it, "
            "where the measurement noise shows.")
    for i, h in enumerate(hs[:2]):
        fig = 5 + i
        bw, s1, s2 = (_row(res, h, m) for m in METHODS)
        L += ["", f"## Fig. {fig}: derivative estimates at h = {h_name(h)} s", "", f"![fig{fig}](fig{fig}.png)", ""]
        txt = (f"The reference derivative v_r/(RC) and the three estimates of the paper at h = {h_name(h)} s, over the "
               "whole record and zoomed on a crest in the second half. The Butterworth estimate passes the noise above "
               f"{cfg['cutoff']:g} Hz almost unchanged (SSE {_fmt(bw['sse'])} (V/s)^2)")
        parts = []
        for r in (s1, s2):
            if r is not None:
                parts.append(f"{LABELS[r['method']]} has SSE {_fmt(r['sse'])} "
                             f"({_fmt(r['normalized_sse'])} of the Butterworth's)")
        txt += ("; " + "; ".join(parts) if parts else "") + "."
        if s1 is not None:
            txt += (" The tuned differentiators smooth the noise at the price of some lag, visible in the zoom; "
                    "the tuner sets that trade-off.")
        if s1 is not None and s2 is not None and math.isclose(s1["sse"], s2["sse"], rel_tol=0.01):
            txt += (" SIHD-1 and SIHD-2 reach the same SSE to 1 % here (the tuner made them the same observer), so "
                    "one curve hides the other.")
        extra = [r for r in _beyond_rows(res) if math.isclose(r["h"], h, rel_tol=1e-12)]
        if extra:
            txt += (" Beyond the paper, dashed: " + "; ".join(
                f"{LABELS[r['method']]} has SSE {_fmt(r['sse'])} ({_fmt(r['normalized_sse'])} of the Butterworth's)"
                for r in extra) + ".")
        L.append(txt)
    for i, h in enumerate(hs[:2]):
        fig = 7 + i
        L += ["", f"## Fig. {fig}: normalized SSE at h = {h_name(h)} s", "", f"![fig{fig}](fig{fig}.png)", ""]
        bits = []
        for m in ("sihd1", "sihd2"):
            r = _row(res, h, m)
            if r is None:
                continue
            t = (f"{LABELS[m]}: {_fmt(r['normalized_sse'])} in-sample (paper {_fmt(r.get('paper_normalized_sse'))}), "
                 f"{_fmt(r['heldout_normalized_sse'])} held-out with robust tuning")
            if r.get("heldout_normalized_sse_of_params") is not None:
                t += f", {_fmt(r['heldout_normalized_sse_of_params'])} when the in-sample parameters meet new noise"
            bits.append(t)
        txt = "SSE divided by the Butterworth SSE on the same data (Butterworth = 1). " + "; ".join(bits) + "."
        extra = [r for r in _beyond_rows(res) if math.isclose(r["h"], h, rel_tol=1e-12)]
        if extra:
            txt += (" Beyond the paper (the cross-hatched bars in the grey band on the right; no paper figure): "
                    + "; ".join(
                f"{LABELS[r['method']]}: {_fmt(r['normalized_sse'])} in-sample, "
                f"{_fmt(r['heldout_normalized_sse'])} held-out" for r in extra) + ".")
        L.append(txt)
    L += ["", f"## How much survives on unseen {'noise' if sim else 'data'}", "", _survival_text(res)]
    beyond = _beyond_text(res)
    if beyond:
        L += ["", "## Beyond the paper: higher orders and the three-gain tracker", "", beyond]
    L += ["", "## Table", "", table_markdown(res).split("\n", 2)[2]]
    if theory is not None:
        L += _theory_markdown(theory)
    return "\n".join(L) + "\n"


def _a_reduction(normalized: float) -> str:
    """``"a 79 % reduction"`` / ``"an 85 % reduction"`` of a normalized SSE."""
    pct = f"{100 * (1 - normalized):.0f}"
    return f"{'an' if pct.startswith('8') or pct in ('11', '18') else 'a'} {pct} % reduction"


def _beyond_text(res: dict) -> str:
    """Plain words on the rows beyond the paper: each against the held-out SIHD-2 of the same period; or ''."""
    rows = _beyond_rows(res)
    if not rows:
        return ""
    unseen = "data the tuner never saw" if res["config"].get("data") else "noise the tuner never saw"
    out = []
    for h in sorted({r["h"] for r in rows}):
        here = [r for r in rows if math.isclose(r["h"], h, rel_tol=1e-12)]
        ref = _row(res, h, "sihd2")
        parts = []
        for r in here:
            t = (f"{LABELS[r['method']]} reaches {_fmt(r['normalized_sse'])} in-sample and "
                 f"{_fmt(r['heldout_normalized_sse'])} on {unseen}")
            if ref is not None and ref["heldout_normalized_sse"] > 0:
                d = 1.0 - r["heldout_normalized_sse"] / ref["heldout_normalized_sse"]
                t += ((f" ({100 * d:.0f} % below" if d >= 0 else f" ({-100 * d:.0f} % above")
                      + " SIHD-2's held-out figure)")
            sat = (r.get("regime") or {}).get("rows_saturated")
            if sat:
                t += f", its rows saturating on {_saturated_words(r)} of the scored samples"
            parts.append(t)
        head = f"At h = {h_name(h)} s"
        if ref is not None:
            head += (f" (SIHD-2: {_fmt(ref['normalized_sse'])} in-sample, "
                     f"{_fmt(ref['heldout_normalized_sse'])} held-out)")
        txt = head + ": " + "; ".join(parts) + "."
        s3, abg = (next((r for r in here if r["method"] == m), None) for m in ("sihd3", "alpha_beta"))
        if s3 is not None and abg is not None and not any((s3.get("regime") or {}).get("rows_saturated") or [1]) \
                and math.isclose(s3["normalized_sse"], abg["normalized_sse"], rel_tol=0.01):
            txt += (" With no row saturated, SIHD-3 is a three-gain tracker (its c is (alpha, beta, 2 gamma) of the "
                    "alpha-beta-gamma filter), and the two in-sample figures agree to 1 %.")
        out.append(txt)
    return " ".join(out)


def _survival_text(res: dict) -> str:
    """Plain words: the paper's SSE reduction, this run's in-sample and held-out ones (the paper's rows)."""
    data = bool(res["config"].get("data"))
    unseen = "data the tuner never saw" if data else "noise the tuner never saw"
    out = []
    for r in _paper_rows(res):
        if r["method"] == "butterworth":
            continue
        ins, ho, hop = r["normalized_sse"], r["heldout_normalized_sse"], r.get("heldout_normalized_sse_of_params")
        pap = r.get("paper_normalized_sse")
        t = (f"{LABELS[r['method']]} at h = {h_name(r['h'])} s: the paper reports an SSE of "
             f"{_fmt(pap)} of the Butterworth's ({_a_reduction(pap)}); " if pap is not None else
             f"{LABELS[r['method']]} at h = {h_name(r['h'])} s: ")
        t += (f"tuned and scored on this record it reaches {_fmt(ins)} ({100 * (1 - ins):.0f} %), and on {unseen} "
              f"{_fmt(ho)} ({100 * (1 - ho):.0f} %)")
        if hop is not None:
            t += f"; the in-sample parameters on that same data give {_fmt(hop)}"
        if pap is not None and pap < 1.0:
            frac = (1.0 - ho) / (1.0 - pap)
            where = "On unseen data" if data else "On unseen noise"
            if frac <= 0.0:
                t += f". {where} nothing of the paper's reduction survives: it does no better than the Butterworth"
            elif frac < 1.0:
                t += f". {where} {100 * frac:.0f} % of the paper's reduction survives"
            else:
                t += (f". {where} the whole of the paper's reduction survives (it does at least as well as the "
                      "paper's in-sample figure)")
        out.append(t + ".")
    return " ".join(out)


@summary_report(out="The output directory: a last line names it and the files written there (``theory/`` when "
                    "``results`` holds the theory results).")
def report(results: dict, *, out=None) -> str:
    """The one-screen summary ``sihd reproduce`` prints at the end of a run."""
    res = results
    L = [f"sihd reproduce: Section VI, seed {res['config']['seed']}, {res['elapsed_s']:.1f} s"]
    L.append(f"{'h [s]':>7} {'method':<12} {'SSE':>9} {'norm':>7} {'paper':>7} {'held-out':>9}  params")
    for r in _paper_rows(res):
        p = "" if r["method"] == "butterworth" else " ".join(
            f"{k}={v:.4g}" for k, v in r["params"].items() if not k.startswith("lambda"))
        L.append(f"{h_name(r['h']):>7} {LABELS[r['method']]:<12} {r['sse']:>9.4g} {r['normalized_sse']:>7.4f} "
                 f"{_fmt(r.get('paper_normalized_sse')):>7} {r['heldout_normalized_sse']:>9.4f}  {p}")
        if r.get("on_bound"):
            L.append(f"{'':>21}warning: in-sample tuning ended on a search bound: {', '.join(r['on_bound'])}")
        if r.get("robust_on_bound"):
            L.append(f"{'':>21}warning: robust tuning ended on a search bound: {', '.join(r['robust_on_bound'])}")
    beyond = _beyond_rows(res)
    if beyond:
        L.append("beyond the paper (no paper figure):")
        L.append(f"{'h [s]':>7} {'method':<16} {'SSE':>9} {'norm':>7} {'held-out':>9}  params")
        for r in beyond:
            L.append(f"{h_name(r['h']):>7} {LABELS[r['method']]:<16} {r['sse']:>9.4g} {r['normalized_sse']:>7.4f} "
                     f"{r['heldout_normalized_sse']:>9.4f}  {_params_words(r)}")
            for key, what in (("on_bound", "in-sample"), ("robust_on_bound", "robust")):
                if r.get(key):
                    L.append(f"{'':>25}{what} tuning ended on a search bound: {', '.join(r[key])}")
    if out:
        figs = "fig4-8.png" if len({r["h"] for r in res["rows"]}) > 1 else "fig4,5,7.png"
        L.append(f"outputs in {os.fspath(out)}: results.json table.md report.md {figs} data_h*.csv train_h*.csv "
                 "heldout_h*.csv" + (" theory/" if "theory" in res else ""))
    return "\n".join(L)
