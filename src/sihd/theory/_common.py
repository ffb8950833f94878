"""Ranges and constants shared by the parts of :mod:`sihd.theory`."""

import numpy as np

from .._validation import Range

_EPS = np.finfo(np.float64).eps
_REAL = Range()
_COUNT = Range(1, 10**9, integer=True)
