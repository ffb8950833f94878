"""Streaming and batch use of SIHD-2 on a noisy sine (the README's example)."""
import numpy as np

import sihd

h = 2e-4                                              # sampling period, s
t = np.arange(5000) * h
y = np.sin(2 * np.pi * 10.3 * t) + 0.01 * np.random.default_rng(0).standard_normal(t.size)

d = sihd.SIHD2(h=h, alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)   # the paper's h1 tuning
for yk in y[:2500]:                                    # in a control loop: one sample at a time
    x1, x2 = d.step(float(yk))                         # x2: the derivative estimate, unit/s
rest = d.process(y[2500:])                             # a logged block continues the same stream
batch = sihd.differentiate(y, h, "sihd2", alpha=0.76, mu=0.74, theta1=0.98, theta2=0.37)
assert np.array_equal(rest.x2, batch[2500:])          # streaming == batch, bit for bit
print("last estimate of dy/dt:", batch[-1], "unit/s")
