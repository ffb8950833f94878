"""Atomic writes: a temporary file renamed in one step, with SIGINT deferred where it must be.

:func:`atomic_open`, :func:`atomic_write_bytes` and :func:`atomic_write_text`
write into a temporary file in the destination directory, flush and
``fsync`` it, then move it under the final name in one step. An existing
file is never replaced unless ``force=True``
(:class:`sihd.errors.OutputExistsError` otherwise). If anything fails,
including ``KeyboardInterrupt``, the temporary file is removed and nothing
appears under the final name. The few statements that must go together
(creating the temporary file and binding it, the rename) run inside
:func:`interrupts_deferred`.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import tempfile
import threading
from typing import Iterator

from ..errors import InputError, OutputExistsError
from ._formats import _STDIO

__all__ = ["interrupts_deferred", "interrupts_recorded", "atomic_open", "atomic_write_bytes", "atomic_write_text",
           "check_new_file"]

#: the SIGINTs received inside :func:`interrupts_recorded` (the handler only appends to it)
_RECORDED: list = []


def _record_interrupt(signum, frame):
    _RECORDED.append(signum)
    raise KeyboardInterrupt


@contextlib.contextmanager
def interrupts_recorded() -> Iterator[list]:
    """Remember every SIGINT of the block, so that an interrupt Python swallowed still stops the output.

    Inside the block SIGINT raises ``KeyboardInterrupt`` as Python's default
    handler does, and is also appended to the list the block receives.
    Python prints and ignores an exception raised inside a finalizer or a
    weakref callback (the import machinery runs one), so an interrupt that
    arrives there would be lost and the run would go on to write its output.
    Within the block such an interrupt is not reported as an unraisable
    exception, and the commit steps of :func:`atomic_open` and
    :func:`sihd.io.output_directory` find it recorded and raise
    ``KeyboardInterrupt`` instead of putting the output in place. It applies
    in the main thread while SIGINT has Python's default handler; elsewhere
    the block runs as is (the list stays empty).
    """
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        yield []
        return
    saved = _RECORDED[:]
    _RECORDED.clear()
    previous_hook = sys.unraisablehook

    def hook(unraisable):
        if not (unraisable.exc_type is KeyboardInterrupt and _RECORDED):
            previous_hook(unraisable)

    signal.signal(signal.SIGINT, _record_interrupt)
    sys.unraisablehook = hook
    try:
        yield _RECORDED
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        sys.unraisablehook = previous_hook
        _RECORDED[:] = saved


def raise_if_interrupted() -> None:
    """Raise ``KeyboardInterrupt`` if :func:`interrupts_recorded` saw a SIGINT (a commit step calls it first)."""
    if _RECORDED:
        raise KeyboardInterrupt


@contextlib.contextmanager
def interrupts_deferred() -> Iterator[None]:
    """Hold SIGINT back for the duration of the block, then deliver it.

    Python raises ``KeyboardInterrupt`` between any two bytecodes, so a
    resource can be created (a temporary file or directory) and the exception
    arrive before the name is bound to a variable that a ``finally`` clause
    cleans up, or a rename pair can be cut in the middle. Inside this block a
    SIGINT is only recorded; the interrupt handler that was in force is called
    when the block ends (``KeyboardInterrupt`` for Python's default handler).
    Keep the block short: an interrupt waits for it. Outside the main thread
    (where Python does not allow changing signal handlers), or when the handler
    in force was not set from Python, the block runs as is.
    """
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGINT) is None:
        yield  # None: a handler set outside Python, which could not be put back
        return
    got = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: got.append(frame))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if got:
            if callable(previous):
                previous(signal.SIGINT, got[0])
            elif previous == signal.SIG_DFL:  # what the process would have done at once
                os.kill(os.getpid(), signal.SIGINT)


@contextlib.contextmanager
def atomic_open(path, mode: str = "w", *, force: bool = False, encoding: str | None = "utf-8",
                newline: str | None = None) -> Iterator:
    """Open ``path`` for writing through a temporary file renamed at the end.

    Parameters
    ----------
    path : str or os.PathLike
        Final name; ``"-"`` writes to standard output directly.
    mode : {"w", "wb"}
        Text or binary.
    force : bool, default False
        Replace an existing ``path``; otherwise
        :class:`~sihd.errors.OutputExistsError` is raised, both before writing
        starts and (if the file appeared meanwhile) at the rename.
    encoding, newline : str, optional
        As for :func:`open` (text mode only).

    Yields
    ------
    file object
        Write the content to it. When the ``with`` block ends normally the
        data are flushed, ``fsync``-ed and moved under ``path``; when it ends
        by an exception (``KeyboardInterrupt`` included) the temporary file is
        deleted and ``path`` is untouched.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode={mode!r} is not allowed: mode must be 'w' or 'wb'")
    binary = mode == "wb"
    if str(path) == _STDIO:
        stream = sys.stdout.buffer if binary else sys.stdout
        yield stream
        stream.flush()
        return
    path = os.fspath(path)
    check_new_file(path, force)
    directory = os.path.dirname(os.path.abspath(path))
    tmp = None
    done = False
    try:
        with interrupts_deferred():  # the temporary file exists only once ``tmp`` and ``fh`` hold it
            fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=directory)
            fh = os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding=encoding, newline=newline)
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        try:
            mask = os.umask(0)
            os.umask(mask)
            os.chmod(tmp, 0o666 & ~mask)
        except OSError:  # pragma: no cover - best effort
            pass
        with interrupts_deferred():  # the output is in place exactly when ``done`` says so
            raise_if_interrupted()
            if force:
                os.replace(tmp, path)
            else:
                _rename_no_clobber(tmp, path)
            done = True
        _fsync_dir(directory)
    finally:
        if not done and tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def _rename_no_clobber(tmp: str, path: str) -> None:
    """Move ``tmp`` to ``path`` failing if ``path`` exists (hard link when possible)."""
    try:
        os.link(tmp, path)
    except FileExistsError:
        raise OutputExistsError(f"{path}: already exists (use --force to replace it)") from None
    except OSError:  # file system without hard links: check, then rename
        if os.path.lexists(path):
            raise OutputExistsError(f"{path}: already exists (use --force to replace it)") from None
        os.replace(tmp, path)
        return
    os.unlink(tmp)


def _fsync_dir(directory: str) -> None:
    try:
        dfd = os.open(directory, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. not permitted
        return
    try:
        os.fsync(dfd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(dfd)


def atomic_write_bytes(path, data: bytes, *, force: bool = False) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_open`)."""
    with atomic_open(path, "wb", force=force) as fh:
        fh.write(data)


def atomic_write_text(path, text: str, *, force: bool = False, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_open`)."""
    with atomic_open(path, "w", force=force, encoding=encoding, newline="") as fh:
        fh.write(text)


def check_new_file(path, force: bool = False) -> None:
    """Refuse to write ``path`` where :func:`atomic_open` would: a directory, an
    existing file without ``force`` (:class:`~sihd.errors.OutputExistsError`), a
    missing parent directory (:class:`~sihd.errors.InputError`)."""
    path = os.fspath(path)
    if os.path.isdir(path):
        raise OutputExistsError(f"{path}: is a directory")
    if not force and os.path.lexists(path):
        raise OutputExistsError(f"{path}: already exists (use --force to replace it)")
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise InputError(f"{path}: the directory {directory} does not exist")
