"""Throughput of one core: samples per second of ``SIHD2.process`` on one channel.

    NUMBA_NUM_THREADS=1 taskset -c 0 python benchmarks/speed/bench_one_core.py

Two signals of 10^7 samples, each timed as the best of 3 runs after a
warm-up call (compilation is not counted):

- a slow sine (1 Hz at h = 1 ms, noise std 1e-3): the projections of
  SIHD-2 stay inside their boundary layers, no power is evaluated;
- the README's noisy sine (10.3 Hz at h = 0.2 ms, noise std 0.01) with the
  paper's h1 parameters: the projections saturate, one ``|e|^a`` per sample.

For each, the rate and what one day of one channel sampled at 1 kHz
(86.4e6 samples) costs. The figures are the upper bound of a pipeline:
reading and writing the samples (CSV above all) usually cost more.
"""

from __future__ import annotations

import time

import numpy as np

import sihd

N = 10**7
DAY = 86_400 * 1000  # samples of one day at 1 kHz
H1 = dict(alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)


def rate(d, y) -> float:
    d.process(y[:1000])  # compile before timing
    runs = []
    for _ in range(3):
        d.reset()
        t0 = time.perf_counter()
        d.process(y)
        runs.append(time.perf_counter() - t0)
    return y.size / min(runs)


def main() -> None:
    rng = np.random.default_rng(0)
    slow = np.sin(2 * np.pi * np.arange(N) * 1e-3) + 1e-3 * rng.standard_normal(N)
    fast = np.sin(2 * np.pi * 10.3 * np.arange(N) * 2e-4) + 0.01 * rng.standard_normal(N)
    cases = [("slow sine, paper's h1 parameters (no saturation)", sihd.SIHD2(h=1e-3, **H1), slow),
             ("noisy sine, paper's h1 parameters (saturated)", sihd.SIHD2(h=2e-4, **H1), fast)]
    for label, d, y in cases:
        r = rate(d, y)
        print(f"{label}: {r / 1e6:.1f} Msamples/s; one day at 1 kHz: {DAY / r:.2f} s per channel")


if __name__ == "__main__":
    main()
