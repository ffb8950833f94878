"""The signed power ``[e]^a = |e|^a sign(e)`` of the homogeneous corrections.

Written with the functions of :mod:`math` only, so that the same source runs
compiled by numba and as plain Python (:mod:`sihd.kernels.python`): both call
the C library's ``exp2`` and ``log2`` and give the same bits.
"""

import math

import numba as nb


@nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def spow(e, a):
    """Signed power ``[e]^a = |e|^a * sign(e)``, ``a >= 0``; exactly 0 at ``e = 0``.

    Computed as ``copysign(exp2(a*log2|e|), e)``: no branch on the sign of e
    (it is random on noisy input, and a mispredicted branch costs more than
    the arithmetic), and exp2/log2 have a shorter latency than exp/log or pow
    (this evaluation is on the recursion's critical path). The relative error
    grows with ``|a*log2|e||``: 4 ulp at most while it is below 4, 19 ulp over
    ``|e|`` in [1e-6, 1e3] (``python benchmarks/speed/bench_power_latency.py``).
    The test ``e != 0`` keeps ``0 * log(0)`` from ever being formed (for
    ``e = -0.0`` too). One expression, so that :mod:`sihd.kernels.python`
    can inline it into the plain-Python steps.
    """
    return math.copysign(math.exp2(a * math.log2(abs(e))), e) if e != 0.0 else 0.0
