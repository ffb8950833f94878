"""The files of a suite run, written as one directory, and the docs page.

:func:`write_outputs` writes ``leaderboard.csv``, ``ratios.csv`` and
``results.json`` through :func:`sihd.io.output_directory` (built beside
``out`` and renamed at the end; a non-empty ``out`` is refused unless
``force``, and ``force`` replaces only an earlier suite run's output); the
docs page, a file outside that directory, is written atomically and never
replaced without ``force``.
"""

from __future__ import annotations

import os

from ...io import atomic_write_text, check_docs_page, check_output_directory, files_of_a_run, json_text, \
    output_directory
from .config import OUTPUT_FILES
from .text import docs_markdown, leaderboard_csv, ratios_csv

__all__ = ["write_outputs", "check_out", "not_previous_run", "COMMAND"]

COMMAND = "sihd bench --suite pynumdiff"
#: top-level keys of every results.json of a suite run
_KEYS = ("rows", "ratios", "summary", "records", "config", "versions", "date")


def not_previous_run(path: str) -> str:
    """Why the non-empty directory ``path`` is not the output of an earlier suite run ('' if it is one)."""
    return files_of_a_run(path, OUTPUT_FILES, "results.json", _KEYS, COMMAND)


def check_out(out, force: bool = False, *, docs=None) -> None:
    """Fail before any work if ``out`` (and ``docs``) may not receive a run's outputs.

    ``out`` must be absent or empty, or, with ``force``, hold an earlier
    suite run's output only; ``docs``, a file outside ``out`` in an existing
    directory, is not replaced without ``force``. Raises OutputExistsError or
    InputError.
    """
    out = os.fspath(out)
    check_output_directory(out, force, not_previous_run=not_previous_run, command=COMMAND)
    if docs:
        check_docs_page(docs, out, force)


def write_outputs(results: dict, out, *, force: bool = False, docs=None) -> list[str]:
    """Write ``leaderboard.csv``, ``ratios.csv`` and ``results.json`` as the directory ``out``.

    Parameters
    ----------
    results : dict
        What :func:`~.experiment.run` returned (with ``command`` when a command ran it).
    out : str or os.PathLike
        The output directory (see :func:`check_out`).
    force : bool
        Replace the output of an earlier suite run (and the docs page).
    docs : str or os.PathLike, optional
        Also write the docs page (:func:`~.text.docs_markdown`) there.

    Returns
    -------
    list of str
        Paths written: ``out`` joined with each name of :data:`~.config.OUTPUT_FILES`, then ``docs``.
    """
    out = os.fspath(out)
    docs = None if docs is None else os.fspath(docs)
    check_out(out, force, docs=docs)
    with output_directory(out, force, not_previous_run=not_previous_run, command=COMMAND) as tmp:
        atomic_write_text(os.path.join(tmp, "leaderboard.csv"), leaderboard_csv(results))
        atomic_write_text(os.path.join(tmp, "ratios.csv"), ratios_csv(results))
        atomic_write_text(os.path.join(tmp, "results.json"), json_text(results, indent=1))
    written = [os.path.join(out, f) for f in OUTPUT_FILES]
    if docs:
        atomic_write_text(docs, docs_markdown(results), force=force)
        written.append(docs)
    return written
