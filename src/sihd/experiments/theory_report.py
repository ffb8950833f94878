"""The theory report under its module name: see :mod:`sihd.experiments.theory`.

Python API: :func:`theory_report` (compute, then write), :func:`compute`
(the results, no files), :func:`write_outputs` and :class:`TheoryConfig`.
"""

from .theory import FIGURES, ORDER_FIGURES, OUTPUT_FILES, TheoryConfig, compute, theory_report, write_outputs

__all__ = ["TheoryConfig", "compute", "theory_report", "write_outputs", "FIGURES", "ORDER_FIGURES", "OUTPUT_FILES"]
