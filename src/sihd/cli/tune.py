"""Tune a method's parameters on a file, with or without a reference derivative.

    sihd tune IN --column NAME (--h H | --time-column T) [--reference COLUMN]
        [--method M] -o params.toml [--plot FILE.png] [--force] [--quiet]

With ``--reference`` the SSE of the derivative estimate against that column
is minimized over the whole record, the start-up transient included
(``--start N`` scores from sample N instead; ``--start`` n//2 is the paper's
second half, footnote 2); without it, the reference-free criterion of
:mod:`sihd.tuning.criteria`, its window chosen from the signal and the samples
around kinks of the signal left out (as ``sihd differentiate`` tunes a file
given without parameters). Without ``--method`` (nor a method in ``--params``)
sihd2, sihd3 and sihd4 are each tuned and the one of least score is written:
with ``--reference`` least SSE against it; without, least reference-free
criterion, the choice ``sihd differentiate`` makes on a file given without
parameters. Several ``--column`` are tuned together as
records of the same signal (one ``--reference`` per column, in the same
order). The result is written as a TOML parameter file (``h`` included) that
``sihd differentiate --params`` and ``sihd export-c --params`` read.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from ..errors import InputError
from ..methods import make
from ..metrics import finite_rms
from ..params_io import START_KEYS, dump_params, load_params
from ..tuning import criteria
from ..tuning import Scoring, get_space, tune
from ..tuning.reference_free import REFERENCE_FREE_METHODS, choose_window, tune_reference_free
from ._common import (add_common, check_output, complete_records, load_signal, parse_kv, resolve_method, sampling_for,
                      write_figure)


_EPILOG = ("without --method (nor a method in --params): sihd2, sihd3 and sihd4 are each tuned and the one of "
           "least score is written: with --reference least SSE against it, without least reference-free "
           "criterion (the choice sihd differentiate makes on a file given without parameters)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common(parser)
    parser.epilog = _EPILOG
    parser.add_argument("--reference", "-r", action="append", default=[], metavar="COLUMN",
                        help="column holding the reference derivative (one per --column)")
    parser.add_argument("--output", "-o", required=True, metavar="FILE.toml", help="parameter file to write")
    parser.add_argument("--plot", metavar="FILE.png", help="draw the signal, the estimate and the reference")
    parser.add_argument("--nan-policy", choices=("raise", "predict"), default="raise",
                        help="NaN samples: error (default), or missing: tuning then uses the rows with every "
                             "column present, gaps filled by interpolation")
    parser.add_argument("--fix", action="append", default=[], metavar="K=V",
                        help="hold a searched parameter fixed, e.g. --fix alpha=0.75 (repeatable)")
    parser.add_argument("--maxiter", type=int, default=None,
                        help="generations of differential evolution (60 with --reference, 40 without)")
    parser.add_argument("--popsize", type=int, default=None,
                        help="population size per searched parameter (16 with --reference, 12 without)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the optimizer (0)")
    parser.add_argument("--start", type=int,
                        help="first scored sample (default: with a reference 0, the whole record, the start-up "
                             "included; n//2 is the paper's protocol, the second half; without a reference n//10)")
    parser.add_argument("--window", type=int, default=None,
                        help="reference-free criterion: future samples per polynomial fit (default: chosen from "
                             "the signal, the window of least estimated proxy noise plus bias, 10 or more)")
    parser.add_argument("--degree", type=int, default=None,
                        help="reference-free criterion: polynomial degree (3)")
    parser.add_argument("--exclude-edges", type=int, default=None, metavar="W",
                        help="with --reference: leave out W samples on each side of every discontinuity of the "
                             "reference (a step beyond 8 robust standard deviations of its steps); the estimate "
                             "must still recover after them as well as the tuning without exclusion (tunes twice)")
    parser.add_argument("--weight-column", default=None, metavar="NAME",
                        help="with --reference: column of per-sample weights >= 0 of the squared error "
                             "(0 leaves a sample out)")
    parser.add_argument("--loss", choices=("sse", "huber"), default="sse",
                        help="with --reference: the SSE (default) or the Huber loss, robust to outliers")
    parser.add_argument("--huber-delta", type=float, default=None, metavar="D",
                        help="Huber threshold in the unit of the reference (default 1.345 robust standard "
                             "deviations of the errors of the SSE optimum)")
    parser.add_argument("--amplitude-robust", action="store_true",
                        help="with --reference: tune on the record scaled by 0.5, 1 and 2 (each error "
                             "normalized), for parameters that hold when the amplitude changes")


def _tuning_h(t, h, label, quiet=False) -> float:
    """The period tuning runs at: ``h``, with a note when the time column is not regular (:func:`sampling_for`)."""
    if t is not None:
        sampling_for(None, t, h, label, quiet=quiet, tuning=True)
    return h


def run(args) -> int:
    methods = _candidates(args)
    method, given = resolve_method(args)
    columns = list(args.column)
    refs = list(args.reference)
    _check_args(args, columns, refs)
    if len(methods) > 1 and refs and args.loss == "huber" and args.huber_delta is None:
        raise InputError("--loss huber without --huber-delta sets each method's threshold from its own errors, so "
                         "the losses of sihd2, sihd3 and sihd4 do not compare: give --method or --huber-delta")
    y, t, h, fixed, table, label = _load(args, methods, given, columns, refs)
    progress = None if not args.quiet else False
    if refs:
        ref = np.column_stack([table[r] for r in refs])
        res, crit_name = _tune_against(args, methods, y, h, ref, fixed, table, label, progress)
    else:
        ref = None
        res, objective = _tune_free(args, methods, y, h, fixed, progress)
        crit_name = "reference-free criterion"
    method = res.method
    est = make(method, h, **res.params).process(y)
    comment = (f"written by sihd tune: {method} on {label} column(s) {', '.join(columns)}\n"
               f"{crit_name} = {res.score!r}; seed {res.seed}, {res.nit} generations, {res.nfev} candidates"
               + (f"\nexcluded {res.excluded} scored samples ({100 * res.excluded_fraction:.3g}%)" if res.excluded else ""))
    dump_params(args.output, method, {"h": h, **res.params}, force=args.force, comment=comment)
    quality = _quality_against(args, res, est, ref) if refs else _quality_free(args, res, y, objective)
    if not args.quiet:
        _report(args, method, h, res, crit_name, quality, bool(refs))
    if args.plot:
        from ..plots.differentiate import tuned_figure  # only for --plot: matplotlib is slow to import

        write_figure(args.plot, args.force, tuned_figure, columns[0], y[:, 0], est.x1[:, 0], est.x2[:, 0],
                     np.arange(y.shape[0]) * h if t is None else t, method, None if ref is None else ref[:, 0])
        if not args.quiet:
            print(f"wrote {args.plot}")
    return 0


def _check_args(args, columns, refs) -> None:
    """The checks of the options that need no data (InputError)."""
    if refs and len(refs) != len(columns):
        raise InputError(f"give one --reference per --column: {len(columns)} column(s), {len(refs)} reference(s)")
    check_output(args.output, args.force)
    if args.plot:
        check_output(args.plot, args.force)
    if refs and (args.window is not None or args.degree is not None):
        raise InputError("--window/--degree set the reference-free criterion; they do not apply with --reference")
    robust_flags = [f for f, v in (("--exclude-edges", args.exclude_edges is not None),
                                   ("--weight-column", args.weight_column is not None),
                                   ("--loss huber", args.loss != "sse"), ("--huber-delta", args.huber_delta is not None),
                                   ("--amplitude-robust", args.amplitude_robust)) if v]
    if robust_flags and not refs:
        raise InputError(f"{', '.join(robust_flags)}: these options change the error against the reference and need --reference")
    if args.exclude_edges is not None and args.exclude_edges < 0:
        raise InputError(f"--exclude-edges {args.exclude_edges} is out of range: the window must be >= 0 samples")
    if args.huber_delta is not None and not (math.isfinite(args.huber_delta) and args.huber_delta > 0):
        raise InputError(f"--huber-delta {args.huber_delta!r} is out of range: it must be finite and > 0")
    if args.huber_delta is not None and args.loss != "huber":
        raise InputError("--huber-delta sets the Huber loss: give --loss huber with it")


def _candidates(args) -> tuple:
    """The methods to tune: the one of ``--method`` or of the ``--params`` file, else sihd2, sihd3 and sihd4
    (InputError when parameters to hold fixed are given without a method: they are one method's)."""
    if args.method:
        return (args.method,)
    from_file = {}
    if getattr(args, "params", None):
        method, from_file = load_params(args.params)
        if method is not None:
            return (method,)
    held = sorted({k for k in {**from_file, **parse_kv(args.param)} if k != "h"} | set(parse_kv(args.fix, "--fix")))
    if held:
        raise InputError(f"parameter(s) {held} are one method's: give --method with them (without it sihd2, "
                         "sihd3 and sihd4 are each tuned)")
    return tuple(REFERENCE_FREE_METHODS)


def _load(args, methods, given, columns, refs):
    """The records to tune on: ``(y, t, h, fixed, table, label)``, ``y`` of shape (n, columns)."""
    wcol = [args.weight_column] if args.weight_column is not None else []
    table, t, h = load_signal(args, columns, refs + wcol)
    label = "<stdin>" if args.input == "-" else args.input
    table, t = complete_records(table, t, columns + refs, label, quiet=args.quiet)
    if h is None:
        h = given.get("h")
    if h is None:
        raise InputError("the sampling period is unknown: give --h, --time-column, or h in the --params file")
    h = _tuning_h(t, float(h), label, quiet=args.quiet)
    given.pop("h", None)
    start = sorted(set(given) & set(START_KEYS))
    if start:
        raise InputError(f"{args.params or '--param'}: {', '.join(start)} set the stream's start (the start-up fit), "
                         "which sihd tune does not tune or hold: remove them from the parameters to tune with")
    fixed = {**given, **parse_kv(args.fix, "--fix")}
    y = np.column_stack([table[c] for c in columns])
    n = y.shape[0]
    if n < 20:
        raise InputError(f"{label}: {n} samples are too few to tune (need at least 20)")
    for method in methods:
        space = get_space(method)
        allowed = set(space.names) | set(space.fixed)
        unknown = sorted(set(fixed) - allowed)
        if unknown:
            raise InputError(f"parameter(s) {unknown} can be neither searched nor fixed for {method!r} "
                             f"(searched: {sorted(space.names)}, fixed: {sorted(space.fixed)})")
    return y, t, h, fixed, table, label


def _options(args) -> dict:
    """The search options given on the command line (the others are the tuner's defaults: with a reference
    those of DEOptions, without the reference-free tuning's)."""
    return {k: v for k, v in (("maxiter", args.maxiter), ("popsize", args.popsize), ("seed", args.seed))
            if v is not None}


def _tune_against(args, methods, y, h, ref, fixed, table, label, progress):
    """Tune each of ``methods`` against the reference columns ``ref``: ``(result of least score, name of what
    was minimized)``."""
    weights = None
    if args.weight_column is not None:
        wv = table[args.weight_column]
        bad = np.flatnonzero(~(np.isfinite(wv) & (wv >= 0)))
        if bad.size:
            raise InputError(f"{label}: column {args.weight_column!r}, row {int(bad[0]) + 1}: weight "
                             f"{float(wv[bad[0]])!r} is out of range: weights must be finite and >= 0")
        weights = np.repeat(wv[:, None], y.shape[1], axis=1)
    results = []
    try:
        scoring = Scoring(exclude_edges=args.exclude_edges, loss=args.loss, huber_delta=args.huber_delta,
                          amplitudes=(0.5, 1.0, 2.0) if args.amplitude_robust else None)
        for m in methods:
            results.append(tune(m, y, h, reference=ref, weights=weights, fixed=fixed or None, start=args.start,
                                scoring=scoring, options=_options(args), progress=progress))
    except ValueError as exc:
        if "weights" in str(exc):
            raise InputError(f"{label}: {exc}") from None
        raise
    res = min(results, key=lambda r: r.score)
    crit_name = "Huber loss vs reference" if res.loss == "huber" else "SSE vs reference"
    if args.amplitude_robust:
        crit_name += " (mean over the record scaled by 0.5, 1, 2)"
    if len(results) > 1:
        res.notes = list(res.notes) + [f"the least {crit_name} of " + ", ".join(
            f"{r.method} {r.score:.6g}" for r in results)]
    return res, crit_name


def _tune_free(args, methods, y, h, fixed, progress):
    """Tune with the reference-free criterion: ``(result, the criterion's objective)``."""
    kw = {}
    if args.degree is not None:
        kw["degree"] = args.degree
    # the window of least estimated proxy error (noise and polynomial bias) unless given
    kw["window"] = args.window if args.window is not None else choose_window(y, h, **kw)
    # the same criterion with the samples around kinks of the signal (square-wave edges) left out; the best
    # of the methods by it (the same function of the same proxy for each, so the scores compare)
    res = tune_reference_free(y, h, methods[0] if len(methods) == 1 else None, methods=methods,
                              fixed=fixed or None, start=args.start, options=_options(args), progress=progress,
                              **kw)
    objective = criteria.reference_free_objective(res.method, y, h, fixed=fixed or None, start=args.start, **kw)
    return res, objective


def _quality_against(args, res, est, ref) -> str:
    """The RMS error of the estimate ``est`` against the reference over the scored samples, as a sentence."""
    n = ref.shape[0]
    i0 = res.start
    rms_ref = finite_rms(ref, i0)
    rmse = finite_rms(est.x2 - ref, i0)
    return (f"RMS error {rmse:.4g} = {100 * rmse / rms_ref:.3g}% of the reference RMS {rms_ref:.4g} "
            f"(samples {i0}..{n - 1})") if rms_ref > 0 else f"RMS error {rmse:.4g}"


def _quality_free(args, res, y, objective) -> str:
    """The signal's noise and the estimated error of the derivative, from the criterion, as a sentence."""
    sig = criteria.noise_std(y, objective.window, objective.degree)
    est_sse = criteria.estimated_sse(objective, res.score)
    if est_sse > 0:
        err_txt = f"estimated RMS derivative error ~ {math.sqrt(est_sse):.3g} (rough: criterion minus the proxy's own noise)"
    else:
        err_txt = "RMS derivative error not resolvable (the criterion is within the proxy's own noise)"
    return (f"signal noise std ~ {sig:.3g}; {err_txt}; criterion window {objective.window} samples"
            + ("" if args.window is not None else " (chosen from the signal)"))


def _report(args, method, h, res, crit_name, quality, with_reference) -> None:
    """Print the tuned parameters, the score, what was left out, the tuner's notes and the quality."""
    print(f"method {method}, h = {h!r} s")
    for k, v in res.params.items():
        print(f"  {k} = {v!r}")
    print(f"{crit_name}: {res.score:.6g}" + (f"  (on a search bound: {', '.join(res.on_bound)})" if res.on_bound else ""))
    wcol = args.weight_column is not None
    if with_reference and (args.exclude_edges is not None or wcol):
        what = " and ".join(x for x in (f"{args.exclude_edges} samples around each edge of the reference"
                                        if args.exclude_edges is not None else "",
                                        f"weight 0 in column {args.weight_column!r}" if wcol else "") if x)
        print(f"excluded: {res.excluded} of the scored samples ({100 * res.excluded_fraction:.3g}%): {what}")
    elif not with_reference and res.excluded:
        print(f"excluded: {res.excluded} of the scored samples ({100 * res.excluded_fraction:.3g}%) around "
              "kinks of the signal (jumps of its slope)")
    if res.loss == "huber":
        print(f"Huber threshold delta = {res.huber_delta:.6g}")
    for note in res.notes:
        if not note.startswith(("Huber", "criterion window")):
            print(f"note: {note}")
    print(f"quality: {quality}")
    print(f"wrote {args.output}")
