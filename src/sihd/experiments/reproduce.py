"""Redo the paper's Section VI experiment: RC data, Butterworth, tuned SIHD-1/2, Figs. 4-8.

``sihd reproduce [--out DIR] [--seed N] [--robust K] [--data FILE] [--quiet] [--force]``

By default the RC circuit and the scope are simulated (:mod:`sihd.signals.rc`)
at the paper's two sampling periods; with ``--data FILE`` a real recording
(columns t, v_c, v_r) replaces the simulation. For each period:

1. the Butterworth baseline (:mod:`sihd.signals.filters`) gives the SSE that
   normalizes every other (Figs. 7-8);
2. the paper's protocol: SIHD-1 and SIHD-2 are tuned (lambda1 = lambda2 = 1e6
   fixed, theta, alpha, mu searched by :func:`sihd.tuning.tune`) and scored
   on the same record (``params``, ``sse``, ``normalized_sse``);
3. the held-out check: they are tuned again on ``K`` other noise
   realizations of the same circuit (``robust_params``) and scored on
   ``heldout`` fresh ones the tuner never saw (``heldout_normalized_sse``).
   For a real recording, the first half is the training record and the
   second half the held-out one.

The SSE is the paper's footnote 2 (mean square error over the second half)
against the measured reference ``v_r/(RC)`` (39), as the paper does; with
``--reference true`` the noiseless derivative is used instead (simulation
only).

Python API: :func:`reproduce` (a :class:`ReproduceConfig` in, the results
dict out) and :func:`write_outputs`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError, OutputExistsError
from ..signals import rc as rcmod
from ..signals.filters import CUTOFF_DEFAULT, butterworth_derivative

__all__ = ["ReproduceConfig", "reproduce", "write_outputs", "add_arguments", "run", "PAPER", "OUTPUT_FILES"]

#: the paper's table (Section VI): parameters and SSE in (V/s)^2
PAPER = {
    2e-4: {
        "butterworth": {"sse": 2.31e3, "params": {}},
        "sihd1": {"sse": 3.4e2, "params": {"theta1": 0.95, "alpha": 0.64, "mu": 400.0}},
        "sihd2": {"sse": 2.2e2, "params": {"theta1": 0.98, "theta2": 0.37, "alpha": 0.76, "mu": 0.74}},
    },
    2e-3: {
        "butterworth": {"sse": 1.78e3, "params": {}},
        "sihd1": {"sse": 3.9e2, "params": {"theta1": 0.71, "alpha": 0.77, "mu": 400.0}},
        "sihd2": {"sse": 3.7e2, "params": {"theta1": 0.75, "theta2": 0.73, "alpha": 0.65, "mu": 99.9}},
    },
}

METHODS = ("butterworth", "sihd1", "sihd2")
#: config fields that only describe the simulation (rejected with ``data``)
SIMULATION_ONLY = ("h1", "h2", "omega", "amplitude", "duration", "noise_std", "noise_std_r", "bits", "full_scale",
                   "hum_amplitude", "hum_frequency", "robust", "heldout")
LABELS = {"butterworth": "Butterworth", "sihd1": "SIHD-1", "sihd2": "SIHD-2"}
FIGURES = ("fig4.png", "fig5.png", "fig6.png", "fig7.png", "fig8.png")
OUTPUT_FILES = ("results.json", "table.md", "report.md") + FIGURES  # plus data_h, train_h, heldout_h<h>.csv per period
_MARKER = "sihd reproduce"


@dataclass
class ReproduceConfig:
    """Every input that determines a ``sihd reproduce`` run.

    Circuit and scope (simulation): ``R`` (ohm), ``C`` (F), ``omega``
    (rad/s), ``amplitude`` (V peak), ``duration`` (s), ``noise_std`` and
    ``noise_std_r`` (V, on v_c and v_r; None = same as v_c), ``bits`` and
    ``full_scale`` (ADC, V), ``hum_amplitude`` (V) and ``hum_frequency``
    (Hz); ``h1``, ``h2`` the sampling periods (s).

    Real data: ``data`` (path of a CSV/npz with t, v_c, v_r) and
    ``decimate`` (the second period is the file's period times this, by
    keeping every ``decimate``-th sample; 1 = one period only).

    Protocol: ``seed`` (noise and optimizer), ``robust`` (K training
    realizations for ``robust_params``), ``heldout`` (fresh realizations
    scoring them), ``reference`` ("measured": v_r/(RC) as the paper;
    "true": the noiseless derivative), ``cutoff`` (Butterworth, Hz),
    ``maxiter``/``popsize``/``restarts`` (optimizer budget: generations,
    population multiplier, independent differential-evolution runs).
    """

    seed: int = 0
    robust: int = 3
    heldout: int = 16
    data: str | None = None
    decimate: int = 10
    h1: float = 2e-4
    h2: float = 2e-3
    R: float = rcmod.R_DEFAULT
    C: float = rcmod.C_DEFAULT
    omega: float = rcmod.OMEGA_DEFAULT
    amplitude: float = rcmod.AMPLITUDE_DEFAULT
    duration: float = rcmod.DURATION_DEFAULT
    noise_std: float = rcmod.NOISE_DEFAULT
    noise_std_r: float | None = None
    bits: int | None = None
    full_scale: float | None = None
    hum_amplitude: float = 0.0
    hum_frequency: float = 50.0
    cutoff: float = CUTOFF_DEFAULT
    reference: str = "measured"
    maxiter: int = 60
    popsize: int = 12
    restarts: int = 2
    methods: tuple = ("sihd1", "sihd2")

    def validate(self) -> "ReproduceConfig":
        from .._validation import POSITIVE, Range, check_choice, check_real

        nonneg = Range(0.0, math.inf)
        for name in ("h1", "h2", "R", "C", "duration", "cutoff", "hum_frequency"):
            setattr(self, name, check_real(name, getattr(self, name), POSITIVE))
        for name in ("noise_std", "hum_amplitude", "omega"):
            setattr(self, name, check_real(name, getattr(self, name), nonneg))
        self.amplitude = check_real("amplitude", self.amplitude, Range())
        if self.noise_std_r is not None:
            self.noise_std_r = check_real("noise_std_r", self.noise_std_r, nonneg)
        for name, lo in (("seed", 0), ("robust", 1), ("heldout", 1), ("decimate", 1), ("maxiter", 1),
                         ("popsize", 2), ("restarts", 1)):
            setattr(self, name, int(check_real(name, getattr(self, name), Range(lo, math.inf, integer=True))))
        if self.bits is not None:
            self.bits = int(check_real("bits", self.bits, Range(2, 32, integer=True)))
            if self.full_scale is None:
                raise ValueError("bits needs full_scale (the ADC range half-width in V)")
        if self.full_scale is not None:
            self.full_scale = check_real("full_scale", self.full_scale, POSITIVE)
            if self.bits is None:
                raise ValueError(f"full_scale={self.full_scale:g} V needs bits (the ADC resolution); "
                                 "without bits there is no quantization")
        check_choice("reference", self.reference, ("measured", "true"))
        if self.data is not None and self.reference == "true":
            raise ValueError("reference='true' needs the simulation: a real recording has no noiseless derivative")
        defaults = ReproduceConfig()
        if self.data is not None:
            extra = [k for k in SIMULATION_ONLY if getattr(self, k) != getattr(defaults, k)]
            if extra:
                raise _simulation_only_error([f"{k} (--{_OPTIONS[k]})" for k in extra])
        elif self.decimate != defaults.decimate:
            raise ValueError(f"decimate={self.decimate} (--decimate) applies with data (--data) only")
        if self.data is None:
            if _h_name(self.h1) == _h_name(self.h2):
                raise ValueError(f"h1={self.h1!r} s and h2={self.h2!r} s must differ (to 6 significant digits, "
                                 f"which name the files data_h<h>.csv): the experiment compares two sampling periods")
            for name in ("h1", "h2"):
                h = getattr(self, name)
                if self.cutoff >= 0.5 / h:
                    raise ValueError(f"cutoff={self.cutoff:g} Hz must be below the Nyquist frequency of {name}={h:g} s, "
                                     f"{0.5 / h:g} Hz")
                if round(self.duration / h) < 8:
                    raise ValueError(f"duration={self.duration:g} s gives fewer than 8 samples at {name}={h:g} s")
        self.methods = tuple(self.methods)
        for m in self.methods:
            check_choice("method", m, ("sihd1", "sihd2"))
        return self

    def as_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["methods"] = list(self.methods)
        return d


# ------------------------------------------------------------------ the data
def _simulation_only_error(names: list[str]) -> ValueError:
    """The error for simulation options given with a recording (``names`` as the caller spells them)."""
    return ValueError(", ".join(names) + (" applies" if len(names) == 1 else " apply")
                      + " to the simulation only: a recording sets its own sampling period and noise, and is split "
                      "into a training first half and a held-out second half")


def _scope_kw(cfg: ReproduceConfig) -> dict:
    return dict(duration=cfg.duration, R=cfg.R, C=cfg.C, omega=cfg.omega, amplitude=cfg.amplitude,
                noise_std=cfg.noise_std, noise_std_r=cfg.noise_std_r, bits=cfg.bits, full_scale=cfg.full_scale,
                hum_amplitude=cfg.hum_amplitude, hum_frequency=cfg.hum_frequency)


def _ref(rec, cfg) -> np.ndarray:
    return rec.reference_true if cfg.reference == "true" else rec.reference


def _datasets(cfg: ReproduceConfig) -> list[dict]:
    """Per sampling period: the main record and the training/held-out matrices."""
    out = []
    if cfg.data is None:
        for ih, h in enumerate((cfg.h1, cfg.h2)):
            main = rcmod.rc_experiment(h, seed=cfg.seed, **_scope_kw(cfg))
            # independent streams for training and held-out realizations: [seed, period, role, index]
            train = [rcmod.rc_experiment(h, seed=np.random.default_rng([cfg.seed, ih, 1, i]), **_scope_kw(cfg))
                     for i in range(cfg.robust)]
            test = [rcmod.rc_experiment(h, seed=np.random.default_rng([cfg.seed, ih, 2, i]), **_scope_kw(cfg))
                    for i in range(cfg.heldout)]
            out.append(dict(
                h=h, main=main,
                y=main.v_c, ref=_ref(main, cfg), t_train=main.t, t_test=main.t,
                y_train=np.column_stack([r.v_c for r in train]),
                ref_train=np.column_stack([_ref(r, cfg) for r in train]),
                y_test=np.column_stack([r.v_c for r in test]),
                ref_test=np.column_stack([_ref(r, cfg) for r in test]),
                heldout_kind=f"{cfg.heldout} fresh noise realization{'s' if cfg.heldout != 1 else ''}",
                train_kind=f"{cfg.robust} other noise realization{'s' if cfg.robust != 1 else ''}",
            ))
        return out
    from ..signals.recording import MIN_SAMPLES, load_rc_recording

    sha = None
    if cfg.data != "-":  # a file (standard input cannot be read twice)
        import hashlib

        try:
            with open(cfg.data, "rb") as fh:
                sha = hashlib.sha256(fh.read()).hexdigest()
        except OSError:
            pass  # the loader names the problem
    rec = load_rc_recording(cfg.data, R=cfg.R, C=cfg.C)
    recs = [rec]
    if cfg.decimate > 1:
        q = cfg.decimate
        if rec.t.size // q >= 2 * MIN_SAMPLES:
            hq = float(f"{rec.h * q:.12g}")  # as the file's own period: no rounding noise in names and JSON
            recs.append(rcmod.RCRecord(t=rec.t[::q] - rec.t[0], h=hq, v_c=rec.v_c[::q], v_r=rec.v_r[::q],
                                       reference=rec.reference[::q], R=rec.R, C=rec.C,
                                       config={**rec.config, "decimate": q, "h": hq}))
    for r in recs:
        if cfg.cutoff >= 0.5 / r.h:
            raise InputError(
                f"{cfg.data}: cutoff={cfg.cutoff:g} Hz (--cutoff) must be below the Nyquist frequency "
                f"{0.5 / r.h:g} Hz of the period {r.h:g} s"
                + (f" (the file's period times --decimate {cfg.decimate})" if r is not rec else ""))
        n = r.t.size
        half = n // 2
        if half < MIN_SAMPLES // 2:
            raise InputError(f"{cfg.data}: {n} samples at h={r.h:g} s are too few to split into training and held-out halves")
        out.append(dict(
            h=r.h, main=r, y=r.v_c, ref=r.reference, t_train=r.t[:half], t_test=r.t[half:2 * half],
            y_train=r.v_c[:half, None].copy(), ref_train=r.reference[:half, None].copy(),
            y_test=r.v_c[half:2 * half, None].copy(), ref_test=r.reference[half:2 * half, None].copy(),
            heldout_kind="the second half of the recording", train_kind="the first half of the recording",
            sha256=sha,
        ))
    return out


# ----------------------------------------------------------------- the work
def _mean_sse(est: np.ndarray, ref: np.ndarray) -> float:
    """Footnote-2 SSE over the second half, averaged over the columns of (n, r) arrays."""
    est = est.reshape(ref.shape)
    i0 = ref.shape[0] // 2
    d = est[i0:] - ref[i0:]
    return float(np.mean(np.mean(d * d, axis=0)))


def _tune_best(method, y, h, ref, cfg, progress, label):
    """Best of ``cfg.restarts`` seeded differential-evolution runs."""
    from ..tuning import tune

    best = None
    total = 0
    for k in range(cfg.restarts):
        if progress is not None:
            progress.set_description(f"{label} ({k + 1}/{cfg.restarts})", refresh=False)
        r = tune(method, y, h, ref, maxiter=cfg.maxiter, popsize=cfg.popsize, seed=cfg.seed * 1000 + k,
                 progress=False if progress is None else progress)
        total += r.nfev
        if best is None or r.score < best.score:
            best = r
    best.nfev = total
    return best


def _clean(p: dict) -> dict:
    return {k: float(v) for k, v in p.items()}


def reproduce(config: ReproduceConfig | None = None, *, progress: bool | None = False,
              keep_series: bool = True) -> dict[str, Any]:
    """Run the Section VI experiment.

    Parameters
    ----------
    config : ReproduceConfig, optional
        Default: the paper's set-up (see :class:`ReproduceConfig`).
    progress : bool or None
        Progress bars of the tuner (None: on a terminal).
    keep_series : bool
        Include the signals and estimates (numpy arrays) under ``"series"``
        (needed by the figures; left out of ``results.json``).

    Returns
    -------
    dict
        ``{"rows": [...], "config": {...}, "elapsed_s": float, "series": [...]}``;
        each row has ``h``, ``method``, ``sse``, ``normalized_sse``,
        ``params``, ``heldout_normalized_sse``, ``robust_params`` (schema of
        issue 3) and extra fields (``paper_sse``, ``on_bound``,
        ``heldout_normalized_sse_of_params``, ``sse_true`` for a simulation).
    """
    t0 = time.perf_counter()
    cfg = dataclasses.replace(config or ReproduceConfig()).validate()
    rows = []
    series = []
    datasets = _datasets(cfg)
    warnings = []
    if cfg.data is not None and cfg.decimate > 1 and len(datasets) == 1:
        from ..signals.recording import MIN_SAMPLES

        warnings.append(
            f"{cfg.data}: {datasets[0]['main'].t.size} samples are too few to decimate by {cfg.decimate} "
            f"(need {2 * MIN_SAMPLES * cfg.decimate}): one sampling period only, no Figs. 6 and 8")
    bar = _progress_bar(progress, len(datasets) * len(cfg.methods) * 2 * cfg.restarts * cfg.maxiter)
    try:
        for ds in datasets:
            _one_period(cfg, ds, bar, rows, series)
    finally:
        if bar is not None:
            bar.close()
    res = {"rows": rows, "config": _config_record(cfg, datasets), "elapsed_s": time.perf_counter() - t0,
           "program": f"{_MARKER} (sihd {_version()})",
           "protocol": {"train": datasets[0]["train_kind"], "heldout": datasets[0]["heldout_kind"]},
           "warnings": list(warnings)}
    if keep_series:
        res["series"] = series
    return res


def _progress_bar(progress, total: int):
    """One tqdm bar for the whole run (a generation of one tuning = 1), or None."""
    from ..tuning import _want_progress

    if not _want_progress(progress):
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:  # the bar is a convenience
        return None
    return tqdm(total=total, desc="sihd reproduce", unit="gen", leave=False, file=sys.stderr)


def _one_period(cfg: ReproduceConfig, ds: dict, bar, rows: list, series: list) -> None:
    """Baseline, tunings and scores at one sampling period; appends to ``rows`` and ``series``."""
    from ..methods import make
    from ..tuning import SSEObjective

    h = ds["h"]
    main = ds["main"]
    bw = butterworth_derivative(main.v_c, h, cfg.cutoff)
    sse_bw = _mean_sse(bw, ds["ref"])
    bw_test = butterworth_derivative(ds["y_test"], h, cfg.cutoff)
    sse_bw_test = _mean_sse(bw_test, ds["ref_test"])
    for what, v in (("", sse_bw), (" on the held-out data", sse_bw_test)):
        if not (math.isfinite(v) and v > 0.0):
            raise InputError(f"h={h:g} s: the Butterworth SSE{what} is {v:g}, nothing to normalize by "
                             "(a record with neither signal nor noise?)")
    paper = PAPER.get(_paper_key(h), {})
    ser = {"h": h, "t": main.t, "v_c": main.v_c, "reference": ds["ref"], "estimates": {"butterworth": bw}}
    if main.reference_true is not None:
        ser["reference_true"] = main.reference_true
    row_bw = {
        "h": h, "method": "butterworth", "sse": sse_bw, "normalized_sse": 1.0,
        "params": {"cutoff": cfg.cutoff}, "heldout_normalized_sse": 1.0, "robust_params": {"cutoff": cfg.cutoff},
        "heldout_sse": sse_bw_test, "paper_sse": paper.get("butterworth", {}).get("sse"),
        "paper_normalized_sse": 1.0 if paper else None,
    }
    if main.reference_true is not None:
        row_bw["sse_true"] = _mean_sse(bw, main.reference_true)
    rows.append(row_bw)
    for m in cfg.methods:
        lab = f"{LABELS[m]} h={h:g}"
        r_in = _tune_best(m, ds["y"], h, ds["ref"], cfg, bar, f"{lab} paper protocol")
        r_rb = _tune_best(m, ds["y_train"], h, ds["ref_train"], cfg, bar, f"{lab} robust")
        dm = make(m, h, **r_in.params)
        full = dm.process(main.v_c)
        est = full.x2
        sse_m = _mean_sse(est, ds["ref"])
        test = SSEObjective(m, ds["y_test"], h, ds["ref_test"])
        names = test.space.names
        s_rb, s_in = test.score_population(np.array([[r_rb.params[k] for k in names],
                                                     [r_in.params[k] for k in names]]))
        if cfg.data is not None:
            # the in-sample parameters were tuned on the whole recording, held-out half included
            s_in = math.nan
        ser["estimates"][m] = est
        pr = paper.get(m, {})
        row = {
            "h": h, "method": m, "sse": sse_m, "normalized_sse": sse_m / sse_bw,
            "params": _clean(r_in.params), "heldout_normalized_sse": float(s_rb) / sse_bw_test,
            "robust_params": _clean(r_rb.params), "heldout_sse": float(s_rb),
            "heldout_normalized_sse_of_params": None if math.isnan(s_in) else float(s_in) / sse_bw_test,
            "robust_train_normalized_sse": r_rb.score / _mean_sse(
                butterworth_derivative(ds["y_train"], h, cfg.cutoff), ds["ref_train"]),
            "on_bound": sorted(r_in.on_bound),
            "robust_on_bound": sorted(r_rb.on_bound),
            "tuner": {"nfev": r_in.nfev + r_rb.nfev, "score": r_in.score},
            "paper_sse": pr.get("sse"),
            "paper_normalized_sse": (pr["sse"] / paper["butterworth"]["sse"]) if pr else None,
            "paper_params": pr.get("params"),
        }
        row["regime"] = _regime(main.v_c, full.x1, dm.consts)
        if m == "sihd1":  # one projector: N1 drives both rows of (17)
            row["regime"].pop("n2_saturated")
        if pr:  # the paper's printed parameters on this run's record
            pp = {**r_in.params, **pr["params"]}
            s_pp = SSEObjective(m, ds["y"], h, ds["ref"]).score_population([pp])[0]
            row["paper_params_normalized_sse"] = float(s_pp) / sse_bw
        if main.reference_true is not None:
            row["sse_true"] = _mean_sse(est, main.reference_true)
        rows.append(row)
    ser["train_kind"] = ds["train_kind"]
    ser["heldout_kind"] = ds["heldout_kind"]
    # the records robust_params were tuned on and scored on (train_h<h>.csv, heldout_h<h>.csv)
    ser["train"] = (ds["t_train"], ds["y_train"], ds["ref_train"])
    ser["heldout"] = (ds["t_test"], ds["y_test"], ds["ref_test"])
    series.append(ser)


def _config_record(cfg: ReproduceConfig, datasets: list[dict]) -> dict[str, Any]:
    """``config`` of ``results.json``: every input that determined the result.

    For a recording, the simulation's fields are left out and the periods
    actually used and the file's SHA-256 are recorded instead.
    """
    d = cfg.as_dict()
    if cfg.data is None:
        return d
    for k in SIMULATION_ONLY:
        d.pop(k)
    d["periods"] = [float(ds["h"]) for ds in datasets]
    d["data_sha256"] = datasets[0].get("sha256")  # None for standard input
    return d


def _regime(y: np.ndarray, x1: np.ndarray, consts: dict) -> dict[str, float]:
    """Fraction of the scored samples (second half) where each projector saturates.

    The error used by the step at sample k is ``e = y[k] - x1[k-1]``; N1 is
    saturated (e outside SD, (20)) when ``|e| >= thr1`` and N2 when
    ``|e| >= thr2`` (NOTES.md). Both 0: the scheme ran as the linear observer.
    """
    prev = np.concatenate(([y[0]], x1[:-1]))
    e = np.abs(y - prev)[y.size // 2:]
    return {"n1_saturated": float(np.mean(e >= consts["thr1"])), "n2_saturated": float(np.mean(e >= consts["thr2"]))}


def _paper_key(h: float):
    for k in PAPER:
        if math.isclose(h, k, rel_tol=1e-9):
            return k
    return None


def _version() -> str:
    from .. import __version__

    return __version__


# --------------------------------------------------------------- the outputs
def _fmt(v, digits=3) -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return f"{v:.{digits}g}"


def _h_name(h: float) -> str:
    return f"{h:g}"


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
    for r in res["rows"]:
        pp = r.get("paper_params") or {}
        p = r["params"] if r["method"] != "butterworth" else {}

        def pair(k):
            a, b = pp.get(k), p.get(k)
            if a is None and b is None:
                return "-"
            return f"{_fmt(a)} / {_fmt(b)}"

        lines.append(
            f"| {_h_name(r['h'])} | {LABELS[r['method']]} | {pair('theta1')} | {pair('theta2')} | {pair('alpha')} "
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
    for r in res["rows"]:
        if r["method"] == "butterworth":
            continue
        lines.append(
            f"| {_h_name(r['h'])} | {LABELS[r['method']]} | {_fmt(r.get('paper_normalized_sse'))} "
            f"| {_fmt(r['normalized_sse'])} | {_fmt(r['heldout_normalized_sse'])} "
            f"| {_fmt(r['heldout_normalized_sse_of_params'])} | {_fmt(r.get('paper_params_normalized_sse'))} |"
        )
    bounds = _bounds_text(res)
    if bounds:
        lines += ["", bounds]
    lines += ["", f"Produced by `{command_line(cfg)}` in {res['elapsed_s']:.1f} s.", ""]
    return "\n".join(lines)


def _protocol(res: dict) -> tuple[str, str]:
    """What ``robust_params`` were tuned on and what scored them, in words."""
    p = res.get("protocol") or {}
    cfg = res["config"]
    return (p.get("train", f"{cfg.get('robust')} other noise realizations"),
            p.get("heldout", f"{cfg.get('heldout')} fresh noise realizations"))


def _bounds_text(res: dict) -> str:
    """A sentence naming the parameters that ended on a bound of the search space, or ''."""
    parts = []
    for r in res["rows"]:
        for key, what in (("on_bound", "in-sample"), ("robust_on_bound", "robust")):
            if r.get(key):
                parts.append(f"{LABELS[r['method']]} at h = {_h_name(r['h'])} s ({what}): {', '.join(r[key])}")
    if not parts:
        return ""
    return ("Ended on a bound of the search space (alpha -> 1 is the linear observer, alpha -> 0.5 the "
            "super-twisting limit, theta -> 1 the slowest correction): " + "; ".join(parts) + ".")


def command_line(cfg: dict) -> str:
    """The ``sihd reproduce`` command that gives ``cfg`` (options that differ from the defaults)."""
    d = ReproduceConfig().as_dict()
    parts = ["sihd reproduce"]
    for k, opt in _OPTIONS.items():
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
                 + " and ".join(f"{_h_name(h)} s" for h in hs)
                 + (f", the second by keeping every {cfg['decimate']}-th sample" if len(hs) > 1 else "") + ").")
    for w in res.get("warnings", []):
        L += ["", f"Warning: {w}."]
    L += ["", f"Command: `{command_line(cfg)}` ({res['elapsed_s']:.1f} s).", "", "## Fig. 4: the measured signal", "",
          "![fig4](fig4.png)", ""]
    if sim:
        L.append(
            f"The capacitor voltage v_c sampled at h = {_h_name(hs[0])} s, the signal every differentiator receives. "
            "It starts from rest, so the first periods carry the circuit's transient (time constant RC); the SSE "
            "is taken over the second half, in steady state. The lower panel shows 10 ms of it: the scope noise.")
    else:
        L.append(
            f"The recorded capacitor voltage v_c at h = {_h_name(hs[0])} s, the signal every differentiator "
            "receives; the SSE is taken over the second half of the record. The lower panel shows 10 ms of it, "
            "where the measurement noise shows.")
    for i, h in enumerate(hs[:2]):
        fig = 5 + i
        bw, s1, s2 = (_row(res, h, m) for m in METHODS)
        L += ["", f"## Fig. {fig}: derivative estimates at h = {_h_name(h)} s", "", f"![fig{fig}](fig{fig}.png)", ""]
        txt = (f"The reference derivative v_r/(RC) and the three estimates at h = {_h_name(h)} s, over the whole "
               "record and zoomed on a crest in the second half. The Butterworth estimate passes the noise above "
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
        L.append(txt)
    for i, h in enumerate(hs[:2]):
        fig = 7 + i
        L += ["", f"## Fig. {fig}: normalized SSE at h = {_h_name(h)} s", "", f"![fig{fig}](fig{fig}.png)", ""]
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
        L.append("SSE divided by the Butterworth SSE on the same data (Butterworth = 1). " + "; ".join(bits) + ".")
    L += ["", f"## How much survives on unseen {'noise' if sim else 'data'}", "", _survival_text(res)]
    L += ["", "## Table", "", table_markdown(res).split("\n", 2)[2]]
    if theory is not None:
        L += _theory_markdown(theory)
    return "\n".join(L) + "\n"


def _a_reduction(normalized: float) -> str:
    """``"a 79 % reduction"`` / ``"an 85 % reduction"`` of a normalized SSE."""
    pct = f"{100 * (1 - normalized):.0f}"
    return f"{'an' if pct.startswith('8') or pct in ('11', '18') else 'a'} {pct} % reduction"


def _survival_text(res: dict) -> str:
    """Plain words: the paper's SSE reduction, this run's in-sample and held-out ones."""
    data = bool(res["config"].get("data"))
    unseen = "data the tuner never saw" if data else "noise the tuner never saw"
    out = []
    for r in res["rows"]:
        if r["method"] == "butterworth":
            continue
        ins, ho, hop = r["normalized_sse"], r["heldout_normalized_sse"], r.get("heldout_normalized_sse_of_params")
        pap = r.get("paper_normalized_sse")
        t = (f"{LABELS[r['method']]} at h = {_h_name(r['h'])} s: the paper reports an SSE of "
             f"{_fmt(pap)} of the Butterworth's ({_a_reduction(pap)}); " if pap is not None else
             f"{LABELS[r['method']]} at h = {_h_name(r['h'])} s: ")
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


def summary_text(res: dict, out_dir: str | None = None, theory: bool = True) -> str:
    """The one-screen summary printed at the end of a run."""
    L = [f"sihd reproduce: Section VI, seed {res['config']['seed']}, {res['elapsed_s']:.1f} s"]
    L.append(f"{'h [s]':>7} {'method':<12} {'SSE':>9} {'norm':>7} {'paper':>7} {'held-out':>9}  params")
    for r in res["rows"]:
        p = "" if r["method"] == "butterworth" else " ".join(
            f"{k}={v:.4g}" for k, v in r["params"].items() if not k.startswith("lambda"))
        L.append(f"{_h_name(r['h']):>7} {LABELS[r['method']]:<12} {r['sse']:>9.4g} {r['normalized_sse']:>7.4f} "
                 f"{_fmt(r.get('paper_normalized_sse')):>7} {r['heldout_normalized_sse']:>9.4f}  {p}")
        if r.get("on_bound"):
            L.append(f"{'':>21}warning: in-sample tuning ended on a search bound: {', '.join(r['on_bound'])}")
        if r.get("robust_on_bound"):
            L.append(f"{'':>21}warning: robust tuning ended on a search bound: {', '.join(r['robust_on_bound'])}")
    if out_dir:
        figs = "fig4-8.png" if len({r["h"] for r in res["rows"]}) > 1 else "fig4,5,7.png"
        L.append(f"outputs in {out_dir}: results.json table.md report.md {figs} data_h*.csv train_h*.csv heldout_h*.csv"
                 + (" theory/" if theory else ""))
    return "\n".join(L)


def _records_table(t: np.ndarray, y: np.ndarray, ref: np.ndarray) -> dict[str, np.ndarray]:
    """Columns ``t, v_c_0..v_c_{K-1}, reference_0..reference_{K-1}`` of K records (n, K)."""
    cols = {"t": t}
    cols.update({f"v_c_{i}": y[:, i] for i in range(y.shape[1])})
    cols.update({f"reference_{i}": ref[:, i] for i in range(ref.shape[1])})
    return cols


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(f"not JSON serializable: {type(o).__name__}")


DATA_PREFIXES = ("data_h", "train_h", "heldout_h")  # <prefix><h>.csv, one of each per period


def _data_file_name(n: str) -> bool:
    """``data_h<h>.csv``, ``train_h<h>.csv`` or ``heldout_h<h>.csv`` with ``<h>`` a
    number, as :func:`write_outputs` names them."""
    for prefix in DATA_PREFIXES:
        if n.startswith(prefix) and n.endswith(".csv"):
            try:
                return float(n[len(prefix):-len(".csv")]) > 0.0
            except ValueError:
                return False
    return False


def _not_a_run(out: str) -> str:
    """Why the non-empty directory ``out`` is not the output of an earlier run ('' if it is one)."""
    from .theory_report import OUTPUT_FILES as THEORY_FILES

    for n in sorted(os.listdir(out)):
        p = os.path.join(out, n)
        if n == "theory" and os.path.isdir(p) and not os.path.islink(p):
            extra = [m for m in sorted(os.listdir(p)) if m not in THEORY_FILES or not os.path.isfile(os.path.join(p, m))]
            if extra:
                return f"it holds theory/{extra[0]}, which no run writes"
        elif not ((n in OUTPUT_FILES or _data_file_name(n)) and os.path.isfile(p) and not os.path.islink(p)):
            return f"it holds {n!r}, which no run writes"
    try:
        with open(os.path.join(out, "results.json"), encoding="utf-8") as fh:
            program = json.load(fh).get("program", "")
    except (OSError, ValueError, AttributeError):
        return "it has no results.json written by sihd reproduce"
    if not str(program).startswith(_MARKER):
        return "its results.json was not written by sihd reproduce"
    return ""


def check_output_dir(out: str, force: bool) -> None:
    """Refuse ``out`` unless it is absent, empty, or (with ``force``) an earlier run's output.

    ``force`` replaces only a directory that holds nothing but what a run
    writes, with a ``results.json`` of ``sihd reproduce``: a directory of
    other files is never deleted. The current directory (or one that
    contains it) and a symbolic link are refused even when empty: the
    output directory is replaced by a rename. Raises OutputExistsError.
    """
    if not str(out).strip():
        raise InputError("--out: give the path of the output directory, not an empty string")
    if os.path.islink(out):
        raise OutputExistsError(f"{out}: is a symbolic link; give the directory it points to, or another --out")
    if os.path.lexists(out) and not os.path.isdir(out):
        raise OutputExistsError(f"{out}: exists and is not a directory")
    if os.path.isdir(out):
        cwd = os.path.realpath(os.getcwd())
        real = os.path.realpath(out)
        if cwd == real or cwd.startswith(real.rstrip(os.sep) + os.sep):
            raise OutputExistsError(f"{out}: is the current directory or contains it; the output directory is "
                                    "replaced as a whole: choose another --out")
        if os.listdir(out):
            if not force:
                raise OutputExistsError(f"{out}: is not empty (output of another run?); use --force to replace it")
            why = _not_a_run(out)
            if why:
                raise OutputExistsError(f"{out}: --force replaces only the output of an earlier sihd reproduce run, "
                                        f"and this directory is not one ({why}); choose another --out")
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise InputError(f"{out}: the parent directory {parent} does not exist")


def write_outputs(res: dict, out: str, *, force: bool = False, theory: bool = True) -> list[str]:
    """Write every output of a run into directory ``out``, atomically.

    With ``theory`` (default), the figures of ``sihd theory --quick`` are
    added under ``theory/`` and in a section of ``report.md``.

    Everything is built in a temporary directory beside ``out`` and renamed
    to ``out`` at the end; an interruption leaves nothing under ``out``
    (an existing ``out`` replaced with ``force`` is kept until the rename).

    Returns
    -------
    list of str
        Names of the files written.
    """
    from ..io import interrupts_deferred, write_table
    from ..plots import reproduce as plots

    check_output_dir(out, force)
    out_abs = os.path.abspath(out)
    parent = os.path.dirname(out_abs)
    tmp = None
    done = False
    try:
        with interrupts_deferred():  # the directory exists only once ``tmp`` names it
            tmp = tempfile.mkdtemp(prefix="." + os.path.basename(out_abs) + ".", suffix=".tmp", dir=parent)
        files = []
        js = {k: v for k, v in res.items() if k != "series"}
        with open(os.path.join(tmp, "results.json"), "w", encoding="utf-8") as fh:
            json.dump(js, fh, indent=2, default=_json_default, allow_nan=True)
            fh.write("\n")
        files.append("results.json")
        for s in res.get("series", []):
            name = f"data_h{_h_name(s['h'])}.csv"
            write_table(os.path.join(tmp, name), {"t": s["t"], "v_c": s["v_c"], "reference": s["reference"]})
            files.append(name)
            for role in ("train", "heldout"):
                if role not in s:
                    continue
                name = f"{role}_h{_h_name(s['h'])}.csv"
                write_table(os.path.join(tmp, name), _records_table(*s[role]))
                files.append(name)
        th = None
        if theory:
            from .theory_report import theory_report

            th = theory_report(os.path.join(tmp, "theory"), quick=True)
            files += [f"theory/{name}" for name in th["files"]]
        for name, text in (("table.md", table_markdown(res)), ("report.md", report_markdown(res, th))):
            with open(os.path.join(tmp, name), "w", encoding="utf-8") as fh:
                fh.write(text)
            files.append(name)
        files += plots.draw_all(res, tmp)
        for dirpath, _, names in os.walk(tmp):
            for name in names:
                with open(os.path.join(dirpath, name), "rb") as fh:
                    os.fsync(fh.fileno())
        with interrupts_deferred():  # the swap of directories is not cut in the middle
            _install_dir(tmp, out_abs, force)
            done = True
        return files
    finally:
        if not done and tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _install_dir(tmp: str, out: str, force: bool) -> None:
    """Move the finished directory ``tmp`` to ``out``."""
    os.chmod(tmp, 0o777 & ~_umask())
    if os.path.isdir(out):
        if os.listdir(out):
            if not force:
                raise OutputExistsError(f"{out}: appeared during the run and is not empty; use --force to replace it")
            check_output_dir(out, force)  # still only an earlier run's output
        old = tempfile.mkdtemp(prefix="." + os.path.basename(out) + ".", suffix=".old", dir=os.path.dirname(out))
        os.rmdir(old)
        os.rename(out, old)
        try:
            os.rename(tmp, out)
        except BaseException:
            os.rename(old, out)
            raise
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.rename(tmp, out)


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


# ----------------------------------------------------------------------- CLI
#: config field -> command-line option
_OPTIONS = {
    "seed": "seed", "robust": "robust", "heldout": "heldout", "data": "data", "decimate": "decimate",
    "h1": "h1", "h2": "h2", "R": "R", "C": "C", "omega": "omega", "amplitude": "amplitude",
    "duration": "duration", "noise_std": "noise-std", "noise_std_r": "noise-std-r", "bits": "bits",
    "full_scale": "full-scale", "hum_amplitude": "hum", "hum_frequency": "hum-frequency", "cutoff": "cutoff",
    "reference": "reference", "maxiter": "maxiter", "popsize": "popsize", "restarts": "restarts",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sihd reproduce``.

    The options of :data:`SIMULATION_ONLY` and ``--decimate`` have no
    argparse default (``SUPPRESS``), so :func:`config_from_args` can refuse
    them when they do not apply even when given at their default value.
    """
    d = ReproduceConfig()
    S = argparse.SUPPRESS
    parser.add_argument("--out", default="sihd-reproduce", metavar="DIR",
                        help="output directory (default ./sihd-reproduce/)")
    parser.add_argument("--force", action="store_true",
                        help="replace the output directory of an earlier run (never a directory of other files)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    parser.add_argument("--seed", type=int, default=d.seed, help="seed of the noise and of the optimizer (default 0)")
    parser.add_argument("--robust", type=int, default=S, metavar="K",
                        help=f"noise realizations robust_params are tuned on (simulation only; default {d.robust})")
    parser.add_argument("--heldout", type=int, default=S, metavar="M",
                        help=f"fresh realizations robust_params are scored on (simulation only; default {d.heldout})")
    parser.add_argument("--data", metavar="FILE", help="real recording (CSV or .npz with columns t, v_c, v_r)")
    parser.add_argument("--decimate", type=int, default=S, metavar="Q",
                        help=f"with --data: also run at Q times the file's period (default {d.decimate}; 1 = off)")
    g = parser.add_argument_group("circuit (simulation and --data)")
    g.add_argument("--R", type=float, default=d.R, help="resistance, ohm (default 100)")
    g.add_argument("--C", type=float, default=d.C, help="capacitance, F (default 1e-4)")
    g = parser.add_argument_group("source and scope (simulation only)")
    g.add_argument("--omega", type=float, default=S, help=f"source frequency, rad/s (default {d.omega:g})")
    g.add_argument("--amplitude", type=float, default=S, help=f"source peak, V (default {d.amplitude:g})")
    g.add_argument("--duration", type=float, default=S, help=f"record length, s (default {d.duration:g})")
    g.add_argument("--h1", type=float, default=S, help=f"first sampling period, s (default {d.h1:g})")
    g.add_argument("--h2", type=float, default=S, help=f"second sampling period, s (default {d.h2:g})")
    g.add_argument("--noise-std", type=float, default=S, help=f"noise std on v_c, V (default {d.noise_std:g})")
    g.add_argument("--noise-std-r", type=float, default=S, help="noise std on v_r, V (default: as v_c)")
    g.add_argument("--bits", type=int, default=S, help="ADC bits (default: no quantization)")
    g.add_argument("--full-scale", type=float, default=S, help="ADC range half-width, V (with --bits)")
    g.add_argument("--hum", type=float, default=S, help="mains hum amplitude, V (default 0)")
    g.add_argument("--hum-frequency", type=float, default=S, help=f"mains frequency, Hz (default {d.hum_frequency:g})")
    g = parser.add_argument_group("protocol")
    g.add_argument("--cutoff", type=float, default=d.cutoff, help="Butterworth cutoff, Hz (default 100)")
    g.add_argument("--reference", choices=("measured", "true"), default=d.reference,
                   help="score against the measured v_r/(RC) (paper, default) or the noiseless derivative")
    g.add_argument("--maxiter", type=int, default=d.maxiter, help=f"optimizer generations (default {d.maxiter})")
    g.add_argument("--popsize", type=int, default=d.popsize,
                   help=f"optimizer population multiplier (default {d.popsize})")
    g.add_argument("--restarts", type=int, default=d.restarts,
                   help=f"independent optimizer runs, best kept (default {d.restarts})")
    parser.add_argument("--no-theory", action="store_true",
                        help="leave out the theory figures (sihd theory --quick) from the report")


def _isatty(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def config_from_args(args) -> ReproduceConfig:
    """The config of parsed options; options that do not apply are refused even at their default value."""
    d = ReproduceConfig()
    kw = {}
    given = []
    for k, opt in _OPTIONS.items():
        attr = opt.replace("-", "_")
        if hasattr(args, attr):
            kw[k] = getattr(args, attr)
            given.append(k)
        else:
            kw[k] = getattr(d, k)
    if args.data is not None:
        extra = [k for k in SIMULATION_ONLY if k in given]
        if extra:
            raise _simulation_only_error([f"--{_OPTIONS[k]}" for k in extra])
    elif "decimate" in given:
        raise ValueError("--decimate applies with --data only")
    return ReproduceConfig(**kw).validate()


def run(args) -> int:
    """Entry point of ``sihd reproduce``."""
    cfg = config_from_args(args)
    check_output_dir(args.out, args.force)  # fail before the work
    progress = False if args.quiet else None
    res = reproduce(cfg, progress=progress)
    for w in res["warnings"]:
        print(f"sihd reproduce: warning: {w}", file=sys.stderr)
    if not args.quiet and _isatty(sys.stderr):
        print("sihd reproduce: drawing the figures and writing the report...", file=sys.stderr, flush=True)
    write_outputs(res, args.out, force=args.force, theory=not args.no_theory)
    if not args.quiet:
        print(summary_text(res, args.out, theory=not args.no_theory))
    return 0


if __name__ == "__main__":  # pragma: no cover
    p = argparse.ArgumentParser(prog="sihd reproduce")
    add_arguments(p)
    sys.exit(run(p.parse_args()))
