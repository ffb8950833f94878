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
from .driver import (
    BAD_INF,
    BAD_NAN,
    BAD_OVERFLOW,
    OK,
    predict_once,
    run_parallel,
    run_serial,
    sse_population,
    step_once,
)

__all__ = [
    "EXPLICIT", "IMPLICIT_HOMOGENEOUS", "IMPLICIT_LEVANT", "N_CONSTS", "N_PARAMS",
    "SIHD1", "SIHD2", "compute_consts", "BAD_INF", "BAD_NAN", "BAD_OVERFLOW", "OK",
    "predict_once", "run_parallel", "run_serial", "sse_population", "step_once",
]
