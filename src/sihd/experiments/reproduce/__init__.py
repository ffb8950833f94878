"""Redo the paper's Section VI experiment: RC data, Butterworth, tuned SIHD-1/2, Figs. 4-8 (and beyond it).

``sihd reproduce [--out DIR] [--seed N] [--robust K] [--data FILE] [--quiet] [--force]``

By default the RC circuit and the scope are simulated (:mod:`sihd.signals.rc`)
at the paper's two sampling periods; with ``--data FILE`` a real recording
(columns t, v_c, v_r) replaces the simulation. For each period:

1. the Butterworth baseline (:mod:`sihd.signals.filters`) gives the SSE that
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
   paper's rows (``ReproduceConfig.beyond``, ``restarts_beyond``).

The SSE is the paper's footnote 2 (mean square error over the second half)
against the measured reference ``v_r/(RC)`` (39), as the paper does; with
``--reference true`` the noiseless derivative is used instead (simulation
only).

Python API: :func:`run`, also named :func:`reproduce` (a :class:`ReproduceConfig`
in, the results dict out, nothing written), and :func:`write_outputs` (the
results in, the output directory written). Modules: :mod:`.config`,
:mod:`.experiment` (the computation), :mod:`.report` (the text of
``table.md``, ``report.md`` and the summary) and :mod:`.outputs` (the files).
"""

from .config import (BEYOND, BEYOND_SPACES, DATA_PREFIXES, FIGURES, LABELS, METHODS, OUTPUT_FILES, PAPER,
                     PAPER_RESTARTS, SIMULATION_ONLY, ReproduceConfig, restarts_of)
from .experiment import reproduce, run
from .outputs import check_output_dir, not_previous_run, write_outputs
from .report import _a_reduction, _survival_text  # noqa: F401  (private helpers the tests reach here)
from .report import command_line, report_markdown, summary_text, table_markdown

__all__ = ["ReproduceConfig", "reproduce", "run", "write_outputs", "check_output_dir", "not_previous_run",
           "table_markdown", "report_markdown", "summary_text", "command_line", "PAPER", "OUTPUT_FILES", "FIGURES",
           "METHODS", "LABELS", "SIMULATION_ONLY", "DATA_PREFIXES", "BEYOND", "BEYOND_SPACES", "PAPER_RESTARTS",
           "restarts_of"]
