"""Time per step of the C code written by ``sihd export-c`` on this machine.

    python benchmarks/speed/bench_export_c.py [--n N] [--repeat R]

For every exportable method, the generated double and float code is compiled
with ``cc -O2`` together with a driver that runs the step function over the
paper's RC record (h = 2e-4 s, simulated scope, repeated to N samples) and
reports the best of R runs in nanoseconds per step (clock_gettime, monotonic
clock). A second table times ``PREFIX_step_at(s, y, t)`` of the export with
timestamps (``--timestamps``) on the same samples, at times whose differences
are exact (``k * 2**-12`` s: the constants of the period are kept), at
``k * h`` (whose differences vary in their last bits, so that most steps
recompute the constants of their period, as Python does), and at jittered
times (periods drawn uniformly in h*[0.9, 1.1], seed 0), each as a ratio to
the regular ``PREFIX_step`` of the same method measured in the same run. The Python costs are printed for comparison: ``step()`` per call over
20,000 samples (the record repeated; best of R passes; on one channel ``step()``
runs the kernel's step function as plain Python), and ``process()`` per sample on
the record repeated to 10^6 samples (best of R). Nothing is asserted: these are
measurements; docs/tools.md quotes them.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

import sihd
from sihd.export_c import generate_c

CASES = {
    # (label: method[/note]) -> parameters; the first two are SIHD-2 in its two regimes
    "sihd2/linear": dict(alpha=0.75, mu=1e4, theta1=0.9, theta2=0.9),  # both projectors unsaturated: no pow
    "sihd2": dict(alpha=0.94, mu=0.36, theta1=0.986, theta2=0.15),  # tuned on RC h=2e-4: N2 saturated
    "sihd1": dict(alpha=0.94, mu=0.36, theta1=0.986),
    "explicit_homogeneous": dict(alpha=0.7, mu=1.0, lambda1=100.0, lambda2=2e4),
    "explicit_levant": dict(mu=1.0, lambda1=50.0, lambda2=5e4),
    "high_gain": dict(mu=1.0, lambda1=200.0, lambda2=1e4),
    "implicit_levant": dict(mu=0.3),
    "implicit_homogeneous": dict(alpha=0.75, mu=0.3),
    "linear_observer": dict(theta1=0.9, theta2=0.9),  # sihd2/linear's thetas: the same estimates
}

DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "gen.h"
int main(int argc, char **argv)
{
    long n = atol(argv[1]), m, k, r, reps = atol(argv[2]);
    FILE *f = fopen(argv[3], "rb");
    double *buf, best = 1e300, sink = 0;
    REAL *y;
    if (!f) return 1;
    buf = malloc(sizeof(double) * n);
    y = malloc(sizeof(REAL) * n);
    m = (long)fread(buf, sizeof(double), n, f);
    fclose(f);
    for (k = 0; k < n; ++k) y[k] = (REAL)buf[k % m];
    for (r = 0; r < reps; ++r) {
        struct timespec t0, t1;
        gen_state s;
        double dt;
        gen_init(&s);
        clock_gettime(CLOCK_MONOTONIC, &t0);
        for (k = 0; k < n; ++k) sink += gen_step(&s, y[k]);
        clock_gettime(CLOCK_MONOTONIC, &t1);
        dt = (t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec);
        if (dt < best) best = dt;
    }
    printf("%.3f %g\n", best / n, sink);
    return 0;
}
"""

#: the methods timed with timestamps: SIHD-2 (whose state is moved when the period changes), SIHD-n, Levant's
TIMED = {
    "sihd2": CASES["sihd2"],
    "sihd3": dict(),
    "sihd4": dict(),
    "levant": dict(),
    "linear_observer": CASES["linear_observer"],
}

def _edited(text: str, *edits) -> str:
    """``text`` with each ``(old, new)`` replaced, every ``old`` present exactly once."""
    for old, rep in edits:
        assert text.count(old) == 1, old
        text = text.replace(old, rep)
    return text


#: the driver of step_at: the times read from a second file, each sample stepped at its time
DRIVER_AT = _edited(
    DRIVER,
    ("double *buf, best", "double *buf, *tt, best"),
    ("    buf = malloc(sizeof(double) * n);\n", "    buf = malloc(sizeof(double) * n);\n    tt = malloc(sizeof(double) * n);\n"),
    ("    m = (long)fread(buf, sizeof(double), n, f);\n",
     "    m = (long)fread(buf, sizeof(double), n, f);\n    f = freopen(argv[4], \"rb\", f);\n"
     "    if (!f || (long)fread(tt, sizeof(double), n, f) != n) return 1;\n"),
    ("sink += gen_step(&s, y[k]);", "sink += gen_step_at(&s, y[k], tt[k]);"))


def _compile_and_time(cc, tmp, d, a, data, driver, timestamps, times=None):
    """ns per step of the export of ``d`` (double) run by ``driver`` over the samples (and times) files."""
    hdr, src = generate_c(d, prefix="gen", timestamps=timestamps)
    for name, text in (("gen.h", hdr), ("gen.c", src), ("drv.c", driver)):
        with open(os.path.join(tmp, name), "w") as fh:
            fh.write(text)
    exe = os.path.join(tmp, "drv")
    subprocess.run([cc, "-std=c99", "-O2", "-DREAL=double", "drv.c", "gen.c", "-lm", "-o", exe], cwd=tmp, check=True)
    args = [exe, str(a.n), str(a.repeat), data] + ([times] if times else [])
    return float(subprocess.run(args, capture_output=True, text=True, check=True).stdout.split()[0])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2_000_000, help="steps per run")
    ap.add_argument("--repeat", type=int, default=5, help="runs (best is reported)")
    a = ap.parse_args(argv)
    cc = shutil.which("cc")
    if cc is None:
        print("no C compiler 'cc' found", file=sys.stderr)
        return 1
    from sihd.signals.rc import rc_experiment

    h = 2e-4
    y = rc_experiment(h, seed=0).v_c
    ver = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cpu(s); {ver}; cc -O2; "
          f"{a.n} steps, best of {a.repeat}; RC record h = {h:g} s")
    print("| method | C double (ns/step) | C float (ns/step) | Python step() (us/step) | Python process() (ns/sample) |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "y.bin")
        y.astype(np.float64).tofile(data)
        with open(os.path.join(tmp, "drv.c"), "w") as fh:
            fh.write(DRIVER)
        for label, params in CASES.items():
            method = label.split("/")[0]
            d = sihd.make(method, h, **params)
            row = []
            for single in (False, True):
                hdr, src = generate_c(d, prefix="gen", single=single)
                with open(os.path.join(tmp, "gen.h"), "w") as fh:
                    fh.write(hdr)
                with open(os.path.join(tmp, "gen.c"), "w") as fh:
                    fh.write(src)
                exe = os.path.join(tmp, "drv")
                subprocess.run([cc, "-std=c99", "-O2", f"-DREAL={'float' if single else 'double'}", "drv.c",
                                "gen.c", "-lm", "-o", exe], cwd=tmp, check=True)
                out = subprocess.run([exe, str(a.n), str(a.repeat), data], capture_output=True, text=True,
                                     check=True).stdout.split()
                row.append(float(out[0]))
            d.reset()
            d.step(float(y[0]))  # the first sample (block path), then the start of the one-sample path
            d.step(float(y[1]))
            yy = [float(v) for v in np.resize(y, 20000)]  # the record repeated to 20,000 samples
            t_step = math.inf
            for _ in range(a.repeat):
                t0 = time.perf_counter()
                for v in yy:
                    d.step(v)
                t_step = min(t_step, (time.perf_counter() - t0) / len(yy) * 1e6)
            yb = np.resize(y, 1_000_000)  # long enough that the call's own overhead is negligible
            d.reset()
            d.process(yb[:100])
            t_proc = math.inf
            for _ in range(a.repeat):
                d.reset()
                t0 = time.perf_counter()
                d.process(yb)
                t_proc = min(t_proc, time.perf_counter() - t0)
            t_proc = t_proc / yb.size * 1e9
            print(f"| {label} | {row[0]:.2f} | {row[1]:.2f} | {t_step:.2f} | {t_proc:.1f} |")
        print()
        print("| method (double) | step (ns/step) | step_at, t = k 2^-12 (ns/step, x step) "
              "| step_at, t = k h | step_at, jittered |")
        print("|---|---|---|---|---|")
        streams = {"exact": np.arange(a.n) * 2.0 ** -12, "kh": np.arange(a.n) * h,
                   "jittered": np.cumsum(h * np.random.default_rng(0).uniform(0.9, 1.1, a.n))}
        paths = {}
        for name, t in streams.items():
            paths[name] = os.path.join(tmp, f"t_{name}.bin")
            t.astype(np.float64).tofile(paths[name])
        for method, params in TIMED.items():
            d = sihd.make(method, h, **params)
            base = _compile_and_time(cc, tmp, d, a, data, DRIVER, False)
            cells = [_compile_and_time(cc, tmp, d, a, data, DRIVER_AT, True, paths[name]) for name in streams]
            print(f"| {method} | {base:.2f} | " + " | ".join(f"{v:.2f} ({v / base:.2f}x)" for v in cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
