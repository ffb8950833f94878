"""Adapters: PyNumDiff-style functions and the PySINDy/derivative object.

The adapters' packages (pynumdiff, derivative, pysindy, scikit-learn) are test dependencies: the tests
run against the real packages and fail, rather than skip, when one is missing.
"""

import warnings

import numpy as np
import pytest

import sihd
from sihd.compat import derivative as sdv
from sihd.compat import pynumdiff as spd
from sihd import offline as so

H = 1e-3
T = np.arange(1500) * H
X = np.sin(2 * np.pi * 2 * T) + 1e-3 * np.random.default_rng(0).standard_normal(T.size)
DX = 4 * np.pi * np.cos(4 * np.pi * T)
EPS = np.finfo(float).eps  # one ulp of 1.0: tolerances are multiples of it times the compared scale


def _params_of(name):
    """Parameters to run ``name`` with: the middle of its PyNumDiff seeds when it declares them, else the
    middle of its search space (its constructor's parameters), else none (a method without parameters)."""
    cls = sihd.get_method(name)
    if name in spd.SEARCH_SPACES:
        seeds, _ = spd.SEARCH_SPACES[name]
        return {k: v[len(v) // 2] for k, v in seeds.items()}
    if cls.search_space is None:
        return {}
    from sihd.tuning import get_space

    return {k: v for k, v in cls.from_search(get_space(name, h=H).middle()).items() if k in cls.param_ranges}


def test_adapters_offer_every_registered_method():
    # the registry's methods, in its order, as a live view (no hand list); the optimizer's table only for the
    # classes that declare a PyNumDiff search space
    assert list(spd.METHODS) == list(sihd.METHODS) and len(spd.METHODS) == 25
    assert {"sihd1", "sihd2", "sihd3", "sihd8", "sihdn", "levant", "levant_filtering", "backward_difference",
            "zero", "kalman_ca"} <= set(spd.METHODS)
    assert set(spd.SEARCH_SPACES) == {c.method for c in sihd.methods.CLASSES if c.pynumdiff_space is not None}
    with pytest.raises(ValueError, match="sihd3.*no PyNumDiff search space.*sihd.tune"):
        spd.register(["sihd3"])
    with pytest.raises(TypeError, match=r"one string: give a list of names, e\.g\. register\(\['sihd2'\]\)"):
        spd.register("sihd2")


def test_a_method_registered_later_is_in_both_adapters():
    # in a process of its own: the registry is global and this class must not stay in it
    import subprocess
    import sys

    code = """
import numpy as np, sihd
from sihd.compat import pynumdiff as spd, derivative as sdv
assert "lo_later" not in spd.METHODS
class Later(sihd.LinearObserver):
    method = "lo_later"
sihd.register(Later)
y = np.sin(np.arange(50) * 0.1)
x, dx = spd.lo_later(y, 0.01, causal=True, init="first", theta1=0.5, theta2=0.6)
ref = sihd.make("linear_observer", 0.01, theta1=0.5, theta2=0.6).process(y)
assert "lo_later" in spd.METHODS and spd.lo_later.__name__ == "lo_later"
assert np.array_equal(dx, ref.x2)
d = sdv.SIHDDifferentiation("lo_later", causal=True, init="first", theta1=0.5, theta2=0.6)
assert np.array_equal(d(y, 0.01), ref.x2)
print("ok")
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


@pytest.mark.parametrize("name", [pytest.param(m, marks=() if m in ("sihd2", "sihd3", "backward_difference")
                                               else pytest.mark.slow) for m in spd.METHODS])
def test_pynumdiff_style_functions_equal_api(name):
    fn = getattr(spd, name)
    params = _params_of(name)
    # the causal pass from the first sample: the API's estimates, x moved to its own sample
    x_hat, dxdt_hat = fn(X, H, causal=True, init="first", **params)
    d = sihd.make(name, H, **params)
    est = d.process(X)
    np.testing.assert_array_equal(x_hat, so.at_samples(d, est.x)[:, 0])
    np.testing.assert_array_equal(dxdt_hat, est.x2)
    assert fn.__name__ == name
    # the object runs the same stream
    dv = sdv.SIHDDifferentiation(name, causal=True, init="first", **params)
    np.testing.assert_array_equal(dv(X, H), est.x2)
    np.testing.assert_array_equal(dv.smoothed_x_, x_hat)
    if name in spd.SEARCH_SPACES:
        seeds, bounds = spd.SEARCH_SPACES[name]
        assert set(seeds) == set(bounds) and set(seeds) <= set(sihd.get_method(name).param_ranges)
        for k, (lo, hi) in bounds.items():
            rng = sihd.get_method(name).param_ranges[k]
            assert rng.contains(lo) and rng.contains(hi)
    # 2-D x with axis=, as PyNumDiff's own methods: each column on its own
    x2d, dx2d = fn(np.c_[X, 2 * X], H, causal=True, init="first", **params)
    np.testing.assert_array_equal(dx2d[:, 0], dxdt_hat)
    x2t, dx2t = fn(np.c_[X, 2 * X].T, H, axis=1, causal=True, init="first", **params)
    np.testing.assert_array_equal(dx2t, dx2d.T)
    np.testing.assert_array_equal(x2t, x2d.T)
    with pytest.raises(ValueError, match="dt"):
        fn(X, T[:-1], **params)


@pytest.mark.parametrize("name", ["backward_difference", "zero"])
def test_methods_without_parameters_run_untuned(name):
    y = X[:400]
    for causal in (False, True):
        d = sdv.SIHDDifferentiation(name, causal=causal, init="first")
        dx = d(y, H)
        assert d.tuned_params_ is None
        np.testing.assert_array_equal(spd.__getattr__(name)(y, H, causal=causal, init="first")[1], dx)
        if name == "zero":
            assert np.all(dx == 0.0)
        elif causal:
            # the backward difference divides differences of samples by h: a few ulps of max|y| divided by h
            np.testing.assert_allclose(dx[1:], np.diff(y) / H, rtol=0, atol=8 * EPS * np.max(np.abs(y)) / H)
        else:
            # zero-phase: the mean of the forward and backward differences, the central difference
            np.testing.assert_allclose(dx[1:-1], (y[2:] - y[:-2]) / (2 * H), rtol=0,
                                       atol=8 * EPS * np.max(np.abs(y)) / H)
    # the adapters' defaults (zero-phase, init="fit") run it too
    assert spd.__getattr__(name)(y, H)[1].shape == y.shape and np.all(np.isfinite(spd.__getattr__(name)(y, H)[1]))


# ------------------------------------------------------------ causal=True: each estimate from its prefix
def _irregular_times(n, seed):
    rng = np.random.default_rng(seed)
    return np.cumsum(np.r_[0.0, H * (1.0 + 0.3 * rng.uniform(-1.0, 1.0, n - 1))])


N_PREFIX = 40
#: regular times first, then irregular steps from sample 12 on: the adapters run the first stretch as regular
#: sampling and switch to the timestamps at the first step that is not within 1e-9 of the first one
T_MIXED = np.r_[np.arange(12) * H, 11 * H + np.cumsum(H * (1.0 + 0.3 * np.sin(1.0 + np.arange(N_PREFIX - 12))))]

PREFIX_CASES = [(m, init, rec) for m in ("sihd2", "sihd3", "backward_difference", "kalman_ca")
                for init in ("first", "fit") for rec in ("period", "regular times", "irregular", "mixed")
                if rec in ("period", "regular times") or sihd.get_method(m).supports_irregular]


@pytest.mark.parametrize("method,init,record", PREFIX_CASES)
def test_causal_estimate_depends_only_on_its_prefix(method, init, record):
    n = N_PREFIX
    t = {"period": None, "regular times": 5.0 + np.arange(n) * H, "irregular": _irregular_times(n, 7),
         "mixed": T_MIXED}[record]
    tt = np.arange(n) * H if t is None else t
    y = np.sin(2 * np.pi * 20.0 * tt) + 3.0 * tt + 0.02 * np.random.default_rng(8).standard_normal(n)
    params = _params_of(method)

    def runs(m):
        dt = H if t is None else t[:m]
        x_p, dx_p = spd.__getattr__(method)(y[:m], dt, causal=True, init=init, **params)
        d = sdv.SIHDDifferentiation(method, causal=True, init=init, **params)
        dx_d = d(y[:m], dt)
        return np.c_[x_p, dx_p], np.c_[d.smoothed_x_, dx_d]

    whole = runs(n)
    np.testing.assert_array_equal(whole[0], whole[1])  # both adapters: the same estimates
    checked = 0
    for k in range(0 if t is None else 1, n):  # one timestamp gives no period
        part = runs(k + 1)
        for got, ref in zip(part, whole):
            # bit for bit (the int64 view: the sign of a zero and NaN's bits count)
            assert np.array_equal(got[k].view(np.int64), ref[k].view(np.int64)), (k, got[k], ref[k])
        checked += 1
    assert checked == n - (0 if t is None else 1)


def test_causal_times_run_as_the_stream_fed_each_time():
    # the rule of the causal period: the nominal period is the first step; the samples up to the first step not
    # within 1e-9 of it run as regular sampling, the rest are those of the stream given every timestamp
    p = dict(theta1=0.8, theta2=0.9)
    for init in ("first", "fit"):
        got_x, got = spd.sihd2(np.sin(T_MIXED * 30.0), T_MIXED, causal=True, init=init, **p)
        y = np.sin(T_MIXED * 30.0)
        reg = sihd.make("sihd2", H, init=init, **p)
        a = so.at_samples(reg, reg.process(y[:12]).x)
        tim = sihd.make("sihd2", H, init=init, **p)
        b = so.at_samples(tim, tim.process(y, T_MIXED).x, T_MIXED)
        np.testing.assert_array_equal(got[:12], a[:, 1])
        np.testing.assert_array_equal(got[12:], b[12:, 1])
        np.testing.assert_array_equal(got_x[12:], b[12:, 0])
        # a regular record given as times is regular sampling at the nominal period, bit for bit
        ref = sihd.make("sihd2", H, init=init, **p)
        np.testing.assert_array_equal(spd.sihd2(y, 3.0 + np.arange(y.size) * H, causal=True, init=init, **p)[1],
                                      so.at_samples(ref, ref.process(y).x)[:, 1])


def test_causal_fit_is_the_classes_start_up_fit():
    # init="fit" with causal=True: the growing least-squares fit of the class, each sample the first of a stream
    p = dict(theta1=0.8, theta2=0.9)
    d = sihd.make("sihd2", H, init="fit", **p)
    want = so.at_samples(d, d.process(X).x)
    x, dx = spd.sihd2(X, H, causal=True, **p)
    np.testing.assert_array_equal(np.c_[x, dx], want)
    np.testing.assert_array_equal(np.c_[x, dx], so.estimate(X, H, causal=True, **p).x)  # the offline causal one
    obj = sdv.SIHDDifferentiation(causal=True, init_samples=7, **p)
    d7 = sihd.make("sihd2", H, init="fit", init_samples=7, **p)
    np.testing.assert_array_equal(obj(X, T), d7.process(X).x2)


def test_causal_without_parameters_is_refused():
    for make_it in (lambda: spd.sihd2(X, H, causal=True), lambda: sdv.SIHDDifferentiation(causal=True),
                    lambda: sdv.SIHDDifferentiation("kalman_ca").set_params(causal=True),
                    lambda: spd.levant(X, T, causal=True, init="first")):
        with pytest.raises(ValueError, match=r"causal=True without parameters.*later samples.*default_tuning"):
            make_it()
    d = sdv.SIHDDifferentiation("kalman_ca")
    with pytest.raises(ValueError):
        d.set_params(causal=True)
    assert d.causal is False  # a refused change leaves the object as it was
    # what the message says to do: parameters tuned on a training record, then the causal estimate
    from sihd.tuning import default_tuning

    _, params, _ = default_tuning("levant", X[:800], H)
    dx = sdv.SIHDDifferentiation("levant", causal=True, init="first", **params)(X[800:], H)
    np.testing.assert_array_equal(dx, sihd.make("levant", H, **params).process(X[800:]).x2)


# ------------------------------------------------------------ NaN samples
@pytest.mark.parametrize("causal", [True, False])
@pytest.mark.parametrize("init", ["fit", "first"])
def test_nan_predict_starts_each_column_at_its_first_sample(causal, init):
    p = dict(theta1=0.8, theta2=0.9)
    y = np.c_[X[:300], 2.0 * X[:300]]
    y[:3, 0] = np.nan  # column 0 starts at sample 3, column 1 at 0
    y[100, 1] = np.nan  # predicted over
    y[-2:, 1] = np.nan  # column 1 ends at sample 297
    ti = _irregular_times(300, 9)
    for t in (H, ti):
        x, dx = spd.sihd2(y, t, causal=causal, init=init, nan_policy="predict", **p)
        obj = sdv.SIHDDifferentiation(causal=causal, init=init, nan_policy="predict", **p)
        np.testing.assert_array_equal(obj(y, t), dx)
        end = 300 if causal else 298
        # the record's nominal period: causal, its first step (rounded to 12 digits); zero-phase, its median step
        h = H if np.ndim(t) == 0 else float(f"{(ti[1] - ti[0]) if causal else np.median(np.diff(ti)):.12g}")
        for j, (a, b) in enumerate(((3, 300), (0, end))):
            # the column from its first sample (and, zero-phase, to its last): a record that begins there
            if np.ndim(t) == 0:
                ref = np.c_[spd.sihd2(y[a:b, j], t, causal=causal, init=init, nan_policy="predict", **p)]
            else:
                kw = dict(causal=causal, init=init, nan_policy="predict", **p)
                ref = so.estimate(y[a:b, j], h, t=t[a:b], **kw).x
                if causal:  # the samples before its first step not within 1e-9 of h run as regular sampling
                    off = np.flatnonzero(np.abs(np.diff(t[a:b]) - h) > 1e-9 * h)
                    jj = int(off[0]) + 1
                    assert jj == (2 if a == 0 else 1)  # the record's first step is h itself, the others are not
                    ref[:jj] = so.estimate(y[a:a + jj, j], h, **kw).x
            np.testing.assert_array_equal(np.c_[x[a:b, j], dx[a:b, j]], ref)
            assert np.all(np.isnan(dx[:a, j])) and np.all(np.isnan(dx[b:, j]))
        assert np.all(np.isfinite(dx[3:end]))  # NaN inside a column's span is predicted over
        # a column without a sample: NaN estimates only, the other column unchanged
        xn, dxn = spd.sihd2(np.c_[y[:, 1], np.full(300, np.nan)], t, causal=causal, init=init, nan_policy="predict",
                            **p)
        assert np.all(np.isnan(dxn[:, 1])) and np.all(np.isnan(xn[:, 1]))
        np.testing.assert_array_equal(dxn[:, 0], dx[:, 1])
    with pytest.raises(ValueError, match=r"y\[0\]|sample 0"):  # the default nan_policy="raise"
        spd.sihd2(y, H, causal=causal, init=init, **p)


@pytest.mark.parametrize("init", ["fit", "first"])
def test_causal_with_nan_depends_only_on_its_prefix(init):
    n = N_PREFIX
    y = np.c_[X[:n], -X[:n]]
    y[:4, 0] = np.nan  # column 0 starts at sample 4: the prefixes up to 3 have no sample of it
    y[[9, 20], 1] = np.nan
    p = dict(theta1=0.8, theta2=0.9)
    checked = 0
    for t in (None, _irregular_times(n, 3)):
        def run(m):
            return np.stack(spd.sihd2(y[:m], H if t is None else t[:m], causal=True, init=init,
                                      nan_policy="predict", **p), axis=-1)

        whole = run(n)
        assert np.all(np.isnan(whole[:4, 0])) and np.all(np.isfinite(whole[4:]))
        for k in range(0 if t is None else 1, n):
            assert np.array_equal(run(k + 1)[k].view(np.int64), whole[k].view(np.int64)), k
            checked += 1
    assert checked == 2 * n - 1


def test_nan_predict_keeps_every_estimate_of_sihdn():
    # SIHD-n of order 5 estimates x and four derivatives: the columns' spans keep all of them
    y = np.c_[X[:200], X[:200]]
    y[:2, 0] = np.nan
    prm = dict(n=5)  # the other parameters at their defaults for that order
    d = sihd.make("sihdn", H, **prm)
    want = so.at_samples(d, d.process(y[:, 1]).x)
    x, dx = spd.sihdn(y, H, causal=True, init="first", nan_policy="predict", **prm)
    np.testing.assert_array_equal(np.c_[x[:, 1], dx[:, 1]], want[:, :2])
    assert np.all(np.isnan(dx[:2, 0])) and np.all(np.isfinite(dx[2:, 0]))


def test_nan_without_parameters_says_what_to_do():
    y = X.copy()
    y[0] = np.nan
    with pytest.raises(ValueError, match=r"non-finite value nan at sample 0.*pass the method's parameters"):
        spd.sihd2(y, H, nan_policy="predict")
    with pytest.raises(ValueError, match="nan_policy"):
        sdv.SIHDDifferentiation(nan_policy="skip")


def test_with_real_pynumdiff_optimize():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import pynumdiff.optimize as po
    spd.register(["sihd2"])
    params, value = po.optimize(spd.sihd2, X, H, dxdt_truth=DX, parallel=False, maxiter=3)
    _, dxdt = spd.sihd2(X, H, **params)  # PyNumDiff calls the function with the parameters alone
    rmse = float(np.sqrt(np.mean((dxdt - DX) ** 2)))
    # pynumdiff's rmse (padding 0) is the same mean of X.size squares, summed in another order: they differ by
    # less than X.size ulps (the bound of a sum's rounding; about one ulp is typical)
    assert value == pytest.approx(rmse, rel=X.size * EPS)
    assert rmse < 0.1 * np.sqrt(np.mean(DX**2))


def test_differentiation_object_pysindy_protocol():
    # the causal pass from the first sample: the API's estimates, x at its own sample (x1 - h*x2)
    d = sdv.SIHDDifferentiation("sihd2", causal=True, init="first", alpha=0.8, theta1=0.9, theta2=0.9)
    Xm = np.c_[X, 3 * X]
    dx = d(Xm, T)
    ref = sihd.make("sihd2", H, alpha=0.8, theta1=0.9, theta2=0.9).process(Xm)
    np.testing.assert_array_equal(dx, ref.x2)  # regular times: nominal period exactly
    np.testing.assert_array_equal(d.smoothed_x_, ref.x1 - H * ref.x2)
    np.testing.assert_array_equal(d(X, H), ref.x2[:, 0])  # scalar period
    # irregular times use each step's own period
    # (the nominal period is the first step, rounded to 12 digits, the only period known at sample 1)
    ti = np.cumsum(np.r_[0.0, np.random.default_rng(1).uniform(0.5e-3, 1.5e-3, T.size - 1)])
    xi = np.sin(2 * np.pi * 2 * ti)
    di = sihd.make("sihd2", float(f"{ti[1] - ti[0]:.12g}"), alpha=0.8, theta1=0.9, theta2=0.9)
    ei = di.process(xi, ti)
    dxi = d(xi, ti)
    np.testing.assert_array_equal(dxi[2:], ei.x2[2:])  # samples 0 and 1 run as regular sampling at that period
    np.testing.assert_array_equal(dxi[:2], sihd.make("sihd2", di.h, alpha=0.8, theta1=0.9, theta2=0.9).process(
        xi[:2]).x2)
    # each x moved back over the period of its own step (the first: the nominal period)
    np.testing.assert_array_equal(d.smoothed_x_[2:], (ei.x1 - np.r_[di.h, np.diff(ti)] * ei.x2)[2:])
    with pytest.raises(ValueError, match="strictly increasing"):
        d(X, T[::-1])
    with pytest.raises(TypeError, match="do not pass h"):
        sdv.SIHDDifferentiation("sihd2", h=1e-3)
    with pytest.raises(ValueError, match="unknown"):
        sdv.SIHDDifferentiation("nope")


def test_with_real_derivative_package():
    import derivative

    sdv.register()
    kw = dict(method="sihd2", causal=True, init="first", alpha=0.8, theta1=0.9, theta2=0.9)
    Xm = np.vstack([X, 2 * X])  # derivative's convention: time along axis 1
    got = derivative.dxdt(Xm, T, kind="sihd", **kw)
    ref = sihd.make("sihd2", H, alpha=0.8, theta1=0.9, theta2=0.9).process(Xm.T)
    np.testing.assert_array_equal(got, ref.x2.T)
    sm = derivative.smooth_x(X, T, kind="sihd", **kw)
    np.testing.assert_array_equal(sm, ref.x1[:, 0] - H * ref.x2[:, 0])


# ------------------------------------------------------------ the estimate at t_k
@pytest.mark.parametrize("name", ["sihd2", "sihd1", "explicit_homogeneous", "implicit_levant", "sihd3", "levant",
                                  "kalman_ca"])
def test_smoothed_x_is_the_estimate_at_the_sample_on_clean_data(name):
    # a clean slow ramp-plus-sine: x at sample k, not at k+1 (which is off by h*x' = 1e-2 here)
    t = np.arange(3000) * H
    x = 10.0 * t + 0.05 * np.sin(2 * np.pi * t)
    params = {"sihd2": dict(theta1=0.5, theta2=0.5), "sihd1": dict(theta1=0.5), "implicit_levant": dict(mu=30.0),
              "explicit_homogeneous": dict(alpha=1.0, lambda1=200.0, lambda2=1e4), "levant": dict(L=50.0),
              "kalman_ca": dict(q=1e8)}.get(name)
    if params is None:
        # causal=True needs parameters: tuned on a training record (the signal over the next 3 s)
        from sihd.tuning import default_tuning

        _, params, _ = default_tuning(name, 10.0 * (t + 3.0) + 0.05 * np.sin(2 * np.pi * (t + 3.0)), H)
    d = sdv.SIHDDifferentiation(name, causal=True, **params)
    dx = d(x, T[:1].item() + t)
    tail = slice(2000, None)
    err_x = np.max(np.abs(d.smoothed_x_[tail] - x[tail]))
    assert err_x < 2e-3, err_x  # well below one period's increment h*x' = 1e-2
    assert np.max(np.abs(dx[tail] - 10.0)) < 0.5


def test_sihd2_at_sample_is_the_corrected_sample():
    # inside SD: x(t_k) = x1 - h*x2 = y - theta1*e1 exactly as the kernel forms it, to rounding
    y = X
    d = sihd.make("sihd2", H, theta1=0.3, theta2=0.6)
    est = d.process(y)
    at = so.at_samples(d, est.x)[:, 0]
    prior = np.r_[y[0], est.x1[:-1]]
    # x1 - h*x2 undoes the addition of h*x2 (|h*x2| <= 0.02 here): a rounding or two of values below 1.1
    np.testing.assert_allclose(at, y - 0.3 * (y - prior), rtol=0, atol=8 * EPS * np.max(np.abs(y)))


def test_zero_phase_mode_cancels_the_lag():
    rng = np.random.default_rng(3)
    t = np.arange(4000) * H
    x = np.sin(2 * np.pi * 3 * t)
    dx = 6 * np.pi * np.cos(2 * np.pi * 3 * t)
    y = x + 1e-3 * rng.standard_normal(t.size)
    p = dict(theta1=0.9, theta2=0.95)
    causal = so.estimate(y, H, causal=True, **p)
    zero = so.estimate(y, H, **p)
    mid = slice(500, -500)

    def lag(v):  # samples of delay that best align v with the true derivative
        c = [np.dot(v[mid], np.roll(dx, s)[mid]) for s in range(-20, 21)]
        return int(np.argmax(c)) - 20

    assert lag(causal.x2) >= 2
    assert lag(zero.x2) == 0
    rms = lambda v: float(np.sqrt(np.mean((v[mid] - dx[mid]) ** 2)))  # noqa: E731
    assert rms(zero.x2) < 0.3 * rms(causal.x2)
    # linear in-domain scheme: theta = 0 zero-phase is the central difference, exactly up to rounding
    z0 = so.estimate(y, H, init="first", theta1=0.0, theta2=0.0).x2
    # both divide differences of samples by h: a few ulps of max|y| divided by h
    np.testing.assert_allclose(z0[1:-1], (y[2:] - y[:-2]) / (2 * H), rtol=0, atol=8 * EPS * np.max(np.abs(y)) / H)
    # time-reversal symmetry: the reversed record gives minus the reversed derivative, bit for bit (the same two
    # passes, averaged in the other order: a sum of two floats does not depend on the order)
    zr = so.estimate(y[::-1], H, **p).x2
    np.testing.assert_array_equal(zr[::-1], -zero.x2)


def test_offline_arguments_are_checked():
    with pytest.raises(TypeError, match="causal"):
        so.estimate(X, H, causal="no")
    with pytest.raises(ValueError, match="init"):
        so.estimate(X, H, init="zero")
    with pytest.raises(ValueError, match="init_samples"):
        so.estimate(X, H, init="first", init_samples=5)


# ------------------------------------------------------------ scikit-learn conventions
def test_get_set_params_and_clone():
    d = sdv.SIHDDifferentiation("sihd2", theta1=0.5, theta2=0.7)
    p = d.get_params()
    assert p == {"method": "sihd2", "causal": False, "init": "fit", "init_samples": None, "tune_seed": 0,
                 "nan_policy": "raise", "theta1": 0.5, "theta2": 0.7}
    assert d.set_params(theta2=0.8, causal=True) is d
    assert d.params == {"theta1": 0.5, "theta2": 0.8} and d.causal is True
    with pytest.raises(TypeError, match="no parameter"):
        d.set_params(nope=1.0)
    assert d.get_params()["theta2"] == 0.8  # a refused change leaves the object as it was
    with pytest.raises(ValueError, match="init"):
        sdv.SIHDDifferentiation(init="zero")
    from sklearn.base import clone

    c = clone(d)
    assert c is not d and c.get_params() == d.get_params()


def test_pysindy_exposes_the_parameters():
    import pysindy as ps

    model = ps.SINDy(differentiation_method=sdv.SIHDDifferentiation(theta1=0.5))
    p = model.get_params()
    assert p["differentiation_method__theta1"] == 0.5
    assert p["differentiation_method__method"] == "sihd2"
    model.set_params(differentiation_method__theta1=0.6)
    assert model.differentiation_method.params["theta1"] == 0.6


def test_defaults_tune_reference_free():
    rng = np.random.default_rng(0)
    t = np.arange(3000) * H
    y = np.sin(2 * np.pi * 2 * t) + 1e-2 * rng.standard_normal(t.size)
    dx = 4 * np.pi * np.cos(4 * np.pi * t)
    d = sdv.SIHDDifferentiation()
    got = d(y, H)
    assert d.tuned_params_ is not None and set(d.tuned_params_) >= {"theta1", "theta2", "alpha", "mu"}
    rms = lambda v: float(np.sqrt(np.mean((v[100:-100] - dx[100:-100]) ** 2)))  # noqa: E731
    backward = np.r_[0.0, np.diff(y) / H]
    assert rms(got) < 0.1 * rms(backward)
    # explicit parameters win: no tuning
    d2 = sdv.SIHDDifferentiation(theta1=0.0, theta2=0.0, causal=True, init="first")
    # the backward difference, formed as x2 + (y - x1)/h: a few ulps of max|y| divided by h
    np.testing.assert_allclose(d2(y, H)[1:], np.diff(y) / H, rtol=0, atol=8 * EPS * np.max(np.abs(y)) / H)
    assert d2.tuned_params_ is None
    # the PyNumDiff functions tune too when given no parameter
    _, dxp = spd.sihd2(y, H)
    assert rms(dxp) < 0.1 * rms(backward)


def test_unregistered_kind_message():
    import importlib
    import sys

    import derivative

    from derivative.differentiation import methods

    saved = methods.pop("sihd", None)
    try:
        sys.modules.pop("sihd.compat.derivative", None)
        importlib.import_module("sihd.compat.derivative")
        with pytest.raises(RuntimeError, match=r"register\(\)"):
            derivative.dxdt(X, T, kind="sihd", theta1=0.5)
    finally:
        sys.modules["sihd.compat.derivative"] = sdv
        if saved is not None:
            methods["sihd"] = saved
        else:
            methods.pop("sihd", None)


def test_pysindy_lorenz_reduced():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "studies" / "pysindy_lorenz.py"
    spec = importlib.util.spec_from_file_location("pysindy_lorenz", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    res = mod.run([0.01], [0], [0.1], out=lambda *_: None)
    err = {k[2]: v[0][0] for k, v in res.items()}
    wrong = {k[2]: v[0][1] for k, v in res.items()}
    # the measured figures of docs/tools.md: sihd well below the old causal adapter's 0.072
    assert err["sihd"] < 0.03, err
    assert wrong["sihd"] <= 1
    # the default estimate for a regression: no worse than PySINDy's smoothed finite difference, no wrong term
    assert err["sihd"] <= err["SFD"], err
    assert wrong["sihd"] == 0, wrong


# ------------------------------------------------------------ the estimate for a regression
def test_flat_family_is_exact_for_cubics_zero_phase():
    fam = so.flat_family()
    assert fam.shape[1] == 2 and fam.shape[0] >= 30
    assert np.all(np.diff(fam[:, 0]) > 0) and np.all(np.diff(fam[:, 1]) > 0)  # one bandwidth parameter
    t = np.arange(3000) * H
    checked = 0
    for th1, th2 in fam[::10]:
        # flat to fourth order: G(w) - 1 scales as w**4 (16 times larger at twice the frequency)
        g1, g2 = so.zero_phase_gain(th1, th2, np.array([1e-2, 2e-2])) - 1.0
        assert 14.0 < g2 / g1 < 18.0, (th1, th2, g1, g2)
        # the transfer function of zero_phase_gain is the kernel's: the zero-phase derivative of a cubic is exact
        e = so.estimate(t ** 3, H, "linear_observer", theta1=th1, theta2=th2)
        # exact but for rounding: the state's roundings (a few ulps of |x2| <= 27 each step) accumulate over
        # the map's memory, longer as theta1 grows; the largest error over these pairs is 1.1e-8 (theta1 = 0.85),
        # and 1e-7 (5e-9 relative to max|3 t^2| = 18.7 on the compared samples) leaves ten times that
        np.testing.assert_allclose(e.x2[500:-500], 3 * t[500:-500] ** 2, rtol=0, atol=1e-7)
        # SIHD-2 with mu = 1e5 stays inside its sliding domain: the linear observer's estimates, bit for bit
        e2 = so.estimate(t ** 3, H, "sihd2", theta1=th1, theta2=th2, mu=1e5, alpha=0.75)
        np.testing.assert_array_equal(e2.x2, e.x2)
        checked += 1
    assert checked == len(fam[::10]) >= 3


def test_zero_phase_alpha_beta_properties():
    t = np.arange(3000) * H
    # a quadratic is continued exactly at both ends: exact derivative and signal at every sample
    y = 1.0 + 2.0 * t + 3.0 * t ** 2
    x, dx, p = so.zero_phase_alpha_beta(y, H)
    # away from the ends, rounding only: a few ulps of max|y| divided by h
    u = EPS * np.max(np.abs(y)) / H
    np.testing.assert_allclose(dx[50:-50], 2.0 + 6.0 * t[50:-50], rtol=0, atol=8 * u)
    # at the ends, what is left of the start-up transient of each pass, which starts pad samples out where
    # rho**pad <= 1e-6: 1e-6 of the start-up fit's error (a few 1e-2 here), 2.9e-8 measured; 1e-6 relative to
    # max|dx| = 20 is 5e-8, 35 times that
    np.testing.assert_allclose(dx, 2.0 + 6.0 * t, rtol=0, atol=1e-6)
    # x integrates dx: those end errors over a few samples of h (h * 2.9e-8 * a few, 3.8e-11 measured)
    np.testing.assert_allclose(x, y, rtol=0, atol=1e-9)
    assert set(p) == {"alpha", "mu", "theta1", "theta2"}
    # the signal is the antiderivative of the derivative (trapezoid rule): one filter for both
    rng = np.random.default_rng(4)
    yn = np.sin(2 * np.pi * 2 * t) + 1e-2 * rng.standard_normal(t.size)
    x, dx, p = so.zero_phase_alpha_beta(yn, H)
    # x is the trapezoid sum scaled back (three roundings of |x| each sample): differenced and divided by h,
    # some ulps of max|x| divided by h (19 measured); 64 leaves three times that
    un = EPS * np.max(np.abs(yn)) / H
    np.testing.assert_allclose(np.diff(x) / H, 0.5 * (dx[1:] + dx[:-1]), rtol=0, atol=64 * un)
    assert abs(np.mean(yn - x)) < 8 * EPS * np.max(np.abs(yn))  # the constant fits y best, to rounding
    # more noise, narrower bandwidth (larger theta1)
    th = [so.zero_phase_alpha_beta(np.sin(2 * np.pi * 2 * t) + s * rng.standard_normal(t.size), H)[2]["theta1"]
          for s in (1e-3, 1e-2, 1e-1)]
    assert th[0] < th[1] < th[2], th
    # accurate at the ends as in the middle
    err = np.abs(dx - 4 * np.pi * np.cos(4 * np.pi * t))
    # an accuracy figure, not rounding: the ends' largest error is 0.56 times the middle's (measured);
    # 3 allows the noise's draw near the ends
    assert err[:50].max() < 3 * err[500:-500].max()
    # the columns: one parameter set, each column its own units
    x2, dx2, p2 = so.zero_phase_alpha_beta(np.c_[yn, 100.0 * yn], H)
    # each column is scaled to unit RMS deviation, which rounds each sample by an ulp or so; the derivative
    # divides those roundings by h: a few ulps of the column's max divided by h (0.2-0.3 measured)
    np.testing.assert_allclose(dx2[:, 1], 100.0 * dx2[:, 0], rtol=0, atol=8 * 100.0 * un)
    np.testing.assert_allclose(dx2[:, 0], dx, rtol=0, atol=8 * un)
    # irregular times
    ti = np.cumsum(np.r_[0.0, rng.uniform(0.5e-3, 1.5e-3, 2999)])
    xi, dxi, _ = so.zero_phase_alpha_beta(np.sin(2 * np.pi * 2 * ti), float(np.median(np.diff(ti))), t=ti)
    # an accuracy figure: a noiseless sine at irregular steps, 0.59% of the amplitude off (measured); 5% bounds it
    assert np.max(np.abs(dxi - 4 * np.pi * np.cos(2 * np.pi * 2 * ti))[100:-100]) < 0.05 * 4 * np.pi
    with pytest.raises(ValueError, match="method"):
        so.zero_phase_alpha_beta(yn, H, "sihd3")
    with pytest.raises(ValueError, match="at least 3"):
        so.zero_phase_alpha_beta(yn[:2], H)
    bad = yn.copy()
    bad[50] = np.nan
    with pytest.raises(ValueError, match="non-finite value.*sample 50"):
        so.zero_phase_alpha_beta(bad, H)


def test_adapter_default_is_the_zero_phase_alpha_beta():
    rng = np.random.default_rng(5)
    t = np.arange(3000) * H
    y = np.c_[np.sin(2 * np.pi * 2 * t), np.cos(2 * np.pi * 3 * t)] + 1e-2 * rng.standard_normal((t.size, 2))
    d = sdv.SIHDDifferentiation()
    dx = d(y, t)
    x, ref, p = so.zero_phase_alpha_beta(y, H)
    np.testing.assert_array_equal(dx, ref)
    np.testing.assert_array_equal(d.smoothed_x_, x)
    assert d.tuned_params_ == p
    # PyNumDiff's adapter: the bandwidth chosen for dx/dt, two cascaded passes, each end's fit chosen on the record
    # (its users score dxdt_hat sample by sample, every sample)
    xd, refd, _ = so.zero_phase_alpha_beta(y, H, criterion="derivative", passes=2, ends="adaptive")
    xp, dxp = spd.sihd2(y, H)
    np.testing.assert_array_equal(dxp, refd)
    np.testing.assert_array_equal(xp, xd)
    assert not np.array_equal(refd, ref)  # the two criteria choose differently here
    # the causal estimate and explicit parameters are the plain estimates
    dc = sdv.SIHDDifferentiation(theta1=p["theta1"], theta2=p["theta2"], mu=1e5)
    np.testing.assert_array_equal(dc(y, t), so.estimate(y, H, theta1=p["theta1"], theta2=p["theta2"], mu=1e5).x2)


def test_zero_phase_alpha_beta_sihd2_is_the_linear_observer_at_every_period():
    # mu grows as 1/h below h = 1e-3 s: SIHD-2's thresholds depend on mu*h only, so no projector saturates
    # at any period, and the two methods run the same operations (the same bits, the same chosen thetas)
    rng = np.random.default_rng(6)
    k = np.arange(1500)
    y = np.sin(2 * np.pi * 2 * k / k.size) + 1e-2 * rng.standard_normal(k.size)
    periods = (1e-12, 1e-9, 1e-6, 1e-3, 1.0)
    compared = 0
    for h in periods:
        x2, dx2, p2 = so.zero_phase_alpha_beta(y, h, "sihd2")
        xl, dxl, pl = so.zero_phase_alpha_beta(y, h, "linear_observer")
        np.testing.assert_array_equal(dx2, dxl)
        np.testing.assert_array_equal(x2, xl)
        assert (p2["theta1"], p2["theta2"]) == (pl["theta1"], pl["theta2"]) and p2["mu"] * h >= 100.0
        compared += 1
    assert compared == len(periods)
    for bad in (0.0, -1e-3, np.nan):
        with pytest.raises(ValueError, match=r"h=.*out of range"):
            so.zero_phase_alpha_beta(y, bad)
