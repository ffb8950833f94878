"""Benchmark every differentiator against the ones users would pick instead.

``sihd bench [--quick] [--out DIR] [--force] [--quiet] [--docs FILE]``

Protocol (also written in ``docs/benchmarks.md``):

1. every method of :data:`METHODS` (the paper's schemes and the baselines of
   :mod:`sihd.baselines`) is tuned by the same tuner,
   :func:`sihd.tuning.tune` (seeded differential evolution), with the same
   budget (``maxiter`` generations, ``popsize`` candidates per searched
   parameter), minimizing the paper's SSE (mean square error of the
   derivative over the second half) on a **training record**;
2. the tuned parameters are scored on **held-out records** the tuner never
   saw: other noise seeds of the same simulated signal, or, for the servo,
   another recording (tuned on ``identification_tacho``, scored on
   ``experiment3``). Training and held-out scores are both reported;
3. metrics per (signal, method), on the second half of each held-out record
   and averaged over held-out records: RMSE, SSE, normalized RMSE
   (RMSE / RMS of the reference), peak error, effective delay (integer lag
   that best aligns estimate and reference) and the RMSE after removing it,
   noise gain (derivative RMS over input RMS on a noise-only input of the
   signal's noise level, with the tuned parameters) and throughput
   (samples/s of ``process`` on a 20 000-sample record);
4. only causal methods are ranked (all of :data:`METHODS` are causal);
   ``zero`` is the floor to beat. The overall rank orders methods by their
   median normalized RMSE over signals. PyNumDiff's non-causal smoothers
   appear in a separate "offline reference" block when ``pynumdiff`` is
   importable.

Python API: :class:`BenchConfig` (``.quick()``, ``.full()``),
:func:`run_benchmark` and :func:`write_outputs`.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import io
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from .. import metrics as M
from ..errors import InputError, OutputExistsError

__all__ = ["METHODS", "BASELINE_SPACES", "BENCH_SPACES", "BenchConfig", "SignalSpec", "run_benchmark",
           "write_outputs", "regenerate_docs", "max_lag_for", "overall_ranking", "tune_method", "score_method",
           "leaderboard_markdown", "docs_markdown", "add_arguments", "run", "OUTPUT_FILES"]

#: every causal method benchmarked, in display order
METHODS = (
    "sihd2", "sihd1", "implicit_levant", "implicit_homogeneous", "explicit_levant", "high_gain",
    "explicit_homogeneous", "backward_difference", "butterworth_highpass", "butterworth_lowpass_difference",
    "savitzky_golay_causal", "kalman_ca", "alpha_beta", "zero",
)
SIHD_METHODS = ("sihd1", "sihd2")

OUTPUT_FILES = ("leaderboard.csv", "leaderboard.md", "results.json", "excerpts.png", "rmse_vs_noise.png",
                "accuracy_vs_delay.png", "throughput.png")


# ------------------------------------------------------------ search spaces
def _baseline_spaces():
    from ..tuning import SPACES

    return {m: SPACES[m] for m in METHODS if m in SPACES and m not in SIHD_METHODS}


#: search spaces of the baselines (registered in :data:`sihd.tuning.SPACES`)
BASELINE_SPACES = _baseline_spaces()


def _bench_spaces():
    """Spaces used by the bench for the Levant-type and high-gain schemes.

    :data:`sihd.tuning.SPACES` keeps the paper's lambda1 = lambda2 = 1e6 for
    every scheme, which suits SIHD (its projectors absorb the gains) but
    leaves the explicit and implicit Levant/high-gain differentiators with
    the gain ratio ``lambda1*mu / sqrt(lambda2*mu^2) = 1000`` whatever mu
    (linear case: ``s^2 + 1e6*mu*s + 1e6*mu^2``, damping ratio 500;
    Levant's usual tuning has a ratio of about 1.4): hopelessly overdamped. For a fair comparison the bench fixes
    ``mu = 1`` and searches both effective gains ``lambda1``, ``lambda2`` on
    log scales for those schemes (SIHD keeps the paper's space).
    """
    from ..tuning import Param, SearchSpace

    l1 = Param("lambda1", 1e-1, 1e6, log=True)
    l2 = Param("lambda2", 1e-1, 1e12, log=True)
    alpha = Param("alpha", 0.5 + 1e-9, 1.0 - 1e-9)
    return {
        "explicit_levant": SearchSpace((l1, l2), {"mu": 1.0}),
        "implicit_levant": SearchSpace((l1, l2), {"mu": 1.0}),
        "high_gain": SearchSpace((l1, l2), {"mu": 1.0}),
        "explicit_homogeneous": SearchSpace((Param("alpha", 0.5, 1.0), l1, l2), {"mu": 1.0}),
        "implicit_homogeneous": SearchSpace((alpha, l1, l2), {"mu": 1.0}),
    }


BENCH_SPACES = _bench_spaces()


def _space_for(method: str, h: float):
    """The space searched for ``method`` at period ``h``.

    :data:`BENCH_SPACES` for the Levant-type and high-gain schemes, the
    registered space otherwise (a ``cutoff`` kept below Nyquist).
    """
    from ..tuning import get_space

    return get_space(method, BENCH_SPACES.get(method), h=h)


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


# ------------------------------------------------------------ configuration
@dataclass(frozen=True)
class SignalSpec:
    """One benchmark signal: a generator of :mod:`sihd.signals.testsignals`.

    ``kind`` is ``"rc"``, ``"chirp"``, ``"double_integrator"``, ``"rc_square"``,
    ``"servo"`` or ``"pynumdiff"``; ``kwargs`` go to the generator (``h``
    included); records differ only by their noise seed.
    """

    kind: str
    kwargs: dict = field(default_factory=dict)


@dataclass
class BenchConfig:
    """What a benchmark run does.

    Attributes
    ----------
    signals : list of SignalSpec
    methods : tuple of str
        Methods to benchmark (names of :data:`sihd.METHODS`).
    maxiter, popsize : int
        Tuning budget, the same for every method (see :func:`sihd.tuning.tune`).
    train_seed : int
        Noise seed of the training record.
    heldout_seeds : tuple of int
        Noise seeds of the held-out records.
    tune_seed : int
        Seed of the optimizer.
    max_lag : int
        Largest lag (samples) tried by the delay estimator (clipped to n/8).
    throughput_samples : int
        Length of the record timed for throughput.
    excerpt_methods : tuple of str
        Methods drawn in the excerpt figure (with the best of each signal).
    offline : bool
        Run PyNumDiff's offline block when ``pynumdiff`` is importable.
    label : str
        ``"quick"``, ``"full"`` or ``"custom"`` (recorded in the outputs).
    servo_dir : str, optional
        Folder of the servo recordings (default: searched as
        :func:`sihd.signals.servo.candidate_folders` says).
    """

    signals: list = field(default_factory=list)
    methods: tuple = METHODS
    maxiter: int = 40
    popsize: int = 8
    train_seed: int = 0
    heldout_seeds: tuple = (1, 2, 3)
    tune_seed: int = 0
    max_lag: int = 100
    throughput_samples: int = 20000
    excerpt_methods: tuple = ("sihd2", "butterworth_highpass", "kalman_ca")
    offline: bool = True
    label: str = "custom"
    servo_dir: str | None = None

    @classmethod
    def full(cls) -> "BenchConfig":
        """The full grid (about 10 to 20 minutes on 2 cores)."""
        sig = [SignalSpec("rc", dict(h=h, noise_std=s, duration=1.0)) for h in (2e-4, 2e-3) for s in (0.005, 0.05, 0.2)]
        sig += [
            SignalSpec("chirp", dict(h=1e-3, duration=4.0, f0=0.5, f1=20.0, noise_std=0.01)),
            SignalSpec("double_integrator", dict(h=1e-3, duration=2.0, p_max=10.0, period=0.2, noise_std=1e-3)),
            SignalSpec("rc_square", dict(h=2e-4, duration=0.5, noise_std=0.05)),
            SignalSpec("servo", {}),
        ]
        sig += [SignalSpec("pynumdiff", dict(problem=p, dt=0.01, noise_std=s))
                for p in ("sine", "triangle", "pop_dyn", "linear_autonomous", "pi_cruise_control", "lorenz_x")
                for s in (0.01, 0.1)]
        return cls(signals=sig, maxiter=30, popsize=8, label="full")

    @classmethod
    def quick(cls) -> "BenchConfig":
        """A reduced grid (well under 2 minutes)."""
        sig = [
            SignalSpec("rc", dict(h=2e-3, noise_std=0.05, duration=1.0)),
            SignalSpec("rc", dict(h=2e-3, noise_std=0.2, duration=1.0)),
            SignalSpec("chirp", dict(h=2e-3, duration=2.0, f0=0.5, f1=10.0, noise_std=0.01)),
            SignalSpec("double_integrator", dict(h=2e-3, duration=1.0, p_max=10.0, period=0.2, noise_std=1e-3)),
            SignalSpec("rc_square", dict(h=1e-3, duration=0.4, noise_std=0.05)),
            SignalSpec("servo", {}),
        ]
        return cls(signals=sig, maxiter=6, popsize=4, heldout_seeds=(1,), throughput_samples=5000,
                   offline=False, label="quick")

    def validate(self) -> "BenchConfig":
        import sihd

        for m in self.methods:
            if m not in sihd.METHODS:
                raise ValueError(f"method {m!r} is unknown: choose from {sorted(sihd.METHODS)}")
        if int(self.maxiter) < 1 or int(self.popsize) < 2:
            raise ValueError(f"maxiter={self.maxiter} must be >= 1 and popsize={self.popsize} >= 2")
        if not self.heldout_seeds:
            raise ValueError("heldout_seeds must name at least one held-out record")
        if self.train_seed in self.heldout_seeds:
            raise ValueError(f"train_seed={self.train_seed} must differ from the held-out seeds {self.heldout_seeds}")
        if not self.signals:
            raise ValueError("no signal to benchmark")
        return self

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["signals"] = [{"kind": s.kind, **s.kwargs} for s in self.signals]
        return d


# ------------------------------------------------------------ signals
def _pynumdiff_available() -> bool:
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import pynumdiff  # noqa: F401
    except Exception:
        return False
    return True


def _records(spec: SignalSpec, cfg: BenchConfig):
    """(training record, [held-out records], noise_std) for a spec, or None if unavailable."""
    from ..signals import testsignals as T

    kind = spec.kind
    if kind == "servo":
        from ..signals import servo

        folder = cfg.servo_dir if cfg.servo_dir is not None else servo.default_folder()
        if not servo.servo_available(folder):
            return None
        d = servo.load_servo(folder)
        # noise on the angle: the encoder quantization step (rad) / sqrt(12)
        return d.identification, [d.experiment], 1.534e-3 / math.sqrt(12.0)
    if kind == "pynumdiff":
        if not _pynumdiff_available():
            return None
        return _pynumdiff_records(spec, cfg)
    gen = {"rc": T.rc_sine, "chirp": T.chirp, "double_integrator": T.double_integrator,
           "rc_square": T.rc_square}.get(kind)
    if gen is None:
        raise ValueError(f"signal kind {kind!r} is unknown")
    kw = dict(spec.kwargs)
    h = kw.pop("h")
    train = gen(h, seed=cfg.train_seed, **kw)
    held = [gen(h, seed=s, **kw) for s in cfg.heldout_seeds]
    return train, held, train.noise_std


def _servo_absent_reason(cfg) -> str:
    from ..signals import servo

    where = [cfg.servo_dir] if cfg.servo_dir is not None else [str(f) for f in servo.candidate_folders()]
    return ("the servo recordings are absent (looked in " + ", ".join(where)
            + "; name their folder with --servo-dir or $SIHD_SERVO_DIR)")


def _pynumdiff_records(spec, cfg):  # pragma: no cover - optional dependency
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from pynumdiff.utils import simulate

    from ..signals.testsignals import TestSignal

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
    import inspect

    try:
        return name in inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False


# ------------------------------------------------------------ tuning & scoring
def _objective(method, y, h, ref, space):
    from ..tuning import SSEObjective

    return SSEObjective(method, y, h, ref, space=space)


def tune_method(method: str, train, cfg: BenchConfig) -> tuple[dict, float, tuple]:
    """Tune ``method`` on the training record.

    Returns
    -------
    (params, train_sse, searched) : dict, float, tuple of str
        Every keyword parameter (fixed ones included), the SSE on the
        training record, and the names of the searched parameters.
    """
    from ..methods import get_method
    from ..tuning import tune

    cls = get_method(method)
    if not cls.param_ranges:
        d = cls(h=train.h)
        est = d.process(train.y).x2
        return {}, M.sse(est, train.reference), ()
    sp = _space_for(method, train.h)
    obj = _objective(method, train.y, train.h, train.reference, sp)
    r = tune(method, train.y, train.h, objective=obj, maxiter=cfg.maxiter, popsize=cfg.popsize,
             seed=cfg.tune_seed, progress=False)
    return dict(r.params), float(r.score), tuple(sp.names)


def _throughput(method, params, h, n, noise_std):
    from ..methods import make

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
    from ..methods import make
    from ..signals.testsignals import noise_only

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
    out["rmse_sd"] = float(np.std([r["rmse"] for r in rows])) if len(rows) > 1 else 0.0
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
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return np.asarray(self.fn(y, self.h, **p)[1], dtype=np.float64)

    def score_population(self, X):
        X = self.space.as_matrix(X)
        out = np.empty(X.shape[0])
        for i, x in enumerate(X):
            try:
                d = self.run(self.y, self.params_of(x))
                v = float(np.mean((d[self.i0:] - self.ref[self.i0:]) ** 2))
            except Exception:
                v = math.inf
            out[i] = v if math.isfinite(v) else math.inf
        return out


def _offline_methods():  # pragma: no cover - optional dependency
    import warnings

    from ..tuning import Param, SearchSpace

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import pynumdiff
    return {
        "pynumdiff_butterdiff": (pynumdiff.butterdiff, SearchSpace(
            (Param("filter_order", 0.5, 8.49), Param("cutoff_freq", 1e-3, 0.99, log=True))), {"filter_order"}),
        "pynumdiff_savgoldiff": (pynumdiff.savgoldiff, SearchSpace(
            (Param("degree", 1.5, 5.49), Param("window_size", 5.5, 151.49, log=True),
             Param("smoothing_win", 1.5, 151.49, log=True))), {"degree", "window_size", "smoothing_win"}),
    }


def _offline_block(signals, cfg, bar=None):  # pragma: no cover - optional dependency
    """PyNumDiff's non-causal smoothers, tuned like the others, on the held-out records (not ranked)."""
    from ..tuning import tune

    rows = []
    try:
        cands = _offline_methods()
    except Exception:
        return rows
    for name, (train, held, _s) in signals.items():
        for m, (fn, space, ints) in cands.items():
            try:
                obj = _OfflineObjective(fn, space, train.y, train.h, train.reference, ints)
                r = tune(m, train.y, train.h, objective=obj, maxiter=cfg.maxiter, popsize=cfg.popsize,
                         seed=cfg.tune_seed, progress=False)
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


def run_benchmark(config: BenchConfig | None = None, *, progress: bool | None = False) -> dict:
    """Run the benchmark.

    Parameters
    ----------
    config : BenchConfig, optional
        Default :meth:`BenchConfig.quick`.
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
    cfg = (config or BenchConfig.quick()).validate()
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
        signals[got[0].name if spec.kind != "servo" else "servo_experiment3"] = got
    tasks = [(s, m) for s in signals for m in cfg.methods]
    do_offline = cfg.offline and _pynumdiff_available()
    n_off = len(signals) * 2 if do_offline else 0
    show = progress if progress is not None else sys.stderr.isatty()
    bar = None
    if show:
        from tqdm.auto import tqdm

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
                    "n_heldout": [int(r.y.size) for r in held], "train": tr.name,
                    "heldout": [f"{r.name} (seed {r.config.get('seed')})" if r.config.get("seed") is not None
                                else r.name for r in held],
                    **({"gain": tr.config["gain"], "lag": tr.config["lag"]} if tr.config.get("kind") == "servo" else {})}
                for n, (tr, held, noise) in signals.items()}
    return {
        "rows": rows, "signals": sig_info, "skipped": skipped, "excerpts": excerpts, "offline": offline,
        "config": cfg.as_dict(), "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "elapsed_s": time.perf_counter() - t0, "version": _version(),
        "pynumdiff": _pynumdiff_available(),
    }


def _version():
    try:
        from .. import __version__

        return __version__
    except ImportError:  # pragma: no cover
        return "?"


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


# ------------------------------------------------------------ reports
_CSV_METRICS = ("rank", "rmse", "rmse_sd", "nrmse", "sse", "peak_error", "delay", "delay_s", "rmse_delay_compensated",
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
    import csv

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(("signal", "method") + _CSV_METRICS + ("params",))
    for r in res["rows"]:
        w.writerow([r["signal"], r["method"]] + [repr(r[k]) if isinstance(r[k], float) else r[k] for k in _CSV_METRICS]
                   + [json.dumps(r["params"], sort_keys=True)])
    return buf.getvalue()


def _params_text(r):
    """The searched parameters of a row (fixed ones are in leaderboard.csv)."""
    keep = r.get("searched") or list(r["params"])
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


def regenerate_docs(out: str, docs: str, *, force: bool = False, command: str | None = None) -> str:
    """Rewrite the docs page from a finished run's ``results.json`` in ``out``.

    Figures are not redrawn (they are linked from ``out``). Returns ``docs``.
    """
    from ..io import atomic_write_text

    path = os.path.join(out, "results.json")
    try:
        with open(path, encoding="utf-8") as fh:
            res = json.load(fh)
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read the results of a run ({exc})") from None
    if command:
        res["command"] = command
    rel = os.path.relpath(os.path.abspath(out), os.path.dirname(os.path.abspath(docs)))
    atomic_write_text(docs, docs_markdown(res, rel), force=force)
    return docs


def docs_markdown(res: dict, figdir: str = ".") -> str:
    """The docs page: protocol, results, where SIHD wins and loses, figures."""
    cfg = res["config"]
    cmd = command_line(res)
    fig = lambda name: os.path.join(figdir, name).replace(os.sep, "/")  # noqa: E731
    L = ["# Benchmarks", "",
         f"Generated by `{cmd}` on {res['date']} (sihd {res['version']}, {res['elapsed_s'] / 60:.1f} min). "
         "Every number and figure below comes from that run's `leaderboard.csv`; rerun the command to "
         "regenerate them. The full set of signals needs the servo recordings (found in "
         "`../shared/data/inteco_servo` beside the source checkout or the current directory, or named by "
         "`--servo-dir DIR`) and `pynumdiff` (`pip install \".[bench]\"`, for its test signals and the offline "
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
         "`experiment3.mat`. Both the training RMSE and the held-out RMSE are reported: a method that only "
         "shines on its training record shows a large gap.",
         "- **Metrics** (second half of each held-out record, averaged over records): RMSE and SSE of the "
         "derivative; nRMSE = RMSE / RMS of the reference (the `zero` estimator scores 1); peak error; the "
         "effective delay (integer lag, in samples, that minimizes the mean square error between the "
         "estimate and the shifted reference) and the RMSE after removing it; the noise gain (RMS of the "
         "derivative estimate on white noise of the signal's noise level, divided by that level, in 1/s, "
         "with the tuned parameters); throughput (samples/s of `process` on a single-channel record, "
         "this machine, shared).",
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


# ------------------------------------------------------------ outputs
def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return None
    raise TypeError(f"not JSON serializable: {type(o).__name__}")


def write_outputs(res: dict, out: str, *, force: bool = False, docs: str | None = None) -> list[str]:
    """Write the leaderboard, the results and the figures into ``out``.

    Existing outputs are never replaced unless ``force`` (OutputExistsError,
    checked for every file before anything is written). Each file is
    written atomically. With ``docs``, the docs page is written there too,
    its figure links relative to it.

    Returns
    -------
    list of str
        Paths written.
    """
    from ..io import atomic_write_bytes, atomic_write_text
    from ..plots import bench as plots

    os.makedirs(out, exist_ok=True)
    targets = [os.path.join(out, f) for f in OUTPUT_FILES] + ([docs] if docs else [])
    if not force:
        clash = [p for p in targets if os.path.lexists(p)]
        if clash:
            raise OutputExistsError(f"{clash[0]} exists; use --force to replace it")
    if docs and not os.path.isdir(os.path.dirname(os.path.abspath(docs))):
        raise InputError(f"{docs}: the directory {os.path.dirname(os.path.abspath(docs))} does not exist")
    written = []
    atomic_write_text(os.path.join(out, "leaderboard.csv"), leaderboard_csv(res), force=force)
    atomic_write_text(os.path.join(out, "leaderboard.md"), leaderboard_markdown(res), force=force)
    js = {k: v for k, v in res.items() if k != "excerpts"}
    atomic_write_text(os.path.join(out, "results.json"),
                      json.dumps(js, indent=1, default=_json_default, allow_nan=True) + "\n", force=force)
    written += [os.path.join(out, f) for f in ("leaderboard.csv", "leaderboard.md", "results.json")]
    for name, png in plots.draw_all(res).items():
        atomic_write_bytes(os.path.join(out, name), png, force=force)
        written.append(os.path.join(out, name))
    if docs:
        rel = os.path.relpath(os.path.abspath(out), os.path.dirname(os.path.abspath(docs)))
        atomic_write_text(docs, docs_markdown(res, rel), force=force)
        written.append(docs)
    return written


# ------------------------------------------------------------ CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true", help="reduced grid (under 2 minutes)")
    parser.add_argument("--out", default="bench_results", help="output directory (default: bench_results)")
    parser.add_argument("--docs", default=None, metavar="FILE",
                        help="also write the docs page (e.g. docs/benchmarks.md), figures linked from --out")
    parser.add_argument("--force", action="store_true", help="replace existing outputs")
    parser.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    parser.add_argument("--servo-dir", default=None, metavar="DIR",
                        help="folder of the servo recordings (default: $SIHD_SERVO_DIR, else "
                             "../shared/data/inteco_servo beside the source checkout or the current directory); "
                             "the servo signal is skipped when they are absent")


def run(args) -> int:
    cfg = BenchConfig.quick() if args.quick else BenchConfig.full()
    if args.servo_dir is not None:
        from ..signals import servo

        if not servo.servo_available(args.servo_dir):
            raise InputError(f"--servo-dir {args.servo_dir}: does not hold both {servo.IDENT} and "
                             f"{servo.EXPERIMENT}")
        cfg.servo_dir = str(args.servo_dir)
    # fail before the run, not after it
    if not args.force:
        for f in OUTPUT_FILES:
            p = os.path.join(args.out, f)
            if os.path.lexists(p):
                raise OutputExistsError(f"{p} exists; use --force to replace it")
        if args.docs and os.path.lexists(args.docs):
            raise OutputExistsError(f"{args.docs} exists; use --force to replace it")
    res = run_benchmark(cfg, progress=None if not args.quiet else False)
    res["command"] = ("sihd bench" + (" --quick" if args.quick else "") + f" --out {args.out}"
                      + (f" --docs {args.docs}" if args.docs else "")
                      + (f" --servo-dir {args.servo_dir}" if args.servo_dir is not None else ""))
    write_outputs(res, args.out, force=args.force, docs=args.docs)
    if not args.quiet:
        print(f"sihd bench: {len(res['rows'])} rows, {len(res['signals'])} signals in {res['elapsed_s']:.0f} s "
              f"-> {args.out}")
        for m, med, _w, wins in overall_ranking(res["rows"])[:5]:
            print(f"  {m:32s} median nRMSE {med:.3g}  wins {wins}")
    return 0
