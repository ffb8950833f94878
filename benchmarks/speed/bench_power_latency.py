"""Latency of the signed power on a dependent chain (the saturated projector's cost).

    python benchmarks/speed/bench_power_latency.py [--n 4000000]

Each iteration's input depends on the previous output, as in the differentiator's
recursion, so the figure is the latency of the power (not its throughput). Prints
ns/iteration for pow, exp(a*log), exp2(a*log2) and for the chain with no power.

It also prints the accuracy of the kernels' signed power ``sihd.kernels.power.spow``
against numpy's ``|e|**a`` on 10^5 random points (seed 0, |e| log-uniform in
[1e-6, 1e3], a uniform in [0, 1]): the largest and the mean difference in ulp of
the reference, and the largest over the points where |a*log2|e|| < 4. The
error of exp2(a*log2|e|) grows with |a*log2|e||, the rounding of the product
being magnified by exp2.
"""

import argparse
import math
import time

import numba as nb
import numpy as np

from sihd.kernels.power import spow


@nb.njit(inline="always")
def _p_pow(u, b):
    return u ** b


@nb.njit(inline="always")
def _p_explog(u, b):
    return math.exp(b * math.log(u))


@nb.njit(inline="always")
def _p_exp2log2(u, b):
    return np.exp2(b * np.log2(u))


@nb.njit(inline="always")
def _p_none(u, b):
    return u * b


def _chain(power):
    """A dependent loop x <- x/2 + power(|v - x|, b): each input depends on the previous output."""

    @nb.njit
    def run(y, b):
        x = 0.0
        for v in y:
            x = 0.5 * x + power(abs(v - x), b)
        return x

    return run


CHAINS = (("pow", _chain(_p_pow)), ("exp(a*log)", _chain(_p_explog)),
          ("exp2(a*log2)", _chain(_p_exp2log2)), ("no power", _chain(_p_none)))


@nb.njit(cache=True)
def _spow_all(e, a, out):
    for i in range(e.shape[0]):
        out[i] = spow(e[i], a[i])


def spow_ulps(n=100_000, seed=0):
    """(max ulp, mean ulp, max ulp where |a*log2|e|| < 4) of spow against numpy's power."""
    rng = np.random.default_rng(seed)
    e = 10.0 ** rng.uniform(-6, 3, n) * rng.choice([-1.0, 1.0], n)
    a = rng.uniform(0, 1, n)
    got = np.empty(n)
    _spow_all(e, a, got)
    ref = np.sign(e) * np.abs(e) ** a
    ulp = np.abs(got - ref) / np.spacing(np.abs(ref))
    small = np.abs(a * np.log2(np.abs(e))) < 4
    return float(ulp.max()), float(ulp.mean()), float(ulp[small].max())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    y = np.random.default_rng(0).random(args.n) + 2.0
    for name, f in CHAINS:
        f(y[:10], 0.52)
        best = math.inf
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            f(y, 0.52)
            best = min(best, time.perf_counter() - t0)
        print(f"{name:14s} {best / args.n * 1e9:6.1f} ns per dependent iteration")
    mx, mean, mx_small = spow_ulps()
    print(f"spow vs numpy |e|**a: max {mx:.0f} ulp, mean {mean:.2f} ulp; max {mx_small:.0f} ulp where "
          "|a*log2|e|| < 4")


if __name__ == "__main__":
    main()
