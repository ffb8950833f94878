"""Many independent records in one call, optionally on several processes.

:func:`differentiate_many` differentiates a list of records (test-bench logs,
a fleet's telemetry, the files of a directory) that may differ in length.
Each record is differentiated exactly as :func:`sihd.differentiate` would do
it alone, so the results are bit-identical to a loop over the records
whatever the number of processes. (A list of equal-length arrays given to
:func:`sihd.differentiate` is one record of several channels instead: one
differentiator for all of them.)

:func:`process_pool` is the pool of worker processes used here and by
``sihd differentiate --jobs``: processes started with the ``spawn`` method,
each with one numba thread, so that N processes use N cores and no more.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from typing import Iterator, Sequence

import numpy as np

from ._validation import POSITIVE, check_int, check_real
from .methods import make

__all__ = ["differentiate_many", "process_pool"]

#: records sent to a worker process at a time, per worker, at most
_CHUNKS_PER_WORKER = 4


def _one_thread() -> None:
    """Initializer of a worker process: one numba thread (the environment already says so)."""
    os.environ["NUMBA_NUM_THREADS"] = "1"
    try:
        import numba
    except ImportError:  # pragma: no cover - numba is a dependency
        return
    numba.set_num_threads(1)


@contextlib.contextmanager
def process_pool(jobs: int) -> Iterator[ProcessPoolExecutor]:
    """A :class:`~concurrent.futures.ProcessPoolExecutor` of ``jobs`` processes, one numba thread each.

    The processes are started with the ``spawn`` method (a fresh interpreter:
    nothing of the caller's threads or locks is inherited), with
    ``NUMBA_NUM_THREADS=1`` in their environment, so that the tuner's
    population threads and the channel threads of each process use one
    core (:func:`sihd.kernels.thread_count`). As with any
    ``spawn`` pool, a script that calls this at import time must guard its
    main code with ``if __name__ == "__main__":``.

    Parameters
    ----------
    jobs : int
        Number of worker processes, an integer >= 1.

    Yields
    ------
    concurrent.futures.ProcessPoolExecutor
        Shut down (waiting for its tasks) when the block ends.
    """
    jobs = check_int("jobs", jobs, 1)
    # the children copy the environment when they start, before they import
    # numba: the variable is set in this process for the pool's lifetime only
    old = os.environ.get("NUMBA_NUM_THREADS")
    os.environ["NUMBA_NUM_THREADS"] = "1"
    pool = None
    try:
        pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_one_thread)
        yield pool
    except BaseException:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
            pool = None
        raise
    finally:
        if pool is not None:
            pool.shutdown(wait=True)
        if old is None:
            os.environ.pop("NUMBA_NUM_THREADS", None)
        else:
            os.environ["NUMBA_NUM_THREADS"] = old


def _differentiate_chunk(args) -> list:
    """Worker task: differentiate records ``[(index, y, h, t), ...]`` with one method and parameters."""
    method, params, items = args
    out = []
    for i, y, h, t in items:
        out.append(_differentiate_one(i, y, h, t, method, params))
    return out


def _differentiate_one(i, y, h, t, method, params):
    try:
        return make(method, h, **params).process(y, t).x2
    except (ValueError, TypeError) as exc:  # say which record
        kind = TypeError if isinstance(exc, TypeError) else ValueError
        raise kind(f"record {i}: {exc}") from None


def differentiate_many(records: Sequence, h, method: str = "sihd2", *, t: Sequence | None = None, jobs: int = 1,
                       **params) -> list[np.ndarray]:
    """Differentiate independent records, each with a fresh differentiator.

    For each record ``y_i``, the result is
    ``sihd.make(method, h_i, **params).process(y_i, t_i).x2``: the
    derivative estimate x2 of the method (e.g. SIHD-2's equations (10)-(11)
    in docs/core.md), bit for bit what :func:`sihd.differentiate` returns
    for that record alone, whatever ``jobs`` is.

    Parameters
    ----------
    records : sequence of array_like
        Record i has shape (n_i,) or (n_i, m_i) (m_i channels sampled
        together); the lengths may differ. A list or tuple, not a NumPy
        array (a 2-D array is one record of several channels: use
        :func:`sihd.differentiate`).
    h : float or sequence of float
        Sampling period in seconds (> 0), one for every record or one per
        record.
    method : str
        One of :data:`sihd.METHODS` (default ``"sihd2"``).
    t : sequence of array_like or None, optional
        Timestamps in seconds for irregular sampling, one array of shape
        (n_i,) (or None) per record.
    jobs : int
        Worker processes, an integer >= 1. 1 (the default) runs in this
        process; more uses :func:`process_pool` (processes started with
        ``spawn``, one numba thread each: a script calling this with
        ``jobs > 1`` must guard its main code with
        ``if __name__ == "__main__":``).
    **params
        The method's parameters, the same for every record, checked once
        before any record is processed.

    Returns
    -------
    list of numpy.ndarray
        Record i's derivative estimate, float64, shaped like record i, in
        the unit of y per second.

    Raises
    ------
    TypeError, ValueError
        A bad argument (the message names it), or a record the method
        refuses (the message starts with ``record i:``).

    See Also
    --------
    sihd.differentiate : one record (of one or several channels).
    sihd.make : the differentiator for a streaming use.

    Examples
    --------
    >>> import numpy as np, sihd
    >>> out = sihd.differentiate_many([np.array([0.0, 0.1, 0.4]), np.array([1.0, 1.5])], h=0.1)
    >>> [np.round(x, 6).tolist() for x in out]
    [[0.0, 1.0, 3.0], [0.0, 5.0]]
    """
    if isinstance(records, np.ndarray) or not isinstance(records, (list, tuple)):
        raise TypeError(f"records must be a list or tuple of arrays, got {type(records).__name__}; "
                        "a 2-D array is one record of several channels: use sihd.differentiate")
    r = len(records)
    if isinstance(h, (list, tuple, np.ndarray)):
        hs = [check_real(f"h[{i}]", v, POSITIVE) for i, v in enumerate(h)]
        if len(hs) != r:
            raise ValueError(f"h has {len(hs)} values for {r} records: give one period, or one per record")
    else:
        hs = [check_real("h", h, POSITIVE)] * r
    if t is None:
        ts = [None] * r
    else:
        if isinstance(t, np.ndarray) or not isinstance(t, (list, tuple)):
            raise TypeError(f"t must be None or a list of timestamp arrays (one per record), got {type(t).__name__}")
        if len(t) != r:
            raise ValueError(f"t has {len(t)} entries for {r} records: give one timestamp array (or None) per record")
        ts = list(t)
    jobs = check_int("jobs", jobs, 1)
    if r == 0:
        return []
    make(method, hs[0], **params)  # the parameters are checked once, here, not in every worker
    if jobs == 1 or r == 1:
        return [_differentiate_one(i, records[i], hs[i], ts[i], method, params) for i in range(r)]
    items = [(i, records[i], hs[i], ts[i]) for i in range(r)]
    size = max(1, -(-r // (jobs * _CHUNKS_PER_WORKER)))
    chunks = [items[k:k + size] for k in range(0, r, size)]
    out: list = []
    with process_pool(min(jobs, len(chunks))) as pool:
        for part in pool.map(_differentiate_chunk, [(method, params, c) for c in chunks]):
            out.extend(part)
    return out
