"""The zero-phase default's bandwidth chosen for the signal (GCV) or for its derivative.

    python benchmarks/studies/offline_bandwidth.py [--dts 0.01,0.001] [--seeds 0,1,2]

On PyNumDiff's simulated problems (``pynumdiff.utils.simulate``, duration 4 s,
normal noise of standard deviation 0.01 and 0.1), prints for each record the
RMS error of dx/dt (``pynumdiff.utils.evaluate.rmse``, 2.5 % of the samples
left out at each end) of ``sihd.offline.zero_phase_alpha_beta`` with
``criterion="derivative"`` over that with ``criterion="gcv"`` (one pass,
fixed ends: the smoother's defaults otherwise), then per
sampling period the range and the geometric mean of the ratios, with and
without the cruise control at noise 0.01 (whose noise-free signal has steps
that its given derivative does not carry). Needs ``pynumdiff``.
"""

import argparse
import math

from pynumdiff.utils import evaluate, simulate

from sihd import offline

PROBLEMS = ("sine", "triangle", "pop_dyn", "linear_autonomous", "pi_cruise_control", "lorenz_x")
SIGMAS = (0.01, 0.1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dts", default="0.01,0.001")
    ap.add_argument("--seeds", default="0,1,2")
    args = ap.parse_args(argv)
    for dt in (float(v) for v in args.dts.split(",")):
        ratios = {}
        for p in PROBLEMS:
            for sigma in SIGMAS:
                for seed in (int(v) for v in args.seeds.split(",")):
                    x, _, dxt = getattr(simulate, p)(duration=4, dt=dt, noise_type="normal",
                                                     noise_parameters=[0, sigma], random_seed=seed)
                    e = {c: float(evaluate.rmse(dxt, offline.zero_phase_alpha_beta(x, dt, criterion=c)[1],
                                                padding="auto")) for c in ("gcv", "derivative")}
                    r = e["derivative"] / e["gcv"]
                    ratios[(p, sigma, seed)] = r
                    print(f"dt {dt:g} {p:18s} sigma {sigma:<5g} seed {seed}: RMSE gcv {e['gcv']:.4g}, "
                          f"derivative {e['derivative']:.4g}, ratio {r:.3f}")
        for label, keep in (("all", lambda k: True),
                            ("without pi_cruise_control sigma 0.01",
                             lambda k: not (k[0] == "pi_cruise_control" and k[1] == 0.01))):
            rs = [r for k, r in ratios.items() if keep(k)]
            gm = math.exp(sum(math.log(r) for r in rs) / len(rs))
            print(f"dt {dt:g}, {label}: ratio {min(rs):.2f}-{max(rs):.2f}, geometric mean {gm:.2f} "
                  f"({len(rs)} records)")


if __name__ == "__main__":
    main()
