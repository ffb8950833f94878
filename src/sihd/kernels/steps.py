"""The table of the kernels: for each scheme's code, its step, prediction and constants.

A scheme run by the generic loops of :mod:`sihd.kernels.loops` is named by an
integer code. Its :class:`Kernel` record says:

- ``step(c, s, y) -> s``: one step with a new finite sample ``y``;
- ``predict(c, s) -> s``: one step over a missing sample
  (``nan_policy="predict"``);
- ``consts(code, p, h, c)``: fill the constants ``c`` of the sampling period
  ``h`` from the parameter vector ``p``;
- ``width``: the number of values of the state, a tuple carried in registers,
  ``nout`` the number of estimates (the first ``nout`` values), and ``nconst``
  the number of constants (the steps read them as a tuple);
- ``prior``: whether the state after a step predicts the next sample over one
  period (see :func:`sihd.kernels.loops.make_kernels`), and then ``move(c, s, dh)``:
  that prediction moved to the horizon of a period longer by ``dh`` (s), with
  ``c`` the constants of the new period;
- ``source``: the source of the step (and of the kernel functions it calls),
  captured as the record is made (:func:`sihd.kernels.python.capture_source`):
  the text the one-sample path of ``step()`` is specialized from, checked
  against the code numba compiles.

The loops are compiled for one code at a time, with these functions as their
globals, so that each inlines the one step it runs
(:func:`sihd.kernels.loops.make_kernels`). The same step functions run as
plain Python for :meth:`sihd.base.Differentiator.step`, from ``source``.

Adding a scheme: write its step, prediction and constants in a module of this
package and give it a code and a record in :data:`KERNELS`.
"""

from typing import Callable, NamedTuple

from .python import KernelSource, capture_source

from .levant import N_CONSTS as LEVANT_CONSTS, STEPS as LEVANT_STEPS, code_of as levant_code, levant_consts
from .linear import LINEAR_OBSERVER, linear_consts, linear_predict, step_linear_observer
from .sihdn import N_CONSTS as SIHDN_CONSTS, STEPS as SIHDN_STEPS, code_of as sihdn_code, sihdn_consts
from .paper import (
    EXPLICIT,
    N_CONSTS,
    IMPLICIT_HOMOGENEOUS,
    IMPLICIT_LEVANT,
    SIHD1,
    SIHD2,
    paper_consts,
    paper_move,
    paper_predict,
    step_explicit,
    step_implicit_homogeneous,
    step_implicit_levant,
    step_sihd1,
    step_sihd2,
)


class Kernel(NamedTuple):
    """What the loops need to run one scheme (see the module notes)."""

    step: Callable
    predict: Callable
    consts: Callable
    width: int
    nout: int
    nconst: int
    prior: bool
    move: Callable | None = None
    source: KernelSource | None = None


#: kernel code -> its record
KERNELS = {
    EXPLICIT: Kernel(step_explicit, paper_predict, paper_consts, width=2, nout=2, nconst=N_CONSTS, prior=True, move=paper_move),
    SIHD1: Kernel(step_sihd1, paper_predict, paper_consts, width=2, nout=2, nconst=N_CONSTS, prior=True, move=paper_move),
    SIHD2: Kernel(step_sihd2, paper_predict, paper_consts, width=2, nout=2, nconst=N_CONSTS, prior=True, move=paper_move),
    IMPLICIT_LEVANT: Kernel(step_implicit_levant, paper_predict, paper_consts, width=2, nout=2, nconst=N_CONSTS, prior=False),
    IMPLICIT_HOMOGENEOUS: Kernel(step_implicit_homogeneous, paper_predict, paper_consts, width=2, nout=2, nconst=N_CONSTS, prior=False),
    LINEAR_OBSERVER: Kernel(step_linear_observer, linear_predict, linear_consts, width=2, nout=2, nconst=3, prior=True,
                            move=paper_move),
}
for _n, (_step, _predict) in SIHDN_STEPS.items():  # SIHD-n, one kernel per order
    KERNELS[sihdn_code(_n)] = Kernel(_step, _predict, sihdn_consts, width=_n, nout=_n, nconst=SIHDN_CONSTS, prior=False)
for (_nd, _nf), (_step, _predict, _move) in LEVANT_STEPS.items():  # Levant's, one kernel per order
    KERNELS[levant_code(_nd, _nf)] = Kernel(_step, _predict, levant_consts, width=3 * (_nd + 1 + _nf), nout=_nd + 1,
                                           nconst=LEVANT_CONSTS, prior=True, move=_move)
# the source of each step, captured now that the kernel is defined (the generated steps of SIHD-n
# and Levant's were captured with their text when they were made): step() is specialized from it;
# the prediction's too, which the C export (sihd.kernels.c99) is emitted from with the step
for _code, _spec in KERNELS.items():
    KERNELS[_code] = _spec._replace(source=capture_source(_spec.step))
    capture_source(_spec.predict)
