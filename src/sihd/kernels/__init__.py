"""Every numba function of sihd: steps, loops, population scoring, baselines' loops.

Plain floats and arrays in, status codes and arrays out; no validation and no
allocation per sample. The Python objects of :mod:`sihd.schemes`,
:mod:`sihd.baselines` and :mod:`sihd.theory` validate their inputs and call
these.

=====================  =====================================================
module                 holds
=====================  =====================================================
``sample``             the per-sample classifier (NaN, infinity) and status codes
``power``              the signed power ``[e]^a``
``paper``              the steps of the paper's schemes (14), (15), (17)-(20), (35)-(37)
``linear``             the linear observer SIHD-2 reduces to inside SD
``sihdn``              SIHD-n, the semi-implicit homogeneous differentiator of order n
``levant``             Levant's arbitrary-order differentiator and its filtering version
``steps``              the table of kernels: each code's step, prediction, constants
``loops``              blocks, interleaved channels, candidate populations
``baselines``          backward difference, alpha-beta-gamma, FIR pair, zero
``theory``             the scalar map (4)-(5) and the double integrator (13)
``python``             the steps as plain Python, for one sample at a time, from checked sources
``cachekey``           the key that ties numba's disk cache to these sources
=====================  =====================================================
"""

import numpy as np

from .levant import code_of as levant_code
from .linear import LINEAR_OBSERVER
from .sihdn import SIHDN
from .sihdn import code_of as sihdn_code
from .loops import make_kernels
from .paper import EXPLICIT, IMPLICIT_HOMOGENEOUS, IMPLICIT_LEVANT, N_CONSTS, N_PARAMS, SIHD1, SIHD2
from . import notice  # noqa: F401  (the compile notice: registered on import)
from .python import KernelSource, SourceProblem, Unsupported, capture_source, one_sample_step, python_version
from .sample import BAD_INF, BAD_NAN, BAD_OVERFLOW, BAD_STEP, OK
from .steps import KERNELS, Kernel

__all__ = [
    "EXPLICIT", "SIHD1", "SIHD2", "IMPLICIT_LEVANT", "IMPLICIT_HOMOGENEOUS", "LINEAR_OBSERVER", "SIHDN", "sihdn_code", "levant_code", "N_CONSTS", "N_PARAMS",
    "OK", "BAD_NAN", "BAD_INF", "BAD_OVERFLOW", "BAD_STEP", "KERNELS", "Kernel", "compute_consts",
    "make_kernels", "kernels_for", "python_version", "one_sample_step", "Unsupported",
    "SourceProblem", "KernelSource", "capture_source", "sse_population", "sensitivity_population_scores",
]

_LOOPS: dict = {}
_NO_WEIGHTS = np.empty((0, 0))


def kernels_for(code: int):
    """The loops of kernel ``code`` (:func:`make_kernels`), made on first use."""
    got = _LOOPS.get(code)
    if got is None:
        got = _LOOPS[code] = make_kernels(code)
    return got


def compute_consts(code: int, p, h: float, c) -> None:
    """Fill ``c`` with the constants of kernel ``code`` for parameters ``p`` at period ``h`` (s)."""
    KERNELS[code].consts(code, p, h, c)


def sse_population(code: int, P, sizes, y, ref, h: float, i0: int, *, weights=None, col: int = 1):
    """Score parameter rows ``P`` (npop, p) of kernel ``code`` by their SSE (in parallel).

    ``sizes`` is ``(number of constants, state width)`` of the kernel;
    ``y``/``ref`` (n, r) float64 hold r records and their references; each
    record is run from the default initial state and scored over samples
    ``i0..n-1`` on estimate ``col`` (1: the derivative), weighted by
    ``weights`` (n, r) when given. Returns the mean over records, (npop,);
    +inf where the state overflows (:func:`make_kernels`).
    """
    out = np.empty(P.shape[0])
    wt = _NO_WEIGHTS if weights is None else weights
    kernels_for(code).population_sse(P, sizes[0], y, ref, wt, float(h), int(i0), int(col), out)
    return out


def sensitivity_population_scores(code: int, P, sizes, y, h: float, ks, *, col: int = 1):
    """The 1-ulp sensitivity of parameter rows ``P`` (npop, p) of kernel ``code`` (in parallel).

    For each perturbed sample of ``ks`` (int64) and each record of ``y``
    (n, r): column 0 of the result is the largest change of the later
    estimates ``col`` relative to their RMS, column 1 the largest absolute
    change; inf where the state overflows (:func:`make_kernels`).
    """
    out = np.empty((P.shape[0], 2))
    kernels_for(code).population_sensitivity(P, sizes[0], y, float(h), ks, int(col), out)
    return out
