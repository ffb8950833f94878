"""Causality: an estimate of a causal mode is a function of the samples up to its own.

The property, for a record ``y`` of ``n`` samples and every sample ``k``::

    run(y[:k+1])[k] == run(y)[k]

bit for bit (the int64 view of the float64 estimates, so that the sign of a
zero and NaN's bits count), every estimate of row ``k`` (x1, x2 and the higher
ones), ``run`` starting afresh each time. A difference at ``k`` means that the
estimate there read a later sample: a look-ahead. It is checked for:

- every registered method (the package's own classes), at its default
  parameters and at the middle of its search space, with ``init="first"``
  and ``init="fit"`` (``init_samples`` at its default), on a short noisy
  record sampled regularly; from the first sample also on the same signal
  at irregular timestamps (the methods that take them) and with NaN samples
  under ``nan_policy="predict"`` (the estimates before the first sample are
  NaN, and a prefix gives the same NaN), and with the start-up fit on the
  first :data:`N_FIT` samples of those two records;
- :func:`sihd.differentiate`, the one-call entry, with a period and with
  datetimes;
- ``causal=True`` of :func:`sihd.offline.estimate` (every method) and of
  the two adapters (:mod:`sihd.compat.pynumdiff`,
  :class:`sihd.compat.derivative.SIHDDifferentiation`: every method they
  run with parameters given; SIHD-2 also at irregular times and with the
  start-up fit), on their outputs (the signal and derivative estimates at
  the samples); without parameters they refuse ``causal=True`` (tuning on
  the record would read all of it);
- ``sihd differentiate`` on CSV files with ``--param`` and ``--raw``. Its
  default, without parameters, tunes the method on the whole file first
  (docs/tools.md, "Without parameters"), so that its output is not a
  function of a prefix by design; it is not checked here.

``step()`` one sample at a time against ``process()`` is checked for every
method by tests/test_contract.py (``init="first"``) and tests/test_startup.py
(``init="fit"``), and is not repeated.

Every case holds: no causal mode looks ahead, at its start or anywhere.
"""

import re
import warnings

import numpy as np
import pytest

import sihd
from sihd import offline
from sihd.cli import main
from sihd.compat import derivative as sdv
from sihd.compat import pynumdiff as spd
from sihd.io import read_table, write_table
from sihd.methods import CLASSES

H = 1e-3
N = 64

#: the package's own methods by name, in registration order (a class a test registers later is not one of them)
METHOD_CLASSES = {cls.method: cls for cls in CLASSES}


def _records():
    """The record (regular), the same signal at irregular times, and those times (s)."""
    rng = np.random.default_rng(2024)
    t = np.arange(N) * H
    y = np.sin(2 * np.pi * 20.0 * t) + 3.0 * t + 0.02 * rng.standard_normal(N)
    ti = np.concatenate([[0.0], np.cumsum(H * (1.0 + 0.3 * rng.uniform(-1.0, 1.0, N - 1)))])
    yi = np.sin(2 * np.pi * 20.0 * ti) + 3.0 * ti + 0.02 * rng.standard_normal(N)
    return y, yi, ti


Y, YI, TI = _records()
#: the irregular times as datetimes (whole nanoseconds after an epoch)
TI_DATES = np.datetime64("2024-01-01T00:00:00", "ns") + np.round(TI * 1e9).astype("int64").astype("timedelta64[ns]")


def _with_nan(init):
    """The record with NaN samples: leading ones for init="first" (a stream may begin with NaN under
    nan_policy="predict"), one inside the start-up fit for init="fit"; two in the middle for both."""
    y = Y.copy()
    y[[0, 1, 2] if init == "first" else [5]] = np.nan
    y[30:32] = np.nan
    return y


def _bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


def _look_ahead(run, ks, n=N):
    """``(samples, largest difference of dx/dt, largest of any estimate)`` over the k of ``ks`` whose row
    ``run(k + 1)[k]`` differs from ``run(n)[k]``.

    ``run(m)`` returns the estimates of a fresh run on the first ``m`` samples, shape (m, K), dx/dt in column 1.
    """
    whole = np.asarray(run(n))
    assert whole.shape[0] == n and whole.ndim == 2 and whole.shape[1] >= 2
    differ, worst2, worst = [], 0.0, 0.0
    for k in ks:
        part = np.asarray(run(k + 1))
        assert part.shape == (k + 1,) + whole.shape[1:]
        if not np.array_equal(_bits(part[k]), _bits(whole[k])):
            differ.append(k)
            with np.errstate(invalid="ignore"):
                gap = np.abs(part[k] - whole[k])
            worst2 = max(worst2, float(np.nan_to_num(gap[1], nan=np.inf)))
            worst = max(worst, float(np.max(np.nan_to_num(gap, nan=np.inf))))
    return differ, worst2, worst


def _spans(ks):
    """``[0, 1, 2, 5]`` as ``"0..2, 5"``."""
    out, i = [], 0
    while i < len(ks):
        j = i
        while j + 1 < len(ks) and ks[j + 1] == ks[j] + 1:
            j += 1
        out.append(f"{ks[i]}" if i == j else f"{ks[i]}..{ks[j]}")
        i = j + 1
    return ", ".join(out)


def _middle(cls):
    """The middle of the class's search space at period H (log-mid for log scales), as tests/test_contract.py."""
    if cls.search_space is None:
        return {}
    from sihd.tuning import get_space

    sp = get_space(cls.method, h=H)
    prm = cls.from_search(sp.middle())
    return {k: v for k, v in prm.items() if k in cls.param_ranges}


def _param_sets(cls):
    """``{"default": {}, "middle": ...}``: the defaults (when the class has one for every parameter) and the
    middle of its search space (when it has one, or when a parameter is required)."""
    sets = {}
    try:
        cls(h=H)
        sets["default"] = {}
    except TypeError:  # a required parameter: the middle of the space only
        pass
    mid = _middle(cls)
    if mid or "default" not in sets:
        sets["middle"] = mid
    return sets


PARAMS = {m: _param_sets(cls) for m, cls in METHOD_CLASSES.items()}


def _prm(method):
    """The parameters the adapters' and the offline cases run with: the middle of the search space."""
    return PARAMS[method].get("middle", {})


# ------------------------------------------------------------------ what each entry runs
def _class_run(method, pset, init, record):
    kw = dict(init=init, **PARAMS[method][pset])
    if record == "regular":
        return lambda m: sihd.make(method, H, **kw).process(Y[:m]).x
    if record == "irregular":
        return lambda m: sihd.make(method, H, **kw).process(YI[:m], TI[:m]).x
    y = _with_nan(init)
    return lambda m: sihd.make(method, H, nan_policy="predict", **kw).process(y[:m]).x


def _differentiate_run(method, record):
    prm = PARAMS[method].get("default", PARAMS[method].get("middle"))
    if record == "regular":
        return lambda m: np.column_stack([Y[:m], sihd.differentiate(Y[:m], H, method, **prm)])
    if record == "irregular":
        return lambda m: np.column_stack([YI[:m], sihd.differentiate(YI[:m], H, method, t=TI[:m], **prm)])

    # datetimes: the period read from them when the method takes timestamps; a method that needs regular sampling
    # refuses irregular ones without h (test_differentiate_refuses_irregular_datetimes_without_h) and runs at h
    h = None if METHOD_CLASSES[method].supports_irregular else H

    def run(m):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # it says that it takes the samples as h apart
            return np.column_stack([YI[:m], sihd.differentiate(YI[:m], h, method, t=TI_DATES[:m], **prm)])

    return run


def _offline_run(method, init, record):
    prm = _prm(method)
    if record == "regular":
        return lambda m: offline.estimate(Y[:m], H, method, causal=True, init=init, **prm).x
    return lambda m: offline.estimate(YI[:m], H, method, t=TI[:m], causal=True, init=init, **prm).x


def _pynumdiff_run(method, init, record):
    fn = getattr(spd, method)
    # "tuned": no parameter and the adapter's default start, what spd.<method>(x, dt, causal=True) runs
    kw = {} if init == "tuned" else dict(init=init, **_prm(method))
    if record == "regular":
        return lambda m: np.column_stack(fn(Y[:m], H, causal=True, **kw))
    return lambda m: np.column_stack(fn(YI[:m], TI[:m], causal=True, **kw))


def _derivative_run(method, init, record):
    kw = {} if init == "tuned" else dict(init=init, **_prm(method))

    def run(m):
        d = sdv.SIHDDifferentiation(method, causal=True, **kw)
        dx = d(Y[:m], H) if record == "regular" else d(YI[:m], TI[:m])
        return np.column_stack([d.smoothed_x_, dx])

    return run


#: sihd differentiate's arguments by case: the documented causal runs (parameters given, or --raw)
_MIDDLE_SIHD2 = [a for k, v in _prm("sihd2").items() for a in ("--param", f"{k}={v!r}")]
CLI_ARGS = {"param": _MIDDLE_SIHD2, "raw": ["--raw"]}


def _cli_run(case, record, directory):
    y, t = (Y, np.arange(N) * H) if record == "regular" else (YI, TI)
    timing = ["--h", repr(H)] if record == "regular" else ["--time-column", "t"]

    def run(m):
        src, out = str(directory / f"in{m}.csv"), str(directory / f"out{m}.csv")
        write_table(src, {"t": t[:m], "y": y[:m]}, force=True)
        assert main(["differentiate", src, "-c", "y", *timing, *CLI_ARGS[case], "-o", out, "-f", "-q"]) == 0
        table = read_table(out)
        return np.column_stack([table["y_value"], table["y_derivative"]])

    return run


def _ks(entry, init, record):
    """The samples k checked: all of them, but for what cannot run on a prefix of k + 1 samples."""
    if record == "datetimes" or (entry in ("pynumdiff", "derivative", "cli") and record == "irregular"):
        return range(1, N)  # one timestamp gives no period: refused (an error that says so)
    return range(N)


def _case(entry, method, init, record, *extra):
    return pytest.param(method, init, record, *extra, id=f"{method}-{init}-{record}")


# ------------------------------------------------------------------ the cases
def _class_cases():
    """Every method: each parameter set with both starts on the regular record, and with init="first" on the
    irregular (the methods that take timestamps) and NaN records; init="fit" on those two records with one
    parameter set (the middle of the space, else the defaults) on their first N_FIT samples, since every
    prefix runs the start-up fit sample by sample (in Python) again."""
    cases = []
    for m, cls in METHOD_CLASSES.items():
        other = (*(("irregular",) if cls.supports_irregular else ()), "nan")
        for pset in PARAMS[m]:
            cases += [(m, pset, init, "regular") for init in ("first", "fit")]
            cases += [(m, pset, "first", rec) for rec in other]
        one = "middle" if "middle" in PARAMS[m] else "default"
        cases += [(m, one, "fit", rec) for rec in other]
    return [pytest.param(*c, id="-".join(c)) for c in cases]


#: the length of the records the start-up fit runs on besides the regular one
N_FIT = 40


def _class_n(init, record):
    return N_FIT if init == "fit" and record != "regular" else N


CLASS_CASES = _class_cases()

DIFFERENTIATE_CASES = ([_case("differentiate", m, "first", "regular") for m in METHOD_CLASSES]
                       + [_case("differentiate", m, "first", rec)
                          for m in ("sihd2", "butterworth_lowpass_difference") for rec in ("irregular", "datetimes")
                          if rec == "datetimes" or METHOD_CLASSES[m].supports_irregular])


#: the offline estimate: every method with both starts on the regular record and, for the methods that take
#: timestamps, at irregular times
OFFLINE_CASES = [_case("offline", m, init, rec)
                 for m, cls in METHOD_CLASSES.items()
                 for init, rec in (("first", "regular"), ("fit", "regular"),
                                   *((("first", "irregular"), ("fit", "irregular")) if cls.supports_irregular else ()))]


def _adapter_cases(entry, methods):
    """Every method the adapter runs, from the first sample on the regular record; SIHD-2 (the adapters'
    default method) also at irregular times and with the start-up fit."""
    return ([_case(entry, m, "first", "regular") for m in methods]
            + [_case(entry, "sihd2", init, rec) for init, rec in (("first", "irregular"), ("fit", "regular"),
                                                                 ("fit", "irregular"))])


PYNUMDIFF_CASES = _adapter_cases("pynumdiff", [m for m in spd.METHODS if m in METHOD_CLASSES])
DERIVATIVE_CASES = _adapter_cases("derivative", list(METHOD_CLASSES))
CLI_CASES = [_case("cli", c, "first", rec) for c in CLI_ARGS for rec in ("regular", "irregular")]


def test_cases_cover_every_method():
    # the package's methods: the paper's 7, SIHD-3..8 and SIHD-n, Levant's 2, the linear observer, 8 baselines
    assert len(METHOD_CLASSES) == 25
    assert {p.values[0] for p in CLASS_CASES} == set(METHOD_CLASSES)
    assert len({p.id for p in CLASS_CASES}) == len(CLASS_CASES)
    # every method at its defaults and, but for the backward difference and zero, at the middle of its search
    # space: 48 parameter sets (38 of them of the 20 methods that take timestamps); each with both starts on the
    # regular record and with init="first" on the NaN record and (20 methods) the irregular one; init="fit" on
    # those two once per method
    assert sum(len(s) for s in PARAMS.values()) == 48
    assert len(CLASS_CASES) == 48 * 3 + 38 + 25 + 20 == 227
    assert len(DIFFERENTIATE_CASES) == 25 + 3
    assert len(OFFLINE_CASES) == 2 * 25 + 2 * 20 == 90
    n_pnd = sum(1 for cls in CLASSES if cls.pynumdiff_space is not None)
    # the adapter's methods: the package's classes that declare PyNumDiff's search space
    assert [m for m in spd.METHODS if m in METHOD_CLASSES] == [c.method for c in CLASSES]
    assert len(PYNUMDIFF_CASES) == 25 + 3 and n_pnd >= 8
    assert len(DERIVATIVE_CASES) == 25 + 3 == 28
    assert len(CLI_CASES) == 4


# ------------------------------------------------------------------ the tests
def _assert_causal(run, ks, n=N):
    differ, worst2, worst = _look_ahead(run, ks, n)
    assert not differ, (f"look-ahead: the estimates at {len(differ)} of {len(ks)} samples change when later "
                        f"samples are appended, at k = {_spans(differ)}, dx/dt by up to {worst2:.6g} "
                        f"(any estimate {worst:.6g})")


@pytest.mark.parametrize("method,pset,init,record", CLASS_CASES)
def test_every_method_is_causal(method, pset, init, record):
    run = _class_run(method, pset, init, record)
    n = _class_n(init, record)
    if record == "nan":
        # the estimates before the first sample are NaN (init="first": rows 0..2), and only those
        nan_rows = np.flatnonzero(np.isnan(run(n)).any(axis=1)).tolist()
        assert nan_rows == ([0, 1, 2] if init == "first" else [])
    _assert_causal(run, range(n), n)


@pytest.mark.parametrize("method,init,record", DIFFERENTIATE_CASES)
def test_differentiate_is_causal(method, init, record):
    # the one-call entry at the method's defaults (for SIHD-2, theta1 = theta2 = 0) and its default start
    ks = _ks("differentiate", init, record)
    if record == "datetimes" and not METHOD_CLASSES[method].supports_irregular:
        # run at the given h: two timestamps are one step, regular sampling by themselves, which h must match
        with pytest.raises(ValueError, match="disagrees with the median step"):
            _differentiate_run(method, record)(2)
        ks = range(2, N)
    _assert_causal(_differentiate_run(method, record), ks)


@pytest.mark.parametrize("method", [m for m, cls in METHOD_CLASSES.items() if not cls.supports_irregular])
def test_differentiate_refuses_irregular_datetimes_without_h(method):
    # no period from all the timestamps (it would depend on the later ones): an error with the range of the steps
    steps = np.diff(TI)
    with pytest.raises(ValueError, match="the timestamps are not regular") as err:
        sihd.differentiate(YI, method=method, t=TI_DATES)
    msg = str(err.value)
    assert f"{method} needs regular sampling" in msg and "pass h=" in msg and "resample" in msg
    lo, hi = (float(v) for v in re.search(r"range from (\S+) s to (\S+) s", msg).groups())
    # six significant digits of the steps (the datetimes are the times rounded to whole nanoseconds)
    assert abs(lo / steps.min() - 1.0) <= 1e-5 and abs(hi / steps.max() - 1.0) <= 1e-5 and hi > 1.2 * lo
    # with h: the samples taken as h apart, and a warning that says so
    with pytest.warns(UserWarning, match="needs regular sampling and runs at h = 0.001 s"):
        got = sihd.differentiate(YI, H, method, t=TI_DATES, **_prm(method))
    np.testing.assert_array_equal(_bits(got), _bits(sihd.make(method, H, **_prm(method)).process(YI).x2))


@pytest.mark.parametrize("method,init,record", OFFLINE_CASES)
def test_offline_causal_estimate_is_causal(method, init, record):
    _assert_causal(_offline_run(method, init, record), _ks("offline", init, record))


@pytest.mark.parametrize("method,init,record", PYNUMDIFF_CASES)
def test_pynumdiff_adapter_causal_is_causal(method, init, record):
    _assert_causal(_pynumdiff_run(method, init, record), _ks("pynumdiff", init, record))


@pytest.mark.parametrize("method,init,record", DERIVATIVE_CASES)
def test_derivative_adapter_causal_is_causal(method, init, record):
    _assert_causal(_derivative_run(method, init, record), _ks("derivative", init, record))


@pytest.mark.parametrize("method,record", [
    (m, rec) for m, cls in METHOD_CLASSES.items() for rec in ("regular", *(("irregular",) if cls.supports_irregular else ()))])
def test_the_offline_causal_fit_is_the_classes_start_up_fit(method, record):
    # causal=True with init="fit" is the stream of init="fit" of the class, each estimate moved to its sample
    prm = _prm(method)
    y, t = (Y, None) if record == "regular" else (YI, TI)
    d = METHOD_CLASSES[method](h=H, init="fit", **prm)
    want = offline.at_samples(d, d.process(y, t).x, t)
    got = offline.estimate(y, H, method, t=t, causal=True, init="fit", **prm).x
    assert got.shape == (N, d.n_estimates)
    np.testing.assert_array_equal(_bits(got), _bits(want))


@pytest.mark.parametrize("case,init,record", CLI_CASES)
def test_cli_differentiate_with_parameters_is_causal(case, init, record, tmp_path, capsys):
    _assert_causal(_cli_run(case, record, tmp_path), _ks("cli", init, record))
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("entry", ["pynumdiff", "derivative"])
def test_adapters_refuse_causal_without_parameters(entry):
    # tuning on the record would read the whole record: causal=True without parameters is refused
    run = (_pynumdiff_run if entry == "pynumdiff" else _derivative_run)("sihd2", "tuned", "regular")
    with pytest.raises(ValueError, match="causal=True without parameters"):
        run(N)
