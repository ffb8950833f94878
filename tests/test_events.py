"""The send-on-delta sampler of :mod:`sihd.signals.events`: its rule against a plain-Python oracle,
the band it guarantees between events, the hold, and its input checks."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import sihd
from sihd.signals.events import Events, send_on_delta


def oracle(y, delta):
    """The rule as written: sample 0, then each sample farther than delta from the last kept one."""
    kept = [0]
    for k in range(1, len(y)):
        if abs(y[k] - y[kept[-1]]) > delta:
            kept.append(k)
    return kept


values = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@given(st.lists(values, min_size=1, max_size=200), st.floats(0.0, 1e5, allow_nan=False))
def test_the_kept_samples_are_the_rules(y, delta):
    ev = send_on_delta(y, delta, h=0.5)
    assert ev.index.tolist() == oracle(y, delta)
    np.testing.assert_array_equal(ev.y, np.asarray(y)[ev.index])
    np.testing.assert_array_equal(ev.t, ev.index * 0.5)
    assert ev.n == len(y) and ev.delta == delta and ev.rate == len(ev.index) / len(y)
    # between two kept samples (and after the last) every sample is within delta of the last kept one
    held = ev.hold(ev.y)
    assert held.shape == (len(y),)
    assert np.all(np.abs(np.asarray(y) - held) <= delta)


def test_a_ramp_is_sampled_every_delta_over_its_slope():
    y = 0.01 * np.arange(1000)  # 0.01 per sample
    ev = send_on_delta(y, 0.095, h=1e-3)
    # the first sample past 0.095 from the last kept one is 10 samples later (0.1 > 0.095)
    np.testing.assert_array_equal(ev.index, np.arange(0, 1000, 10))
    assert ev.rate == 0.1
    assert send_on_delta(y, 0.0, h=1e-3).index.size == 1000  # every sample moved
    assert send_on_delta(np.ones(50), 0.0, h=1e-3).index.tolist() == [0]  # nothing moved


def test_times_are_taken_from_t():
    t = np.cumsum(np.linspace(0.5, 1.5, 40))
    y = np.sin(t)
    ev = send_on_delta(y, 0.2, t=t)
    np.testing.assert_array_equal(ev.t, t[ev.index])
    assert ev.index[0] == 0 and np.all(np.diff(ev.index) > 0)


def test_hold_repeats_each_events_row_until_the_next():
    ev = Events(index=np.array([0, 3, 4]), t=np.array([0.0, 0.3, 0.4]), y=np.array([1.0, 2.0, 3.0]), n=7,
                delta=0.5)
    assert ev.hold(np.array([10.0, 20.0, 30.0])).tolist() == [10.0, 10.0, 10.0, 20.0, 30.0, 30.0, 30.0]
    rows = np.arange(6.0).reshape(3, 2)
    np.testing.assert_array_equal(ev.hold(rows), rows[[0, 0, 0, 1, 2, 2, 2]])
    with pytest.raises(ValueError, match="one row per event, 3 rows"):
        ev.hold(np.zeros(4))
    with pytest.raises(ValueError, match="one row per event"):
        ev.hold(1.0)


def test_a_differentiator_follows_a_ramp_on_the_events_times():
    h = 1e-3
    y = 2.0 * np.arange(3000) * h  # a ramp of slope 2: every sihd method follows it exactly once settled
    ev = send_on_delta(y, 0.01, h=h)
    assert 0.1 < ev.rate < 0.5  # a stream of events, not every sample
    x2 = sihd.SIHD2(h=float(np.mean(np.diff(ev.t))), alpha=0.8, mu=5.0, theta1=0.5, theta2=0.5).process(
        ev.y, t=ev.t).x2
    tail = np.asarray(x2)[-20:]
    np.testing.assert_allclose(tail, 2.0, rtol=1e-9)


@pytest.mark.parametrize("kw, match", [
    (dict(y=[0.0, math.nan], delta=0.1, h=1.0), r"y\[1\]=nan is not finite"),
    (dict(y=[0.0, math.inf], delta=0.1, h=1.0), r"y\[1\]=inf is not finite"),
    (dict(y=[[0.0, 1.0]], delta=0.1, h=1.0), r"shape \(n,\): one signal"),
    (dict(y=[], delta=0.1, h=1.0), "empty"),
    (dict(y=[0.0, 1.0], delta=-0.1, h=1.0), r"delta=-0.1 is out of range"),
    (dict(y=[0.0, 1.0], delta=math.inf, h=1.0), r"delta=inf is out of range"),
    (dict(y=[0.0, 1.0], delta=0.1), "period h or its sample times t"),
    (dict(y=[0.0, 1.0], delta=0.1, h=1.0, t=[0.0, 1.0]), "period h or its sample times t"),
    (dict(y=[0.0, 1.0], delta=0.1, h=0.0), r"h=0"),
    (dict(y=[0.0, 1.0], delta=0.1, t=[0.0]), r"t must have shape \(2,\)"),
    (dict(y=[0.0, 1.0, 2.0], delta=0.1, t=[0.0, 1.0, 1.0]), r"t\[2\]=1.0 <= t\[1\]=1.0"),
    (dict(y=[0.0, 1.0], delta=0.1, t=[0.0, math.nan]), r"t\[1\]=nan is not finite"),
])
def test_bad_input_is_refused_with_its_name(kw, match):
    with pytest.raises(ValueError, match=match):
        send_on_delta(**kw)


@pytest.mark.parametrize("kw, match", [
    (dict(y=["a", "b"], delta=0.1, h=1.0), "y must hold real numbers"),
    (dict(y=[True, False], delta=0.1, h=1.0), "y must hold real numbers"),
    (dict(y=[1j, 2.0], delta=0.1, h=1.0), "y must hold real numbers"),
    (dict(y=[0.0, 1.0], delta=0.1, t=["0", "1"]), "t must hold real timestamps"),
    (dict(y=[0.0, 1.0], delta="0.1", h=1.0), "delta"),
])
def test_input_of_the_wrong_type_is_refused_with_its_name(kw, match):
    with pytest.raises(TypeError, match=match):
        send_on_delta(**kw)


@pytest.mark.parametrize("kw, match", [
    (dict(index=np.array([1, 2]), t=np.zeros(2), y=np.zeros(2), n=5), "increase from 0"),
    (dict(index=np.array([0, 2, 2]), t=np.zeros(3), y=np.zeros(3), n=5), "increase from 0"),
    (dict(index=np.array([0, 5]), t=np.zeros(2), y=np.zeros(2), n=5), "below n=5"),
    (dict(index=np.array([0, 1]), t=np.zeros(3), y=np.zeros(2), n=5), "t has shape"),
    (dict(index=np.array([0.0, 1.0]), t=np.zeros(2), y=np.zeros(2), n=5), "integers"),
    (dict(index=np.array([], dtype=int), t=np.zeros(0), y=np.zeros(0), n=5), "non-empty"),
])
def test_events_are_checked_when_made(kw, match):
    with pytest.raises(ValueError, match=match):
        Events(delta=0.1, **kw)


# ------------------------------------------------------------------ tuning on an event stream
def _stream(n=3000, h=1e-3, delta=0.01):
    t = np.arange(n) * h
    y = np.sin(2 * np.pi * t) + 0.002 * np.random.default_rng(0).standard_normal(n)
    return send_on_delta(y, delta, h=h), 2 * np.pi * np.cos(2 * np.pi * t), h


def test_event_objective_scores_the_held_estimate_and_the_banded_one():
    from sihd.tuning import EventObjective

    ev, ref, h = _stream()
    prm = {"alpha": 0.8, "mu": 0.05, "theta1": 0.9, "theta2": 0.5}
    obj = EventObjective("sihd2", ev, ref, start=300, stop=1500)
    m = int(np.searchsorted(ev.index, 1500))
    assert obj.used == m and obj.h == float(np.mean(np.diff(ev.t[:m])))
    x2 = sihd.SIHD2(h=obj.h, **prm).process(ev.y[:m], t=ev.t[:m]).x2
    held = x2[np.searchsorted(ev.index[:m], np.arange(1500), side="right") - 1]
    assert obj.score(prm) == float(np.mean((held[300:] - ref[300:1500]) ** 2))
    banded = EventObjective("sihd2", ev, ref, h=h, start=300, stop=1500, band=True)
    grid = np.full(1500, np.nan)
    grid[ev.index[:m]] = ev.y[:m]
    x2b = sihd.SIHD2(h=h, nan_policy="predict", band=ev.delta, **prm).process(grid).x2
    assert banded.score(prm) == float(np.mean((x2b[300:] - ref[300:1500]) ** 2))
    assert banded.score(prm) != obj.score(prm)
    assert obj.score({**prm, "alpha": 2.0}) == math.inf  # a candidate the constructor refuses


def test_event_objective_refuses_what_it_cannot_run():
    from sihd.tuning import EventObjective

    ev, ref, h = _stream()
    with pytest.raises(ValueError, match=r"1 event\(s\) before sample 1: at least 2"):
        EventObjective("sihd2", ev, ref, stop=1)
    with pytest.raises(ValueError, match=r"reference has shape \(10,\)"):
        EventObjective("sihd2", ev, ref[:10])
    with pytest.raises(ValueError, match="give its period h"):
        EventObjective("sihd2", ev, ref, band=True)
    with pytest.raises(ValueError, match="does not take band="):
        EventObjective("butterworth_highpass", ev, ref, h=h, band=True)
    with pytest.raises(ValueError, match="needs regular sampling"):
        EventObjective("ored", ev, ref)
    with pytest.raises(TypeError, match="must be an Events stream"):
        EventObjective("sihd2", ev.y, ref)
    with pytest.raises(ValueError, match=r"start=1500 is out of range"):
        EventObjective("sihd2", ev, ref, start=1500, stop=1500)


def test_tune_on_events_returns_constructor_parameters_without_the_regular_tie_break(monkeypatch):
    from sihd.tuning import DEOptions, EventObjective, sensitivity

    def refuse(*args, **kwargs):
        raise AssertionError("the 1-ulp tie-break measures regular records: not for an event stream")

    ev, ref, h = _stream()
    opts = DEOptions(maxiter=6, popsize=5, seed=0)
    # sihd2 is scored through its kernel: the tuner would break ties by the 1-ulp sensitivity; it must not here
    spied = []
    monkeypatch.setattr(sensitivity, "prefer_insensitive", lambda *a, **k: spied.append(1) or 0)
    reg = sihd.tune("sihd2", ev.y[:200], h, reference=ref[:200], start=0, options=opts)
    assert spied and reg.params  # the spy sees the tie-break of a regular record
    monkeypatch.setattr(sensitivity, "prefer_insensitive", refuse)
    obj = EventObjective("sihd2", ev, ref, start=300, stop=1500)
    r = sihd.tune("sihd2", obj.y, obj.h, objective=obj, options=opts)
    assert r.score == obj.score(r.params) < obj.score({})
    obj = EventObjective("levant", ev, ref, start=300, stop=1500, fixed={"n": 2})
    r = sihd.tune("levant", obj.y, obj.h, objective=obj, options=opts)
    assert set(r.params) == {"n", "L"} and r.params["n"] == 2  # L, not the searched L_root
    assert r.score == obj.score(r.params) < obj.score({"n": 2, "L": 1.0})


def test_tune_on_events_runs_the_first_stage_of_sihd_n(monkeypatch):
    from sihd.tuning import DEOptions, EventObjective

    ev, ref, h = _stream()
    obj = EventObjective("sihd3", ev, ref, start=300, stop=1500)
    stages = []
    real = EventObjective.with_space
    monkeypatch.setattr(EventObjective, "with_space", lambda self, sp: stages.append(sp) or real(self, sp))
    r = sihd.tune("sihd3", obj.y, obj.h, objective=obj, options=DEOptions(maxiter=4, popsize=4, seed=0))
    assert len(stages) == 1 and "mu" in stages[0].fixed  # SIHD-n's first stage holds mu at its upper end
    assert math.isfinite(r.score)


def test_event_objective_with_a_band_needs_the_records_grid():
    from sihd.tuning import EventObjective

    ev, ref, h = _stream()
    assert EventObjective("sihd2", ev, ref, h=h, band=True).h == h
    with pytest.raises(ValueError, match=r"not on that grid: event 1 \(sample \d+\) is at t="):
        EventObjective("sihd2", ev, ref, h=2 * h, band=True)
    t = np.cumsum(np.full(ev.n, h) * (1 + 0.2 * np.sin(np.arange(ev.n))))  # an irregular record
    y = np.sin(2 * np.pi * t)
    irregular = send_on_delta(y, 0.01, t=t)
    with pytest.raises(ValueError, match="not on that grid"):
        EventObjective("sihd2", irregular, 2 * np.pi * np.cos(2 * np.pi * t), h=h, band=True)
