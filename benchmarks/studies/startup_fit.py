"""The start-up fit (``init="fit"``) against the default start, on a noisy sine.

    python benchmarks/studies/startup_fit.py

The signal: ``x = 5 sin(3 t) + t`` sampled at h = 2e-3 s (3000 samples) with
white noise of 5 % of its standard deviation (seed 0); SIHD-2 with the
parameters the reference-free tuner finds on it (alpha 0.507, mu 0.0105,
theta1 0.989, theta2 0.496: a long memory). Printed: the RMS error of the
derivative estimate x2 against the true derivative over consecutive blocks
of 100 samples, for ``init="first"`` (default) and ``init="fit"`` with 20
(the default for two estimates), 50 and 100 samples.
"""

import numpy as np

import sihd


def main():
    rng = np.random.default_rng(0)
    h = 2e-3
    t = np.arange(3000) * h
    x = 5.0 * np.sin(3.0 * t) + t
    dx = 15.0 * np.cos(3.0 * t) + 1.0
    y = x + 0.05 * np.std(x) * rng.standard_normal(t.size)
    p = dict(alpha=0.507, mu=0.0105, theta1=0.989, theta2=0.496)
    print(f"{'start':>12} " + " ".join(f"{f'{i}-{i + 99}':>8}" for i in range(0, 600, 100)) + f" {'all':>8}")
    for label, kw in (("first", {}), ("fit 20", dict(init="fit")), ("fit 50", dict(init="fit", init_samples=50)),
                      ("fit 100", dict(init="fit", init_samples=100))):
        err = sihd.SIHD2(h=h, **kw, **p).process(y).x2 - dx
        blocks = [np.sqrt(np.mean(err[i:i + 100] ** 2)) for i in range(0, 600, 100)]
        print(f"{label:>12} " + " ".join(f"{b:8.2f}" for b in blocks) + f" {np.sqrt(np.mean(err ** 2)):8.2f}")


if __name__ == "__main__":
    main()
