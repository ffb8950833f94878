"""The generic tuner: search spaces, the SSE objective (kernel and generic paths), tune()."""

import math
import types

import numpy as np
import pytest

import sihd
from sihd import metrics
from sihd.methods import REGISTRY, get_method
from sihd.signals.rc import rc_experiment
from sihd.space import Param, SearchSpace
from sihd.tuning import SPACES, DEOptions, Scoring, SSEObjective, get_space, tune

#: unit roundoff of float64 (one ulp of 1.0)
EPS = float(np.finfo(np.float64).eps)


def _sum_rtol(m: int) -> float:
    """Relative tolerance between two sums of ``m`` positive terms accumulated in different orders.

    Each order rounds ``m - 1`` partial sums by half an ulp of at most the total, so the two
    differ by less than ``(m - 1)*eps`` of the total; 4 more ulps cover the final division.
    """
    return (m + 4) * EPS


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
    r = tune("custom", None, 1.0, objective=obj, options=dict(maxiter=80, popsize=10, seed=3))
    # Convergence, not rounding: 80 generations of differential evolution on this bowl end
    # within 6e-9 (x, relative) and 1.3e-9 (y) of the optimum (measured with this seed); 1e-6
    # leaves a margin of over a hundred for another random stream of the optimizer. The score
    # is then 1 + (distance)**2, within 1e-12 of 1.
    assert r.params["x"] == pytest.approx(10.0, rel=1e-6, abs=0)
    assert r.params["y"] == pytest.approx(2.0, rel=0, abs=1e-6)
    assert r.params["c"] == 1.0  # fixed values reported
    assert r.score == pytest.approx(1.0, rel=0, abs=1e-12)
    assert r.on_bound == []
    # the whole population is scored per call (vectorized), 20 candidates per generation
    assert max(obj.calls) == 20 and r.nfev == sum(obj.calls)


def test_reports_a_parameter_that_ends_on_a_bound():
    obj = Quadratic(x0=1e5)  # outside the search range [1e-3, 1e3]
    r = tune("custom", None, 1.0, objective=obj, options=dict(maxiter=40, popsize=8, seed=0))
    assert r.on_bound == ["x"]
    # convergence to the bound (measured 4.9e-7 below it after 40 generations); margin twenty
    assert r.params["x"] == pytest.approx(1e3, rel=1e-5, abs=0)


def test_tie_break_picks_the_preferred_candidate_among_equals():
    class Flat(Quadratic):
        def score_population(self, X):
            return np.zeros(self.space.as_matrix(X).shape[0])

    r = tune("custom", None, 1.0, objective=Flat(),
             options=dict(maxiter=2, popsize=10, seed=0, tie_break=lambda p: -p["y"]))
    r0 = tune("custom", None, 1.0, objective=Flat(), options=dict(maxiter=2, popsize=10, seed=0))
    assert r.params["y"] >= r0.params["y"]
    # it is the largest y in the final population: rerun the same search and compare
    assert r.params["y"] > 3.0


@pytest.fixture(scope="module")
def rc_small():
    rec = rc_experiment(2e-3, duration=0.4, seed=5)
    return rec


def test_sse_on_a_hand_computed_example():
    # SIHD-2 with theta = 0 in its linear regime is the backward difference (docs/core.md)
    y = np.array([0.0, 1.0, 4.0, 9.0, 16.0, 25.0])
    ref = np.zeros(6)
    obj = SSEObjective("sihd2", y, 1.0, ref)
    s = obj.score_population([{"alpha": 0.75, "mu": 1.0, "theta1": 0.0, "theta2": 0.0}])
    # estimates 0, 1, 3, 5, 7, 9; second half = samples 3..5: (25 + 49 + 81) / 3
    # The estimates are exact small integers and so are their squares and sums: only the
    # division by 3 rounds, half an ulp on each side, and averaging the records (s2 below) adds
    # one more; 2 eps (one ulp of these values is at most eps of them) bounds that (measured:
    # equal bits).
    assert s[0] == pytest.approx(155.0 / 3.0, rel=2 * EPS, abs=0)
    assert metrics.sse([0, 1, 3, 5, 7, 9], ref) == pytest.approx(155.0 / 3.0, rel=2 * EPS, abs=0)
    # several records are averaged
    obj2 = SSEObjective("sihd2", np.column_stack([y, 2 * y]), 1.0, np.zeros((6, 2)))
    s2 = obj2.score_population(np.array([[0.75, 1.0, 0.0, 0.0]]))
    assert s2[0] == pytest.approx((155.0 / 3.0 + 4 * 155.0 / 3.0) / 2, rel=2 * EPS, abs=0)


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
    assert got.shape == (12,)  # one score per candidate: the loop below compares all twelve
    cls = get_method(method)
    # the population kernel runs the same steps (bit-equal estimates) and sums the squared errors of
    # the scored second half in its own order (measured: within 3 eps)
    rtol = _sum_rtol(rec.v_c.size - rec.v_c.size // 2)
    for x, g in zip(X, got):
        try:
            est = cls(h=rec.h, **obj.params_of(x)).process(rec.v_c).x2
            want = metrics.sse(est, rec.reference)
        except OverflowError:  # a diverging candidate: the population scores it +inf
            want = math.inf
        if math.isinf(want):
            assert math.isinf(g)
        else:
            assert g == pytest.approx(want, rel=rtol, abs=0)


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

    monkeypatch.setitem(REGISTRY, "toy_backward", Backward)
    space = SearchSpace((Param("gain", 0.0, 2.0),))
    rec = rc_small
    obj = SSEObjective("toy_backward", rec.v_c, rec.h, rec.reference, space=space)
    X = np.array([[0.2], [1.0]])
    got = obj.score_population(X)
    assert got.shape == (2,)
    for x, g in zip(X, got):
        want = metrics.sse(Backward(h=rec.h, gain=x[0]).process(rec.v_c).x2, rec.reference)
        # the generic path runs this same process() and metrics.sse: the same bits
        assert g == want
    # an out-of-range candidate scores +inf instead of raising
    assert math.isinf(obj.score_population(np.array([[20.0]]))[0])
    d = Backward(h=rec.h, gain=1.0).process(rec.v_c).x2
    # the default scores every sample; start=n // 2 the paper's second half
    for start, i0 in ((None, 0), (d.size // 2, d.size // 2)):
        r = tune("toy_backward", rec.v_c, rec.h, rec.reference, space=space, start=start,
                 options=dict(maxiter=30, popsize=6))
        assert r.start == i0
        # the SSE is quadratic in the gain: the exact minimizer is <d, ref> / <d, d> on the scored samples
        g_star = float(np.dot(d[i0:], rec.reference[i0:]) / np.dot(d[i0:], d[i0:]))
        # convergence, not rounding: 30 generations of 6 on these parabolas end 2.0e-9 (every sample) and 1.3e-9
        # (second half) from their minimizers (measured, default seed); 1e-6 is a margin of several hundred
        assert r.params["gain"] == pytest.approx(g_star, rel=0, abs=1e-6)


def test_tune_is_deterministic_and_reports_fixed_lambdas(rc_small):
    rec = rc_small
    a = tune("sihd2", rec.v_c, rec.h, rec.reference, options=dict(maxiter=8, popsize=6, seed=4))
    b = tune("sihd2", rec.v_c, rec.h, rec.reference, options=dict(maxiter=8, popsize=6, seed=4))
    assert a.params == b.params and a.score == b.score
    assert a.params["lambda1"] == 1e6 and a.params["lambda2"] == 1e6
    assert set(a.params) == {"alpha", "mu", "lambda1", "lambda2", "theta1", "theta2"}
    # the score is the SSE of the returned parameters over every sample (the default start)
    assert a.start == 0
    est = sihd.make("sihd2", rec.h, **a.params).process(rec.v_c).x2
    # the score is the population kernel's sum, in its own order (measured 2.5 eps apart)
    assert metrics.sse(est, rec.reference, start=0) == pytest.approx(a.score, rel=_sum_rtol(est.size), abs=0)
    # and better than the paper's h2 parameters on this record
    paper = dict(alpha=0.65, mu=99.9, theta1=0.75, theta2=0.73)
    est_p = sihd.make("sihd2", rec.h, **paper).process(rec.v_c).x2
    assert a.score <= metrics.sse(est_p, rec.reference, start=0)


def test_fixed_parameters_are_not_searched(rc_small):
    rec = rc_small
    r = tune("sihd2", rec.v_c, rec.h, rec.reference, fixed={"alpha": 0.7, "theta2": 0.5},
             options=dict(maxiter=5, popsize=5))
    assert r.params["alpha"] == 0.7 and r.params["theta2"] == 0.5
    assert r.space.names == ("mu", "theta1")


def test_reference_free_path_is_tune_reference_free(monkeypatch, rc_small):
    """Without a reference, tune() is tune_reference_free with the method: every argument passed on."""
    from sihd.tuning import optimizer

    seen = {}

    def spy(y, h, method=None, **kw):
        seen.update(y=y, h=h, method=method, **kw)
        return "result"

    monkeypatch.setattr(optimizer, "tune_reference_free", spy)  # the name tune() calls
    sp = get_space("sihd2").with_fixed(theta2=0.5)
    opts = dict(maxiter=5, popsize=5)
    assert tune("sihd2", rc_small.v_c, rc_small.h, None, fixed={"alpha": 0.8}, space=sp, start=7,
                options=opts, progress=False) == "result"
    assert seen.pop("y") is rc_small.v_c
    assert seen == {"h": rc_small.h, "method": "sihd2", "options": opts, "start": 7, "progress": False,
                    "fixed": {"alpha": 0.8}, "space": sp}


def test_spaces_are_admissible_for_their_classes():
    rng = np.random.default_rng(0)
    for method in SPACES:
        sp = get_space(method, h=1e-3)  # a cutoff in Hz is bounded by the sampling rate
        cls = get_method(method)
        ranges = {**cls.param_ranges, **cls.search_ranges}  # parameters, or coordinates the class maps to them
        for name in sp.names:
            assert name in ranges, (method, name)
        mid = sp.as_dict(sp.to_natural(np.array([np.mean(b) for b in sp.internal_bounds()])))
        for p in sp.params:  # both bounds are admissible values of the class
            for v in p.natural_bounds:
                assert ranges[p.name].contains(v), (method, p.name, v)
                cls(h=1e-3, **cls.from_search({**mid, p.name: int(v) if p.integer else v}))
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
        # a log coordinate z = log10(x) is off by half an ulp of |z| <= L plus log10's own ulp;
        # 10**z turns that into ln(10)*dz relative, plus its own half ulp; twice that sum
        L = max([max(abs(b[0]), abs(b[1])) for p, b in zip(sp.params, sp.internal_bounds()) if p.log], default=0.0)
        rtol = 2 * (math.log(10.0) * 1.5 * np.spacing(L) + EPS)
        np.testing.assert_allclose(sp.to_natural(sp.to_internal(X)), X, rtol=rtol, atol=0)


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
        SPACES["toy_reg"] = sp
        assert get_space("toy_reg") is sp
    finally:
        if old is None:
            SPACES.pop("toy_reg", None)
        else:
            SPACES["toy_reg"] = old
    with pytest.raises(ValueError, match="maxiter"):
        tune("custom", None, 1.0, objective=Quadratic(), options=dict(maxiter=0))


def test_integer_parameters_are_rounded_and_cutoff_kept_below_nyquist():
    sp = get_space("butterworth_lowpass_difference", h=2e-3)
    # CUTOFF_MAX/h, the same division: the same bits
    assert sp.params[sp.names.index("cutoff")].hi == 0.45 / 2e-3
    U = np.array([[1.49, 1.0], [7.6, 2.0]])
    X = sp.to_natural(U)
    assert X[:, 0].tolist() == [1.0, 8.0]
    r = tune("butterworth_lowpass_difference", np.sin(np.arange(400) * 0.05), 2e-3,
             reference=25 * np.cos(np.arange(400) * 0.05), options=dict(maxiter=3, popsize=4, seed=1))
    assert float(r.params["order"]).is_integer() and r.params["cutoff"] < 0.5 / 2e-3


def test_tuner_breaks_ties_by_sensitivity(monkeypatch):
    """The tuner hands its final population and scores to
    sihd.tuning.sensitivity.prefer_insensitive and returns the row it picks (the
    choice itself is tested in test_properties.py)."""
    import sihd.tuning.sensitivity as sens

    rec = rc_experiment(2e-4, duration=0.2, seed=3)
    seen = {}

    def spy(method, P, scores, y, h, **kw):
        seen.update(method=method, P=np.array(P), scores=np.array(scores), n=np.shape(y)[0], h=h)
        # the tie rule of prefer_insensitive (its default rtol = 1e-6); the spy picks the last tie
        tied = np.flatnonzero(scores <= scores.min() * (1 + 1e-6))
        seen["pick"] = int(tied[-1])
        return seen["pick"]

    monkeypatch.setattr(sens, "prefer_insensitive", spy)
    r = tune("sihd2", rec.v_c, 2e-4, reference=rec.reference, options=dict(maxiter=3, popsize=5, seed=2))
    assert seen["method"] == "sihd2" and seen["h"] == 2e-4 and seen["n"] == rec.v_c.shape[0]
    row = seen["P"][seen["pick"]]  # [alpha, mu, lambda1, lambda2, theta1, theta2]
    assert [r.params[k] for k in ("alpha", "mu", "lambda1", "lambda2", "theta1", "theta2")] == list(row)
    assert r.score == seen["scores"][seen["pick"]]
    off = tune("sihd2", rec.v_c, 2e-4, reference=rec.reference,
               options=dict(maxiter=3, popsize=5, seed=2, prefer_insensitive=False))
    assert off.score <= r.score


# ------------------------------------------------------------ argument validation
@pytest.fixture(scope="module")
def sine():
    h = 1e-3
    t = np.arange(200) * h
    y = np.sin(2 * np.pi * 5 * t) + 1e-3 * np.random.default_rng(0).standard_normal(t.size)
    return y, h, 2 * np.pi * 5 * np.cos(2 * np.pi * 5 * t)


FAST = dict(options=dict(maxiter=2, popsize=4))


@pytest.mark.parametrize("method, fixed, exc, match", [
    ("sihd2", {"alpha": float("nan")}, ValueError, r"alpha=nan is out of range: alpha must be in \[0.5, 1\)"),
    ("sihd2", {"lambda1": -1.0}, ValueError, r"lambda1=-1.0 is out of range: lambda1 must be in \(0, inf\)"),
    ("sihd2", {"theta1": 2.0}, ValueError, r"theta1=2.0 is out of range: theta1 must be in \[0, 1\)"),
    ("sihd2", {"lamda1": 5}, ValueError, r"unknown parameter\(s\) \['lamda1'\].*'lambda1'"),
    ("sihd2", {"lambda1": "5"}, TypeError, r"lambda1 must be a real number, got '5'"),
    ("sihd2", {"alpha": True}, TypeError, "alpha must be a real number"),
    ("sihd2", [("alpha", 0.7)], TypeError, "fixed must be a dict"),
    # alpha is not a parameter of explicit_levant (its class fixes it at 0.5): it would be scored, not returned
    ("explicit_levant", {"alpha": 0.9}, ValueError, r"unknown parameter\(s\) \['alpha'\]"),
    ("butterworth_lowpass_difference", {"cutoff": -1}, ValueError, r"cutoff=-1 is out of range"),
    ("butterworth_lowpass_difference", {"cutoff": 600.0}, ValueError, r"cutoff=600.0 Hz is out of range for h=0.001"),
    ("butterworth_lowpass_difference", {"order": 2.5}, TypeError, r"order=2.5 \(float\) is not an integer: order must be an integer in \[1, 8\]"),
    ("butterworth_lowpass_difference", {"order": 9}, ValueError, r"order=9 is out of range"),
])
@pytest.mark.parametrize("with_reference", [True, False])
def test_fixed_values_are_checked_against_the_method(sine, method, fixed, exc, match, with_reference):
    y, h, ref = sine
    with pytest.raises(exc, match=match):
        tune(method, y, h, reference=ref if with_reference else None, fixed=fixed, **FAST)
    with pytest.raises(exc, match=match):  # before any tuning: building the objective already raises
        SSEObjective(method, y, h, ref, fixed=fixed)


def test_valid_fixed_values_keep_their_kind(sine):
    """An integer parameter stays an int (a numpy integer becomes one), a real one a float."""
    y, h, ref = sine
    r = tune("butterworth_lowpass_difference", y, h, reference=ref, fixed={"order": np.int64(2)}, **FAST)
    assert r.params["order"] == 2 and type(r.params["order"]) is int and math.isfinite(r.score)
    assert type(r.params["cutoff"]) is float
    r = tune("savitzky_golay_causal", y, h, reference=ref, fixed={"polyorder": 2}, **FAST)
    assert type(r.params["window"]) is int and type(r.params["polyorder"]) is int


def test_search_spaces_are_checked_against_the_method(sine):
    y, h, ref = sine
    with pytest.raises(ValueError, match=r"searched parameter\(s\) \['gain'\] are not parameters of method='sihd2'"):
        SSEObjective("sihd2", y, h, ref, space=SearchSpace((Param("gain", 0.0, 2.0),)))
    with pytest.raises(ValueError, match=r"fixed parameter\(s\) \['beta'\]"):
        SSEObjective("sihd2", y, h, ref, space=SearchSpace((Param("mu", 1.0, 2.0),), {"beta": 1.0}))
    with pytest.raises(ValueError, match=r"lambda2=-3.0 is out of range"):
        SSEObjective("sihd2", y, h, ref, space=SearchSpace((Param("mu", 1.0, 2.0),), {"lambda2": -3.0}))
    # the kernels do not check their parameters: a bound outside the range is refused up front
    wide = SPACES["sihd2"].with_bounds(alpha=(0.3, 0.9))
    with pytest.raises(ValueError, match=r"search bound lo of 'alpha' = 0.3 is out of range: alpha must be in \[0.5, 1\)"):
        SSEObjective("sihd2", y, h, ref, space=wide)
    # and a candidate outside the range scores +inf on the kernel path too, as on the generic path
    obj = SSEObjective("sihd2", y, h, ref)
    s = obj.score_population([{"alpha": 0.3, "mu": 1.0, "theta1": 0.0, "theta2": 0.0},
                              {"alpha": 0.7, "mu": 1.0, "theta1": 0.0, "theta2": 0.0}])
    assert math.isinf(s[0]) and math.isfinite(s[1])
    with pytest.raises(ValueError, match=r"candidate 0: mu=nan is not finite"):
        obj.score_population(np.array([[0.7, np.nan, 0.0, 0.0]]))
    with pytest.raises(TypeError, match="candidates must hold real numbers"):
        obj.score_population(np.array([["0.7", "1", "0", "0"]]))
    # a relation between parameters the constructor checks (polyorder < window) fails before tuning
    sp = SearchSpace((Param("window", 3, 9, integer=True),), {"polyorder": 20})
    with pytest.raises(ValueError, match=r"rejects the parameters of this search.*polyorder=20"):
        SSEObjective("savitzky_golay_causal", y, h, ref, space=sp)
    # an integer parameter fixed to a float is refused by name
    sp = SearchSpace((Param("window", 3, 9, integer=True),), {"polyorder": 2.0})
    with pytest.raises(TypeError, match=r"polyorder=2.0 \(float\) is not an integer"):
        SSEObjective("savitzky_golay_causal", y, h, ref, space=sp)
    with pytest.raises(TypeError, match=r"y must hold real numbers"):
        SSEObjective("sihd2", [str(v) for v in y], h, ref)


def test_start_reaches_the_reference_free_criterion(sine, monkeypatch):
    from sihd.tuning import criteria

    y, h, _ = sine
    with pytest.raises(ValueError, match=r"start=1000000000 is out of range: start must be an integer in \[0, 189\]"):
        tune("sihd2", y, h, start=10**9, **FAST)
    with pytest.raises(TypeError, match=r"start=2.5 \(float\) is not an integer"):
        criteria.ReferenceFreeObjective("sihd2", y, h, start=2.5)
    r = tune("sihd2", y, h, start=150, **FAST)
    # this short sine has no kink, and 10 samples is the window chosen for it: the plain criterion
    want = tune("sihd2", y, h, objective=criteria.reference_free_objective("sihd2", y, h, start=150), **FAST)
    default = tune("sihd2", y, h, **FAST)
    assert r.window == 10 and r.excluded == 0 and r.start == 150 and default.start == y.size // 10
    assert r.score == want.score and r.params == want.params and r.score != default.score
    seen = {}

    def spy(method, y, h, space=None, fixed=None, start=None, window=None, degree=None):
        seen["start"] = start
        return criteria.ReferenceFreeObjective(method, y, h, window=window, degree=degree, start=start,
                                               space=space, fixed=fixed)

    monkeypatch.setattr(criteria, "reference_free_objective", spy)
    tune("sihd2", y, h, start=np.int32(7), **FAST)
    assert seen["start"] == 7 and type(seen["start"]) is int


@pytest.mark.parametrize("kw, exc, match", [
    (dict(maxiter=float("nan")), TypeError, r"maxiter=nan \(float\) is not an integer"),
    (dict(maxiter=float("inf")), TypeError, r"maxiter=inf \(float\) is not an integer"),
    (dict(maxiter=2.9), TypeError, r"maxiter=2.9 \(float\) is not an integer: maxiter must be an integer in \[1, inf\)"),
    (dict(maxiter=2.0), TypeError, r"maxiter=2.0"),
    (dict(maxiter=True), TypeError, r"maxiter=True \(bool\)"),
    (dict(maxiter=0), ValueError, r"maxiter=0 is out of range"),
    (dict(popsize=4.0), TypeError, r"popsize=4.0"),
    (dict(popsize=1), ValueError, r"popsize=1 is out of range: popsize must be an integer in \[2, inf\)"),
    (dict(seed=None), TypeError, r"seed=None \(NoneType\) is not an integer"),
    (dict(seed=-1), ValueError, r"seed=-1 is out of range: seed must be an integer in \[0, inf\)"),
    (dict(seed=1.0), TypeError, r"seed=1.0"),
    (dict(start=2.5), TypeError, r"start=2.5"),
    (dict(start=-1), ValueError, r"start=-1 is out of range"),
    (dict(start=200), ValueError, r"start=200 is out of range: start must be an integer in \[0, 199\]"),
    (dict(tol=float("nan")), ValueError, r"tol=nan is out of range"),
    (dict(recombination=2.0), ValueError, r"recombination=2.0 is out of range"),
    (dict(tie_rtol=-1.0, tie_break=lambda p: 0.0), ValueError, r"tie_rtol=-1.0 is out of range"),
    (dict(tie_break="mu"), TypeError, r"tie_break must be callable"),
    (dict(tie_break=lambda p: float("nan")), ValueError, r"tie_break returned nan"),
    (dict(mutation=2.0), ValueError, r"mutation=2.0 is out of range: mutation must be in \[0, 2\)"),
    (dict(mutation=(0.5, -1.0)), ValueError, r"mutation\[1\]=-1.0 is out of range"),
    (dict(mutation=(0.1, 0.2, 0.3)), ValueError, r"a dithered mutation is a pair"),
    (dict(mutation="big"), TypeError, r"mutation must be a real number or a pair"),
    (dict(population="grid"), ValueError, r"population='grid' is not allowed: population must be one of "
                                          r"\['latinhypercube', 'sobol', 'halton', 'random'\]"),
    (dict(population=np.zeros((4, 4))), ValueError, r"population of shape \(4, 4\) is not allowed"),
    (dict(population=np.full((5, 4), np.inf)), ValueError, r"population\[0, 0\]=inf is not finite"),
    (dict(population=np.zeros((8, 3))), ValueError, r"population of shape \(8, 3\) does not fit the search space: "
                                                     r"it needs 4 columns"),
    (dict(prefer_insensitive=1), TypeError, r"prefer_insensitive must be True or False, got 1"),
    (dict(nested="no"), TypeError, r"nested must be True or False"),
])
def test_tune_arguments_are_checked(sine, kw, exc, match):
    """Each search option is checked when the options are built (the message names it, its value and its
    range), and tune() gives the same message for the same option in a dict."""
    y, h, ref = sine
    opts = {"maxiter": 2, "popsize": 4, **{k: v for k, v in kw.items() if k != "start"}}
    with pytest.raises(exc, match=match):
        tune("sihd2", y, h, reference=ref, start=kw.get("start"), options=opts)
    if "start" not in kw and "returned" not in match and "does not fit" not in match:
        with pytest.raises(exc, match=match):
            DEOptions(**opts)


@pytest.mark.parametrize("kw, exc, match", [
    (dict(loss="l1"), ValueError, r"loss='l1' is not allowed: loss must be 'sse' or 'huber'"),
    (dict(exclude_edges=-1), ValueError, r"exclude_edges=-1 is out of range: exclude_edges must be an integer"),
    (dict(exclude_edges=2.0), TypeError, r"exclude_edges=2.0 \(float\) is not an integer"),
    (dict(huber_delta=0.0, loss="huber"), ValueError, r"huber_delta=0.0 is out of range"),
    (dict(huber_delta=1.0), ValueError, r"huber_delta=1.0 is the threshold of loss='huber'"),
    (dict(amplitudes=()), ValueError, r"amplitudes must hold at least one factor > 0"),
    (dict(amplitudes=(1.0, -2.0)), ValueError, r"amplitudes=-2.0 is out of range"),
    (dict(amplitudes=2.0), TypeError, r"amplitudes must be a sequence of numbers > 0"),
])
def test_scoring_is_checked_when_built(sine, kw, exc, match):
    y, h, ref = sine
    with pytest.raises(exc, match=match):
        Scoring(**kw)
    with pytest.raises(exc, match=match):
        tune("sihd2", y, h, reference=ref, scoring=kw, **FAST)


def test_options_and_scoring_given_as_dicts_are_the_same_as_the_objects(sine):
    y, h, ref = sine
    a = tune("sihd2", y, h, reference=ref, scoring=dict(amplitudes=[0.5, 1]), options=dict(maxiter=2, popsize=4))
    b = tune("sihd2", y, h, reference=ref, scoring=Scoring(amplitudes=(0.5, 1.0)),
             options=DEOptions(maxiter=2, popsize=4))
    assert (a.params, a.score, a.nfev, a.amplitudes) == (b.params, b.score, b.nfev, (0.5, 1.0))
    assert DEOptions(maxiter=np.int64(3)) == DEOptions(maxiter=3) and type(DEOptions(maxiter=np.int64(3)).maxiter) is int
    with pytest.raises(TypeError, match=r"options has unknown key\(s\) \['init'\]: the fields of DEOptions are "
                                        r"\['maxiter', 'popsize', 'seed'"):
        tune("sihd2", y, h, reference=ref, options={"init": "sobol"})
    with pytest.raises(TypeError, match=r"scoring must be a Scoring, a dict of its fields or None, got 'huber'"):
        tune("sihd2", y, h, reference=ref, scoring="huber")
    with pytest.raises(TypeError, match=r"options must be a DEOptions"):
        tune("sihd2", y, h, reference=ref, options=Scoring())


def test_an_initial_population_starts_the_search(sine):
    """A population of the searched coordinates (internal scale) is scipy's ``init``: the same array as
    an array, a list of rows or in DEOptions gives the same search."""
    y, h, ref = sine
    sp = SPACES["sihd2"]
    rng = np.random.default_rng(5)
    lo, hi = np.array(sp.internal_bounds()).T
    pop = lo + rng.random((12, sp.dim)) * (hi - lo)
    a = tune("sihd2", y, h, reference=ref, options=dict(maxiter=2, population=pop, nested=False))
    b = tune("sihd2", y, h, reference=ref, options=DEOptions(maxiter=2, population=pop.tolist(), nested=False))
    lhs = tune("sihd2", y, h, reference=ref, options=dict(maxiter=2, nested=False))
    # deferred updating scores the given population first, then one trial population per generation
    assert a.nfev == b.nfev == 12 * 3 and (a.params, a.score) == (b.params, b.score)
    assert lhs.nfev == 16 * sp.dim * 3
    # with the nested search, SIHD-1's own search starts from its own Latin hypercube
    nested = tune("sihd2", y, h, reference=ref, options=dict(maxiter=2, population=pop))
    assert nested.nfev >= a.nfev and math.isfinite(nested.score)


def test_numpy_integers_are_integers(sine):
    y, h, ref = sine
    a = tune("sihd2", y, h, reference=ref, options=dict(maxiter=np.int64(2), popsize=np.uint8(4), seed=np.int16(3)))
    b = tune("sihd2", y, h, reference=ref, options=dict(maxiter=2, popsize=4, seed=3))
    assert a.params == b.params and a.score == b.score and a.seed == 3 and type(a.seed) is int


def test_objective_excludes_the_arguments_it_replaces(sine):
    y, h, ref = sine
    obj = SSEObjective("sihd2", y, h, ref)
    for kw in (dict(fixed={"alpha": 0.7}), dict(start=10), dict(reference=ref), dict(space=SPACES["sihd2"])):
        with pytest.raises(ValueError, match=f"{next(iter(kw))} cannot be given with objective="):
            tune("sihd2", y, h, objective=obj, **kw, **FAST)
    with pytest.raises(TypeError, match="objective must have a SearchSpace"):
        tune("sihd2", y, h, objective=object(), **FAST)
    with pytest.raises(ValueError, match=r"h=0.0 is out of range"):  # h is checked on this path too
        tune("custom", None, 0.0, objective=Quadratic(), **FAST)


@pytest.mark.parametrize("with_reference, what", [(True, "SSE vs reference"), (False, "reference-free criterion")])
def test_no_finite_candidate_raises(sine, with_reference, what):
    y, h, ref = sine
    with pytest.raises(RuntimeError, match=f"no candidate of 'sihd2' gave a finite {what} on this signal"):
        tune("sihd2", y * 1e300, h, reference=ref * 1e300 if with_reference else None, **FAST)


def test_spaces_reject_non_real_or_non_finite_values():
    sp = SPACES["sihd2"]
    with pytest.raises(TypeError, match=r"alpha must be a real number, got '0.7'"):
        sp.with_fixed(alpha="0.7")
    with pytest.raises(ValueError, match=r"alpha=nan is out of range"):
        sp.with_fixed(alpha=float("nan"))
    with pytest.raises(TypeError, match=r"bounds of 'mu' must be a pair"):
        sp.with_bounds(mu=(1.0,))
    with pytest.raises(TypeError, match=r"search bound lo of 'mu' must be a real number, got '1'"):
        sp.with_bounds(mu=("1", "10"))
    with pytest.raises(ValueError, match=r"lo < hi"):
        sp.with_bounds(mu=(1.0, float("nan")))
    with pytest.raises(TypeError, match=r"search bound hi of 'a' must be a real number"):
        Param("a", 0.0, None)
    with pytest.raises(TypeError, match=r"log of 'a' must be True or False"):
        Param("a", 1.0, 2.0, log="yes")
    with pytest.raises(ValueError, match=r"no whole value"):
        Param("k", 1.2, 1.7, integer=True)
    with pytest.raises(TypeError, match=r"params must hold Param objects, got 'a'"):
        SearchSpace(("a",))
    with pytest.raises(ValueError, match=r"b=nan is out of range"):
        SearchSpace((Param("a", 0.0, 1.0),), {"b": float("nan")})
    with pytest.raises(TypeError, match=r"b must be a real number, got '1'"):
        SearchSpace((Param("a", 0.0, 1.0),), {"b": "1"})
    with pytest.raises(TypeError, match=r"fixed must be a dict"):
        SearchSpace((Param("a", 0.0, 1.0),), [("b", 1.0)])
    with pytest.raises(TypeError, match=r"candidate 0: a must be a real number"):
        SearchSpace((Param("a", 0.0, 1.0),)).as_matrix([{"a": "0.5"}])
    # an integer parameter with bounds that are not whole stays inside them after rounding
    k = SearchSpace((Param("k", 0.4, 3.6, integer=True),))
    assert k.to_natural(np.array([[0.4], [3.6]]))[:, 0].tolist() == [1.0, 3.0]
    with pytest.raises(TypeError, match="method must be a non-empty string"):
        SPACES[None] = sp


def test_get_space_checks_its_arguments():
    with pytest.raises(ValueError, match=r"h=0 is out of range: h must be in \(0, inf\)"):
        get_space("butterworth_highpass", h=0)
    with pytest.raises(ValueError, match=r"h=-1 is out of range"):
        get_space("butterworth_highpass", h=-1)
    with pytest.raises(TypeError, match=r"space must be a SearchSpace"):
        get_space("sihd2", space={"alpha": (0.6, 0.9)})
    with pytest.raises(ValueError, match=r"no search space"):
        get_space(["sihd2"])
    with pytest.raises(ValueError, match=r"theta2=1.0 is out of range"):
        get_space("sihd2", fixed={"theta2": 1.0})
    # a space of a method that is not registered: only its own names, finite values
    sp = SearchSpace((Param("gain", 0.0, 2.0),), {"c": 1.0})
    assert get_space("toy_unregistered", sp, fixed={"gain": 1.5}).fixed == {"c": 1.0, "gain": 1.5}
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['gian'\].*\['c', 'gain'\]"):
        get_space("toy_unregistered", sp, fixed={"gian": 1.5})
    with pytest.raises(ValueError, match=r"gain=inf is out of range"):
        get_space("toy_unregistered", sp, fixed={"gain": math.inf})


def test_criteria_reject_non_finite_inputs(sine):
    from sihd.tuning import criteria

    y, h, _ = sine
    bad = y.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match=r"y\[3\] = nan is not finite"):
        criteria.noise_std(bad)
    with pytest.raises(ValueError, match=r"y\[3\] = nan is not finite"):
        criteria.future_derivative_proxy(bad, h)
    with pytest.raises(TypeError, match=r"y must hold real numbers"):
        criteria.future_derivative_proxy([str(v) for v in y], h)
    obj = criteria.reference_free_objective("sihd2", y, h)
    with pytest.raises(ValueError, match=r"score=nan is out of range"):
        criteria.estimated_sse(obj, float("nan"))
    with pytest.raises(TypeError, match=r"objective must be a ReferenceFreeObjective"):
        criteria.estimated_sse(None, 1.0)


@pytest.mark.parametrize("method", ["high_gain", "explicit_levant", "explicit_homogeneous"])
def test_explicit_schemes_tuned_by_default_are_not_the_zero_estimator(method):
    """The default space of the explicit schemes searches both gains in units of the period: tuned on a
    sine at 1e-5 and 1e-1 s (400 samples per period), the derivative error is a few per cent of the
    derivative's RMS, where the zero estimator scores 1, with the reference and without."""
    for h in (1e-5, 1e-1):
        n = 2000
        t = np.arange(n) * h
        w = 2 * np.pi / (400 * h)
        y = np.sin(w * t) + 1e-3 * np.random.default_rng(0).standard_normal(n)
        ref = w * np.cos(w * t)
        opts = dict(maxiter=10, popsize=6)
        for r in (tune(method, y, h, ref, options=opts), tune(method, y, h, options=opts)):
            e = sihd.make(method, h, **r.params).process(y).x2[n // 2:] - ref[n // 2:]
            assert np.sqrt(np.mean(e**2)) < 0.1 * np.sqrt(np.mean(ref[n // 2:] ** 2)), (h, r.params)


def test_default_tuning_keeps_a_searched_order_that_gives_the_derivatives_asked_for():
    # Levant's order n is searched (2..5) and estimates the derivatives up to n - 1: with derivatives=3 only
    # n >= 4 is searched, and an order no searched n reaches is refused naming the range
    from sihd.tuning.default import default_tuning

    h = 1e-3
    t = np.arange(400) * h
    y = np.sin(5 * t) + 1e-3 * np.random.default_rng(0).standard_normal(t.size)
    method, params, _ = default_tuning("levant", y, h, derivatives=3)
    assert method == "levant" and params["n"] >= 4
    assert sihd.make(method, h, **params).n_estimates - 1 >= 3
    with pytest.raises(ValueError, match=r"derivatives=5 is out of range for levant: .*\(2\.\.5\)"):
        default_tuning("levant", y, h, derivatives=5)
