"""Numerical edges of every kernel scheme: e1 exactly 0, alpha at 1/2 and
next to 1, huge and tiny gains lambda*mu*h, constant and quantised signals,
a sample of 1e300. Never a NaN, never an infinity without a clear error,
never 0*inf (docs/core.md, the reading of the paper)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sihd
from sihd.schemes import SCHEMES

NEXT_BELOW_1 = float(np.nextafter(1.0, 0.0))
NEXT_ABOVE_HALF = float(np.nextafter(0.5, 1.0))


def _alphas(cls):
    """Edge values of alpha admissible for ``cls`` (None: the class fixes alpha)."""
    rng = cls.param_ranges.get("alpha")
    if rng is None:
        return [None]
    out = [NEXT_ABOVE_HALF, 0.5 + 1e-12, 1.0 - 1e-9, NEXT_BELOW_1]
    if rng.lo_closed:
        out.insert(0, 0.5)
    if rng.hi_closed:
        out.append(1.0)
    return out


CASES = [(cls, a) for cls in SCHEMES for a in _alphas(cls)]
IDS = [f"{cls.method}-alpha={a!r}" for cls, a in CASES]


def _make(cls, alpha, h=1e-3, **kw):
    if alpha is not None:
        kw["alpha"] = alpha
    for th in ("theta1", "theta2"):
        if th in cls.param_ranges:
            kw.setdefault(th, 0.5)
    return cls(h=h, **kw)


def _finite_or_clear(d, y):
    """Run ``y``; return the estimate, or None after a clear OverflowError (state untouched)."""
    before = None if d._st is None else d._st.copy()
    try:
        est = d.process(y)
    except OverflowError as exc:
        assert "overflowed to a non-finite value at sample" in str(exc)
        if before is not None:
            assert np.array_equal(d._st, before)
        return None
    assert np.all(np.isfinite(est.x1)) and np.all(np.isfinite(est.x2))
    return est


def _exp_log_rtol(*factors: float) -> float:
    """Relative tolerance of a product taken as ``exp(sum(log(f)))`` (a factor repeated for a square).

    Each log is off by up to an ulp of itself (rounding and the function's own error), each partial
    sum by half an ulp of itself; exp turns that absolute error of its argument into the same relative
    error and adds half an ulp. Twice that sum.
    """
    logs = [math.log(f) for f in factors]
    partial = np.cumsum(logs)[1:]
    err = sum(float(np.spacing(abs(v))) for v in logs) + 0.5 * sum(float(np.spacing(abs(v))) for v in partial)
    return 2 * (err + 0.5 * float(np.finfo(np.float64).eps))


def _rc(h, n, noise=2e-3, seed=1):
    t = np.arange(n) * h
    w, tau = 64.71, 0.01
    vc = (np.sin(w * t) - w * tau * np.cos(w * t)) / (1 + (w * tau) ** 2)
    return vc + noise * np.random.default_rng(seed).standard_normal(n)


# ------------------------------------------------------------------ e1 = 0
@pytest.mark.parametrize("cls,alpha", CASES, ids=IDS)
@pytest.mark.parametrize("mu", [1e-6, 1.0, 1e4])
def test_constant_signal_is_an_exact_fixed_point(cls, alpha, mu):
    """y constant, default start: e1 = 0 at every step, so x1 = y and x2 = 0 exactly."""
    y = np.full(200, -3.25)
    est = _make(cls, alpha, mu=mu).process(y)
    assert np.all(est.x1 == -3.25) and np.all(est.x2 == 0.0)


@pytest.mark.parametrize("cls,alpha", CASES, ids=IDS)
def test_e1_exactly_zero_with_a_slope(cls, alpha):
    """A state on the sample with x2 != 0: e1 = 0 exactly, no power of 0 ever multiplies an inf."""
    d = _make(cls, alpha, mu=1.0)
    for y, v in [(0.0, 1.5), (2.0, -7.0), (1e300, 1.0), (-1e-300, 1e3)]:
        d.reset(x1=y, x2=v)
        x1, x2 = d.step(float(y))
        assert math.isfinite(x1) and math.isfinite(x2)
        if cls.method in ("sihd1", "sihd2", "explicit_homogeneous", "explicit_levant", "high_gain"):
            # e1 = 0: no correction at all; x1 is the one-step prediction
            assert x2 == v
            assert x1 == y + 1e-3 * v


# ------------------------------------------------------------------ alpha edges
@pytest.mark.parametrize("cls,alpha", CASES, ids=IDS)
def test_alpha_edges_finite_on_a_noisy_signal(cls, alpha):
    h = 2e-4
    y = _rc(h, 3000)
    d = _make(cls, alpha, h=h, mu=1.0, lambda1=1e3, lambda2=1e3)
    c = d.consts
    assert not any(math.isnan(v) for v in c.values())
    assert 0.0 <= c["thr1"] <= math.inf and 0.0 <= c["thr2"] <= math.inf
    assert _finite_or_clear(d, y) is not None


@pytest.mark.parametrize("alpha", [NEXT_ABOVE_HALF, 0.5 + 1e-12, 0.5 + 1e-6, 1 - 1e-9, NEXT_BELOW_1])
def test_implicit_homogeneous_root_at_alpha_edges(alpha):
    """The step still solves r + h*l1*[r]^a + h^2*l2*[r]^(2a-1) = b at extreme exponents."""
    h, mu, l1, l2 = 1e-3, 1.0, 10.0, 100.0
    d = sihd.ImplicitHomogeneous(h=h, alpha=alpha, mu=mu, lambda1=l1, lambda2=l2)
    rng = np.random.default_rng(3)
    for _ in range(200):
        x1, x2, y = rng.normal(), rng.normal(), rng.normal() * 10.0 ** rng.uniform(-6, 3)
        d.reset(x1=x1, x2=x2)
        n1, n2 = d.step(float(y))
        assert math.isfinite(n1) and math.isfinite(n2)
        b = y - x1 - h * x2
        r = y - n1
        lhs = r + h * l1 * mu * math.copysign(abs(r) ** alpha, r) + h * h * l2 * mu * mu * (
            math.copysign(abs(r) ** (2 * alpha - 1), r) if r != 0 else 0.0)
        # The root is found to the rounding of its equation; r = y - x1_new adds half an ulp of
        # |y| + |x1_new|, and this evaluation of the left side five roundings and two powers (an ulp
        # each) of terms which, having the sign of b, are each at most |b|: a few eps of the scale
        # below; 16 eps is a margin of almost twenty over the largest measured (0.85 eps)
        scale = abs(b) + abs(y) + abs(x1) + h * abs(x2)
        assert abs(lhs - b) <= 16 * np.finfo(np.float64).eps * scale


def test_sihd_thresholds_are_exact_limits_near_alpha_1():
    """1/(1-alpha) ~ 1e16: the thresholds are 0 or +inf (never NaN) and the scheme the matching limit."""
    for g, expect in [(10.0, math.inf), (0.1, 0.0)]:
        d = sihd.SIHD2(h=1e-3, alpha=NEXT_BELOW_1, mu=1.0, lambda1=g * 1e3, lambda2=g * 1e6)
        assert d.consts["thr1"] == expect and d.consts["thr2"] == expect
    # thresholds +inf: the linear observer x2 <- x2 + (1-theta2)*e/h exactly
    d = sihd.SIHD2(h=1e-3, alpha=NEXT_BELOW_1, mu=1.0, lambda1=1e4, lambda2=1e7, theta1=0.5, theta2=0.25)
    y = _rc(1e-3, 500)
    est = d.process(y)
    x1, x2 = y[0], 0.0
    for k in range(1, 500):
        e = y[k] - x1
        x2 = x2 + (0.75 / 1e-3) * e
        x1 = (y[k] - 0.5 * e) + 1e-3 * x2
        assert est.x2[k] == x2 and est.x1[k] == x1


# ------------------------------------------------------------------ gains
GAINS = [1e-300, 1e-150, 1e-20, 1.0, 1e20, 1e150, 1e300]


@pytest.mark.parametrize("cls,alpha", CASES, ids=IDS)
@pytest.mark.parametrize("mu", GAINS)
def test_huge_and_tiny_gains(cls, alpha, mu):
    """lambda*mu*h from ~1e-297 to ~1e303: a clear ValueError at construction, or finite
    estimates / a clear OverflowError on a noisy signal; never a NaN."""
    try:
        d = _make(cls, alpha, mu=mu)
    except ValueError as exc:
        assert "overflows float64" in str(exc) or "closed-form step would overflow" in str(exc)
        assert cls.method not in ("sihd1", "sihd2")  # their gains never overflow: thresholds are logs
        return
    assert not any(math.isnan(v) for v in d.consts.values())
    _finite_or_clear(d, _rc(1e-3, 400))
    _finite_or_clear(_make(cls, alpha, mu=mu), np.full(50, 2.0))


def test_sihd2_huge_gains_is_the_linear_observer():
    """mu = 1e300: lambda2*mu**2 overflows, the thresholds are +inf, SIHD-2 is (exactly) linear."""
    d = sihd.SIHD2(h=1e-3, alpha=0.7, mu=1e300, theta1=0.2, theta2=0.6)
    assert d.consts["thr1"] == math.inf and d.consts["thr2"] == math.inf
    y = _rc(1e-3, 300)
    ref = sihd.SIHD2(h=1e-3, alpha=0.7, mu=1e6, theta1=0.2, theta2=0.6)
    assert ref.consts["thr2"] > 1e3  # also entirely linear on this signal
    a, b = d.process(y), ref.process(y)
    assert np.array_equal(a.x1, b.x1) and np.array_equal(a.x2, b.x2)


def test_sihd_tiny_gains_hold_the_state():
    """mu = 1e-300: thresholds underflow to 0, e1 is never in SD, x2 is held at its initial value."""
    d = sihd.SIHD2(h=1e-3, alpha=0.75, mu=1e-300)
    assert d.consts["thr1"] == 0.0
    y = _rc(1e-3, 300)
    est = d.process(y)
    assert np.all(est.x2 == 0.0)
    # each step adds h*lambda1*mu*[e]^alpha, about 1e-297, far below half an ulp of |y[0]| (0.46):
    # x1 never moves
    assert y[0] != 0.0 and np.all(est.x1 == y[0])


@pytest.mark.parametrize("mu", [1e144, 1e155, 1e200])
def test_implicit_levant_huge_gain_is_exact_not_silently_wrong(mu):
    """The closed form squared h*lambda1*mu (inf above ~1.3e154, the root then 0 and the step
    silently wrong); it now uses hypot and stays exact for any finite gain."""
    d = sihd.ImplicitLevant(h=1e-3, mu=mu, lambda1=1e6, lambda2=1e-300)
    d.reset(x1=0.0, x2=0.0)
    x1, x2 = d.step(1e10)
    # the exact step: y - x1_new = rho^2 with rho ~ (y - h*x2_new)/(h*l1*mu): x1_new = y - 1e-274 or
    # less, i.e. y in float64; the step forms it as h*x2_new + h*l1*mu*rho, rho from a hypot and a
    # division: about four roundings of 1e10 (measured: exact)
    assert x1 == pytest.approx(1e10, rel=4 * np.finfo(np.float64).eps, abs=0)
    assert np.isfinite(x2)


# ------------------------------------------------------------------ quantised signals
@pytest.mark.parametrize("cls,alpha", CASES, ids=IDS)
def test_quantised_signal(cls, alpha):
    """An encoder-like staircase hits e1 = 0 exactly (and alpha = 1/2 gives [0]^0): finite."""
    h = 1e-3
    y = np.round(_rc(h, 2000, noise=0.0) * 50.0) / 50.0
    est = _finite_or_clear(_make(cls, alpha, h=h, mu=1.0, lambda1=20.0, lambda2=100.0), y)
    assert est is not None


def test_quantised_backward_difference_exact():
    """SIHD-2, theta = 0, linear regime, dyadic levels and h: x2 is exactly the backward difference."""
    h = 2.0**-10
    y = np.round(_rc(1e-3, 3000, noise=0.0) * 64.0) / 64.0
    est = sihd.SIHD2(h=h, alpha=0.75, mu=1e3).process(y)
    assert np.array_equal(est.x2[1:], np.diff(y) / h)


# ------------------------------------------------------------------ 1e300
@pytest.mark.parametrize("cls,alpha", CASES, ids=IDS)
@pytest.mark.parametrize("spike", [1e300, -1e300, 1.7e308])
def test_one_huge_sample(cls, alpha, spike):
    """One sample of 1e300 in a noisy signal: finite estimates or a clear OverflowError at or
    after that sample, and the stream can go on from the state before the failed block."""
    h = 1e-3
    y = _rc(h, 200)
    y[100] = spike
    d = _make(cls, alpha, h=h, mu=1.0, lambda1=20.0, lambda2=100.0)
    d.process(y[:50])
    try:
        est = d.process(y[50:])
    except OverflowError as exc:
        k = int(str(exc).split("at sample ")[1].split(" ")[0])
        assert k >= 50  # index within the block: the spike is at 50
        # the state is the one after y[:50]: the stream continues normally
        est2 = d.process(y[50:100])
        assert np.all(np.isfinite(est2.x2))
        return
    assert np.all(np.isfinite(est.x1)) and np.all(np.isfinite(est.x2))


def test_huge_sample_paper_sihd2():
    """The paper's SIHD-2 (h = 2e-4) absorbs a 1e300 outlier with finite estimates or a clear error."""
    h = 2e-4
    y = _rc(h, 2000)
    y[1000] = 1e300
    d = sihd.SIHD2(h=h, alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)
    _finite_or_clear(d, y)


def test_infinite_and_nan_samples_are_errors_not_values():
    d = sihd.SIHD2(h=1e-3)
    with pytest.raises(ValueError, match="infinite"):
        d.process(np.array([0.0, np.inf]))
    with pytest.raises(ValueError, match="NaN"):
        d.process(np.array([0.0, np.nan]))
    est = sihd.SIHD2(h=1e-3, nan_policy="predict").process(np.array([0.0, 1e-3, np.nan, 3e-3]))
    assert np.all(np.isfinite(est.x2))


# ------------------------------------------------- inputs that must be refused


def test_sihd_gains_of_a_reachable_branch_must_be_finite():
    """A gain that overflows is refused at construction when its branch can be reached."""
    with pytest.raises(ValueError, match=r"SIHD1: the effective gain \(lambda2/lambda1\)\*mu\*\(1-theta1\) overflows"
                                         r".*; reduce lambda2 or mu, or raise lambda1 or theta1"):
        sihd.SIHD1(h=1.0, mu=1e100, lambda2=1e300)
    with pytest.raises(ValueError, match=r"SIHD2: the effective gain \(1-theta2\)/h overflows.*; raise h or theta2"):
        sihd.SIHD2(h=1e-310, alpha=0.5, mu=1e10, lambda1=1e200, lambda2=1e300)
    # a product whose factors overflow but which float64 holds is computed, not refused
    d = sihd.SIHD2(h=1e-300, mu=1e10, lambda1=1e308, lambda2=1e308)
    assert d.consts["hg1"] == pytest.approx(1e18, rel=_exp_log_rtol(1e-300, 1e308, 1e10), abs=0)
    assert d.consts["hg2"] == pytest.approx(1e28, rel=_exp_log_rtol(1e-300, 1e308, 1e10, 1e10), abs=0)
    assert sihd.SIHD2(h=1e-100, mu=1e150, lambda2=1e10).consts["hg2"] == pytest.approx(
        1e210, rel=_exp_log_rtol(1e-100, 1e10, 1e150, 1e150), abs=0)
    # a gain of a branch that cannot be reached is not checked: here SD is empty (thr1 = 0)
    d = sihd.SIHD1(h=1e-3, alpha=0.5, lambda1=1e-300, lambda2=1e10)
    assert d.consts["thr1"] == 0.0
    np.testing.assert_array_equal(d.process(np.array([0.0, 1.0, 2.0])).x2, [0.0, 0.0, 0.0])
    # the same huge x2 gain is harmless where N2 can never saturate: the linear observer
    d = sihd.SIHD2(h=1.0, mu=1e100, lambda2=1e300)
    assert d.consts["thr1"] == math.inf and d.consts["thr2"] == math.inf
    np.testing.assert_array_equal(d.process(np.array([0.0, 1.0, 3.0])).x2, [0.0, 1.0, 2.0])


@pytest.mark.parametrize("method", sorted(sihd.METHODS))
def test_from_state_refuses_a_state_of_another_shape(method):
    """The kernels index the state without checks: a state of the wrong shape is refused."""
    d = sihd.make(method, 1e-3)
    d.process(np.sin(np.arange(50) * 1e-2))
    st = d.state
    good = np.array(st["internal"])
    for bad in (good[:, :1], np.zeros((1, good.shape[1] + 1)), good[0], np.zeros((1, 0))):
        st2 = dict(st, internal=bad.tolist())
        with pytest.raises(ValueError, match=r"state\['internal'\]"):
            sihd.from_state(st2)
    # the good one resumes exactly
    y = np.cos(np.arange(20) * 1e-2)
    np.testing.assert_array_equal(sihd.from_state(st).process(y).x2, d.process(y).x2)


def test_from_state_refuses_a_non_finite_last_timestamp():
    d = sihd.SIHD2(h=1e-3)
    d.process([0.0, 1.0], t=[0.0, 1e-3])
    for bad in (math.inf, math.nan, "0.1"):
        with pytest.raises((ValueError, TypeError), match=r"state\['t_last'\]"):
            sihd.from_state(dict(d.state, t_last=bad))


@pytest.mark.parametrize("value,exc", [("5", TypeError), (True, TypeError), (1j, TypeError), ([[1.0]], ValueError),
                                       (math.inf, ValueError), ("a", TypeError)])
def test_reset_values_are_checked_like_samples(value, exc):
    d = sihd.SIHD2(h=1e-3)
    with pytest.raises(exc, match="x1"):
        d.reset(x1=value)
    d.reset(x1=np.float32(2.0), x2=3)
    # e = 0: x2 is kept and x1 = (y - theta1*0) + h*x2, the same operations as here: the same bits
    assert d.step(2.0) == (2.0 + 1e-3 * 3.0, 3.0)


@pytest.mark.parametrize("t", [np.array([0.0, 0.01, 0.02]) + 1j, [False, True, True], ["0", "1", "2"], "012"])
def test_timestamps_must_be_real_numbers(t):
    with pytest.raises(TypeError, match="t must"):
        sihd.SIHD2(h=0.01).process([0.0, 1.0, 2.0], t=t)


def test_masked_samples_are_not_silently_used():
    y = np.ma.masked_array([0.0, 1.0, 5.0, 3.0], mask=[0, 0, 1, 0])
    with pytest.raises(TypeError, match=r"masked.*filled\(np.nan\)"):
        sihd.SIHD2(h=1.0).process(y)
    # the advice given works, and an array without masked values is accepted as it is
    est = sihd.SIHD2(h=1.0, nan_policy="predict").process(y.filled(np.nan))
    assert np.all(np.isfinite(est.x2))
    np.testing.assert_array_equal(sihd.SIHD2(h=1.0).process(np.ma.masked_array([0.0, 1.0])).x2, [0.0, 1.0])


def test_huge_python_int_parameter_names_the_parameter():
    with pytest.raises(ValueError, match=r"h=<an integer of about 401 digits> is out of range: h must be in \(0, inf\)"):
        sihd.SIHD2(h=10**400)
    with pytest.raises(ValueError, match=r"mu=<an integer of about 5001 digits> is out of range"):
        sihd.SIHD2(h=1e-3, mu=10**5000)  # too long for Python to print
    with pytest.raises(ValueError, match=r"x1=<an integer of about 603 digits> is beyond the float64 range"):
        sihd.SIHD2(h=1e-3).reset(x1=2**2000)
    assert sihd.SIHD2(h=10**3).h == 1000.0  # an int that fits is a float like any other


@pytest.mark.parametrize("method", sorted(m for m in sihd.METHODS if sihd.make(m, 1e-3).supports_irregular))
def test_a_step_beyond_the_doubles_is_refused_without_a_warning(method):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow warning on the way
        with pytest.raises(ValueError, match=r"t\[1\] - t\[0\] = 1e\+308 - -1e\+308 overflows float64"):
            sihd.make(method, 1e-3).process([0.0, 1.0, 2.0], t=[-1e308, 1e308, 1.5e308])
        d = sihd.make(method, 1e-3)  # the same step across two blocks
        d.process([0.0], t=[-1e308])
        before = d.state
        with pytest.raises(ValueError, match=r"t\[0\] - \(the last timestamp already processed\) = 1e\+308 - "
                                             r"-1e\+308 overflows float64"):
            d.process([1.0], t=[1e308])
        assert d.state == before
