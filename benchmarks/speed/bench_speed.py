"""Speed as a user meets it, each figure a ratio to a yardstick measured in the same run.

    python benchmarks/speed/bench_speed.py [--steps 200000] [--n 4000000] [--passes 5] [--no-cold]
    python benchmarks/speed/bench_speed.py --markdown docs/performance.md      # writes the docs' page too

Three parts:

1. ``step()`` of every kernel scheme against its plain-Python transcription:
   one method of a class whose constants are float attributes, the same
   branches as the kernel written out row by row (no loop, no list, for the
   3- and 4-state schemes too, as the kernel's step is), ``math.copysign(abs(e)
   ** a, e)`` for the signed power, no numpy, one channel, a float in and a
   tuple out. Each is timed over the same --steps samples of the noisy RC
   voltage (h = 2e-4 s), --passes passes of each, a pass of step() beside a
   pass of its transcription; the ratio is the median of the passes' ratios
   step() / transcription. The transcriptions are checked against step() on the first
   samples, so they compute the same estimates.
2. ``process()`` of the same schemes on --n samples (one channel) against
   ``scipy.signal.lfilter`` running a 2nd-order Butterworth filter on the same
   array (median of --passes), and the floor of SIHD-2's recursion: a loop of
   only its critical path (the error, log2, exp2, the two updates) with the
   same operations, as a ratio to the same lfilter.
3. The first call in a new process with an empty numba cache, then with the
   cache filled (a subprocess each, wall time of the whole process, imports
   included): the first ``SIHD2(...).step()``, the first ``process()`` of 1e4
   samples, and a first ``sihd differentiate`` of a 1e4-row CSV with given
   parameters; as the yardstick, a process doing ``import numpy,
   scipy.signal`` and one lfilter call, run just before each timing.

The first line printed (and of the Markdown page) names the machine (cores,
CPU model, architecture), the versions of Python, numpy, scipy, numba and
sihd, and the date.
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numba as nb
import numpy as np
import scipy
import scipy.signal as ss

import sihd
from sihd.kernels import python as kpy
from sihd.kernels.paper import implicit_root

H = 2e-4


def noisy_rc(n: int, h: float = H, seed: int = 0) -> np.ndarray:
    """A 10.3 Hz sine of 5 V through the paper's RC circuit (Section VI), 0.05 V of noise."""
    t = np.arange(n) * h
    rc, w = 0.01, 64.71
    vc = 5.0 / np.hypot(1.0, w * rc) * np.sin(w * t - np.arctan(w * rc))
    return vc + 0.05 * np.random.default_rng(seed).standard_normal(n)


# ---------------------------------------------------------------- the floor of SIHD-2's recursion
@nb.njit(error_model="numpy")
def _critical_path(y, h, th1, g2, a2, out):
    """Only the dependent chain of SIHD-2's N2-saturated branch (99 % of the samples at h1):
    no branch, no check, no store per sample. No implementation that computes these values
    in this order, with the C library's exp2 and log2, can run faster than this loop."""
    x1 = y[0]
    x2 = 0.0
    for k in range(y.shape[0]):
        e = y[k] - x1
        x2 = x2 + g2 * math.copysign(math.exp2(a2 * math.log2(abs(e))), e)
        x1 = (y[k] - th1 * e) + h * x2
    out[0] = x1
    out[1] = x2


# ---------------------------------------------------------------- transcriptions
def _spow(e: float, a: float) -> float:
    return math.copysign(abs(e) ** a, e)


class PySIHD1:
    def __init__(self, d):
        c = d.consts
        self.h, self.thr1, self.k = c["h"], c["thr1"], c["q1"]
        self.g1, self.a, self.th1 = c["hg1"], c["alpha"], c["theta1"]
        self.x1, self.x2 = None, 0.0

    def step(self, y):
        if self.x1 is None:
            self.x1 = y
            return (y, 0.0)
        x1, x2 = self.x1, self.x2
        e = y - x1
        ae = abs(e)
        if ae < self.thr1:
            x2 = x2 + self.k * math.copysign(ae ** self.a, e)
            x1 = (y - self.th1 * e) + self.h * x2
        else:
            x1 = x1 + self.h * x2 + self.g1 * math.copysign(ae ** self.a, e)
        self.x1, self.x2 = x1, x2
        return (x1, x2)


class PySIHD2:
    def __init__(self, d):
        c = d.consts
        self.h, self.thr1, self.thr2, self.k2 = c["h"], c["thr1"], c["thr2"], c["k2"]
        self.g1, self.g2, self.a1, self.a2, self.th1 = c["hg1"], c["hg2"], c["alpha"], c["alpha2m1"], c["theta1"]
        self.x1, self.x2 = None, 0.0

    def step(self, y):
        if self.x1 is None:
            self.x1 = y
            return (y, 0.0)
        x1, x2 = self.x1, self.x2
        e = y - x1
        ae = abs(e)
        if ae < self.thr1:
            if ae < self.thr2:
                x2 = x2 + self.k2 * e
            else:
                x2 = x2 + self.g2 * math.copysign(ae ** self.a2, e)
            x1 = (y - self.th1 * e) + self.h * x2
        else:
            x1 = x1 + self.h * x2 + self.g1 * math.copysign(ae ** self.a1, e)
        self.x1, self.x2 = x1, x2
        return (x1, x2)


class PyExplicit:
    def __init__(self, d):
        c = d.consts
        self.h, self.g1, self.g2, self.a1, self.a2 = c["h"], c["hg1"], c["hg2"], c["alpha"], c["alpha2m1"]
        self.x1, self.x2 = None, 0.0

    def step(self, y):
        if self.x1 is None:
            self.x1 = y
            return (y, 0.0)
        x1, x2 = self.x1, self.x2
        e = y - x1
        if self.a1 == 1.0:
            nx1 = x1 + self.h * x2 + self.g1 * e
            nx2 = x2 + self.g2 * e
        else:
            nx1 = x1 + self.h * x2 + self.g1 * math.copysign(abs(e) ** self.a1, e)
            nx2 = x2 + self.g2 * math.copysign(abs(e) ** self.a2, e)
        self.x1, self.x2 = nx1, nx2
        return (nx1, nx2)


class PyLinear:
    def __init__(self, d):
        self.h, self.k2, self.th1 = d.h, (1.0 - d.params["theta2"]) / d.h, d.params["theta1"]
        self.x1, self.x2 = None, 0.0

    def step(self, y):
        if self.x1 is None:
            self.x1 = y
            return (y, 0.0)
        e = y - self.x1
        x2 = self.x2 + self.k2 * e
        x1 = (y - self.th1 * e) + self.h * x2
        self.x1, self.x2 = x1, x2
        return (x1, x2)


class PyImplicitLevant:
    def __init__(self, d):
        c = d.consts
        self.h, self.hl1, self.hl2, self.dead = c["h"], c["hg1"], c["hg2"], c["h2g2"]
        self.x1, self.x2 = None, 0.0

    def step(self, y):
        if self.x1 is None:
            self.x1 = y
            return (y, 0.0)
        x1, x2, h = self.x1, self.x2, self.h
        b = y - x1 - h * x2
        if abs(b) <= self.dead:
            x1, x2 = y, (y - x1) / h
        else:
            sg = 1.0 if b > 0.0 else -1.0
            cc = abs(b) - self.dead
            rho = 2.0 * cc / (self.hl1 + math.sqrt(self.hl1 * self.hl1 + 4.0 * cc))
            x2 = x2 + self.hl2 * sg
            x1 = x1 + h * x2 + self.hl1 * sg * rho
        self.x1, self.x2 = x1, x2
        return (x1, x2)


class PyImplicitHomogeneous:
    """The same branches; the root of the implicit equation by the kernel's Newton
    iteration, run as the plain-Python function sihd uses for it."""

    def __init__(self, d):
        c = d.consts
        self.h, self.hl1, self.hl2, self.h2l2 = c["h"], c["hg1"], c["hg2"], c["h2g2"]
        self.a, self.a2 = c["alpha"], c["alpha2m1"]
        self.root = kpy.python_version(implicit_root)
        self.x1, self.x2 = None, 0.0

    def step(self, y):
        if self.x1 is None:
            self.x1 = y
            return (y, 0.0)
        x1, x2, h = self.x1, self.x2, self.h
        b = y - x1 - h * x2
        if b == 0.0:
            x1 = y
        else:
            sg = 1.0 if b > 0.0 else -1.0
            u = self.root(abs(b), self.hl1, self.h2l2, self.a, self.a2)
            x2 = x2 + self.hl2 * sg * u ** self.a2
            x1 = y - sg * u
        self.x1, self.x2 = x1, x2
        return (x1, x2)


class PySIHD3:
    """SIHD-3 written out: the Taylor prediction, then each row's correction (the kernel's order of rows)."""

    def __init__(self, d):
        c = d.consts
        _, self.t1, self.t2 = map(float, c["taylor"])
        self.th0, self.th1, self.th2 = map(float, c["thr"])
        self.ci0, self.ci1, self.ci2 = map(float, c["inside"])
        self.co0, self.co1, self.co2 = map(float, c["outside"])
        self.ex0, self.ex1, self.ex2 = map(float, c["exponent"])
        self.gate = c["gate"] == "E1"
        self.s0 = None

    def step(self, y):
        if self.s0 is None:
            self.s0, self.s1, self.s2 = y, 0.0, 0.0
            return (y, 0.0, 0.0)
        s0, s1, s2 = self.s0, self.s1, self.s2
        z0 = s0 + self.t1 * s1 + self.t2 * s2
        z1 = s1 + self.t1 * s2
        z2 = s2
        e = y - z0
        ae = abs(e)
        gated = self.gate and not ae < self.th0
        if ae < self.th0:
            z0 += self.ci0 * e
        elif ae > 0.0:
            z0 += self.co0 * math.copysign(ae ** self.ex0, e)
        if not gated:
            if ae < self.th1:
                z1 += self.ci1 * e
            elif ae > 0.0:
                z1 += self.co1 * math.copysign(ae ** self.ex1, e)
            if ae < self.th2:
                z2 += self.ci2 * e
            elif ae > 0.0:
                z2 += self.co2 * math.copysign(ae ** self.ex2, e)
        self.s0, self.s1, self.s2 = z0, z1, z2
        return (z0, z1, z2)


class PySIHD4:
    """SIHD-4 written out, as :class:`PySIHD3` with one more row."""

    def __init__(self, d):
        c = d.consts
        _, self.t1, self.t2, self.t3 = map(float, c["taylor"])
        self.th0, self.th1, self.th2, self.th3 = map(float, c["thr"])
        self.ci0, self.ci1, self.ci2, self.ci3 = map(float, c["inside"])
        self.co0, self.co1, self.co2, self.co3 = map(float, c["outside"])
        self.ex0, self.ex1, self.ex2, self.ex3 = map(float, c["exponent"])
        self.gate = c["gate"] == "E1"
        self.s0 = None

    def step(self, y):
        if self.s0 is None:
            self.s0, self.s1, self.s2, self.s3 = y, 0.0, 0.0, 0.0
            return (y, 0.0, 0.0, 0.0)
        s0, s1, s2, s3 = self.s0, self.s1, self.s2, self.s3
        t1, t2 = self.t1, self.t2
        z0 = s0 + t1 * s1 + t2 * s2 + self.t3 * s3
        z1 = s1 + t1 * s2 + t2 * s3
        z2 = s2 + t1 * s3
        z3 = s3
        e = y - z0
        ae = abs(e)
        gated = self.gate and not ae < self.th0
        if ae < self.th0:
            z0 += self.ci0 * e
        elif ae > 0.0:
            z0 += self.co0 * math.copysign(ae ** self.ex0, e)
        if not gated:
            if ae < self.th1:
                z1 += self.ci1 * e
            elif ae > 0.0:
                z1 += self.co1 * math.copysign(ae ** self.ex1, e)
            if ae < self.th2:
                z2 += self.ci2 * e
            elif ae > 0.0:
                z2 += self.co2 * math.copysign(ae ** self.ex2, e)
            if ae < self.th3:
                z3 += self.ci3 * e
            elif ae > 0.0:
                z3 += self.co3 * math.copysign(ae ** self.ex3, e)
        self.s0, self.s1, self.s2, self.s3 = z0, z1, z2, z3
        return (z0, z1, z2, z3)


def _sign(v):
    return math.copysign(1.0, v) if v != 0.0 else 0.0


class PyLevant3:
    """Levant's differentiator with 3 estimates written out: the Taylor prediction, the corrections, the
    corrected prediction taken back one period to the sample's time."""

    def __init__(self, d):
        c = d.consts
        _, self.t1, self.t2 = map(float, c["taylor"])
        self.g0, self.g1, self.g2 = map(float, c["gains"])
        self.e0, self.e1 = map(float, c["exponents"])
        self.b0, self.b1, self.b2 = map(float, c["back"][:3])
        self.x0 = None

    def step(self, y):
        if self.x0 is None:
            self.x0, self.x1, self.x2 = y, 0.0, 0.0
            return (y, 0.0, 0.0)
        x0, x1, x2 = self.x0, self.x1, self.x2
        z0 = x0 + self.t1 * x1 + self.t2 * x2
        z1 = x1 + self.t1 * x2
        z2 = x2
        sg = z0 - y
        asg = abs(sg)
        d0 = -self.g0 * math.copysign(asg ** self.e0, sg)
        d1 = -self.g1 * math.copysign(asg ** self.e1, sg)
        d2 = -self.g2 * _sign(sg)
        r0 = z0 + (self.b0 * d0 + self.b1 * d1 + self.b2 * d2)
        r1 = z1 + (self.b0 * d1 + self.b1 * d2)
        r2 = z2 + self.b0 * d2
        self.x0, self.x1, self.x2 = r0, r1, r2
        return (r0, r1, r2)


class PyLevantFiltering2:
    """Levant's filtering differentiator with 2 estimates and one filter state w1 written out: the
    prediction, the corrections, the estimates taken back one period to the sample's time."""

    def __init__(self, d):
        c = d.consts
        self.h = c["h"]
        _, self.t1 = map(float, c["taylor"])
        self.g0, self.g1 = map(float, c["gains"])
        (self.e0,) = map(float, c["exponents"])
        (self.gw,) = map(float, c["filter_gains"])
        (self.ew,) = map(float, c["filter_exponents"])
        self.b0, self.b1 = map(float, c["back"][:2])
        self.x0 = None

    def step(self, y):
        if self.x0 is None:
            self.x0, self.x1, self.w1 = y, 0.0, 0.0
            return (y, 0.0)
        x0, x1, w1 = self.x0, self.x1, self.w1
        z0 = x0 + self.t1 * x1
        z1 = x1
        sg = w1
        asg = abs(sg)
        d0 = -self.g0 * math.copysign(asg ** self.e0, sg)
        d1 = -self.g1 * _sign(sg)
        dw = -self.gw * math.copysign(asg ** self.ew, sg) + (z0 - y)
        r0 = z0 + (self.b0 * d0 + self.b1 * d1)
        r1 = z1 + self.b0 * d1
        self.x0, self.x1, self.w1 = r0, r1, w1 + self.h * dw
        return (r0, r1)


def cases():
    """(label, differentiator, transcription class) of every scheme timed."""
    paper = dict(alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)
    gains = dict(mu=2.0, lambda1=30.0, lambda2=300.0)
    return [
        ("SIHD-2, the paper's h1 parameters", sihd.SIHD2(h=H, **paper), PySIHD2),
        ("SIHD-2, theta1 = theta2 = 0.5", sihd.SIHD2(h=H, theta1=0.5, theta2=0.5), PySIHD2),
        ("SIHD-1, the paper's h1 parameters", sihd.SIHD1(h=H, alpha=0.64, mu=400.0, theta1=0.95), PySIHD1),
        ("ExplicitHomogeneous, alpha = 0.75", sihd.ExplicitHomogeneous(h=H, alpha=0.75, **gains), PyExplicit),
        ("ExplicitLevant", sihd.ExplicitLevant(h=H, **gains), PyExplicit),
        ("HighGain", sihd.HighGain(h=H, **gains), PyExplicit),
        ("LinearObserver", sihd.LinearObserver(h=H, theta1=0.5, theta2=0.5), PyLinear),
        ("ImplicitLevant", sihd.ImplicitLevant(h=H, **gains), PyImplicitLevant),
        ("ImplicitHomogeneous, alpha = 0.75 (a Newton solve per step)", sihd.ImplicitHomogeneous(h=H, alpha=0.75, **gains),
         PyImplicitHomogeneous),
        ("SIHD-3, lambdas = 1e2 (every row saturating)", sihd.SIHDN(h=H, n=3, lambdas=1e2), PySIHD3),
        ("SIHD-4, default parameters", sihd.SIHDN(h=H, n=4), PySIHD4),
        ("Levant, n = 3", sihd.Levant(h=H, n=3, L=50.0), PyLevant3),
        ("LevantFiltering, n = 2, nf = 1", sihd.LevantFiltering(h=H, n=2, nf=1, L=50.0), PyLevantFiltering2),
    ]


def _one_pass(step, ys):
    """Seconds per call of ``step`` over the samples ``ys``, one pass."""
    t0 = time.perf_counter()
    for v in ys:
        step(v)
    return (time.perf_counter() - t0) / len(ys)


def part_step(args, ys):
    """Rows (label, step() s per call, transcription s per call, the median of the passes' ratios)."""
    rows = []
    for label, d, py_cls in cases():
        check, ref = type(d)(**d.params), py_cls(d)
        for v in ys[:50]:  # the transcription computes what step() computes (to rounding: its powers are **)
            a, b = check.step(v), ref.step(v)
            if len(a) != len(b) or not all(math.isclose(p, q, rel_tol=1e-9, abs_tol=1e-9 * (1.0 + abs(q)))
                                            for p, q in zip(a, b)):
                raise SystemExit(f"{label}: the transcription gives {b}, step() {a}")
        fresh = [type(d)(**d.params), py_cls(d)]
        fresh[0].step(ys[0])
        fresh[1].step(ys[0])
        ts, tp = [], []
        for _ in range(args.passes):
            # the two passes of a pair run back to back: their ratio is that of the same moment of the machine
            ts.append(_one_pass(fresh[0].step, ys))
            tp.append(_one_pass(fresh[1].step, ys))
        ratio = statistics.median(a / b for a, b in zip(ts, tp))
        rows.append((label, statistics.median(ts), statistics.median(tp), ratio))
    return rows


def part_process(args):
    """Rows (label, s per sample, ratio to lfilter), the yardstick's s per sample, and the floor's row."""
    y = noisy_rc(args.n)
    b, a = ss.butter(2, 0.1)
    lf = []
    rows = []
    for label, d, _ in cases():
        d.process(y[:1000])  # compile or load from the cache
        ts, tl = [], []
        for _ in range(args.passes):
            # lfilter timed beside each pass: the ratio is that of the same moment of the machine
            t0 = time.perf_counter()
            ss.lfilter(b, a, y)
            tl.append(time.perf_counter() - t0)
            d.reset()
            t0 = time.perf_counter()
            d.process(y)
            ts.append(time.perf_counter() - t0)
        lf.extend(tl)
        rows.append((label, statistics.median(ts) / args.n, statistics.median(ts) / statistics.median(tl)))
    # the floor: SIHD-2's critical path alone, at the paper's h1 parameters
    c = sihd.SIHD2(h=H, alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37).consts
    res = np.empty(2)
    chain = (c["h"], c["theta1"], c["hg2"], c["alpha2m1"], res)
    _critical_path(y[:10], *chain)
    tf, tl = [], []
    for _ in range(args.passes):
        t0 = time.perf_counter()
        ss.lfilter(b, a, y)
        tl.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        _critical_path(y, *chain)
        tf.append(time.perf_counter() - t0)
    lf.extend(tl)
    floor = (FLOOR_LABEL, statistics.median(tf) / args.n, statistics.median(tf) / statistics.median(tl))
    return rows, statistics.median(lf) / args.n, floor


FLOOR_LABEL = "floor: SIHD-2's saturated recursion alone (h1)"
YARDSTICK_COLD = "import numpy, scipy.signal; one lfilter call"

_COLD = {
    YARDSTICK_COLD:
        "import numpy as np, scipy.signal as ss\nss.lfilter([1.0], [1.0, -0.5], np.ones(10))\n",
    "first SIHD2(...).step()":
        "import sihd\nd = sihd.SIHD2(h=2e-4, alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)\n"
        "d.step(0.1)\nd.step(0.2)\n",
    "first process() of 10^4 samples":
        "import numpy as np, sihd\nd = sihd.SIHD2(h=2e-4, alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)\n"
        "d.process(np.sin(np.arange(10000) * 2e-4))\n",
}


def _timed(cmd, env):
    t0 = time.perf_counter()
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{r.stderr}")
    return dt


def part_cold(args):
    """Rows (label, s with an empty numba cache, s with the cache filled, and the yardstick's s
    timed just before each); the yardstick's own row first, its times the medians of all its runs."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        y = noisy_rc(10_000)
        csv = os.path.join(tmp, "small.csv")
        out = os.path.join(tmp, "out.csv")
        np.savetxt(csv, np.column_stack([np.arange(y.size) * H, y]), delimiter=",", header="t,y", comments="")
        runs = [(label, [sys.executable, "-c", code]) for label, code in _COLD.items()]
        runs.append(("first `sihd differentiate` of a 10^4-row CSV",
                     [sys.executable, "-m", "sihd.cli", "differentiate", csv, "--column", "y", "--time-column", "t",
                      "--method", "sihd2", "--param", "alpha=0.76", "--param", "mu=0.74", "--param", "theta1=0.98",
                      "--param", "theta2=0.37", "-o", out, "--quiet"]))
        runs.append(("first no-parameter `sihd differentiate` of a 10^4-row CSV (tuned on the data)",
                     [sys.executable, "-m", "sihd.cli", "differentiate", csv, "--column", "y", "--time-column", "t",
                      "-o", out, "--force", "--quiet"]))  # --force: it writes a parameter file beside the output
        (_, yard_cmd), runs = runs[0], runs[1:]
        yard = [[], []]
        for label, cmd in runs:
            env = dict(os.environ, NUMBA_CACHE_DIR=tempfile.mkdtemp(dir=tmp))
            times, base = [], []
            for k in range(2):  # empty cache, then the cache the first run filled
                # the yardstick just before: the ratio is that of the same moment of the machine
                base.append(_timed(yard_cmd, env))
                yard[k].append(base[-1])
                if os.path.exists(out):
                    os.remove(out)
                times.append(_timed(cmd, env))
            rows.append((label, times[0], times[1], base[0], base[1]))
    m0, m1 = statistics.median(yard[0]), statistics.median(yard[1])
    return [(YARDSTICK_COLD, m0, m1, m0, m1)] + rows


# ---------------------------------------------------------------- reports
def machine_line():
    """One line: the machine (cores, CPU model, architecture), the versions, the date (UTC)."""
    model = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    date = datetime.datetime.now(datetime.timezone.utc).date().isoformat()
    return (f"{os.cpu_count()} cores, {model}, {platform.machine()}; Python {platform.python_version()}, "
            f"numpy {np.__version__}, scipy {scipy.__version__}, numba {nb.__version__}, sihd {sihd.__version__}; "
            f"{date}")


def print_report(args, step_rows, process, cold_rows):
    print(machine_line())
    if step_rows is not None:
        print(f"\n1. step(): median of {args.passes} passes over {args.steps} samples, one call per sample")
        print(f"{'scheme':60s} {'step() us':>10s} {'Python us':>10s} {'ratio':>7s}")
        for label, t_sihd, t_py, r in step_rows:
            print(f"{label:60s} {t_sihd * 1e6:10.3f} {t_py * 1e6:10.3f} {r:7.2f}")
    if process is not None:
        rows, lf, floor = process
        print(f"\n2. process() on {args.n} samples, one channel, median of {args.passes} passes")
        print(f"{'scheme':60s} {'ns/sample':>10s} {'x lfilter':>10s}")
        print(f"{'lfilter, 2nd-order Butterworth (yardstick)':60s} {lf * 1e9:10.2f} {1.0:10.2f}")
        for label, s, r in rows + [floor]:
            print(f"{label:60s} {s * 1e9:10.2f} {r:10.2f}")
    if cold_rows is not None:
        print("\n3. first use in a new process, wall time of the whole process")
        for label, cold, warm, y0, y1 in cold_rows:
            print(f"{label:60s} empty cache {cold:6.2f} s ({cold / y0:4.2f}x), "
                  f"filled {warm:6.2f} s ({warm / y1:4.2f}x)")


def markdown(args, step_rows, process, cold_rows) -> str:
    """The page docs/performance.md: the machine line, then one table per part, each yardstick described."""
    cmd = "python benchmarks/speed/bench_speed.py --markdown docs/performance.md"
    defaults = dict(steps=200_000, n=4_000_000, passes=5)
    extra = [f"--{k} {getattr(args, k)}" for k, v in defaults.items() if getattr(args, k) != v]
    extra += ["--no-cold"] if args.no_cold else []
    cmd = " ".join([cmd, *extra])
    out = ["# Performance", "",
           f"Measured on {machine_line()}.", "",
           "Absolute times move by a factor of 1.5 or more between machines and between runs on a shared one, "
           "so every figure below is also given as a ratio to a yardstick timed in the same run, on the same "
           f"machine, beside the figure it divides. This page is written by `{cmd}`, which prints the same "
           "tables; the ratios measured on your machine are the ones to trust for it.", ""]
    if step_rows is not None:
        ratios = [r for *_, r in step_rows]
        out += ["## `step()`: one sample per call", "",
                f"Medians over {args.passes} passes of {args.steps} calls, one sample per call, a float in "
                "and a tuple out (the ratio: the median over the passes of `step()`'s time over the "
                "yardstick's, the two timed back to back), on the same samples of a noisy RC voltage (h = 2e-4 s, the paper's "
                "Section VI signal). The yardstick of each row is a plain-Python transcription of the same "
                "step: a class whose constants are float attributes, with the kernel's branches written out "
                "row by row (no loop and no list, for the wide-state schemes too) and the signed power "
                "`math.copysign(abs(e) ** a, e)`; the script checks on the first samples that it computes "
                "the same estimates. `step()` runs the kernel's own step source, specialized to the object "
                "(constants and state bound, the signed power inlined), as one Python call: bit for bit "
                "what `process()` computes.", "",
                "| scheme | `step()` µs | transcription µs | ratio |", "|---|---:|---:|---:|"]
        out += [f"| {label} | {t_sihd * 1e6:.2f} | {t_py * 1e6:.2f} | {r:.2f} |" for label, t_sihd, t_py, r in step_rows]
        out += ["", f"`step()` takes {min(ratios):.2f} to {max(ratios):.2f} times as long as the "
                "transcription. Beyond the transcription's arithmetic it checks that the sample and the results "
                "are finite (a non-finite one goes through `process()`, which applies the object's `nan_policy`) "
                "and keeps the state that `state` reads and `process()` continues from. Where one sample per "
                "Python call is too slow, `process()` takes blocks, and `sihd export-c` writes the step in C99 "
                "([tools.md](tools.md)).", ""]
    if process is not None:
        rows, lf, floor = process
        out += ["## `process()`: a block of samples", "",
                f"{args.n} samples of the same signal, one channel, median of {args.passes} passes. The "
                "yardstick is `scipy.signal.lfilter` running a 2nd-order Butterworth low-pass "
                "(`scipy.signal.butter(2, 0.1)`) over the same array, timed beside each pass: the usual "
                "compiled causal filter of scientific Python, a linear recursion with no branch and no power.", "",
                "| scheme | ns per sample | ratio to `lfilter` |", "|---|---:|---:|",
                f"| `lfilter`, 2nd-order Butterworth (yardstick) | {lf * 1e9:.1f} | 1 |"]
        out += [f"| {label} | {s * 1e9:.1f} | {r:.2f} |" for label, s, r in rows]
        out += [f"| {floor[0]} | {floor[1] * 1e9:.1f} | {floor[2]:.2f} |", "",
                "The last row is a loop of only the dependent chain of SIHD-2's saturated branch (the error, a "
                "`log2`, an `exp2`, two multiply-adds; no branch, no check, no store per sample): a scheme "
                "whose projector saturates evaluates `|e|^a` on the recursion's critical path, and no "
                "implementation computing it with the C library's `exp2` and `log2` runs faster than this "
                "loop. In the linear regime (every projector inside its domain; `LinearObserver` is SIHD-2 "
                "always there) no power is evaluated.", ""]
    if cold_rows is not None:
        out += ["## First use", "",
                "Each call in a new Python process with an empty numba cache, then again with the cache that "
                "run filled; the wall time of the whole process, imports included. The yardstick is a process "
                "importing numpy and scipy.signal and making one `lfilter` call, run just before each timing; "
                "each ratio is to that run, and its first row gives the medians of its runs.", "",
                "| first call | empty cache, s | ratio | cache filled, s | ratio |", "|---|---:|---:|---:|---:|"]
        out += [f"| {label} | {cold:.2f} | {cold / y0:.2f} | {warm:.2f} | {warm / y1:.2f} |"
                for label, cold, warm, y0, y1 in cold_rows]
        out += ["", "A stream of `step()` calls compiles no loop. The first `process()` of a scheme compiles "
                "its loop once per machine (kept in numba's cache); while it compiles, the command line prints "
                "one line on stderr and the library logs it at INFO level (logger `sihd.kernels`). Without "
                "parameters, `sihd differentiate` tunes SIHD-2, SIHD-3 and SIHD-4 on the data and keeps the "
                "best ([tools.md](tools.md)): the first time, it compiles the running and the scoring loops of "
                "all three, which is most of its first call; the tuning itself is the time of the call with "
                "the cache filled.", ""]
    out += ["## Other speed measurements", "",
            "Each of these scripts prints its own figures, as ratios to a yardstick of the same run "
            "where there is one (every script takes `--help`):", "",
            "- `python benchmarks/speed/bench_core.py`: `process()` of the kernel schemes over 10^7 samples, "
            "and 8 channels against one;",
            "- `python benchmarks/speed/bench_orders.py`: SIHD-3 and SIHD-4 against `lfilter` of an IIR filter "
            "of the same order;",
            "- `python benchmarks/speed/bench_power_latency.py`: the latency and accuracy of the signed power;",
            "- `python benchmarks/speed/bench_csv_io.py`: `sihd differentiate` of a large CSV against pyarrow "
            "reading and writing it;",
            "- `python benchmarks/speed/bench_one_core.py`: samples per second of one core "
            "([dask.md](dask.md));",
            "- `python benchmarks/speed/bench_long_run.py`: 10^9 samples streamed in blocks "
            "([robustness.md](robustness.md));",
            "- `python benchmarks/speed/bench_export_c.py`: the C99 export's time per step "
            "([tools.md](tools.md)).", ""]
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=200_000, help="samples of the step() part (default 200000)")
    ap.add_argument("--n", type=int, default=4_000_000, help="samples of the process() part (default 4000000)")
    ap.add_argument("--passes", type=int, default=5, help="passes of each timing, the median reported (default 5)")
    ap.add_argument("--no-cold", action="store_true", help="skip the first-use part")
    ap.add_argument("--markdown", metavar="FILE", help="also write the tables as a Markdown page to FILE "
                    "(docs/performance.md is written this way)")
    args = ap.parse_args(argv)
    for name in ("steps", "n", "passes"):
        if getattr(args, name) < 1:
            ap.error(f"--{name} must be an integer >= 1, got {getattr(args, name)}")
    ys = [float(v) for v in noisy_rc(args.steps)]
    step_rows = part_step(args, ys)
    process = part_process(args)
    cold_rows = None if args.no_cold else part_cold(args)
    print_report(args, step_rows, process, cold_rows)
    if args.markdown:
        text = markdown(args, step_rows, process, cold_rows)
        tmp = args.markdown + ".tmp"
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, args.markdown)
        print(f"\nwrote {args.markdown}")


if __name__ == "__main__":
    main()
