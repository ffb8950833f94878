"""Formatting of the theory report's results: the summary ``sihd theory`` prints.

Every function here takes the results of :func:`~.experiment.run` and
returns text; nothing is computed.
"""

from __future__ import annotations

__all__ = ["summary_lines"]


def summary_lines(res: dict) -> list[str]:
    """The key numbers of a run, one line each: Figs. 2-3 and the slopes of the h sweep."""
    f2, f3 = res["fig2"], res["fig3"]
    lines = [
        f"Fig. 2: limit-cycle amplitude {f2['amplitude']:.6g}, bound (9) {f2['bound9']:.6g}, "
        f"bound (10) {f2['bound10']:.6g}",
        f"Fig. 3: diamonds at z = {f3['z_minus']:.4g}, {f3['z_plus']:.4g}; converges inside: "
        f"{f3['converges_inside']}, diverges outside: {f3['diverges_outside']}",
    ]
    for row in res["theorem2"].values():
        s1 = "n/a" if row["slope_e1"] is None else f"{row['slope_e1']:.2f}"
        s2 = "n/a" if row["slope_e2"] is None else f"{row['slope_e2']:.2f}"
        lines.append(f"{row['label']}: slopes of max|e1|, max|e2| vs h: {s1}, {s2}; "
                     f"status {sorted(set(row['status']))}")
    return lines
