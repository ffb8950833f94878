"""Command line: argument parsing and exit codes only.

Each sub-command lives in its own module, which provides
``add_arguments(parser)`` and ``run(args) -> int``; this file only wires
them. Exit codes: 0 ok, 1 runtime failure, 2 bad arguments or malformed input,
130 interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from .errors import InputError, OutputExistsError

#: sub-command -> (module, one-line help)
COMMANDS = {
    "reproduce": ("sihd.experiments.reproduce", "redo the paper's Section VI experiment (the main job)"),
    "theory": ("sihd.experiments.theory_report", "draw and check Section II and Theorems 1-2"),
    "bench": ("sihd.experiments.bench", "benchmark every differentiator on simulated and real data"),
    "differentiate": ("sihd.tools.differentiate_cmd", "differentiate columns of a CSV/npz/mat file"),
    "tune": ("sihd.tools.tune_cmd", "tune a method's parameters on a file, with or without reference"),
    "export-c": ("sihd.tools.export_c_cmd", "write a dependency-free C99 step function"),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # exit code 2 with a one-line message, no traceback
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = _Parser(prog="sihd", description="Online differentiation of noisy sampled signals.")
    parser.add_argument("--version", action="version", version=f"sihd {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (modname, helptext) in COMMANDS.items():
        try:
            mod = importlib.import_module(modname)
        except ImportError as exc:
            if exc.name and exc.name.startswith(modname.rsplit(".", 1)[0]):
                continue  # command not available in this build
            raise
        p = sub.add_parser(name, help=helptext, description=(mod.__doc__ or helptext).strip().splitlines()[0])
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv=None) -> int:
    try:  # importing the sub-commands takes a while: an interrupt there is not a traceback
        parser = build_parser()
        args = parser.parse_args(argv)
    except KeyboardInterrupt:
        print("sihd: interrupted; no output was written", file=sys.stderr)
        return 130
    if not getattr(args, "_run", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args._run(args) or 0)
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


def _exit_from_module(code: int) -> None:
    """Leave ``python -m sihd.cli`` with *code*, also after an interrupt.

    CPython (seen with 3.11.7) remembers a KeyboardInterrupt that propagated
    out of ``exec`` of a string (numba, dataclasses and namedtuple generate code
    that way) even when ``main`` then caught it, and under ``python -m`` it exits
    by SIGINT (status -2) instead of the 130 that ``sys.exit`` asked for. After an
    interrupt the streams are flushed and the process leaves at once with 130; the
    ``sihd`` console script is not affected (``sys.exit`` from a file exits directly).
    """
    if code == 130:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(130)
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover - run as a subprocess by the tests
    _exit_from_module(main())
