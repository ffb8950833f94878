"""Redo the paper's Section VI experiment: RC data, Butterworth, tuned SIHD-1/2, Figs. 4-8 (and beyond it).

``sihd reproduce [--out DIR] [--seed N] [--robust K] [--data FILE] [--quiet] [--force]``

By default the RC circuit and the scope are simulated (:mod:`sihd.signals.rc`)
at the paper's two sampling periods; with ``--data FILE`` a real recording
(columns t, v_c, v_r) replaces the simulation. For each period:

1. the Butterworth baseline (:mod:`.baseline`) gives the SSE that
   normalizes every other (Figs. 7-8);
2. the paper's protocol: SIHD-1 and SIHD-2 are tuned (lambda1 = lambda2 = 1e6
   fixed, theta, alpha, mu searched by :func:`sihd.tuning.tune`) and scored
   on the same record (``params``, ``sse``, ``normalized_sse``);
3. the held-out check: they are tuned again on ``K`` other noise
   realizations of the same circuit (``robust_params``) and scored on
   ``heldout`` fresh ones the tuner never saw (``heldout_normalized_sse``).
   For a real recording, the first half is the training record and the
   second half the held-out one;
4. beyond the paper, the same two protocols for SIHD-3, SIHD-4
   (:class:`sihd.SIHDN`) and the alpha-beta-gamma tracker (``alpha_beta``
   with gamma searched): rows marked ``"beyond_paper": True``, after the
   paper's rows (``Config.beyond``, ``restarts_beyond``).

The SSE is the paper's footnote 2 (mean square error over the second half)
against the measured reference ``v_r/(RC)`` (39), as the paper does; with
``--reference true`` the noiseless derivative is used instead (simulation
only).

Python API, the same for every experiment: :class:`Config` (every input of
a run; :meth:`Config.quick` a small one), :func:`run` (a config in, the
results dict out, nothing written), :func:`report` (the summary printed at
the end of a run), :func:`check_out` (refuses an output directory before any
work), :func:`write_outputs` (the results in, the output directory written)
and :data:`OUTPUT_FILES` (the names of the files every run writes; the data
files ``data_h<h>.csv``, ``train_h<h>.csv`` and ``heldout_h<h>.csv`` of
each period and the ``theory/`` directory come beside them). Modules:
:mod:`.config`, :mod:`.baseline` (the paper's Butterworth baseline),
:mod:`.experiment` (the computation), :mod:`.text` (the text of
``table.md``, ``report.md`` and the summary) and :mod:`.outputs` (the
files).
"""

from .config import OUTPUT_FILES, Config
from .experiment import run
from .outputs import check_out, write_outputs
from .text import report

__all__ = ["Config", "run", "report", "check_out", "write_outputs", "OUTPUT_FILES"]
