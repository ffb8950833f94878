"""The kernels' step functions as plain Python, for one sample at a time.

Calling a numba function from Python costs more than the arithmetic of one
step (argument typing and boxing, about a microsecond with array arguments),
so :meth:`sihd.base.Differentiator.step` runs the step's own source as
ordinary Python instead: :func:`python_version` takes a numba dispatcher and
returns a Python function with the same code, whose references to other
kernel functions are resolved to their Python versions too.

The results are the same bits as the compiled loops: both evaluate the same
IEEE-754 operations in the same order (numba compiles without fast-math, so
nothing is reassociated or fused), and the only library calls (``exp2``,
``log2``, ``exp``, ``log``, ``sqrt``, ``hypot``, ``pow`` of :mod:`math`)
are the C library's in both. ``tests/test_kernels.py`` checks it on every
scheme and branch, from random states.
"""

import types

from numba.core.registry import CPUDispatcher

_CACHE: dict = {}


def python_version(fn):
    """The plain-Python function with the source of the numba function ``fn``.

    Globals of ``fn`` that are numba functions are replaced by their Python
    versions (recursively); everything else (constants, :mod:`math`) is
    shared. Only bare names are resolved: kernel functions call each other by
    name, never as ``module.attribute``.
    """
    if not isinstance(fn, CPUDispatcher):
        return fn
    got = _CACHE.get(fn)
    if got is not None:
        return got
    py = fn.py_func
    glb = dict(py.__globals__)
    out = types.FunctionType(py.__code__, glb, py.__name__, py.__defaults__, py.__closure__)
    _CACHE[fn] = out  # before the recursion: a function may call itself
    for name in py.__code__.co_names:
        v = glb.get(name)
        if isinstance(v, CPUDispatcher):
            glb[name] = python_version(v)
    return out
