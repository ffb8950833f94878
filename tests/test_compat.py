"""Adapters: PyNumDiff-style functions and the PySINDy/derivative object."""

import warnings

import numpy as np
import pytest

import sihd
from sihd.compat import derivative as sdv
from sihd.compat import pynumdiff as spd

H = 1e-3
T = np.arange(1500) * H
X = np.sin(2 * np.pi * 2 * T) + 1e-3 * np.random.default_rng(0).standard_normal(T.size)
DX = 4 * np.pi * np.cos(4 * np.pi * T)


@pytest.mark.parametrize("name", [pytest.param(m, marks=() if m == "sihd2" else pytest.mark.slow) for m in spd.METHODS])
def test_pynumdiff_style_functions_equal_api(name):
    fn = getattr(spd, name)
    seeds, bounds = spd.SEARCH_SPACES[name]
    params = {k: v[len(v) // 2] for k, v in seeds.items()}
    x_hat, dxdt_hat = fn(X, H, **params)
    est = sihd.make(name, H, **params).process(X)
    np.testing.assert_array_equal(x_hat, est.x1)
    np.testing.assert_array_equal(dxdt_hat, est.x2)
    assert fn.__name__ == name
    assert set(seeds) == set(bounds) and set(seeds) <= set(sihd.get_method(name).param_ranges)
    for k, (lo, hi) in bounds.items():
        assert sihd.get_method(name).param_ranges[k].contains(lo) and sihd.get_method(name).param_ranges[k].contains(hi)
    with pytest.raises(ValueError, match="1-D"):
        fn(np.c_[X, X], H, **params)


def test_with_real_pynumdiff_optimize():
    pytest.importorskip("pynumdiff")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import pynumdiff.optimize as po
    spd.register(["sihd2"])
    params, value = po.optimize(spd.sihd2, X, H, dxdt_truth=DX, parallel=False, maxiter=3)
    _, dxdt = spd.sihd2(X, H, **params)
    rmse = float(np.sqrt(np.mean((dxdt - DX) ** 2)))
    assert value == pytest.approx(rmse, rel=1e-6)  # pynumdiff's rmse, padding 0
    assert rmse < 0.1 * np.sqrt(np.mean(DX**2))


def test_differentiation_object_pysindy_protocol():
    d = sdv.SIHDDifferentiation("sihd2", alpha=0.8, theta1=0.9, theta2=0.9)
    Xm = np.c_[X, 3 * X]
    dx = d(Xm, T)
    ref = sihd.make("sihd2", H, alpha=0.8, theta1=0.9, theta2=0.9).process(Xm)
    np.testing.assert_array_equal(dx, ref.x2)  # regular times: nominal period exactly
    np.testing.assert_array_equal(d.smoothed_x_, ref.x1)
    np.testing.assert_array_equal(d(X, H), ref.x2[:, 0])  # scalar period
    # irregular times use each step's own period
    ti = np.cumsum(np.r_[0.0, np.random.default_rng(1).uniform(0.5e-3, 1.5e-3, T.size - 1)])
    xi = np.sin(2 * np.pi * 2 * ti)
    exp = sihd.make("sihd2", float(np.median(np.diff(ti))), alpha=0.8, theta1=0.9, theta2=0.9).process(xi, ti).x2
    np.testing.assert_array_equal(d(xi, ti), exp)
    with pytest.raises(ValueError, match="strictly increasing"):
        d(X, T[::-1])
    with pytest.raises(TypeError, match="do not pass h"):
        sdv.SIHDDifferentiation("sihd2", h=1e-3)
    with pytest.raises(ValueError, match="unknown"):
        sdv.SIHDDifferentiation("nope")


def test_with_real_derivative_package():
    derivative = pytest.importorskip("derivative")
    sdv.register()
    kw = dict(method="sihd2", alpha=0.8, theta1=0.9, theta2=0.9)
    Xm = np.vstack([X, 2 * X])  # derivative's convention: time along axis 1
    got = derivative.dxdt(Xm, T, kind="sihd", **kw)
    ref = sihd.make("sihd2", H, alpha=0.8, theta1=0.9, theta2=0.9).process(Xm.T)
    np.testing.assert_array_equal(got, ref.x2.T)
    sm = derivative.smooth_x(X, T, kind="sihd", **kw)
    np.testing.assert_array_equal(sm, ref.x1[:, 0])
