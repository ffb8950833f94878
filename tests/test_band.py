"""``band=``: the NaN samples of an event-triggered stream, known to lie within band of the last sample sent.

Every method that takes it (:attr:`supports_band`) against exact oracles: a band of 0 is the last
sample held (the stream with its NaNs forward-filled), a band no prediction leaves is
``nan_policy="predict"``; streaming, one-sample steps, channels and the state round trip equal
one batch; the methods that do not take it refuse it by name.
"""

import json
import math

import numpy as np
import pytest

import sihd
from sihd.signals.events import send_on_delta

from test_contract import CLASSES, H, _signal, typical

#: the methods that take band= (the kernel schemes); the others refuse it (test_band_is_checked_when_made)
BANDED = [c for c in CLASSES if c.supports_band]


@pytest.fixture(params=BANDED, ids=lambda c: c.method, scope="module")
def made(request):
    cls = request.param
    return cls, typical(cls)


def sent(n=400, delta=0.05, m=None):
    """A send-on-delta stream on the regular grid: the samples sent, NaN elsewhere (channel j scaled)."""
    y = _signal(n)
    ev = send_on_delta(y, delta, h=H)
    grid = ev.grid()
    assert 0.05 < ev.rate < 0.8  # some samples sent, some not
    return grid if m is None else np.column_stack([grid * (1 + j) for j in range(m)])


def forward_filled(g):
    out = g.copy()
    for k in range(1, out.shape[0]):
        nan = np.isnan(out[k])
        out[k, nan] = out[k - 1, nan]
    return out


def banded(made):
    return made


def test_the_kernel_schemes_take_a_band():
    from sihd.schemes._kernel import KernelScheme

    assert len(BANDED) >= 15 and all(issubclass(c, KernelScheme) for c in BANDED)
    assert {"sihd1", "sihd2", "sihd3", "levant", "kalman_ca"} <= {c.method for c in BANDED}


def test_a_band_of_zero_holds_the_last_sample_sent(made):
    cls, prm = banded(made)
    g = sent(m=3)
    got = cls(h=H, nan_policy="predict", band=0.0, **prm).process(g).x
    want = cls(h=H, **prm).process(forward_filled(g)).x
    np.testing.assert_array_equal(got, want)


def test_a_band_the_prediction_never_leaves_is_the_prediction(made):
    cls, prm = banded(made)
    g = sent()
    got = cls(h=H, nan_policy="predict", band=1e300, **prm).process(g).x
    want = cls(h=H, nan_policy="predict", **prm).process(g).x
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("band", [1e-4, 0.5])
def test_a_missing_sample_is_the_step_on_the_clipped_prediction(made, band):
    """The definition, step by step: after a prefix, a NaN sample is predicted while the step's own
    prediction z1 of it is within band of the last sample sent v, and otherwise gives what the step
    gives on z1 clipped to [v - band, v + band]."""
    cls, prm = banded(made)
    y = _signal(120)
    clipped = 0
    for k in (5, 40, 119):  # the NaN at sample k
        prefix = y[:k]
        a = cls(h=H, nan_policy="predict", band=band, **prm)
        a.process(prefix)
        got = a.step(math.nan)
        probe = cls(h=H, nan_policy="predict", **prm)  # the prediction of a missing sample, without band
        probe.process(prefix)
        predicted = probe.step(math.nan)
        b = cls(h=H, nan_policy="predict", band=band, **prm)
        b.process(prefix)
        # the value the step compares the sample with: the state's x1 where the state predicts the
        # next sample, else the prediction's
        z1 = b.estimate[0] if b.kernel.prior else predicted[0]
        v = prefix[-1]
        if v - band < z1 < v + band:
            assert got == predicted
        else:
            clipped += 1
            assert got == b.step(min(max(z1, v - band), v + band))
    if cls.method in ("sihd2", "sihd3", "sihd4"):
        # a band narrower than one period of motion binds every time, a wide one never
        assert clipped == (3 if band < 1e-3 else 0)


def test_streaming_steps_channels_and_state_equal_one_batch(made):
    cls, prm = banded(made)
    g = sent(m=5)
    mk = dict(h=H, nan_policy="predict", band=0.02, **prm)
    whole = cls(**mk).process(g).x
    for j in range(5):  # each channel as its own stream (five channels run four at a time, then one)
        np.testing.assert_array_equal(cls(**mk).process(g[:, j]).x, whole[:, j])
    d = cls(**mk)
    parts = [d.process(g[:3]).x, d.process(g[3:4]).x]
    d = sihd.from_state(json.loads(json.dumps(d.state)))  # the last sample sent travels with the state
    assert d.band == 0.02 and d.state["sent"] is not None
    parts += [d.process(g[4:250]).x, d.process(g[250:]).x]
    np.testing.assert_array_equal(np.concatenate(parts), whole)
    one = cls(**mk)
    steps = np.array([one.step(float(v)) for v in g[:, 0]])
    np.testing.assert_array_equal(steps, whole[:, 0])


def test_a_stream_starting_before_its_first_sample_starts_there(made):
    cls, prm = banded(made)
    g = sent()
    late = np.concatenate([np.full(7, np.nan), g])
    mk = dict(h=H, nan_policy="predict", band=0.02, **prm)
    np.testing.assert_array_equal(cls(**mk).process(late).x[7:], cls(**mk).process(g).x)


def test_band_is_checked_when_made():
    mk = dict(h=H, alpha=0.8, mu=1.0, theta1=0.5, theta2=0.5)
    with pytest.raises(ValueError, match=r"band=-1 is out of range"):
        sihd.SIHD2(nan_policy="predict", band=-1, **mk)
    with pytest.raises(ValueError, match=r"band=inf is out of range"):
        sihd.SIHD2(nan_policy="predict", band=math.inf, **mk)
    with pytest.raises(ValueError, match=r"band=0.1 needs nan_policy='predict'.*'raise'"):
        sihd.SIHD2(band=0.1, **mk)
    with pytest.raises(TypeError, match="band"):
        sihd.SIHD2(nan_policy="predict", band="0.1", **mk)
    refused = [c for c in sihd.methods.REGISTRY.values() if not c.supports_band]
    assert refused, "every method takes band=: the refusal is not tested"
    for cls in refused:
        with pytest.raises(ValueError, match=rf"{cls.__name__} does not take band="):
            cls(h=H, nan_policy="predict", band=0.1)
    assert repr(sihd.SIHD2(nan_policy="predict", band=0.25, **mk)).endswith("nan_policy='predict', band=0.25)")


def _split_equals_whole(cls, prm, y, cuts, **kw):
    whole = cls(h=H, **kw, **prm).process(y).x
    d = cls(h=H, **kw, **prm)
    parts = [d.process(y[a:b]).x for a, b in zip((0, *cuts), (*cuts, y.shape[0]))]
    np.testing.assert_array_equal(np.concatenate(parts), whole)
    one = cls(h=H, **kw, **prm)
    np.testing.assert_array_equal(np.array([one.step(float(v)) for v in y]), whole)


@pytest.mark.parametrize("name", ["sihd2", "sihd3", "levant"])
def test_consecutive_samples_then_gaps_in_steps_blocks_and_the_start_up_fit(name):
    """Runs of samples sent one after the other, then gaps: step() (which runs through process() with a
    band), blocks cut anywhere and the start-up fit (init="fit") all keep the last sample sent."""
    cls = sihd.methods.REGISTRY[name]
    prm = typical(cls)
    y = _signal(200)
    y[[7, 8, 9, 30, 31, 32, 33, 90, 150, 151]] = np.nan
    y[40:80] = np.nan
    for kw in (dict(nan_policy="predict", band=1e-3), dict(nan_policy="predict", band=1e-3, init="fit",
                                                              init_samples=6)):
        for cuts in ((1,), (2, 4, 5, 6, 41), (8, 100)):
            _split_equals_whole(cls, prm, y, cuts, **kw)


def test_a_stream_started_from_given_estimates_is_within_band_of_the_given_x1():
    """reset(x1=...) before NaN samples: the band is around the x1 given, however the blocks are cut."""
    cls = sihd.methods.REGISTRY["sihd3"]
    y = np.full(20, np.nan)
    y[15] = 1.3
    for cut in (1, 10, 16):
        a = cls(h=H, nan_policy="predict", band=0.05)
        a.reset(x1=1.0, x2=100.0)
        b = cls(h=H, nan_policy="predict", band=0.05)
        b.reset(x1=1.0, x2=100.0)
        np.testing.assert_array_equal(np.concatenate([a.process(y[:cut]).x, a.process(y[cut:]).x]),
                                      b.process(y).x)
    # until the sample at 15 the band around the given x1 stops the drift of the given slope of 100:
    # each prediction that leaves it is corrected toward its edge (without band x1 reaches 2.4)
    c = cls(h=H, nan_policy="predict", band=0.05)
    c.reset(x1=1.0, x2=100.0)
    est = c.process(y[:15]).x
    assert np.max(np.abs(est[:, 0] - 1.0)) < 2 * 0.05 and abs(est[-1, 1]) < 10.0
    free = cls(h=H, nan_policy="predict")
    free.reset(x1=1.0, x2=100.0)
    assert free.process(y[:15]).x[-1, 0] > 2.0


def test_channels_with_their_own_gaps_equal_separate_streams():
    cls = sihd.methods.REGISTRY["sihd2"]
    prm = typical(cls)
    rng = np.random.default_rng(3)
    Y = np.column_stack([_signal(300) * (1 + j) for j in range(7)])
    Y[rng.random(Y.shape) < 0.5] = np.nan
    Y[0] = _signal(1)[0]  # every channel starts at its first row
    mk = dict(h=H, nan_policy="predict", band=0.01, **prm)
    both = cls(**mk).process(Y).x
    for j in range(7):
        np.testing.assert_array_equal(cls(**mk).process(Y[:, j]).x, both[:, j])


def test_a_state_with_a_bad_last_sample_sent_is_refused():
    d = sihd.SIHD2(h=H, alpha=0.8, mu=1.0, theta1=0.5, theta2=0.5, nan_policy="predict", band=0.1)
    d.process(np.array([0.1, 0.2, np.nan]))
    st = json.loads(json.dumps(d.state))
    assert st["sent"] == [0.2]
    for bad in ([float("nan")], "x", [0.1, 0.2], None):
        with pytest.raises(ValueError, match=r"state\['sent'\]"):
            sihd.from_state({**st, "sent": bad})
