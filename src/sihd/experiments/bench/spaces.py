"""The search spaces of the benchmark, as the method classes declare them.

Each class gives ``search_space`` and, where the benchmark searches
differently, ``bench_space`` (the explicit and implicit Levant-type and
high-gain schemes: mu = 1 and both gains searched on log scales, because the
paper's lambda1 = lambda2 = 1e6 leaves them hopelessly overdamped; SIHD keeps
the paper's space). This module only looks them up.
"""

from __future__ import annotations

from ...methods import REGISTRY
from ...tuning.registry import SPACES, get_space
from .config import METHODS, SIHD_METHODS

__all__ = ["BASELINE_SPACES", "BENCH_SPACES", "space_for"]


def space_for(method: str, h: float):
    """The space searched for ``method`` at period ``h`` (a ``cutoff`` kept below Nyquist)."""
    return get_space(method, h=h, purpose="bench")


#: the benchmark's own spaces, for the methods whose class declares one (``bench_space``)
BENCH_SPACES = {m: REGISTRY[m].bench_space for m in METHODS if REGISTRY[m].bench_space is not None}
#: the default spaces of every benchmarked method but SIHD's
BASELINE_SPACES = {m: SPACES[m] for m in METHODS if m in SPACES and m not in SIHD_METHODS}
