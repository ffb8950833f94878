"""The generic tuner: search spaces, the SSE objective (kernel and generic paths), tune()."""

import math
import sys
import types

import numpy as np
import pytest

import sihd
from sihd import metrics
from sihd.methods import _REGISTRY, get_method
from sihd.signals.rc import rc_experiment
from sihd.tuning import SPACES, Param, SearchSpace, SSEObjective, get_space, register_space, tune


class Quadratic:
    """A synthetic objective with a known minimum at x = 10 (log scale), y = 2."""

    def __init__(self, x0=10.0, y0=2.0):
        self.space = SearchSpace((Param("x", 1e-3, 1e3, log=True), Param("y", -5.0, 5.0)), {"c": 1.0})
        self.x0, self.y0 = x0, y0
        self.calls = []

    def score_population(self, X):
        X = self.space.as_matrix(X)
        self.calls.append(X.shape[0])
        return (np.log10(X[:, 0]) - math.log10(self.x0)) ** 2 + (X[:, 1] - self.y0) ** 2 + 1.0


def test_finds_known_optimum_of_a_synthetic_objective():
    obj = Quadratic()
    r = tune("custom", None, 1.0, objective=obj, maxiter=80, popsize=10, seed=3)
    assert r.params["x"] == pytest.approx(10.0, rel=1e-3)
    assert r.params["y"] == pytest.approx(2.0, abs=1e-3)
    assert r.params["c"] == 1.0  # fixed values reported
    assert r.score == pytest.approx(1.0, abs=1e-5)
    assert r.on_bound == []
    # the whole population is scored per call (vectorized), 20 candidates per generation
    assert max(obj.calls) == 20 and r.nfev == sum(obj.calls)


def test_reports_a_parameter_that_ends_on_a_bound():
    obj = Quadratic(x0=1e5)  # outside the search range [1e-3, 1e3]
    r = tune("custom", None, 1.0, objective=obj, maxiter=40, popsize=8, seed=0)
    assert r.on_bound == ["x"]
    assert r.params["x"] == pytest.approx(1e3, rel=1e-3)


def test_tie_break_picks_the_preferred_candidate_among_equals():
    class Flat(Quadratic):
        def score_population(self, X):
            return np.zeros(self.space.as_matrix(X).shape[0])

    r = tune("custom", None, 1.0, objective=Flat(), maxiter=2, popsize=10, seed=0, tie_break=lambda p: -p["y"])
    r0 = tune("custom", None, 1.0, objective=Flat(), maxiter=2, popsize=10, seed=0)
    assert r.params["y"] >= r0.params["y"]
    # it is the largest y in the final population: rerun the same search and compare
    assert r.params["y"] > 3.0


@pytest.fixture(scope="module")
def rc_small():
    rec = rc_experiment(2e-3, duration=0.4, seed=5)
    return rec


def test_sse_on_a_hand_computed_example():
    # SIHD-2 with theta = 0 in its linear regime is the backward difference (NOTES.md)
    y = np.array([0.0, 1.0, 4.0, 9.0, 16.0, 25.0])
    ref = np.zeros(6)
    obj = SSEObjective("sihd2", y, 1.0, ref)
    s = obj.score_population([{"alpha": 0.75, "mu": 1.0, "theta1": 0.0, "theta2": 0.0}])
    # estimates 0, 1, 3, 5, 7, 9; second half = samples 3..5: (25 + 49 + 81) / 3
    assert s[0] == pytest.approx(155.0 / 3.0, rel=1e-15)
    assert metrics.sse([0, 1, 3, 5, 7, 9], ref) == pytest.approx(155.0 / 3.0, rel=1e-15)
    # several records are averaged
    obj2 = SSEObjective("sihd2", np.column_stack([y, 2 * y]), 1.0, np.zeros((6, 2)))
    s2 = obj2.score_population(np.array([[0.75, 1.0, 0.0, 0.0]]))
    assert s2[0] == pytest.approx((155.0 / 3.0 + 4 * 155.0 / 3.0) / 2, rel=1e-15)


@pytest.mark.parametrize("method", sorted(SPACES))
def test_kernel_population_score_equals_process_then_sse(method, rc_small):
    rec = rc_small
    obj = SSEObjective(method, rec.v_c, rec.h, rec.reference)
    rng = np.random.default_rng(11)
    sp = obj.space
    lo = np.array([b[0] for b in sp.internal_bounds()])
    hi = np.array([b[1] for b in sp.internal_bounds()])
    X = sp.to_natural(lo + (hi - lo) * rng.random((12, sp.dim)))
    got = obj.score_population(X)
    cls = get_method(method)
    for x, g in zip(X, got):
        try:
            est = cls(h=rec.h, **obj.params_of(x)).process(rec.v_c).x2
            want = metrics.sse(est, rec.reference)
        except OverflowError:
            want = math.inf
        if math.isinf(want):
            assert math.isinf(g)
        else:
            assert g == pytest.approx(want, rel=1e-12)


def test_generic_path_for_a_non_kernel_differentiator(monkeypatch, rc_small):
    class Backward(sihd.Differentiator):
        """Backward difference times a gain (a toy baseline)."""

        method = "toy_backward"
        param_ranges = {"gain": sihd._validation.Range(0.0, 10.0)}
        defaults = {"gain": 1.0}

        def _init_state(self, y0, x1, x2):
            return np.column_stack([y0, np.zeros_like(y0)])

        def _run(self, y, t, t_prev):
            prev = np.vstack([self._st[:, 0][None, :], y[:-1]])
            d = self._params["gain"] * (y - prev) / self.h
            self._st = np.column_stack([y[-1], d[-1]])
            return y.copy(), d

    monkeypatch.setitem(_REGISTRY, "toy_backward", Backward)
    space = SearchSpace((Param("gain", 0.0, 2.0),))
    rec = rc_small
    obj = SSEObjective("toy_backward", rec.v_c, rec.h, rec.reference, space=space)
    X = np.array([[0.2], [1.0]])
    got = obj.score_population(X)
    for x, g in zip(X, got):
        want = metrics.sse(Backward(h=rec.h, gain=x[0]).process(rec.v_c).x2, rec.reference)
        assert g == pytest.approx(want, rel=1e-14)
    # an out-of-range candidate scores +inf instead of raising
    assert math.isinf(obj.score_population(np.array([[20.0]]))[0])
    r = tune("toy_backward", rec.v_c, rec.h, rec.reference, space=space, maxiter=15, popsize=6)
    # the SSE is quadratic in the gain: the exact minimizer is <d, ref> / <d, d> on the second half
    d = Backward(h=rec.h, gain=1.0).process(rec.v_c).x2
    i0 = d.size // 2
    g_star = float(np.dot(d[i0:], rec.reference[i0:]) / np.dot(d[i0:], d[i0:]))
    assert r.params["gain"] == pytest.approx(g_star, abs=2e-3)


def test_tune_is_deterministic_and_reports_fixed_lambdas(rc_small):
    rec = rc_small
    a = tune("sihd2", rec.v_c, rec.h, rec.reference, maxiter=8, popsize=6, seed=4)
    b = tune("sihd2", rec.v_c, rec.h, rec.reference, maxiter=8, popsize=6, seed=4)
    assert a.params == b.params and a.score == b.score
    assert a.params["lambda1"] == 1e6 and a.params["lambda2"] == 1e6
    assert set(a.params) == {"alpha", "mu", "lambda1", "lambda2", "theta1", "theta2"}
    # the score is the SSE of the returned parameters
    est = sihd.make("sihd2", rec.h, **a.params).process(rec.v_c).x2
    assert metrics.sse(est, rec.reference) == pytest.approx(a.score, rel=1e-12)
    # and better than the paper's h2 parameters on this record
    paper = dict(alpha=0.65, mu=99.9, theta1=0.75, theta2=0.73)
    est_p = sihd.make("sihd2", rec.h, **paper).process(rec.v_c).x2
    assert a.score <= metrics.sse(est_p, rec.reference)


def test_fixed_parameters_are_not_searched(rc_small):
    rec = rc_small
    r = tune("sihd2", rec.v_c, rec.h, rec.reference, fixed={"alpha": 0.7, "theta2": 0.5}, maxiter=5, popsize=5)
    assert r.params["alpha"] == 0.7 and r.params["theta2"] == 0.5
    assert r.space.names == ("mu", "theta1")


def test_reference_free_path_calls_criteria(monkeypatch, rc_small):
    seen = {}

    def reference_free_objective(method, y, h, space=None, fixed=None):
        seen.update(method=method, h=h, fixed=fixed)
        return Quadratic()

    fake = types.ModuleType("sihd.criteria")
    fake.reference_free_objective = reference_free_objective
    monkeypatch.setitem(sys.modules, "sihd.criteria", fake)
    monkeypatch.setattr(sihd, "criteria", fake, raising=False)
    r = tune("sihd2", rc_small.v_c, rc_small.h, None, fixed={"alpha": 0.8}, maxiter=5, popsize=5)
    assert seen == {"method": "sihd2", "h": rc_small.h, "fixed": {"alpha": 0.8}}
    assert set(r.params) >= {"x", "y"}


def test_spaces_are_admissible_for_their_classes():
    rng = np.random.default_rng(0)
    for method in SPACES:
        sp = get_space(method, h=1e-3)  # a cutoff in Hz is bounded by the sampling rate
        cls = get_method(method)
        for name in sp.names:
            assert name in cls.param_ranges, (method, name)
        for p in sp.params:  # both bounds are admissible values of the class
            for v in (p.lo, p.hi):
                cls(h=1e-3, **{**sp.fixed, p.name: v})
        if "mu" in sp.names:
            p = sp.params[sp.names.index("mu")]
            assert p.log and p.lo <= 1e-3 and p.hi >= 1e4
        for name in ("theta1", "theta2"):
            if name in sp.names:
                p = sp.params[sp.names.index(name)]
                assert p.lo == 0.0 and p.hi < 1.0
        U = rng.random((5, sp.dim))
        lo = np.array([b[0] for b in sp.internal_bounds()])
        hi = np.array([b[1] for b in sp.internal_bounds()])
        X = sp.to_natural(lo + (hi - lo) * U)
        np.testing.assert_allclose(sp.to_natural(sp.to_internal(X)), X, rtol=1e-12)


def test_space_validation_and_registry():
    with pytest.raises(ValueError, match="lo < hi"):
        Param("a", 1.0, 1.0)
    with pytest.raises(ValueError, match="> 0"):
        Param("a", 0.0, 1.0, log=True)
    with pytest.raises(ValueError, match="both searched and fixed"):
        SearchSpace((Param("a", 0.0, 1.0),), {"a": 0.5})
    with pytest.raises(ValueError, match="no search space"):
        get_space("no_such_method")
    sp = SearchSpace((Param("gain", 0.0, 2.0),))
    old = SPACES.get("toy_reg")
    try:
        register_space("toy_reg", sp)
        assert get_space("toy_reg") is sp
    finally:
        SPACES.pop("toy_reg", None) if old is None else register_space("toy_reg", old)
    with pytest.raises(ValueError, match="maxiter"):
        tune("custom", None, 1.0, objective=Quadratic(), maxiter=0)


def test_integer_parameters_are_rounded_and_cutoff_kept_below_nyquist():
    sp = get_space("butterworth_lowpass_difference", h=2e-3)
    assert sp.params[sp.names.index("cutoff")].hi == pytest.approx(0.45 / 2e-3)
    U = np.array([[1.49, 1.0], [7.6, 2.0]])
    X = sp.to_natural(U)
    assert X[:, 0].tolist() == [1.0, 8.0]
    r = tune("butterworth_lowpass_difference", np.sin(np.arange(400) * 0.05), 2e-3,
             reference=25 * np.cos(np.arange(400) * 0.05), maxiter=3, popsize=4, seed=1)
    assert float(r.params["order"]).is_integer() and r.params["cutoff"] < 0.5 / 2e-3


def test_tuner_breaks_ties_by_sensitivity(monkeypatch):
    """The tuner hands its final population and scores to
    sihd.sensitivity.prefer_insensitive and returns the row it picks (the
    choice itself is tested in test_properties.py)."""
    import sihd.sensitivity as sens

    rec = rc_experiment(2e-4, duration=0.2, seed=3)
    seen = {}

    def spy(method, P, scores, y, h, **kw):
        seen.update(method=method, P=np.array(P), scores=np.array(scores), n=np.shape(y)[0], h=h)
        tied = np.flatnonzero(scores <= scores.min() * (1 + 1e-6))
        seen["pick"] = int(tied[-1])
        return seen["pick"]

    monkeypatch.setattr(sens, "prefer_insensitive", spy)
    r = tune("sihd2", rec.v_c, 2e-4, reference=rec.reference, maxiter=3, popsize=5, seed=2)
    assert seen["method"] == "sihd2" and seen["h"] == 2e-4 and seen["n"] == rec.v_c.shape[0]
    row = seen["P"][seen["pick"]]  # [alpha, mu, lambda1, lambda2, theta1, theta2]
    assert [r.params[k] for k in ("alpha", "mu", "lambda1", "lambda2", "theta1", "theta2")] == list(row)
    assert r.score == seen["scores"][seen["pick"]]
    off = tune("sihd2", rec.v_c, 2e-4, reference=rec.reference, maxiter=3, popsize=5, seed=2,
               prefer_insensitive=False)
    assert off.score <= r.score
