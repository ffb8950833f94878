"""The computation of the PyNumDiff suite: every method on every record, its RMSE, the ratios.

:func:`run` takes a :class:`~.config.Config` and returns the results dict;
it writes and formats nothing. Every RMSE is
``pynumdiff.utils.evaluate.rmse(dxdt_truth, dxdt_hat, padding=...)``, with
padding 0 (every sample) and ``'auto'`` (2.5 % of the samples left out at
each end).
"""

from __future__ import annotations

import datetime as _dt
import math
import sys
import time
import warnings

import numpy as np

from ... import __version__
from .config import METHODS, RATIOS, SMOOTHERS, Config
from . import peers

__all__ = ["run", "run_method", "score", "ratio_rows", "summary", "geometric_mean", "versions"]

PADDINGS = (("rmse", 0), ("rmse_auto", "auto"))


def score(dxdt_truth, dxdt_hat) -> dict:
    """``{"rmse": ..., "rmse_auto": ...}``: PyNumDiff's RMSE with padding 0 and ``'auto'`` (inf when not finite)."""
    from pynumdiff.utils import evaluate  # optional dependency: the suite needs it

    out = {}
    for key, pad in PADDINGS:
        v = float(evaluate.rmse(np.asarray(dxdt_truth, dtype=np.float64), np.asarray(dxdt_hat, dtype=np.float64),
                                padding=pad))
        out[key] = v if math.isfinite(v) else math.inf
    return out


class _Clock:
    """Wall-clock and CPU seconds since it was made (CPU time: this process, all its threads)."""

    def __init__(self):
        self.wall, self.cpu = time.perf_counter(), time.process_time()

    def lap(self) -> tuple[float, float]:
        return time.perf_counter() - self.wall, time.process_time() - self.cpu


def _sihd_default(x, dt):
    from ...methods import make
    from ...tuning.default import default_tuning

    c = _Clock()
    method, params, _info = default_tuning(None, x, dt)
    tuned = c.lap()
    c = _Clock()
    est = make(method, dt, **params).process(x).x2
    return est, tuned, c.lap(), {"method": method, **params}


def _sihd2_truth(x, dt, truth, start):
    from ... import tune
    from ...methods import make

    c = _Clock()
    r = tune("sihd2", x, dt, reference=truth, start=start)
    tuned = c.lap()
    c = _Clock()
    est = make("sihd2", dt, **r.params).process(x).x2
    return est, tuned, c.lap(), dict(r.params)


def _sihd2_truth_start(x, dt, truth):
    """SIHD-2 tuned with the truth, its start chosen with the truth too.

    The candidates: the tuning of every sample from the first sample
    (``start=0``), and the tunings scored after the start-up (from n // 20
    and from n // 10) run from the first sample and from each start-up fit
    the no-parameter default tries; the one of least RMSE against the truth
    over every sample is kept.
    """
    from ... import tune
    from ...methods import make
    from ...tuning.reference_free import START_FIT_SAMPLES

    c = _Clock()
    n = x.size
    cands = [dict(tune("sihd2", x, dt, reference=truth, start=0).params)]
    for begin in (n // 20, n // 10):
        after = dict(tune("sihd2", x, dt, reference=truth, start=begin).params)
        cands.append(after)
        cands += [{**after, "init": "fit", "init_samples": k} for k in START_FIT_SAMPLES
                  if k <= max(min(START_FIT_SAMPLES), n // 10)]  # the lengths choose_start runs
    best, best_sse = None, math.inf
    for p in cands:
        est = make("sihd2", dt, **p).process(x).x2
        sse = float(np.mean((est - truth) ** 2))
        if sse < best_sse:
            best, best_sse = p, sse
    tuned = c.lap()
    c = _Clock()
    est = make("sihd2", dt, **best).process(x).x2
    return est, tuned, c.lap(), best


def _sihd_offline(x, dt):
    from ...compat import pynumdiff as spd

    c = _Clock()
    _xh, est = spd.sihd2(x, dt)
    return est, (0.0, 0.0), c.lap(), {}


def _pynumdiff_tuned(func, x, dt, truth, bandlimit, cfg):
    c = _Clock()
    params, _value = peers.optimize(func, x, dt, dxdt_truth=truth, bandlimit=bandlimit, budget=cfg.budget,
                                    maxiter=cfg.maxiter)
    tuned = c.lap()
    c = _Clock()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _xh, est = func(x, dt, **params)
    return est, tuned, c.lap(), {k: (v.item() if isinstance(v, np.generic) else v)
                                                    for k, v in params.items()}


def run_method(method: str, x, dt: float, truth, cfg: Config, *, bandlimit: float | None = None):
    """Run ``method`` on one record.

    ``method`` is a name of :data:`~.config.METHODS`; the methods whose name
    ends with ``_truth`` are given ``truth`` (the exact derivative), the
    others never see it; those ending with ``_tvgamma`` are optimized with
    PyNumDiff's smoothness weight from ``bandlimit`` (Hz).

    Returns
    -------
    (dxdt_hat, tune, run, params) : ndarray (n,), (float, float), (float, float), dict
        The derivative estimate; the (wall-clock, CPU) seconds spent choosing
        the parameters (0 when there are none to choose) and those of the
        final run; the parameters used.
    """
    if method == "zero":
        return np.zeros_like(x), (0.0, 0.0), (0.0, 0.0), {}
    if method == "sihd_default":
        return _sihd_default(x, dt)
    if method == "sihd2_truth":
        return _sihd2_truth_start(x, dt, truth)
    if method == "sihd2_truth_half":
        # the paper's score, the second half of the record (sihd.tune's default scores every sample)
        return _sihd2_truth(x, dt, truth, x.size // 2)
    if method == "sihd_offline":
        return _sihd_offline(x, dt)
    base, how = method.rsplit("_", 1)
    func = peers.kalman_forward if base == "kalman" else peers.smoother(base)
    if how == "truth":
        return _pynumdiff_tuned(func, x, dt, truth, None, cfg)
    return _pynumdiff_tuned(func, x, dt, None, bandlimit, cfg)


def _track(method: str) -> str:
    if method == "zero":
        return "reference"
    return "offline" if method == "sihd_offline" or method.split("_")[0] in SMOOTHERS else "causal"


def _skip_reason(method: str) -> str:
    if method.startswith("tvrdiff") and not peers.cvxpy_available():
        return "cvxpy is not installed (pynumdiff.tvrdiff needs it)"
    return ""


def geometric_mean(values) -> float:
    """exp(mean(log v)) of positive finite values (NaN when there is none)."""
    v = np.asarray([u for u in values if u is not None and math.isfinite(u) and u > 0], dtype=np.float64)
    return float(np.exp(np.mean(np.log(v)))) if v.size else math.nan


def _best(by_method: dict, how: str, key: str) -> float:
    vals = [r[key] for m, r in by_method.items() if m.endswith("_" + how) and m.split("_")[0] in SMOOTHERS
            and math.isfinite(r.get(key, math.nan))]
    return min(vals) if vals else math.nan


def ratio_rows(rows: list) -> list:
    """One row per record and ratio of :data:`~.config.RATIOS` whose two sides were run.

    Each has ``problem``, ``dt``, ``sigma``, ``seed``, ``ratio`` (its name),
    ``numerator``, ``denominator`` and, for each padding, the ratio of the
    RMSEs (``rmse``, ``rmse_auto``; NaN when a side failed).
    """
    recs = {}
    for r in rows:
        recs.setdefault((r["problem"], r["dt"], r["sigma"], r["seed"]), {})[r["method"]] = r
    out = []
    for (p, dt, s, seed), by in recs.items():
        for name, num, den in RATIOS:
            if num not in by:
                continue
            if den.startswith("best_"):
                how = den[len("best_"):]
                dens = {k: _best(by, how, k) for k, _pad in PADDINGS}
                if not any(math.isfinite(v) for v in dens.values()):
                    continue
            elif den in by:
                dens = {k: by[den][k] for k, _pad in PADDINGS}
            else:
                continue
            row = {"problem": p, "dt": dt, "sigma": s, "seed": seed, "ratio": name, "numerator": num,
                   "denominator": den}
            for k, _pad in PADDINGS:
                a, b = by[num][k], dens[k]
                row[k] = a / b if math.isfinite(a) and math.isfinite(b) and b > 0 else math.nan
            out.append(row)
    return out


def summary(ratios: list) -> list:
    """Geometric means of the ratios: per (ratio, problem, dt, sigma) over seeds, then per ratio over all records.

    Returns a list of dicts with ``ratio``, ``problem``, ``dt``, ``sigma``
    (``"all"`` for the overall row), ``n`` (records) and, for each padding,
    ``rmse`` / ``rmse_auto`` (the geometric mean of the ratios) and
    ``wins`` / ``wins_auto`` (records where the ratio is below 1).
    """
    groups = {}
    for r in ratios:
        groups.setdefault((r["ratio"], r["problem"], r["dt"], r["sigma"]), []).append(r)
        groups.setdefault((r["ratio"], "all", "all", "all"), []).append(r)
    order = {name: i for i, (name, _n, _d) in enumerate(RATIOS)}
    out = []
    for (name, p, dt, s), rs in groups.items():
        row = {"ratio": name, "problem": p, "dt": dt, "sigma": s, "n": len(rs)}
        for k, _pad in PADDINGS:
            row[k] = geometric_mean(r[k] for r in rs)
            row["wins" + k[len("rmse"):]] = sum(1 for r in rs if r[k] < 1)
        out.append(row)
    out.sort(key=lambda r: (order.get(r["ratio"], 99), r["problem"] == "all", str(r["problem"]), str(r["dt"]),
                            str(r["sigma"])))
    return out


def versions() -> dict:
    """The versions of sihd, pynumdiff, numpy (and cvxpy, when installed) of the run."""
    import importlib.metadata as md

    out = {"sihd": __version__, "numpy": np.__version__}
    for name in ("pynumdiff", "cvxpy", "scipy"):
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            out[name] = None
    return out


def run(config: Config | None = None, *, progress: bool | None = False) -> dict:
    """Run the suite; return its results (nothing is written).

    Parameters
    ----------
    config : Config, optional
        Default :meth:`Config.quick`.
    progress : bool or None
        Show a tqdm progress bar over (record, method) pairs (None: when
        stderr is a terminal).

    Returns
    -------
    dict
        ``rows`` (one per record and method: ``problem``, ``dt``, ``sigma``,
        ``seed``, ``track``, ``method``, ``rmse``, ``rmse_auto``, ``tune_s`` and
        ``tune_cpu_s`` (wall-clock and CPU seconds of the tuning), ``run_s``
        and ``run_cpu_s`` (of the final run), ``params``, and ``error`` when it failed), ``ratios``
        (:func:`ratio_rows`), ``summary`` (:func:`summary`), ``records``
        (per record: n, the bandlimit and tvgamma used), ``skipped``
        (methods not run and why), ``config``, ``versions``, ``date``,
        ``elapsed_s``.
    """
    cfg = (config or Config.quick()).validate()
    peers._pynumdiff()  # ImportError now, before any work, when PyNumDiff is absent
    clock = _Clock()
    methods = [m for m in METHODS if m in cfg.methods or m == "zero"]
    reasons = {m: _skip_reason(m) for m in methods}
    skipped = [{"method": m, "reason": why} for m, why in reasons.items() if why]
    methods = [m for m in methods if not reasons[m]]
    grid = [(p, dt, s, seed) for p in cfg.problems for dt in cfg.dts for s in cfg.sigmas for seed in cfg.seeds]
    show = progress if progress is not None else sys.stderr.isatty()
    bar = None
    if show:
        from tqdm.auto import tqdm  # only when a bar is shown

        bar = tqdm(total=len(grid) * len(methods), desc="sihd bench --suite pynumdiff", file=sys.stderr)
    rows, records = [], []
    try:
        for p, dt, s, seed in grid:
            x, _xt, truth = peers.simulate(p, dt, s, seed, cfg.duration)
            fc = peers.cutoff_frequency(x, dt)
            records.append({"problem": p, "dt": dt, "sigma": s, "seed": seed, "n": int(x.size),
                            "bandlimit": fc, "tvgamma": peers.tvgamma(fc, dt)})
            for m in methods:
                if bar is not None:
                    bar.set_postfix_str(f"{p} dt={dt:g} sigma={s:g} seed={seed}: {m}")
                row = {"problem": p, "dt": dt, "sigma": s, "seed": seed, "track": _track(m), "method": m}
                try:
                    est, tuned, ran, params = run_method(m, x, dt, truth, cfg, bandlimit=fc)
                    if np.shape(est) != x.shape:
                        raise ValueError(f"the estimate has shape {np.shape(est)}, the record {x.shape}")
                    row.update(score(truth, est), tune_s=tuned[0], tune_cpu_s=tuned[1], run_s=ran[0],
                               run_cpu_s=ran[1], params=params)
                except Exception as exc:  # noqa: BLE001 - a failing method is recorded, the run goes on
                    row.update(rmse=math.nan, rmse_auto=math.nan, tune_s=math.nan, tune_cpu_s=math.nan,
                               run_s=math.nan, run_cpu_s=math.nan, params={}, error=f"{type(exc).__name__}: {exc}")
                rows.append(row)
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    ratios = ratio_rows(rows)
    wall, cpu = clock.lap()  # one reading: the two figures of the same span
    return {
        "rows": rows, "ratios": ratios, "summary": summary(ratios), "records": records, "skipped": skipped,
        "config": cfg.as_dict(), "versions": versions(),
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "elapsed_s": wall, "elapsed_cpu_s": cpu, "version": __version__,
    }
