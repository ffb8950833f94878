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

# non-chaotic parameters that track the RC signal at h = 2e-3 (docs/core.md, the reading of the paper)
CASES = {
    "sihd2": dict(alpha=0.7313687916835097, mu=0.194039864653789, theta1=0.8058775968877021, theta2=0.712094784692223),
    "sihd1": dict(alpha=0.8, mu=0.3, theta1=0.8),
    "explicit_homogeneous": dict(alpha=0.7, mu=1.0, lambda1=100.0, lambda2=2e4),
    "explicit_levant": dict(mu=1.0, lambda1=50.0, lambda2=5e4),
    "high_gain": dict(mu=1.0, lambda1=200.0, lambda2=1e4),
    "implicit_levant": dict(mu=0.3),
    "implicit_homogeneous": dict(alpha=0.75, mu=0.3),
    "linear_observer": dict(theta1=0.8, theta2=0.6),
    "sihdn": dict(n=5, alpha=0.9, mu=3.0, poles=0.6),
    "sihd3": dict(alpha=0.85, mu=1.0, poles=0.5),
    "sihd4": dict(alpha=0.9, mu=1.0, lambdas=1e2, poles=[0.5, 0.4, 0.3, 0.2]),
    "sihd5": dict(mu=2.0, poles=0.3),
    "sihd6": dict(mu=2.0, poles=0.3),
    "sihd7": dict(mu=2.0, poles=0.3),
    "sihd8": dict(mu=2.0, poles=0.3),
    "levant": dict(n=3, L=2e4),
    "levant_filtering": dict(n=3, nf=2, L=2e4),
    # theta1 near 1 at alpha near 1: threshold thr1 ~ 1e60, beyond float's range (HUGE_VALF in float)
    "sihd2_wide": dict(alpha=0.95, mu=0.36, theta1=0.986, theta2=0.3),
    # alpha near 1/2: the implicit root underflows and x2's term comes from the equation
    "implicit_homogeneous_tiny_root": dict(alpha=0.505, mu=0.3),
}


def _method(case):
    return case.split("_wide")[0].split("_tiny_root")[0]

def _driver(prefixes):
    inc = "".join(f'#include "{p}.h"\n' for p in prefixes)
    decl = "".join(f"    {p}_state s_{p};\n" for p in prefixes)
    init = "".join(f"    {p}_init(&s_{p});\n" for p in prefixes)
    step = "".join(
        f'        {{ REAL r = {p}_step(&s_{p}, (REAL)y); printf(" %.17g %.17g", (double)s_{p}.x1, (double)r); }}\n'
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
    for m in methods:
        diff = sihd.make(_method(m), h, nan_policy="predict", **CASES[m])
        header, source = generate_c(diff, prefix=f"g_{m}", single=single)
        (d / f"g_{m}.h").write_text(header)
        (d / f"g_{m}.c").write_text(source)
        srcs.append(f"g_{m}.c")
    (d / "drv.c").write_text(_driver([f"g_{m}" for m in methods]))
    exe = str(d / "drv")
    cmd = [CC, "-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror",
           f"-DREAL={'float' if single else 'double'}", "drv.c", *srcs, "-lm", "-o", exe]
    r = subprocess.run(cmd, cwd=d, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    text = "\n".join("nan" if np.isnan(v) else f"{v:.17g}" for v in y)
    out = subprocess.run([exe], input=text, capture_output=True, text=True, check=True).stdout
    a = np.array([ln.split() for ln in out.splitlines()], dtype=np.float64)
    res = {m: a[:, 2 * i: 2 * i + 2] for i, m in enumerate(methods)}
    _COMPILED[single] = (h, y, res)
    return _COMPILED[single]


def _python(method, h, params, y):
    d = sihd.make(method, h, nan_policy="predict", **params)
    x1 = np.empty_like(y)
    x2 = np.empty_like(y)
    for k, v in enumerate(y):  # step() one sample at a time, as the C code is called
        x1[k], x2[k], *_ = d.step(float(v))
    return d, x1, x2


@needs_cc
@pytest.mark.parametrize("method", sorted(CASES))
@pytest.mark.parametrize("single", [False, True], ids=["double", "float"])
def test_c_matches_python_step(tmp_path_factory, method, single):
    h, y, res = _run_all_c(tmp_path_factory, single)
    d, x1, x2 = _python(_method(method), h, CASES[method], y)
    c = res[method]
    assert c.shape == (y.size, 2) and np.all(np.isfinite(c))
    py = np.column_stack([x1, x2])
    if not single:
        # the same IEEE double operations in the same order, and the same libm (pow, exp2, log2) as
        # Python's float arithmetic; printed with 17 digits and read back exactly: bit for bit
        # (the sign of zero included)
        assert c.view(np.int64).tolist() == py.view(np.int64).tolist()
    else:
        # float arithmetic against the double step: each operation rounds to 2**-24 relative, and
        # the recursion carries these roundings on (and the Taylor prediction of the SIHD-n orders
        # sums terms much larger than their sum), so the difference is not a few ulps of the data.
        # Bound: |c - x| <= K eps_f (max|x| + |x|) with K = 84 (1e-5 relative), a measured figure:
        # the worst ratio over these records is 79 eps_f (SIHD-7's x2, poles 0.3: the longest
        # prediction sum), every other case is below 19 eps_f
        eps_f = float(np.finfo(np.float32).eps)
        for q in range(2):
            bound = 84 * eps_f * (np.max(np.abs(py[:, q])) + np.abs(py[:, q]))
            assert np.all(np.abs(c[:, q] - py[:, q]) <= bound), (q, np.max(np.abs(c[:, q] - py[:, q]) / bound))
    if method == "sihd2":  # a meaningful estimate, not just agreement
        from sihd.signals.rc import rc_experiment

        ref = rc_experiment(h, duration=0.6, seed=11).reference_true
        # an accuracy figure, not a rounding bound: these tuned parameters' RMS error on this record
        # is 7.9% of the derivative's RMS (double and float alike); 15% says the estimate tracks
        assert np.sqrt(np.mean((c[150:, 1] - ref[150:]) ** 2)) < 0.15 * np.sqrt(np.mean(ref**2))


def test_float_threshold_beyond_range_is_infinite():
    d = sihd.make("sihd2", 2e-3, **CASES["sihd2_wide"])
    assert d.consts["thr1"] > 3.5e38
    assert "#define THR1 HUGE_VALF" in generate_c(d, single=True)[1]
    assert f"#define THR1 {d.consts['thr1']:.17g}" in generate_c(d, single=False)[1]


def test_constants_17_digits_and_no_pow_when_unsaturated():
    d = sihd.SIHD2(h=2e-4, **CASES["sihd2"])
    header, source = generate_c(d)
    thr1 = float(re.search(r"#define THR1 (\S+)", source).group(1))
    thr2 = float(re.search(r"#define THR2 (\S+)", source).group(1))
    assert thr1 == d.consts["thr1"] and thr2 == d.consts["thr2"]  # printed with 17 digits: exact
    branch = source[source.index("if (ae < THR2)"): source.index("} else {", source.index("if (ae < THR2)"))]
    code = re.sub(r"/\*.*?\*/", "", branch)
    assert "pow" not in code and "k2" not in code
    assert f"{d.consts['k2']:.17g}" in branch
    assert "sihd_sihd2_step" in header and "typedef struct" in header


def test_every_kernel_scheme_is_exportable_and_others_refused():
    assert set(EXPORTABLE) == {c.method for c in sihd.methods.REGISTRY.values() if c.kernel is not None}
    assert set(EXPORTABLE) <= {_method(c) for c in CASES}  # every exported method is compiled and compared below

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
