"""The paper's Section VI table, held once: tuned parameters and SSE per period.

Section VI of Michel et al. (CDC 2021) tunes SIHD-1 and SIHD-2 on the RC
circuit at two sampling periods with lambda1 = lambda2 = 1e6 and reports
their parameters and SSE (footnote 2: mean square error of the derivative
over the second half of the record, in (V/s)^2) beside the first-order
Butterworth baseline's; docs/core.md gives the reading of the paper.

:data:`SECTION_VI` is the table as printed, one row per (period, method).
The two views below are derived from it:

- :data:`PAPER`: ``{h: {method: {"sse": float, "params": dict}}}``, the
  form ``sihd reproduce`` puts beside its own results;
- :data:`PAPER_PARAMETERS`: ``(method, h, params)`` tuples of the tuned
  schemes (the Butterworth row has no parameters), SIHD-2 before SIHD-1
  at each period, parameters in alphabetical order.
"""

from __future__ import annotations

__all__ = ["SECTION_VI", "PAPER", "PAPER_PARAMETERS"]

#: (h in s, method, parameters besides lambda1 = lambda2 = 1e6, SSE in (V/s)^2), as printed
SECTION_VI = (
    (2e-4, "butterworth", {}, 2.31e3),
    (2e-4, "sihd1", {"theta1": 0.95, "alpha": 0.64, "mu": 400.0}, 3.4e2),
    (2e-4, "sihd2", {"theta1": 0.98, "theta2": 0.37, "alpha": 0.76, "mu": 0.74}, 2.2e2),
    (2e-3, "butterworth", {}, 1.78e3),
    (2e-3, "sihd1", {"theta1": 0.71, "alpha": 0.77, "mu": 400.0}, 3.9e2),
    (2e-3, "sihd2", {"theta1": 0.75, "theta2": 0.73, "alpha": 0.65, "mu": 99.9}, 3.7e2),
)


def _by_period() -> dict:
    table: dict = {}
    for h, method, params, sse in SECTION_VI:
        table.setdefault(h, {})[method] = {"sse": sse, "params": dict(params)}
    return table


def _tuned_parameters() -> tuple:
    periods = list(dict.fromkeys(h for h, *_ in SECTION_VI))
    rows = {(h, method): params for h, method, params, _ in SECTION_VI}
    return tuple((method, h, dict(sorted(rows[h, method].items())))
                 for h in periods for method in ("sihd2", "sihd1") if (h, method) in rows)


#: the table by period and method: ``PAPER[h][method] = {"sse": ..., "params": {...}}``
PAPER = _by_period()

#: the tuned schemes' parameters as ``(method, h, params)``
PAPER_PARAMETERS = _tuned_parameters()
