"""Properties of every kernel scheme of :mod:`sihd.schemes`, by hypothesis.

For random admissible parameters and finite bounded inputs:

- outputs are finite, or the run stops with an OverflowError (never a silent
  NaN/inf), and an error leaves the state untouched;
- streaming (``step``) equals batch (``process``), bit for bit;
- blocks equal the whole, and a state saved (JSON) in the middle and restored
  gives the identical remainder;
- float32 input gives the float64 result of the same values;
- scale equivariance: scaling y by a > 0 and mu by a**(1-alpha) scales x1
  and x2 by a (docs/core.md). The thresholds ``(l1*mu*h/(1-theta1))**(1/(1-alpha))``
  and ``(l2*mu**2*h**2/(1-theta2))**(1/(2-2alpha))`` and every correction
  term are homogeneous of degree one in (y, mu**(1/(1-alpha))), so the
  identity is exact in real arithmetic. In floating point, with a a power of
  two, it is exact bit for bit for the linear high-gain observer
  (alpha = 1: mu unchanged), for the implicit Levant scheme with a = 4**k
  (mu scaled by 2**k, every operation scales exactly) and for the linear
  regime of SIHD-2; elsewhere each step agrees to a few ulp (mu*a**(1-alpha)
  and the exp/log of the powers are rounded) and a trajectory agrees to
  rounding only where the recursion is not chaotic (see docs/robustness.md).

Profiles: CI runs a few hundred examples in all; the full run (the
``@pytest.mark.slow`` twins, or every test with
``SIHD_HYPOTHESIS_PROFILE=full``) several thousand.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from conftest import FULL
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import sihd
from sihd.schemes import SCHEMES

#: unit roundoff of float64 (one ulp of 1.0)
EPS = float(np.finfo(np.float64).eps)


def prop(n_ci: int, n_full: int, **strategies):
    """Build a CI test and its ``slow`` full twin from one property function."""

    def deco(fn):
        ci = settings(max_examples=n_full if FULL else n_ci)(given(**strategies)(fn))
        full = pytest.mark.slow(settings(max_examples=n_full)(given(**strategies)(fn)))
        return ci, full

    return deco


# ------------------------------------------------------------ strategies
def _log_uniform(lo_exp: float, hi_exp: float):
    return st.floats(lo_exp, hi_exp).map(lambda x: 10.0**x)


def _value(name: str, rng):
    if name == "mu":
        return _log_uniform(-3, 3)
    if name.startswith("lambda"):
        return _log_uniform(-2, 7)
    lo, hi = rng.lo, rng.hi
    return st.floats(lo, hi, exclude_min=not rng.lo_closed, exclude_max=not rng.hi_closed)


@st.composite
def scheme_and_params(draw, schemes=SCHEMES):
    cls = draw(st.sampled_from(schemes))
    params = {name: draw(_value(name, rng)) for name, rng in cls.param_ranges.items()}
    h = draw(_log_uniform(-5, -1))
    return cls, h, params


def _clean(x: float) -> float:
    # keep |y| in {0} U [1e-6, 1e6]: scaled values never reach the subnormals
    return 0.0 if abs(x) < 1e-6 else x


SAMPLE = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False, allow_subnormal=False).map(_clean)


@st.composite
def signals(draw, min_size=1, max_size=80):
    """Rough (arbitrary samples) or smooth-plus-noise signals, float64 (n,)."""
    kind = draw(st.sampled_from(["rough", "smooth", "quantised"]))
    if kind == "rough":
        return np.array(draw(st.lists(SAMPLE, min_size=min_size, max_size=max_size)), dtype=np.float64)
    n = draw(st.integers(min_size, max_size))
    amp = draw(_log_uniform(-3, 5))
    freq = draw(st.floats(0.0, 0.5))
    noise = draw(st.floats(0.0, 0.2))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    y = amp * (np.sin(2 * np.pi * freq * np.arange(n) + 1.0) + noise * rng.standard_normal(n))
    if kind == "quantised":
        q = amp / 64
        y = np.round(y / q) * q
    return y


def _run(d, y):
    """(x1, x2) or the OverflowError raised (with the state it left)."""
    before = None if d._st is None else d._st.copy()
    try:
        est = d.process(y)
    except OverflowError as exc:
        return exc, before
    return est, None


# ------------------------------------------------------------ properties
@prop(60, 1500, sp=scheme_and_params(), y=signals())
def _finite_or_overflow_error(sp, y):
    cls, h, params = sp
    d = cls(h=h, **params)
    d.process(y[:1])
    st0 = d._st.copy()
    res, _ = _run(d, y)
    if isinstance(res, OverflowError):
        assert "overflowed" in str(res) and "reduce the gains" in str(res)
        # the failed block left the state exactly as it was
        assert np.array_equal(d._st, st0)
    else:
        assert np.all(np.isfinite(res.x1)) and np.all(np.isfinite(res.x2))
        assert res.x1.dtype == np.float64 and res.x1.shape == y.shape


test_finite_or_overflow_error, test_finite_or_overflow_error_full = _finite_or_overflow_error


@prop(50, 1000, sp=scheme_and_params(), y=signals(max_size=50))
def _streaming_equals_batch(sp, y):
    cls, h, params = sp
    batch, _ = _run(cls(h=h, **params), y)
    d = cls(h=h, **params)
    x1 = np.empty_like(y)
    x2 = np.empty_like(y)
    for k, v in enumerate(y):
        try:
            x1[k], x2[k] = d.step(float(v))
        except OverflowError:
            # the batch run fails too, at the same sample
            assert isinstance(batch, OverflowError)
            assert f"at sample {k} (" in str(batch)
            return
    assert not isinstance(batch, OverflowError)
    assert np.array_equal(x1, batch.x1) and np.array_equal(x2, batch.x2)


test_streaming_equals_batch, test_streaming_equals_batch_full = _streaming_equals_batch


@prop(50, 1000, sp=scheme_and_params(), y=signals(min_size=2),
      cuts=st.lists(st.floats(0, 1), min_size=1, max_size=4))
def _blocks_equal_whole_and_state_resumes(sp, y, cuts):
    cls, h, params = sp
    whole, _ = _run(cls(h=h, **params), y)
    n = y.shape[0]
    idx = sorted({min(n - 1, max(1, int(c * n))) for c in cuts})
    bounds = [0, *idx, n]
    d = cls(h=h, **params)
    parts1, parts2 = [], []
    for i, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
        if b <= a:
            continue
        if i == 1:
            # save the state mid-stream through JSON and continue from a new object
            d = sihd.from_state(json.loads(json.dumps(d.state)))
            assert type(d) is cls
        if isinstance(whole, OverflowError):
            # the whole run overflowed (rare: about 1 draw in 2000): the block holding
            # that sample overflows too, and the blocks before it match the whole run's prefix
            try:
                est = d.process(y[a:b])
            except OverflowError as exc:
                k = int(re.search(r"at sample (\d+) \(", str(whole)).group(1))
                assert a <= k < b and f"at sample {k - a} (" in str(exc)
                return
        else:
            est = d.process(y[a:b])
        parts1.append(est.x1)
        parts2.append(est.x2)
    assert not isinstance(whole, OverflowError), "the whole run overflowed, the blocks did not"
    assert np.array_equal(np.concatenate(parts1), whole.x1)
    assert np.array_equal(np.concatenate(parts2), whole.x2)


test_blocks_equal_whole_and_state_resumes, test_blocks_equal_whole_and_state_resumes_full = \
    _blocks_equal_whole_and_state_resumes


@prop(40, 800, sp=scheme_and_params(), y=signals())
def _float32_input_gives_float64_result(sp, y):
    cls, h, params = sp
    y32 = y.astype(np.float32)
    r32, _ = _run(cls(h=h, **params), y32)
    r64, _ = _run(cls(h=h, **params), y32.astype(np.float64))
    if isinstance(r64, OverflowError):
        assert isinstance(r32, OverflowError) and str(r32) == str(r64)
        return
    assert r32.x1.dtype == np.float64 and r32.x2.dtype == np.float64
    assert np.array_equal(r32.x1, r64.x1) and np.array_equal(r32.x2, r64.x2)


test_float32_input_gives_float64_result, test_float32_input_gives_float64_result_full = \
    _float32_input_gives_float64_result


def _alpha_of(cls, params):
    return {"explicit_levant": 0.5, "implicit_levant": 0.5, "high_gain": 1.0}.get(cls.method, params.get("alpha"))


def _one_step(d, x1, x2, y):
    d.reset(x1=x1, x2=x2)
    return d.step(float(y))


@prop(80, 2000, sp=scheme_and_params(), x1=SAMPLE, x2=SAMPLE, y=SAMPLE, k=st.integers(-10, 10))
def _scale_equivariance_one_step(sp, x1, x2, y, k):
    """One step from the same (scaled) state: a*step(x, y; mu) == step(a*x, a*y; mu*a**(1-alpha))."""
    cls, h, params = sp
    alpha = _alpha_of(cls, params)
    a = 2.0**k
    d = cls(h=h, **params)
    scaled = dict(params)
    scaled["mu"] = params["mu"] * a ** (1.0 - alpha)
    ds = cls(h=h, **scaled)
    e = abs(y - x1)
    for thr in (d.consts["thr1"], d.consts["thr2"]):
        # A branch decision this close to a threshold may flip on the rounding of the threshold
        # (exp of a sum of logs divided by 1-alpha: its relative error is eps times those logs
        # over 1-alpha, up to about 1e-12 here). The band only discards draws; it is rare (the
        # drawn errors and thresholds are spread over decades) and does not widen the comparison.
        assume(not (math.isfinite(thr) and abs(e - thr) <= 1e-9 * thr))
    # No overflow can occur here (an OverflowError fails the test): |x1|, |x2|, |y| <= 1e6, so
    # |e| <= 2e6, and the largest gain h*lambda*mu**2 is 0.1*1e7*1e6 = 1e12, scaled by a <= 2**10:
    # every term stays below 1e22.
    n1, n2 = _one_step(d, x1, x2, y)
    s1, s2 = _one_step(ds, a * x1, a * x2, a * y)
    # Both sides agree to rounding. a is a power of two and every value is 0 or normal, so
    # a*x1, a*x2, a*y and the error a*e are exact; what differs is mu*a**(1-alpha) (2 roundings,
    # doubled in mu**2), the 2-4 roundings of the gains built from it, and each side's signed power
    # spow(e, p) = exp2(p*log2|e|): its relative error is ln2*|p*log2|e||*eps plus 2 ulp, with
    # |log2|e|| <= 82 (|e| from 2**-72, the smallest difference of two values >= 1e-6, times
    # 2**-10, up to 2e6*2**10), i.e. at most 59*eps per side, 118*eps for the two. With the
    # gains' 10*eps and the sums' roundings (each term bounded by the magnitudes m1, m2 below) the
    # difference stays under 130*eps*a*m; 256*eps is that with a margin of two (the largest
    # measured over 20000 draws is 13*eps).
    # The implicit scheme solves for r = y - x1_new: a root found to the rounding of its equation
    # (a few eps times the equation's scale |b|, b = y - x1 - h*x2; the slope of the equation is
    # >= 1) moves x1 by that much and the x2 increment h*lambda2*[r]**(2a-1) by that much over h,
    # so its x2 scale has |b|/h beside |x2| + |x2_new|.
    tol = 256 * EPS
    m1 = abs(x1) + abs(y) + abs(n1) + h * (abs(x2) + abs(n2))
    m2 = abs(x2) + abs(n2)
    if cls.method == "implicit_homogeneous":
        m2 += abs(y - x1 - h * x2) / h
    assert abs(s1 - a * n1) <= tol * a * m1
    assert abs(s2 - a * n2) <= tol * a * m2


test_scale_equivariance_one_step, test_scale_equivariance_one_step_full = _scale_equivariance_one_step


EXACT_SCALING = [s for s in SCHEMES if s.method in ("high_gain", "implicit_levant")]


@prop(40, 1000, sp=scheme_and_params(EXACT_SCALING), y=signals(), k=st.integers(-5, 5))
def _scale_equivariance_exact_trajectories(sp, y, k):
    """alpha = 1 with a = 2**k, implicit Levant with a = 4**k: the whole trajectory scales bit for bit."""
    cls, h, params = sp
    alpha = _alpha_of(cls, params)
    a = 2.0**k if alpha == 1.0 else 4.0**k
    scaled = dict(params)
    scaled["mu"] = params["mu"] * a ** (1.0 - alpha)
    r, _ = _run(cls(h=h, **params), y)
    rs, _ = _run(cls(h=h, **scaled), a * y)
    # an overflowing run (about 1 draw in 2000, measured) has no trajectory to compare; the scaled run
    # may overflow at another sample than the unscaled one, so the draw is discarded (the overflow
    # itself is checked by test_finite_or_overflow_error and test_blocks_equal_whole_and_state_resumes)
    assume(not isinstance(r, OverflowError) and not isinstance(rs, OverflowError))
    assert np.array_equal(rs.x1, a * r.x1) and np.array_equal(rs.x2, a * r.x2)


test_scale_equivariance_exact_trajectories, test_scale_equivariance_exact_trajectories_full = \
    _scale_equivariance_exact_trajectories


@prop(40, 800, h=_log_uniform(-4, -2), alpha=st.floats(0.5, 1.0, exclude_max=True),
      theta1=st.floats(0.0, 0.95), theta2=st.floats(0.0, 0.95), k=st.integers(-8, 8), y=signals(min_size=2))
def _sihd2_linear_regime_scales_exactly(h, alpha, theta1, theta2, k, y):
    """SIHD-2 with every |e1| inside both thresholds is the linear observer: exact scaling."""
    a = 2.0**k
    mu = 1e3 * (1.0 + np.max(np.abs(y)))  # thresholds far above any error of this run
    d = sihd.SIHD2(h=h, alpha=alpha, mu=mu, theta1=theta1, theta2=theta2)
    assume(min(d.consts["thr1"], d.consts["thr2"]) > 1e3 * (1.0 + 4 * np.max(np.abs(y))))
    ds = sihd.SIHD2(h=h, alpha=alpha, mu=mu * a ** (1 - alpha), theta1=theta1, theta2=theta2)
    r = d.process(y)
    e = np.abs(y[1:] - r.x1[:-1])
    assume(np.all(e < 1e-3 * min(d.consts["thr1"], d.consts["thr2"])))
    rs = ds.process(a * y)
    assert np.array_equal(rs.x1, a * r.x1) and np.array_equal(rs.x2, a * r.x2)


test_sihd2_linear_regime_scales_exactly, test_sihd2_linear_regime_scales_exactly_full = \
    _sihd2_linear_regime_scales_exactly


# paper's tuned parameters (Section VI) whose recursions are not chaotic on the RC signal
# (docs/robustness.md, 1-ulp sensitivity below 1e-12): trajectories scale to rounding
PAPER_ROBUST = [
    ("sihd1", 2e-4, dict(alpha=0.64, mu=400.0, theta1=0.95)),
    ("sihd2", 2e-3, dict(alpha=0.65, mu=99.9, theta1=0.75, theta2=0.73)),
    ("sihd1", 2e-3, dict(alpha=0.77, mu=400.0, theta1=0.71)),
]


def _rc_signal(h, n, seed=0, noise=2e-3):
    t = np.arange(n) * h
    w, tau = 64.71, 0.01
    vc = (np.sin(w * t) - w * tau * np.cos(w * t)) / (1 + (w * tau) ** 2)
    return vc + noise * np.random.default_rng(seed).standard_normal(n)


@pytest.mark.parametrize("method,h,params", PAPER_ROBUST)
@pytest.mark.parametrize("a", [1e-3, 3.7, 2.0**10])
def test_scale_equivariance_trajectory_paper_parameters(method, h, params, a):
    y = _rc_signal(h, 4000)
    alpha = params["alpha"]
    r = sihd.make(method, h, **params).process(y)
    rs = sihd.make(method, h, **{**params, "mu": params["mu"] * a ** (1 - alpha)}).process(a * y)
    # a not a power of two: a*y, mu*a**(1-alpha) and rs/a are rounded, and each step's rounding
    # differs. x1 follows y, so its difference is a few roundings of max|y|; x2 is a difference
    # quotient of y, so a rounding of y shows in it divided by h: its scale is eps*max|y|/h. These
    # recursions contract (1-ulp sensitivity below 1e-12, docs/robustness.md): the differences do
    # not grow along the 4000 steps. Measured: x1 within 3.6*eps*max|y|, x2 within
    # 1.3*eps*max|y|/h; 16 is a margin of about ten.
    ymax = np.max(np.abs(y))
    assert np.max(np.abs(rs.x2 / a - r.x2)) <= 16 * EPS * ymax / h
    assert np.max(np.abs(rs.x1 / a - r.x1)) <= 16 * EPS * ymax


def test_scale_equivariance_fails_with_the_wrong_exponent():
    """The exponent matters: scaling mu by a (not a**(1-alpha)) does not scale the estimates."""
    h, params = 2e-3, dict(alpha=0.77, mu=400.0, theta1=0.71)
    y = _rc_signal(h, 2000)
    a = 10.0
    r = sihd.SIHD1(h=h, **params).process(y)
    rs = sihd.SIHD1(h=h, **{**params, "mu": params["mu"] * a}).process(a * y)
    # not a rounding tolerance: the wrong exponent changes the gains by a**alpha = 5.9, and the
    # estimates by 2.3 RMS(x2); 1e-3 RMS is ten orders above the rounding of the right exponent
    # (the test above) and three below the measured difference
    assert np.max(np.abs(rs.x2 / a - r.x2)) > 1e-3 * np.sqrt(np.mean(r.x2**2))


# ------------------------------------------------------------ 1-ulp sensitivity (sihd.tuning.sensitivity)
from sihd.tuning.sensitivity import sensitivity_population, ulp_sensitivity  # noqa: E402
from sihd.tuning import KERNEL_CODES  # noqa: E402


def test_sensitivity_linear_observer_oracle():
    """SIHD-2, theta = 0, linear regime: x2 is the backward difference, so one ulp u of
    y[k] moves x2[k] and x2[k+1] by about u/h and nothing after that."""
    h = 1e-3
    y = _rc_signal(h, 2000, noise=1e-3)
    k = 700
    r = ulp_sensitivity("sihd2", {"alpha": 0.75, "mu": 1e3}, y, h, k=k)
    u = float(np.nextafter(y[k], np.inf) - y[k])
    # not a rounding tolerance: the change is u/h up to the rounding of the perturbed steps,
    # which can halve or double a 1-ulp difference (measured 1.02*u/h); a factor of four each
    # way is the oracle's bracket. Relative to RMS(x2) (about 0.3 here) u/h is near 1e-15: a
    # change above 1e-12 would be an amplification by a thousand, which a backward difference
    # does not have.
    assert 0.25 * u / h <= r.abs_x2 <= 4 * u / h
    assert r.robust and r.rel_x2 < 1e-12 and r.k == k


def test_sensitivity_detects_chaos():
    """The paper's SIHD-2 at h = 2e-4 on low noise (N2 switching on the noise, docs/core.md):
    one ulp changes later x2 by a sizable fraction of its RMS; SIHD-1 stays robust."""
    h = 2e-4
    y = _rc_signal(h, 5000, noise=5e-4, seed=2) * 5.0
    # several perturbed positions: a single 1-ulp change can be absorbed by the rounding of
    # its own step, whatever the dynamics (the measure keeps the largest over positions)
    ks = [500, 1000, 1500, 2000, 2500, 3000]
    r2 = ulp_sensitivity("sihd2", dict(alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37), y, h, k=ks)
    r1 = ulp_sensitivity("sihd1", dict(alpha=0.64, mu=400.0, theta1=0.95), y, h, k=ks)
    # not rounding tolerances: the chaotic recursion moves x2 by 0.34 RMS (measured), the robust
    # one by nothing (0.0 measured); the bounds sit orders of magnitude from both, on either
    # side of sihd.tuning.sensitivity.ROBUST_RTOL = 1e-6
    assert r2.rel_x2 > 1e-4 and not r2.robust
    assert r1.rel_x2 < 1e-12 and r1.robust


@prop(25, 400, sp=scheme_and_params(), y=signals(min_size=3, max_size=60), kf=st.floats(0, 1))
def _population_equals_single(sp, y, kf):
    """sensitivity_population scores a row exactly as ulp_sensitivity measures it."""
    cls, h, params = sp
    n = y.shape[0]
    k = min(n - 1, int(kf * n))
    code, fixed = KERNEL_CODES[cls.method]
    v = {**fixed, **params}
    row = [v.get("alpha", 1.0), v["mu"], v["lambda1"], v["lambda2"], v.get("theta1", 0.0), v.get("theta2", 0.0)]
    out = sensitivity_population(cls.method, np.array([row, row]), y, h, k=k)
    try:
        r = ulp_sensitivity(cls.method, params, y, h, k=k)
    except OverflowError:
        assert np.all(np.isinf(out))
        return
    assert out[0, 1] == r.abs_x2 and out[1, 1] == r.abs_x2
    # the relative change divides that same absolute change by RMS(x2[k:]), accumulated in
    # another order: a sum of n - k <= 60 squares differs by at most (n - k)*eps relative, the
    # square root halves it, the scalings and the division add 4 roundings; 2*(n - k + 4)*eps
    # is that with a margin of two
    if math.isinf(r.rel_x2):
        assert math.isinf(out[0, 0])
    else:
        assert out[0, 0] == pytest.approx(r.rel_x2, rel=2 * (n - k + 4) * EPS, abs=0.0)


test_sensitivity_population_equals_single, test_sensitivity_population_equals_single_full = _population_equals_single


def test_sensitivity_population_bad_input():
    with pytest.raises(ValueError, match="no population kernel"):
        sensitivity_population("butterworth", np.zeros((1, 6)), np.zeros(10), 1e-3)
    with pytest.raises(ValueError, match="shape"):
        sensitivity_population("sihd2", np.zeros((1, 5)), np.zeros(10), 1e-3)
    with pytest.raises(ValueError, match="finite"):
        sensitivity_population("sihd2", np.ones((1, 6)) * 0.7, np.array([0.0, np.nan, 1.0]), 1e-3)
    with pytest.raises(ValueError, match="k="):
        ulp_sensitivity("sihd2", {}, np.zeros(10), 1e-3, k=10)


def test_prefer_insensitive_breaks_ties_only():
    """Equal SSE: the insensitive row wins; a clearly better SSE wins whatever its sensitivity."""
    from sihd.tuning.sensitivity import prefer_insensitive

    h = 2e-4
    y = _rc_signal(h, 5000, noise=5e-4, seed=2) * 5.0
    chaotic = [0.76, 0.74, 1e6, 1e6, 0.98, 0.37]
    calm = [0.64, 400.0, 1e6, 1e6, 0.95, 0.0]
    P = np.array([chaotic, calm])
    s = sensitivity_population("sihd2", P, y, h)[:, 0]
    # the chaotic and the calm rows of test_sensitivity_detects_chaos; the scores below are
    # equal, within prefer_insensitive's default rtol = 1e-6 (1e-9 apart), or 1% apart
    assert s[0] > 1e-4 > 1e-12 > s[1]
    assert prefer_insensitive("sihd2", P, [1.0, 1.0], y, h) == 1
    assert prefer_insensitive("sihd2", P, [1.0, 1.0 + 1e-9], y, h) == 1
    assert prefer_insensitive("sihd2", P, [1.0, 1.01], y, h) == 0
    assert prefer_insensitive("sihd2", P, [np.inf, np.inf], y, h) == 0
    assert prefer_insensitive("sihd2", P[::-1], [1.0, 1.0], y, h) == 0
