"""The numba loops of :mod:`sihd.theory`, as functions of plain floats and arrays.

They validate nothing (the callers in :mod:`sihd.theory` do) and write into
arrays their caller allocated. Neither calls a function of another file, so
numba's cache of this file follows its own source.
"""

import math

import numba as nb


@nb.njit(cache=True, nogil=True)
def iterate_kernel(z0, ha, hb, alpha, eeq, diverged, out):
    """Fill ``out`` with the iterates z_0..z_n of the shifted map (5).

    ``z+ = z + ha - hb*[z + eeq]^alpha`` with ``ha = h*a``, ``hb = h*b`` and
    ``eeq`` the equilibrium e_eq. Once ``|z| > diverged`` (or z is NaN) the
    remaining entries are set to NaN. ``out`` has shape (n + 1,); the return
    value is the count of finite iterates written (``out.shape[0]`` when the
    map did not diverge).
    """
    n = out.shape[0]
    z = z0
    out[0] = z
    for k in range(1, n):
        u = z + eeq
        if u > 0.0:
            p = u**alpha
        elif u < 0.0:
            p = -((-u) ** alpha)
        else:
            p = 0.0
        z = z + ha - hb * p
        if not (abs(z) <= diverged):
            for j in range(k, n):
                out[j] = math.nan
            return k
        out[k] = z
    return n


@nb.njit(cache=True, nogil=True)
def double_integrator_kernel(h, p, x10, x20, x1, x2):
    """Fill ``x1``, ``x2`` with the implicit Euler discretization (13) of the double integrator.

    ``x2[k] = x2[k-1] + h*p[k]``, ``x1[k] = x1[k-1] + h*x2[k]`` from
    ``x1[0] = x10``, ``x2[0] = x20``; ``p``, ``x1`` and ``x2`` have the same
    shape (n,), ``h`` is the sampling period in seconds.
    """
    x1[0] = x10
    x2[0] = x20
    for k in range(1, p.shape[0]):
        x2[k] = x2[k - 1] + h * p[k]
        x1[k] = x1[k - 1] + h * x2[k]
