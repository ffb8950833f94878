"""Formatting of the suite's results: leaderboard.csv, ratios.csv, the docs page and the summary.

Every function takes the results dict of :func:`~.experiment.run` and returns
text; nothing is computed here beyond medians of the timings.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os

import numpy as np

from .._text import summary_report
from .config import RATIOS, SMOOTHERS

__all__ = ["leaderboard_csv", "ratios_csv", "docs_markdown", "command_line", "report", "LEADERBOARD_COLUMNS",
           "RATIO_COLUMNS"]

#: the columns of leaderboard.csv, in order (``params`` as JSON)
LEADERBOARD_COLUMNS = ("problem", "dt", "sigma", "seed", "track", "method", "rmse", "rmse_auto", "tune_s",
                       "tune_cpu_s", "run_s", "run_cpu_s", "params", "error")
#: the columns of ratios.csv, in order
RATIO_COLUMNS = ("ratio", "numerator", "denominator", "problem", "dt", "sigma", "n", "rmse", "rmse_auto", "wins",
                 "wins_auto")

_HEADLINE = tuple(name for name, _n, _d in RATIOS[:5])


def _cell(v):
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, dict):
        return json.dumps(v, sort_keys=True)
    return "" if v is None else v


def _csv(rows, columns) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in columns])
    return buf.getvalue()


def leaderboard_csv(res: dict) -> str:
    """One row per record and method: its RMSE (padding 0 and 'auto'), timings, parameters (JSON), error."""
    return _csv(res["rows"], LEADERBOARD_COLUMNS)


def ratios_csv(res: dict) -> str:
    """The geometric means of the ratios: per configuration over seeds, then over all records (``all``)."""
    den = {name: (num, d) for name, num, d in RATIOS}
    rows = [{**r, "numerator": den[r["ratio"]][0], "denominator": den[r["ratio"]][1]} for r in res["summary"]]
    return _csv(rows, RATIO_COLUMNS)


def _g(v, d=3):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "n/a"
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return str(int(v))
    return f"{v:.{d}g}"


def command_line(res: dict) -> str:
    """The command that produced ``res`` (recorded by the command), or its generic form."""
    if res.get("command"):
        return res["command"]
    return "sihd bench --suite pynumdiff" + (" --quick" if res["config"]["label"] == "quick" else "") + " --out DIR"


def _overall(res):
    return {r["ratio"]: r for r in res["summary"] if r["problem"] == "all"}


def _timings(res) -> list[tuple[str, float, float, float, int]]:
    """Per method: median tuning CPU and wall-clock seconds, median CPU seconds of the final run, records."""
    by = {}
    for r in res["rows"]:
        if math.isfinite(r.get("tune_cpu_s", math.nan)):
            by.setdefault(r["method"], []).append((r["tune_cpu_s"], r["tune_s"], r.get("run_cpu_s", math.nan)))
    return [(m, *(float(np.median([t[i] for t in v])) for i in range(3)), len(v)) for m, v in by.items()]


def _join(items) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _peers_sentence(methods) -> str:
    """The offline track's peers as run: every smoother or those ``--methods`` named, each with how it was optimized."""
    how = {"tvgamma": "without the truth (`*_tvgamma`)", "truth": "with the truth (`*_truth`)"}
    ways = {sm: [w for w in how if f"{sm}_{w}" in methods] for sm in SMOOTHERS}
    run = [sm for sm in SMOOTHERS if ways[sm]]
    if not run:
        return "No PyNumDiff smoother was run (`--methods`)."
    if len(run) == len(SMOOTHERS) and all(len(ways[sm]) == len(how) for sm in run):
        return ("The peers: PyNumDiff's smoothers `rtsdiff`, `savgoldiff`, `butterdiff`, `splinediff` and "
                "`tvrdiff` (when cvxpy is installed), each optimized by `pynumdiff.optimize.optimize` over its own "
                "search space without the truth (`*_tvgamma`) and with it (`*_truth`). The best smoother of a "
                "record is the one of least RMSE among those optimized the same way.")
    # the smoothers grouped by the ways they were optimized, in the order of SMOOTHERS
    groups = {}
    for sm in run:
        groups.setdefault(tuple(ways[sm]), []).append(sm)
    parts = []
    for w, sms in groups.items():
        names = _join([f"`{sm}`" + (" (when cvxpy is installed)" if sm == "tvrdiff" else "") for sm in sms])
        parts.append(f"{names} {' and '.join(how[x] for x in w)}")
    left = [f"`{sm}`" for sm in SMOOTHERS if sm not in run]
    one = len(run) == 1
    return (f"The peers: PyNumDiff's {'smoother' if one else 'smoothers'} named by `--methods`, "
            f"{'' if one else 'each '}optimized by `pynumdiff.optimize.optimize` over its own search space: "
            + "; ".join(parts) + "."
            + (f" {_join(left)} {'was' if len(left) == 1 else 'were'} not run." if left else "")
            + " The best smoother of a record is the one of least RMSE among those optimized the same way.")


def docs_markdown(res: dict) -> str:
    """The docs page: protocol, the ratios over all records and per configuration, timings, versions."""
    cfg = res["config"]
    cmd = command_line(res)
    ver = res["versions"]
    seeds = list(cfg["seeds"])
    span = (f"seeds {seeds[0]}-{seeds[-1]}" if len(seeds) > 2 and seeds == list(range(seeds[0], seeds[-1] + 1))
            else ("seed " if len(seeds) == 1 else "seeds ") + _join([str(v) for v in seeds]))
    L = [f"# PyNumDiff suite: dt {_join([f'{v:g}' for v in cfg['dts']])} s, sigma "
         f"{_join([f'{v:g}' for v in cfg['sigmas']])}, {span}", "",
         f"Generated by `{cmd}` on {res['date']} ({res['elapsed_s'] / 60:.1f} min wall-clock, "
         f"{res['elapsed_cpu_s'] / 60:.1f} min CPU) with sihd {ver['sihd']}, pynumdiff {ver.get('pynumdiff')}, "
         f"numpy {ver['numpy']}" + (f", cvxpy {ver['cvxpy']}" if ver.get("cvxpy") else "") + ". "
         "Every number below comes from that run's `ratios.csv` and `leaderboard.csv`; rerun the command to "
         "regenerate them.", "",
         "## Protocol", "",
         f"- **Records.** `pynumdiff.utils.simulate.<problem>(duration={cfg['duration']:g}, dt=dt, "
         "noise_type='normal', noise_parameters=[0, sigma], random_seed=seed)` for the problems "
         f"{', '.join('`' + p + '`' for p in cfg['problems'])}; dt in {', '.join(f'{v:g}' for v in cfg['dts'])} s; "
         f"sigma in {', '.join(f'{v:g}' for v in cfg['sigmas'])}; seeds {', '.join(str(s) for s in cfg['seeds'])}. "
         "The whole grid (dt 0.01 and 0.001, sigma 0.01, 0.1 and 0.5, seeds 0 to 4: 180 records) is "
         "`sihd bench --suite pynumdiff --dts 0.01,0.001 --seeds 0-4 --budget pynumdiff`, days of CPU; "
         "`sihd bench --suite pynumdiff` without options is a reduction of it, chosen to run in about an hour: "
         "dt 0.01 and seed 0 only (18 records), PyNumDiff's optimizer on the bounded budget below.",
         "- **Metric.** `pynumdiff.utils.evaluate.rmse(dxdt_truth, dxdt_hat, padding=p)` against the exact "
         "derivative, with `p = 0` (every sample, the start-up transient of a causal method included) and "
         "`p = 'auto'` (2.5 % of the samples left out at each end).",
         "- **Causal track.** `sihd_default`: sihd without parameters, as `sihd differentiate` runs it: "
         "`sihd.tuning.default_tuning(None, x, dt)` chooses the method and its parameters from the record "
         "(reference-free, the whole record read), then the method runs causally over the record. "
         "`sihd2_truth`: SIHD-2 tuned with the truth, its start chosen with the truth as the default chooses it "
         "without: the better over every sample of `sihd.tune('sihd2', x, dt, reference=dxdt_truth, start=0)` "
         "(every sample scored, from the first sample) and of the tunings with `start=n // 20` and `n // 10`, each "
         "run from the first sample or from a start-up fit (`init='fit'`) of 3 to n // 10 samples; `sihd2_truth_half`: "
         "`sihd.tune` with `start=n // 2` (the paper's score, the second half of the record), from the first "
         "sample. The peer, `kalman_*`: "
         "`pynumdiff.kalman_smooth.kalman_filter` with the "
         "constant-acceleration model `rtsdiff` builds for `order=2` (A_d, Q_d by Van Loan's method, "
         "q = 10^int(log_qr_ratio/2), r = q / 10^log_qr_ratio, P0 = 100 I, xhat0 = (x[0], 0, 0)), its filtered "
         "forward estimate (a function of past samples only), `log_qr_ratio` chosen by "
         "`pynumdiff.optimize.optimize` over rtsdiff's search space (seeds -9, -7, ..., 9, 12, 16; bounds "
         "-10 to 20) without the truth (`kalman_tvgamma`) and with it (`kalman_truth`).",
         "- **Offline track.** `sihd_offline`: `sihd.compat.pynumdiff.sihd2(x, dt)` with its defaults "
         "(zero-phase, no parameters). " + _peers_sentence(cfg["methods"]),
         "- **PyNumDiff's optimizer without the truth.** PyNumDiff 0.3 takes the smoothness weight of its "
         "objective, tvgamma = exp(-5.1) bandlimit^-1.6 dt^-0.71 (van Breugel, Kutz and Brunton, 2020), "
         "from a bandlimit in Hz (`optimize(..., bandlimit=f)`). The suite reads it from the noisy record "
         "alone: the highest frequency whose periodogram bin (record minus its least-squares line, Hann "
         "window) exceeds 30 times the noise floor (the median bin of the upper half of the frequencies). "
         "The bandlimit and tvgamma of each record are in `results.json`.",
         f"- **Budget.** `pynumdiff.optimize.optimize` runs serially (`parallel=False`), padding 0, Nelder-Mead "
         f"with maxiter {cfg['maxiter']} from every start of the search space; budget `{cfg['budget']}`: "
         + {"pynumdiff": "PyNumDiff's own seed lists.",
            "bounded": "every other seed of each list of numerical seeds (the first and the last kept; categorical "
                       "choices all kept), which divides the starts by 1.5 (splinediff, tvrdiff) to 4.3 "
                       "(savgoldiff), the cost of the run; `--budget pynumdiff` starts from every seed.",
            "quick": "the bounded lists thinned once more (the reduced form)."}[cfg["budget"]]
         + " sihd's tuning runs with its own defaults.",
         "- **Ratios.** Per record, the ratio of the two RMSEs (below 1: sihd's is lower); per configuration "
         "(problem, dt, sigma) the geometric mean over seeds, and the geometric mean over all records.",
         "- **Time.** Tuning seconds per method and record, wall-clock and CPU (of this process), on the "
         "machine of the run: compare methods within one run.", ""]
    ov = _overall(res)
    L += ["## Ratios over all records", "",
          "| ratio | geometric mean (padding 0) | wins | geometric mean (padding 'auto') | wins | records |",
          "|---|---:|---:|---:|---:|---:|"]
    for name, _num, _den in RATIOS:
        r = ov.get(name)
        if r is None:
            continue
        L.append(f"| {name} | {_g(r['rmse'])} | {r['wins']} | {_g(r['rmse_auto'])} | {r['wins_auto']} | {r['n']} |")
    L += ["", "A ratio below 1 means sihd's RMSE is lower; *wins* counts the records where it is.", "",
          "## Per configuration (geometric mean over seeds, padding 0 / 'auto')", ""]
    names = [n for n in _HEADLINE if n in ov]
    if names:
        L += ["| problem | dt | sigma | " + " | ".join(names) + " |", "|---|---:|---:|" + "---:|" * len(names)]
        cells = {}
        for r in res["summary"]:
            if r["problem"] != "all":
                cells[(r["problem"], r["dt"], r["sigma"], r["ratio"])] = r
        for key in dict.fromkeys((p, dt, s) for (p, dt, s, _n) in cells):
            row = []
            for n in names:
                c = cells.get(key + (n,))
                row.append("" if c is None else f"{_g(c['rmse'])} / {_g(c['rmse_auto'])}")
            L.append(f"| `{key[0]}` | {key[1]:g} | {key[2]:g} | " + " | ".join(row) + " |")
    L += ["", "## Tuning time per method (median over records)", "",
          "The tuning chooses the parameters (sihd's default tuning, `sihd.tune`, `pynumdiff.optimize.optimize`); "
          "the run applies them once (the offline default chooses its bandwidth inside its run).", "",
          "| method | tuning, CPU s | tuning, wall-clock s | run, CPU s | records |", "|---|---:|---:|---:|---:|"]
    for m, cpu, wall, run_cpu, n in _timings(res):
        L.append(f"| `{m}` | {_g(cpu)} | {_g(wall)} | {_g(run_cpu)} | {n} |")
    failed = [r for r in res["rows"] if r.get("error")]
    if failed:
        L += ["", "## Failures", ""]
        for r in failed:
            L.append(f"- `{r['method']}` on `{r['problem']}` dt {r['dt']:g} sigma {r['sigma']:g} seed {r['seed']}: "
                     f"{r['error']}")
    if res.get("skipped"):
        L += ["", "## Skipped", ""]
        for s in res["skipped"]:
            L.append(f"- `{s['method']}`: {s['reason']}")
    return "\n".join(L) + "\n"


@summary_report(out="The output directory, named on the first line.")
def report(results: dict, *, out=None) -> str:
    """What ``sihd bench --suite pynumdiff`` prints at the end of a run: its size and the overall ratios."""
    n = len({(r["problem"], r["dt"], r["sigma"], r["seed"]) for r in results["rows"]})
    head = (f"sihd bench --suite pynumdiff: {len(results['rows'])} rows, {n} records in "
            f"{results['elapsed_s']:.0f} s")
    lines = [head if out is None else f"{head} -> {os.fspath(out)}"]
    for name, r in _overall(results).items():
        lines.append(f"  {name:54s} {_g(r['rmse']):>7s} (padding 0)  {_g(r['rmse_auto']):>7s} ('auto')")
    return "\n".join(lines)
