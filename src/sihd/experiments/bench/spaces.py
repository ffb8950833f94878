"""The search spaces of the benchmark, as the method classes declare them.

Each class gives ``search_space`` and, where the benchmark searches
differently, ``bench_space`` (the explicit and implicit Levant-type and
high-gain schemes: mu = 1 and both gains searched on log scales, because the
paper's lambda1 = lambda2 = 1e6 leaves them hopelessly overdamped; SIHD keeps
the paper's space). This module only looks them up.
"""

from __future__ import annotations

from ...methods import RegistryView
from ...tuning.registry import SPACES, get_space

__all__ = ["BASELINE_SPACES", "BENCH_SPACES", "space_for"]


def space_for(method: str, h: float):
    """The space searched for ``method`` at period ``h`` (a ``cutoff`` kept below Nyquist)."""
    return get_space(method, h=h, purpose="bench")


#: the benchmark's own spaces, for the benchmarked methods whose class declares one (``bench_space``);
#: a live view of the registry
BENCH_SPACES = RegistryView(lambda cls: cls.bench_space, keep=lambda cls: cls.benchmarked and cls.bench_space is not None)
#: the default spaces of every benchmarked method but SIHD's (a live view of the registry and of ``SPACES``)
BASELINE_SPACES = RegistryView(lambda cls: SPACES[cls.method],
                               keep=lambda cls: cls.benchmarked and not cls.semi_implicit_homogeneous
                               and cls.method in SPACES)
