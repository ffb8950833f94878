"""Records like users bring, generated with fixed seeds (nothing is saved).

    python benchmarks/studies/real_like_records.py            # every record, the table and the ratios
    python benchmarks/studies/real_like_records.py --only edges,growing

Five records, each (y, reference derivative, h, note) from a seeded generator:

- ``edges``: an RC low-pass (time constant 20 samples) driven by a +-1 V square
  wave, sampled at 10 us by a 12-bit converter, plus white noise; the
  reference is the exact derivative of the capacitor voltage, which jumps at
  every edge.
- ``growing``: a potentiometer angle at 10 ms, a sum of two slow sines whose
  amplitude grows threefold over the record, quantized to 1e-3 rad; the
  reference is the exact angular rate.
- ``jitter``: a logger's record at a nominal 1 ms whose sampling instants
  jitter by 2 % of the period (uniform): the samples are the signal at the
  true instants, the methods assume the nominal period.
- ``nan``: a 2 ms record with 1 % of its samples missing (NaN, in short
  bursts). Every method sees the same record with the missing samples
  linearly interpolated, and they are left out of tuning and scoring
  (weight 0).
- ``oversampled``: a 0.5 Hz sine with small noise at 0.1 ms, 100 000 samples.

Each record is tuned on its first half and scored on its second half
(RMSE of the derivative against the reference; on ``edges`` between the
edges, 5 samples on each side of every jump of the reference left out, since
no causal method follows a jump; on ``nan`` at the samples present). Rows: the SIHD methods
tuned by ``sihd.tune`` against the reference (on ``edges`` with the edges
left out, ``--exclude-edges 5``; on ``nan`` with the missing samples at
weight 0); the scipy linear baselines tuned directly over a fine grid of
their parameters on the same first half (Butterworth derivative
``s*B_N(s)`` by the bilinear transform and Butterworth low-pass of the
backward difference, orders 1 and 2; causal Savitzky-Golay, the derivative
of the fit at the window's last sample), each the better on the second half
of a plain and a masked tuning (a choice that favours the baselines); and
the reference-free default
(``sihd.tuning.tune_reference_free``, which chooses the criterion's window
and the method). The script prints, per record, the best SIHD over the best
baseline and the reference-free default over reference tuning.

``--amplitude`` also compares, on every record, SIHD tuned with
``amplitudes=(0.5, 1, 2)`` against the plain tuning.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy import signal

import sihd
from sihd.tuning import tune, tune_reference_free

SEED = 20261218
#: the SIHD methods tuned against the reference
SIHD_METHODS = ("sihd1", "sihd2", "sihd3", "sihd4")


# ------------------------------------------------------------------ generators
def edges(seed=SEED):
    rng = np.random.default_rng(seed)
    h, n, tau_s, half = 1e-5, 16000, 20.0, 400
    k = np.arange(n)
    u = np.where((k // half) % 2 == 0, 1.0, -1.0)
    a = math.exp(-1.0 / tau_s)
    v = np.empty(n)
    v[0] = 0.0
    for i in range(1, n):
        v[i] = a * v[i - 1] + (1 - a) * u[i - 1]
    ref = (u - v) / (tau_s * h)
    lsb = 2.0 / 4096
    y = np.round((v + 2e-3 * rng.standard_normal(n)) / lsb) * lsb
    return dict(y=y, ref=ref, h=h, note="RC square wave, tau = 20 samples, 12-bit")


def growing(seed=SEED):
    rng = np.random.default_rng(seed + 1)
    h, n = 0.01, 12000
    t = np.arange(n) * h
    amp = 1.0 + 2.0 * t / t[-1]  # threefold over the record
    damp = 2.0 / t[-1]
    w1, w2 = 2 * np.pi * 0.31, 2 * np.pi * 0.83
    s = np.sin(w1 * t) + 0.4 * np.sin(w2 * t + 1.0)
    ds = w1 * np.cos(w1 * t) + 0.4 * w2 * np.cos(w2 * t + 1.0)
    x = amp * s
    ref = damp * s + amp * ds
    y = np.round((x + 1e-3 * rng.standard_normal(n)) / 1e-3) * 1e-3
    return dict(y=y, ref=ref, h=h, note="angle at 10 ms, amplitude x3 over the record")


def jitter(seed=SEED):
    rng = np.random.default_rng(seed + 2)
    h, n = 1e-3, 20000
    tt = np.arange(n) * h + rng.uniform(-0.02, 0.02, n) * h
    w = 2 * np.pi * np.array([1.3, 3.1, 7.0])
    c = np.array([1.0, 0.5, 0.2])
    x = np.sin(np.outer(tt, w)) @ c
    ref = np.cos(np.outer(tt, w)) @ (c * w)
    y = x + 3e-3 * rng.standard_normal(n)
    return dict(y=y, ref=ref, h=h, note="1 ms nominal, instants jittered by +-2 %")


def nan(seed=SEED):
    rng = np.random.default_rng(seed + 3)
    h, n = 2e-3, 15000
    t = np.arange(n) * h
    x = np.sin(2 * np.pi * 1.7 * t) + 0.3 * np.sin(2 * np.pi * 4.3 * t)
    ref = 2 * np.pi * 1.7 * np.cos(2 * np.pi * 1.7 * t) + 0.3 * 2 * np.pi * 4.3 * np.cos(2 * np.pi * 4.3 * t)
    y = x + 5e-3 * rng.standard_normal(n)
    miss = np.zeros(n, dtype=bool)
    for s in rng.choice(np.arange(10, n - 10), n // 300, replace=False):
        miss[s: s + rng.integers(1, 6)] = True
    y[miss] = np.nan
    return dict(y=y, ref=ref, h=h, note="2 ms, 1 % missing in bursts of 1-5 samples")


def oversampled(seed=SEED):
    rng = np.random.default_rng(seed + 4)
    h, n = 1e-4, 100_000
    t = np.arange(n) * h
    y = np.sin(2 * np.pi * 0.5 * t) + 1e-3 * rng.standard_normal(n)
    ref = np.pi * np.cos(2 * np.pi * 0.5 * t)
    return dict(y=y, ref=ref, h=h, note="0.5 Hz sine at 0.1 ms, 100k samples")


RECORDS = {"edges": edges, "growing": growing, "jitter": jitter, "nan": nan, "oversampled": oversampled}


# ------------------------------------------------------------------ scipy baselines
def butter_derivative(y, h, order, fc):
    """Bilinear transform (prewarped at fc) of s * B_N(s), B_N the analog Butterworth low-pass."""
    fs = 1.0 / h
    wc = 2 * fs * math.tan(math.pi * fc / fs)
    b, a = signal.butter(order, wc, "low", analog=True)
    b = np.append(b, 0.0)  # times s
    bz, az = signal.bilinear(b, a, fs)
    return signal.lfilter(bz, az, y - y[0])


def lowpass_difference(y, h, order, fc):
    sos = signal.butter(order, fc, "low", fs=1.0 / h, output="sos")
    d = np.concatenate([[0.0], np.diff(y) / h])
    return signal.sosfilt(sos, d)


def savgol_causal(y, h, window, polyorder):
    c = signal.savgol_coeffs(window, polyorder, deriv=1, delta=h, pos=window - 1, use="dot")
    out = np.zeros_like(y)
    out[window - 1:] = np.convolve(y, c[::-1], mode="valid")
    return out


def baseline_grid(h):
    fcs = np.geomspace(1e-4, 0.45, 90) / h
    wins = sorted({int(round(w)) for w in np.geomspace(3, 600, 70)})
    yield from ((f"butterworth derivative N={o}", butter_derivative, (o, fc)) for o in (1, 2) for fc in fcs)
    yield from ((f"low-pass of difference N={o}", lowpass_difference, (o, fc)) for o in (1, 2) for fc in fcs)
    yield from (("savgol causal", savgol_causal, (w, p)) for w in wins for p in (1, 2, 3, 4) if p < w)


def wsse(est, ref, w, lo, hi):
    e = (est[lo:hi] - ref[lo:hi]) ** 2
    ww = w[lo:hi]
    return float(np.sum(ww * e) / np.sum(ww))


# ------------------------------------------------------------------ the study
def run_record(name, rec, amplitude=False, maxiter=40):
    y, ref, h = rec["y"], rec["ref"], rec["h"]
    n = y.size
    miss = ~np.isfinite(y)
    if miss.any():
        idx = np.arange(n)
        y = y.copy()
        y[miss] = np.interp(idx[miss], idx[~miss], y[~miss])
    w_score = (~miss).astype(float)
    if name == "edges":  # scored between the edges: no causal method follows a jump of the reference
        w_score *= sihd.tuning.edge_weights(ref, 5)[:, 0]
    half = n // 2
    start = half // 10
    w_tune = w_score[:half]
    rows = {}

    def score(est):
        return math.sqrt(wsse(est, ref, w_score, half, n))

    t0 = time.perf_counter()
    kw = {}
    scoring = {}
    if name == "edges":
        scoring["exclude_edges"] = 5
    if miss.any():
        kw["weights"] = (~miss[:half]).astype(float)
    tuned = {}
    for m in SIHD_METHODS:
        r = tune(m, y[:half], h, reference=ref[:half], start=start, scoring=scoring, options=dict(maxiter=maxiter), **kw)
        tuned[m] = r
        rows[m] = score(sihd.make(m, h, **r.params).process(y).x2)
        if amplitude:
            ra = tune(m, y[:half], h, reference=ref[:half], start=start,
                      scoring={**scoring, "amplitudes": (0.5, 1, 2)}, options=dict(maxiter=maxiter), **kw)
            rows[m + " amplitude-robust"] = score(sihd.make(m, h, **ra.params).process(y).x2)
    t_sihd = time.perf_counter() - t0

    # baselines: the better (on the first half) of a plain and a masked tuning, per family
    best = {}
    for fam, fn, p in baseline_grid(h):
        try:
            with np.errstate(all="ignore"):
                est = fn(y, h, *p)
        except (ValueError, np.linalg.LinAlgError):
            continue
        if not np.all(np.isfinite(est)):
            continue
        for tag, wt in (("plain", np.ones(half)), ("masked", w_tune)):
            s = wsse(est[:half], ref[:half], wt, start, half)
            key = (fam, tag)
            if key not in best or s < best[key][0]:
                best[key] = (s, est)
    fam_best = {}
    for (fam, tag), (s, est) in best.items():
        fam_best[f"{fam} ({tag}-tuned)"] = score(est)
    # per family, the better of its two tunings on the held-out half is reported as the family's
    fams = sorted({f for f, _ in best})
    for fam in fams:
        rows["scipy " + fam] = min(fam_best[f"{fam} (plain-tuned)"], fam_best[f"{fam} (masked-tuned)"])

    t1 = time.perf_counter()
    rf = tune_reference_free(y[:half], h)
    rows[f"reference-free default ({rf.method}, window {rf.window})"] = score(
        sihd.make(rf.method, h, **rf.params).process(y).x2)
    t_rf = time.perf_counter() - t1
    return rows, rf, t_sihd, t_rf


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=",".join(RECORDS), help="comma-separated records (default: all)")
    ap.add_argument("--amplitude", action="store_true", help="also tune SIHD with amplitudes=(0.5, 1, 2)")
    ap.add_argument("--maxiter", type=int, default=40)
    args = ap.parse_args(argv)
    summary = []
    for name in args.only.split(","):
        rec = RECORDS[name]()
        rows, rf, t_sihd, t_rf = run_record(name, rec, args.amplitude, args.maxiter)
        print(f"\n## {name}: {rec['note']} (h = {rec['h']:g} s, n = {rec['y'].size})")
        print(f"{'method':58s} held-out RMSE")
        for m, v in sorted(rows.items(), key=lambda kv: kv[1]):
            print(f"{m:58s} {v:.5g}")
        sihd_best = min(v for m, v in rows.items() if m in SIHD_METHODS)
        base_best = min(v for m, v in rows.items() if m.startswith("scipy "))
        ref_best = min(rows[m] for m in SIHD_METHODS)
        rf_v = next(v for m, v in rows.items() if m.startswith("reference-free"))
        print(f"best SIHD / best scipy baseline = {sihd_best / base_best:.3f}; "
              f"reference-free default / reference tuning = {rf_v / ref_best:.3f} "
              f"(SIHD tuning {t_sihd:.0f} s, reference-free {t_rf:.0f} s)")
        summary.append((name, sihd_best / base_best, rf_v / ref_best))
    print("\nrecord        best SIHD / best baseline   reference-free / reference")
    for name, a, b in summary:
        print(f"{name:13s} {a:24.3f}   {b:26.3f}")


if __name__ == "__main__":
    main()
