"""Numba kernels: one step function per scheme (:mod:`.steps`) and the loops
that run them over blocks, channels and candidate populations (:mod:`.driver`)."""

from .steps import (
    EXPLICIT,
    IMPLICIT_HOMOGENEOUS,
    IMPLICIT_LEVANT,
    N_CONSTS,
    N_PARAMS,
    SIHD1,
    SIHD2,
    compute_consts,
)
from .driver import BAD_INF, BAD_NAN, BAD_OVERFLOW, KERNELS, OK, make_kernels, predict_once, sse_population

__all__ = [
    "EXPLICIT", "IMPLICIT_HOMOGENEOUS", "IMPLICIT_LEVANT", "N_CONSTS", "N_PARAMS",
    "SIHD1", "SIHD2", "compute_consts", "BAD_INF", "BAD_NAN", "BAD_OVERFLOW", "OK",
    "KERNELS", "make_kernels", "predict_once", "sse_population",
]
