"""The README's figure: SIHD-2 against a tuned Butterworth filter on a noisy signal, held out.

    python examples/readme_figure.py [--out docs/img/readme.png]

A position-like signal (two sines, 1.5 Hz and 4 Hz) sampled at 1 kHz with
white noise of standard deviation 0.01 (1 % of its amplitude). Both methods
are tuned by :func:`sihd.tune` with the same optimizer settings on the first
half, scored against the true derivative there (from 0.5 s on, past every
method's start-up); the figure and the printed RMS errors are those of the
second half, which the tuning did not see. The Butterworth method is
``butterworth_lowpass_difference``: a low-pass of tuned order and cutoff,
then a backward difference, the usual way to get a speed from a position.
Both run causally, one sample after the other.
"""

import argparse
import os

import numpy as np

import sihd

H = 1e-3                      # sampling period, s
N = 6000                      # 6 s of samples: 3 s to tune on, 3 s held out
NOISE = 0.01                  # standard deviation of the noise, unit of y
START = 500                   # tuning scores from 0.5 s on: the start-up transient of every method left out
METHODS = (("sihd2", "SIHD-2"), ("butterworth_lowpass_difference", "Butterworth + difference"))


def signal(n=N, h=H, seed=1):
    """Times (s), noisy samples, noise-free samples and the true derivative (unit/s)."""
    t = np.arange(n) * h
    w1, w2 = 2 * np.pi * 1.5, 2 * np.pi * 4.0
    clean = np.sin(w1 * t) + 0.3 * np.sin(w2 * t)
    dy = w1 * np.cos(w1 * t) + 0.3 * w2 * np.cos(w2 * t)
    y = clean + NOISE * np.random.default_rng(seed).standard_normal(n)
    return t, y, clean, dy


def rms(e):
    return float(np.sqrt(np.mean(np.square(e))))


def run():
    """Tune each method on the first half; its estimate on the whole record and held-out RMS error."""
    t, y, clean, dy = signal()
    half = N // 2
    out = {}
    for method, label in METHODS:
        res = sihd.tune(method, y[:half], H, reference=dy[:half], start=START)
        est = sihd.differentiate(y, H, method, **res.params)
        out[method] = dict(label=label, params=res.params, estimate=est, rms=rms(est[half:] - dy[half:]))
    return t, y, dy, out


def plot(t, y, dy, out, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    half = N // 2
    colors = {"sihd2": "tab:blue", "butterworth_lowpass_difference": "tab:orange"}
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(8.0, 5.0), sharex=True, height_ratios=(2, 1.3))
    zoom = slice(half, half + 1000)  # 1 s of the held-out half, where the curves can be told apart
    ax0.plot(t[zoom], dy[zoom], color="black", lw=2.2, label="true derivative")
    for method, r in out.items():
        ax0.plot(t[zoom], r["estimate"][zoom], color=colors[method], lw=1.0,
                 label=f"{r['label']}: RMS error {r['rms']:.2f}")
    ax0.set_ylabel("dy/dt (unit/s)")
    ax0.set_title("Derivative of a noisy signal (1 kHz, noise 1 % of the amplitude), held-out data", pad=24)
    ax0.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=3, fontsize=8.5, frameon=False)
    for method, r in out.items():
        ax1.plot(t[zoom], r["estimate"][zoom] - dy[zoom], color=colors[method], lw=0.9)
    ax1.axhline(0.0, color="black", lw=0.8)
    ax1.set_ylabel("error (unit/s)")
    ax1.set_xlabel("time (s); both tuned by sihd.tune on 0-3 s; RMS errors over 3-6 s, 3-4 s shown")
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=os.path.join("docs", "img", "readme.png"), help="PNG file to write")
    args = ap.parse_args(argv)
    t, y, dy, out = run()
    plot(t, y, dy, out, args.out)
    print(f"held-out RMS error of dy/dt (true derivative RMS {rms(dy[N // 2:]):.2f} unit/s):")
    for method, r in out.items():
        print(f"  {method}: {r['rms']:.2f} unit/s")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
