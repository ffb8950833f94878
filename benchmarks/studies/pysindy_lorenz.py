"""PySINDy on the Lorenz system: sihd's differentiation object at its defaults against PySINDy's own.

    python benchmarks/studies/pysindy_lorenz.py                     # 1 % and 5 % noise, seeds 0-4, thresholds 0.1, 0.5
    python benchmarks/studies/pysindy_lorenz.py --seeds 0 --noise 0.01 --thresholds 0.1
    python benchmarks/studies/pysindy_lorenz.py --method sihd3      # another method at the object's defaults
    python benchmarks/studies/pysindy_lorenz.py --grid --seeds 0        # fixed theta pairs, and the gains
    python benchmarks/studies/pysindy_lorenz.py --widen 2 3 4           # the default's bandwidth widened

The Lorenz system (sigma = 10, rho = 28, beta = 8/3, x(0) = (-8, 8, 27)) is
integrated by scipy's ``solve_ivp`` (DOP853, rtol 1e-12, atol 1e-12) and
sampled at dt = 0.002 s over t in [0, 10] (5001 samples). Each state gets
white Gaussian noise of standard deviation ``noise`` times that state's
standard deviation over the record (seeded by ``seed``). PySINDy
(``SINDy`` with a degree-2 ``PolynomialLibrary`` and ``STLSQ(threshold)``)
is fitted with three differentiation methods:

- ``sihd``: ``sihd.compat.derivative.SIHDDifferentiation(method)`` at its
  defaults (for SIHD-2, the default method: the zero-phase alpha-beta
  smoother of :func:`sihd.offline.zero_phase_alpha_beta`; for the other
  methods, tuned reference-free on the record, zero-phase, start-up fit);
- ``FD``: PySINDy's ``FiniteDifference()``;
- ``SFD``: PySINDy's ``SmoothedFiniteDifference()`` (Savitzky-Golay smoothing).

Printed per noise level, threshold and method: the relative coefficient error
``||Xi - Xi_true||_F / ||Xi_true||_F`` (mean and max over the seeds), the
number of wrong terms (a coefficient non-zero where the true one is zero, or
zero where it is not), summed over the seeds, and the ratio of sihd's mean
error to SFD's. The acceptance: ratio <= 1 and no wrong terms where SFD has
none.

``--grid`` prints, per noise level and seed, the derivative RMSE against the
true derivative and the derivative's gain (least-squares slope of the
estimate on the true derivative) of SIHD-2 at the object's defaults and of
SFD, the parameters chosen, and the same error for the zero-phase linear
observer over a grid of theta1, theta2 given explicitly (the plain
estimates of :func:`sihd.offline.estimate`: smoothed signal the corrected
sample, ends from the start-up fit).

``--widen r ...`` prints the table's error for the zero-phase linear observer
whose poles are the default SIHD-2's in-domain poles raised to the power r
(the same damping, r times the bandwidth: with ``z**2 - (theta1 + theta2) z
+ theta1`` the characteristic polynomial of the in-domain map, poles
``p -> p**r`` give ``theta1 = q1 q2``, ``theta2 = q1 + q2 - q1 q2``), run by
:func:`sihd.offline.estimate` on the same records as the table (SFD's rows
repeated for comparison).
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np


def lorenz(dt=0.002, t_end=10.0):
    """The noise-free Lorenz trajectory, (n, 3), and its times (s)."""
    from scipy.integrate import solve_ivp

    t = np.arange(0.0, t_end + dt / 2, dt)

    def f(_, s):
        x, y, z = s
        return [10.0 * (y - x), x * (28.0 - z) - y, x * y - 8.0 / 3.0 * z]

    sol = solve_ivp(f, (0.0, t[-1]), [-8.0, 8.0, 27.0], t_eval=t, method="DOP853", rtol=1e-12, atol=1e-12)
    return t, sol.y.T


def true_coefficients(names):
    """Xi of the Lorenz system for PySINDy's feature names (rows x0', x1', x2')."""
    want = [{"x0": -10.0, "x1": 10.0}, {"x0": 28.0, "x1": -1.0, "x0 x2": -1.0}, {"x0 x1": 1.0, "x2": -8.0 / 3.0}]
    return np.array([[row.get(n, 0.0) for n in names] for row in want])


def fit(x, t, threshold, diff):
    import pysindy as ps

    model = ps.SINDy(optimizer=ps.STLSQ(threshold=threshold), feature_library=ps.PolynomialLibrary(degree=2),
                     differentiation_method=diff)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.fit(x, t=t)
    return model.coefficients(), model.get_feature_names()


def methods(method="sihd2"):
    import pysindy as ps

    from sihd.compat.derivative import SIHDDifferentiation

    return {"sihd": lambda: SIHDDifferentiation(method), "FD": ps.FiniteDifference,
            "SFD": ps.SmoothedFiniteDifference}


def run(noises, seeds, thresholds, out=print, method="sihd2"):
    """``{(noise, threshold, method): [(error, wrong terms, seconds), ...]}`` over the seeds; prints the table.

    ``method`` is the method of sihd's object (its other options at their defaults).
    """
    t, x = lorenz()
    results = {}
    for noise in noises:
        for seed in seeds:
            rng = np.random.default_rng(seed)
            xn = x + noise * x.std(axis=0) * rng.standard_normal(x.shape)
            for thr in thresholds:
                for name, make in methods(method).items():
                    t0 = time.perf_counter()
                    xi, names = fit(xn, t, thr, make())
                    el = time.perf_counter() - t0
                    true = true_coefficients(names)
                    err = float(np.linalg.norm(xi - true) / np.linalg.norm(true))
                    wrong = int(np.sum((xi != 0) != (true != 0)))
                    results.setdefault((noise, thr, name), []).append((err, wrong, el))
    out(f"{'noise':>6} {'thr':>5} {'method':>6} {'mean err':>10} {'max err':>10} {'wrong':>6} {'s/fit':>6}")
    for (noise, thr, name), rows in results.items():
        e = np.array([r[0] for r in rows])
        out(f"{noise:6.2%} {thr:5.2f} {name:>6} {e.mean():10.5f} {e.max():10.5f} {sum(r[1] for r in rows):6d} "
            f"{np.mean([r[2] for r in rows]):6.2f}")
    out("")
    out(f"{'noise':>6} {'thr':>5} {'sihd/SFD':>9} {'sihd/FD':>8} {'wrong sihd':>10} {'wrong SFD':>9}")
    for noise in noises:
        for thr in thresholds:
            m = {k: np.mean([r[0] for r in results[(noise, thr, k)]]) for k in ("sihd", "FD", "SFD")}
            w = {k: sum(r[1] for r in results[(noise, thr, k)]) for k in ("sihd", "SFD")}
            out(f"{noise:6.2%} {thr:5.2f} {m['sihd'] / m['SFD']:9.3f} {m['sihd'] / m['FD']:8.3f} {w['sihd']:10d} "
                f"{w['SFD']:9d}")
    return results


def _given_class():
    """A PySINDy differentiation object returning a given (x, dx/dt): to fit precomputed estimates."""
    import pysindy as ps

    class Given(ps.differentiation.BaseDifferentiation):
        def __init__(self, xs=None, dx=None):
            self.xs, self.dx = xs, dx

        def _differentiate(self, x, t):
            self.smoothed_x_ = self.xs
            return self.dx

    return Given


def grid(noises, seeds, thresholds, out=print):
    """The explicit-theta grid and the gains of ``--grid`` (see the module notes)."""
    import pysindy as ps

    import sihd.offline as so
    from sihd.compat.derivative import run as sihd_run

    Given = _given_class()

    t, x = lorenz()
    h = float(t[1] - t[0])
    s = x
    true_dx = np.c_[10.0 * (s[:, 1] - s[:, 0]), s[:, 0] * (28.0 - s[:, 2]) - s[:, 1], s[:, 0] * s[:, 1] - 8.0 / 3.0 * s[:, 2]]

    def score(xn, xs, dx, thr):
        xi, names = fit(xn, t, thr, Given(xs, dx))
        true = true_coefficients(names)
        return float(np.linalg.norm(xi - true) / np.linalg.norm(true)), int(np.sum((xi != 0) != (true != 0)))

    thetas = (0.5, 0.7, 0.8, 0.9, 0.95)
    for noise in noises:
        for seed in seeds:
            rng = np.random.default_rng(seed)
            xn = x + noise * x.std(axis=0) * rng.standard_normal(x.shape)
            xs, dx, tuned = sihd_run("sihd2", xn, h, None, {}, False, "fit", None)
            sfd = ps.SmoothedFiniteDifference()
            dsfd = sfd(xn, t)
            for name, d in (("sihd default", dx), ("SFD", dsfd)):
                rmse = np.sqrt(np.mean((d - true_dx) ** 2, axis=0))
                gain = [float(d[:, i] @ true_dx[:, i] / (true_dx[:, i] @ true_dx[:, i])) for i in range(3)]
                out(f"noise {noise:.2%} seed {seed} {name:>12}: dx RMSE {np.round(rmse, 2)}, gain {np.round(gain, 4)}")
            out(f"  chosen: {({k: round(v, 4) for k, v in tuned.items()})}")
            out(f"  {'theta1':>6} {'theta2':>6} " + " ".join(f"{'err thr ' + str(th):>13} {'wrong':>5}" for th in thresholds))
            for th1 in thetas:
                for th2 in thetas:
                    e = so.estimate(xn, h, "linear_observer", theta1=th1, theta2=th2)
                    cells = [score(xn, e.x1, e.x2, th) for th in thresholds]
                    out(f"  {th1:6.2f} {th2:6.2f} " + " ".join(f"{c[0]:13.5f} {c[1]:5d}" for c in cells))


def widen(noises, seeds, thresholds, factors, out=print):
    """The errors of ``--widen`` (see the module notes)."""
    import pysindy as ps

    import sihd.offline as so
    from sihd.compat.derivative import run as sihd_run

    Given = _given_class()

    t, x = lorenz()
    h = float(t[1] - t[0])
    res = {}
    for noise in noises:
        for seed in seeds:
            rng = np.random.default_rng(seed)
            xn = x + noise * x.std(axis=0) * rng.standard_normal(x.shape)
            _, _, tuned = sihd_run("sihd2", xn, h, None, {}, False, "fit", None)
            p = np.roots([1.0, -(tuned["theta1"] + tuned["theta2"]), tuned["theta1"]]).astype(complex)
            mean, dev = xn.mean(axis=0), xn.std(axis=0)
            for r in factors:
                q = p ** r
                th1, th2 = float(np.real(q[0] * q[1])), float(np.real(q[0] + q[1] - q[0] * q[1]))
                e = so.estimate((xn - mean) / dev, h, "linear_observer", theta1=th1, theta2=th2)
                for thr in thresholds:
                    xi, names = fit(xn, t, thr, Given(e.x1 * dev + mean, e.x2 * dev))
                    true = true_coefficients(names)
                    res.setdefault((noise, thr, f"r={r:g}"), []).append(
                        (float(np.linalg.norm(xi - true) / np.linalg.norm(true)), int(np.sum((xi != 0) != (true != 0)))))
            for thr in thresholds:
                xi, names = fit(xn, t, thr, ps.SmoothedFiniteDifference())
                true = true_coefficients(names)
                res.setdefault((noise, thr, "SFD"), []).append(
                    (float(np.linalg.norm(xi - true) / np.linalg.norm(true)), int(np.sum((xi != 0) != (true != 0)))))
    out(f"{'noise':>6} {'thr':>5} {'method':>6} {'mean err':>10} {'wrong':>6}")
    for (noise, thr, name), rows in sorted(res.items()):
        out(f"{noise:6.2%} {thr:5.2f} {name:>6} {np.mean([r[0] for r in rows]):10.5f} {sum(r[1] for r in rows):6d}")
    return res


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--noise", type=float, nargs="+", default=[0.01, 0.05], help="noise levels (fraction of each state's std)")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    p.add_argument("--thresholds", type=float, nargs="+", default=[0.1, 0.5])
    p.add_argument("--grid", action="store_true", help="the explicit-theta grid and the derivative gains")
    p.add_argument("--widen", type=float, nargs="+", help="bandwidth factors r of the widened default poles")
    p.add_argument("--method", default="sihd2", help="the method of sihd's object (default sihd2)")
    a = p.parse_args(argv)
    if a.widen:
        widen(a.noise, a.seeds, a.thresholds, a.widen)
    elif a.grid:
        grid(a.noise, a.seeds, a.thresholds)
    else:
        run(a.noise, a.seeds, a.thresholds, method=a.method)


if __name__ == "__main__":
    main()
