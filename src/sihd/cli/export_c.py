"""Write a dependency-free C99 step function with the parameters baked in.

    sihd export-c --method M --params FILE [--float|--double] [--band DELTA] [--timestamps] -o DIR
        [--name PREFIX] [--force]

Writes ``DIR/PREFIX.h`` and ``DIR/PREFIX.c`` (PREFIX defaults to
``sihd_<method>``): a state struct, ``PREFIX_init``, ``PREFIX_init_at`` and
``PREFIX_step``, with the semantics of ``step()`` (see :mod:`sihd.export_c`);
with ``--timestamps``, ``PREFIX_step_at(s, y, t)`` instead, each step over
the time since the previous sample, as ``process(y, t)``.
The parameter file must give ``h`` (or pass ``--h``). DIR is created when
it is missing and its parent directory exists (a missing parent is an error,
as for the other commands' outputs); files already in DIR are replaced only
with ``--force``.
"""

from __future__ import annotations

import argparse
import os
import sys

from ..errors import InputError, OutputExistsError
from ..export_c import EXPORTABLE, write_c
from ..methods import make
from ._common import resolve_method


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--method", "-m", metavar="M", help="method name (default: the params file's)")
    parser.add_argument("--params", metavar="FILE", help="TOML parameter file (as written by 'sihd tune')")
    parser.add_argument("--param", "-p", action="append", default=[], metavar="K=V",
                        help="a parameter, overriding the file's (repeatable)")
    parser.add_argument("--h", type=float, metavar="H", help="sampling period in seconds (overrides the file's)")
    parser.add_argument("--band", type=float, default=None, metavar="DELTA",
                        help="a missing sample is one a send-on-delta sensor did not send: the signal stayed "
                             "within DELTA of the last value sent (the kernel schemes' band=)")
    parser.add_argument("--timestamps", action="store_true",
                        help="each sample comes with its time: PREFIX_step_at(s, y, t) steps over the time since "
                             "the previous sample (the constants of each period computed in C), as process(y, t) "
                             "does; for the methods that take timestamps")
    prec = parser.add_mutually_exclusive_group()
    prec.add_argument("--double", dest="single", action="store_false", help="double arithmetic (default)")
    prec.add_argument("--float", dest="single", action="store_true", help="float (single precision) arithmetic")
    parser.set_defaults(single=False)
    parser.add_argument("--output", "-o", required=True, metavar="DIR", help="directory for the .h/.c pair")
    parser.add_argument("--name", metavar="PREFIX", help="C identifier prefix and file name (default sihd_<method>)")
    parser.add_argument("--force", "-f", action="store_true", help="replace existing files")
    parser.add_argument("--quiet", "-q", action="store_true", help="print nothing but errors")


def run(args) -> int:
    if not args.params and not args.method:
        raise InputError("give --params FILE (and/or --method M)")
    method, params = resolve_method(args)
    if method not in EXPORTABLE:
        raise InputError(f"method {method!r} cannot be exported to C; exportable: {sorted(EXPORTABLE)}")
    h = args.h if args.h is not None else params.get("h")
    if h is None:
        raise InputError("the sampling period is unknown: put h in the --params file or pass --h")
    params.pop("h", None)
    _check_directory(args.output)
    band = {} if args.band is None else {"nan_policy": "predict", "band": args.band}
    d = make(method, h, **band, **params)
    if args.timestamps and not d.supports_irregular:
        raise InputError(f"--timestamps: method {method!r} needs regular sampling; export it without --timestamps")
    hpath, cpath = write_c(d, args.output, prefix=args.name, single=args.single, force=args.force,
                           comment=f"parameters from {args.params}" if args.params else "",
                           timestamps=args.timestamps)
    if not args.quiet:
        print(f"sihd export-c: {d!r} ({'float' if args.single else 'double'}) -> {hpath}, {cpath}", file=sys.stderr)
    return 0


def _check_directory(out) -> None:
    """The policy of every output of the command line: an existing directory, or a new one whose parent exists."""
    if not str(out).strip():
        raise InputError("-o: give the path of the output directory, not an empty string")
    if os.path.lexists(out) and not os.path.isdir(out):
        raise OutputExistsError(f"{out}: exists and is not a directory")
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(out) and not os.path.isdir(parent):
        raise InputError(f"{out}: the parent directory {parent} does not exist")
