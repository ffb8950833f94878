"""The reference-free criterion's window on an oversampled signal: 10 samples against the window chosen.

    python benchmarks/studies/reference_free_window.py [--n 300000] [--h 1e-4] [--noise 1e-3]

A 1 Hz sine plus white noise (seed 0) at period h: SIHD-2 is tuned against
the exact derivative, then without a reference with the 10-sample window and
with the window of :func:`sihd.tuning.choose_window`. Each result is scored
by its true SSE over the second half; the script prints the ratios to the
reference-tuned SSE.
"""

from __future__ import annotations

import argparse

import numpy as np

import sihd
from sihd import metrics
from sihd.tuning import choose_window, tune, tune_reference_free


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=300_000)
    ap.add_argument("--h", type=float, default=1e-4)
    ap.add_argument("--noise", type=float, default=1e-3)
    a = ap.parse_args(argv)
    t = np.arange(a.n) * a.h
    y = np.sin(2 * np.pi * t) + a.noise * np.random.default_rng(0).standard_normal(a.n)
    ref = 2 * np.pi * np.cos(2 * np.pi * t)

    def true_sse(r):
        return metrics.sse(sihd.make("sihd2", a.h, **r.params).process(y).x2, ref)

    base = true_sse(tune("sihd2", y, a.h, reference=ref))
    w = choose_window(y, a.h)
    for win in (10, w):
        r = tune_reference_free(y, a.h, "sihd2", window=win)
        print(f"window {win:5d}{' (chosen)' if win == w else '         '}: true SSE / reference-tuned = "
              f"{true_sse(r) / base:.3f}  ({r.elapsed:.0f} s)")


if __name__ == "__main__":
    main()
