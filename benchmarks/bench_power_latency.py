"""Latency of the signed power on a dependent chain (the saturated projector's cost).

    python benchmarks/bench_power_latency.py [--n 4000000]

Each iteration's input depends on the previous output, as in the differentiator's
recursion, so the figure is the latency of the power (not its throughput). Prints
ns/iteration for pow, exp(a*log), exp2(a*log2) and for the chain with no power.
"""

import argparse
import math
import time

import numba as nb
import numpy as np


@nb.njit(cache=True)
def _pow(y, b):
    x = 0.0
    for v in y:
        x = 0.5 * x + abs(v - x) ** b
    return x


@nb.njit(cache=True)
def _explog(y, b):
    x = 0.0
    for v in y:
        x = 0.5 * x + math.exp(b * math.log(abs(v - x)))
    return x


@nb.njit(cache=True)
def _exp2log2(y, b):
    x = 0.0
    for v in y:
        x = 0.5 * x + np.exp2(b * np.log2(abs(v - x)))
    return x


@nb.njit(cache=True)
def _none(y, b):
    x = 0.0
    for v in y:
        x = 0.5 * x + abs(v - x) * b
    return x


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    y = np.random.default_rng(0).random(args.n) + 2.0
    for name, f in (("pow", _pow), ("exp(a*log)", _explog), ("exp2(a*log2)", _exp2log2), ("no power", _none)):
        f(y[:10], 0.52)
        best = math.inf
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            f(y, 0.52)
            best = min(best, time.perf_counter() - t0)
        print(f"{name:14s} {best / args.n * 1e9:6.1f} ns per dependent iteration")


if __name__ == "__main__":
    main()
