"""The no-parameter default on the square-wave RC signal against the best baseline tuned with the reference.

    python benchmarks/studies/rc_square_default.py [--seeds 0 1 2 3 4] [--ratios 5 48] [--plot out.png]

The signal is :func:`sihd.signals.testsignals.rc_square` (tau = RC = 0.01 s,
10 Hz square wave of +-5 V, noise std 0.05 V) at h = tau/5 (4 s, 2000
samples, 79 edges) and h = tau/48 (0.5 s, 2400 samples, 9 edges), one record
per noise seed.

Scored: the mean squared error of dv_c/dt (V/s)^2 over the second half of the
record, on the samples more than W samples from every switching edge of the
reference (:func:`sihd.tuning.objectives.edge_weights`, W = 6 and W = 10).

- default: :func:`sihd.tuning.default.default_tuning` with no method (what
  ``sihd differentiate`` runs without parameters), tuned on the whole record
  without the reference.
- baselines: every benchmarked method that is not a semi-implicit
  homogeneous differentiator (the bench's list, its search spaces and its
  full budget, 30 generations of 8 candidates per parameter, seed 0), each
  tuned by :func:`sihd.tune` against the reference with weights 0 within W
  samples of each edge (tuned once per W scored). Two protocols: "split" tunes on the first half
  (scored from its 10th percent on, past the start-up) and scores the second
  half; "in-sample" tunes on the whole record with the SSE over its second
  half (as the bench scores its training record) and scores the same
  samples. "best" is the least error of the list for each record.
- SIHD-n: sihd1 to sihd4 tuned the same way (sihd1 to sihd8 with --all-sihd).

At tau/h = 5 a half period is 25 samples: W = 10 scores 5 of them, the
flat end of each decay, so the W = 6 figures are the ones to read there.

The diagnosis (printed after the table) shows, for each record, what the
default picked, how many samples around kinks its criterion left out, its
error near and away from the edges, the share of its criterion taken by the
samples whose future-only proxy fits across an edge and the proxy's own
error there; the criterion of the default's pick and of the SIHD-n tuned with
the reference, split by where the samples are; and what the same
reference-free tuning scores when the samples around each kink are left out
of its criterion: kinks found in the signal (:func:`find_kinks`, a jump of the
slope of local polynomial fits on each side of a sample), the same with the
window capped so that a quarter of the samples stay scored, and the
reference's edges (an oracle). ``--plot`` draws an excerpt of the first
seed's records: the reference, the default, the best baseline and the
default with the signal's kinks left out (window capped).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from sihd.experiments.bench.config import METHODS, SIHD_METHODS
from sihd.experiments.bench.spaces import space_for
from sihd.methods import get_method, make
from sihd.signals.testsignals import rc_square
from sihd.tuning import criteria, tune
from sihd.tuning.default import default_tuning
from sihd.tuning.kinks import find_kinks as library_find_kinks
from sihd.tuning.objectives import SSEObjective, edge_samples, edge_weights
from sihd.tuning.options import DEOptions
from sihd.tuning.reference_free import REFERENCE_FREE_METHODS, REFERENCE_FREE_OPTIONS, choose_window

TAU = 0.01  # RC of rc_square's default circuit (100 ohm, 100 uF), s
NOISE = 0.05  # V
BUDGET = DEOptions(maxiter=30, popsize=8, seed=0)  # the bench's full budget
#: W: the samples within W of an edge are left out of the score, of the reference-tuned SSE that is compared
#: with it, and (after each kink) of the masked reference-free criterion
SCORE_EDGES = (6, 10)


def record(ratio: int, seed: int):
    h = TAU / ratio
    # at least 2000 samples and several edges: 4 s (79 edges) at tau/5, 0.5 s (9 edges) at tau/48
    duration = max(0.5, 2000 * h)
    return rc_square(h, duration=duration, noise_std=NOISE, seed=seed)


def scored_mse(est, ref, w_edge: int) -> float:
    """MSE over the second half, on the samples more than ``w_edge`` samples from every edge."""
    n = ref.shape[0]
    w = edge_weights(ref, w_edge)[:, 0]
    e2 = (np.asarray(est) - ref) ** 2
    sl = slice(n // 2, n)
    if not np.all(np.isfinite(e2[sl][w[sl] > 0])):
        return math.inf
    return float(np.sum(e2[sl] * w[sl]) / np.sum(w[sl]))


def run(method, params, y, h):
    try:
        x = make(method, h, **params).process(y).x2
    except (OverflowError, ValueError):
        return np.full(y.shape[0], np.nan)
    return x


def tune_with_reference(method, rec, protocol, W):
    """Parameters of ``method`` tuned against the reference with the edges left out (see the module doc)."""
    h, y, ref = rec.h, rec.y, rec.reference
    if not get_method(method).param_ranges:
        return {}
    n = y.shape[0]
    if protocol == "split":
        m = n // 2
        y, ref, start = y[:m], ref[:m], m // 10
    else:
        start = n // 2
    w = edge_weights(ref, W)[:, 0]
    r = tune(method, y, h, reference=ref, weights=w, start=start, space=space_for(method, h), options=BUDGET)
    return dict(r.params)


def best_of(methods, rec, protocol, W):
    """(least MSE at W of ``methods`` tuned with W, its method, its parameters)."""
    scores = {}
    for m in methods:
        try:
            p = tune_with_reference(m, rec, protocol, W)
        except (ValueError, RuntimeError) as exc:  # a method the tuner cannot run here is reported, not hidden
            print(f"  note: {m} not tuned ({exc})")
            continue
        scores[m] = (scored_mse(run(m, p, rec.y, rec.h), rec.reference, W), p)
    best = min(scores, key=lambda k: scores[k][0])
    return scores[best][0], best, scores[best][1]


# ------------------------------------------------------------------ kinks found in the signal
def find_kinks(y) -> np.ndarray:
    """The samples of the kinks of ``y`` (the first after each), as the default's criterion finds them
    (:func:`sihd.tuning.kinks.find_kinks`)."""
    return np.flatnonzero(library_find_kinks(np.asarray(y, dtype=float)))


def kink_mask(n: int, kinks, window: int, after: int) -> np.ndarray:
    """Weights 0 on the criterion's samples j whose proxy (y[j+1..j+window]) or whose estimate's recovery spans a
    kink: j in [k - window - after, k + after]; 1 elsewhere."""
    w = np.ones(n)
    for k in kinks:
        w[max(0, k - window - after): min(n, k + after + 1)] = 0.0
    return w


def masked_reference_free(y, h, window, weights):
    """Reference-free tuning of sihd2/3/4 with the criterion of ``tune_reference_free`` and ``weights``."""
    res = []
    for m in REFERENCE_FREE_METHODS:
        obj = criteria.reference_free_objective(m, y, h, window=window)
        k = obj.proxy.shape[0]
        o = SSEObjective(m, obj.y[:k], h, obj.proxy, obj.start, space=obj.space, weights=weights[:k])
        r = tune(m, y, h, objective=o, options=REFERENCE_FREE_OPTIONS)
        res.append((r.score, m, dict(r.params)))
    return min(res, key=lambda t: t[0])


def _brief(params: dict) -> str:
    keys = ("alpha", "mu", "lambda1", "lambdas", "theta1", "theta2", "coefficients")
    out = []
    for k in keys:
        if k in params:
            v = params[k]
            out.append(f"{k}={v:.3g}" if isinstance(v, float) else
                       f"{k}=({', '.join(f'{x:.3g}' for x in v)})")
    return " ".join(out)


def gmean(xs):
    xs = [x for x in xs if math.isfinite(x) and x > 0]
    return math.exp(sum(map(math.log, xs)) / len(xs)) if xs else math.nan


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--ratios", type=int, nargs="+", default=[5, 48], help="tau/h of the records")
    ap.add_argument("--all-sihd", action="store_true", help="SIHD-1 to SIHD-8 (default SIHD-1 to SIHD-4)")
    ap.add_argument("--no-diagnosis", action="store_true")
    ap.add_argument("--plot", default=None, help="write a figure of the first seed's records to this PNG")
    a = ap.parse_args(argv)
    t_cpu = time.process_time()
    baselines = [m for m in METHODS if m not in SIHD_METHODS]
    sihds = [m for m in SIHD_METHODS if a.all_sihd or m in ("sihd1", "sihd2", "sihd3", "sihd4")]
    print(f"baselines: {', '.join(baselines)}")
    print(f"SIHD-n tuned with the reference: {', '.join(sihds)}")
    rows, diag, figs = [], [], {}
    for ratio in a.ratios:
        for seed in a.seeds:
            rec = record(ratio, seed)
            h, y, ref = rec.h, rec.y, rec.reference
            method, params, info = default_tuning(None, y, h)
            est = run(method, params, y, h)
            d = tuple(scored_mse(est, ref, w) for w in SCORE_EDGES)
            row = dict(ratio=ratio, seed=seed, default=d, method=method)
            for key, methods, protocol in (("split", baselines, "split"), ("ins", baselines, "in-sample"),
                                           ("sihd", sihds, "split"), ("sihd_in", sihds, "in-sample")):
                got = [best_of(methods, rec, protocol, W) for W in SCORE_EDGES]
                row[key] = (tuple(g[0] for g in got), got[0][1], tuple(g[1] for g in got), got[0][2])
            rows.append(row)
            split, ins, sih = row["split"], row["ins"], row["sihd"]
            print(f"tau/h {ratio} seed {seed} (W=6): default {method} {d[0]:.4g}; best baseline (split) {split[1]} "
                  f"{split[0][0]:.4g}; in-sample {ins[1]} {ins[0][0]:.4g}; SIHD-n (split) {sih[1]} {sih[0][0]:.4g}"
                  f"  [cpu {time.process_time() - t_cpu:.0f} s]", flush=True)
            if not a.no_diagnosis:
                diag.append(diagnose(rec, ratio, seed, method, params, est, row))
            if a.plot and seed == a.seeds[0]:
                figs[ratio] = (rec, est, run(split[1], split[3], y, h), split[1], diag[-1] if diag else None)

    print("\nMSE of dv_c/dt, (V/s)^2, second half, samples more than W from every edge")
    for wi, W in enumerate(SCORE_EDGES):
        print(f"\nW = {W}: ratio = default / best baseline")
        hdr = (f"{'tau/h':>5} {'seed':>4} {'default':>10} {'picked':>6} {'best (split)':>12} {'baseline':<30} "
               f"{'ratio':>7} {'in-sample':>10} {'ratio':>7} {'SIHD-n':>10} {'(name)':<7} {'SIHD-n in':>10}")
        print(hdr)
        for r in rows:
            print(f"{r['ratio']:>5} {r['seed']:>4} {r['default'][wi]:>10.4g} {r['method']:>6} "
                  f"{r['split'][0][wi]:>12.4g} {r['split'][2][wi]:<30} {r['default'][wi] / r['split'][0][wi]:>7.3g} "
                  f"{r['ins'][0][wi]:>10.4g} {r['default'][wi] / r['ins'][0][wi]:>7.3g} "
                  f"{r['sihd'][0][wi]:>10.4g} {r['sihd'][2][wi]:<7} {r['sihd_in'][0][wi]:>10.4g}")
        for ratio in a.ratios:
            rr = [r for r in rows if r["ratio"] == ratio]
            print(f"{ratio:>5} {'gm':>4} {gmean([r['default'][wi] for r in rr]):>10.4g} {'':>6} "
                  f"{gmean([r['split'][0][wi] for r in rr]):>12.4g} {'(geometric mean over seeds)':<30} "
                  f"{gmean([r['default'][wi] / r['split'][0][wi] for r in rr]):>7.3g} "
                  f"{gmean([r['ins'][0][wi] for r in rr]):>10.4g} "
                  f"{gmean([r['default'][wi] / r['ins'][0][wi] for r in rr]):>7.3g} "
                  f"{gmean([r['sihd'][0][wi] for r in rr]):>10.4g} {'':<7} "
                  f"{gmean([r['sihd_in'][0][wi] for r in rr]):>10.4g}")
    if diag:
        print_diagnosis(diag, rows)
    if a.plot and figs:
        plot(figs, a.plot)
        print(f"\nwrote {a.plot}")
    print(f"\nCPU time {time.process_time() - t_cpu:.0f} s")


def capped_window(n: int, kinks, window: int, after: int, degree: int = criteria.DEGREE_DEFAULT,
                  keep: float = 0.25) -> int:
    """The largest window <= ``window`` (and >= degree + 2) whose kink mask keeps at least ``keep`` of the samples."""
    for w in range(window, degree + 1, -1):
        if kink_mask(n, kinks, w, after).mean() >= keep:
            return w
    return degree + 2


FIXES = ("signal", "capped", "oracle")


def diagnose(rec, ratio, seed, method, params, est, row):
    h, y, ref = rec.h, rec.y, rec.reference
    n = y.shape[0]
    edges = edge_samples(ref)[0]
    window = choose_window(y, h)
    # the kinks the default's criterion leaves out (tune_reference_free: sihd.tuning.kinks.find_kinks)
    builtin = int(find_kinks(y).size)
    near = 1.0 - edge_weights(ref, SCORE_EDGES[0])[:, 0]
    sl = slice(n // 2, n)
    e2 = (est - ref) ** 2
    mse_near = float(np.mean(e2[sl][near[sl] > 0]))
    mse_away = float(np.mean(e2[sl][near[sl] == 0]))
    # the criterion: (x2[j] - proxy[j])^2 over j >= start; the proxy of j fits y[j+1..j+window], so it reaches
    # across the edge between samples k-1 and k for j in [k - window, k - 2]
    obj = criteria.reference_free_objective(method, y, h, window=window)
    k = obj.proxy.shape[0]
    proxy = obj.proxy.reshape(k, -1)[:, 0]
    res2 = (est[:k] - proxy) ** 2
    span = np.zeros(n, dtype=bool)
    for e in edges:
        span[max(0, e - window): max(0, e - 1)] = True
    span = span[:k]
    js = np.arange(k) >= obj.start
    share = float(np.sum(res2[js & span]) / np.sum(res2[js]))
    frac = float(np.mean(span[js]))
    pe2 = (proxy - ref[:k]) ** 2
    wts = criteria.proxy_weights(window, obj.degree)
    out = dict(ratio=ratio, seed=seed, method=method, params=params, window=window, builtin=builtin,
               edges=len(edges), mse_near=mse_near, mse_away=mse_away, share=share, frac=frac,
               proxy_span=float(np.mean(pe2[js & span])), proxy_rest=float(np.mean(pe2[js & ~span])),
               proxy_noise=NOISE ** 2 * float(np.dot(wts, wts)) / h ** 2,
               proxy_noise_est=obj.proxy_noise_variance())
    # does the criterion rank the default's pick above the SIHD-n tuned with the reference (split, W=6)?
    W0 = SCORE_EDGES[0]
    after = np.zeros(n, dtype=bool)
    for e in edges:
        after[e: e + W0] = True
    masked = kink_mask(n, edges, window, W0)[:k] > 0
    parts = {"all": np.ones(k, dtype=bool), "span": span, "after": after[:k] & ~span, "rest": masked}
    ests = {"default": est, "sihd_ref": run(row["sihd"][1], row["sihd"][3], y, h)}
    out["ranking"] = {c: {q: float(np.mean((e_[:k][js & m_] - proxy[js & m_]) ** 2)) for q, m_ in parts.items()}
                      for c, e_ in ests.items()}
    out["ranking_true"] = {c: scored_mse(e_, ref, W0) for c, e_ in ests.items()}
    out["sihd_ref"] = row["sihd"][1]
    found = find_kinks(y)
    out["found"] = len(found)
    out["hits"] = int(sum(np.min(np.abs(found - e)) <= 2 for e in edges)) if found.size else 0
    for wi, W in enumerate(SCORE_EDGES):
        capped = capped_window(n, found, window, W)
        for name, kinks, win in (("signal", found, window), ("capped", found, capped), ("oracle", edges, window)):
            mask = kink_mask(n, kinks, win, W)
            score, m, p = masked_reference_free(y, h, win, mask)
            e = run(m, p, y, h)
            out[(name, W)] = dict(method=m, params=p, mse=scored_mse(e, ref, W), est=e, window=win,
                                  kept=float(mask.mean()))
    return out


def print_diagnosis(diag, rows):
    print("\nDiagnosis of the default (second half; 'near' = within 6 samples of an edge)")
    print(f"{'tau/h':>5} {'seed':>4} {'window':>6} {'kinks cut':>9} {'MSE near':>10} {'MSE away':>10} "
          f"{'crit share':>10} {'of samples':>10} {'proxy span':>10} {'proxy rest':>10} {'noise':>8} "
          f"{'noise est':>9}  picked")
    for d in diag:
        print(f"{d['ratio']:>5} {d['seed']:>4} {d['window']:>6} {d['builtin']:>9} {d['mse_near']:>10.4g} "
              f"{d['mse_away']:>10.4g} {d['share']:>10.1%} {d['frac']:>10.1%} {d['proxy_span']:>10.4g} "
              f"{d['proxy_rest']:>10.4g} {d['proxy_noise']:>8.4g} {d['proxy_noise_est']:>9.4g}  "
              f"{d['method']} {_brief(d['params'])}")
    print("\n'kinks cut': samples the default's criterion left out around kinks; 'crit share': share of the")
    print("default's criterion from the samples whose future-only proxy fits across an edge ('of samples': their")
    print("share of the scored samples); 'proxy span/rest': the proxy's mean squared error against the true")
    print("derivative there and elsewhere; 'noise': the part of it due to the noise (sigma = 0.05 V known),")
    print("'noise est': the criterion's own estimate of that part (from the signal).")
    print(f"\nThe reference-free criterion (chosen window) of the default's pick and of the best SIHD-n tuned with "
          f"the reference (split, W={SCORE_EDGES[0]}):")
    print(f"over all its samples; those whose proxy fits across an edge ('span'); the {SCORE_EDGES[0]} after each "
          f"edge ('after'); the rest ('rest', what the kink mask keeps). True MSE at W={SCORE_EDGES[0]} last.")
    print(f"{'tau/h':>5} {'seed':>4} {'':>8} {'all':>10} {'span':>10} {'after':>10} {'rest':>10} {'true MSE':>10}")
    for d in diag:
        for c, label in (("default", "default"), ("sihd_ref", d["sihd_ref"])):
            q = d["ranking"][c]
            print(f"{d['ratio']:>5} {d['seed']:>4} {label:>8} {q['all']:>10.4g} {q['span']:>10.4g} {q['after']:>10.4g} "
                  f"{q['rest']:>10.4g} {d['ranking_true'][c]:>10.4g}")
    by = {(r["ratio"], r["seed"]): r for r in rows}
    for wi, W in enumerate(SCORE_EDGES):
        print(f"\nW = {W}: the same reference-free tuning (sihd2/3/4, its search) with the criterion's samples from "
              f"window + {W} before each kink to {W} after it left out;")
        print("kinks found in the signal (find_kinks) with the chosen window ('signal'), the same with the window "
              "capped so that a quarter of the samples stay scored ('capped'), the reference's edges ('oracle').")
        print("MSE at W, ratio to the best split baseline tuned with W.")
        print(f"{'tau/h':>5} {'seed':>4} {'kinks found':>11} {'signal':>9} {'ratio':>6} {'capped':>9} {'win':>3} "
              f"{'kept':>5} {'ratio':>6} {'oracle':>9} {'ratio':>6}  picked (capped)")
        for d in diag:
            b = by[(d["ratio"], d["seed"])]["split"][0][wi]
            s, c, o = (d[(f, W)] for f in FIXES)
            print(f"{d['ratio']:>5} {d['seed']:>4} {d['hits']:>4}/{d['edges']:<3}+{d['found'] - d['hits']:<2} "
                  f"{s['mse']:>9.4g} {s['mse'] / b:>6.3g} {c['mse']:>9.4g} {c['window']:>3} {c['kept']:>5.0%} "
                  f"{c['mse'] / b:>6.3g} {o['mse']:>9.4g} {o['mse'] / b:>6.3g}  {c['method']} {_brief(c['params'])}")
        for ratio in sorted({d["ratio"] for d in diag}):
            dd = [d for d in diag if d["ratio"] == ratio]

            def g(key):
                return gmean([(by[(d["ratio"], d["seed"])]["default"][wi] if key is None else d[(key, W)]["mse"])
                              / by[(d["ratio"], d["seed"])]["split"][0][wi] for d in dd])
            print(f"tau/h {ratio}, W={W}: geometric-mean ratio to the best split baseline: default {g(None):.3g}; "
                  f"signal kinks left out {g('signal'):.3g}; and window capped {g('capped'):.3g}; "
                  f"oracle edges {g('oracle'):.3g}")


def plot(figs, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(figs), 1, figsize=(10, 4 * len(figs)), squeeze=False)
    for ax, (ratio, (rec, est, base, bname, d)) in zip(axes[:, 0], sorted(figs.items())):
        n = rec.y.shape[0]
        edges = edge_samples(rec.reference)[0]
        e2 = edges[edges > n // 2]
        i0 = int(e2[0]) - 5 if e2.size else n // 2
        span = 80 if ratio < 10 else 700
        i = np.arange(i0, min(n, i0 + span))
        t = i * rec.h * 1e3
        ax.plot(t, rec.reference[i], "k", lw=1.5, label="reference dv_c/dt")
        ax.plot(t, est[i], "r", lw=1, label="default (no parameters)")
        ax.plot(t, base[i], "b", lw=1, label=f"best baseline tuned with the reference ({bname})")
        if d is not None:
            ax.plot(t, d[("capped", SCORE_EDGES[0])]["est"][i], "g--", lw=1, label="default with the signal's kinks left out (window capped)")
        ax.set_title(f"rc_square, tau/h = {ratio}, noise 0.05 V, seed {rec.config.get('seed')}")
        ax.set_xlabel("t (ms)")
        ax.set_ylabel("V/s")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
