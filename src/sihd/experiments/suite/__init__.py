"""The PyNumDiff suite: sihd against PyNumDiff on PyNumDiff's own test problems.

``sihd bench --suite pynumdiff [--quick] [--problems P,...] [--dts DT,...] [--sigmas S,...] [--seeds 0-4]
[--methods M,...] [--budget {bounded,pynumdiff,quick}] [--out DIR] [--docs FILE] [--force] [--quiet]``

Protocol (also written on the docs page the command writes with ``--docs``):

1. records: ``pynumdiff.utils.simulate.<problem>(duration=4, dt=dt,
   noise_type='normal', noise_parameters=[0, sigma], random_seed=seed)``
   for the problems of :data:`~.config.PROBLEMS`;
2. causal track: sihd without parameters (what ``sihd differentiate``
   runs: :func:`sihd.tuning.default_tuning`, then the method causally) and
   SIHD-2 tuned with the truth (:func:`sihd.tune`, every sample scored, and
   the second half only), against PyNumDiff's Kalman filter (forward, the
   model of ``rtsdiff(order=2)``, :func:`~.peers.kalman_forward`) optimized
   by ``pynumdiff.optimize.optimize`` without and with the truth;
3. offline track: ``sihd.compat.pynumdiff.sihd2`` with its defaults against
   PyNumDiff's smoothers (rtsdiff, savgoldiff, butterdiff, splinediff,
   tvrdiff when cvxpy is installed), each optimized without and with the
   truth;
4. metric: ``pynumdiff.utils.evaluate.rmse`` with padding 0 and ``'auto'``;
   per record the ratios of :data:`~.config.RATIOS`, their geometric means
   over seeds and over all records; the tuning time of every method.

Python API, as for every experiment: :class:`Config` (:meth:`Config.default`
the run of the command, :meth:`Config.quick` the reduced form,
:meth:`Config.full` the whole grid), :func:`run`, :func:`report`,
:func:`check_out`, :func:`write_outputs`, :data:`OUTPUT_FILES`. Modules:
:mod:`.config`, :mod:`.peers` (PyNumDiff's side: problems, the Kalman
peer, the bandlimit, the optimizer), :mod:`.experiment` (the computation),
:mod:`.text` (the CSV files and the docs page), :mod:`.outputs` (the files).
"""

from .config import OUTPUT_FILES, Config
from .experiment import run
from .outputs import check_out, write_outputs
from .text import report

__all__ = ["Config", "run", "report", "check_out", "write_outputs", "OUTPUT_FILES"]
