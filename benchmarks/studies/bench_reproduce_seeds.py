"""How often ``sihd reproduce`` meets the bars of docs/reproduce.md: the same run over many seeds.

    python benchmarks/studies/bench_reproduce_seeds.py                 # seeds 0-19, about 80 s
    python benchmarks/studies/bench_reproduce_seeds.py --seeds 0-39    # the 40 seeds of docs/reproduce.md
    python benchmarks/studies/bench_reproduce_seeds.py --seeds 0-3     # the four seeds of docs/reproduce.md's tables
    python benchmarks/studies/bench_reproduce_seeds.py --noise 0.07    # another scope noise level
    python benchmarks/studies/bench_reproduce_seeds.py --seeds 0-3 --random 200000   # + a blind search
    python benchmarks/studies/bench_reproduce_seeds.py --seeds 0-3 --random 200000 --refine 1000000  # + local search

``--random N`` checks that the tuner's in-sample optimum is global where an
in-sample SIHD-2 bar is missed: it scores N candidates drawn uniformly in the
tuner's own search space (log scale for mu) on that record and prints the
best of them beside the tuner's result; ``--refine M`` follows it with a
local search of M more candidates around the best blind ones, for a narrow
minimum the uniform draws would miss. ``--expected-only --monte-carlo K``
prints only the exact figure below and checks it on K simulated realizations.

For every seed it runs :func:`sihd.experiments.reproduce.reproduce` on the
defaults (the paper's rows of ``sihd reproduce --seed N``, the same numbers; the
rows beyond the paper are in ``bench_reproduce_beyond.py``) and prints the
normalized SSE of SIHD-1 and SIHD-2, in-sample (the paper's protocol: tuned
and scored on the record) and held-out (tuned on 3 other realizations, scored
on 16 fresh ones). Then, per bar (:data:`BARS`: the paper's normalized SSE
with a small margin, and two held-out bars; docs/reproduce.md, "The bars"), how
many seeds meet it and the distribution of the figure (mean, standard
deviation, range).

It also prints a figure that needs no optimizer and no random draw: the
*expected* normalized SSE of the best linear second-order observer. With
alpha -> 1 and both projectors unsaturated, SIHD-1 and SIHD-2 are the
alpha-beta tracker (docs/core.md: unsaturated, the products simplify exactly)

    e = y(k) - x1 ;  x2 <- x2 + (g/h) e ;  x1 <- x1 + h x2 + a e

(a = 1 - theta1; g/h is the x2 gain: (1 - theta2)/h for SIHD-2 with N2
unsaturated, h l2 mu^2 with N2 saturated, (l2/l1) mu (1 - theta1) for SIHD-1),
whose transfer function from y
to x2 is ``(g/h) (1 - z^-1) / (1 + (a + g - 2) z^-1 + (1 - a) z^-2)``. For a
linear filter F on y = v_c + n (white, variance s^2) scored against
v_r/(RC) + n_r/(RC), the expected SSE is exactly

    mean((F v_c - dv_c/dt)^2 over the second half) + s^2 sum_k f_k^2 + s_r^2/(RC)^2

(f the impulse response), and the same holds for the Butterworth baseline.
Minimizing the ratio of the two over (a, g) gives the normalized SSE that the
tuned observer reaches on average over noise realizations; in-sample tuning
can only beat it by fitting the realization at hand.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np


def parse_seeds(text: str) -> list[int]:
    """``"0-19"`` or ``"0,2,5"`` (or a mix) to a list of seeds."""
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if "-" in part:
            lo, hi = part.split("-")
            out.extend(range(int(lo), int(hi) + 1))
        elif part:
            out.append(int(part))
    if not out or min(out) < 0:
        raise SystemExit(f"--seeds {text!r}: give non-negative seeds such as 0-19 or 0,2,5")
    return out


def expected_sse_setup(h: float, noise: float):
    """What the exact expected SSE of a linear filter on the RC record at period ``h`` needs.

    Returns ``(rec, imp, expected, e_bw)``: the noise-free record, a unit impulse,
    ``expected(estimate, impulse_response)`` (the expected SSE over the second half under
    white noise of std ``noise`` on v_c and on v_r) and the Butterworth baseline's value.
    """
    from sihd.experiments.reproduce.baseline import butterworth_derivative
    from sihd.signals.rc import rc_experiment

    rec = rc_experiment(h, noise_std=0.0)
    i0 = rec.t.size // 2
    ref = rec.reference_true
    tau = rec.R * rec.C
    imp = np.zeros(200_000)
    imp[0] = 1.0

    def expected(est, response):
        return float(np.mean((est[i0:] - ref[i0:]) ** 2) + noise**2 * np.sum(response**2) + (noise / tau) ** 2)

    e_bw = expected(butterworth_derivative(rec.v_c_true, h), butterworth_derivative(imp, h))
    return rec, imp, expected, e_bw


def alpha_beta_expected(h: float, noise: float) -> tuple[float, float, float, float]:
    """Best expected normalized SSE of the alpha-beta tracker at period ``h``.

    Returns ``(ratio, a, g, expected_butterworth_sse)``.
    """
    from scipy.optimize import minimize
    from scipy.signal import lfilter

    rec, imp, expected, e_bw = expected_sse_setup(h, noise)

    def ratio(p):
        a, g = np.exp(p)
        den = [1.0, a + g - 2.0, 1.0 - a]
        if a >= 1.0 or g >= 1.0 or np.abs(np.roots(den)).max() >= 0.9999:
            return math.inf  # unstable, or too slow to have settled in the first half
        num = [g / h, -g / h]
        return expected(lfilter(num, den, rec.v_c_true), lfilter(num, den, imp)) / e_bw

    grid = [(ratio((x, y)), x, y) for x in np.linspace(-9.0, -0.01, 40) for y in np.linspace(-12.0, -0.01, 40)]
    start = min(grid)[1:]
    res = minimize(ratio, start, method="Nelder-Mead", options=dict(xatol=1e-8, fatol=1e-10, maxiter=4000))
    a, g = np.exp(res.x)
    return float(res.fun), float(a), float(g), e_bw


BARS = (  # (h, method, which, limit): the bars of docs/reproduce.md, near the paper's figures
    (2e-4, "sihd2", "normalized_sse", 0.105),
    (2e-3, "sihd2", "normalized_sse", 0.21),
    (2e-4, "sihd1", "normalized_sse", 0.15),
    (2e-3, "sihd1", "normalized_sse", 0.22),
    (2e-4, "sihd2", "heldout_normalized_sse", 0.13),
    (2e-3, "sihd2", "heldout_normalized_sse", 0.21),
)


def alpha_beta_monte_carlo(h: float, noise: float, a: float, g: float, k: int) -> tuple[float, float]:
    """Ratio of the mean SSEs (tracker / Butterworth) over ``k`` fresh realizations, and its standard error."""
    from scipy.signal import lfilter

    from sihd.experiments.reproduce.baseline import butterworth_derivative
    from sihd.signals.rc import rc_experiment

    s_ab, s_bw = [], []
    for i in range(k):
        rec = rc_experiment(h, noise_std=noise, seed=np.random.default_rng([99, i]))
        i0 = rec.t.size // 2
        est = lfilter([g / h, -g / h], [1.0, a + g - 2.0, 1.0 - a], rec.v_c)
        s_ab.append(np.mean((est[i0:] - rec.reference[i0:]) ** 2))
        s_bw.append(np.mean((butterworth_derivative(rec.v_c, h)[i0:] - rec.reference[i0:]) ** 2))
    m_bw = float(np.mean(s_bw))
    return float(np.mean(s_ab)) / m_bw, float(np.std(s_ab, ddof=1)) / math.sqrt(k) / m_bw


def blind_search(seed: int, h: float, n: int, noise: float, refine: int = 0) -> tuple[float, float, dict]:
    """Best normalized in-sample SSE of SIHD-2 among ``n`` uniform random candidates.

    With ``refine > 0``, ``refine`` more candidates are then drawn around the
    50 best found so far (Gaussian steps of 10 % of each internal range,
    shrinking by about 3x over six rounds, the elite updated after every
    batch): a local search for a narrow "lucky" minimum that uniform draws
    would step over. Returns ``(blind best, refined best, refined parameters)``
    (the refined best equals the blind one when ``refine == 0``).
    """
    from sihd.experiments.reproduce.baseline import butterworth_derivative
    from sihd.signals.rc import rc_experiment
    from sihd.tuning import SSEObjective

    rec = rc_experiment(h, seed=seed, noise_std=noise)
    i0 = rec.t.size // 2
    bw = butterworth_derivative(rec.v_c, h)
    sse_bw = float(np.mean((bw[i0:] - rec.reference[i0:]) ** 2))
    obj = SSEObjective("sihd2", rec.v_c, h, rec.reference)
    bounds = np.array(obj.space.internal_bounds())
    lo, width = bounds[:, 0], bounds[:, 1] - bounds[:, 0]
    rng = np.random.default_rng([seed, 7])
    batch, n_elite = 20_000, 50
    elite = np.empty((0, bounds.shape[0]))
    elite_s = np.empty(0)

    def keep(u, s):
        nonlocal elite, elite_s
        u, s = np.vstack([elite, u]), np.concatenate([elite_s, s])
        order = np.argsort(s)[:n_elite]
        elite, elite_s = u[order], s[order]

    for k in range(0, n, batch):
        m = min(batch, n - k)
        u = lo + width * rng.random((m, bounds.shape[0]))
        keep(u, obj.score_population(obj.space.to_natural(u)))
    blind = float(elite_s[0]) / sse_bw
    scales = (0.1, 0.03, 0.01, 0.003, 0.001, 0.0003)
    for i, scale in enumerate(scales):
        per_scale = max(refine, 0) // len(scales) + (i < max(refine, 0) % len(scales))
        for k in range(0, per_scale, batch):
            m = min(batch, per_scale - k)
            base = elite[rng.integers(0, elite.shape[0], m)]
            u = base + scale * width * rng.standard_normal(base.shape)
            u = np.clip(u, bounds[:, 0], bounds[:, 1])
            keep(u, obj.score_population(obj.space.to_natural(u)))
    params = obj.params_of(obj.space.to_natural(elite[:1])[0])
    return blind, float(elite_s[0]) / sse_bw, params


def main(argv=None) -> int:
    from sihd.experiments.reproduce import Config, run

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-19", help="seeds, e.g. 0-19 or 0,2,5 (default 0-19)")
    ap.add_argument("--noise", type=float, default=0.05, help="scope noise std on both channels, V (default 0.05)")
    ap.add_argument("--random", type=int, default=0, metavar="N",
                    help="blind search of N candidates on each record missing an in-sample SIHD-2 bar (default 0: off)")
    ap.add_argument("--refine", type=int, default=0, metavar="N",
                    help="after the blind search, N more candidates in a shrinking local search around its 50 best"
                         " (default 0: off)")
    ap.add_argument("--monte-carlo", type=int, default=0, metavar="K",
                    help="check the expected alpha-beta figure on K simulated realizations (default 0: off)")
    ap.add_argument("--expected-only", action="store_true", help="print only the expected alpha-beta figures")
    args = ap.parse_args(argv)
    seeds = parse_seeds(args.seeds)

    if args.expected_only:
        return _expected(args)
    print(f"sihd reproduce on the defaults, noise {args.noise:g} V, {len(seeds)} seeds ({args.seeds})")
    print("normalized SSE (Butterworth = 1), in-sample / held-out\n")
    print("| seed | SIHD-1 h1 | SIHD-2 h1 | SIHD-1 h2 | SIHD-2 h2 | elapsed s |")
    print("|---|---|---|---|---|---|")
    table: dict[tuple, list[float]] = {}
    t_all = time.perf_counter()
    for s in seeds:
        # the paper's rows only (their numbers do not depend on the others): bench_reproduce_beyond.py has the rest
        res = run(Config(seed=s, noise_std=args.noise, beyond=()), keep_series=False)
        cells = []
        for h, m in ((2e-4, "sihd1"), (2e-4, "sihd2"), (2e-3, "sihd1"), (2e-3, "sihd2")):
            row = next(r for r in res["rows"] if r["method"] == m and abs(r["h"] - h) < 1e-12)
            for k in ("normalized_sse", "heldout_normalized_sse"):
                table.setdefault((h, m, k), []).append(row[k])
            cells.append(f"{row['normalized_sse']:.4f} / {row['heldout_normalized_sse']:.4f}")
        print(f"| {s} | " + " | ".join(cells) + f" | {res['elapsed_s']:.1f} |", flush=True)
    print(f"\ntotal {time.perf_counter() - t_all:.0f} s\n")

    print("| bar | seeds meeting it | mean | std | min | max | chance 4 of 4 |")
    print("|---|---|---|---|---|---|---|")
    for h, m, k, lim in BARS:
        v = np.array(table[(h, m, k)])
        p = float(np.mean(v <= lim))
        kind = "in-sample" if k == "normalized_sse" else "held-out"
        print(f"| {m} {kind} h={h:g} <= {lim:g} | {int(np.sum(v <= lim))}/{v.size} | {v.mean():.4f} | "
              f"{v.std(ddof=1) if v.size > 1 else 0.0:.4f} | {v.min():.4f} | {v.max():.4f} | {p**4:.2f} |")
    every = np.ones(len(seeds), dtype=bool)
    for h, m, k, lim in BARS:
        every &= np.array(table[(h, m, k)]) <= lim
    p = float(np.mean(every))
    print(f"| every bar at once | {int(np.sum(every))}/{len(seeds)} | | | | | {p**4:.2f} |")
    print("\n(chance 4 of 4: the fraction of seeds meeting the bar, to the 4th power: the chance that four"
          " seeds drawn blind all meet it)\n")

    if args.random > 0:
        print(f"Blind search ({args.random} uniform candidates) where the in-sample SIHD-2 bar is missed:")
        for h, lim in ((2e-4, 0.105), (2e-3, 0.21)):
            for s, v in zip(seeds, table[(h, "sihd2", "normalized_sse")]):
                if v > lim:
                    b, r, prm = blind_search(s, h, args.random, args.noise, args.refine)
                    line = f"  seed {s}, h={h:g}: tuner {v:.4f}, best blind candidate {b:.4f}"
                    if args.refine > 0:
                        shown = ", ".join(f"{k} {prm[k]:.4g}" for k in ("alpha", "mu", "theta1", "theta2"))
                        line += f", after {args.refine} refining candidates {r:.4f} ({shown})"
                    print(line + f" (bar {lim:g})", flush=True)
        print()

    return _expected(args)


def _expected(args) -> int:
    print(f"Expected normalized SSE of the best alpha-beta tracker, noise {args.noise:g} V "
          "(exact, no optimizer, no random draw):")
    for h in (2e-4, 2e-3):
        r, a, g, e_bw = alpha_beta_expected(h, args.noise)
        print(f"  h={h:g}: {r:.4f} (a = {a:.4g}, g = {g:.4g}; "
              f"expected Butterworth SSE {e_bw:.1f} (V/s)^2)", flush=True)
        if args.monte_carlo > 0:
            m, se = alpha_beta_monte_carlo(h, args.noise, a, g, args.monte_carlo)
            print(f"    simulated, {args.monte_carlo} realizations: {m:.4f} +- {se:.4f} (standard error)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
