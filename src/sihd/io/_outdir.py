"""The output-directory policy of every command that writes a directory of outputs.

A command writes its directory through :func:`output_directory`: the
directory is built beside its final name and renamed in one step; a
non-empty directory is refused unless ``force``, and ``force`` replaces only
the output of an earlier run of the same command
(:func:`check_output_directory`, :func:`files_of_a_run`).
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from typing import Callable, Iterator

from ..errors import InputError, OutputExistsError
from ._atomic import _fsync_dir, check_new_file, interrupts_deferred, raise_if_interrupted

__all__ = ["check_docs_page", "check_output_directory", "files_of_a_run", "output_directory"]


def check_docs_page(docs, out, force: bool = False) -> None:
    """A docs page written beside an output directory: a file outside ``out``, not replaced without ``force``.

    Raises :class:`~sihd.errors.InputError` when ``docs`` is ``out`` or lies
    inside it (the directory is replaced as a whole), and as
    :func:`~sihd.io.check_new_file` otherwise.
    """
    real_out = os.path.realpath(out)
    real_docs = os.path.realpath(docs)
    if real_docs == real_out or real_docs.startswith(real_out.rstrip(os.sep) + os.sep):
        raise InputError(f"--docs {docs}: the docs page must be outside the output directory {out} "
                         "(the directory is replaced as a whole)")
    check_new_file(docs, force)

def check_output_directory(out, force: bool = False, *, not_previous_run: Callable[[str], str], command: str,
                           option: str = "--out") -> None:
    """Refuse ``out`` unless it is absent, empty, or (with ``force``) an earlier run's output.

    The policy of every command that writes a directory (see
    :func:`output_directory`). ``force`` replaces only a directory that holds
    nothing but what an earlier run of the same command wrote:
    ``not_previous_run(out)`` says why a non-empty directory is not one
    (``""`` when it is one), so a directory of other files is never deleted.
    The current directory (or one that contains it) and a symbolic link are
    refused even when empty: the output directory is replaced by a rename.

    Parameters
    ----------
    out : str or os.PathLike
        The output directory; its parent must exist.
    force : bool
        Replace an earlier run's output.
    not_previous_run : callable
        ``f(path) -> str``: why the non-empty directory ``path`` is not the
        output of an earlier run of ``command``; ``""`` if it is.
    command : str
        The command named in the messages (e.g. ``"sihd reproduce"``).
    option : str
        The option named in the messages.

    Raises
    ------
    sihd.errors.OutputExistsError
        ``out`` may not be written or replaced.
    sihd.errors.InputError
        ``out`` is an empty string or its parent directory does not exist.
    """
    out = os.fspath(out)
    if not str(out).strip():
        raise InputError(f"{option}: give the path of the output directory, not an empty string")
    if os.path.islink(out):
        raise OutputExistsError(f"{out}: is a symbolic link; give the directory it points to, or another {option}")
    if os.path.lexists(out) and not os.path.isdir(out):
        raise OutputExistsError(f"{out}: exists and is not a directory")
    if os.path.isdir(out):
        cwd = os.path.realpath(os.getcwd())
        real = os.path.realpath(out)
        if cwd == real or cwd.startswith(real.rstrip(os.sep) + os.sep):
            raise OutputExistsError(f"{out}: is the current directory or contains it; the output directory is "
                                    f"replaced as a whole: choose another {option}")
        if os.listdir(out):
            if not force:
                raise OutputExistsError(f"{out}: already exists and is not empty (the output of an earlier run?); "
                                        "use --force to replace it")
            why = not_previous_run(out)
            if why:
                raise OutputExistsError(f"{out}: --force replaces only the output of an earlier {command} run, "
                                        f"and this directory is not one ({why}); choose another {option}")
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise InputError(f"{out}: the parent directory {parent} does not exist")


def files_of_a_run(path: str, names, results: str, keys, command: str) -> str:
    """Why directory ``path`` is not the output of an earlier run of ``command`` ('' if it is one).

    An earlier run's directory holds only regular files named in ``names``,
    among them ``results`` (a JSON object with every key of ``keys``).
    Commands whose runs write more (subdirectories, files named by a
    pattern) check those themselves.
    """
    for name in sorted(os.listdir(path)):
        p = os.path.join(path, name)
        if name not in names or os.path.islink(p) or not os.path.isfile(p):
            return f"it holds {name!r}, which no run writes"
    try:
        with open(os.path.join(path, results), encoding="utf-8") as fh:
            doc = json.load(fh)
    except (OSError, ValueError):
        return f"it has no {results} written by {command}"
    if not isinstance(doc, dict) or any(k not in doc for k in keys):
        return f"its {results} was not written by {command}"
    return ""


@contextlib.contextmanager
def output_directory(out, force: bool = False, *, not_previous_run: Callable[[str], str], command: str,
                     option: str = "--out") -> Iterator[str]:
    """Build an output directory beside ``out`` and put it in place of ``out`` at the end.

    ``out`` is checked first (:func:`check_output_directory`, same
    arguments). The block receives the path of a new, empty temporary
    directory in the parent of ``out`` and writes every output there. When
    the block ends normally, the files are ``fsync``-ed and the directory is
    renamed to ``out`` (an existing ``out``, empty or an earlier run's output
    replaced with ``force``, is moved aside first and deleted after the
    rename); when it ends by an exception (``KeyboardInterrupt`` included)
    the temporary directory is deleted and ``out`` is untouched. An
    interruption never leaves a temporary directory behind, nor half of the
    swap (both are done with SIGINT deferred, :func:`interrupts_deferred`).

    Yields
    ------
    str
        The temporary directory to write into.
    """
    check_output_directory(out, force, not_previous_run=not_previous_run, command=command, option=option)
    out_abs = os.path.abspath(os.fspath(out))
    parent = os.path.dirname(out_abs)
    tmp = None
    done = False
    try:
        with interrupts_deferred():  # the directory exists only once ``tmp`` names it
            tmp = tempfile.mkdtemp(prefix="." + os.path.basename(out_abs) + ".", suffix=".tmp", dir=parent)
        yield tmp
        for dirpath, _, names in os.walk(tmp):
            for name in names:
                with open(os.path.join(dirpath, name), "rb") as fh:
                    os.fsync(fh.fileno())
        with interrupts_deferred():  # the swap of directories is not cut in the middle
            raise_if_interrupted()
            if os.path.lexists(out_abs):  # still what it was when checked (it may have appeared meanwhile)
                check_output_directory(out_abs, force, not_previous_run=not_previous_run, command=command,
                                       option=option)
            _install_dir(tmp, out_abs)
            done = True
        _fsync_dir(parent)
    finally:
        if not done and tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _install_dir(tmp: str, out: str) -> None:
    """Move the finished directory ``tmp`` to ``out`` (an existing ``out`` is moved aside, then deleted)."""
    os.chmod(tmp, 0o777 & ~_umask())
    if not os.path.isdir(out):
        os.rename(tmp, out)
        return
    old = tempfile.mkdtemp(prefix="." + os.path.basename(out) + ".", suffix=".old", dir=os.path.dirname(out))
    os.rmdir(old)
    os.rename(out, old)
    try:
        os.rename(tmp, out)
    except BaseException:
        os.rename(old, out)
        raise
    shutil.rmtree(old, ignore_errors=True)


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m
