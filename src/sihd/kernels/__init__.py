"""Every numba function of sihd: steps, loops, population scoring, the Savitzky-Golay FIR pair.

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
``registry``           :func:`register`, the table of kernels by name
``loops``              blocks, interleaved channels, candidate populations
``trackers``           the recursive baselines: backward difference, alpha-beta-gamma, zero
``fir``                the FIR pair of the causal Savitzky-Golay filter (a window, not a step)
``theory``             the scalar map (4)-(5) and the double integrator (13)
``python``             the steps as plain Python, for one sample at a time, from checked sources
``cachekey``           the key that ties numba's disk cache to these sources
=====================  =====================================================
"""

import numpy as np

from .registry import KERNELS, Kernel, by_code, register, registered
from . import paper, linear, sihdn, levant, trackers  # noqa: F401  (each registers its kernels)
from .loops import make_kernels
from . import notice  # noqa: F401  (the compile notice: registered on import)
from .python import KernelSource, SourceProblem, Unsupported, capture_source, one_sample_step, python_version
from .sample import BAD_INF, BAD_NAN, BAD_OVERFLOW, BAD_STEP, OK

__all__ = [
    "register", "registered", "Kernel", "KERNELS", "by_code",
    "OK", "BAD_NAN", "BAD_INF", "BAD_OVERFLOW", "BAD_STEP", "compute_consts",
    "make_kernels", "kernels_for", "python_version", "one_sample_step", "Unsupported",
    "SourceProblem", "KernelSource", "capture_source", "sse_population", "sensitivity_population_scores",
]

_LOOPS: dict = {}
_NO_WEIGHTS = np.empty((0, 0))


def kernels_for(kernel: Kernel):
    """The loops of a registered kernel (:func:`make_kernels`), made on first use."""
    got = _LOOPS.get(kernel.code)
    # loops are kept by code; an equal record (a copy of the registered one) reuses them
    if got is None or got.kernel != kernel:
        got = _LOOPS[kernel.code] = make_kernels(registered(kernel))
    return got


def compute_consts(kernel: Kernel, p, h: float, c) -> None:
    """Fill ``c`` with the constants of ``kernel`` for parameters ``p`` at period ``h`` (s)."""
    kernel.consts(kernel.code, p, h, c)


def sse_population(kernel: Kernel, P, sizes, y, ref, h: float, i0: int, *, weights=None, col: int = 1):
    """Score parameter rows ``P`` (npop, p) of ``kernel`` by their SSE (in parallel).

    ``sizes`` is ``(number of constants, state width)`` of the kernel;
    ``y``/``ref`` (n, r) float64 hold r records and their references; each
    record is run from the default initial state and scored over samples
    ``i0..n-1`` on estimate ``col`` (1: the derivative), weighted by
    ``weights`` (n, r) when given. Returns the mean over records, (npop,);
    +inf where the state overflows (:func:`make_kernels`).
    """
    out = np.empty(P.shape[0])
    wt = _NO_WEIGHTS if weights is None else weights
    kernels_for(kernel).population_sse(P, sizes[0], y, ref, wt, float(h), int(i0), int(col), out)
    return out


def sensitivity_population_scores(kernel: Kernel, P, sizes, y, h: float, ks, *, col: int = 1):
    """The 1-ulp sensitivity of parameter rows ``P`` (npop, p) of ``kernel`` (in parallel).

    For each perturbed sample of ``ks`` (int64) and each record of ``y``
    (n, r): column 0 of the result is the largest change of the later
    estimates ``col`` relative to their RMS, column 1 the largest absolute
    change; inf where the state overflows (:func:`make_kernels`).
    """
    out = np.empty((P.shape[0], 2))
    kernels_for(kernel).population_sensitivity(P, sizes[0], y, float(h), ks, int(col), out)
    return out
