"""The computation of the Section VI experiment: data, Butterworth baseline, tuning, scores.

:func:`run` takes a :class:`~.config.Config`
and returns the results dict that ``results.json`` holds (plus the series
the figures draw); it writes and formats nothing.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import sys
import time
from typing import Any

import numpy as np

from ... import __version__
from ...errors import InputError
from ...methods import make
from ...metrics import sse
from ...signals import rc as rcmod
from ...signals.recording import MIN_SAMPLES, load_rc_recording
from ...tuning import DEOptions, SSEObjective, tune
from ...tuning.optimizer import want_progress
from ..theory import Config as TheoryConfig
from ..theory import run as run_theory
from .baseline import butterworth_derivative
from .config import BEYOND_SPACES, LABELS, MARKER, PAPER, SIMULATION_ONLY, Config, restarts_of

__all__ = ["run"]


def _scope_kw(cfg: Config) -> dict:
    return dict(duration=cfg.duration, R=cfg.R, C=cfg.C, omega=cfg.omega, amplitude=cfg.amplitude,
                noise_std=cfg.noise_std, noise_std_r=cfg.noise_std_r, bits=cfg.bits, full_scale=cfg.full_scale,
                hum_amplitude=cfg.hum_amplitude, hum_frequency=cfg.hum_frequency)


def _ref(rec, cfg) -> np.ndarray:
    return rec.reference_true if cfg.reference == "true" else rec.reference


def _datasets(cfg: Config) -> list[dict]:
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
    sha = None
    if cfg.data != "-":  # a file (standard input cannot be read twice)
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
def _tune_best(method, y, h, ref, cfg, progress, label, restarts=None, space=None):
    """Best of ``restarts`` (default ``cfg.restarts``) seeded differential-evolution runs over ``space``
    (default the method's own)."""
    restarts = cfg.restarts if restarts is None else restarts
    best = None
    total = 0
    for k in range(restarts):
        if progress is not None:
            progress.set_description(f"{label} ({k + 1}/{restarts})", refresh=False)
        r = tune(method, y, h, ref, space=space, start=np.shape(y)[0] // 2,
                 options=DEOptions(maxiter=cfg.maxiter, popsize=cfg.popsize, seed=cfg.seed * 1000 + k),
                 progress=False if progress is None else progress)
        total += r.nfev
        if best is None or r.score < best.score:
            best = r
    best.nfev = total
    return best


def _clean(p: dict) -> dict:
    return {k: float(v) for k, v in p.items()}


def _clean_any(p: dict) -> dict:
    """Parameters as JSON holds them: an integer stays an integer (the order n), a word a word (the
    gate), a sequence becomes a list of floats (lambdas, coefficients), anything else a float."""
    out = {}
    for k, v in p.items():
        if isinstance(v, str):
            out[k] = v
        elif isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_)):
            out[k] = int(v)
        elif np.ndim(v) == 1:
            out[k] = [float(x) for x in v]
        else:
            out[k] = float(v)
    return out


def run(config: Config | None = None, *, progress: bool | None = False,
        keep_series: bool = True, theory: bool = False) -> dict[str, Any]:
    """Run the Section VI experiment; return its results (nothing is written).

    Parameters
    ----------
    config : Config, optional
        Default: the paper's set-up (see :class:`Config`).
    progress : bool or None
        Progress bars of the tuner (None: on a terminal).
    keep_series : bool
        Include the signals and estimates (numpy arrays) under ``"series"``
        (needed by the figures; left out of ``results.json``).
    theory : bool
        Also compute the quick theory report (:func:`sihd.experiments.theory.run`
        on :meth:`sihd.experiments.theory.Config.quick`) under
        ``"theory"``, which :func:`~.outputs.write_outputs` adds to the outputs
        (left out of ``results.json``; not counted in ``elapsed_s``).

    Returns
    -------
    dict
        ``{"rows": [...], "config": {...}, "elapsed_s": float, "series": [...]}``;
        each row has ``h``, ``method``, ``sse``, ``normalized_sse``,
        ``params``, ``heldout_normalized_sse``, ``robust_params`` and further
        fields (``paper_sse``, ``on_bound``, ``heldout_normalized_sse_of_params``,
        ``sse_true`` for a simulation); with ``theory``, ``"theory"``. The
        paper's rows (Butterworth and ``cfg.methods``, per period) come
        first, then the rows of ``cfg.beyond`` per period, which carry
        ``"beyond_paper": True`` and null paper fields.
    """
    t0 = time.perf_counter()
    cfg = dataclasses.replace(config or Config()).validate()
    rows = []
    series = []
    datasets = _datasets(cfg)
    warnings = []
    if cfg.data is not None and cfg.decimate > 1 and len(datasets) == 1:
        warnings.append(
            f"{cfg.data}: {datasets[0]['main'].t.size} samples are too few to decimate by {cfg.decimate} "
            f"(need {2 * MIN_SAMPLES * cfg.decimate}): one sampling period only, no Figs. 6 and 8")
    bar = _progress_bar(progress, len(datasets) * 2 * cfg.maxiter * (
        len(cfg.methods) * cfg.restarts + sum(restarts_of(cfg, m) for m in cfg.beyond)))
    beyond = []
    try:
        for ds in datasets:
            _one_period(cfg, ds, bar, rows, series, beyond)
    finally:
        if bar is not None:
            bar.close()
    res = {"rows": rows + beyond, "config": _config_record(cfg, datasets), "elapsed_s": time.perf_counter() - t0,
           "program": f"{MARKER} (sihd {__version__})",
           "protocol": {"train": datasets[0]["train_kind"], "heldout": datasets[0]["heldout_kind"]},
           "warnings": list(warnings)}
    if keep_series:
        res["series"] = series
    if theory:
        res["theory"] = run_theory(TheoryConfig.quick())
    return res


def _progress_bar(progress, total: int):
    """One tqdm bar for the whole run (a generation of one tuning = 1), or None."""
    if not want_progress(progress):
        return None
    try:  # only when a bar is shown; and the bar is a convenience
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm(total=total, desc="sihd reproduce", unit="gen", leave=False, file=sys.stderr)


def _one_period(cfg: Config, ds: dict, bar, rows: list, series: list, beyond: list) -> None:
    """Baseline, tunings and scores at one sampling period; appends the paper's rows to ``rows``,
    those beyond the paper to ``beyond``, and the signals and estimates to ``series``."""
    h = ds["h"]
    main = ds["main"]
    bw = butterworth_derivative(main.v_c, h, cfg.cutoff)
    sse_bw = sse(bw, ds["ref"])
    bw_test = butterworth_derivative(ds["y_test"], h, cfg.cutoff)
    sse_bw_test = sse(bw_test, ds["ref_test"])
    # the normalizer of the robust protocol's training score, the same for every method
    sse_bw_train = sse(butterworth_derivative(ds["y_train"], h, cfg.cutoff), ds["ref_train"])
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
        row_bw["sse_true"] = sse(bw, main.reference_true)
    rows.append(row_bw)
    for m in cfg.methods:
        lab = f"{LABELS[m]} h={h:g}"
        r_in = _tune_best(m, ds["y"], h, ds["ref"], cfg, bar, f"{lab} paper protocol")
        r_rb = _tune_best(m, ds["y_train"], h, ds["ref_train"], cfg, bar, f"{lab} robust")
        dm = make(m, h, **r_in.params)
        full = dm.process(main.v_c)
        est = full.x2
        sse_m = sse(est, ds["ref"])
        test = SSEObjective(m, ds["y_test"], h, ds["ref_test"])
        names = test.space.names
        s_rb, s_in = test.score_population(np.array([[r_rb.params[k] for k in names],
                                                     [r_in.params[k] for k in names]]))
        if cfg.data is not None:
            # the in-sample parameters were tuned on the whole recording, held-out half included
            s_in = math.nan
        ser["estimates"][m] = est
        pr = paper.get(m, {})
        row = _scores(h, m, {}, _clean, r_in, r_rb, sse_m, s_rb, s_in, (sse_bw, sse_bw_test, sse_bw_train))
        row.update({
            "paper_sse": pr.get("sse"),
            "paper_normalized_sse": (pr["sse"] / paper["butterworth"]["sse"]) if pr else None,
            "paper_params": pr.get("params"),
        })
        row["regime"] = _regime(main.v_c, full.x1, dm.consts)
        if m == "sihd1":  # one projector: N1 drives both rows of (17)
            row["regime"].pop("n2_saturated")
        if pr:  # the paper's printed parameters on this run's record
            pp = {**r_in.params, **pr["params"]}
            s_pp = SSEObjective(m, ds["y"], h, ds["ref"]).score_population([pp])[0]
            row["paper_params_normalized_sse"] = float(s_pp) / sse_bw
        if main.reference_true is not None:
            row["sse_true"] = sse(est, main.reference_true)
        rows.append(row)
    for m in cfg.beyond:
        beyond.append(_beyond_row(cfg, ds, m, bar, (sse_bw, sse_bw_test, sse_bw_train), ser))
    ser["train_kind"] = ds["train_kind"]
    ser["heldout_kind"] = ds["heldout_kind"]
    # the records robust_params were tuned on and scored on (train_h<h>.csv, heldout_h<h>.csv)
    ser["train"] = (ds["t_train"], ds["y_train"], ds["ref_train"])
    ser["heldout"] = (ds["t_test"], ds["y_test"], ds["ref_test"])
    series.append(ser)


def _scores(h: float, m: str, head: dict, clean, r_in, r_rb, sse_m: float, s_rb, s_in, norms: tuple) -> dict:
    """The fields every tuned row has, in the order results.json keeps: the in-sample
    protocol's SSE and parameters, the robust protocol's held-out score, the tuner's record.
    ``norms`` are the Butterworth SSEs of the record, the held-out half and the training half."""
    sse_bw, sse_bw_test, sse_bw_train = norms
    return {
        "h": h, "method": m, **head, "sse": sse_m, "normalized_sse": sse_m / sse_bw,
        "params": clean(r_in.params), "heldout_normalized_sse": float(s_rb) / sse_bw_test,
        "robust_params": clean(r_rb.params), "heldout_sse": float(s_rb),
        "heldout_normalized_sse_of_params": None if math.isnan(s_in) else float(s_in) / sse_bw_test,
        "robust_train_normalized_sse": r_rb.score / sse_bw_train,
        "on_bound": sorted(r_in.on_bound),
        "robust_on_bound": sorted(r_rb.on_bound),
        "tuner": {"nfev": r_in.nfev + r_rb.nfev, "score": r_in.score},
    }


def _beyond_row(cfg: Config, ds: dict, m: str, bar, norms: tuple, ser: dict) -> dict:
    """The row of method ``m`` beyond the paper at one period: the paper's two protocols, ``restarts_of(cfg, m)``
    optimizer runs each, scored from the parameters the object is built with (:meth:`SSEObjective.score_params`:
    for SIHD-n the search coordinates are poles, the parameters coefficients)."""
    h = ds["h"]
    main = ds["main"]
    space = BEYOND_SPACES.get(m)
    lab = f"{LABELS[m]} h={h:g}"
    k = restarts_of(cfg, m)
    r_in = _tune_best(m, ds["y"], h, ds["ref"], cfg, bar, f"{lab} paper protocol", k, space)
    r_rb = _tune_best(m, ds["y_train"], h, ds["ref_train"], cfg, bar, f"{lab} robust", k, space)
    dm = make(m, h, **r_in.params)
    full = dm.process(main.v_c)
    est = full.x2
    sse_m = sse(est, ds["ref"])
    test = SSEObjective(m, ds["y_test"], h, ds["ref_test"], space=space)
    s_rb, s_in = test.score_params([r_rb.params, r_in.params])
    if cfg.data is not None:
        s_in = math.nan  # tuned on the whole recording, held-out half included
    ser["estimates"][m] = est
    row = _scores(h, m, {"beyond_paper": True}, _clean_any, r_in, r_rb, sse_m, s_rb, s_in, norms)
    row.update({"paper_sse": None, "paper_normalized_sse": None, "paper_params": None,
                "paper_params_normalized_sse": None})
    consts = getattr(dm, "consts", None)
    if consts is not None and "thr" in consts:  # SIHD-n: one projector per row (the tracker is linear: no regime)
        row["regime"] = {"rows_saturated": _rows_saturated(main.v_c, full.x, consts)}
    if main.reference_true is not None:
        row["sse_true"] = sse(est, main.reference_true)
    return row


def _config_record(cfg: Config, datasets: list[dict]) -> dict[str, Any]:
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
    ``|e| >= thr2`` (docs/core.md, the reading of the paper). Both 0: the scheme ran as the
    linear observer.
    """
    prev = np.concatenate(([y[0]], x1[:-1]))
    e = np.abs(y - prev)[y.size // 2:]
    return {"n1_saturated": float(np.mean(e >= consts["thr1"])), "n2_saturated": float(np.mean(e >= consts["thr2"]))}


def _rows_saturated(y: np.ndarray, x: np.ndarray, consts: dict) -> list[float]:
    """SIHD-n: fraction of the scored samples (second half) where each row's projector saturates.

    ``x`` holds the estimates (samples, n), ``xhat_k`` = (y, y', ...) at t_k.
    The error of the step at sample k is ``e = y[k] - z_1`` with the
    prediction ``z_1 = sum_j h^j/j! xhat_{k-1, j+1}`` (the first row of
    ``Phi(h) xhat_{k-1}``; at k = 0 the prediction is y[0]); row q saturates
    when ``|e| >= thr_q`` (``consts["thr"]``, docs/core.md). Every entry 0:
    the scheme ran as its linear in-domain map.
    """
    z1 = x[:-1] @ np.asarray(consts["taylor"], dtype=np.float64)
    prev = np.concatenate(([y[0]], z1))
    e = np.abs(y - prev)[y.size // 2:]
    return [float(np.mean(e >= t)) for t in consts["thr"]]


def _paper_key(h: float):
    for k in PAPER:
        if math.isclose(h, k, rel_tol=1e-9):
            return k
    return None
