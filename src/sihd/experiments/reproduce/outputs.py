"""The files of a Section VI run, written as one directory.

:func:`write_outputs` writes ``results.json``, the data files, ``table.md``,
``report.md``, the figures and (when the run computed them) the theory
figures under ``theory/``, through :func:`sihd.io.output_directory`: the
directory is built beside ``out`` and renamed at the end, a non-empty ``out``
is refused unless ``force``, and ``force`` replaces only an earlier run's
output (:func:`not_previous_run`). :func:`check_out` applies the same policy
before a run, so that a refused directory costs no computation.
"""

from __future__ import annotations

import json
import os

import numpy as np

from ...io import atomic_write_text, check_output_directory, json_text, output_directory, write_table
from ...plots import reproduce as plots
from ..theory.config import OUTPUT_FILES as THEORY_FILES
from ..theory.outputs import write_files as write_theory_files
from .config import DATA_PREFIXES, MARKER, OUTPUT_FILES, h_name
from .text import report_markdown, table_markdown

__all__ = ["write_outputs", "check_out", "not_previous_run", "COMMAND"]

COMMAND = "sihd reproduce"
#: keys of the results that results.json leaves out (arrays for the figures, the theory report's own results)
_NOT_IN_JSON = ("series", "theory")


def _records_table(t: np.ndarray, y: np.ndarray, ref: np.ndarray) -> dict[str, np.ndarray]:
    """Columns ``t, v_c_0..v_c_{K-1}, reference_0..reference_{K-1}`` of K records (n, K)."""
    cols = {"t": t}
    cols.update({f"v_c_{i}": y[:, i] for i in range(y.shape[1])})
    cols.update({f"reference_{i}": ref[:, i] for i in range(ref.shape[1])})
    return cols


def _data_file_name(n: str) -> bool:
    """``data_h<h>.csv``, ``train_h<h>.csv`` or ``heldout_h<h>.csv`` with ``<h>`` a
    number, as :func:`write_outputs` names them."""
    for prefix in DATA_PREFIXES:
        if n.startswith(prefix) and n.endswith(".csv"):
            try:
                return float(n[len(prefix):-len(".csv")]) > 0.0
            except ValueError:
                return False
    return False


def not_previous_run(out: str) -> str:
    """Why the non-empty directory ``out`` is not the output of an earlier run ('' if it is one).

    An earlier run's directory holds only what a run writes (regular files;
    under ``theory/`` only the theory report's files) and a ``results.json``
    whose ``program`` is ``sihd reproduce``.
    """
    for n in sorted(os.listdir(out)):
        p = os.path.join(out, n)
        if n == "theory" and os.path.isdir(p) and not os.path.islink(p):
            extra = [m for m in sorted(os.listdir(p)) if m not in THEORY_FILES or not os.path.isfile(os.path.join(p, m))]
            if extra:
                return f"it holds theory/{extra[0]}, which no run writes"
        elif not ((n in OUTPUT_FILES or _data_file_name(n)) and os.path.isfile(p) and not os.path.islink(p)):
            return f"it holds {n!r}, which no run writes"
    try:
        with open(os.path.join(out, "results.json"), encoding="utf-8") as fh:
            program = json.load(fh).get("program", "")
    except (OSError, ValueError, AttributeError):
        return "it has no results.json written by sihd reproduce"
    if not str(program).startswith(MARKER):
        return "its results.json was not written by sihd reproduce"
    return ""


def check_out(out, force: bool = False) -> None:
    """Refuse ``out`` unless it is absent, empty, or (with ``force``) an earlier run's output.

    :func:`sihd.io.check_output_directory` with :func:`not_previous_run`:
    ``force`` replaces only a directory that holds nothing but what a run
    writes, with a ``results.json`` of ``sihd reproduce``; a directory of
    other files is never deleted. The current directory (or one that
    contains it) and a symbolic link are refused even when empty: the
    output directory is replaced by a rename. Raises OutputExistsError.
    """
    check_output_directory(os.fspath(out), force, not_previous_run=not_previous_run, command=COMMAND)


def write_outputs(results: dict, out, *, force: bool = False) -> list[str]:
    """Write every output of a run into directory ``out``, atomically.

    When ``results`` holds the theory results (a run with ``theory=True``,
    as ``sihd reproduce`` does unless ``--no-theory``), the figures of
    ``sihd theory --quick`` are added under ``theory/`` and in a section of
    ``report.md``; nothing is computed here.

    Everything is built in a temporary directory beside ``out`` and renamed
    to ``out`` at the end (:func:`sihd.io.output_directory`); an interruption
    leaves nothing under ``out`` (an existing ``out`` replaced with ``force``
    is kept until the rename).

    Parameters
    ----------
    results : dict
        What :func:`~.experiment.run` returned (with its ``"series"``: the
        figures and data files are drawn from them).
    out : str or os.PathLike
        The output directory: absent or empty, or with ``force`` an earlier
        run's output (:func:`check_out`).
    force : bool
        Replace the output of an earlier run.

    Returns
    -------
    list of str
        Paths of the files written (``out`` joined with :data:`OUTPUT_FILES`,
        the data files of each period and the theory files).
    """
    out = os.fspath(out)
    th = results.get("theory")
    with output_directory(out, force, not_previous_run=not_previous_run, command=COMMAND) as tmp:
        files = []
        js = {k: v for k, v in results.items() if k not in _NOT_IN_JSON}
        atomic_write_text(os.path.join(tmp, "results.json"), json_text(js, indent=2))
        files.append("results.json")
        for s in results.get("series", []):
            name = f"data_h{h_name(s['h'])}.csv"
            write_table(os.path.join(tmp, name), {"t": s["t"], "v_c": s["v_c"], "reference": s["reference"]})
            files.append(name)
            for role in ("train", "heldout"):
                if role not in s:
                    continue
                name = f"{role}_h{h_name(s['h'])}.csv"
                write_table(os.path.join(tmp, name), _records_table(*s[role]))
                files.append(name)
        if th is not None:
            os.mkdir(os.path.join(tmp, "theory"))
            files += [f"theory/{name}" for name in write_theory_files(th, os.path.join(tmp, "theory"))]
        for name, text in (("table.md", table_markdown(results)), ("report.md", report_markdown(results, th))):
            atomic_write_text(os.path.join(tmp, name), text)
            files.append(name)
        files += plots.draw_all(results, tmp)
    return [os.path.join(out, *name.split("/")) for name in files]
