"""Benchmark every differentiator against the ones users would pick instead.

``sihd bench [--quick] [--out DIR] [--force] [--quiet] [--docs FILE]``

Protocol (also written in ``docs/benchmarks.md``):

1. every method of :data:`METHODS` (the paper's schemes and the baselines of
   :mod:`sihd.baselines`) is tuned by the same tuner,
   :func:`sihd.tuning.tune` (seeded differential evolution), with the same
   budget (``maxiter`` generations, ``popsize`` candidates per searched
   parameter), minimizing the paper's SSE (mean square error of the
   derivative over the second half) on a **training record**;
2. the tuned parameters are scored on **held-out records** the tuner never
   saw: other noise seeds of the same simulated signal, or, for the servo,
   another recording (tuned on ``identification_tacho``, scored on
   ``experiment3``). Training and held-out scores are both reported;
3. metrics per (signal, method), on the second half of each held-out record
   and averaged over held-out records: RMSE, SSE, normalized RMSE
   (RMSE / RMS of the reference), peak error, effective delay (integer lag
   that best aligns estimate and reference) and the RMSE after removing it,
   noise gain (derivative RMS over input RMS on a noise-only input of the
   signal's noise level, with the tuned parameters) and throughput
   (samples/s of ``process`` on a 20 000-sample record);
4. only causal methods are ranked (all of :data:`METHODS` are causal);
   ``zero`` is the floor to beat. The overall rank orders methods by their
   median normalized RMSE over signals. PyNumDiff's non-causal smoothers
   appear in a separate "offline reference" block when ``pynumdiff`` is
   importable.

Python API, the same for every experiment: :class:`Config` (every input of
a run; :meth:`Config.quick` the reduced grid of ``--quick``,
:meth:`Config.full` the full one), :func:`run` (a config in, the results dict
out, nothing written), :func:`report` (the summary printed at the end of a
run), :func:`check_out` (refuses an output directory before any work),
:func:`write_outputs` (the results in, the output directory and optionally
the docs page written) and :data:`OUTPUT_FILES` (the names of the files a
run writes). Modules: :mod:`.config` (also :data:`~.config.METHODS` and
:class:`~.config.SignalSpec`), :mod:`.spaces` (the search spaces),
:mod:`.experiment` (the computation), :mod:`.text` (the text of the
leaderboard and the docs page) and :mod:`.outputs` (the files, and
:func:`~.outputs.regenerate_docs`).
"""

from .config import OUTPUT_FILES, Config
from .experiment import run
from .outputs import check_out, write_outputs
from .text import report

__all__ = ["Config", "run", "report", "check_out", "write_outputs", "OUTPUT_FILES"]
