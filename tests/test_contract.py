"""One contract over every method of sihd.METHODS: a method is checked by being registered.

For each class of the registry: streaming equals batch equals blocks, bit for
bit; channels equal separate runs; the state survives a JSON round trip and
the stream resumes exactly; NaN samples follow ``nan_policy``; bad parameters
and bad samples raise errors that name them; what the class declares (label,
search space, C export, PyNumDiff bounds) is usable.

Each check is a function ``check_*(cls, prm)`` of a class and its typical
parameters (:func:`typical`), listed in :data:`CHECKS`; the tests below run
them on every registered class, and :func:`check_all` runs them on any class
(tests/test_toy_method.py, on a method registered by the test itself).
"""

import json
import math

import numpy as np
import pytest

import sihd
from sihd.methods import REGISTRY

H = 1e-3
CLASSES = list(REGISTRY.values())


def _signal(n=400, seed=0, m=None):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * H
    y = np.sin(2 * np.pi * 3.0 * t) + 0.01 * rng.standard_normal(n)
    if m is None:
        return y
    return np.column_stack([y * (1 + j) + 0.001 * j for j in range(m)])


def typical(cls):
    """A parameter set of the class at period H: the middle of its search space (log-mid for log scales)."""
    sp = cls.search_space
    if sp is None:
        return {}
    from sihd.tuning import get_space

    sp = get_space(cls.method, h=H)
    prm = cls.from_search(sp.middle())
    # the middle of a search space is a usable candidate: it runs on the test signal (an error here,
    # an overflow included, is a failure of the space's declaration, not a point to skip)
    cls(h=H, **prm).process(_signal())
    return {k: v for k, v in prm.items() if k in cls.param_ranges}


@pytest.fixture(params=CLASSES, ids=lambda c: c.method, scope="module")
def made(request):
    cls = request.param
    return cls, typical(cls)


def check_declares_itself(cls, prm):
    assert REGISTRY[cls.method] is cls and isinstance(cls.label, str) and cls.label
    assert cls.n_estimates >= 2
    if cls.__module__.split(".")[0] == "sihd":
        # among the package's classes the semi-implicit homogeneous ones (the benchmark's SIHD family)
        # are exactly SIHD-1, SIHD-2 and SIHD-n of every order
        from sihd.schemes.paper import SIHD1, SIHD2
        from sihd.schemes.sihdn import SIHD_N_CLASSES, SIHDN

        assert cls.semi_implicit_homogeneous is (cls in (SIHD1, SIHD2, SIHDN, *SIHD_N_CLASSES)), cls.method
    else:
        assert isinstance(cls.semi_implicit_homogeneous, bool)
    for name in cls.defaults:
        assert name in cls.param_ranges
    d = cls(h=H, **prm)
    for k, v in prm.items():  # what was given is kept (a scalar gain given for every row stands for all)
        got = d.params[k]
        assert got == v or (isinstance(got, tuple) and np.size(v) == 1 and set(got) == {float(np.ravel(v)[0])})
    assert cls(**d.params).params == d.params  # the parameters rebuild the same object
    if cls.kernel is not None:
        assert sihd.kernels.registered(cls.kernel) is cls.kernel
    if cls.pynumdiff_space is not None:
        seeds, bounds = cls.pynumdiff_space
        assert set(seeds) == set(bounds) and set(seeds) <= set(cls.param_ranges)


def check_streaming_equals_batch_equals_blocks(cls, prm):
    y = _signal()
    whole = cls(h=H, **prm).process(y)
    d = cls(h=H, **prm)
    parts = [d.process(y[a:b]) for a, b in ((0, 1), (1, 150), (150, 151), (151, 400))]
    np.testing.assert_array_equal(np.concatenate([p.x for p in parts]), whole.x)
    d = cls(h=H, **prm)
    steps = np.array([d.step(float(v)) for v in y])
    np.testing.assert_array_equal(steps, whole.x)
    assert whole.x.shape == (400, cls.n_estimates) and whole.x.dtype == np.float64
    x1, x2, *rest = whole  # an estimate unpacks into its components
    np.testing.assert_array_equal(x2, whole.x2)
    assert len(rest) == cls.n_estimates - 2


def check_steps_mixed_with_blocks(cls, prm):
    y = _signal()
    whole = cls(h=H, **prm).process(y)
    d = cls(h=H, **prm)
    got = [d.process(y[:10]).x]
    got += [np.array([d.step(float(v)) for v in y[10:20]])]
    st = json.loads(json.dumps(d.state))
    got += [d.process(y[20:30]).x]
    got += [np.array([d.step(float(v)) for v in y[30:40]])]
    np.testing.assert_array_equal(np.concatenate(got), whole.x[:40])
    resumed = sihd.from_state(st)
    np.testing.assert_array_equal(resumed.process(y[20:]).x, whole.x[20:])


def check_channels_equal_separate_runs(cls, prm):
    Y = _signal(m=5)
    multi = cls(h=H, **prm).process(Y)
    assert multi.x.shape == (400, 5, cls.n_estimates)
    for j in range(5):
        np.testing.assert_array_equal(multi.x[:, j], cls(h=H, **prm).process(Y[:, j]).x)
    d = cls(h=H, **prm)
    d.process(Y[:7])
    steps = [d.step(Y[k]) for k in range(7, 12)]
    np.testing.assert_array_equal(np.array(steps[-1]).T, multi.x[11])


def check_nan_policy(cls, prm):
    y = _signal()
    y[100] = np.nan
    with pytest.raises(ValueError, match=r"y\[100\]=nan is NaN"):
        cls(h=H, **prm).process(y)
    est = cls(h=H, nan_policy="predict", **prm).process(y)
    assert np.all(np.isfinite(est.x))
    clean = cls(h=H, **prm).process(y[:100])
    np.testing.assert_array_equal(est.x[:100], clean.x)
    y[100] = np.inf
    with pytest.raises(ValueError, match=r"y\[100\]=inf is infinite"):
        cls(h=H, nan_policy="predict", **prm).process(y)
    with pytest.raises(ValueError, match="the first sample"):
        cls(h=H, **prm).process(np.array([np.nan, 1.0]))
    with pytest.raises(ValueError, match="the first sample"):
        cls(h=H, nan_policy="predict", **prm).process(np.array([np.inf, 1.0]))
    # with "predict" a stream may begin with NaN: it starts at its first sample, bit for bit
    z = _signal()
    z[:3] = np.nan
    late = cls(h=H, nan_policy="predict", **prm).process(z)
    assert np.isnan(late.x[:3]).all()
    np.testing.assert_array_equal(late.x[3:], cls(h=H, nan_policy="predict", **prm).process(z[3:]).x)
    Z = np.column_stack([z, _signal()])  # a channel that starts later than another
    both = cls(h=H, nan_policy="predict", **prm).process(Z)
    np.testing.assert_array_equal(both.x[:, 0], late.x)
    np.testing.assert_array_equal(both.x[:, 1], cls(h=H, nan_policy="predict", **prm).process(_signal()).x)
    d = cls(h=H, **prm)
    d.step(0.5)
    with pytest.raises(ValueError, match="is NaN"):
        d.step(math.nan)
    d.step(0.6)  # the stream goes on after a refused sample


def check_bad_parameters_are_named(cls, prm):
    with pytest.raises(TypeError, match=r"unknown parameter\(s\) \['no_such_parameter'\]"):
        cls(h=H, no_such_parameter=1.0, **prm)
    with pytest.raises(ValueError, match=r"h=-1.0 is out of range"):
        cls(h=-1.0, **prm)
    for name, rng in cls.param_ranges.items():
        if isinstance(rng, sihd._validation.Choice):
            with pytest.raises(ValueError, match=rf"{name}='no such choice' is not allowed"):
                cls(h=H, **{**prm, name: "no such choice"})
            continue
        if isinstance(rng, sihd._validation.Vector):
            rng = rng.elem
            if not math.isfinite(rng.lo):
                continue
            with pytest.raises(ValueError, match=rf"{name}\[0\]={rng.lo - 1.0!r} is out of range"):
                cls(h=H, **{**prm, name: [rng.lo - 1.0]})
            continue
        bad = rng.hi + 1.0 if math.isfinite(rng.hi) else (rng.lo - 1.0 if math.isfinite(rng.lo) else None)
        if bad is None:
            continue
        if rng.integer:
            bad = int(bad)
        with pytest.raises(ValueError, match=rf"{name}={bad!r} is out of range"):
            cls(h=H, **{**prm, name: bad})


def check_regular_timestamps_equal_no_timestamps(cls, prm):
    y = _signal()
    if not cls.supports_irregular:
        with pytest.raises(ValueError, match="needs regular sampling"):
            cls(h=H, **prm).process(y, np.arange(y.size) * H)
        return
    t = np.arange(y.size) * 2.0**-10  # exact multiples: every step is exactly h
    h = 2.0**-10
    np.testing.assert_array_equal(cls(h=h, **prm).process(y, t).x, cls(h=h, **prm).process(y).x)


def check_declared_spaces_and_exports_work(cls, prm):
    if cls.search_space is not None:
        r = sihd.tune(cls.method, _signal(600), H, reference=2 * np.pi * 3.0 * np.cos(2 * np.pi * 3.0 * np.arange(600) * H),
                      options=dict(maxiter=2, popsize=3))
        assert math.isfinite(r.score) and set(r.params) <= set(cls.param_ranges)
        cls(h=H, **r.params)
    from sihd.export_c import EXPORTABLE, generate_c

    if cls.c_export:
        assert cls.method in EXPORTABLE
        header, source = generate_c(cls(h=H, **prm))
        assert f"sihd_{cls.method}_step" in header and "s->x2 = " in source  # the step sets the derivative
    else:
        assert cls.method not in EXPORTABLE
        with pytest.raises(ValueError, match="cannot be exported"):
            generate_c(cls(h=H, **prm))



#: every per-class check of the contract, in order
CHECKS = (
    check_declares_itself,
    check_streaming_equals_batch_equals_blocks,
    check_steps_mixed_with_blocks,
    check_channels_equal_separate_runs,
    check_nan_policy,
    check_bad_parameters_are_named,
    check_regular_timestamps_equal_no_timestamps,
    check_declared_spaces_and_exports_work,
)


def check_all(cls) -> None:
    """Run every check of the contract on ``cls`` at its typical parameters."""
    prm = typical(cls)
    for check in CHECKS:
        check(cls, prm)


# the contract over every registered class, one test per check
def test_declares_itself(made):
    check_declares_itself(*made)


def test_streaming_equals_batch_equals_blocks(made):
    check_streaming_equals_batch_equals_blocks(*made)


def test_steps_mixed_with_blocks(made):
    check_steps_mixed_with_blocks(*made)


def test_channels_equal_separate_runs(made):
    check_channels_equal_separate_runs(*made)


def test_nan_policy(made):
    check_nan_policy(*made)


def test_bad_parameters_are_named(made):
    check_bad_parameters_are_named(*made)


def test_regular_timestamps_equal_no_timestamps(made):
    check_regular_timestamps_equal_no_timestamps(*made)


def test_declared_spaces_and_exports_work(made):
    check_declared_spaces_and_exports_work(*made)
