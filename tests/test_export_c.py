"""The C99 export: compiled with the system compiler and compared with Python's step()."""

import os
import re
import shutil
import subprocess

import numpy as np
import pytest

import sihd
from sihd.export_c import EXPORTABLE, generate_c, write_c
from sihd.errors import OutputExistsError

CC = shutil.which("cc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler 'cc'")

H = 2e-3  # the period of the test record


def _typical(cls):
    """The class's typical parameters at period H: the middle of its search space (log-mid for log scales)."""
    from sihd.tuning import get_space

    if not cls.param_ranges:  # nothing to search (the backward difference, zero): its only parameters
        return {}
    sp = get_space(cls.method, h=H)
    prm = cls.from_search(sp.middle())
    return {k: v for k, v in prm.items() if k in cls.param_ranges}


#: every exportable method at its typical parameters, and the named edge cases
CASES = {name: (name, _typical(cls)) for name, cls in EXPORTABLE.items()}
CASES.update({
    # theta1 near 1 at alpha near 1: threshold thr1 ~ 1e60, beyond float's range (HUGE_VALF in float)
    "sihd2_wide": ("sihd2", dict(alpha=0.95, mu=0.36, theta1=0.986, theta2=0.3)),
    # alpha near 1/2: the implicit root underflows and x2's term comes from the equation
    "implicit_homogeneous_tiny_root": ("implicit_homogeneous", dict(alpha=0.505, mu=0.3)),
})


def _start(k: int) -> list:
    """The estimates a stream is started from with ``init_at`` / ``reset``: ``k`` values, the signal
    first (near the record's first sample), then derivatives of a few units."""
    return [0.25, 3.0, -1.5, 0.75, -0.375, 0.1875, -0.09375, 0.046875][:k]


def _driver(prefixes, starts, timed=False):
    """A program that runs each export twice over the lines of stdin (``y``, or ``t y`` for an export with
    timestamps, ``timed``): from ``init`` and from ``init_at(starts[p])``, printing x1 and the returned x2 of both."""
    inc = "".join(f'#include "{p}.h"\n' for p in prefixes)
    decl = "".join(f"    {p}_state s_{p}, t_{p};\n" for p in prefixes)
    init = "".join(f"    {p}_init(&s_{p});\n    {p}_init_at(&t_{p}, {', '.join(f'(REAL){v!r}' for v in starts[p])});\n"
                   for p in prefixes)
    call, read = ("_step_at", ", t") if timed else ("_step", "")
    step = "".join(
        f'        {{ REAL r = {p}{call}(&{s}_{p}, (REAL)y{read}); printf(" %.17g %.17g", (double){s}_{p}.x1, (double)r); }}\n'
        for p in prefixes for s in ("s", "t"))
    loop = ('    while (scanf("%lf %lf", &t, &y) == 2) {\n' if timed else '    while (scanf("%lf", &y) == 1) {\n')
    return ("#include <stdio.h>\n" + inc + "int main(void)\n{\n    double " + ("t, y" if timed else "y") + ";\n"
            + decl + init + loop + step + '        printf("\\n");\n    }\n    return 0;\n}\n')


def _recorded_input():
    """The paper's RC capacitor voltage at h = 2e-3 s (simulated scope record), with one missing sample."""
    from sihd.signals.rc import rc_experiment

    y = rc_experiment(2e-3, duration=0.6, seed=11).v_c.copy()
    y[137] = np.nan
    return 2e-3, y


_COMPILED = {}


def _run_all_c(tmp_path_factory, single):
    """Compile every method's export into one program (one compiler call per precision) and run it."""
    if single in _COMPILED:
        return _COMPILED[single]
    h, y = _recorded_input()
    if single:
        y = y.astype(np.float32).astype(np.float64)  # the C code sees float samples
    d = tmp_path_factory.mktemp("float" if single else "double")
    methods = sorted(CASES)
    srcs = []
    starts = {}
    for m in methods:
        method, params = CASES[m]
        diff = sihd.make(method, h, nan_policy="predict", **params)
        header, source = generate_c(diff, prefix=f"g_{m}", single=single)
        (d / f"g_{m}.h").write_text(header)
        (d / f"g_{m}.c").write_text(source)
        srcs.append(f"g_{m}.c")
        starts[f"g_{m}"] = [float(np.float32(v)) if single else v for v in _start(diff.n_estimates)]
    (d / "drv.c").write_text(_driver([f"g_{m}" for m in methods], starts))
    exe = str(d / "drv")
    cmd = [CC, "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-pedantic", "-Werror",
           f"-DREAL={'float' if single else 'double'}", "drv.c", *srcs, "-lm", "-o", exe]
    r = subprocess.run(cmd, cwd=d, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    text = "\n".join("nan" if np.isnan(v) else f"{v:.17g}" for v in y)
    out = subprocess.run([exe], input=text, capture_output=True, text=True, check=True).stdout
    a = np.array([ln.split() for ln in out.splitlines()], dtype=np.float64)
    # per method: (x1, x2) from init, then (x1, x2) from init_at
    res = {m: (a[:, 4 * i: 4 * i + 2], a[:, 4 * i + 2: 4 * i + 4]) for i, m in enumerate(methods)}
    _COMPILED[single] = (h, y, res)
    return _COMPILED[single]


def _python(method, h, params, y, start=None):
    d = sihd.make(method, h, nan_policy="predict", **params)
    if start is not None:
        d.reset(**{f"x{q + 1}": v for q, v in enumerate(start)})
    x1 = np.empty_like(y)
    x2 = np.empty_like(y)
    for k, v in enumerate(y):  # step() one sample at a time, as the C code is called
        x1[k], x2[k], *_ = d.step(float(v))
    return d, x1, x2


def test_cases_cover_every_exportable_method():
    assert len(EXPORTABLE) == 21  # the kernel methods: the paper's 7, the linear observer, SIHD-n (7), Levant's 2, the trackers (4)
    assert {method for method, _ in CASES.values()} == set(EXPORTABLE)
    assert len(CASES) == 23


@needs_cc
@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("single", [False, True], ids=["double", "float"])
def test_c_matches_python_step(tmp_path_factory, case, single):
    h, y, res = _run_all_c(tmp_path_factory, single)
    method, params = CASES[case]
    d, x1, x2 = _python(method, h, params, y)
    c = res[case][0]
    _compare(c, x1, x2, single)


@needs_cc
@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("single", [False, True], ids=["double", "float"])
def test_c_init_at_matches_python_reset(tmp_path_factory, case, single):
    """A stream started by init_at from given estimates is the stream reset() starts from them."""
    h, y, res = _run_all_c(tmp_path_factory, single)
    method, params = CASES[case]
    k = sihd.make(method, h, **params).n_estimates
    start = [float(np.float32(v)) if single else v for v in _start(k)]
    d, x1, x2 = _python(method, h, params, y, start=start)
    _compare(res[case][1], x1, x2, single)


@needs_cc
def test_c_init_at_state_is_python_reset_state_in_every_estimate(tmp_path):
    """init_at then a missing sample gives every estimate x1..xK of reset() then a NaN sample, bit for bit
    (the start state is M x summed in one order on both sides: sihd.schemes.design.apply_start_matrix)."""
    prefixes, expected = [], {}
    for m in sorted(CASES):
        method, params = CASES[m]
        diff = sihd.make(method, H, nan_policy="predict", **params)
        k = diff.n_estimates
        header, source = generate_c(diff, prefix=f"r_{m}")
        (tmp_path / f"r_{m}.h").write_text(header)
        (tmp_path / f"r_{m}.c").write_text(source)
        prefixes.append((f"r_{m}", k))
        start = [v * 3.7 for v in _start(k)]  # derivatives large enough that the start matrix mixes them
        diff.reset(**{f"x{q + 1}": v for q, v in enumerate(start)})
        expected[f"r_{m}"] = (start, diff.process(np.array([np.nan])).x[0])
    drv = "#include <stdio.h>\n#include <math.h>\n" + "".join(f'#include "{p}.h"\n' for p, _ in prefixes)
    drv += "int main(void)\n{\n"
    for p, k in prefixes:
        args = ", ".join(repr(v) for v in expected[p][0])
        prints = "".join(f'    printf(" %a", s_{p}.x{q + 1});\n' for q in range(k))
        drv += (f"    {{\n    {p}_state s_{p};\n    {p}_init_at(&s_{p}, {args});\n    {p}_step(&s_{p}, NAN);\n"
                + prints + '    printf("\\n");\n    }\n')
    drv += "    return 0;\n}\n"
    (tmp_path / "drv.c").write_text(drv)
    exe = str(tmp_path / "drv")
    r = subprocess.run([CC, "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-pedantic", "-Werror",
                        "drv.c", *(f"{p}.c" for p, _ in prefixes), "-lm", "-o", exe],
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = subprocess.run([exe], capture_output=True, text=True, check=True).stdout.splitlines()
    assert len(out) == len(prefixes)
    compared = 0
    for (p, k), line in zip(prefixes, out):
        got = np.array([float.fromhex(v) for v in line.split()])
        want = np.asarray(expected[p][1], dtype=np.float64)
        assert got.shape == (k,) and np.all(np.isfinite(want))
        assert got.view(np.int64).tolist() == want.view(np.int64).tolist(), p
        compared += k
    assert compared == sum(k for _, k in prefixes) == 70  # 23 cases; SIHD-n and Levant's higher estimates included


def _compare(c, x1, x2, single):
    assert c.shape == (x1.size, 2) and np.all(np.isfinite(c))
    assert np.all(np.isfinite(x1)) and np.all(np.isfinite(x2))
    py = np.column_stack([x1, x2])
    if not single:
        # the same IEEE double operations in the same order, and the same libm (pow, exp2, log2) as
        # Python's float arithmetic; printed with 17 digits and read back exactly: bit for bit
        # (the sign of zero included)
        assert c.view(np.int64).tolist() == py.view(np.int64).tolist()
    else:
        # float arithmetic against the double step: each operation rounds to 2**-24 relative and the
        # recursion carries these roundings on (the Taylor prediction of the SIHD-n orders sums terms
        # much larger than their sum), so the difference is not a few ulps of the data; the export's
        # stated accuracy in float is 1e-5 of each estimate's scale over the record
        for q in range(2):
            scale = np.max(np.abs(py[:, q]))
            np.testing.assert_allclose(c[:, q], py[:, q], rtol=1e-5, atol=1e-5 * scale)


_BANDED = {}


def _run_banded_c(tmp_path_factory):
    """Every exportable method with ``band=`` on a send-on-delta stream of the recorded input, compiled once."""
    if _BANDED:
        return _BANDED["res"]
    from sihd.signals.events import send_on_delta

    h, y = _recorded_input()
    y = y[np.isfinite(y)]
    ev = send_on_delta(y, 0.1 * float(np.ptp(y)), h=h)  # about 3 samples in 10 sent
    g = ev.grid()
    d = tmp_path_factory.mktemp("banded")
    methods = sorted(CASES)
    starts = {}
    for m in methods:
        method, params = CASES[m]
        diff = sihd.make(method, h, nan_policy="predict", band=ev.delta, **params)
        header, source = generate_c(diff, prefix=f"b_{m}")
        (d / f"b_{m}.h").write_text(header)
        (d / f"b_{m}.c").write_text(source)
        starts[f"b_{m}"] = _start(diff.n_estimates)
    (d / "drv.c").write_text(_driver([f"b_{m}" for m in methods], starts))
    cmd = [CC, "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-pedantic", "-Werror", "-DREAL=double",
           "drv.c", *(f"b_{m}.c" for m in methods), "-lm", "-o", str(d / "drv")]
    r = subprocess.run(cmd, cwd=d, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    text = "\n".join("nan" if np.isnan(v) else f"{v:.17g}" for v in g)
    out = subprocess.run([str(d / "drv")], input=text, capture_output=True, text=True, check=True).stdout
    a = np.array([ln.split() for ln in out.splitlines()], dtype=np.float64)
    _BANDED["res"] = (h, g, ev, {m: (a[:, 4 * i: 4 * i + 2], a[:, 4 * i + 2: 4 * i + 4])
                                 for i, m in enumerate(methods)})
    return _BANDED["res"]


@needs_cc
@pytest.mark.parametrize("case", sorted(CASES))
def test_c_with_a_band_matches_python(tmp_path_factory, case):
    h, g, ev, res = _run_banded_c(tmp_path_factory)
    assert 0.05 < ev.rate < 0.5  # most samples are not sent: the band is exercised
    method, params = CASES[case]
    for i, start in enumerate((None, _start(sihd.get_method(method).n_estimates))):
        d = sihd.make(method, h, nan_policy="predict", band=ev.delta, **params)
        if start is not None:
            d.reset(**{f"x{q + 1}": v for q, v in enumerate(start)})
        x = d.process(g).x
        _compare(res[case][i], x[:, 0], x[:, 1], False)
    # the band changes the estimates: without it the stream gives others; but for the zero differentiator,
    # whose prediction of a sample is the last one sent, which never leaves the band
    plain = sihd.make(method, h, nan_policy="predict", **params).process(g).x[:, :2]
    assert bool(np.any(plain != res[case][0])) == (method != "zero")


#: the cases whose export takes timestamps: those that run on irregular times, but for the hand-written step
TIMED = sorted(m for m, (method, _) in CASES.items()
               if EXPORTABLE[method].supports_irregular and EXPORTABLE[method].c_step is None)


def _timed_streams():
    """Three streams of ``(t, y)``: the recorded input at jittered times (periods from 0.9h to 1.1h, a timer's
    jitter, and from h/2 to 2h; some exactly h; one sample missing) and the events of a send-on-delta sensor
    on it (its kept samples at their times, gaps of 1 to 9 periods)."""
    from sihd.signals.events import send_on_delta

    h, y = _recorded_input()
    streams = {}
    for name, lo, hi in (("jittered", 0.9, 1.1), ("irregular", 0.5, 2.0)):
        dt = h * np.random.default_rng(5).uniform(lo, hi, y.size)
        dt[::7] = h  # steps of the nominal period between others: the constants go back to it
        streams[name] = (0.125 + np.cumsum(dt), y)
    ev = send_on_delta(y[np.isfinite(y)], 0.05 * float(np.nanmax(y) - np.nanmin(y)), h=h)
    streams["events"] = (ev.t + 1.0, ev.y)
    return h, streams


_TIMED = {}


def _run_timed_c(tmp_path_factory, single):
    """Every timestamped export on both streams, one program per precision."""
    if single in _TIMED:
        return _TIMED[single]
    h, streams = _timed_streams()
    d = tmp_path_factory.mktemp("timed_float" if single else "timed_double")
    starts = {}
    for m in TIMED:
        method, params = CASES[m]
        diff = sihd.make(method, h, nan_policy="predict", **params)
        header, source = generate_c(diff, prefix=f"t_{m}", single=single, timestamps=True)
        (d / f"t_{m}.h").write_text(header)
        (d / f"t_{m}.c").write_text(source)
        starts[f"t_{m}"] = [float(np.float32(v)) if single else v for v in _start(diff.n_estimates)]
    (d / "drv.c").write_text(_driver([f"t_{m}" for m in TIMED], starts, timed=True))
    cmd = [CC, "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-pedantic", "-Werror",
           f"-DREAL={'float' if single else 'double'}", "drv.c", *(f"t_{m}.c" for m in TIMED), "-lm",
           "-o", str(d / "drv")]
    r = subprocess.run(cmd, cwd=d, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    res = {}
    for name, (t, y) in streams.items():
        if single:
            y = y.astype(np.float32).astype(np.float64)
        text = "\n".join(f"{tk:.17g} " + ("nan" if np.isnan(v) else f"{v:.17g}") for tk, v in zip(t, y))
        out = subprocess.run([str(d / "drv")], input=text, capture_output=True, text=True, check=True).stdout
        a = np.array([ln.split() for ln in out.splitlines()], dtype=np.float64)
        res[name] = (t, y, {m: (a[:, 4 * i: 4 * i + 2], a[:, 4 * i + 2: 4 * i + 4]) for i, m in enumerate(TIMED)})
    _TIMED[single] = (h, res)
    return _TIMED[single]


def test_timed_cases_cover_the_irregular_methods():
    assert len(TIMED) == 20  # every case but the implicit homogeneous scheme's two and the Kalman filter's
    assert "kalman_ca" not in TIMED and not any(m.startswith("implicit_homogeneous") for m in TIMED)


@needs_cc
@pytest.mark.parametrize("case", TIMED)
@pytest.mark.parametrize("stream, single", [("jittered", False), ("irregular", False), ("events", False),
                                            ("jittered", True)],
                         ids=["double-jittered", "double-irregular", "double-events", "float-jittered"])
def test_c_with_timestamps_matches_python_process(tmp_path_factory, case, stream, single):
    """step_at(y, t) sample by sample is process(y, t): each step over its own period, from init and init_at.

    In double bit for bit on every stream. In float on the timer's jitter only: with periods that vary
    twofold or jump by whole periods, SIHD-n of order 3 and more at these (untuned) parameters grow by
    factors of 10**3 to 10**10 in Python too (each change of period rescales the state's higher
    derivatives), and float's roundings then grow with them."""
    h, res = _run_timed_c(tmp_path_factory, single)
    t, y, out = res[stream]
    assert np.unique(np.round(np.diff(t) / h, 6)).size > 5  # the periods vary: the constants are recomputed
    method, params = CASES[case]
    for i, start in enumerate((None, _start(sihd.get_method(method).n_estimates))):
        d = sihd.make(method, h, nan_policy="predict", **params)
        if start is not None:
            d.reset(**{f"x{q + 1}": (float(np.float32(v)) if single else v) for q, v in enumerate(start)})
        x = d.process(y, t=t).x
        _compare(out[case][i], x[:, 0], x[:, 1], single)


@needs_cc
def test_c_constants_of_any_period_are_the_kernels(tmp_path):
    """The C consts of every timestamped case give the kernel's constants bit for bit, at periods from 1e-7 s to 1 s."""
    from sihd.kernels.c99 import ConstsC

    periods = [1e-7, 3.3e-6, 1.7e-3, 2e-3, 0.013, 0.5, 1.0]
    compared = 0
    # and parameters where the C compiler's own (folded) log1p differs from libm's by ulps
    folded = {"sihd2_folded": ("sihd2", dict(alpha=0.8, mu=1.3, lambda1=2.0, lambda2=1.5, theta1=0.8122, theta2=0.4))}
    for m in [*TIMED, *folded]:
        method, params = CASES[m] if m in CASES else folded[m]
        diff = sihd.make(method, H, **params)
        k = diff.kernel
        cc = ConstsC(k.consts, k.code, diff._p, k.nconst)
        assert cc.emit()[1] == set(range(k.nconst))
        src = ("#include <stdio.h>\n#include <math.h>\n" + cc.function("f") +
               # the parameters in an initialised local array, the call inlined: what a compiler could fold

               f"int main(void)\n{{\n    double p[{len(diff._p)}] = {{{', '.join(repr(float(v)) for v in diff._p)}}};\n"
               f"    double c[{k.nconst}], h;\n    int i;\n"
               '    while (scanf("%lf", &h) == 1) {\n'
               f'        for (i = 0; i < {k.nconst}; ++i) c[i] = 12345.0;  /* what is not assigned stays */\n'
               f'        f(p, h, c);\n        for (i = 0; i < {k.nconst}; ++i) printf(" %a", c[i]);\n'
               '        printf("\\n");\n    }\n    return 0;\n}\n')
        (tmp_path / f"{m}.c").write_text(src)
        exe = str(tmp_path / m)
        r = subprocess.run([CC, "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Werror", f"{m}.c", "-lm", "-o", exe],
                           cwd=tmp_path, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        out = subprocess.run([exe], input="\n".join(repr(v) for v in periods), capture_output=True, text=True,
                             check=True).stdout.splitlines()
        assert len(out) == len(periods)
        for hk, line in zip(periods, out):
            want = np.full(k.nconst, 12345.0)
            k.consts(k.code, diff._p, hk, want)
            got = np.array([float.fromhex(v) for v in line.split()])
            assert got.view(np.int64).tolist() == want.view(np.int64).tolist(), (m, hk)
            compared += 1
    assert compared == (len(TIMED) + len(folded)) * len(periods)


@needs_cc
def test_c_with_timestamps_ignores_a_sample_not_after_the_previous(tmp_path):
    """A time that does not increase (repeated, earlier, NaN) leaves the state as it is: the stream goes on as
    if that line had not come."""
    h, y = _recorded_input()
    y = y[:60].copy()
    t = 0.5 + h * np.arange(60) * 1.3
    diff = sihd.make("sihd2", h, nan_policy="predict", alpha=0.8, mu=1.0, theta1=0.5, theta2=0.5)
    header, source = generate_c(diff, prefix="g", timestamps=True)
    (tmp_path / "g.h").write_text(header)
    (tmp_path / "g.c").write_text(source)
    (tmp_path / "drv.c").write_text(_driver(["g"], {"g": [0.25, 3.0]}, timed=True))
    exe = str(tmp_path / "drv")
    r = subprocess.run([CC, "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Werror", "-DREAL=double", "drv.c",
                        "g.c", "-lm", "-o", exe], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    bad = {20: float(t[19]), 30: float(t[10]), 40: float("nan")}  # inserted before these samples
    lines = []
    for k in range(60):
        if k in bad:
            lines.append(f"{bad[k]!r} 7.5")
        lines.append(f"{float(t[k])!r} {float(y[k])!r}")
    out = subprocess.run([exe], input="\n".join(lines), capture_output=True, text=True, check=True).stdout
    a = np.array([ln.split() for ln in out.splitlines()], dtype=np.float64)
    assert a.shape == (63, 4)
    keep = [i for i, ln in enumerate(lines) if not ln.endswith(" 7.5")]
    ignored = [i for i in range(63) if i not in keep]
    assert a[ignored, 1].tolist() == a[[i - 1 for i in ignored], 1].tolist()  # x2 returned as it was
    x = diff.process(y, t=t).x
    _compare(a[keep, :2], x[:, 0], x[:, 1], False)


@needs_cc
def test_c_with_timestamps_and_a_band_matches_python(tmp_path):
    """A send-on-delta sensor checked at jittered times: the samples it did not send are NaN at their times,
    and band= with timestamps is the same in C (double, bit for bit) as in process(y, t)."""
    from sihd.signals.events import send_on_delta

    h, streams = _timed_streams()
    t, y = streams["jittered"]
    t, y = t[np.isfinite(y)], y[np.isfinite(y)]
    ev = send_on_delta(y, 0.1 * float(np.ptp(y)), t=t)
    g = np.full(y.size, np.nan)
    g[ev.index] = ev.y
    names = ["sihd2", "sihd3", "linear_observer", "levant", "explicit_levant"]
    starts = {}
    for m in names:
        method, params = CASES[m]
        diff = sihd.make(method, h, nan_policy="predict", band=ev.delta, **params)
        header, source = generate_c(diff, prefix=f"b_{m}", timestamps=True)
        (tmp_path / f"b_{m}.h").write_text(header)
        (tmp_path / f"b_{m}.c").write_text(source)
        starts[f"b_{m}"] = _start(diff.n_estimates)
    (tmp_path / "drv.c").write_text(_driver([f"b_{m}" for m in names], starts, timed=True))
    exe = str(tmp_path / "drv")
    r = subprocess.run([CC, "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-pedantic", "-Werror",
                        "-DREAL=double", "drv.c", *(f"b_{m}.c" for m in names), "-lm", "-o", exe],
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    text = "\n".join(f"{tk:.17g} " + ("nan" if np.isnan(v) else f"{v:.17g}") for tk, v in zip(t, g))
    out = subprocess.run([exe], input=text, capture_output=True, text=True, check=True).stdout
    a = np.array([ln.split() for ln in out.splitlines()], dtype=np.float64)
    assert 0.05 < ev.rate < 0.5 and a.shape == (t.size, 4 * len(names))
    for i, m in enumerate(names):
        method, params = CASES[m]
        for j, start in enumerate((None, _start(sihd.get_method(method).n_estimates))):
            d = sihd.make(method, h, nan_policy="predict", band=ev.delta, **params)
            if start is not None:
                d.reset(**{f"x{q + 1}": v for q, v in enumerate(start)})
            x = d.process(g, t=t).x
            _compare(a[:, 4 * i + 2 * j: 4 * i + 2 * j + 2], x[:, 0], x[:, 1], False)


def test_export_with_timestamps_refused_where_it_cannot_be():
    with pytest.raises(ValueError, match="'kalman_ca' needs regular sampling"):
        generate_c(sihd.make("kalman_ca", H), timestamps=True)
    with pytest.raises(ValueError, match="written by hand with the constants of one period"):
        generate_c(sihd.make("implicit_homogeneous", H, alpha=0.7, mu=0.5), timestamps=True)


def test_the_c_export_with_timestamps_says_so():
    header, source = generate_c(sihd.SIHD2(h=H, alpha=0.8, mu=1.0, theta1=0.5, theta2=0.5), timestamps=True)
    assert "step_at(sihd_sihd2_state *s, double y, double t);" in header
    assert "_step(sihd_sihd2_state *s, double y);" not in header
    assert "taken at time t" in header and "steps over SIHD_SIHD2_PERIOD" in header
    assert "static void sihd_sihd2_consts(const volatile double *p, double sihd_period, double *c)" in source
    assert "static void sihd_sihd2_move(sihd_sihd2_state *s, double dh)" in source  # its state predicts
    consts = source.split("_consts(")[1].split("\n}\n")[0]
    assert "p[0]" in consts and "0.80000000000000004" not in consts  # the parameters read, never printed there
    assert "s->c[" in source
    _, plain = generate_c(sihd.SIHD2(h=H, alpha=0.8, mu=1.0, theta1=0.5, theta2=0.5))
    assert "s->c[" not in plain and "_consts" not in plain
    _, lev = generate_c(sihd.make("levant", H), timestamps=True)
    assert "_move" not in lev  # Levant's state is the estimate at the last sample: nothing to move


def test_the_c_export_of_a_band_says_so():
    d = sihd.SIHD2(h=H, alpha=0.8, mu=1.0, theta1=0.5, theta2=0.5, nan_policy="predict", band=0.1)
    header, source = generate_c(d)
    assert "sent;" in header and "within\n * 0.1 of the last one received" in header
    assert "band=0.1)" in header.splitlines()[0]
    assert "lo = s->sent - 0.10000000000000001;" in source
    header0, source0 = generate_c(sihd.SIHD2(h=H, alpha=0.8, mu=1.0, theta1=0.5, theta2=0.5, nan_policy="predict"))
    assert "sent" not in header0 and "sent" not in source0


def test_float_literals_of_constants_float_cannot_hold():
    from sihd.kernels.c99 import literal

    assert literal(1e-50, True) == "0.0f" and literal(-1e-50, True) == "(-0.0f)"
    assert literal(2.0 ** -150, True) == "0.0f"  # half the smallest subnormal: rounds to 0 (ties to even)
    assert literal(2.0 ** -149, True) == f"{2.0 ** -149:.17g}f"  # the smallest subnormal itself
    assert literal(1e-50, False) == "1e-50"  # double holds it
    assert literal(1e39, True) == "HUGE_VALF"


def test_float_threshold_beyond_range_is_infinite():
    d = sihd.make("sihd2", 2e-3, **CASES["sihd2_wide"][1])
    assert d.consts["thr1"] > 3.5e38
    assert "if ((ae < HUGE_VALF))" in generate_c(d, single=True)[1]
    assert f"if ((ae < {d.consts['thr1']:.17g}))" in generate_c(d, single=False)[1]


def test_constants_17_digits_and_no_pow_when_unsaturated():
    d = sihd.SIHD2(h=2e-4, **CASES["sihd2"][1])
    header, source = generate_c(d)
    thr1 = float(re.search(r"if \(\(ae < (\S+)\)\) \{", source).group(1))
    thr2 = float(re.findall(r"if \(\(ae < (\S+)\)\) \{", source)[1])
    assert thr1 == d.consts["thr1"] and thr2 == d.consts["thr2"]  # printed with 17 digits: exact
    start = source.index(f"if ((ae < {d.consts['thr2']:.17g}))")
    branch = source[start: source.index("} else {", start)]
    assert "pow" not in branch and "exp2" not in branch
    assert f"{d.consts['k2']:.17g} * e" in branch
    assert "sihd_sihd2_step" in header and "typedef struct" in header


def test_emitted_not_hand_written():
    # every exportable method's step comes from its kernel, but the implicit homogeneous scheme's (a loop)
    hand = {m for m, cls in EXPORTABLE.items() if cls.c_step is not None}
    assert hand == {"implicit_homogeneous"}
    for m in EXPORTABLE:
        source = generate_c(sihd.make(m, H, **CASES[m][1]))[1]
        kernel = sihd.make(m, H, **CASES[m][1]).kernel
        assert f"emitted from {kernel.predict.py_func.__name__} (sihd.kernels)" in source
        if m not in hand:
            assert f"emitted from {kernel.step.py_func.__name__} (sihd.kernels)" in source


def test_emitter_refuses_what_it_cannot_translate():
    from sihd.kernels.c99 import CannotEmit, KernelC

    step = sihd.make("implicit_homogeneous", H).kernel.step
    with pytest.raises(CannotEmit, match="implicit_root, which is not one return expression"):
        KernelC(step, [1.0] * 11, 2)


def test_every_kernel_scheme_is_exportable_and_others_refused():
    assert set(EXPORTABLE) == {c.method for c in sihd.methods.REGISTRY.values() if c.kernel is not None}

    class Fake:
        method = "butterworth"

    with pytest.raises(ValueError, match="cannot be exported"):
        generate_c(Fake())
    with pytest.raises(ValueError, match="C identifier"):
        generate_c(sihd.SIHD2(h=1e-3), prefix="1bad")


def test_write_c_no_clobber(tmp_path):
    d = sihd.SIHD1(h=1e-3)
    hp, cp = write_c(d, tmp_path / "out")
    assert os.path.basename(hp) == "sihd_sihd1.h" and os.path.exists(cp)
    with pytest.raises(OutputExistsError):
        write_c(d, tmp_path / "out")
    write_c(d, tmp_path / "out", force=True, single=True)
    assert "float" in open(cp).read()


_TOY = '''
import math


def toy_spow(e, a):
    return math.copysign(math.exp2(a * math.log2(abs(e))), e) if e != 0.0 else 0.0


def step_toy(c, s, y):
    x1, x2, w = s
    e = y - x1
    big = abs(e) > c[1] and not w > 1.0
    if big:
        nx2 = x2 + c[2] * toy_spow(e, c[3])
    elif e < 0.0:
        nx2 = max(x2 - c[2], e, -1.0)
    else:
        nx2 = min(x2 + c[2] * e, c[1])
    nx2 *= 1.0 - c[4]
    nx1 = x1 + c[0] * nx2 if big else y - c[4] * e
    return nx1, nx2, w * 0.5 + abs(e) ** c[3]


def predict_toy(c, s):
    return s[0] + c[0] * s[1], s[1], s[2]


def step_loop(c, s, y):
    x1, x2 = s
    for _ in range(3):
        x1 = x1 + c[0] * x2
    return x1, x2


def step_int_power(c, s, y):
    x1, x2 = s
    return x1 + (y - x1) ** 2, x2


N = 3


def step_global_int_power(c, s, y):
    x1, x2 = s
    return x1 + (y - x1) ** -N, x2


def step_number_and(c, s, y):
    x1, x2 = s
    g = x1 and y
    return g, x2


def consts_toy(code, p, h, c):
    n = int(p[0])
    acc = 1.0
    for q in range(4):
        if q >= n:
            c[1 + q] = 0.0
            continue
        acc = acc * h / (q + 1)
        c[1 + q] = p[1] ** ((q + 1) / 3) * acc if q % 2 == 0 else -acc
    c[0] = h
    if p[1] < 1.0 and not c[1] > 0.5:
        c[0] = math.exp(math.log(h) - abs(p[1]))


def consts_while(code, p, h, c):
    while h > 1.0:
        h = h / 2.0
    c[0] = h


def consts_int_under_test(code, p, h, c):
    k = 1
    if h > p[0]:
        k = 2
    c[0] = k * h


def consts_continue_under_test(code, p, h, c):
    for q in range(2):
        if h > 1.0:
            continue
        c[q] = h


def consts_real_index(code, p, h, c):
    c[0] = p[int(h)]


def consts_unset(code, p, h, c):
    c[0] = h


def consts_int_then_real(code, p, h, c):
    x = 2
    if h > 1.0:
        x = 0.5
    c[0] = x
    c[1] = h


def consts_one_branch(code, p, h, c):
    c[0] = h
    if h > 1.0:
        c[1] = h
'''


def _toy():
    import math

    import numba as nb

    from sihd.kernels.python import capture_source

    ns = {"math": math}
    exec(compile(_TOY, "<sihd export-c toy>", "exec"), ns)
    fns = {}
    for name in ("toy_spow", "step_toy", "predict_toy", "step_loop", "step_int_power", "step_global_int_power",
                 "step_number_and", "consts_toy", "consts_while", "consts_int_under_test",
                 "consts_continue_under_test", "consts_real_index", "consts_unset", "consts_int_then_real",
                 "consts_one_branch"):
        ns[name] = fns[name] = nb.njit(ns[name])  # the globals the steps call are the numba functions
    for name, fn in fns.items():
        capture_source(fn, _TOY)
    return fns


@needs_cc
def test_emitter_toy_with_branches_min_max_and_an_inlined_power_is_bit_exact(tmp_path):
    from sihd.kernels.c99 import KernelC, helper
    from sihd.kernels.python import python_version

    fns = _toy()
    c = [0.01, 0.3, 2.5, 0.7, 0.2]
    step = KernelC(fns["step_toy"], c, 3)
    assert step.reads({0, 1, 2}) == {0, 1, 2}
    assert step.reads({0, 1}) == {0, 1, 2}  # w decides a branch
    body, helpers = step.emit({0: "x1", 1: "x2", 2: "x3"}, False)
    assert helpers == {"min_", "max_"} and "toy_spow" not in body  # inlined
    rng = np.random.default_rng(3)
    rows = rng.standard_normal((400, 4)) * np.array([1.0, 3.0, 1.0, 1.5])
    rows[::7, 3] = rows[::7, 0]  # e = 0 exactly
    src = ("#include <math.h>\n#include <stdio.h>\ntypedef struct { double x1, x2, x3; } st;\n"
           + helper("min_", False) + helper("max_", False)
           + "static void adv(st *s, double y)\n{\n" + body + "}\n"
           + "int main(void)\n{\n    st s; double y;\n"
           + '    while (scanf("%lf %lf %lf %lf", &s.x1, &s.x2, &s.x3, &y) == 4) {\n'
           + '        adv(&s, y);\n        printf("%.17g %.17g %.17g\\n", s.x1, s.x2, s.x3);\n    }\n    return 0;\n}\n')
    (tmp_path / "toy.c").write_text(src)
    subprocess.run([CC, "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-pedantic", "-Werror",
                    "toy.c", "-lm", "-o", "toy"], cwd=tmp_path, check=True, capture_output=True)
    text = "\n".join(" ".join(f"{v:.17g}" for v in r) for r in rows)
    out = subprocess.run([str(tmp_path / "toy")], input=text, capture_output=True, text=True, check=True).stdout
    got = np.array([ln.split() for ln in out.splitlines()], dtype=np.float64)
    py = python_version(fns["step_toy"])
    want = np.array([py(tuple(c), (r[0], r[1], r[2]), r[3]) for r in rows])
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("name, message", [
    ("step_loop", "kind For"),
    ("step_int_power", "integer exponent"),
    ("step_global_int_power", "integer exponent"),
    ("step_number_and", "combines numbers with and/or"),
])
def test_emitter_refuses_naming_the_construct(name, message):
    from sihd.kernels.c99 import CannotEmit, KernelC

    with pytest.raises(CannotEmit, match=message):
        KernelC(_toy()[name], [0.1], 2)


@needs_cc
@pytest.mark.parametrize("p0", [1.0, 2.0, 4.0])
def test_consts_emitter_toy_with_loops_integer_tests_and_real_tests_is_bit_exact(tmp_path, p0):
    """Loops unrolled, integer tests and continue decided, int / int and int * real as numba computes them,
    a test of real numbers (reading a constant just set) in C: the kernel's constants bit for bit."""
    from sihd.kernels.c99 import ConstsC

    fn = _toy()["consts_toy"]
    periods = [1e-6, 0.003, 0.37, 0.9, 2.5]
    outs = []
    for p1 in (0.4, 0.97, 3.0):
        p = [p0, p1]
        cc = ConstsC(fn, 0, p, 5)
        body, written = cc.emit()
        assert written == set(range(5)) and cc.params_read == [1]  # p[0] only sets the order, now
        assert "for" not in body and "continue" not in body
        src = ("#include <math.h>\n#include <stdio.h>\n" + cc.function("f") +
               f"int main(void)\n{{\n    double p[2] = {{{p0!r}, {p1!r}}}, c[5], h;\n"
               '    while (scanf("%lf", &h) == 1) {\n        c[0] = c[1] = c[2] = c[3] = c[4] = 12345.0;\n'
               '        f(p, h, c);\n'
               '        printf("%a %a %a %a %a\\n", c[0], c[1], c[2], c[3], c[4]);\n    }\n    return 0;\n}\n')
        (tmp_path / "k.c").write_text(src)
        r = subprocess.run([CC, "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-pedantic", "-Werror",
                            "k.c", "-lm", "-o", "k"], cwd=tmp_path, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        out = subprocess.run([str(tmp_path / "k")], input="\n".join(repr(v) for v in periods),
                             capture_output=True, text=True, check=True).stdout.splitlines()
        for hk, line in zip(periods, out, strict=True):
            want = np.full(5, 12345.0)
            fn(0, np.array(p), hk, want)
            got = np.array([float.fromhex(v) for v in line.split()])
            assert got.view(np.int64).tolist() == want.view(np.int64).tolist(), (p, hk)
            outs.append(got)
    assert len(outs) == 15 and len({tuple(o) for o in outs}) == 15  # every input gave constants of its own


@pytest.mark.parametrize("name, message", [
    ("consts_while", "kind While"),
    ("consts_int_under_test", "integer or truth value .k. assigned under a test of real numbers"),
    ("consts_continue_under_test", "continue or break under a test of real numbers"),
    ("consts_real_index", "int.. of a value computed from the period"),
    ("consts_unset", r"constants \[1\] are not assigned$"),
    ("consts_int_then_real", "x assigned both an integer or truth value and a real number"),
    ("consts_one_branch", r"constants \[1\] are not assigned on every path"),
])
def test_consts_emitter_refuses_naming_the_construct(name, message):
    from sihd.kernels.c99 import CannotEmit, ConstsC

    with pytest.raises(CannotEmit, match=message):
        ConstsC(_toy()[name], 0, [0.5], 2).emit()
