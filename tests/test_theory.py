"""Section II and Theorems 1-2 (sihd.theory), checked by simulation and closed forms."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest
from hypothesis import assume, event, example, given, settings
from hypothesis import strategies as st
from scipy.optimize import fsolve

import sihd
from sihd import theory as T

# Fig. 1 of the paper: h*a = 1e-3, h*b = 1.7783 (h = 1 s here: only the products matter)
HA, HB = 1e-3, 1.7783


# ---------------------------------------------------------------- Section II
def test_fig1_limit_cycle_amplitude_equals_bound9_and_is_below_bound10():
    for z0 in (0.2, 1.0):  # Fig. 1's bullet and Fig. 2's start
        c = T.limit_cycle(1.0, HA, HB, 0.75, z0=z0)
        b9, b10 = T.bound9(1.0, HA, HB, 0.75), T.bound10(1.0, HA, HB, 0.75)
        assert c.found and c.period == 2
        assert abs(c.amplitude - b9) <= 0.01 * b9
        assert abs(c.amplitude - 0.625) < 0.001  # the paper's "about 0.6" / the reading's 0.625
        assert c.max_abs < b10 and c.z_os2 < b10 and -c.z_os1 < b10
    # independent oracle: the 2-cycle solves z2 = f(z1), z1 = f(z2)
    f = lambda z: T.shifted_map(z, 1.0, HA, HB, 0.75)  # noqa: E731
    z1, z2 = fsolve(lambda v: [f(v[0]) - v[1], f(v[1]) - v[0]], [-0.6, 0.6], xtol=1e-14)
    assert c.z_os1 == pytest.approx(z1, abs=1e-9) and c.z_os2 == pytest.approx(z2, abs=1e-9)


@settings(max_examples=40)
@given(alpha=st.floats(0.3, 0.9), hb=st.floats(0.05, 3.0))
def test_bound9_is_the_exact_2cycle_amplitude_without_perturbation(alpha, hb):
    # a = 0: the symmetric 2-cycle -z = z - hb*z^alpha has z = (hb/2)^(1/(1-alpha)) exactly,
    # and it is attracting (slope of f at the cycle: 1 - 2*alpha, in (-1, 1))
    r = (hb / 2.0) ** (1.0 / (1.0 - alpha))
    c = T.limit_cycle(1.0, 0.0, hb, alpha, z0=0.9 * r, n_max=4000, rtol=1e-11)
    assert c.period == 2
    assert c.amplitude == pytest.approx(T.bound9(1.0, 0.0, hb, alpha), rel=1e-8)
    assert c.amplitude < T.bound10(1.0, 0.0, hb, alpha)


@settings(max_examples=60)
@given(z=st.floats(-5, 5), zp=st.floats(-5, 5))
def test_quarters_stable_iff_contracting(z, zp):
    q = int(T.quarter(z, zp))
    if abs(zp) == abs(z):
        assert q == 0
    else:
        assert q in (1, 2, 3, 4)
        assert T.QUARTER_STABLE[q] == (abs(zp) < abs(z))


def test_fig1_curve_crosses_unstable_quarters_near_zero_and_stable_far():
    z = np.array([0.05, 0.3, 1.0, 1.2, -0.05, -0.3, -1.0, -1.2])
    q = T.quarter(z, T.shifted_map(z, 1.0, HA, HB, 0.75))
    assert q.tolist() == [3, 3, 4, 4, 1, 1, 2, 2]  # inside the cycle: expands; outside: contracts


def test_alpha2_diamonds_are_on_the_anti_diagonal():
    d = T.attraction_domain(1.0, HA, HB, 2.0)
    assert d.stable and d.z_minus < 0 < d.z_plus
    for zd in (d.z_minus, d.z_plus):
        assert T.shifted_map(zd, 1.0, HA, HB, 2.0) == pytest.approx(-zd, rel=1e-10)
    # closed forms of the two quadratics (alpha = 2)
    eeq = math.sqrt(HA / HB)
    up = (1 + math.sqrt(1 - HB * (2 * eeq - HA))) / HB
    vm = (1 + math.sqrt(1 + HB * (2 * eeq - HA))) / HB
    assert d.z_plus == pytest.approx(up - eeq, rel=1e-12)
    assert d.z_minus == pytest.approx(-vm - eeq, rel=1e-12)


@settings(max_examples=40)
@given(u=st.floats(-0.999, 0.999), v=st.floats(1.001, 3.0), sign=st.sampled_from([-1.0, 1.0]))
def test_alpha2_converges_inside_diamonds_and_diverges_outside(u, v, sign):
    d = T.attraction_domain(1.0, HA, HB, 2.0)
    inside = T.iterate_map(u * d.inner, 1.0, HA, HB, 2.0, 3000)
    assert np.all(np.isfinite(inside)) and abs(inside[-1]) < 1e-9
    outside = T.iterate_map(sign * v * d.outer, 1.0, HA, HB, 2.0, 3000)
    assert not np.isfinite(outside[-1])


# ------------------------------------------------------------ conditions
@settings(max_examples=60)
@given(h=st.floats(1e-5, 1e-1), alpha=st.floats(0.5, 0.97), e2M=st.floats(1e-3, 1e4),
       cond=st.sampled_from(["(26)", "(27)"]))
def test_proposed_gain_is_the_exact_threshold(h, alpha, e2M, cond):
    g = T.propose_lambda1_mu(h, alpha, e2M, margin=1.0 + 1e-7, condition=cond)
    assert T.check_conditions(h, g, 1.0, alpha, e2M)[cond].holds
    assert not T.check_conditions(h, g / (1.0 + 1e-5), 1.0, alpha, e2M)[cond].holds
    # the split between lambda1 and mu does not matter
    assert T.check_conditions(h, g / 7.0, 7.0, alpha, e2M)[cond].holds


@settings(max_examples=60)
@given(h=st.floats(1e-5, 1e-1), alpha=st.floats(0.5, 0.97), e2M=st.floats(1e-3, 1e4), lg=st.floats(-3, 3))
def test_condition27_is_the_sd_hypothesis_and_26_implies_it(h, alpha, e2M, lg):
    g = T.propose_lambda1_mu(h, alpha, e2M, margin=1.0 + 1e-12, condition="(27)") * 10.0**lg
    r = T.check_conditions(h, g, 1.0, alpha, e2M)
    assume(abs(lg) > 1e-6)
    assert r["(27)"].holds == r["h*e2M in SD"].holds
    if r["(26)"].holds:
        assert r["(27)"].holds


# ------------------------------------------------------------ simulations
def test_double_integrator_closed_form():
    h, p, x10, x20 = 0.01, 3.0, 0.5, -2.0
    x1, x2 = T.discrete_double_integrator(h, np.full(101, p), x10, x20)
    k = np.arange(101)
    np.testing.assert_allclose(x2, x20 + k * h * p, rtol=0, atol=1e-12)
    np.testing.assert_allclose(x1, x10 + k * h * x20 + h * h * p * k * (k + 1) / 2, rtol=0, atol=1e-12)


def test_theorem2_is_attained_by_a_constant_perturbation():
    # dead-beat regime: e2 = h*p and e1 = h^2*p exactly, the bounds are tight
    h, p = 2e-3, 1.7
    r = T.simulate_error_dynamics(sihd.SIHD2(h=h, alpha=0.7), p, 2.0, 500, x0=(0.3, 1.0))
    assert r.status == "confirmed" and r.theorem == "Theorem 2"
    np.testing.assert_allclose(r.e2[r.steady_start:], h * p, rtol=1e-9)
    np.testing.assert_allclose(r.e1[r.steady_start:], h * h * p, rtol=1e-6)
    assert r.bounds.e2 == pytest.approx(h * 2.0) and r.bounds.e1 == pytest.approx(h * h * 2.0)


def _perturbation(kind, p_M, w):
    if kind == "constant":
        return 0.97 * p_M
    if kind == "sine":
        return lambda t: 0.97 * p_M * np.sin(w * t + 0.3)
    return lambda t: 0.97 * p_M * np.sign(np.sin(w * t + 0.3))  # not slowly varying


_T2_GIVEN = given(h=st.floats(1e-4, 5e-2), alpha=st.floats(0.5, 0.95), mu=st.floats(0.1, 100.0),
                  p_M=st.floats(0.1, 100.0), kind=st.sampled_from(["constant", "sine", "square"]),
                  w=st.floats(0.5, 200.0), margin=st.floats(0.3, 30.0), n2=st.floats(0.03, 100.0),
                  x20=st.floats(-1.0, 1.0))


def _check_theorem2(h, alpha, mu, p_M, kind, w, margin, n2, x20):
    """SIHD-2 (theta = 0) on (13): Theorem 2 whenever the checker says the conditions hold."""
    n = 1500
    x20 = x20 * 50.0 * h * p_M  # initial derivative error (x2_hat(0) = 0)
    e2M = 2.0 * (abs(x20) + p_M * n * h) + h * p_M
    lambda1 = T.propose_lambda1_mu(h, alpha, e2M, margin=1.0 + 1e-9) * margin / mu
    # lambda2 such that h^2*p_M = thr2/n2 (n2 < 1: the N2 window condition fails)
    lambda2 = (n2 * h * h * p_M) ** (2.0 - 2.0 * alpha) / (mu * mu * h * h)
    d = sihd.SIHD2(h=h, alpha=alpha, mu=mu, lambda1=lambda1, lambda2=lambda2)
    r = T.simulate_error_dynamics(d, _perturbation(kind, p_M, w), p_M, n, x0=(0.0, x20), e2M=e2M)
    assert r.theorem == "Theorem 2"
    if not r.conditions.holds:
        event("conditions fail")
        assert r.status == "not guaranteed"
        assert all(name in r.message for name in r.conditions.failed)
        return
    event("conditions hold")
    # e1 reaches SD at once (e1(0) = 0); N2's saturated phase lasts at most |e2(0)|/(D - h*p_M) steps
    D = (lambda2 * mu * mu * h ** (2 * alpha)) ** (1.0 / (2.0 - 2.0 * alpha))
    assume(abs(x20) < 0.4 * n * (D - h * p_M))
    assert r.status == "confirmed", r.message
    assert r.max_e2 <= h * p_M + r.tol_e2
    assert r.max_e1 <= h * h * p_M + r.tol_e1


test_sihd2_steady_state_satisfies_theorem2_when_conditions_hold = settings(max_examples=30)(
    _T2_GIVEN(_check_theorem2))
test_sihd2_theorem2_exhaustive = pytest.mark.slow(settings(max_examples=500)(_T2_GIVEN(_check_theorem2)))

_T1_GIVEN = given(h=st.floats(1e-4, 5e-2), alpha=st.floats(0.5, 0.95), mu=st.floats(0.1, 100.0),
                  p_M=st.floats(0.1, 100.0), hb=st.floats(1e-2, 3.0),
                  kind=st.sampled_from(["constant", "sine", "square"]), w=st.floats(0.5, 200.0),
                  margin=st.floats(0.3, 30.0), k0=st.floats(-3.0, 3.0))


def _check_theorem1(h, alpha, mu, p_M, hb, kind, w, margin, k0):
    """SIHD-1 (theta1 = 0) on (13): Theorem 1 (eq10 reading) whenever the conditions hold."""
    # parametrize by h*b of the map (29): b = lambda2*mu*h^(alpha-1)/lambda1; then M does not depend on lambda1
    e_eq = (p_M * h / hb) ** (1.0 / alpha)
    M = e_eq + hb ** (1.0 / (1.0 - alpha))
    x20 = k0 * M  # initial e2 (x2_hat(0) = 0), up to 3 M
    # steps for (29) to enter [-M, M]: it decreases by >= h*b*(M^alpha - e_eq^alpha) per step outside
    rate = hb * (M**alpha - e_eq**alpha)
    assume(abs(x20) <= M or (rate > 0 and (abs(x20) - M) / rate < 3000))
    steps = 2 if abs(x20) <= M else (abs(x20) - M) / rate + 2
    n = int(max(600, 3 * steps))
    e2M = 2.0 * (abs(x20) + p_M * n * h) + 2.0 * M
    lambda1 = T.propose_lambda1_mu(h, alpha, e2M, margin=1.0 + 1e-9) * margin / mu
    lambda2 = hb * lambda1 / (mu * h**alpha)
    d = sihd.SIHD1(h=h, alpha=alpha, mu=mu, lambda1=lambda1, lambda2=lambda2)
    bnd = T.theorem1_bounds(h, lambda1, lambda2, mu, alpha, p_M)
    assert bnd.e2 >= M * (1 - 1e-12)
    r = T.simulate_error_dynamics(d, _perturbation(kind, p_M, w), p_M, n, x0=(0.0, x20), e2M=e2M)
    assert r.theorem == "Theorem 1"
    if not r.conditions.holds:
        event("conditions fail")
        assert r.status == "not guaranteed"
        return
    event("conditions hold")
    assert r.status == "confirmed", r.message
    assert r.max_e2 <= bnd.e2 + r.tol_e2
    assert r.max_e1 <= bnd.e1 + r.tol_e1
    # (28): on SD, e1 = h*e2 exactly up to rounding
    _assert_e1_is_h_e2(r, h, _perturbation(kind, p_M, w), x20)


#: the unit roundoff of float64 (half an ulp of 1)
_U = np.finfo(np.float64).eps / 2.0


def _assert_e1_is_h_e2(r, h, p, x20):
    """``e1 = h*e2`` (28) in the steady window, to the rounding of the recursion that forms both sides.

    Inside SD with theta1 = 0, SIHD-1 sets ``x1h+ = y + h*x2h+`` and the truth is
    ``x1+ = x1 + h*x2+`` with ``y = x1``, so ``e1 = x1+ - x1h+`` and ``h*e2 = h*(x2+ - x2h+)``
    agree exactly in real arithmetic. Seven roundings separate the computed sides, each at
    most u = eps/2 relative to the value it rounds: ``h*x2+`` and ``h*x2h+`` (the products),
    ``x1+`` and ``x1h+`` (the sums), ``e1`` (the difference), ``e2`` and ``h*e2``. To first
    order ``|e1 - h*e2| <= u*(|h x2+| + |h x2h+| + |x1+| + |x1h+| + |e1| + 2|h e2|)``, per sample,
    with ``|x1h+| <= |x1+| + |e1|`` and ``|x2h+| <= |x2+| + |e2|``. The check allows that bound
    plus 4 ulps of the compared values (4*eps*max(|e1|, |h e2|)) and 8 subnormal steps (the
    relative bounds do not hold below the normal range). The scale is that of the estimates,
    not only of the truth: in a limit cycle the errors dwarf the signal.
    """
    n = r.e1.size - 1
    pa = np.asarray(p(r.t) if callable(p) else np.full(n + 1, p), dtype=np.float64)
    x1, x2 = T.discrete_double_integrator(h, pa, 0.0, x20)
    i = slice(r.steady_start, None)
    e1, e2 = r.e1[i], r.e2[i]
    he2 = h * e2
    bound = _U * (2.0 * h * np.abs(x2[i]) + h * np.abs(e2) + 2.0 * np.abs(x1[i]) + 2.0 * np.abs(e1) + 2.0 * np.abs(he2))
    tol = bound + 4.0 * 2.0 * _U * np.maximum(np.abs(e1), np.abs(he2)) + 8.0 * 5e-324
    off = np.abs(e1 - he2)
    worst = int(np.argmax(off - tol))
    assert np.all(off <= tol), (f"e1 - h*e2 = {e1[worst] - he2[worst]!r} at steady sample {worst} (e1 = {e1[worst]!r}, "
                                f"h*e2 = {he2[worst]!r}), allowed {tol[worst]!r}")


test_sihd1_steady_state_satisfies_theorem1_when_conditions_hold = settings(max_examples=30)(
    # a limit cycle whose errors (0.02) dwarf the signal (2e-4): the rounding of e1 = h*e2 is that of the errors
    example(h=0.021557914962813347, alpha=0.5, mu=1.0, p_M=0.125, hb=2.0, kind="sine", w=117.0, margin=1.0,
            k0=0.0)(_T1_GIVEN(_check_theorem1)))
test_sihd1_theorem1_exhaustive = pytest.mark.slow(settings(max_examples=500)(_T1_GIVEN(_check_theorem1)))


def test_condition26_failing_is_reported_not_claimed():
    h, alpha, p_M = 1e-3, 0.75, 2.0
    e2M = 10.0
    g = 0.5 * T.propose_lambda1_mu(h, alpha, e2M, margin=1.0 + 1e-9)
    for cls in (sihd.SIHD1, sihd.SIHD2):
        d = cls(h=h, alpha=alpha, mu=1.0, lambda1=g, lambda2=1e6)
        r = T.simulate_error_dynamics(d, 1.0, p_M, 400, e2M=e2M)
        assert "(26)" in r.conditions.failed
        assert r.status == "not guaranteed"
        assert "(26)" in r.message and "not claimed" in r.message
        assert r.summary()["failed_conditions"] == r.conditions.failed


@settings(max_examples=20)
@given(frac=st.floats(0.05, 0.999), alpha=st.floats(0.5, 0.95), h=st.floats(1e-4, 1e-2))
def test_condition26_failing_is_never_reported_as_convergence(frac, alpha, h):
    e2M = 5.0
    g = frac * T.propose_lambda1_mu(h, alpha, e2M, margin=1.0 + 1e-12)
    d = sihd.SIHD2(h=h, alpha=alpha, lambda1=g, lambda2=1e6)
    r = T.simulate_error_dynamics(d, 0.5, 1.0, 200, e2M=e2M)
    assert "(26)" in r.conditions.failed and r.status == "not guaranteed"


def test_printed_theorem1_fails_for_the_papers_sihd1_gains_and_the_restored_reading_holds():
    # the paper's SIHD-1 gains (alpha = 0.64, mu = 400, lambda1 = lambda2 = 1e6) at h = 1e-3 s
    h, p_M = 1e-3, 2.0
    d = sihd.SIHD1(h=h, alpha=0.64, mu=400.0, lambda1=1e6, lambda2=1e6)
    args = (h, 1e6, 1e6, 400.0, 0.64, p_M)
    for reading in T.THEOREM1_READINGS:
        r = T.simulate_error_dynamics(d, 1.9, p_M, 6000, reading=reading)
        assert r.conditions.holds
        if reading == "printed":
            assert r.max_e2 > 2.0 * T.theorem1_bounds(*args, reading="printed").e2
            assert r.status == "violated"
        elif reading == "eq10":
            assert r.status == "confirmed"
        else:  # (9): the asymptotic amplitude, within 0.1 % but not a strict bound
            assert r.max_e2 == pytest.approx(T.theorem1_bounds(*args, reading="eq9").e2, rel=1e-3)


def test_implicit_levant_is_exact_on_13_when_in_its_dead_zone():
    # (13) is the implicit Euler scheme: with |p| < lambda2*mu^2 the implicit Levant step is dead-zone
    h = 1e-3
    d = sihd.ImplicitLevant(h=h, lambda1=5.0, lambda2=20.0)
    r = T.simulate_error_dynamics(d, lambda t: 9.0 * np.cos(t), 10.0, 2000, x0=(0.1, 0.4))
    assert r.alignment == 0 and r.status == "no theorem"
    assert np.max(np.abs(r.e2[:10])) > 0.1  # a real transient from x2_hat(0) = 0 ...
    assert r.max_e1 < 1e-12 and r.max_e2 < 1e-9  # ... then exact up to rounding


def test_alignment_of_schemes():
    assert T.alignment_of("sihd2") == T.alignment_of(sihd.SIHD1(h=1.0)) == T.alignment_of("explicit_homogeneous") == 1
    assert T.alignment_of("implicit_levant") == T.alignment_of("implicit_homogeneous") == 0


def test_bad_inputs_name_the_parameter():
    with pytest.raises(ValueError, match="alpha"):
        T.limit_cycle(1.0, HA, HB, 1.5)
    with pytest.raises(ValueError, match="alpha"):
        T.attraction_domain(1.0, HA, HB, 0.75)
    with pytest.raises(ValueError, match="p_M"):
        T.simulate_error_dynamics(sihd.SIHD2(h=0.01), 3.0, 2.0, 10)
    with pytest.raises(ValueError, match="reading"):
        T.theorem1_bounds(0.01, 1.0, 1.0, 1.0, 0.7, 1.0, reading="other")
    with pytest.raises(TypeError, match="scheme"):
        T.simulate_error_dynamics("sihd2", 1.0, 2.0, 10)
    with pytest.raises(ValueError, match="margin"):
        T.propose_lambda1_mu(0.01, 0.7, 1.0, margin=1.0)


# ------------------------------------------------------------ command
def test_sihd_theory_quick_writes_every_figure(tmp_path, capsys):
    from sihd.cli import main
    from sihd.experiments import theory as R

    out = tmp_path / "th"
    assert main(["theory", "--out", str(out), "--quick"]) == 0
    for name in R.OUTPUT_FILES:
        data = (out / name).read_bytes()
        assert len(data) > 100
        if name.endswith(".png"):
            assert data[:8] == b"\x89PNG\r\n\x1a\n"
    res = json.loads((out / "theory.json").read_text())
    f2 = res["fig2"]
    assert abs(f2["amplitude"] - f2["bound9"]) <= 0.01 * f2["bound9"] and f2["amplitude"] < f2["bound10"]
    assert res["fig3"]["converges_inside"] and res["fig3"]["diverges_outside"]
    s2 = res["theorem2"]["SIHD2"]
    for key in ("h", "max_e1", "max_e2", "bound_e1", "bound_e2"):
        assert len(s2[key]) == len(res["config"]["hs"])
    assert all(m <= b * (1 + 1e-9) for m, b in zip(s2["max_e2"], s2["bound_e2"]))
    assert s2["slope_e1"] == pytest.approx(2.0, abs=0.05) and s2["slope_e2"] == pytest.approx(1.0, abs=0.05)
    assert set(res["theorem2"]) == {"SIHD2", "SIHD1", "Explicit", "ImplicitLevant"}
    assert res["theorem2"]["SIHD1"]["status"] == ["confirmed"] * len(res["config"]["hs"])
    # no clobbering without --force: exit code 2 and the files are untouched
    before = (out / "theory.json").read_bytes()
    assert main(["theory", "--out", str(out), "--quick"]) == 2
    assert "already exists" in capsys.readouterr().err
    assert (out / "theory.json").read_bytes() == before
    assert sorted(os.listdir(out)) == sorted(R.OUTPUT_FILES)  # no temporary file left


def test_sihd_theory_output_directory_policy(tmp_path, capsys):
    """The output directory is built beside and renamed; --force replaces an earlier run's output only."""
    from sihd.cli import main
    from sihd.experiments import theory as R

    out = tmp_path / "th"
    assert main(["theory", "--out", str(out), "--quick"]) == 0
    assert main(["theory", "--out", str(out), "--quick", "--force"]) == 0  # an earlier sihd theory run
    assert sorted(os.listdir(out)) == sorted(R.OUTPUT_FILES) and os.listdir(tmp_path) == ["th"]
    (out / "notes.txt").write_text("precious")
    capsys.readouterr()
    assert main(["theory", "--out", str(out), "--quick", "--force"]) == 2
    assert "not one" in capsys.readouterr().err
    assert (out / "notes.txt").read_text() == "precious" and os.listdir(tmp_path) == ["th"]
    # nothing is created above the output directory
    assert main(["theory", "--out", str(tmp_path / "a" / "b"), "--quick"]) == 2
    assert "parent directory" in capsys.readouterr().err and os.listdir(tmp_path) == ["th"]


# ------------------------------------------------------------ arbitrary order (sihd theory's added parts)
@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """One quick ``sihd theory`` computation, with the theory.json it writes."""
    from sihd.experiments import theory as X

    res = X.run(X.Config.quick())
    out = tmp_path_factory.mktemp("theory") / "th"
    assert X.write_outputs(res, out) == [str(out / name) for name in X.OUTPUT_FILES]
    with open(out / "theory.json", encoding="utf-8") as fh:
        doc = json.load(fh)
    return res, doc


def test_spectral_radii_is_the_batched_spectral_radius():
    from sihd.schemes import design

    rng = np.random.default_rng(3)
    for n in (2, 3, 5, 8):
        C = rng.uniform(-0.5, 3.0, (20, n))
        np.testing.assert_allclose(T.spectral_radii(C), [design.spectral_radius(c) for c in C], rtol=1e-12)
    with pytest.raises(ValueError, match="shape"):
        T.spectral_radii(np.zeros((2, 2, 2)))


def test_in_domain_deadbeat_coefficients_and_radii(quick_run):
    _, doc = quick_run
    orders = {o["n"]: o for o in doc["in_domain"]["orders"]}
    assert sorted(orders) == list(range(2, 9))
    np.testing.assert_allclose(orders[2]["deadbeat"], [1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(orders[3]["deadbeat"], [1.0, 1.5, 1.0], atol=1e-12)
    np.testing.assert_allclose(orders[4]["deadbeat"], [1.0, 11 / 6, 2.0, 1.0], atol=1e-12)
    for n, o in orders.items():
        assert o["deadbeat"][0] == pytest.approx(1.0, abs=1e-12) and o["deadbeat"][-1] == pytest.approx(1.0)
        # c_2 is the backward-difference weight of y_k in y': the harmonic number H_(n-1)
        assert o["deadbeat"][1] == pytest.approx(sum(1.0 / j for j in range(1, n)), rel=1e-12)
        assert o["nilpotency"] < 1e-10  # M(c_deadbeat)^n = 0: every pole at 0
        if n <= 4:
            assert o["radius_deadbeat"] < 1e-3
        assert abs(o["radius_default"] - 0.5) < 0.02  # poles=0.5 (n-fold: rounding ~ eps^(1/n))
        assert o["spectrum_h_deviation"] < 1e-9  # the spectrum does not depend on h
    assert doc["in_domain"]["hs"] == [1e-4, 1e-3, 1e-2, 1e-1, 1.0]


def test_in_domain_stable_set_n2_is_the_jury_triangle(quick_run):
    res, doc = quick_run
    sl = doc["in_domain"]["slices"]["2"]
    s = res["series"]["in_domain"]["2"]
    A, B = np.meshgrid(s["a"], s["b"])
    R = s["radius"]
    # signed distance-like margin to the triangle 0 < c1 < 2, c2 > 0, 2 c1 + c2 < 4
    margin = np.minimum.reduce([A, 2.0 - A, B, (4.0 - 2.0 * A - B) / math.sqrt(5.0)])
    assert np.all(R[margin > 0.02] < 1.0)
    assert np.all(R[margin < -0.02] > 1.0)
    assert sl["stable_fraction"] == pytest.approx(sl["exact_fraction"], abs=0.02)
    assert sl["exact_fraction"] == pytest.approx(4.0 / 15.0)
    # n = 3 at c1 = 1 (one pole at 0): the triangle c3 > 0, c2 < 2, c3 < 2 c2
    s3, sl3 = res["series"]["in_domain"]["3"], doc["in_domain"]["slices"]["3"]
    A, B = np.meshgrid(s3["a"], s3["b"])
    margin = np.minimum.reduce([B, 2.0 - A, (2.0 * A - B) / math.sqrt(5.0)])
    assert np.all(s3["radius"][margin > 0.02] < 1.0) and np.all(s3["radius"][margin < -0.02] > 1.0)
    assert sl3["fixed"] == {"c1": 1.0} and sl3["stable_fraction"] == pytest.approx(sl3["exact_fraction"], abs=0.02)
    orders = {o["n"]: o for o in doc["in_domain"]["orders"]}
    N = doc["in_domain"]["box_samples"]
    # box [0, 2]^2: the triangle cuts off the corner 2 c1 + c2 >= 4, a quarter of the box
    assert orders[2]["box_fraction"] == pytest.approx(0.75, abs=4.0 * math.sqrt(0.75 * 0.25 / N))
    assert orders[2]["theta_cube_fraction"] == 1.0 and orders[2]["theta_limit"] == 1.0
    fr = [orders[n]["box_fraction"] for n in range(2, 9)]
    assert all(a >= b for a, b in zip(fr, fr[1:])) and fr[0] > 0.5 and fr[-1] < 0.01


def test_theta_limit_is_where_the_common_relaxation_becomes_unstable(quick_run):
    from sihd.schemes import design

    _, doc = quick_run
    for o in doc["in_domain"]["orders"]:
        n, lim = o["n"], o["theta_limit"]
        if n == 2:
            continue
        dead = design.deadbeat_coefficients(n)
        assert 0.0 < lim < 1.0
        assert design.spectral_radius((1.0 - (lim - 1e-6)) * dead) < 1.0
        assert design.spectral_radius((1.0 - (lim + 1e-6)) * dead) >= 1.0
        for th in np.linspace(0.0, lim - 1e-6, 25):
            assert design.spectral_radius((1.0 - th) * dead) < 1.0
    assert {o["n"]: o["theta_limit"] for o in doc["in_domain"]["orders"]}[3] == pytest.approx(0.5, abs=1e-9)


def test_measured_accuracy_slopes(quick_run):
    _, doc = quick_run
    acc = doc["accuracy"]
    assert acc["n"] == 3 and acc["L"] == 1.0 and acc["h_noise"] == 1e-4
    lev = acc["rows"]["Levant"]
    assert lev["h"] == [1e-2, 3e-3, 1e-3] and min(lev["eps"]) == 1e-6 and max(lev["eps"]) == 1e-2
    assert abs(lev["slope_d1_h"] - 2.0) <= 0.2 and abs(lev["slope_d2_h"] - 1.0) <= 0.2
    assert abs(lev["slope_d1_eps"] - 2 / 3) <= 0.1 and abs(lev["slope_d2_eps"] - 1 / 3) <= 0.1
    db = acc["rows"]["SIHDN_deadbeat"]
    # deadbeat on its linear regime: the backward differences, errors h^2/3 max|y'''| and h max|y'''|
    np.testing.assert_allclose(db["err_d1_h"], np.array(db["h"]) ** 2 / 3.0, rtol=0.01)
    np.testing.assert_allclose(db["err_d2_h"], db["h"], rtol=0.01)
    for key in ("SIHDN_deadbeat", "SIHDN_poles05"):
        row = acc["rows"][key]
        assert abs(row["slope_d1_h"] - 2.0) <= 0.05 and abs(row["slope_d2_h"] - 1.0) <= 0.05
        # a linear filter: the noise error is proportional to eps
        assert abs(row["slope_d1_eps"] - 1.0) <= 0.02 and abs(row["slope_d2_eps"] - 1.0) <= 0.02
    tuned = acc["rows"]["SIHDN_tuned"]
    assert 1.0 in tuned["gaps"]  # gap 1: every pole at 0, the deadbeat coefficients
    for k in ("d1", "d2"):
        assert all(t <= d * (1 + 1e-12) for t, d in zip(tuned[f"err_{k}_eps"], db[f"err_{k}_eps"]))
        assert tuned[f"err_{k}_eps"][-1] < lev[f"err_{k}_eps"][-1]


def test_filtering_orders_against_the_noise_amplitude(quick_run):
    _, doc = quick_run
    fl = doc["filtering"]
    assert sorted(fl["rows"]) == ["0", "1", "2"] and fl["n"] == 3
    assert fl["rows"]["0"]["err_d1"] == doc["accuracy"]["rows"]["Levant"]["err_d1_eps"]
    i = int(np.argmax(fl["eps"]))
    for nf in ("1", "2"):
        assert fl["rows"][nf]["err_d1"][i] < 0.5 * fl["rows"]["0"]["err_d1"][i]
        assert fl["rows"][nf]["err_d2"][i] < fl["rows"]["0"]["err_d2"][i]
        assert fl["better_at_largest"][nf] is True
    assert len(fl["rows"]["2"]["gains"]) == 5  # the gains of the table for N = n_d + nf = 4


def test_printed_theorem1_fails_at_the_papers_periods_with_the_rc_circuits_p_M(quick_run):
    from sihd.published import PAPER
    from sihd.signals import rc

    _, doc = quick_run
    t1 = doc["theorem1_paper"]
    c = t1["circuit"]
    tau = rc.R_DEFAULT * rc.C_DEFAULT
    A, w = rc.AMPLITUDE_DEFAULT, rc.OMEGA_DEFAULT
    assert (rc.R_DEFAULT, rc.C_DEFAULT, A, w) == (100.0, 100e-6, 5.0, 64.71)
    assert c["p_M"] == pytest.approx(A * w / tau, rel=1e-12) and c["t_of_p_M"] == 0.0
    # independent check: differences of the closed-form dv_c/dt
    t = np.linspace(0.0, 0.05, 50001)
    _, _, dv = rc.rc_response(t)
    assert np.max(np.abs(np.gradient(dv, t))) == pytest.approx(c["p_M"], rel=1e-3)
    assert c["steady_amplitude"] == pytest.approx(A * w * w / math.sqrt(1 + (w * tau) ** 2), rel=1e-12)
    rows = {(r["h"], r["perturbation"]): r for r in t1["rows"]}
    assert sorted({h for h, _ in rows}) == [2e-4, 2e-3]
    for h in (2e-4, 2e-3):
        r = rows[h, "constant"]
        assert r["alpha"] == PAPER[h]["sihd1"]["params"]["alpha"] and r["mu"] == 400.0 and r["theta1"] == 0.0
        assert r["conditions_hold"] and r["conditions"]["(26)"] and r["conditions"]["(27)"]
        assert r["exceeds_printed"] and r["ratio_e2_printed"] > 1.5
        assert r["status_eq10"] == "confirmed" and r["ratio_e2_eq10"] < 1.0
        assert rows[h, "circuit"]["conditions_hold"] and rows[h, "circuit"]["status_eq10"] == "confirmed"
