"""The rows of ``sihd reproduce`` beyond the paper over several seeds: SIHD-3, SIHD-4, alpha-beta-gamma.

    python benchmarks/studies/bench_reproduce_beyond.py                  # seeds 0-3 (35-60 s a seed)
    python benchmarks/studies/bench_reproduce_beyond.py --seeds 0-7
    python benchmarks/studies/bench_reproduce_beyond.py --seeds 0 --shifted     # + the x2[k] / ref[k+1] pairing
    python benchmarks/studies/bench_reproduce_beyond.py --expected-only          # the exact expected optima only

For every seed it runs :func:`sihd.experiments.reproduce.reproduce` on the
defaults (the same computation as ``sihd reproduce --seed N``) and prints the
normalized SSE (Butterworth = 1) of SIHD-2 and of the rows beyond the paper,
in-sample (tuned and scored on the record) and held out (``robust_params``,
tuned on 3 other realizations, scored on 16 fresh ones), then per period the
best held-out figure of SIHD-3/SIHD-4 against the bars 0.08 (h1) and 0.17
(h2), with the number of seeds meeting them.

``--shifted`` re-scores, on each seed and period, the tuned SIHD-2
parameters with the reference one sample later: the SSE of ``sihd reproduce`` pairs the
estimate x2[k] with the reference at k; the theory pages compare the state
after y(k) with the derivative at k+1 (docs/theory.md). The figure is the
mean of ``(x2[k] - ref[k+1])^2`` over the second half (k up to n-2), divided
by the Butterworth SSE of the run (x2[k] against ref[k]).

``--expected`` (or ``--expected-only``) prints figures with no optimizer
and no random draw: the expected normalized SSE of the best linear tracker
of order n, minimized over its gains. Inside every domain SIHD-n is the
linear map ``xhat_k = z_k + D c e_k``, ``z_k = Phi(h) xhat_{k-1}``,
``D = diag(1, 1/h, ..., 1/h^(n-1))``, ``e_k = y_k - z_k,1``: n = 2 is the
alpha-beta tracker (c = (alpha, beta)), n = 3 the alpha-beta-gamma tracker
(c = (alpha, beta, 2 gamma)), n = 4 the linear map of SIHD-4. For a linear
filter F on y = v_c + n (white, variance s^2) scored against
v_r/(RC) + n_r/(RC), the expected SSE is exactly

    mean((F v_c - dv_c/dt)^2 over the second half) + s^2 sum_k f_k^2 + s_r^2/(RC)^2

(f the impulse response from y to the x2 estimate); the Butterworth
baseline's likewise. The gains are searched through the poles of the map
(:func:`sihd.schemes.design.coefficients_for_poles`, radii up to 0.9999 so
the filter has settled in the first half; gaps to the unit circle and pair
angles on log scales): a grid, then Nelder-Mead from its three best points.
"""

from __future__ import annotations

import argparse
import itertools
import math
import time

import numpy as np
from bench_reproduce_seeds import expected_sse_setup, parse_seeds  # the script's own folder is on sys.path

BARS = {2e-4: 0.08, 2e-3: 0.17}
BEYOND = ("sihd3", "sihd4", "alpha_beta")
LABELS = {"sihd2": "SIHD-2", "sihd3": "SIHD-3", "sihd4": "SIHD-4", "alpha_beta": "alpha-beta-gamma"}


def _row(res, h, m):
    return next(r for r in res["rows"] if r["method"] == m and math.isclose(r["h"], h, rel_tol=1e-12))


def shifted_sihd2(seed: int, res: dict, h: float = 2e-3) -> dict:
    """SIHD-2's tuned parameters of run ``res`` re-scored at ``h`` with the reference at k+1 (see the module notes)."""
    import sihd
    from sihd.experiments.reproduce import Config
    from sihd.experiments.reproduce.experiment import _datasets

    cfg = Config(seed=seed).validate()
    ds = next(d for d in _datasets(cfg) if math.isclose(d["h"], h, rel_tol=1e-12))
    row, bw = _row(res, h, "sihd2"), _row(res, h, "butterworth")

    def pair(est, ref, lag):
        n = ref.shape[0]
        k = np.arange(n // 2, n - lag)
        return float(np.mean((est[k] - ref[k + lag]) ** 2))

    x2 = sihd.make("sihd2", h, **row["params"]).process(ds["y"]).x2
    out = {"in_k": pair(x2, ds["ref"], 0) / bw["sse"], "in_k1": pair(x2, ds["ref"], 1) / bw["sse"]}
    ho = {0: [], 1: []}
    for i in range(ds["y_test"].shape[1]):
        x2 = sihd.make("sihd2", h, **row["robust_params"]).process(ds["y_test"][:, i]).x2
        for lag in (0, 1):
            ho[lag].append(pair(x2, ds["ref_test"][:, i], lag))
    out["ho_k"] = float(np.mean(ho[0])) / bw["heldout_sse"]
    out["ho_k1"] = float(np.mean(ho[1])) / bw["heldout_sse"]
    # what the shift alone costs: the noiseless derivative against itself one sample later
    true = ds["main"].reference_true
    out["shift_sse"] = pair(true, true, 1)
    out["shift"] = out["shift_sse"] / bw["sse"]
    return out


# ------------------------------------------------------------------ exact expected optima
def _tracker_tf(c, h: float):
    """Transfer function (b, a) from y to the x2 estimate of the linear tracker of coefficients ``c``.

    Built in the scaled coordinates ``w_q = h^(q-1) xhat_q``, where the map is
    ``w_k = (I - c e_1^T) Phi(1) w_{k-1} + c y_k`` whatever h (no powers of 1/h
    in the matrices); x2 = w_2 / h.
    """
    from scipy.signal import ss2tf

    from sihd.schemes import design

    n = len(c)
    c = np.asarray(c, dtype=np.float64)
    A = (np.eye(n) - np.outer(c, np.eye(n)[0])) @ design.taylor_matrix(n, 1.0)
    b, a = ss2tf(A, c[:, None], A[1:2, :], np.array([[c[1]]]))
    return np.ravel(b) / h, np.ravel(a)


def expected_optimum(n: int, h: float, noise: float, grid: int = 7) -> tuple[float, np.ndarray, float]:
    """Best expected normalized SSE of the linear tracker of order ``n`` at period ``h``.

    Returns ``(ratio, coefficients, expected Butterworth SSE)``.
    """
    from scipy.optimize import minimize
    from scipy.signal import lfilter

    from sihd.schemes import design

    rec, imp, expected, e_bw = expected_sse_setup(h, noise)
    pairs, real = design.pole_layout(n)

    def coefficients(u):
        # u: log10 of the gaps 1 - radius (pairs, then the real pole), then log10 of the pair angles
        # (the optimal poles at h1 sit within a few hundredths of a radian of the real axis)
        # (as the tuner's space: a pair's radius in [0, 0.9999], the real pole in [-0.5, 0.9999])
        gaps = 10.0 ** np.asarray(u[: pairs + real])
        angles = 10.0 ** np.asarray(u[pairs + real:])
        if np.any(gaps < 1e-4) or np.any(gaps[:pairs] > 1.0) or np.any(gaps[pairs:] > 1.5) \
                or np.any(angles > math.pi / 2):
            return None
        return design.coefficients_for_poles(design.poles_from_layout(1.0 - gaps[:pairs], angles,
                                                                     1.0 - gaps[pairs:]))

    def ratio(u):
        c = coefficients(u)
        if c is None:
            return math.inf
        b, a = _tracker_tf(c, h)
        return expected(lfilter(b, a, rec.v_c_true), lfilter(b, a, imp)) / e_bw

    # angles: log-spaced from 1e-4 rad and evenly spaced up to pi/2, both
    top = math.log10(math.pi / 2)
    angle_axis = np.unique(np.concatenate([np.linspace(-4.0, top, grid),
                                           np.log10(np.linspace(math.pi / 2 / (grid - 1), math.pi / 2, grid - 1))]))
    axes = [np.linspace(-4.0, 0.0, grid)] * pairs + [np.linspace(-4.0, math.log10(1.5), grid)] * real \
        + [angle_axis] * pairs
    scored = sorted((ratio(u), tuple(u)) for u in itertools.product(*axes))
    best = None
    for f0, u0 in scored[:3]:
        r = minimize(ratio, np.array(u0), method="Nelder-Mead",
                     options={"xatol": 1e-7, "fatol": 1e-9, "maxiter": 3000})
        if best is None or r.fun < best.fun:
            best = r
    return float(best.fun), coefficients(best.x), e_bw


def _expected(noise: float) -> None:
    print(f"Expected normalized SSE of the best linear tracker of order n, noise {noise:g} V "
          "(exact, no optimizer over noise, no random draw):")
    for h in (2e-4, 2e-3):
        for n, what in ((2, "alpha-beta (two gains)"), (3, "alpha-beta-gamma (three gains; SIHD-3 in its domains)"),
                        (4, "SIHD-4 in its domains (four coefficients)")):
            t0 = time.perf_counter()
            r, c, e_bw = expected_optimum(n, h, noise)
            cs = ", ".join(f"{v:.4g}" for v in c)
            print(f"  h={h:g}, n={n}, {what}: {r:.4f} (c = ({cs}); expected Butterworth SSE {e_bw:.1f} (V/s)^2; "
                  f"{time.perf_counter() - t0:.0f} s)", flush=True)


def main(argv=None) -> int:
    from sihd.experiments.reproduce import Config, run

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-3", help="seeds, e.g. 0-3 or 0,2,5 (default 0-3)")
    ap.add_argument("--noise", type=float, default=0.05, help="scope noise std on both channels, V (default 0.05)")
    ap.add_argument("--shifted", action="store_true",
                    help="also re-score SIHD-2's tuned parameters with the reference at k+1")
    ap.add_argument("--expected", action="store_true", help="also print the exact expected optima of linear trackers")
    ap.add_argument("--expected-only", action="store_true", help="print only the exact expected optima")
    args = ap.parse_args(argv)
    if args.expected_only:
        _expected(args.noise)
        return 0
    seeds = parse_seeds(args.seeds)
    print(f"sihd reproduce on the defaults, noise {args.noise:g} V, {len(seeds)} seeds ({args.seeds})")
    print("normalized SSE (Butterworth = 1), in-sample / held-out\n")
    cols = ("sihd2",) + BEYOND
    print("| seed | h [s] | " + " | ".join(LABELS[m] for m in cols) + " | best SIHD-3/4 held-out | elapsed s |")
    print("|---|---|" + "---|" * len(cols) + "---|---|")
    best: dict[float, list[float]] = {h: [] for h in BARS}
    shifted = []
    notes = []
    t_all = time.perf_counter()
    for s in seeds:
        res = run(Config(seed=s, noise_std=args.noise), keep_series=False)
        for h in BARS:
            cells = []
            for m in cols:
                r = _row(res, h, m)
                cells.append(f"{r['normalized_sse']:.4f} / {r['heldout_normalized_sse']:.4f}")
            b = min(_row(res, h, m)["heldout_normalized_sse"] for m in ("sihd3", "sihd4"))
            best[h].append(b)
            print(f"| {s} | {h:g} | " + " | ".join(cells) + f" | {b:.4f} | {res['elapsed_s']:.1f} |", flush=True)
            for m in BEYOND:
                r = _row(res, h, m)
                sat = (r.get("regime") or {}).get("rows_saturated")
                notes.append(f"  seed {s}, h={h:g}, {LABELS[m]}: rows saturated (in-sample) "
                             + ("-" if sat is None else ", ".join(f"{100 * v:.0f}" for v in sat) + " %")
                             + f"; on a bound: in-sample {r['on_bound'] or '-'}, robust {r['robust_on_bound'] or '-'}")
        if args.shifted:
            shifted += [(s, h, shifted_sihd2(s, res, h)) for h in BARS]
    print(f"\ntotal {time.perf_counter() - t_all:.0f} s\n")
    print("| bar | seeds meeting it | mean | min | max |")
    print("|---|---|---|---|---|")
    for h, lim in BARS.items():
        v = np.array(best[h])
        print(f"| best of SIHD-3/SIHD-4 held-out h={h:g} <= {lim:g} | {int(np.sum(v <= lim))}/{v.size} | "
              f"{v.mean():.4f} | {v.min():.4f} | {v.max():.4f} |")
    print("\nRows beyond the paper: the share of scored samples where each row of SIHD-n saturates, and the "
          "searched parameters that ended on a bound:")
    print("\n".join(notes))
    if shifted:
        print("\nSIHD-2, its tuned parameters re-scored with the reference at k (as sihd reproduce) and at k+1:")
        for s, h, d in shifted:
            print(f"  seed {s}, h={h:g}: in-sample {d['in_k']:.4f} (k) -> {d['in_k1']:.4f} (k+1); "
                  f"held-out {d['ho_k']:.4f} (k) -> {d['ho_k1']:.4f} (k+1); the noiseless derivative against "
                  f"itself at k+1: {d['shift_sse']:.1f} (V/s)^2, {d['shift']:.4f} of the Butterworth SSE")
    if args.expected:
        print()
        _expected(args.noise)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
