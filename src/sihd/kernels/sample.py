"""The per-sample classifier shared by every loop, and the loops' status codes.

Every kernel loop treats a sample the same way: a finite sample is used, a
NaN is either an error or a missing sample (``nan_policy="predict"``), an
infinity is always an error, and a state that overflows to a non-finite value
stops the loop. The status codes below are what the loops return, with the
index of the offending sample, so that the Python objects can raise an error
that names it.
"""

import numba as nb

#: every sample used
OK = 0
#: a NaN sample while NaN samples are errors
BAD_NAN = 1
#: an infinite sample (always an error)
BAD_INF = 2
#: the state overflowed to a non-finite value
BAD_OVERFLOW = 3
#: a sampling step outside the range a method can use
BAD_STEP = 4

#: the largest double: ``abs(x) <= BIG`` is False for NaN and both infinities
BIG = 1.7976931348623157e308

#: what :func:`classify` returns besides the bad statuses
FINITE = 0
MISSING = -1


@nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def classify(y, nan_predict):
    """``FINITE`` (use the sample), ``MISSING`` (a NaN to predict over), or a bad status.

    A NaN is ``MISSING`` when ``nan_predict`` is true and ``BAD_NAN``
    otherwise; an infinity is ``BAD_INF``.
    """
    if abs(y) <= BIG:
        return FINITE
    if y != y:
        return MISSING if nan_predict else BAD_NAN
    return BAD_INF


@nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def finite(x):
    """True when ``x`` is a finite double (False for NaN and both infinities)."""
    return abs(x) <= BIG
