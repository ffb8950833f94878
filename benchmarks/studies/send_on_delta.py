"""Derivative error against the number of samples: send-on-delta events beside periodic sampling.

    python benchmarks/studies/send_on_delta.py [--methods sihd2,sihd3] [--servo-dir DIR] [--seeds 0-2]
                                               [--rc-noise 0.05]

Each record is a regular one with its reference derivative: the paper's
sine-driven RC circuit (:func:`sihd.signals.testsignals.rc_sine`, h = 2e-4 s,
noise 0.05 V or ``--rc-noise``, one record per seed) and the Inteco servo's four experiments
(encoder angle at h = 0.01 s, the tachometer as reference; when the
recordings are found, by ``--servo-dir`` or ``SIHD_SERVO_DIR``). From it, two
ways of sending fewer samples:

- ``events``: :func:`sihd.signals.events.send_on_delta` with threshold
  delta, for a grid of deltas;
- ``periodic``: every q-th sample, for a grid of q.

Each sampled stream is differentiated causally by ``process(y, t=t)`` (each
step over the interval that elapsed) and the estimate held between samples
(:meth:`Events.hold`: what a controller reading the last estimate at every
period of the record sees). The method's parameters are tuned on the first
half of the record by ``sihd.tune(..., objective=sihd.tuning.EventObjective(...))``,
the mean squared error of the held estimate against the reference over
samples n/10 .. n/2 of the regular grid (the same objective for both
samplings), and scored by the RMS error over the second half.

The events are used in two ways: ``held``, the differentiator run on the
events alone (their times) and its estimate held between them; ``with
band``, the differentiator stepping at every period of the record on
:meth:`Events.grid` (NaN where nothing was sent) with
``nan_policy="predict", band=delta``: at a sample not sent it takes its own
prediction clipped to the band the events guarantee (delta around the last
value sent), so that it corrects itself when its prediction leaves the band.

Printed per record: for each stream its kept fraction of the samples and its
held-out RMS error; then, for each periodic rate and each use of the events,
the kept fraction the events need for the same error (interpolated in
log-log between the deltas of the grid) and its ratio to the periodic one:
below 1, the events need fewer samples for the same error.
"""

from __future__ import annotations

import argparse
import math
import os

import numpy as np

import sihd
from sihd.methods import get_method
from sihd.signals.events import Events, send_on_delta
from sihd.signals.testsignals import rc_sine
from sihd.tuning import DEOptions, EventObjective

#: the search of every stream
OPTIONS = DEOptions(maxiter=25, popsize=8, seed=0)
PERIODS = (2, 3, 4, 6, 8, 12, 16)


def periodic(y, h: float, q: int) -> Events:
    idx = np.arange(0, y.shape[0], q, dtype=np.int64)
    return Events(idx, idx * h, y[idx], y.shape[0], math.nan)


def held_out(method: str, ev: Events, reference: np.ndarray, h_record: float, band: bool = False) -> float:
    """RMS error over the second half of the record, the method tuned on the first half."""
    n = ev.n
    # with the band the objects step at every sample of the record; otherwise at the events, their
    # nominal period the mean interval between the events of the tuning half
    h = h_record if band else None
    obj = EventObjective(method, ev, reference, h=h, start=n // 10, stop=n // 2, band=band)
    r = sihd.tune(method, obj.y, obj.h, objective=obj, options=OPTIONS)
    full = EventObjective(method, ev, reference, h=obj.h, start=n // 2, band=band)
    cls = get_method(method)
    params = {k: v for k, v in r.params.items() if k in cls.param_ranges}
    return math.sqrt(full.score(params))


def deltas_for(y, fractions) -> list[float]:
    """Thresholds whose send-on-delta keeps about each of ``fractions`` of the samples (bisection)."""
    out = []
    span = float(np.ptp(y)) or 1.0
    for f in fractions:
        lo, hi = 0.0, span
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            if send_on_delta(y, mid, h=1.0).rate > f:
                lo = mid
            else:
                hi = mid
        out.append(hi)
    return out


def need_for(evs, e: float) -> float:
    """The kept fraction at which the events' error equals ``e`` (log-log interpolation between the
    rates of ``evs``, (fraction, error) sorted by fraction; the first crossing from the sparse end);
    minus the sparsest fraction when even it does better, NaN when no rate reaches ``e``."""
    fr = np.log([f for f, _e in evs])
    er = np.log([v for _f, v in evs])
    for i in range(len(evs) - 1):
        a, b = er[i], er[i + 1]
        if a > math.log(e) >= b:  # the error falls to e between these two rates
            return math.exp(fr[i] + (math.log(e) - a) * (fr[i + 1] - fr[i]) / (b - a))
    if er[0] <= math.log(e):
        return -math.exp(fr[0])
    return math.nan


def study(name: str, y, h: float, reference, methods) -> None:
    n = y.shape[0]
    fractions = [1.0 / q for q in PERIODS] + [1.0 / (2 * PERIODS[-1]), 1.0 / (4 * PERIODS[-1])]
    print(f"\n{name}: {n} samples at h = {h:g} s")
    for method in methods:
        per = [(1.0 / q, held_out(method, periodic(y, h, q), reference, h)) for q in PERIODS]
        rows = []
        for d in deltas_for(y, fractions):
            ev = send_on_delta(y, d, h=h)
            rows.append((ev.rate, d, held_out(method, ev, reference, h), held_out(method, ev, reference, h, band=True)))
        rows.sort()
        print(f"  {method}:")
        print("    periodic:          " + ", ".join(f"1/{q} {e:.4g}" for q, (_f, e) in zip(PERIODS, per)))
        print("    events, held:      " + ", ".join(f"{f:.3f} (delta {d:.3g}) {e:.4g}" for f, d, e, _b in rows))
        print("    events, with band: " + ", ".join(f"{f:.3f} {b:.4g}" for f, _d, _e, b in rows))
        for label, col in (("held", 2), ("with band", 3)):
            evs = [(r[0], r[col]) for r in rows]
            ratios = []
            for f, e in per:
                need = need_for(evs, e)
                ratios.append(need / f if math.isfinite(need) and need > 0 else math.nan)
                shown = "not reached" if math.isnan(need) else (f"< {-need:.3f}" if need < 0 else f"{need:.3f}")
                print(f"    periodic {f:.3f} (error {e:.4g}): events {label} need {shown}"
                      + ("" if math.isnan(need) or need < 0 else f", {need / f:.2f} x the samples"))
            good = [r for r in ratios if math.isfinite(r)]
            if good:
                print(f"    events {label}: geometric mean of the ratios where reached "
                      f"{math.exp(np.mean(np.log(good))):.2f} ({len(good)} of {len(per)} rates)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--methods", default="sihd2", help="comma-separated method names (default sihd2)")
    ap.add_argument("--servo-dir", default=os.environ.get("SIHD_SERVO_DIR"))
    ap.add_argument("--seeds", default="0", help="noise seeds of the RC record, e.g. 0-2 (default 0)")
    ap.add_argument("--rc-noise", type=float, default=0.05,
                    help="noise standard deviation of the RC record in V (default 0.05; 0: noise-free)")
    args = ap.parse_args(argv)
    methods = [m for m in args.methods.split(",") if m]
    a, _, b = args.seeds.partition("-")
    for seed in range(int(a), int(b or a) + 1):
        s = rc_sine(2e-4, noise_std=args.rc_noise, seed=seed)
        study(f"{s.name} seed {seed}", s.y, s.h, s.reference, methods)
    if args.servo_dir:
        from sihd.signals.servo import load_servo_experiments, servo_available

        if servo_available(args.servo_dir):
            for name, rec in load_servo_experiments(args.servo_dir).items():
                study(name, rec.y, rec.h, rec.reference, methods)
        else:
            print(f"\nthe servo recordings are not in {args.servo_dir}: skipped")


if __name__ == "__main__":
    main()
