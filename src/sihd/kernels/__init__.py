"""Every numba function of sihd: steps, loops, population scoring, the window filters, the event sampler.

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
``ored``               the window search of the optimal robust exact differentiator (not a step)
``events``             the send-on-delta sampler's loop
``theory``             the scalar map (4)-(5) and the double integrator (13)
``python``             the steps as plain Python, for one sample at a time, from checked sources
``cachekey``           the key that ties numba's disk cache to these sources
=====================  =====================================================
"""

import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numba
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
    "thread_count", "thread_pool",
]

_LOOPS: dict = {}
_NO_WEIGHTS = np.empty((0, 0))
_POOLS: dict = {}
_POOLS_LOCK = threading.Lock()
#: rows x samples of a population call below which it runs on the calling thread alone
_PARALLEL_MIN_WORK = 100_000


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


def thread_count() -> int:
    """Threads sihd runs its loops on (population scoring, channel groups): numba's thread count, at most the processor count."""
    return max(1, min(int(numba.get_num_threads()), os.cpu_count() or 1))


def thread_pool(name: str) -> ThreadPoolExecutor:
    """The pool of :func:`thread_count` threads called ``name``, made on first use (the loops release the GIL).

    One pool per use, not one shared: the population loops (``"population"``)
    and the channel groups of :mod:`sihd.schemes` (``"channels"``) each have
    their own, so that a tuner running on a thread of one never waits for a
    slot of that same pool. A child of ``fork()`` starts without pools: it
    inherits the pool objects but not their threads, and work submitted
    there would never run.
    """
    with _POOLS_LOCK:
        pool = _POOLS.get(name)
        if pool is None:
            pool = _POOLS[name] = ThreadPoolExecutor(max_workers=thread_count(), thread_name_prefix=f"sihd-{name}")
        return pool


def _forget_pools() -> None:
    global _POOLS_LOCK
    _POOLS.clear()
    _POOLS_LOCK = threading.Lock()


os.register_at_fork(after_in_child=_forget_pools)


def _by_rows(loop, P, out, args) -> None:
    """``loop(P[a:b], *args, out[a:b])`` over slices of the rows, on the population pool.

    The loops are compiled serial (a ``prange`` loop costs seconds more to
    compile, paid on a fresh install's first tuning) and score each row
    independently, so a slice's rows get bit for bit what one call gives
    them. Several slices per thread balance candidates that stop early (a
    diverging state) against those that run to the end.
    """
    npop = P.shape[0]
    nthreads = thread_count()
    if nthreads == 1 or npop * max(1, args[1].size) < _PARALLEL_MIN_WORK:
        loop(P, *args, out)
        return
    edges = np.linspace(0, npop, min(npop, 4 * nthreads) + 1).astype(np.int64)
    jobs = [thread_pool("population").submit(loop, P[a:b], *args, out[a:b]) for a, b in zip(edges[:-1], edges[1:]) if b > a]
    for job in jobs:
        job.result()


def sse_population(kernel: Kernel, P, sizes, y, ref, h: float, i0: int, *, weights=None, col: int = 1):
    """Score parameter rows ``P`` (npop, p) of ``kernel`` by their SSE (on several threads).

    ``sizes`` is ``(number of constants, state width)`` of the kernel;
    ``y``/``ref`` (n, r) float64 hold r records and their references; each
    record is run from the default initial state and scored over samples
    ``i0..n-1`` on estimate ``col`` (1: the derivative), weighted by
    ``weights`` (n, r) when given. Returns the mean over records, (npop,);
    +inf where the state overflows (:func:`make_kernels`).
    """
    P = np.ascontiguousarray(P, dtype=np.float64)
    out = np.empty(P.shape[0])
    wt = _NO_WEIGHTS if weights is None else weights
    _by_rows(kernels_for(kernel).population_sse, P, out, (sizes[0], y, ref, wt, float(h), int(i0), int(col)))
    return out


def sensitivity_population_scores(kernel: Kernel, P, sizes, y, h: float, ks, *, col: int = 1):
    """The 1-ulp sensitivity of parameter rows ``P`` (npop, p) of ``kernel`` (on several threads).

    For each perturbed sample of ``ks`` (int64) and each record of ``y``
    (n, r): column 0 of the result is the largest change of the later
    estimates ``col`` relative to their RMS, column 1 the largest absolute
    change; inf where the state overflows (:func:`make_kernels`).
    """
    P = np.ascontiguousarray(P, dtype=np.float64)
    out = np.empty((P.shape[0], 2))
    _by_rows(kernels_for(kernel).population_sensitivity, P, out, (sizes[0], y, float(h), ks, int(col)))
    return out
