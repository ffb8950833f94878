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


def _driver(prefixes, starts):
    """A program that runs each export twice over the samples of stdin: from ``init`` and from
    ``init_at(starts[p])``, printing x1 and the returned x2 of both."""
    inc = "".join(f'#include "{p}.h"\n' for p in prefixes)
    decl = "".join(f"    {p}_state s_{p}, t_{p};\n" for p in prefixes)
    init = "".join(f"    {p}_init(&s_{p});\n    {p}_init_at(&t_{p}, {', '.join(f'(REAL){v!r}' for v in starts[p])});\n"
                   for p in prefixes)
    step = "".join(
        f'        {{ REAL r = {p}_step(&s_{p}, (REAL)y); printf(" %.17g %.17g", (double)s_{p}.x1, (double)r); }}\n'
        f'        {{ REAL r = {p}_step(&t_{p}, (REAL)y); printf(" %.17g %.17g", (double)t_{p}.x1, (double)r); }}\n'
        for p in prefixes)
    return ("#include <stdio.h>\n" + inc + "int main(void)\n{\n    double y;\n" + decl + init
            + '    while (scanf("%lf", &y) == 1) {\n' + step + '        printf("\\n");\n    }\n    return 0;\n}\n')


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
'''


def _toy():
    import math

    import numba as nb

    from sihd.kernels.python import capture_source

    ns = {"math": math}
    exec(compile(_TOY, "<sihd export-c toy>", "exec"), ns)
    fns = {}
    for name in ("toy_spow", "step_toy", "predict_toy", "step_loop", "step_int_power", "step_global_int_power",
                 "step_number_and"):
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
