"""The send-on-delta sampler's loop.

Not a kernel of the table (:mod:`sihd.kernels.registry`): it keeps or drops
samples, it estimates nothing. :func:`sihd.signals.events.send_on_delta`
validates its input and calls it.
"""

import numba as nb


@nb.njit(cache=True, nogil=True)
def send_on_delta_mask(y, delta, keep):
    """Mark in ``keep`` (n,) bool the samples of ``y`` (n,) that send-on-delta keeps; returns their count.

    Sample 0 is kept; sample k is kept when ``|y[k] - y[j]| > delta``, ``j``
    the last sample kept before it. Finite ``y`` and ``delta >= 0`` only
    (the caller checks).
    """
    n = y.shape[0]
    if n == 0:
        return 0
    last = y[0]
    keep[0] = True
    count = 1
    for k in range(1, n):
        if abs(y[k] - last) > delta:
            keep[k] = True
            last = y[k]
            count += 1
        else:
            keep[k] = False
    return count
