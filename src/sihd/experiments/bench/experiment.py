"""The computation of the benchmark: records, tuning, held-out scores and ranks.

:func:`run` takes a :class:`~.config.Config`
and returns the results dict; it writes and formats nothing.
"""

from __future__ import annotations

import datetime as _dt
import inspect
import math
import sys
import time
import warnings

import numpy as np

from ... import __version__
from ... import metrics as M
from ...methods import get_method, make
from ...signals import servo, testsignals
from ...signals.testsignals import TestSignal, noise_only
from ...space import Param, SearchSpace
from ...tuning import DEOptions, SSEObjective, tune
from .config import Config, SignalSpec
from .spaces import space_for

__all__ = ["run", "max_lag_for", "tune_method", "score_method", "overall_ranking"]


def max_lag_for(reference, h: float, cap: int) -> int:
    """Largest lag the delay estimator may try on this reference (samples).

    A quarter of the period of the frequency below which 90 % of the
    reference's power lies, so that a shift by a whole period of a periodic
    signal can never be taken for a delay; at least 1, at most ``cap`` and
    ``n/8``.
    """
    r = np.asarray(reference, dtype=np.float64)
    n = r.size
    P = np.abs(np.fft.rfft(r - r.mean())) ** 2
    f = np.fft.rfftfreq(n, h)
    c = np.cumsum(P[1:])
    if c.size == 0 or c[-1] <= 0:
        return int(max(1, min(cap, n // 8)))
    f90 = f[1:][np.searchsorted(c, 0.9 * c[-1])]
    lag = int(0.25 / (f90 * h)) if f90 > 0 else cap
    return int(max(1, min(cap, n // 8, lag)))


def _pynumdiff_available() -> bool:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import pynumdiff  # noqa: F401  (optional dependency: probed, not required)
    except Exception:
        return False
    return True


def _records(spec: SignalSpec, cfg: Config):
    """(training record, [held-out records], noise_std) for a spec, or None if unavailable."""
    kind = spec.kind
    if kind == "servo":
        folder = cfg.servo_dir if cfg.servo_dir is not None else servo.default_folder()
        if not servo.servo_available(folder):
            return None
        d = servo.load_servo(folder)
        # noise on the angle: the encoder quantization step (rad) / sqrt(12)
        return d.identification, [d.experiment], 1.534e-3 / math.sqrt(12.0)
    if kind == "servo_loo":
        return _servo_loo_records(spec, cfg)
    if kind == "pynumdiff":
        if not _pynumdiff_available():
            return None
        return _pynumdiff_records(spec, cfg)
    gen = {"rc": testsignals.rc_sine, "chirp": testsignals.chirp, "double_integrator": testsignals.double_integrator,
           "rc_square": testsignals.rc_square, "noise_step": testsignals.noise_step,
           "growing_chirp": testsignals.growing_chirp}.get(kind)
    if gen is None:
        raise ValueError(f"signal kind {kind!r} is unknown")
    kw = dict(spec.kwargs)
    h = kw.pop("h")
    train = gen(h, seed=cfg.train_seed, **kw)
    held = [gen(h, seed=s, **kw) for s in cfg.heldout_seeds]
    noise = train.noise_std
    if kind in CHANGING_KINDS:
        # tuned before the change, scored after it: the training record is the first half of its record
        # (the tuner scores its second half: the second quarter of the whole), the held-out records are
        # whole (scored on their second half); the noise gain is measured at the scored half's level
        train = _first_half(train)
        noise = noise * float(train.config.get("factor", 1.0))
    return train, held, noise


#: the kinds of record whose noise or motion changes half-way (:func:`_records`)
CHANGING_KINDS = ("noise_step", "growing_chirp")


def _first_half(rec: TestSignal) -> TestSignal:
    m = rec.y.shape[0] // 2
    return TestSignal(rec.name, rec.h, rec.y[:m], rec.reference[:m], None if rec.clean is None else rec.clean[:m],
                      rec.noise_std, {**rec.config, "first_half": True})


def _servo_loo_records(spec, cfg):
    """Leave-one-out over the servo's position runs: (the run named by ``spec.kwargs["train"]``, [the other
    runs], noise_std), or None when that run or every other one is absent."""
    folder = cfg.servo_dir if cfg.servo_dir is not None else servo.default_folder()
    runs = servo.load_servo_experiments(folder)
    train = runs.get(f"servo_{spec.kwargs.get('train', 'experiment1')}")
    held = [r for n, r in runs.items() if train is not None and r.name != train.name]
    if train is None or not held:
        return None
    return train, held, 1.534e-3 / math.sqrt(12.0)


def _servo_absent_reason(cfg) -> str:
    return servo.absent_reason(cfg.servo_dir)


def _pynumdiff_records(spec, cfg):  # pragma: no cover - optional dependency
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from pynumdiff.utils import simulate  # optional dependency: only for its test signals

    kw = dict(spec.kwargs)
    prob = kw["problem"]
    dt = float(kw.get("dt", 0.01))
    s = float(kw.get("noise_std", 0.01))
    fn = getattr(simulate, prob)

    def one(seed):
        if not _accepts(fn, "random_seed"):
            raise RuntimeError(f"pynumdiff.utils.simulate.{prob} takes no random_seed: cannot seed it")
        out = fn(duration=4, noise_parameters=(0, s), dt=dt, random_seed=int(seed))
        noisy, actual, dxdt = out[0], out[1], out[2]
        return TestSignal(f"pynumdiff_{prob}_noise{s:g}", dt, np.asarray(noisy, float).ravel(),
                          np.asarray(dxdt, float).ravel(), np.asarray(actual, float).ravel(), s,
                          dict(kind="pynumdiff", problem=prob, dt=dt, noise_std=s, seed=seed))

    train = one(cfg.train_seed)
    return train, [one(x) for x in cfg.heldout_seeds], s


def _accepts(fn, name):
    try:
        return name in inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False


# ------------------------------------------------------------ tuning & scoring
def _objective(method, y, h, ref, space):
    return SSEObjective(method, y, h, ref, space=space)


def _options(cfg: Config) -> DEOptions:
    """The search of every tuning run of the benchmark: its budget and its tuning seed."""
    return DEOptions(maxiter=cfg.maxiter, popsize=cfg.popsize, seed=cfg.tune_seed)


def tune_method(method: str, train, cfg: Config) -> tuple[dict, float, tuple]:
    """Tune ``method`` on the training record.

    Returns
    -------
    (params, train_sse, searched) : dict, float, tuple of str
        Every keyword parameter (fixed ones included), the SSE on the
        training record, and the names of the searched parameters.
    """
    cls = get_method(method)
    if not cls.param_ranges:
        d = cls(h=train.h)
        est = d.process(train.y).x2
        return {}, M.sse(est, train.reference), ()
    sp = space_for(method, train.h)
    obj = _objective(method, train.y, train.h, train.reference, sp)
    r = tune(method, train.y, train.h, objective=obj, options=_options(cfg), progress=False)
    return dict(r.params), float(r.score), tuple(sp.names)


def _throughput(method, params, h, n, noise_std):
    rng = np.random.default_rng(99)
    y = np.cumsum(rng.standard_normal(n)) * max(noise_std, 1e-12)
    best = math.inf
    for _ in range(2):
        d = make(method, h, **params)
        t0 = time.perf_counter()
        d.process(y)
        best = min(best, time.perf_counter() - t0)
    return n / best if best > 0 else math.inf


def score_method(method, params, records, h, noise_std, cfg) -> tuple[dict, np.ndarray]:
    """Metrics of ``method`` with ``params`` averaged over held-out records.

    Returns
    -------
    (metrics, estimate) : dict, ndarray
        The metrics (means over records; ``delay`` the median lag;
        ``rmse_sd`` the standard deviation of the RMSE over records) and the
        derivative estimate on the first record (for the excerpt figure).
    """
    rows = []
    ests = []
    for rec in records:
        n = rec.y.shape[0]
        lag_max = max_lag_for(rec.reference, h, cfg.max_lag)
        try:
            est = make(method, h, **params).process(rec.y).x2
        except (OverflowError, ValueError):
            est = np.full(n, np.nan)
        ests.append(est)
        if not np.all(np.isfinite(est)):
            rows.append(dict(rmse=math.inf, sse=math.inf, nrmse=math.inf, peak_error=math.inf,
                             delay=0, rmse_delay_compensated=math.inf))
            continue
        lag, rc = M.delay_compensated_rmse(est, rec.reference, lag_max)
        rows.append(dict(rmse=M.rmse(est, rec.reference), sse=M.sse(est, rec.reference),
                         nrmse=M.nrmse(est, rec.reference), peak_error=M.peak_error(est, rec.reference),
                         delay=lag, rmse_delay_compensated=rc))
    out = {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
    rmses = [r["rmse"] for r in rows]
    # an infinite RMSE (the method diverged on a record) makes the spread unbounded, not NaN
    out["rmse_sd"] = (0.0 if len(rows) < 2 else float(np.std(rmses)) if np.all(np.isfinite(rmses)) else math.inf)
    out["delay"] = int(np.median([r["delay"] for r in rows]))
    out["delay_s"] = out["delay"] * h
    nz = noise_only(h, n=min(20000, max(2000, records[0].y.shape[0])), noise_std=noise_std, seed=12345)
    try:
        x = make(method, h, **params).process(nz.y).x2
        out["noise_gain"] = M.noise_gain(x, noise_std) if np.all(np.isfinite(x)) else math.inf
    except (OverflowError, ValueError):
        out["noise_gain"] = math.inf
    try:
        out["throughput"] = _throughput(method, params, h, cfg.throughput_samples, noise_std)
    except (OverflowError, ValueError):
        out["throughput"] = math.nan
    return out, ests[0]


class _OfflineObjective:
    """SSE of a PyNumDiff smoother (non-causal) for :func:`sihd.tuning.tune`."""

    def __init__(self, fn, space, y, h, ref, ints):
        self.fn, self.space, self.y, self.h, self.ref, self.ints = fn, space, y, h, ref, ints
        self.i0 = y.size // 2

    def params_of(self, x):
        d = self.space.as_dict(x)
        return {k: (int(round(v)) if k in self.ints else float(v)) for k, v in d.items()}

    def run(self, y, p):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return np.asarray(self.fn(y, self.h, **p)[1], dtype=np.float64)

    def score_population(self, X):
        X = self.space.as_matrix(X)
        out = np.empty(X.shape[0])
        for i, x in enumerate(X):
            try:
                d = self.run(self.y, self.params_of(x))
                v = M.sse(d, self.ref, start=self.i0)
            except Exception:
                v = math.inf
            out[i] = v if math.isfinite(v) else math.inf
        return out


def _offline_methods():  # pragma: no cover - optional dependency
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import pynumdiff  # optional dependency: imported only when the offline block runs
    return {
        "pynumdiff_butterdiff": (pynumdiff.butterdiff, SearchSpace(
            (Param("filter_order", 0.5, 8.49), Param("cutoff_freq", 1e-3, 0.99, log=True))), {"filter_order"}),
        "pynumdiff_savgoldiff": (pynumdiff.savgoldiff, SearchSpace(
            (Param("degree", 1.5, 5.49), Param("window_size", 5.5, 151.49, log=True),
             Param("smoothing_win", 1.5, 151.49, log=True))), {"degree", "window_size", "smoothing_win"}),
    }


def _offline_block(signals, cfg, bar=None):  # pragma: no cover - optional dependency
    """PyNumDiff's non-causal smoothers, tuned like the others, on the held-out records (not ranked)."""
    rows = []
    try:
        cands = _offline_methods()
    except Exception:
        return rows
    for name, (train, held, _s) in signals.items():
        for m, (fn, space, ints) in cands.items():
            try:
                obj = _OfflineObjective(fn, space, train.y, train.h, train.reference, ints)
                r = tune(m, train.y, train.h, objective=obj, options=_options(cfg), progress=False)
                vals = []
                for rec in held:
                    dx = obj.run(rec.y, r.params)
                    vals.append((M.rmse(dx, rec.reference), M.nrmse(dx, rec.reference)))
                rows.append(dict(signal=name, method=m, rmse=float(np.mean([v[0] for v in vals])),
                                 nrmse=float(np.mean([v[1] for v in vals])),
                                 train_rmse=math.sqrt(r.score),  # tune() raises when no score is finite
                                 params=dict(r.params)))
            except Exception as exc:
                rows.append(dict(signal=name, method=m, rmse=math.nan, nrmse=math.nan, train_rmse=math.nan,
                                 params={}, error=f"{type(exc).__name__}: {exc}"))
            if bar is not None:
                bar.update(1)
    return rows


def run(config: Config | None = None, *, progress: bool | None = False) -> dict:
    """Run the benchmark; return its results (nothing is written).

    Parameters
    ----------
    config : Config, optional
        Default :meth:`Config.quick`.
    progress : bool or None
        Show a tqdm progress bar over (signal, method) pairs (None: when
        stderr is a terminal).

    Returns
    -------
    dict
        ``rows`` (one dict per signal x method: every metric, the tuned
        ``params``, ``train_sse``/``train_rmse``), ``signals`` (name -> kind,
        h, noise, n), ``skipped`` (signal kinds not available and why),
        ``excerpts``, ``offline``, ``config``, ``date``, ``elapsed_s``.
    """
    cfg = (config or Config.quick()).validate()
    t0 = time.perf_counter()
    signals = {}
    skipped = []
    for spec in cfg.signals:
        got = _records(spec, cfg)
        if got is None:
            skipped.append({"kind": spec.kind, **spec.kwargs,
                            "reason": "pynumdiff is not installed" if spec.kind == "pynumdiff"
                            else _servo_absent_reason(cfg)})
            continue
        name = {"servo": "servo_experiment3", "servo_loo": f"servo_loo_{spec.kwargs.get('train', 'experiment1')}"}
        signals[name.get(spec.kind, got[0].name)] = got
    tasks = [(s, m) for s in signals for m in cfg.methods]
    do_offline = cfg.offline and _pynumdiff_available()
    n_off = len(signals) * 2 if do_offline else 0
    show = progress if progress is not None else sys.stderr.isatty()
    bar = None
    if show:
        from tqdm.auto import tqdm  # only when a bar is shown

        bar = tqdm(total=len(tasks) + n_off, desc="sihd bench", file=sys.stderr)
    rows = []
    excerpts = {}
    try:
        for sname, method in tasks:
            train, held, noise = signals[sname]
            if bar is not None:
                bar.set_postfix_str(f"{sname}: {method}")
            t1 = time.perf_counter()
            params, train_sse, searched = tune_method(method, train, cfg)
            t2 = time.perf_counter()
            sc, est = score_method(method, params, held, train.h, noise, cfg)
            row = {"signal": sname, "method": method, **sc, "train_sse": train_sse,
                   "train_rmse": math.sqrt(train_sse) if math.isfinite(train_sse) else math.inf,
                   "params": {k: v for k, v in params.items()}, "searched": list(searched),
                   "tune_s": t2 - t1}
            rows.append(row)
            ex = excerpts.setdefault(sname, {"h": train.h, "reference": held[0].reference, "estimates": {}})
            ex["estimates"][method] = est
            if bar is not None:
                bar.update(1)
        if bar is not None and do_offline:
            bar.set_postfix_str("offline reference (PyNumDiff)")
        offline = _offline_block(signals, cfg, bar) if do_offline else []
    finally:
        if bar is not None:
            bar.close()
    _add_ranks(rows)
    sig_info = {n: {"kind": tr.config.get("kind"), "h": tr.h, "noise_std": noise, "n_train": int(tr.y.size),
                    "n_heldout": [int(r.y.size) for r in held],
                    "train": f"the first half of {tr.name}" if tr.config.get("first_half") else tr.name,
                    "heldout": [f"{r.name} (seed {r.config.get('seed')})" if r.config.get("seed") is not None
                                else r.name for r in held],
                    **({"gain": tr.config["gain"], "lag": tr.config["lag"]} if tr.config.get("kind") == "servo" else {})}
                for n, (tr, held, noise) in signals.items()}
    return {
        "rows": rows, "signals": sig_info, "skipped": skipped, "excerpts": excerpts, "offline": offline,
        "config": cfg.as_dict(), "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "elapsed_s": time.perf_counter() - t0, "version": __version__,
        "pynumdiff": _pynumdiff_available(),
    }


def _add_ranks(rows):
    by = {}
    for r in rows:
        by.setdefault(r["signal"], []).append(r)
    for rs in by.values():
        order = sorted(rs, key=lambda r: (r["rmse"], r["method"]))
        for i, r in enumerate(order):
            r["rank"] = i + 1


def overall_ranking(rows) -> list[tuple[str, float, float, int]]:
    """Methods by median normalized RMSE over signals: (method, median, worst, wins)."""
    by = {}
    for r in rows:
        by.setdefault(r["method"], []).append(r)
    out = []
    for m, rs in by.items():
        v = np.array([r["nrmse"] for r in rs], dtype=float)
        out.append((m, float(np.median(v)), float(np.max(v)), sum(1 for r in rs if r["rank"] == 1)))
    return sorted(out, key=lambda x: (x[1], x[0]))
