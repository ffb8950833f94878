"""What the start-up costs the no-parameter default at fine sampling, and what a start with a prior would save.

    python benchmarks/studies/prior_start.py [--seeds 0-4] [--cache DIR]

On PyNumDiff's problems at dt = 0.001 s (4000 samples) the default
(``sihd.tuning.default.default_tuning(None, x, dt)``, what ``sihd
differentiate`` runs without parameters) loses to PyNumDiff's forward Kalman
filter on a few configurations although it is ahead after the first samples.
For each of those configurations and seeds this prints the RMSE of dx/dt
(every sample, PyNumDiff's ``evaluate.rmse`` with padding 0) over the Kalman
filter's (``kalman_tvgamma`` of ``sihd bench --suite pynumdiff``, cached in
DIR as ``causal_suite.py`` caches it), for

- ``default``: the default as it runs (its start chosen by
  ``sihd.tuning.reference_free.choose_start``);
- ``after 100``: the same estimate scored from sample 100 on (the Kalman
  filter scored over every sample): what the start-up costs;
- ``fit k``: the tuned method started by the start-up fit (``init="fit"``,
  ``init_samples=k``): its first estimates are fits of 2, 3, ... samples,
  whose derivatives carry the noise divided by h, h**2, ...;
- ``prior k``: the same fit with each derivative q >= 1 shrunk toward 0 by
  ``tau_q**2 / (tau_q**2 + var_q)`` (``var_q`` the variance of the fitted
  derivative for white noise of the record's level, ``tau_1`` the RMS of the
  criterion's proxy of dx/dt, ``tau_2`` a tenth of the RMS of its time
  derivative, 0 above): each derivative shrunk on its own (the correlation
  of the fitted coefficients ignored), a diagonal form of what the Kalman
  filter's prior ``P0 = 100 I`` does to its first estimates. The library has
  no such start: this run replaces ``sihd._startup.start_fit`` for the
  purpose of the measurement, for regularly sampled records without
  missing samples (PyNumDiff's).

Printed per record, then per configuration the geometric mean over the
seeds.

Needs ``pynumdiff``; the first run optimizes the Kalman filter of each record
(some 20 s) unless DIR holds it.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np

import sihd._startup as startup
from sihd.experiments.suite import experiment, peers
from sihd.experiments.suite.config import Config
from sihd.methods import make
from sihd.tuning import criteria
from sihd.tuning.default import default_tuning
from sihd.tuning.reference_free import choose_window

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from causal_suite import kalman  # noqa: E402  (the same cache of the Kalman filter's results)

CONFIGS = (("linear_autonomous", 0.1), ("pop_dyn", 0.5), ("pi_cruise_control", 0.5), ("sine", 0.01),
           ("linear_autonomous", 0.01))
LENGTHS = (10, 30, 100, 300)
FIT = startup.start_fit


def prior_fit(sigma: float, tau):
    """``start_fit`` with the derivatives of the growing fit shrunk toward 0 by the prior ``tau``."""

    def fit(buf, h, k, at, first=False):
        vals = list(FIT(buf, h, k, at, first))
        j = len(buf)
        deg = min(k - 1, j - 1)
        if deg < 1 or first:  # the causal start (first=False) is the one measured here
            return tuple(vals)
        span = max(1.0, j - 1.0)
        s_at = at / span  # the evaluation point in the fit's variable (t - t_last) / (h * span)
        W = np.linalg.pinv(np.vander((np.arange(j) - (j - 1)) / span, deg + 1, increasing=True))
        for q in range(1, min(k, deg + 1)):
            # the q-th derivative of the fitted polynomial at the evaluation point: a linear map g of the samples
            g = sum(math.perm(p, q) * s_at ** (p - q) * W[p] for p in range(q, deg + 1)) / (span * h) ** q
            var = sigma ** 2 * float(g @ g)
            t2 = tau[q] ** 2 if q < len(tau) else 0.0
            vals[q] = vals[q] * (t2 / (t2 + var)) if t2 > 0 else np.zeros_like(vals[q])
        return tuple(vals)

    return fit


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="0", help="seeds, e.g. 0-4 or 0,3 (default 0)")
    ap.add_argument("--dt", type=float, default=0.001)
    ap.add_argument("--cache", default=os.path.join(os.path.expanduser("~"), ".cache", "sihd_causal_suite"),
                    help="directory of the cached Kalman results (shared with causal_suite.py)")
    args = ap.parse_args(argv)
    seeds = []
    for part in args.seeds.split(","):
        a, _, b = part.partition("-")
        seeds.extend(range(int(a), int(b or a) + 1))
    os.makedirs(args.cache, exist_ok=True)
    cfg = Config()
    dt = args.dt
    print(f"dt {dt:g}, RMSE of dx/dt over the Kalman filter's (every sample)")
    print(f"{'problem':18s} {'sigma':>5s} {'seed':>4s} {'method':7s} {'default':>8s} {'after 100':>9s} "
          + " ".join(f"{'fit ' + str(k):>8s}" for k in LENGTHS) + " " + " ".join(f"{'prior ' + str(k):>9s}"
                                                                           for k in LENGTHS))
    rows = {}
    for problem, sigma in CONFIGS:
        for seed in seeds:
            x, _xt, truth = peers.simulate(problem, dt, sigma, seed, cfg.duration)
            kr = kalman(problem, dt, sigma, seed, args.cache, cfg)["rmse"]
            method, params, _info = default_tuning(None, x, dt)
            est = make(method, dt, **params).process(x).x2.ravel()
            plain = {k: v for k, v in params.items() if k not in ("init", "init_samples", "init_noise")}
            rmse = experiment.score(truth, est)["rmse"]
            late = float(np.sqrt(np.mean((est[100:] - truth[100:]) ** 2)))
            window = choose_window(x, dt)
            proxy = criteria.future_derivative_proxy(x, dt, window)
            sigma_y = criteria.noise_std(x[:, None], window, criteria.DEGREE_DEFAULT)
            tau = [0.0, float(np.sqrt(np.mean(proxy ** 2))), 0.1 * float(np.sqrt(np.mean(np.gradient(proxy, dt) ** 2)))]
            fits, priors = [], []
            for k in LENGTHS:
                e = make(method, dt, **plain, init="fit", init_samples=k).process(x).x2.ravel()
                fits.append(experiment.score(truth, e)["rmse"] / kr)
                startup.start_fit = prior_fit(sigma_y, tau)
                try:
                    e = make(method, dt, **plain, init="fit", init_samples=k).process(x).x2.ravel()
                finally:
                    startup.start_fit = FIT
                priors.append(experiment.score(truth, e)["rmse"] / kr)
            print(f"{problem:18s} {sigma:5g} {seed:4d} {method:7s} {rmse / kr:8.3f} {late / kr:9.3f} "
                  + " ".join(f"{v:8.3g}" for v in fits) + " " + " ".join(f"{v:9.3g}" for v in priors), flush=True)
            rows.setdefault((problem, sigma), []).append([rmse / kr, late / kr, *fits, *priors])
    print(f"\ngeometric mean over seeds {args.seeds}")
    for (problem, sigma), v in rows.items():
        g = np.exp(np.mean(np.log(np.asarray(v)), axis=0))
        print(f"{problem:18s} {sigma:5g} {'':4s} {'':7s} {g[0]:8.3f} {g[1]:9.3f} "
              + " ".join(f"{x:8.3g}" for x in g[2:2 + len(LENGTHS)]) + " "
              + " ".join(f"{x:9.3g}" for x in g[2 + len(LENGTHS):]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
