"""Long run: 10^9 samples streamed in blocks through SIHD-2 with the paper's
parameters (h = 2e-4: alpha 0.76, mu 0.74, theta1 0.98, theta2 0.37,
lambda1 = lambda2 = 1e6) on a noisy RC-like signal generated block by block.

    python benchmarks/speed/bench_long_run.py                 # 10^9 samples, blocks of 10^6
    python benchmarks/speed/bench_long_run.py --n 2e7         # quick

Shows that

- the estimates stay bounded: per block, the largest |x1|, |x2| and the RMS
  error of x2 against the exact derivative of the noiseless signal, first
  and last tenth of the run side by side;
- the per-block speed is constant: ns/sample of ``process()`` per block
  (median, 5 %/95 % quantiles, max), first tenth against last tenth;
- a state saved in the middle (``.state`` through JSON) and restored into a
  new object gives the identical remainder: the restored stream runs in
  lockstep with the original over the whole second half and every block is
  compared bit for bit (its time is not counted in the speed figures).

Only ``process()`` is timed; generating the signal (sine + Gaussian noise) is
timed separately.
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import json
import math
import platform
import time

import numpy as np

import sihd

R, C, OMEGA, AMPLITUDE, NOISE = 100.0, 100e-6, 64.71, 5.0, 0.05
PAPER = dict(alpha=0.76, mu=0.74, lambda1=1e6, lambda2=1e6, theta1=0.98, theta2=0.37)


class RCSource:
    """The steady-state capacitor voltage of the paper's RC circuit driven by a sine,
    plus white scope noise, produced block by block (no state but the sample index)."""

    def __init__(self, h: float, block: int, noise: float, seed: int):
        wrc = OMEGA * R * C
        self.gain = AMPLITUDE / math.hypot(1.0, wrc)
        self.phase = math.atan(wrc)
        self.h = h
        self.noise = noise
        self.rng = np.random.default_rng(seed)
        self.k = np.arange(block, dtype=np.float64)
        self.buf = np.empty(block)
        self.arg = np.empty(block)

    def block(self, k0: int, n: int):
        """Samples k0..k0+n-1 (a view into a reused buffer) and the exact derivative."""
        arg = self.arg[:n]
        np.add(self.k[:n], float(k0), out=arg)
        arg *= OMEGA * self.h
        arg -= self.phase
        y = self.buf[:n]
        self.rng.standard_normal(out=y)
        y *= self.noise
        y += self.gain * np.sin(arg)
        dy = self.gain * OMEGA * np.cos(arg)
        return y, dy


def _digest(est) -> bytes:
    hsh = hashlib.sha256()
    hsh.update(np.ascontiguousarray(est.x1).tobytes())
    hsh.update(np.ascontiguousarray(est.x2).tobytes())
    return hsh.digest()


def summary(a):
    q = np.quantile(a, [0.05, 0.5, 0.95])
    return f"median {q[1]:.3g}, 5% {q[0]:.3g}, 95% {q[2]:.3g}, max {np.max(a):.3g}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=float, default=1e9, help="samples in all (default 1e9)")
    ap.add_argument("--block", type=float, default=1e6, help="samples per block (default 1e6)")
    ap.add_argument("--h", type=float, default=2e-4, help="sampling period, s (default 2e-4)")
    ap.add_argument("--noise", type=float, default=NOISE, help=f"noise std, V (default {NOISE})")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    n, block = int(args.n), int(args.block)
    if n < 4 * block:
        raise SystemExit(f"--n must be at least 4 blocks ({4 * block})")
    nblocks = -(-n // block)
    src = RCSource(args.h, block, args.noise, args.seed)
    d = sihd.SIHD2(h=args.h, **PAPER)
    d.process(src.block(0, block)[0].copy())  # compile/warm the kernel and the allocator...
    src = RCSource(args.h, block, args.noise, args.seed)
    d.reset()  # ...and start the stream afresh
    print(f"sihd {sihd.__version__}, {platform.processor() or platform.machine()}, numpy {np.__version__}")
    print(f"SIHD-2 {PAPER}, h = {args.h:g} s; {n:.3g} samples in {nblocks} blocks of {block:.3g}; "
          f"noise {args.noise:g} V on a {AMPLITUDE:g} V, {OMEGA / 2 / math.pi:.3g} Hz RC signal")

    t_proc = np.empty(nblocks)
    t_gen = 0.0
    total = 0.0
    max_x1 = np.empty(nblocks)
    max_x2 = np.empty(nblocks)
    rms_err = np.empty(nblocks)
    mid = nblocks // 2
    digests = {}
    for b in range(nblocks):
        k0 = b * block
        m = min(block, n - k0)
        if b == mid:
            # save the differentiator's state (through JSON) and the source's position
            saved = json.dumps(d.state)
            saved_rng = copy.deepcopy(src.rng.bit_generator.state)
            print(f"state saved before block {b} (sample {k0}): {len(saved)} bytes of JSON")
        t0 = time.perf_counter()
        y, dy = src.block(k0, m)
        t1 = time.perf_counter()
        est = d.process(y)
        t2 = time.perf_counter()
        t_gen += t1 - t0
        total += t2 - t1
        t_proc[b] = (t2 - t1) / m * 1e9
        max_x1[b] = np.max(np.abs(est.x1))
        max_x2[b] = np.max(np.abs(est.x2))
        rms_err[b] = math.sqrt(float(np.mean((est.x2 - dy) ** 2)))
        if b >= mid:
            digests[b] = _digest(est)
    final = d.state["internal"]

    # the remainder again, from the saved state in a new object (not timed above)
    restored = sihd.from_state(json.loads(saved))
    src2 = RCSource(args.h, block, args.noise, args.seed)
    src2.rng.bit_generator.state = saved_rng
    t3 = time.perf_counter()
    mismatch = []
    for b in range(mid, nblocks):
        k0 = b * block
        m = min(block, n - k0)
        y, _ = src2.block(k0, m)
        if _digest(restored.process(y)) != digests[b]:
            mismatch.append(b)
    t_restored = time.perf_counter() - t3
    same = not mismatch and restored.state["internal"] == final
    tenth = max(1, nblocks // 10)
    first, last = slice(0, tenth), slice(nblocks - tenth, nblocks)
    print(f"\nprocess(): {total:.1f} s in all, {n / total / 1e6:.1f} Msample/s; signal generation {t_gen:.1f} s")
    print(f"ns/sample per block: {summary(t_proc)}")
    print(f"  first tenth: median {np.median(t_proc[first]):.3g}; last tenth: median {np.median(t_proc[last]):.3g}; "
          f"ratio last/first {np.median(t_proc[last]) / np.median(t_proc[first]):.3f}")
    print("bounded (first tenth | last tenth of the blocks):")
    print(f"  max |x1| (V):          {np.max(max_x1[first]):.4g} | {np.max(max_x1[last]):.4g}")
    print(f"  max |x2| (V/s):        {np.max(max_x2[first]):.4g} | {np.max(max_x2[last]):.4g}")
    print(f"  RMS(x2 - dv/dt) (V/s): {np.mean(rms_err[first]):.4g} | {np.mean(rms_err[last]):.4g}"
          f"   (over all blocks: min {np.min(rms_err):.4g}, max {np.max(rms_err):.4g})")
    print(f"  every estimate finite: {bool(np.all(np.isfinite(max_x1)) and np.all(np.isfinite(max_x2)))}")
    print(f"state restored into a new object: remainder ({nblocks - mid} blocks, {n - mid * block:.3g} samples) "
          f"identical bit for bit (SHA-256 of x1, x2 per block, final state): {same}"
          + (f"; first differing block {mismatch[0]}" if mismatch else "") + f" ({t_restored:.1f} s)")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
