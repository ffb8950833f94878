"""Redo the paper's Section VI experiment: RC data, Butterworth, tuned SIHD-1/2, Figs. 4-8; and beyond it.

    sihd reproduce [--out DIR] [--seed N] [--robust K] [--data FILE] [--quiet] [--force] [--no-theory] ...

Runs :mod:`sihd.experiments.reproduce` (the paper's rows, then SIHD-3, SIHD-4
and the alpha-beta-gamma tracker beyond the paper; and, unless ``--no-theory``,
the quick theory report) and writes its results, data files, table, report and
figures as the directory DIR, built beside it and renamed at the end;
``--force`` replaces the output of an earlier ``sihd reproduce`` run only.
"""

from __future__ import annotations

import argparse
import sys

# at module level: this module is imported only for `sihd reproduce`, whose --help shows the config's defaults
from ..experiments.reproduce import Config, check_out, report, write_outputs
from ..experiments.reproduce import run as run_experiment
from ..experiments.reproduce.config import OPTIONS, SIMULATION_ONLY, simulation_only_error
from ._common import isatty


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sihd reproduce``.

    The options of :data:`SIMULATION_ONLY` and ``--decimate`` have no
    argparse default (``SUPPRESS``), so :func:`config_from_args` can refuse
    them when they do not apply even when given at their default value.
    """
    d = Config()
    S = argparse.SUPPRESS
    parser.add_argument("--out", default="sihd-reproduce", metavar="DIR",
                        help="output directory (default ./sihd-reproduce/)")
    parser.add_argument("--force", action="store_true",
                        help="replace the output directory of an earlier run (never a directory of other files)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    parser.add_argument("--seed", type=int, default=d.seed, help="seed of the noise and of the optimizer (default 0)")
    parser.add_argument("--robust", type=int, default=S, metavar="K",
                        help=f"noise realizations robust_params are tuned on (simulation only; default {d.robust})")
    parser.add_argument("--heldout", type=int, default=S, metavar="M",
                        help=f"fresh realizations robust_params are scored on (simulation only; default {d.heldout})")
    parser.add_argument("--data", metavar="FILE", help="real recording (CSV or .npz with columns t, v_c, v_r)")
    parser.add_argument("--decimate", type=int, default=S, metavar="Q",
                        help=f"with --data: also run at Q times the file's period (default {d.decimate}; 1 = off)")
    g = parser.add_argument_group("circuit (simulation and --data)")
    g.add_argument("--R", type=float, default=d.R, help="resistance, ohm (default 100)")
    g.add_argument("--C", type=float, default=d.C, help="capacitance, F (default 1e-4)")
    g = parser.add_argument_group("source and scope (simulation only)")
    g.add_argument("--omega", type=float, default=S, help=f"source frequency, rad/s (default {d.omega:g})")
    g.add_argument("--amplitude", type=float, default=S, help=f"source peak, V (default {d.amplitude:g})")
    g.add_argument("--duration", type=float, default=S, help=f"record length, s (default {d.duration:g})")
    g.add_argument("--h1", type=float, default=S, help=f"first sampling period, s (default {d.h1:g})")
    g.add_argument("--h2", type=float, default=S, help=f"second sampling period, s (default {d.h2:g})")
    g.add_argument("--noise-std", type=float, default=S, help=f"noise std on v_c, V (default {d.noise_std:g})")
    g.add_argument("--noise-std-r", type=float, default=S, help="noise std on v_r, V (default: as v_c)")
    g.add_argument("--bits", type=int, default=S, help="ADC bits (default: no quantization)")
    g.add_argument("--full-scale", type=float, default=S, help="ADC range half-width, V (with --bits)")
    g.add_argument("--hum", type=float, default=S, help="mains hum amplitude, V (default 0)")
    g.add_argument("--hum-frequency", type=float, default=S, help=f"mains frequency, Hz (default {d.hum_frequency:g})")
    g = parser.add_argument_group("protocol")
    g.add_argument("--cutoff", type=float, default=d.cutoff, help="Butterworth cutoff, Hz (default 100)")
    g.add_argument("--reference", choices=("measured", "true"), default=d.reference,
                   help="score against the measured v_r/(RC) (paper, default) or the noiseless derivative")
    g.add_argument("--maxiter", type=int, default=d.maxiter, help=f"optimizer generations (default {d.maxiter})")
    g.add_argument("--popsize", type=int, default=d.popsize,
                   help=f"optimizer population multiplier (default {d.popsize})")
    g.add_argument("--restarts", type=int, default=d.restarts,
                   help=f"independent optimizer runs, best kept (default {d.restarts})")
    g.add_argument("--restarts-beyond", type=int, default=d.restarts_beyond, metavar="K",
                   help="independent optimizer runs of the SIHD-3 and SIHD-4 rows, beyond the paper "
                        f"(default {d.restarts_beyond}; the alpha-beta-gamma row takes --restarts)")
    parser.add_argument("--no-theory", action="store_true",
                        help="leave out the theory figures (sihd theory --quick) from the report")


def config_from_args(args) -> Config:
    """The config of parsed options; options that do not apply are refused even at their default value."""
    d = Config()
    kw = {}
    given = []
    for k, opt in OPTIONS.items():
        attr = opt.replace("-", "_")
        if hasattr(args, attr):
            kw[k] = getattr(args, attr)
            given.append(k)
        else:
            kw[k] = getattr(d, k)
    if args.data is not None:
        extra = [k for k in SIMULATION_ONLY if k in given]
        if extra:
            raise simulation_only_error([f"--{OPTIONS[k]}" for k in extra])
    elif "decimate" in given:
        raise ValueError("--decimate applies with --data only")
    return Config(**kw).validate()


def run(args) -> int:
    """Entry point of ``sihd reproduce``."""
    cfg = config_from_args(args)
    check_out(args.out, args.force)  # fail before the work
    progress = False if args.quiet else None
    res = run_experiment(cfg, progress=progress, theory=not args.no_theory)
    for w in res["warnings"]:
        print(f"sihd reproduce: warning: {w}", file=sys.stderr)
    if not args.quiet and isatty(sys.stderr):
        print("sihd reproduce: drawing the figures and writing the report...", file=sys.stderr, flush=True)
    write_outputs(res, args.out, force=args.force)
    if not args.quiet:
        print(report(res, out=args.out))
    return 0
