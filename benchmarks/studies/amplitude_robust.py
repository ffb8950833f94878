"""Amplitude-robust tuning on records whose motion grows threefold.

    python benchmarks/studies/amplitude_robust.py

The ``growing`` record of ``real_like_records.py`` (an angle at 10 ms, a sum of
two slow sines whose amplitude grows from 1 to 3 over the record), at three
noise levels (std 1e-3 quantized to 1e-3, std 1e-2 and 3e-2 quantized to
1e-2; seeded). SIHD-1 and SIHD-2 are tuned on the first half against the
exact rate, plainly and with ``amplitudes=(0.5, 1, 2)`` and ``(1, 2, 3)``,
and scored on the second half (RMSE, the motion there 2-3 times the first
half's); the tuned alpha is printed beside.
"""

from __future__ import annotations

import math

import numpy as np

import sihd
from sihd.tuning import tune

SEED = 20261219


def record(noise, q, seed=SEED):
    rng = np.random.default_rng(seed)
    h, n = 0.01, 12000
    t = np.arange(n) * h
    amp = 1.0 + 2.0 * t / t[-1]
    w1, w2 = 2 * np.pi * 0.31, 2 * np.pi * 0.83
    s = np.sin(w1 * t) + 0.4 * np.sin(w2 * t + 1.0)
    ds = w1 * np.cos(w1 * t) + 0.4 * w2 * np.cos(w2 * t + 1.0)
    ref = (2.0 / t[-1]) * s + amp * ds
    y = np.round((amp * s + noise * rng.standard_normal(n)) / q) * q
    return y, ref, h


def main():
    for noise, q in ((1e-3, 1e-3), (1e-2, 1e-2), (3e-2, 1e-2)):
        y, ref, h = record(noise, q)
        half = y.size // 2
        for m in ("sihd1", "sihd2"):
            cells = []
            for amps in (None, (0.5, 1, 2), (1, 2, 3)):
                r = tune(m, y[:half], h, reference=ref[:half], start=half // 10, scoring=dict(amplitudes=amps),
                         options=dict(maxiter=40))
                e = sihd.make(m, h, **r.params).process(y).x2
                rmse = math.sqrt(np.mean((e[half:] - ref[half:]) ** 2))
                cells.append(f"{'plain' if amps is None else amps}: {rmse:.4g} (alpha {r.params['alpha']:.3f})")
            print(f"noise {noise:g} {m}: " + "; ".join(cells), flush=True)


if __name__ == "__main__":
    main()
