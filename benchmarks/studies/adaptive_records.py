"""Fixed-parameter differentiators on records whose noise or motion changes half-way.

    python benchmarks/studies/adaptive_records.py [--seeds 0-4] [--methods sihd2,sihd3,sihd4,ored,...]

Each method is tuned with the truth on the first half of a record (``sihd.tune(method,
y[:n//2], h, reference=ref[:n//2], start=n//8)``: the start-up left out, the tuner's
default budget), run causally over the whole record, and scored by its RMSE over the
second half, where the record has changed:

- ``noise_step``: two sines at h = 1e-3 s for 4 s, noise 0.005 stepping to 0.05 at n/2
  (``sihd.signals.testsignals.noise_step``);
- ``growing_chirp``: a chirp from 0.5 to 4 Hz at h = 1e-3 s for 4 s, noise 0.01, its
  amplitude growing threefold around n/2 (``sihd.signals.testsignals.growing_chirp``);
- the servo position run whose derivative's RMS changes most between its halves (the
  recordings' folder named by ``SIHD_SERVO_DIR``; one record, no seeds).

"best fixed SIHD-n" is, per record, the SIHD-n among those run (sihd2, sihd3, sihd4 by
default) with the best first-half score (the one a user tuning on the first half picks);
"retuned" is that order tuned again on the second half itself, run over the whole record and
scored on the second half: about the best a fixed-parameter SIHD-n can do in the new regime (an
oracle: it sees the truth of the scored half). Printed: per record, each method's RMSE
(geometric mean over seeds) and its ratio to the best fixed SIHD-n.
"""

from __future__ import annotations

import argparse
import math
import os

import numpy as np

import sihd
from sihd.signals import servo, testsignals

SIHD_N = ("sihd2", "sihd3", "sihd4")
DEFAULT_METHODS = (*SIHD_N, "ored", "kalman_ca", "savitzky_golay_causal")


def seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(v) for v in text.split(",")]


def records(seed_list):
    """name -> list of TestSignal (one per seed; one for the servo)."""
    out = {
        "noise_step": [testsignals.noise_step(1e-3, duration=4.0, noise_std=0.005, factor=10.0, seed=s)
                       for s in seed_list],
        "growing_chirp": [testsignals.growing_chirp(1e-3, duration=4.0, f0=0.5, f1=4.0, noise_std=0.01,
                                                    growth=3.0, seed=s) for s in seed_list],
    }
    folder = os.environ.get("SIHD_SERVO_DIR")
    runs = servo.load_servo_experiments(folder) if folder else {}
    if runs:
        def change(r):
            n = r.reference.size
            a = np.sqrt(np.mean(r.reference[: n // 2] ** 2))
            b = np.sqrt(np.mean(r.reference[n // 2:] ** 2))
            return abs(math.log(b / a))

        name, rec = max(runs.items(), key=lambda kv: change(kv[1]))
        out[name] = [rec]
    return out


def rmse(a, b) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)))


def tuned_on(method, y, ref, h, lo, hi):
    """Tune ``method`` on samples [lo, hi) of a record (the first n//8 of that span left out of the score)."""
    part = slice(lo, hi)
    r = sihd.tune(method, y[part], h, reference=ref[part], start=(hi - lo) // 8)
    return r


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-4", help="noise seeds of the simulated records (default 0-4)")
    ap.add_argument("--methods", default=",".join(DEFAULT_METHODS), help="methods to tune and score")
    args = ap.parse_args(argv)
    methods = [m for m in args.methods.split(",") if m]
    for name, recs in records(seeds(args.seeds)).items():
        scores = {m: [] for m in methods}
        first = {m: [] for m in methods}
        retuned = []
        for rec in recs:
            y, ref, h = rec.y, rec.reference, rec.h
            n = y.size
            for m in methods:
                r = tuned_on(m, y, ref, h, 0, n // 2)
                x2 = sihd.get_method(m)(h=h, **r.params).process(y).x2
                scores[m].append(rmse(x2[n // 2:], ref[n // 2:]))
                first[m].append(math.sqrt(r.score))
        fixed = [m for m in methods if m in SIHD_N]
        best = min(fixed, key=lambda m: np.exp(np.mean(np.log(first[m])))) if fixed else None
        if best is not None:
            for rec in recs:
                y, ref, h = rec.y, rec.reference, rec.h
                n = y.size
                r = tuned_on(best, y, ref, h, n // 2, n)
                x2 = sihd.get_method(best)(h=h, **r.params).process(y).x2
                retuned.append(rmse(x2[n // 2:], ref[n // 2:]))
        gm = {m: float(np.exp(np.mean(np.log(v)))) for m, v in scores.items()}
        print(f"{name} ({len(recs)} record{'s' if len(recs) > 1 else ''}, h = {recs[0].h:g} s): RMSE over the "
              "second half, tuned on the first (geometric mean over records)")
        base = gm[best] if best is not None else None
        for m in methods:
            tag = "  <- best fixed SIHD-n" if m == best else ""
            ratio = f"  {gm[m] / base:.3f} x" if base else ""
            print(f"  {m:24s} {gm[m]:.4g}{ratio}   (first half {np.exp(np.mean(np.log(first[m]))):.4g}){tag}")
        if retuned:
            rt = float(np.exp(np.mean(np.log(retuned))))
            print(f"  {best + ' retuned':24s} {rt:.4g}  {rt / base:.3f} x   (tuned on the second half itself)")


if __name__ == "__main__":
    main()
