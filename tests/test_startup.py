"""The start-up fit (``init="fit"``) over every method: causal, streaming equals batch, state round trip."""

import json

import numpy as np
import pytest

import sihd
from sihd.methods import REGISTRY

from test_contract import H, _signal, made  # noqa: F401  (made: the contract test's fixture, every method)


def test_streaming_equals_batch_equals_blocks(made):
    cls, prm = made
    y = _signal(120)
    k = 9
    whole = cls(h=H, init="fit", init_samples=k, **prm).process(y).x
    d = cls(h=H, init="fit", init_samples=k, **prm)
    steps = np.array([d.step(float(v)) for v in y])
    np.testing.assert_array_equal(steps, whole)
    d = cls(h=H, init="fit", init_samples=k, **prm)
    parts = [d.process(y[:4]).x, d.process(y[4:5]).x]
    d = sihd.from_state(json.loads(json.dumps(d.state)))  # resumed within the start-up
    parts += [d.process(y[5:30]).x, d.process(y[30:]).x]
    np.testing.assert_array_equal(np.concatenate(parts), whole)
    # causal: the first j samples' estimates do not depend on the later ones
    y2 = y.copy()
    y2[k // 2:] += 1.0
    early = cls(h=H, init="fit", init_samples=k, **prm).process(y2).x
    np.testing.assert_array_equal(early[: k // 2], whole[: k // 2])


def test_channels_equal_separate_runs(made):
    cls, prm = made
    Y = _signal(80, m=3)
    both = cls(h=H, init="fit", **prm).process(Y).x
    for j in range(3):
        one = cls(h=H, init="fit", **prm).process(Y[:, j]).x
        np.testing.assert_array_equal(both[:, j], one)


def test_the_first_sample_is_the_default_start(made):
    # one sample fits a constant: the same state as init="first"
    cls, prm = made
    y = _signal(50)
    a = cls(h=H, init="fit", **prm).process(y[:1]).x
    b = cls(h=H, **prm).process(y[:1]).x
    np.testing.assert_array_equal(a, b)


def test_start_holds_the_starts_keyword_arguments(made):
    cls, prm = made
    y = _signal(60)
    assert cls(h=H, **prm).start == {}
    d = cls(h=H, init="fit", init_samples=7, **prm)
    assert d.start == {"init": "fit", "init_samples": 7}
    e = cls(h=H, init="fit", init_samples=7, **prm)
    e.process(y[:3])
    assert "start_up" in e.state and e.start == {"init": "fit", "init_samples": 7}  # state adds to a copy
    assert cls(h=H, init="fit", **prm).start == {"init": "fit", "init_samples": 10 * d.n_estimates}
    # the parameters and the start rebuild the same stream
    again = cls(**d.params, **d.start)
    np.testing.assert_array_equal(again.process(y).x, d.process(y).x)
    assert repr(again) == repr(d) and "init_samples=7" in repr(d)


def test_reset_values_replace_the_fit():
    y = _signal(200)
    d = sihd.SIHD2(h=H, init="fit", theta1=0.5, theta2=0.5)
    d.reset(x1=y[0], x2=0.0)
    np.testing.assert_array_equal(d.process(y).x, sihd.SIHD2(h=H, theta1=0.5, theta2=0.5).process(y).x)


def test_options_are_validated():
    with pytest.raises(ValueError, match=r"init='zero' is not allowed: init must be one of \['first', 'fit'\]"):
        sihd.SIHD2(h=H, init="zero")
    with pytest.raises(ValueError, match="init_samples=5 is not allowed with init='first'"):
        sihd.SIHD2(h=H, init_samples=5)
    with pytest.raises(ValueError, match=r"init_samples=0 is out of range: init_samples must be an integer in \[1"):
        sihd.SIHD2(h=H, init="fit", init_samples=0)
    with pytest.raises(TypeError, match="init_samples=2.0"):
        sihd.SIHD2(h=H, init="fit", init_samples=2.0)
    assert sihd.SIHD2(h=H, init="fit").init_samples == 20
    assert sihd.make("sihd3", H, init="fit").init_samples == 30
    assert sihd.SIHD2(h=H).init == "first" and sihd.SIHD2(h=H).init_samples is None
    # the default start keeps its state unchanged
    assert "init" not in sihd.SIHD2(h=H).state


def test_bad_samples_in_the_start_up_leave_the_stream_as_it_was():
    y = _signal(30)
    d = sihd.SIHD2(h=H, init="fit", init_samples=10, theta1=0.5, theta2=0.5)
    d.process(y[:3])
    before = d.state
    bad = y[3:8].copy()
    bad[2] = np.inf
    with pytest.raises(ValueError, match=r"y\[2\]=inf is infinite"):
        d.process(bad)
    assert d.state == before
    bad[2] = np.nan
    with pytest.raises(ValueError, match=r"y\[2\]=nan is NaN; pass nan_policy='predict'"):
        d.process(bad)
    assert d.state == before
    p = sihd.SIHD2(h=H, init="fit", init_samples=10, nan_policy="predict", theta1=0.5, theta2=0.5)
    p.process(y[:3])
    out = p.process(bad).x
    assert np.all(np.isfinite(out))


def test_irregular_times_in_the_start_up():
    rng = np.random.default_rng(2)
    t = np.cumsum(np.r_[0.0, rng.uniform(0.5, 1.5, 199)]) * H
    y = 3.0 * t
    d = sihd.SIHD2(h=H, init="fit", init_samples=10, theta1=0.9, theta2=0.9)
    est = d.process(y, t)
    # a ramp: the fit gives its slope from the second sample on, and the scheme keeps it. Each y = 3t
    # is rounded by up to half an ulp of max|y|, and a slope divides such roundings by a step of at
    # least min(dt): relative to the slope 3, spacing(max|y|)/(3*min(dt)) = 3.3e-14 (the recursion
    # contracts, theta = 0.9); twice that (measured 2.3e-14)
    rtol = 2 * np.spacing(np.max(np.abs(y))) / (3.0 * np.min(np.diff(t)))
    np.testing.assert_allclose(est.x2[1:], 3.0, rtol=rtol, atol=0)
    d2 = sihd.SIHD2(h=H, init="fit", init_samples=10, theta1=0.9, theta2=0.9)
    steps = np.array([d2.step(float(v), float(s)) for v, s in zip(y, t)])
    np.testing.assert_array_equal(steps, est.x)


def test_the_start_up_transient_is_smaller():
    # SIHD-2 with a long memory: from x2 = 0 the first 100 samples are far off; from the fit they are not
    rng = np.random.default_rng(0)
    h = 2e-3
    t = np.arange(3000) * h
    x = 5.0 * np.sin(3.0 * t) + t
    dx = 15.0 * np.cos(3.0 * t) + 1.0
    y = x + 0.05 * np.std(x) * rng.standard_normal(t.size)
    p = dict(alpha=0.507, mu=0.0105, theta1=0.989, theta2=0.496)
    rms = lambda v, s: float(np.sqrt(np.mean((v[s] - dx[s]) ** 2)))  # noqa: E731
    first = sihd.SIHD2(h=h, **p).process(y).x2
    fit = sihd.SIHD2(h=h, init="fit", **p).process(y).x2
    # accuracy figures of this seeded record, not rounding: measured ratios 0.62, 0.16 and 0.92
    assert rms(fit, slice(0, 100)) < 0.75 * rms(first, slice(0, 100))
    assert rms(fit, slice(100, 200)) < 0.3 * rms(first, slice(100, 200))
    assert rms(fit, slice(1000, None)) <= 1.05 * rms(first, slice(1000, None))  # no harm later


def test_leading_nan_then_the_fit(made):
    """nan_policy="predict": rows of NaN before the first sample give NaN, and from that sample on
    the stream is, bit for bit, one started there, in one block, in blocks and sample by sample."""
    cls, prm = made
    y = _signal(90)
    y[:4] = np.nan
    y[20] = np.nan  # a NaN inside the start-up fit is predicted, as in a stream without the leading NaN
    k = 9

    def fresh():
        return cls(h=H, init="fit", init_samples=k, nan_policy="predict", **prm)

    whole = fresh().process(y).x
    assert np.all(np.isnan(whole[:4]))
    np.testing.assert_array_equal(whole[4:], fresh().process(y[4:]).x)
    assert np.all(np.isfinite(whole[4:]))
    d = fresh()
    parts = [d.process(y[:2]).x, d.process(y[2:6]).x, d.process(y[6:]).x]
    np.testing.assert_array_equal(np.concatenate(parts), whole)
    d = fresh()
    np.testing.assert_array_equal(np.array([d.step(float(v)) for v in y]), whole)
    if cls.supports_irregular:
        t = H * np.arange(y.size) * (1.0 + 0.01 * np.sin(np.arange(y.size)))
        np.testing.assert_array_equal(fresh().process(y, t).x[4:], fresh().process(y[4:], t[4:]).x)


def test_channels_starting_in_different_rows_are_refused_with_the_fit():
    Y = np.stack([_signal(40), _signal(40)], axis=1)
    Y[:3, 1] = np.nan
    Y[:2, 0] = np.nan
    d = sihd.SIHD2(h=H, init="fit", nan_policy="predict")
    with pytest.raises(ValueError, match=r"channel 1 of y has its first sample in row 3, channel 0 in row 2"):
        d.process(Y)
    with pytest.raises(ValueError, match=r"channel 1 of y has its first sample in no row of this block, channel 0 in row 2"):
        sihd.SIHD2(h=H, init="fit", nan_policy="predict").process(np.c_[Y[:, 0], np.full(40, np.nan)])
    Y[:3, 0] = np.nan  # the same first row: the stream starts there
    np.testing.assert_array_equal(d.process(Y).x[3:], sihd.SIHD2(h=H, init="fit").process(Y[3:]).x)


def test_a_first_block_that_fails_leaves_the_stream_unstarted(made):
    """An exception leaves the stream as it was, the very first block included: not started, so that the
    next block starts it from its own first sample."""
    cls, prm = made
    y = _signal(40)
    bad = y.copy()
    bad[5] = np.inf
    for kw, block in ((dict(), bad), (dict(nan_policy="predict"), np.column_stack([bad, np.r_[np.nan, y[1:]]]))):
        d = cls(h=H, **kw, **prm)
        with pytest.raises(ValueError, match="infinite"):
            d.process(block)
        assert d.channels is None
        good = y if block.ndim == 1 else np.column_stack([y, y])
        np.testing.assert_array_equal(d.process(good).x, cls(h=H, **kw, **prm).process(good).x)


# ------------------------------------------------------------------ the fit's derivatives shrunk by the noise
def test_noise_shrunk_fit_streaming_equals_batch_and_is_causal(made):
    cls, prm = made
    y = _signal(120) + 0.05 * np.random.default_rng(2).standard_normal(120)
    kw = dict(init="fit", init_samples=9, init_noise=0.05)
    whole = cls(h=H, **kw, **prm).process(y).x
    d = cls(h=H, **kw, **prm)
    np.testing.assert_array_equal(np.array([d.step(float(v)) for v in y]), whole)
    d = cls(h=H, **kw, **prm)
    parts = [d.process(y[:4]).x]
    state = json.loads(json.dumps(d.state))
    assert state["init_noise"] == 0.05
    d = sihd.from_state(state)  # resumed within the start-up
    parts += [d.process(y[4:30]).x, d.process(y[30:]).x]
    np.testing.assert_array_equal(np.concatenate(parts), whole)
    y2 = y.copy()
    y2[4:] += 1.0
    np.testing.assert_array_equal(cls(h=H, **kw, **prm).process(y2).x[:4], whole[:4])
    # no noise level, or 0: the fit as it is
    plain = cls(h=H, init="fit", init_samples=9, **prm).process(y).x
    np.testing.assert_array_equal(cls(h=H, init="fit", init_samples=9, init_noise=0.0, **prm).process(y).x, plain)
    # the shrinkage changes the start-up of every method whose step reads the derivatives of its start: not the
    # zero differentiator (x2 = 0) nor the implicit Levant scheme (its step sets x2 from the sample)
    assert np.array_equal(whole, plain) == (cls.method in ("zero", "implicit_levant"))
    assert cls(h=H, **kw, **prm).start == {"init": "fit", "init_samples": 9, "init_noise": 0.05}


def test_noise_shrunk_fit_is_the_positive_part_rule():
    """Each derivative x_q = g_q . y of the fit becomes x_q max(0, 1 - sigma^2 |g_q|^2 / x_q^2): checked against
    the weights g_q measured by fitting unit samples (the fit is linear in y)."""
    from sihd._startup import start_fit

    rng = np.random.default_rng(7)
    h, k, sigma = 0.01, 4, 0.02
    checked = 0
    for npts in (2, 3, 5, 12, 30):
        rows = 0.3 * np.arange(npts) * h + 1.5 * (np.arange(npts) * h) ** 2 + sigma * rng.standard_normal(npts)
        buf = [(np.array([v]), None) for v in rows]
        plain = np.array(start_fit(buf, h, k, 0))[:, 0]
        shrunk = np.array(start_fit(buf, h, k, 0, sigma=sigma))[:, 0]
        g = np.array([np.array(start_fit([(np.array([float(i == j)]), None) for j in range(npts)], h, k, 0))[:, 0]
                      for i in range(npts)]).T  # (k, npts): the weights of each value
        np.testing.assert_allclose(g @ rows, plain, rtol=1e-9, atol=1e-9 * np.abs(plain).max())
        assert shrunk[0] == plain[0]  # the value itself is not shrunk
        for q in range(1, k):
            var = sigma ** 2 * float(np.sum(g[q] ** 2))
            want = plain[q] * max(0.0, 1.0 - var / plain[q] ** 2) if plain[q] != 0.0 else 0.0
            assert shrunk[q] == pytest.approx(want, rel=1e-9, abs=1e-12 * abs(plain[q]))
            checked += 1
        if npts <= 3:  # two or three noisy samples: the higher derivatives do not stand out of their noise
            assert shrunk[2] == 0.0 and shrunk[3] == 0.0
    assert checked == 15


def test_noise_shrunk_fit_options_are_validated():
    with pytest.raises(ValueError, match="init_noise=0.1 is not allowed with init='first'"):
        sihd.SIHD2(h=H, init_noise=0.1)
    with pytest.raises(ValueError, match=r"init_noise=-1.0 is out of range"):
        sihd.SIHD2(h=H, init="fit", init_noise=-1.0)
    with pytest.raises(ValueError, match=r"init_noise=inf is out of range"):
        sihd.SIHD2(h=H, init="fit", init_noise=float("inf"))
    with pytest.raises(ValueError, match=r"init_noise=nan"):
        sihd.SIHD2(h=H, init="fit", init_noise=float("nan"))
    assert sihd.SIHD2(h=H, init="fit").init_noise is None


def test_noise_shrunk_fit_is_the_state_a_stream_starts_from():
    """At the second sample the fit is the line through two samples: with a noise level far above its slope's,
    the state is the fit's value with x2 = 0, and the sample is run from there."""
    from sihd._startup import start_fit

    y = np.array([0.3, 0.31, 0.33])
    d = sihd.SIHD2(h=H, init="fit", init_samples=5, init_noise=10.0, theta1=0.5, theta2=0.5)
    got = d.process(y[:2]).x[1]
    vals = start_fit([(np.array([v]), None) for v in y[:2]], H, 2, d.reset_at, sigma=10.0)
    assert vals[1][0] == 0.0 and start_fit([(np.array([v]), None) for v in y[:2]], H, 2, d.reset_at)[1][0] != 0.0
    e = sihd.SIHD2(h=H, theta1=0.5, theta2=0.5)
    e.reset(x1=float(vals[0][0]), x2=0.0)
    np.testing.assert_array_equal(got, e.process(y[1:2]).x[0])


def test_noise_shrunk_fit_is_safe_at_any_scale():
    """The shrinkage is formed as ratios: a huge or tiny scale of y and sigma gives the same start-up fit."""
    from sihd._startup import start_fit

    y = np.array([0.0, 1.0, 2.0, 3.0, 4.5])
    base = np.array(start_fit([(np.array([v]), None) for v in y], H, 3, 0, sigma=0.3))[:, 0]
    assert np.all(np.isfinite(base)) and base[1] != 0.0
    for scale in (1e150, 1e-150):
        got = np.array(start_fit([(np.array([v * scale]), None) for v in y], H, 3, 0, sigma=0.3 * scale))[:, 0]
        np.testing.assert_allclose(got / scale, base, rtol=1e-12)
    with np.errstate(all="raise"):  # no overflow, no invalid operation, whatever the noise level
        huge = np.array(start_fit([(np.array([v]), None) for v in y], H, 3, 0, sigma=1e300))[:, 0]
    assert huge[1] == 0.0 and huge[2] == 0.0 and np.isfinite(huge[0])


def test_offline_estimate_takes_the_noise_level():
    import sihd.offline as so

    y = _signal(200) + 0.05 * np.random.default_rng(3).standard_normal(200)
    for causal in (True, False):
        a = so.estimate(y, H, "sihd2", causal=causal, init="fit", init_samples=10, init_noise=0.05,
                        theta1=0.5, theta2=0.5).x2
        b = so.estimate(y, H, "sihd2", causal=causal, init="fit", init_samples=10, theta1=0.5, theta2=0.5).x2
        assert not np.array_equal(a, b)
    c = so.estimate(y, H, "sihd2", causal=True, init="fit", init_samples=10, init_noise=0.05, theta1=0.5, theta2=0.5)
    d = sihd.SIHD2(h=H, init="fit", init_samples=10, init_noise=0.05, theta1=0.5, theta2=0.5)
    from sihd.offline import at_samples
    np.testing.assert_array_equal(c.x, at_samples(d, d.process(y).x, None))
    with pytest.raises(ValueError, match="init_noise=0.1 is not allowed with init='first'"):
        so.estimate(y, H, "sihd2", init="first", init_noise=0.1)
