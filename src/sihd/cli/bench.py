"""Benchmark every differentiator against the ones users would pick instead.

    sihd bench [--quick] [--out DIR] [--force] [--quiet] [--docs FILE] [--servo-dir DIR]
    sihd bench --suite pynumdiff [--quick] [--problems P,...] [--dts DT,...] [--sigmas S,...]
               [--seeds 0-4] [--methods M,...] [--budget {bounded,pynumdiff,quick}] [--out DIR] [--force]
               [--quiet] [--docs FILE]

Runs :mod:`sihd.experiments.bench` (the quick or the full grid), or with
``--suite pynumdiff`` :mod:`sihd.experiments.suite` (sihd against PyNumDiff
on PyNumDiff's test problems), and writes its outputs as the directory DIR,
built beside it and renamed at the end; ``--force`` replaces the output of
an earlier run of the same suite only. ``--docs FILE`` also writes the docs
page, a file outside DIR, atomically (replaced only with ``--force``).
"""

from __future__ import annotations

import argparse

from ..errors import InputError
from ..signals import servo


#: the output directory of each suite when --out is not given
_DEFAULT_OUT = {"default": "bench_results", "pynumdiff": "bench_pynumdiff"}
#: the options of --suite pynumdiff only
_SUITE_OPTIONS = ("problems", "dts", "sigmas", "seeds", "methods", "budget")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--suite", choices=("default", "pynumdiff"), default="default",
                        help="default: every differentiator on simulated and servo signals; pynumdiff: sihd "
                             "against PyNumDiff's Kalman filter and smoothers on PyNumDiff's test problems")
    parser.add_argument("--quick", action="store_true",
                        help="reduced grid (default suite: under 2 minutes; pynumdiff: two problems, one record)")
    parser.add_argument("--out", default=None,
                        help="output directory (default: bench_results; with --suite pynumdiff: bench_pynumdiff)")
    parser.add_argument("--docs", default=None, metavar="FILE",
                        help="also write the docs page (e.g. docs/benchmarks.md), figures linked from --out")
    parser.add_argument("--force", action="store_true", help="replace existing outputs")
    parser.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    parser.add_argument("--servo-dir", default=None, metavar="DIR",
                        help="folder of the servo recordings (default: $SIHD_SERVO_DIR); "
                             "the servo signals are skipped when neither names a folder holding them")
    g = parser.add_argument_group("--suite pynumdiff")
    g.add_argument("--problems", default=None, metavar="P,...",
                   help="PyNumDiff problems (default: sine,triangle,pop_dyn,linear_autonomous,pi_cruise_control,"
                        "lorenz_x)")
    g.add_argument("--dts", default=None, metavar="DT,...", help="sampling periods in seconds (default: 0.01)")
    g.add_argument("--sigmas", default=None, metavar="S,...", help="noise standard deviations (default: 0.01,0.1,0.5)")
    g.add_argument("--seeds", default=None, metavar="A-B|A,...", help="noise seeds, e.g. 0-4 or 0,3 (default: 0)")
    g.add_argument("--methods", default=None, metavar="M,...",
                   help="methods to run (default: all): zero, sihd_default, sihd2_truth, sihd2_truth_half, "
                        "kalman_tvgamma, kalman_truth, sihd_offline, and <smoother>_tvgamma, <smoother>_truth for "
                        "rtsdiff, savgoldiff, butterdiff, splinediff, tvrdiff")
    g.add_argument("--budget", default=None, choices=("bounded", "pynumdiff", "quick"),
                   help="starts of PyNumDiff's optimizer: bounded (default) every other seed of its search space, "
                        "pynumdiff all of them, quick fewer still")


def _command(args) -> str:
    """The command line recorded in the results and the docs page."""
    suite = "" if args.suite == "default" else f" --suite {args.suite}"
    opts = "".join(f" --{k} {getattr(args, k)}" for k in _SUITE_OPTIONS if getattr(args, k, None) is not None)
    return ("sihd bench" + suite + (" --quick" if args.quick else "") + opts + f" --out {args.out}"
            + (f" --docs {args.docs}" if args.docs else "")
            + (f" --servo-dir {args.servo_dir}" if args.servo_dir is not None else ""))


def _floats(option: str, text: str) -> tuple:
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"--{option} {text!r}: expected numbers separated by commas, e.g. 0.01,0.001") from None
    for v in vals:
        if not (v > 0 and v != float("inf")):
            raise InputError(f"--{option} {text!r}: {v!r} must be a positive finite number")
    return vals


def _seeds(text: str) -> tuple:
    try:
        if "-" in text:
            a, b = (int(v) for v in text.split("-"))
            vals = tuple(range(a, b + 1))
        else:
            vals = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"--seeds {text!r}: expected a range A-B or integers separated by commas") from None
    if not vals or min(vals) < 0:
        raise InputError(f"--seeds {text!r}: give at least one seed, every seed an integer >= 0")
    return vals


def _names(option: str, text: str, allowed) -> tuple:
    """The comma-separated names of ``--option``, each one of ``allowed`` (InputError naming the others)."""
    names = tuple(v.strip() for v in text.split(",") if v.strip())
    bad = [v for v in names if v not in allowed]
    if bad or not names:
        raise InputError(f"--{option} {text!r}: {', '.join(bad) or 'none given'}: choose from {','.join(allowed)}")
    return names


def _suite_config(args):
    """The suite's Config from --quick and the suite's options (InputError naming the option)."""
    from ..experiments.suite import Config
    from ..experiments.suite.config import METHODS, PROBLEMS

    cfg = Config.quick() if args.quick else Config.default()
    if args.problems is not None:
        cfg.problems = _names("problems", args.problems, PROBLEMS)
    if args.methods is not None:
        cfg.methods = _names("methods", args.methods, METHODS)
    if args.dts is not None:
        cfg.dts = _floats("dts", args.dts)
    if args.sigmas is not None:
        cfg.sigmas = _floats("sigmas", args.sigmas)
    if args.seeds is not None:
        cfg.seeds = _seeds(args.seeds)
    if args.budget is not None:
        cfg.budget = args.budget
    if any(getattr(args, k) is not None for k in _SUITE_OPTIONS):
        cfg.label = "custom"
    try:
        return cfg.validate()
    except ValueError as exc:
        raise InputError(str(exc)) from None


def _run_suite(args) -> int:
    from ..experiments import suite
    from ..experiments.suite import peers

    if args.servo_dir is not None:
        raise InputError("--servo-dir: the pynumdiff suite reads no servo recordings")
    cfg = _suite_config(args)
    try:
        peers._pynumdiff()
    except ImportError as exc:
        raise InputError(f"--suite pynumdiff needs PyNumDiff 0.3 (pip install pynumdiff): {exc}") from None
    suite.check_out(args.out, args.force, docs=args.docs)  # fail before the run, not after it
    res = suite.run(cfg, progress=None if not args.quiet else False)
    res["command"] = _command(args)
    suite.write_outputs(res, args.out, force=args.force, docs=args.docs)
    if not args.quiet:
        print(suite.report(res, out=args.out))
    return 0


def run(args) -> int:
    if args.out is None:
        args.out = _DEFAULT_OUT[args.suite]
    if args.suite == "pynumdiff":
        return _run_suite(args)
    given = [k for k in _SUITE_OPTIONS if getattr(args, k, None) is not None]
    if given:
        raise InputError(f"--{given[0]}: an option of --suite pynumdiff only")
    # the benchmark (its search spaces, the tuner) is imported only when the command runs
    from ..experiments.bench import Config, check_out, report, write_outputs
    from ..experiments.bench import run as run_experiment

    cfg = Config.quick() if args.quick else Config.full()
    if args.servo_dir is not None:
        if not servo.servo_available(args.servo_dir):
            raise InputError(f"--servo-dir {args.servo_dir}: does not hold both {servo.IDENT} and "
                             f"{servo.EXPERIMENT}")
        cfg.servo_dir = str(args.servo_dir)
    check_out(args.out, args.force, docs=args.docs)  # fail before the run, not after it
    res = run_experiment(cfg, progress=None if not args.quiet else False)
    res["command"] = _command(args)
    write_outputs(res, args.out, force=args.force, docs=args.docs)
    if not args.quiet:
        print(report(res, out=args.out))
    return 0
