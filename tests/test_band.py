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

from test_contract import H, _signal, made  # noqa: F401  (made: the contract test's fixture, every method)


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
    cls, prm = made
    if not cls.supports_band:
        pytest.skip(f"{cls.__name__} does not take band=")
    return cls, prm


def test_a_band_of_zero_holds_the_last_sample_sent(made):
    cls, prm = banded(made)
    g = sent(m=3)
    got = cls(h=H, nan_policy="predict", band=0.0, **prm).process(g).x
    want = cls(h=H, **prm).process(forward_filled(g)).x
    np.testing.assert_array_equal(got, want)


def test_a_band_the_prediction_never_leaves_is_the_prediction(made):
    """For the semi-implicit homogeneous schemes bit for bit: their step's innovation on a sample equal
    to its own prediction is exactly 0, and no correction is made. (Other schemes form their estimate
    from the sample in other ways, e.g. a difference quotient, equal to the prediction only to rounding;
    the step-by-step definition above holds for every scheme.)"""
    cls, prm = banded(made)
    if not cls.semi_implicit_homogeneous:
        pytest.skip(f"{cls.__name__}: the prediction is reproduced to rounding only")
    g = sent()
    got = cls(h=H, nan_policy="predict", band=1e300, **prm).process(g).x
    want = cls(h=H, nan_policy="predict", **prm).process(g).x
    np.testing.assert_array_equal(got, want)


def test_a_missing_sample_is_the_step_on_the_clipped_prediction(made):
    """The definition, step by step: after a prefix, a NaN sample gives what the step gives on the
    prediction of that sample clipped to [v - band, v + band], v the last sample sent."""
    cls, prm = banded(made)
    y = _signal(120)
    band = 1e-4
    clipped = 0
    for k in (5, 40, 119):  # the NaN at sample k
        prefix = y[:k]
        a = cls(h=H, nan_policy="predict", band=band, **prm)
        a.process(prefix)
        got = a.step(math.nan)
        b = cls(h=H, nan_policy="predict", band=band, **prm)
        b.process(prefix)
        if b.kernel.prior:  # the state predicts the next sample: its x1
            z1 = b.estimate[0]
        else:  # the prediction of a missing sample, without band
            probe = cls(h=H, nan_policy="predict", **prm)
            probe.process(prefix)
            z1 = probe.step(math.nan)[0]
        v = prefix[-1]
        p = min(max(z1, v - band), v + band)
        clipped += p != z1
        assert got == b.step(p)
    if cls.method in ("sihd2", "sihd3", "sihd4"):
        assert clipped == 3  # the band is narrower than one period of motion: it binds every time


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


def test_the_c_export_refuses_a_band():
    from sihd.export_c import generate_c

    d = sihd.SIHD2(h=H, alpha=0.8, mu=1.0, theta1=0.5, theta2=0.5, nan_policy="predict", band=0.1)
    with pytest.raises(ValueError, match=r"band=0.1 cannot be exported to C"):
        generate_c(d)
    generate_c(sihd.SIHD2(h=H, alpha=0.8, mu=1.0, theta1=0.5, theta2=0.5, nan_policy="predict"))
