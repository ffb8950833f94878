"""Search spaces of the benchmark: the baselines' registered spaces and the bench's own for the Levant-type schemes.

Built when the benchmark is imported (``sihd bench`` imports it only when
the command runs).
"""

from __future__ import annotations

from ...tuning import SPACES, Param, SearchSpace, get_space
from .config import METHODS, SIHD_METHODS

__all__ = ["BASELINE_SPACES", "BENCH_SPACES"]


def _baseline_spaces():
    return {m: SPACES[m] for m in METHODS if m in SPACES and m not in SIHD_METHODS}


#: search spaces of the baselines (registered in :data:`sihd.tuning.SPACES`)
BASELINE_SPACES = _baseline_spaces()


def _bench_spaces():
    """Spaces used by the bench for the Levant-type and high-gain schemes.

    :data:`sihd.tuning.SPACES` keeps the paper's lambda1 = lambda2 = 1e6 for
    every scheme, which suits SIHD (its projectors absorb the gains) but
    leaves the explicit and implicit Levant/high-gain differentiators with
    the gain ratio ``lambda1*mu / sqrt(lambda2*mu^2) = 1000`` whatever mu
    (linear case: ``s^2 + 1e6*mu*s + 1e6*mu^2``, damping ratio 500;
    Levant's usual tuning has a ratio of about 1.4): hopelessly overdamped. For a fair comparison the bench fixes
    ``mu = 1`` and searches both effective gains ``lambda1``, ``lambda2`` on
    log scales for those schemes (SIHD keeps the paper's space).
    """
    l1 = Param("lambda1", 1e-1, 1e6, log=True)
    l2 = Param("lambda2", 1e-1, 1e12, log=True)
    alpha = Param("alpha", 0.5 + 1e-9, 1.0 - 1e-9)
    return {
        "explicit_levant": SearchSpace((l1, l2), {"mu": 1.0}),
        "implicit_levant": SearchSpace((l1, l2), {"mu": 1.0}),
        "high_gain": SearchSpace((l1, l2), {"mu": 1.0}),
        "explicit_homogeneous": SearchSpace((Param("alpha", 0.5, 1.0), l1, l2), {"mu": 1.0}),
        "implicit_homogeneous": SearchSpace((alpha, l1, l2), {"mu": 1.0}),
    }


BENCH_SPACES = _bench_spaces()


def _space_for(method: str, h: float):
    """The space searched for ``method`` at period ``h``.

    :data:`BENCH_SPACES` for the Levant-type and high-gain schemes, the
    registered space otherwise (a ``cutoff`` kept below Nyquist).
    """
    return get_space(method, BENCH_SPACES.get(method), h=h)
