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

Python API: :class:`BenchConfig` (``.quick()``, ``.full()``), :func:`run`,
also named :func:`run_benchmark` (the results, nothing written), and
:func:`write_outputs`. Modules: :mod:`.config`, :mod:`.spaces` (the search
spaces), :mod:`.experiment` (the computation), :mod:`.report` (the text of
the leaderboard and the docs page) and :mod:`.outputs` (the files).
"""

from .config import METHODS, OUTPUT_FILES, SIHD_METHODS, BenchConfig, SignalSpec
from .experiment import _pynumdiff_available  # noqa: F401  (a private helper the tests reach here)
from .experiment import max_lag_for, overall_ranking, run, run_benchmark, score_method, tune_method
from .outputs import check_out, not_previous_run, regenerate_docs, write_outputs
from .report import command_line, docs_markdown, leaderboard_csv, leaderboard_markdown, summary_lines
from .spaces import BASELINE_SPACES, BENCH_SPACES, _space_for, space_for  # noqa: F401  (_space_for: as before)

__all__ = ["METHODS", "BASELINE_SPACES", "BENCH_SPACES", "BenchConfig", "SignalSpec", "run_benchmark", "run",
           "write_outputs", "regenerate_docs", "max_lag_for", "overall_ranking", "tune_method", "score_method",
           "leaderboard_markdown", "leaderboard_csv", "docs_markdown", "command_line", "summary_lines", "check_out",
           "not_previous_run", "OUTPUT_FILES", "SIHD_METHODS"]
