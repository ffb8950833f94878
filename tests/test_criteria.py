"""The reference-free criterion of sihd.tuning.criteria.

Run ``python tests/test_criteria.py`` to print the reference-free / reference-tuned
SSE ratios quoted in docs/tools.md.
"""

import os

import numpy as np
import pytest

import sihd
from sihd.tuning import criteria as C
from sihd.signals import servo
from sihd.tuning import SSEObjective, choose_window, tune

#: the folder of the servo recordings, as $SIHD_SERVO_DIR names it (None when unset; the servo test then skips)
SERVO = servo.default_folder()


@pytest.mark.parametrize("window,degree", [(3, 2), (4, 2), (10, 3), (12, 4)])
def test_proxy_exact_on_polynomials(window, degree):
    # the proxy is the derivative at t_j of the fit to the next samples: exact for degree <= `degree`
    h = 0.01
    t = np.arange(60) * h
    rng = np.random.default_rng(window)
    coef = rng.standard_normal(degree + 1)
    y = np.polyval(coef, t)
    d = C.future_derivative_proxy(y, h, window, degree)
    exact = np.polyval(np.polyder(coef), t[: len(d)])
    # exact in real arithmetic; in floating point d = sum(w_i*y_i)/h with weights summing to 0, so
    # the half-ulp roundings of the samples y_i pass through as eps*sum|w|*max|y|/h, and the dot
    # product's window roundings (and the weights' own few ulps) add at most window + 4 times that
    # (measured 0.7 times that)
    w = C.proxy_weights(window, degree)
    atol = (window + 4) * np.finfo(np.float64).eps * np.sum(np.abs(w)) * np.max(np.abs(y)) / h
    np.testing.assert_allclose(d, exact, rtol=0, atol=atol)


def test_proxy_uses_only_future_samples():
    h = 1e-3
    y = np.random.default_rng(0).standard_normal(200)
    d0 = C.future_derivative_proxy(y, h)
    j = 50
    y2 = y.copy()
    y2[: j + 1] += 7.0  # change y[0..j]: d[j] must not move
    d1 = C.future_derivative_proxy(y2, h)
    assert d1[j] == d0[j]  # computed from y[j+1..] only: the same operations on the same samples
    assert d1[j - 1] != pytest.approx(d0[j - 1])  # d[j-1] uses y[j]


def test_noise_std_estimate():
    rng = np.random.default_rng(3)
    t = np.arange(20000) * 1e-3
    y = np.sin(2 * np.pi * t) + 0.02 * rng.standard_normal(t.size)
    # statistical, not rounding: over 40 seeds this estimate's relative error has mean -0.13% and
    # standard deviation 0.63%; 3% is almost five standard deviations (the seed is fixed)
    assert C.noise_std(y) == pytest.approx(0.02, rel=0.03)


def test_criterion_is_sse_plus_constant_in_expectation():
    # for fixed candidates, criterion - true SSE is the same constant (the proxy noise variance)
    rng = np.random.default_rng(1)
    h = 1e-3
    t = np.arange(40000) * h
    x = np.sin(2 * np.pi * 1.5 * t)
    dx = 3 * np.pi * np.cos(2 * np.pi * 1.5 * t)
    y = x + 1e-3 * rng.standard_normal(t.size)
    obj = C.reference_free_objective("sihd2", y, h)
    cands = [dict(alpha=0.8, mu=1.0, theta1=th, theta2=th) for th in (0.5, 0.9, 0.97)]
    crit = obj.score_population(cands)
    m = obj.proxy.shape[0]
    true = SSEObjective("sihd2", y[:m], h, dx[:m], obj.start).score_population(cands)
    offset = crit - true
    expected = obj.proxy_noise_variance()
    # statistical: the offset equals the proxy's noise variance in expectation; on this record of
    # 40000 samples it is 1.8-2.5% below it (measured); 5% is twice that
    np.testing.assert_allclose(offset, expected, rtol=0.05)
    assert np.argmin(crit) == np.argmin(true)
    assert np.ptp(true) > 5 * np.ptp(offset)  # candidates differ far more than the offset does


def test_protocol_and_validation():
    h = 1e-3
    y = np.sin(np.arange(500) * h * 10)
    obj = C.reference_free_objective("sihd2", y, h, fixed={"alpha": 0.75})
    assert obj.space.names == ("mu", "theta1", "theta2")
    s = obj.score_population(np.array([[1.0, 0.5, 0.5], [1.0, 0.9, 0.9]]))
    assert s.shape == (2,) and np.all(np.isfinite(s))
    assert obj.nfev == 2
    p = obj.params_of([1.0, 0.5, 0.5])
    assert p["alpha"] == 0.75 and p["lambda1"] == 1e6
    with pytest.raises(ValueError, match="not finite"):
        C.reference_free_objective("sihd2", np.r_[y[:-1], np.nan], h)
    with pytest.raises(ValueError, match="window"):
        C.reference_free_objective("sihd2", y, h, window=2, degree=3)
    with pytest.raises(ValueError, match="degree"):
        C.proxy_weights(5, 1)
    with pytest.raises(ValueError, match="samples"):
        C.reference_free_objective("sihd2", y[:8], h)


def test_tune_without_reference_close_to_reference_tuned():
    # small RC case (the paper's circuit at h = 2e-3, half a second): ratio <= 1.5
    from sihd.signals.rc import rc_experiment

    rec = rc_experiment(2e-3, duration=0.5, seed=3)
    ratio = _ratio("sihd2", rec.v_c, rec.h, rec.reference, maxiter=20, popsize=6)
    assert ratio <= 1.5


def test_tune_reference_none_uses_criterion():
    h = 1e-3
    t = np.arange(1500) * h
    y = np.sin(2 * np.pi * 2 * t) + 1e-3 * np.random.default_rng(0).standard_normal(t.size)
    r = tune("sihd2", y, h, reference=None, options=dict(maxiter=3, popsize=5))
    # the window chosen from the signal (longer than the default 10 on this oversampled sine), no kink left out
    assert r.window == choose_window(y, h) > C.WINDOW_DEFAULT and r.excluded == 0 and r.start == y.size // 10
    obj = C.reference_free_objective("sihd2", y, h, window=r.window)
    # the same objective on the same record and parameters: the same bits
    assert r.score == float(obj.score_population([r.params])[0])


# ----------------------------------------------------------------- the measured bar
def _sse(method, params, y, h, ref):
    x2 = sihd.make(method, h, **params).process(y).x2
    i0 = len(y) // 2
    return float(np.mean((x2[i0:] - ref[i0:]) ** 2))


def _ratio(method, y, h, ref, maxiter=60, popsize=16, detail=False):
    # tuned against the reference on the samples the bar scores, the second half (_sse)
    r_ref = tune(method, y, h, reference=ref, start=len(y) // 2, options=dict(maxiter=maxiter, popsize=popsize))
    r_free = tune(method, y, h, reference=None, options=dict(maxiter=maxiter, popsize=popsize))
    s_ref = _sse(method, r_ref.params, y, h, ref)
    s_free = _sse(method, r_free.params, y, h, ref)
    if detail:
        return s_free / s_ref, s_ref, s_free
    return s_free / s_ref


def servo_alignment():
    """Gain and integer lag aligning the tach to the encoder's central difference (identification file)."""
    from sihd.io import read_table

    d = read_table(os.path.join(SERVO, "identification_tacho.mat"), ["enc", "tach"])
    cd = np.gradient(d["enc"], 0.01)
    best = None
    for lag in range(-4, 5):
        a = _shift(d["tach"], lag)
        g = float(np.dot(cd[10:-10], a[10:-10]) / np.dot(a[10:-10], a[10:-10]))
        r = float(np.mean((cd[10:-10] - g * a[10:-10]) ** 2))
        if best is None or r < best[0]:
            best = (r, lag, g)
    return best[1], best[2]


def _shift(a, lag):
    """b[k] = a[k - lag] (edge values repeated)."""
    b = np.empty_like(a)
    if lag > 0:
        b[lag:] = a[:-lag]
        b[:lag] = a[0]
    elif lag < 0:
        b[:lag] = a[-lag:]
        b[lag:] = a[-1]
    else:
        b[:] = a
    return b


def servo_cases():
    from sihd.io import read_table

    lag, g = servo_alignment()
    a = read_table(os.path.join(SERVO, "identification_tacho.mat"), ["enc", "tach"])
    b = read_table(os.path.join(SERVO, "experiment3.mat"), ["angle_real", "tach"])
    return (lag, g), [("servo identification_tacho enc", a["enc"], 0.01, g * _shift(a["tach"], lag)),
                      ("servo experiment3 angle_real", b["angle_real"], 0.01, g * _shift(b["tach"], lag))]


@pytest.mark.skipif(not servo.servo_available(), reason=servo.absent_reason())
def test_servo_ratio_reduced():
    (_, g), cases = servo_cases()
    assert 0.98 < g < 1.01  # the README's encoder/tach slope
    name, y, h, ref = cases[1]
    assert _ratio("sihd2", y, h, ref, maxiter=20, popsize=8) <= 1.5


@pytest.mark.slow
@pytest.mark.parametrize("h", [2e-4, 2e-3])
def test_rc_ratio_full(h):
    from sihd.signals.rc import rc_experiment

    rec = rc_experiment(h)
    assert _ratio("sihd2", rec.v_c, h, rec.reference) <= 1.5


def main():  # pragma: no cover - prints the table of docs/tools.md
    from sihd.signals.rc import rc_experiment

    rows = []
    for method in ("sihd2", "sihd1"):
        for h in (2e-4, 2e-3):
            for seed in (0, 1, 2):
                rec = rc_experiment(h, seed=seed)
                rows.append((method, f"RC h={h:g} seed {seed}", *_ratio(method, rec.v_c, h, rec.reference, detail=True)))
        if servo.servo_available():
            (lag, g), cases = servo_cases()
            for name, y, h, ref in cases:
                rows.append((method, f"{name} (tach x{g:.4f}, lag {lag})", *_ratio(method, y, h, ref, detail=True)))
    print("| method | record | SSE reference-tuned | SSE reference-free | ratio |")
    print("|---|---|---|---|---|")
    for m, name, ratio, s_ref, s_free in rows:
        print(f"| {m} | {name} | {s_ref:.4g} | {s_free:.4g} | {ratio:.3f} |")


if __name__ == "__main__":  # pragma: no cover
    main()
