"""The optimal robust exact differentiator against its worst-case bound, on the authors' own example.

    python benchmarks/studies/ored_bound.py [--seeds 0-4] [--no-tuning]

The example of Aldana-López, Seeber, Haimovich and Gómez-Gutiérrez (their
published testbench): f = sin t over 20 s, L = 1 (|f''| <= 1), h = 0.01 s,
noise of amplitude at most N = 0.08, memory kbar = 41, output filter
gamma = 1.96. The bound is ``2 sqrt(2 N L) + L h / 2 = 0.805``
(``sihd.baselines.design.ored_error_bound``). Errors are the largest
``|x2 - cos t|`` over t >= 2 s (the output filter, started at 0, has caught
up after 1/(gamma - L) s). Printed:

- noise-free: the error against the sampling term ``L h / 2``;
- uniform noise in [-N, N], each seed: the error with the authors' filter
  (gamma = 1.96), the default (2) and without filter (gamma_over_L = 1e9);
- square-wave noise +-N (15 periods from 2 to 400 samples, 4 phases each):
  the worst one (the alternating sequence, period 2);
- the noise arc: ``-N`` except on the ``sqrt(2N/L)`` s before a target time
  ``t_k`` where ``f'' = -L``, where it is ``N - sqrt(8 N L) s + L s^2``
  (``s = t_k - t``, from ``+N`` at ``t_k`` down to ``-N``): the samples then fit
  a parabola of curvature ``+L`` through data whose truth bends at ``-L``, the
  construction that makes two admissible signals indistinguishable; the
  worst over 40 target samples around ``t = 9 pi / 2`` and three slopes
  (1, 0.99, 0.97 of ``sqrt(8 N L)``);
- unless ``--no-tuning``: SIHD-2, Levant's n = 2 differentiator and this one,
  each tuned with the truth on seed 0 (``sihd.tune(..., reference=cos t)``,
  the tuner's default budget) and scored on the other seeds: RMSE and largest
  error over t >= 2 s, the worst-case error as a ratio to the bound.
"""

from __future__ import annotations

import argparse

import numpy as np

import sihd
from sihd.baselines import OptimalRobustExact
from sihd.baselines.design import ored_error_bound

H, L, N, GAMMA = 0.01, 1.0, 0.08, 1.96
T = np.arange(2001) * H
SCORED = T >= 2.0


def seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(v) for v in text.split(",")]


def uniform(seed: int) -> np.ndarray:
    return N * (2.0 * np.random.default_rng(seed).random(T.size) - 1.0)


def arc(k: int, scale: float = 1.0) -> np.ndarray:
    """The noise arc aimed at sample ``k`` (see the module's notes), within [-N, N]."""
    s = T[k] - T
    slope = scale * np.sqrt(8.0 * N * L)
    inside = (s >= 0.0) & (s <= slope / (2.0 * L))
    return np.where(inside, np.clip(N - slope * s + L * s * s, -N, N), -N)


def worst(x2) -> float:
    return float(np.max(np.abs(x2 - np.cos(T))[SCORED]))


def rmse(x2) -> float:
    return float(np.sqrt(np.mean((x2 - np.cos(T))[SCORED] ** 2)))


def ored(y, gamma=GAMMA, **kw):
    return OptimalRobustExact(h=H, L=L, N=N, gamma_over_L=gamma, **kw).process(y).x2


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-4", help="noise seeds, e.g. 0-4 or 0,3 (default 0-4)")
    ap.add_argument("--no-tuning", action="store_true", help="skip the comparison of tuned methods")
    args = ap.parse_args(argv)
    bound = ored_error_bound(N, L, H)
    f = np.sin(T)
    print(f"f = sin t, L = {L:g}, h = {H:g} s, N = {N:g}, memory {OptimalRobustExact(h=H, L=L, N=N).memory}; "
          f"bound 2 sqrt(2 N L) + L h/2 = {bound:.4g}; errors: max |x2 - cos t| over t >= 2 s")
    e0 = worst(ored(f))
    print(f"noise-free: {e0:.3g} (L h / 2 = {L * H / 2:.3g}, ratio {e0 / (L * H / 2):.3f})")
    print("uniform noise in [-N, N]:   gamma 1.96   gamma 2   no filter   (ratios to the bound)")
    for s in seeds(args.seeds):
        y = f + uniform(s)
        e = [worst(ored(y, g)) for g in (GAMMA, 2.0, 1e9)]
        print(f"  seed {s}: " + "   ".join(f"{v:.4f} ({v / bound:.3f})" for v in e))
    top = (0.0, None)
    for period in (2, 4, 6, 8, 10, 14, 20, 28, 40, 56, 80, 120, 160, 240, 400):
        half = max(period // 2, 1)
        for phase in range(0, period, max(1, period // 4)):
            eta = N * np.where(((np.arange(T.size) + phase) // half) % 2 == 0, 1.0, -1.0)
            for g in (GAMMA, 1e9):
                e = worst(ored(f + eta, g))
                if e > top[0]:
                    top = (e, (period, phase, g))
    e, (period, phase, g) = top
    print(f"square-wave noise +-N, the worst: period {period} samples, phase {phase}, "
          f"{'gamma 1.96' if g == GAMMA else 'no filter'}: {e:.4f} ({e / bound:.3f} of the bound)")
    top = (0.0, None)
    centre = int(round(4.5 * np.pi / H))
    for k in range(centre - 20, centre + 20):
        for scale in (1.0, 0.99, 0.97):
            e = worst(ored(f + arc(k, scale)))
            if e > top[0]:
                top = (e, (k, scale))
    e, (k, scale) = top
    print(f"noise arc, the worst: target t = {T[k]:.2f} s, slope {scale:g} x sqrt(8 N L): {e:.4f} "
          f"({e / bound:.3f} of the bound)")
    if args.no_tuning:
        return
    train, test = seeds(args.seeds)[0], seeds(args.seeds)[1:]
    print(f"tuned with the truth on seed {train}, scored on seeds {test}: RMSE, largest error (ratio to the bound)")
    y0 = f + uniform(train)
    for method, fixed in (("sihd2", None), ("levant", {"n": 2}), ("ored", None)):
        r = sihd.tune(method, y0, H, reference=np.cos(T), fixed=fixed)
        cls = sihd.get_method(method)
        rm, wc = [], []
        for s in test:
            x2 = cls(h=H, **r.params).process(f + uniform(s)).x2
            rm.append(rmse(x2))
            wc.append(worst(x2))
        print(f"  {method:8s} RMSE {np.mean(rm):.4f}  largest {max(wc):.4f} ({max(wc) / bound:.3f})  "
              f"params {', '.join(f'{k}={v:.4g}' for k, v in r.params.items())}")


if __name__ == "__main__":
    main()
