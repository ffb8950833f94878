"""The files of the theory report: eight figures and ``theory.json``.

:func:`write_files` draws and writes them into a directory being built (the
``theory/`` directory of ``sihd reproduce``, too); :func:`write_outputs` does
so through :func:`sihd.io.output_directory` (the output-directory policy of
every command), which :func:`check_out` applies before a run.
"""

from __future__ import annotations

import io
import os

from ...io import atomic_write_bytes, atomic_write_text, check_output_directory, files_of_a_run, json_text, output_directory
from ...plots import theory as P
from .config import FIGURES, ORDER_FIGURES, OUTPUT_FILES

__all__ = ["write_files", "write_outputs", "check_out", "not_previous_run", "COMMAND"]

COMMAND = "sihd theory"
#: top-level keys of every theory.json
_KEYS = ("fig1", "fig2", "fig3", "theorem2", "theta", "config")


def not_previous_run(path: str) -> str:
    """Why the non-empty directory ``path`` is not the output of an earlier ``sihd theory`` run ('' if it is one).

    An earlier run's directory holds only the files of :data:`OUTPUT_FILES`
    (regular files), among them a ``theory.json`` with the results' keys.
    """
    return files_of_a_run(path, OUTPUT_FILES, "theory.json", _KEYS, "sihd theory")


def write_files(results: dict, directory) -> dict:
    """Draw the figures and write ``theory.json`` into the existing ``directory``.

    ``directory`` is one being built (a new, empty directory): the files are
    written without the checks of the output-directory policy.

    Returns
    -------
    dict
        Output name -> path written.
    """
    directory = os.fspath(directory)
    paths = {name: os.path.join(directory, name) for name in OUTPUT_FILES}
    drawers = {"fig1.png": P.fig1, "fig2.png": P.fig2, "fig3.png": P.fig3,
               "theorem_vs_h.png": P.fig_theorem_vs_h, "theorem_vs_theta.png": P.fig_theorem_vs_theta,
               "in_domain_map.png": P.fig_in_domain_map, "accuracy.png": P.fig_accuracy,
               "filtering.png": P.fig_filtering}
    dpi = results["config"]["dpi"]
    for name, draw in drawers.items():
        buf = io.BytesIO()
        draw(results, buf, dpi=dpi)
        atomic_write_bytes(paths[name], buf.getvalue())
    body = {k: v for k, v in results.items() if k != "series"}
    body["figures"] = {name: name for name in FIGURES + ORDER_FIGURES}
    atomic_write_text(paths["theory.json"], json_text(body, indent=1))
    return paths


def check_out(out, force: bool = False) -> None:
    """Fail before any work if ``out`` may not receive a run's outputs (:func:`sihd.io.check_output_directory`).

    ``out`` must be absent or empty, or, with ``force``, hold an earlier
    ``sihd theory`` run's output only (:func:`not_previous_run`); raises
    OutputExistsError otherwise.
    """
    check_output_directory(os.fspath(out), force, not_previous_run=not_previous_run, command=COMMAND)


def write_outputs(results: dict, out, *, force: bool = False) -> list[str]:
    """Write the figures and theory.json as the directory ``out``, atomically.

    The directory is built beside ``out`` and renamed at the end
    (:func:`sihd.io.output_directory`): ``out`` must be absent or empty,
    or, with ``force``, hold an earlier ``sihd theory`` run's output only.

    Parameters
    ----------
    results : dict
        What :func:`~.experiment.run` returned (with its ``"series"``).
    out : str or os.PathLike
        The output directory.
    force : bool
        Replace the output of an earlier run.

    Returns
    -------
    list of str
        Paths of the files written: ``out`` joined with each name of
        :data:`OUTPUT_FILES`.
    """
    out = os.fspath(out)
    with output_directory(out, force, not_previous_run=not_previous_run, command=COMMAND) as tmp:
        names = list(write_files(results, tmp))
    return [os.path.join(out, name) for name in names]

