"""SIHD-2 on a noisy sine: tuned on the signal itself, then run sample by sample and in batch.

    python examples/quickstart.py

The README's quickstart is the code between the two ``README`` marker lines
below, byte for byte (``tests/test_examples.py`` compares them). No reference
derivative is needed to tune: ``sihd.tune`` without one minimizes the
reference-free criterion of ``sihd.tuning.criteria``. The true derivative is known
here only to print the error.
"""
# README quickstart begins
import numpy as np
import sihd

h = 2e-4                                             # sampling period, s
t = np.arange(5000) * h
y = np.sin(2 * np.pi * 10.3 * t) + 0.01 * np.random.default_rng(0).standard_normal(t.size)

res = sihd.tune("sihd2", y[:2500], h)                # tuned on the first half, no reference needed
d = sihd.SIHD2(h=h, **res.params)
for yk in y[:2500]:                                  # in a control loop: one sample at a time
    x1, x2 = d.step(float(yk))                       # x2: the derivative estimate, unit/s
rest = d.process(y[2500:])                           # a logged block continues the same stream
whole = sihd.differentiate(y, h, "sihd2", **res.params)
assert np.array_equal(rest.x2, whole[2500:])        # streaming == batch, bit for bit
# README quickstart ends

dy = 2 * np.pi * 10.3 * np.cos(2 * np.pi * 10.3 * t)  # true derivative, unit/s (to score only)
rms = lambda e: float(np.sqrt(np.mean(e ** 2)))       # noqa: E731
print("tuned:", ", ".join(f"{k}={v:.4g}" for k, v in res.params.items()))
print(f"RMS error of dy/dt on the second half: {rms(rest.x2 - dy[2500:]):.2f} unit/s "
      f"(true derivative RMS {rms(dy[2500:]):.1f}; np.gradient {rms(np.gradient(y, h)[2500:] - dy[2500:]):.1f})")
paper = sihd.differentiate(y, h, "sihd2", alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)
print(f"the paper's h1 parameters (tuned for its RC circuit, not this signal): {rms(paper[2500:] - dy[2500:]):.2f}")
