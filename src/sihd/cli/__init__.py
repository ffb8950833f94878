"""Command line: argument parsing and exit codes only.

Each sub-command lives in its own module of this package, which provides
``add_arguments(parser)`` and ``run(args) -> int``; this module only wires
them. A sub-command's module is imported only when that command is given,
so ``sihd --help`` and ``sihd differentiate --help`` do not import the
experiments. Exit codes: 0 ok, 1 runtime failure, 2 bad arguments or
malformed input, 130 interrupted, 141 standard output closed by its reader.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import os
import sys
from typing import Iterable

from .. import __version__
from ..errors import InputError, OutputExistsError
from ..io import interrupts_recorded

__all__ = ["main", "build_parser", "COMMANDS"]

#: sub-command -> (module, one-line help)
COMMANDS = {
    "reproduce": ("sihd.cli.reproduce", "redo the paper's Section VI experiment"),
    "theory": ("sihd.cli.theory", "draw and check Section II and Theorems 1-2"),
    "bench": ("sihd.cli.bench", "benchmark every differentiator on simulated and real data"),
    "differentiate": ("sihd.cli.differentiate", "differentiate columns of a CSV, npz, mat or Parquet file"),
    "tune": ("sihd.cli.tune", "tune a method's parameters on a file, with or without reference"),
    "export-c": ("sihd.cli.export_c", "write a dependency-free C99 step function"),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # exit code 2 with a one-line message, no traceback
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")


def _module(command: str):
    return importlib.import_module(COMMANDS[command][0])


def build_parser(commands: Iterable[str] | None = None) -> argparse.ArgumentParser:
    """The ``sihd`` parser.

    Parameters
    ----------
    commands : iterable of str, optional
        The sub-commands whose options are added (their modules are
        imported); the others are listed with their one-line help only.
        Default: every command.
    """
    wanted = set(COMMANDS) if commands is None else set(commands)
    parser = _Parser(prog="sihd", description="Online differentiation of noisy sampled signals.")
    parser.add_argument("--version", action="version", version=f"sihd {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (_, helptext) in COMMANDS.items():
        if name not in wanted:
            sub.add_parser(name, help=helptext)
            continue
        mod = _module(name)
        p = sub.add_parser(name, help=helptext, description=(mod.__doc__ or helptext).strip().splitlines()[0])
        mod.add_arguments(p)
    return parser


def _command_of(argv: list[str]) -> str | None:
    """The sub-command named on the command line (the first word that is not an option), if any."""
    for word in argv:
        if not word.startswith("-"):
            return word if word in COMMANDS else None
    return None


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    command = _command_of(argv)
    try:  # importing a sub-command takes a while: an interrupt there is not a traceback
        parser = build_parser(() if command is None else (command,))
        args = parser.parse_args(argv)
    except KeyboardInterrupt:
        print("sihd: interrupted; no output was written", file=sys.stderr)
        return 130
    if not getattr(args, "command", None):
        parser.print_help(sys.stderr)
        return 2
    with _compile_notices(not getattr(args, "quiet", False)):
        return _run(args)


def _run(args) -> int:
    """Run the parsed sub-command; its failures become one line on stderr and an exit code."""
    try:
        with interrupts_recorded() as seen:
            code = int(_module(args.command).run(args) or 0)
            if seen:  # an interrupt that Python swallowed (in a finalizer) after the last output was put in place
                raise KeyboardInterrupt
        return code
    except (InputError, OutputExistsError) as exc:
        print(f"sihd {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"sihd {args.command}: interrupted; no partial output was left", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of standard output went away (e.g. `| head`): not an error
        try:  # keep the interpreter's final flush of stdout from raising again
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return 141  # 128 + SIGPIPE, what a shell reports for a writer killed by the pipe
    except (ValueError, TypeError) as exc:
        print(f"sihd {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # runtime failure: one line, no traceback
        print(f"sihd {args.command}: failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1


@contextlib.contextmanager
def _compile_notices(show: bool):
    """Print the kernels' compile notices (INFO records of ``sihd.kernels``) on stderr while
    one command runs.

    The logger is restored afterwards, so that a program (or a test) calling :func:`main`
    in-process keeps its own logging set-up and no handler outlives the stream it writes to.
    """
    if not show:
        yield
        return
    log = logging.getLogger("sihd.kernels")
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("sihd: %(message)s"))
    level, propagate = log.level, log.propagate
    log.addHandler(handler)
    log.setLevel(logging.INFO)
    log.propagate = False
    try:
        yield
    finally:
        log.removeHandler(handler)
        log.setLevel(level)
        log.propagate = propagate
