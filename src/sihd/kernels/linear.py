"""The step of the linear observer that SIHD-2 reduces to inside its sliding domain.

Inside SD, with both projectors unsaturated, SIHD-2 (35)-(37) is exactly the
linear observer below (docs/core.md, the reading of the paper);
:class:`sihd.LinearObserver` runs it on its own, without the thresholds.

Parameter vector ``p = [theta1, theta2]``; constants ``c``::

    c[0] h          sampling period (s)
    c[1] k2         (1 - theta2)/h
    c[2] theta1
"""

import numba as nb

from .paper import paper_move
from .registry import Kernel, register

_JIT = dict(cache=True, nogil=True, inline="always", error_model="numpy")


@nb.njit(cache=True, nogil=True, error_model="numpy")
def linear_consts(code, p, h, c):
    """Fill ``c`` with the constants at period ``h`` (s): ``h``, ``(1 - theta2)/h``, ``theta1``."""
    c[0] = h
    c[1] = (1.0 - p[1]) / h
    c[2] = p[0]


@nb.njit(**_JIT)
def step_linear_observer(c, s, y):
    """``x2 <- x2 + (1-theta2)*e/h``, ``x1 <- y - theta1*e + h*x2_new`` with ``e = y - x1``.

    The same operations, in the same order, as SIHD-2's unsaturated branch
    (:func:`sihd.kernels.paper.step_sihd2`), so the two agree bit for bit
    wherever SIHD-2 stays inside both thresholds.
    """
    x1, x2 = s
    e = y - x1
    nx2 = x2 + c[1] * e
    nx1 = (y - c[2] * e) + c[0] * nx2
    return nx1, nx2


@nb.njit(**_JIT)
def linear_predict(c, s):
    """The state after a missing sample: ``x1 <- x1 + h*x2``, x2 held."""
    x1, x2 = s
    return x1 + c[0] * x2, x2


#: the kernel (:func:`sihd.kernels.register`); its state after a step predicts the next sample,
#: moved to a longer horizon as SIHD-2's is
LINEAR_OBSERVER = register(Kernel(name="linear_observer", step=step_linear_observer, predict=linear_predict,
                                  consts=linear_consts, width=2, nout=2, nconst=3, prior=True, move=paper_move))
