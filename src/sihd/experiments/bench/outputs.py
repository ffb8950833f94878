"""The files of a benchmark run, written as one directory, and the docs page.

:func:`write_outputs` writes the leaderboard, ``results.json`` and the
figures through :func:`sihd.io.output_directory` (the directory is built
beside ``out`` and renamed at the end; a non-empty ``out`` is refused unless
``force``, and ``force`` replaces only an earlier run's output, see
:func:`not_previous_run`); the docs page, a file outside that directory, is
written atomically and never replaced without ``force``.
"""

from __future__ import annotations

import json
import math
import os

from ...errors import InputError
from ...io import (atomic_write_bytes, atomic_write_text, check_docs_page, check_output_directory, files_of_a_run,
                  json_text, output_directory)
from ...plots import bench as plots
from .config import OUTPUT_FILES
from .text import CSV_METRICS, docs_markdown, leaderboard_csv, leaderboard_markdown

__all__ = ["write_outputs", "regenerate_docs", "check_out", "not_previous_run", "COMMAND"]

COMMAND = "sihd bench"
#: top-level keys of every results.json of a run
_KEYS = ("rows", "signals", "config", "date", "version")


def not_previous_run(path: str) -> str:
    """Why the non-empty directory ``path`` is not the output of an earlier ``sihd bench`` run ('' if it is one).

    An earlier run's directory holds only the files of :data:`OUTPUT_FILES`
    (regular files), among them a ``results.json`` with a run's keys.
    """
    return files_of_a_run(path, OUTPUT_FILES, "results.json", _KEYS, "sihd bench")


def check_out(out, force: bool = False, *, docs=None) -> None:
    """Fail before any work if ``out`` (and ``docs``) may not receive a run's outputs.

    ``out`` must be absent or empty, or, with ``force``, hold an earlier
    ``sihd bench`` run's output only (:func:`not_previous_run`); ``docs``, a
    file outside ``out`` in an existing directory, is not replaced without
    ``force``. Raises OutputExistsError or InputError.
    """
    out = os.fspath(out)
    check_output_directory(out, force, not_previous_run=not_previous_run, command=COMMAND)
    if docs:
        check_docs_page(docs, out, force)


def write_outputs(results: dict, out, *, force: bool = False, docs=None) -> list[str]:
    """Write the leaderboard, the results and the figures as the directory ``out``.

    The directory is built beside ``out`` and renamed at the end
    (:func:`sihd.io.output_directory`): ``out`` must be absent or empty, or,
    with ``force``, hold an earlier ``sihd bench`` run's output only
    (OutputExistsError otherwise, before anything is written). With
    ``docs``, the docs page is written there too (a file outside ``out``,
    atomically, replaced only with ``force``), its figure links relative to
    it.

    Parameters
    ----------
    results : dict
        What :func:`~.experiment.run` returned (with its ``"excerpts"``,
        which the figures draw).
    out : str or os.PathLike
        The output directory.
    force : bool
        Replace the output of an earlier run (and the docs page).
    docs : str or os.PathLike, optional
        Also write the docs page (:func:`~.text.docs_markdown`) there.

    Returns
    -------
    list of str
        Paths written: ``out`` joined with each name of :data:`OUTPUT_FILES`,
        then ``docs``.
    """
    res = results
    out = os.fspath(out)
    docs = None if docs is None else os.fspath(docs)
    check_out(out, force, docs=docs)
    written = []
    with output_directory(out, force, not_previous_run=not_previous_run, command=COMMAND) as tmp:
        atomic_write_text(os.path.join(tmp, "leaderboard.csv"), leaderboard_csv(res))
        atomic_write_text(os.path.join(tmp, "leaderboard.md"), leaderboard_markdown(res))
        js = {k: v for k, v in res.items() if k != "excerpts"}
        atomic_write_text(os.path.join(tmp, "results.json"), json_text(js, indent=1))
        written += [os.path.join(out, f) for f in ("leaderboard.csv", "leaderboard.md", "results.json")]
        for name, png in plots.draw_all(res).items():
            atomic_write_bytes(os.path.join(tmp, name), png)
            written.append(os.path.join(out, name))
    if docs:
        rel = os.path.relpath(os.path.abspath(out), os.path.dirname(os.path.abspath(docs)))
        atomic_write_text(docs, docs_markdown(res, rel), force=force)
        written.append(docs)
    return written


def _metrics_from_json(rows: list) -> list:
    """Rows read back from results.json: a metric written as null (not finite) is read as inf."""
    return [{**r, **{k: math.inf for k in CSV_METRICS if k in r and r[k] is None}} for r in rows]


def regenerate_docs(out: str, docs: str, *, force: bool = False, command: str | None = None) -> str:
    """Rewrite the docs page from a finished run's ``results.json`` in ``out``.

    Figures are not redrawn (they are linked from ``out``). A metric that is
    not finite is ``null`` in results.json and is read back as inf (a method
    whose estimate diverged). Returns ``docs``.
    """
    path = os.path.join(out, "results.json")
    try:
        with open(path, encoding="utf-8") as fh:
            res = json.load(fh)
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read the results of a run ({exc})") from None
    res["rows"] = _metrics_from_json(res.get("rows", []))
    if command:
        res["command"] = command
    rel = os.path.relpath(os.path.abspath(out), os.path.dirname(os.path.abspath(docs)))
    atomic_write_text(docs, docs_markdown(res, rel), force=force)
    return docs
