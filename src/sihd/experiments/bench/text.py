"""Formatting of the benchmark's results: the leaderboard (CSV and markdown), the docs page, the summary.

Every function here takes the results dict of :func:`~.experiment.run` and
returns text; nothing is computed beyond ordering and ratios for the words.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os

import numpy as np

from .._text import summary_report
from ...methods import REGISTRY
from .config import SIHD_METHODS
from .experiment import overall_ranking

__all__ = ["leaderboard_csv", "leaderboard_markdown", "docs_markdown", "command_line", "report",
           "CSV_METRICS"]


#: the metric columns of leaderboard.csv, in order
CSV_METRICS = ("rank", "rmse", "rmse_sd", "nrmse", "sse", "peak_error", "delay", "delay_s", "rmse_delay_compensated",
               "noise_gain", "throughput", "train_rmse", "train_sse")


def _g(v, d=3):
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return str(int(v))
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "nan"
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    return f"{v:.{d}g}"


def leaderboard_csv(res: dict) -> str:
    """One row per signal x method: every metric, then the tuned parameters (JSON)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(("signal", "method") + CSV_METRICS + ("params",))
    for r in res["rows"]:
        w.writerow([r["signal"], r["method"]] + [repr(r[k]) if isinstance(r[k], float) else r[k] for k in CSV_METRICS]
                   + [json.dumps(r["params"], sort_keys=True)])
    return buf.getvalue()


def _params_text(r):
    """The searched parameters of a row, and those a searched name stands for (Levant's L for L_root);
    fixed ones are in leaderboard.csv."""
    keep = set(r.get("searched") or r["params"])
    cls = REGISTRY.get(r["method"])
    if cls is not None:
        keep |= {cls.search_stands_for[name] for name in keep if name in cls.search_stands_for}
    return ", ".join(f"{k}={_g(v, 4)}" for k, v in sorted(r["params"].items()) if k in keep)


def leaderboard_markdown(res: dict) -> str:
    """Per-signal ranking (best first) and the overall rank by median normalized RMSE."""
    rows = res["rows"]
    L = ["# sihd benchmark leaderboard", "",
         f"Run {res['date']} ({res['config']['label']} grid, {res['elapsed_s']:.0f} s, sihd {res['version']}). "
         "Held-out scores (records the tuner never saw); RMSE in signal unit per second, "
         "RMSE ± its standard deviation over the held-out records; "
         "nRMSE = RMSE / RMS of the reference (1 = the zero estimator), delay in samples.", "",
         "## Overall rank (median normalized RMSE over signals)", "",
         "| rank | method | median nRMSE | worst nRMSE | signals won |", "|---:|---|---:|---:|---:|"]
    for i, (m, med, worst, wins) in enumerate(overall_ranking(rows), 1):
        L.append(f"| {i} | `{m}` | {_g(med, 4)} | {_g(worst)} | {wins} |")
    for sname, info in res["signals"].items():
        rs = sorted((r for r in rows if r["signal"] == sname), key=lambda r: r["rank"])
        L += ["", f"## `{sname}`", "",
              f"h = {_g(info['h'])} s, noise std {_g(info['noise_std'])}, trained on {info['train']}, "
              f"held out: {', '.join(info['heldout'])}." +
              (f" Tach aligned with gain {info['gain']:.4f} and lag {info['lag']} samples, fitted on "
               "identification_tacho.mat only." if "gain" in info else ""), "",
              "| rank | method | RMSE | train RMSE | nRMSE | peak err | delay | RMSE delay-comp. | noise gain (1/s) "
              "| samples/s | tuned parameters |",
              "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
        for r in rs:
            sd = f" ± {_g(r['rmse_sd'], 2)}" if r.get("rmse_sd") else ""
            L.append(f"| {r['rank']} | `{r['method']}` | {_g(r['rmse'])}{sd} | {_g(r['train_rmse'])} | {_g(r['nrmse'])} "
                     f"| {_g(r['peak_error'])} | {r['delay']} | {_g(r['rmse_delay_compensated'])} "
                     f"| {_g(r['noise_gain'])} | {_g(r['throughput'], 2)} | {_params_text(r)} |")
    if res.get("offline"):
        L += ["", "## Offline reference (non-causal, PyNumDiff; not ranked)", "",
              "These smoothers see the whole record (past and future samples): they are not online "
              "differentiators and are shown only as a reference for what offline processing reaches.", "",
              "| signal | method | RMSE | train RMSE | nRMSE | tuned parameters |", "|---|---|---:|---:|---:|---|"]
        for r in res["offline"]:
            L.append(f"| `{r['signal']}` | `{r['method']}` | {_g(r['rmse'])} | {_g(r['train_rmse'])} "
                     f"| {_g(r['nrmse'])} | {_params_text(r)} |")
    if res.get("skipped"):
        L += ["", "## Skipped", ""]
        for s in res["skipped"]:
            L.append(f"- {s['kind']} {({k: v for k, v in s.items() if k not in ('kind', 'reason')}) or ''}: "
                     f"{s['reason']}")
    return "\n".join(L) + "\n"


def _sihd_verdict(res: dict) -> list[str]:
    """Sentences saying where SIHD wins and where it loses."""
    out = []
    by = {}
    for r in res["rows"]:
        by.setdefault(r["signal"], {})[r["method"]] = r
    for sname, rs in by.items():
        best = min(rs.values(), key=lambda r: r["rank"])
        sihd = [rs[m] for m in SIHD_METHODS if m in rs]
        if not sihd:
            continue
        sb = min(sihd, key=lambda r: r["rank"])
        if sb["rank"] == 1:
            nxt = sorted((r for r in rs.values() if r["method"] not in SIHD_METHODS), key=lambda r: r["rank"])
            extra = f" (best other: `{nxt[0]['method']}`, RMSE {_g(nxt[0]['rmse'], 4)})" if nxt else ""
            narrow = bool(nxt) and nxt[0]["rmse"] <= 1.01 * sb["rmse"]
            word = "**SIHD wins, by less than 1 %**" if narrow else "**SIHD wins**"
            out.append(f"- `{sname}`: {word} (`{sb['method']}`, RMSE {_g(sb['rmse'], 4)}){extra}.")
        else:
            ratio = sb["rmse"] / best["rmse"] if best["rmse"] > 0 else math.inf
            verdict = "**tie** (within 1 %)" if ratio <= 1.01 else "**SIHD loses**"
            out.append(f"- `{sname}`: {verdict}: best is `{best['method']}` (RMSE {_g(best['rmse'], 4)}); "
                       f"best SIHD `{sb['method']}` ranks {sb['rank']} with RMSE {_g(sb['rmse'], 4)} "
                       f"({ratio:.3f} x the best).")
    if "servo_experiment3" in by and "sihd2" in by["servo_experiment3"]:
        rs = by["servo_experiment3"]
        best = min(rs.values(), key=lambda r: r["rank"])
        s2 = rs["sihd2"]
        out.append(f"- On the servo, the tuner only sees `identification_tacho` (steady speeds, noisy tach): "
                   f"tuned there, `sihd2` smooths with an effective delay of {s2['delay']} samples on "
                   f"`experiment3` (training RMSE {_g(s2['train_rmse'])}, held-out {_g(s2['rmse'])}); "
                   f"the best, `{best['method']}`, has a delay of {best['delay']} samples. A method tuned on "
                   "one recording does not transfer to a recording with other dynamics; this is what the "
                   "held-out protocol is there to show.")
    loo = {n: rs for n, rs in by.items() if n.startswith("servo_loo_")}
    if loo:
        parts = []
        for sname, rs in sorted(loo.items()):
            best = min(rs.values(), key=lambda r: r["rank"])
            sb = min((r for m, r in rs.items() if m in SIHD_METHODS), key=lambda r: r["rank"], default=None)
            if sb is not None:
                parts.append(f"`{sname[len('servo_loo_'):]}`: best `{best['method']}` RMSE {_g(best['rmse'], 4)}, "
                             f"best SIHD `{sb['method']}` {_g(sb['rmse'], 4)}")
        if parts:
            out.append("- Servo leave-one-out (tuned on one position run, scored on the three others): "
                       + "; ".join(parts) + ".")
    return out


def _linear_twins(res: dict) -> list[str]:
    """How close SIHD-2 is to the tuned linear second-order observers (alpha-beta, high gain)."""
    by = {}
    for r in res["rows"]:
        by.setdefault(r["signal"], {})[r["method"]] = r
    out = []
    for other in ("alpha_beta", "high_gain"):
        pairs = [(s, rs["sihd2"]["rmse"], rs[other]["rmse"]) for s, rs in by.items()
                 if "sihd2" in rs and other in rs and rs[other]["rmse"] > 0 and math.isfinite(rs[other]["rmse"])]
        if not pairs:
            continue
        ratios = np.array([a / b for _s, a, b in pairs])
        close = int(np.sum(np.abs(ratios - 1.0) <= 0.02))
        better = int(np.sum(ratios < 0.98))
        worse = int(np.sum(ratios > 1.02))
        out.append(f"- SIHD-2 versus the tuned `{other}`: held-out RMSE within 2 % on {close} of {len(pairs)} "
                   f"signals, more than 2 % better on {better}, more than 2 % worse on {worse} "
                   f"(median ratio {np.median(ratios):.3f}).")
    return out


def _paper_baseline(res: dict) -> list[str]:
    """SIHD-2 against the paper's baseline (first-order Butterworth high-pass), signal by signal."""
    by = {}
    for r in res["rows"]:
        by.setdefault(r["signal"], {})[r["method"]] = r
    pairs = [(s, rs["sihd2"], rs["butterworth_highpass"]) for s, rs in by.items()
             if "sihd2" in rs and "butterworth_highpass" in rs]
    if not pairs:
        return []
    wins = sum(1 for _s, a, b in pairs if a["rmse"] < b["rmse"])
    ratios = ", ".join(f"`{s}` {a['rmse'] / b['rmse']:.2f}" for s, a, b in pairs if b["rmse"] > 0)
    return [f"Against the paper's own baseline (tuned first-order Butterworth high-pass), SIHD-2 has the lower "
            f"held-out RMSE on {wins} of {len(pairs)} signals; RMSE ratio SIHD-2 / Butterworth per signal: {ratios}."]


def command_line(res: dict) -> str:
    """The command that produced ``res`` (recorded by :func:`run`), or its generic form."""
    if res.get("command"):
        return res["command"]
    lab = res["config"]["label"]
    return "sihd bench" + (" --quick" if lab == "quick" else "") + " --out DIR"


def docs_markdown(res: dict, figdir: str = ".") -> str:
    """The docs page: protocol, results, where SIHD wins and loses, figures."""
    cfg = res["config"]
    cmd = command_line(res)
    fig = lambda name: os.path.join(figdir, name).replace(os.sep, "/")  # noqa: E731
    L = ["# Benchmarks", "",
         f"Generated by `{cmd}` on {res['date']} (sihd {res['version']}, {res['elapsed_s'] / 60:.1f} min). "
         "Every number and figure below comes from that run's `leaderboard.csv`; rerun the command to "
         "regenerate them. The full set of signals needs the servo recordings (their folder named by "
         "`--servo-dir DIR` or by the environment variable `SIHD_SERVO_DIR`) and `pynumdiff` (`pip install \".[bench]\"`, for its test signals and the offline "
         "block); a run without them skips those signals, lists them at the end of the page, and ranks "
         "the methods on fewer signals.", "",
         "## Protocol", "",
         f"- **Same tuner, same budget.** Every method is tuned by `sihd.tuning.tune` (seeded differential "
         f"evolution, {cfg['maxiter']} generations, population {cfg['popsize']} x the number of searched "
         "parameters, seed 0) minimizing the paper's SSE (mean square derivative error over the second half "
         "of the record) on a **training record**. SIHD-1 and SIHD-2 are searched in the paper's space "
         "(lambda1 = lambda2 = 1e6 fixed; alpha, mu, theta searched); the explicit/implicit Levant, homogeneous and "
         "high-gain schemes get mu = 1 and both gains lambda1, lambda2 searched on log scales (with the "
         "paper's lambda1 = lambda2 = 1e6 fixed, the gain ratio lambda1*mu / sqrt(lambda2*mu^2) is 1000 whatever mu, "
         "where Levant's usual tuning has about 1.4 and a critically damped linear observer 2: a damping ratio "
         "of 500); integer parameters (filter order, window, polynomial degree) are searched "
         "on a continuous range and rounded. Methods without parameters (`backward_difference`, `zero`) are "
         "not tuned.",
         f"- **Held-out scores.** The tuned parameters are scored on records the tuner never saw: other noise "
         f"seeds ({', '.join(str(s) for s in cfg['heldout_seeds'])}; training seed {cfg['train_seed']}) of "
         "each simulated signal; for the servo, tuned on `identification_tacho.mat` and scored on "
         "`experiment3.mat`, and, leave-one-out over the four position runs `experiment1.mat` to "
         "`experiment4.mat` (`servo_loo_<run>`), tuned on one run and scored on the three others. The "
         "records that change half-way (`noise_step_*`: noise stepping tenfold at n/2, its noise std and "
         "noise gain given at the second half's level; `growing_chirp_*`: the amplitude growing threefold "
         "through a smooth step of width T/40 centred at n/2) are tuned on the first half of the training "
         "record (the tuner scores the second half of that half: samples n/4 to n/2) and scored on the "
         "second half of the held-out ones, after the change. Both the training RMSE and the held-out "
         "RMSE are reported: a method that only shines on its training record shows a large gap.",
         "- **Metrics** (second half of each held-out record, averaged over records): RMSE and SSE of the "
         "derivative; nRMSE = RMSE / RMS of the reference (the `zero` estimator scores 1); peak error; the "
         "effective delay (integer lag, in samples, that minimizes the mean square error between the "
         "estimate and the shifted reference) and the RMSE after removing it; the noise gain (RMS of the "
         "derivative estimate on white noise of the signal's noise level, divided by that level, in 1/s, "
         "with the tuned parameters); throughput (samples/s of `process` on a single-channel record, "
         "on the machine of the run: compare methods within one run, not across machines).",
         "- **References.** Simulated signals are scored against their exact derivative (not a noisy "
         "measured one). The servo is scored against the tachogenerator, after one gain and one integer lag "
         "fitted once on the identification file (as the data's README prescribes): the tach is itself "
         "noisy (its standard deviation is about 4 % of the speed at steady speed, says the data's README), "
         "so no method can reach zero there.",
         "- **Ranking.** Only causal methods are ranked (every method listed here is causal). The overall "
         "rank orders methods by their median nRMSE over signals. Non-causal PyNumDiff smoothers, when "
         "`pynumdiff` is installed, appear in a separate offline block."
         ]
    if not res.get("pynumdiff"):
        L.append("- PyNumDiff was **not** installed for this run: its simulated problems and the offline "
                 "block were skipped.")
    L += ["", "## Where SIHD wins and where it loses", ""] + _sihd_verdict(res) + [""] + _paper_baseline(res)
    twins = _linear_twins(res)
    if twins:
        L += ["", "### SIHD and the linear observers", "",
              "Inside its sliding domain SD (small errors, the usual regime on a smooth noisy signal) SIHD-2 is "
              "exactly the linear observer `x2 <- x2 + (1-theta2)*e1/h`, `x1 <- x1 + h*x2 + (1-theta1)*e1` "
              "(see docs/core.md, the reading of the paper): a second-order linear filter with two gains, "
              "like the alpha-beta filter and the high-gain observer. Once all three are tuned with the same "
              "budget their scores are close:", ""]
        L += twins
        L += ["", "So on these signals most of SIHD's advantage over the paper's Butterworth baseline is the "
              "advantage of a tuned second-order observer over a first-order filter; the homogeneous "
              "(nonlinear) correction outside SD changes the score little, transients included "
              "(`rc_square`)."]
    L += ["", "## Leaderboard", "", "The full per-signal tables are in `leaderboard.md`; the overall rank:", ""]
    L += ["| rank | method | median nRMSE | worst nRMSE | signals won |", "|---:|---|---:|---:|---:|"]
    for i, (m, med, worst, wins) in enumerate(overall_ranking(res["rows"]), 1):
        L.append(f"| {i} | `{m}` | {_g(med, 4)} | {_g(worst)} | {wins} |")
    L += ["", "Held-out RMSE per signal (lower is better; **bold** = best):", ""]
    sigs = list(res["signals"])
    L.append("| method | " + " | ".join(f"`{s}`" for s in sigs) + " |")
    L.append("|---|" + "---:|" * len(sigs))
    by = {(r["signal"], r["method"]): r for r in res["rows"]}
    for m in cfg["methods"]:
        cells = []
        for s in sigs:
            r = by.get((s, m))
            if r is None:
                cells.append("")
            else:
                cells.append(f"**{_g(r['rmse'])}**" if r["rank"] == 1 else _g(r["rmse"]))
        L.append(f"| `{m}` | " + " | ".join(cells) + " |")
    if res.get("offline"):
        L += ["", "## Offline reference (non-causal; not ranked)", "",
              "PyNumDiff's `butterdiff` (forward-backward Butterworth) and `savgoldiff` see past and future "
              "samples, so they are not online differentiators; tuned with the same tuner and budget, they show "
              "what offline processing reaches on the same held-out records:", "",
              "| signal | best causal (nRMSE) | best offline (nRMSE) |", "|---|---|---|"]
        for sname in sigs:
            off = [r for r in res["offline"] if r["signal"] == sname and math.isfinite(r.get("nrmse", math.nan))]
            on = [r for r in res["rows"] if r["signal"] == sname]
            if not off or not on:
                continue
            bo = min(off, key=lambda r: r["nrmse"])
            bc = min(on, key=lambda r: r["rank"])
            L.append(f"| `{sname}` | `{bc['method']}` ({_g(bc['nrmse'])}) | `{bo['method']}` ({_g(bo['nrmse'])}) |")
    L += ["", "## Figures", "", f"All drawn by `{cmd}` (from its results, by `sihd.plots.bench`).", ""]
    for name, cap in (("excerpts.png", "Estimate versus reference on an excerpt of the first held-out record "
                       "of each signal."),
                      ("rmse_vs_noise.png", "Held-out RMSE versus noise level on the RC circuit at each period."),
                      ("accuracy_vs_delay.png", "nRMSE versus effective delay, every (signal, method)."),
                      ("throughput.png", "Median throughput per method.")):
        L += [f"![{cap}]({fig(name)})", "", f"*{cap}* (`{cmd}`)", ""]
    if res.get("skipped"):
        L += ["## Skipped in this run", ""]
        for s in res["skipped"]:
            L.append(f"- {s['kind']}: {s['reason']}")
    return "\n".join(L) + "\n"


@summary_report(out="The output directory, named on the first line.")
def report(results: dict, *, out=None) -> str:
    """What ``sihd bench`` prints at the end of a run: the size of the run and the five best methods."""
    head = (f"sihd bench: {len(results['rows'])} rows, {len(results['signals'])} signals in "
            f"{results['elapsed_s']:.0f} s")
    lines = [head if out is None else f"{head} -> {os.fspath(out)}"]
    for m, med, _w, wins in overall_ranking(results["rows"])[:5]:
        lines.append(f"  {m:32s} median nRMSE {med:.3g}  wins {wins}")
    return "\n".join(lines)
