"""Speed as a user meets it, each figure a ratio to a yardstick measured in the same run.

    python benchmarks/speed/bench_speed.py [--steps 200000] [--n 4000000] [--passes 5] [--no-cold]

Three parts:

1. ``step()`` of every kernel scheme against its plain-Python transcription:
   one method of a class whose constants are float attributes, the same
   branches as the kernel, ``math.copysign(abs(e) ** a, e)`` for the signed
   power, no numpy, one channel, a float in and a tuple out. Each is timed
   over the same --steps samples of the noisy RC voltage (h = 2e-4 s), the
   median of --passes passes; the ratio is step() / transcription. The
   transcriptions are checked against step() on the first samples, so they
   compute the same estimates.
2. ``process()`` of the same schemes on --n samples (one channel) against
   ``scipy.signal.lfilter`` running a 2nd-order Butterworth filter on the same
   array (median of --passes), and the floor of SIHD-2's recursion: a loop of
   only its critical path (the error, log2, exp2, the two updates) with the
   same operations, as a ratio to the same lfilter.
3. The first call in a new process with an empty numba cache (a subprocess
   each, wall time of the whole process, imports included): the first
   ``SIHD2(...).step()``, the first ``process()`` of 1e4 samples, and a first
   ``sihd differentiate`` of a 1e4-row CSV with given parameters; beside
   them, as the yardstick, the same process doing ``import numpy, scipy.signal``
   and one lfilter call.

Targets (printed with each figure): step() within 1.5x of its
transcription; SIHD-2 with the paper's h1 parameters within 4x of lfilter;
each first call under 3 s.
"""

from __future__ import annotations

import argparse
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


class PySIHDN:
    """SIHD-n with lists: the Taylor prediction, then the rows' corrections."""

    def __init__(self, d):
        c = d.consts
        self.n = c["n"]
        self.gate = c["gate"] == "E1"
        self.thr, self.cin, self.cout, self.ex, self.tay = (list(map(float, c[k])) for k in
                                                            ("thr", "inside", "outside", "exponent", "taylor"))
        self.x = None

    def step(self, y):
        n, tay = self.n, self.tay
        if self.x is None:
            self.x = [y] + [0.0] * (n - 1)
            return tuple(self.x)
        x = self.x
        z = []
        for i in range(n):
            v = x[i]
            for j in range(i + 1, n):
                v += tay[j - i] * x[j]
            z.append(v)
        e = y - z[0]
        ae = abs(e)
        gated = self.gate and not ae < self.thr[0]
        for q in range(n):
            if q >= 1 and gated:
                break
            if ae < self.thr[q]:
                z[q] += self.cin[q] * e
            elif ae > 0.0:
                z[q] += self.cout[q] * math.copysign(ae ** self.ex[q], e)
        self.x = z
        return tuple(z)


class PyLevant:
    """Levant's differentiator (and its filtering form): the corrections, then the Taylor shift."""

    def __init__(self, d):
        c = d.consts
        self.h = c["h"]
        self.tay = list(map(float, c["taylor"]))
        self.g, self.ex = list(map(float, c["gains"])), list(map(float, c["exponents"]))
        self.gw, self.ew = list(map(float, c["filter_gains"])), list(map(float, c["filter_exponents"]))
        self.nd = len(self.g) - 1
        self.nf = len(self.gw)
        self.k = d.n_estimates
        self.z = None

    def step(self, y):
        nd, nf, h = self.nd, self.nf, self.h
        if self.z is None:
            self.z = [y] + [0.0] * nd
            self.w = [0.0] * nf
            return tuple(self.z)
        z, w = self.z, self.w
        sg = z[0] - y if nf == 0 else w[0]
        d = [-self.g[i] * math.copysign(abs(sg) ** self.ex[i], sg) for i in range(nd)]
        d.append(-self.g[nd] * (math.copysign(1.0, sg) if sg != 0.0 else 0.0))
        dw = []
        for j in range(nf):
            nxt = w[j + 1] if j + 1 < nf else z[0] - y
            dw.append(-self.gw[j] * math.copysign(abs(sg) ** self.ew[j], sg) + nxt)
        nz = []
        for i in range(nd + 1):
            v = z[i]
            for j in range(1, nd - i + 1):
                v += self.tay[j] * z[i + j]
            nz.append(v + h * d[i])
        self.z = nz
        self.w = [w[j] + h * dw[j] for j in range(nf)]
        return tuple(nz[: self.k])


def cases():
    """(label, differentiator, transcription class, is the paper's SIHD-2 at h1)."""
    paper = dict(alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)
    return [
        ("SIHD2, paper h1", sihd.SIHD2(h=H, **paper), PySIHD2, True),
        ("SIHD2, theta = 0.5", sihd.SIHD2(h=H, theta1=0.5, theta2=0.5), PySIHD2, False),
        ("SIHD1, paper h1", sihd.SIHD1(h=H, alpha=0.64, mu=400.0, theta1=0.95), PySIHD1, False),
        ("ExplicitHomogeneous a=0.75", sihd.ExplicitHomogeneous(h=H, alpha=0.75, mu=2.0, lambda1=30.0,
                                                                 lambda2=300.0), PyExplicit, False),
        ("ExplicitLevant", sihd.ExplicitLevant(h=H, mu=2.0, lambda1=30.0, lambda2=300.0), PyExplicit, False),
        ("HighGain", sihd.HighGain(h=H, mu=2.0, lambda1=30.0, lambda2=300.0), PyExplicit, False),
        ("LinearObserver", sihd.LinearObserver(h=H, theta1=0.5, theta2=0.5), PyLinear, False),
        ("ImplicitLevant", sihd.ImplicitLevant(h=H, mu=2.0, lambda1=30.0, lambda2=300.0), PyImplicitLevant, False),
        ("ImplicitHomogeneous a=0.75", sihd.ImplicitHomogeneous(h=H, alpha=0.75, mu=2.0, lambda1=30.0,
                                                                 lambda2=300.0), PyImplicitHomogeneous, False),
        ("SIHD-3, lambdas=1e2 (saturating)", sihd.SIHDN(h=H, n=3, lambdas=1e2), PySIHDN, False),
        ("SIHD-4 (defaults)", sihd.SIHDN(h=H, n=4), PySIHDN, False),
        ("Levant n=3", sihd.Levant(h=H, n=3, L=50.0), PyLevant, False),
        ("LevantFiltering n=2, nf=1", sihd.LevantFiltering(h=H, n=2, nf=1, L=50.0), PyLevant, False),
    ]


def _per_call(step, ys, passes):
    times = []
    for _ in range(passes):
        t0 = time.perf_counter()
        for v in ys:
            step(v)
        times.append(time.perf_counter() - t0)
    return statistics.median(times) / len(ys)


def part_step(args, ys):
    print(f"\n1. step(): median of {args.passes} passes over {len(ys)} samples, one call per sample "
          "(target: within 1.5x of the plain-Python transcription)")
    print(f"{'scheme':36s} {'step() us':>10s} {'Python us':>10s} {'ratio':>7s}")
    worst = 0.0
    for label, d, py_cls, _ in cases():
        check, ref = type(d)(**d.params), py_cls(d)
        for v in ys[:50]:  # the transcription computes what step() computes
            a, b = check.step(v), ref.step(v)
            for p, q in zip(a, b):
                if not math.isclose(p, q, rel_tol=1e-9, abs_tol=1e-9 * (1.0 + abs(q))):
                    raise SystemExit(f"{label}: the transcription gives {b}, step() {a}")
        fresh = [type(d)(**d.params), py_cls(d)]
        fresh[0].step(ys[0])
        fresh[1].step(ys[0])
        t_sihd = _per_call(fresh[0].step, ys, args.passes)
        t_py = _per_call(fresh[1].step, ys, args.passes)
        r = t_sihd / t_py
        worst = max(worst, r)
        print(f"{label:36s} {t_sihd * 1e6:10.3f} {t_py * 1e6:10.3f} {r:7.2f}")
    print(f"largest ratio {worst:.2f} (target 1.5: {'met' if worst <= 1.5 else 'NOT met'})")


def part_process(args):
    y = noisy_rc(args.n)
    b, a = ss.butter(2, 0.1)
    lf = []
    print(f"\n2. process() on {args.n} samples, one channel, median of {args.passes} passes "
          "(target: SIHD-2 with the paper's h1 parameters within 4x of lfilter)")
    print(f"{'scheme':36s} {'ns/sample':>10s} {'x lfilter':>10s}")
    out = []
    for label, d, _, is_paper in cases():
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
        r = statistics.median(ts) / statistics.median(tl)
        lf.extend(tl)
        out.append((label, statistics.median(ts) / args.n * 1e9, r, is_paper))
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
    print(f"{'lfilter, 2nd-order Butterworth':36s} {statistics.median(lf) / args.n * 1e9:10.2f} {1.0:10.2f}")
    for label, ns, r, is_paper in out:
        mark = f"  (target 4: {'met' if r <= 4 else 'NOT met'})" if is_paper else ""
        print(f"{label:36s} {ns:10.2f} {r:10.2f}{mark}")
    rf = statistics.median(tf) / statistics.median(tl)
    print(f"{'floor: SIHD2 h1 critical path only':36s} {statistics.median(tf) / args.n * 1e9:10.2f} {rf:10.2f}"
          "  (e, log2, exp2, two multiply-adds per sample)")


_COLD = {
    "import numpy, scipy.signal; one lfilter (yardstick)":
        "import numpy as np, scipy.signal as ss\nss.lfilter([1.0], [1.0, -0.5], np.ones(10))\n",
    "first SIHD2(...).step()":
        "import sihd\nd = sihd.SIHD2(h=2e-4, alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)\n"
        "d.step(0.1)\nd.step(0.2)\n",
    "first process() of 1e4 samples":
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
    print("\n3. first use in a new process with an empty numba cache, wall time of the process "
          "(target: each under 3 s)")
    with tempfile.TemporaryDirectory() as tmp:
        y = noisy_rc(10_000)
        csv = os.path.join(tmp, "small.csv")
        np.savetxt(csv, np.column_stack([np.arange(y.size) * H, y]), delimiter=",", header="t,y", comments="")
        runs = [(label, [sys.executable, "-c", code]) for label, code in _COLD.items()]
        runs.append(("first sihd differentiate of a 1e4-row CSV",
                     [sys.executable, "-m", "sihd.cli", "differentiate", csv, "--column", "y", "--time-column", "t",
                      "--method", "sihd2", "--param", "alpha=0.76", "--param", "mu=0.74", "--param", "theta1=0.98",
                      "--param", "theta2=0.37", "-o", os.path.join(tmp, "out.csv"), "--quiet"]))
        for label, cmd in runs:
            cache = tempfile.mkdtemp(dir=tmp)
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            if os.path.exists(os.path.join(tmp, "out.csv")):
                os.remove(os.path.join(tmp, "out.csv"))
            cold = _timed(cmd, env)
            if os.path.exists(os.path.join(tmp, "out.csv")):
                os.remove(os.path.join(tmp, "out.csv"))
            warm = _timed(cmd, env)
            target = "" if "yardstick" in label else f"  (target 3 s: {'met' if cold < 3.0 else 'NOT met'})"
            print(f"{label:52s} cold {cold:6.2f} s, warm {warm:6.2f} s{target}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--n", type=int, default=4_000_000)
    ap.add_argument("--passes", type=int, default=5)
    ap.add_argument("--no-cold", action="store_true", help="skip the first-call part")
    args = ap.parse_args(argv)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f}; Python {platform.python_version()}, numpy {np.__version__}, "
          f"scipy {scipy.__version__}, sihd {sihd.__version__}")
    ys = [float(v) for v in noisy_rc(args.steps)]
    part_step(args, ys)
    part_process(args)
    if not args.no_cold:
        part_cold(args)


if __name__ == "__main__":
    main()
