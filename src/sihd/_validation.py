"""Input checks shared by every differentiator, with messages that name the
parameter, its value and the allowed range."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Range:
    """An allowed interval for a real parameter (a class's ``param_ranges``).

    Parameters
    ----------
    lo, hi : float
        The ends, in the parameter's unit; either may be infinite.
    lo_closed, hi_closed : bool
        Whether the end point itself is allowed (an infinite end never is).
    integer : bool
        Whole numbers only.

    Examples
    --------
    >>> from sihd.space import Range
    >>> r = Range(0.0, 1.0, lo_closed=False)
    >>> str(r), r.contains(0.0), r.contains(1.0)
    ('in (0, 1]', False, True)
    """

    lo: float = -math.inf
    hi: float = math.inf
    lo_closed: bool = True
    hi_closed: bool = True
    integer: bool = False

    def __str__(self) -> str:
        left = "[" if self.lo_closed and math.isfinite(self.lo) else "("
        right = "]" if self.hi_closed and math.isfinite(self.hi) else ")"
        lo = "-inf" if self.lo == -math.inf else f"{self.lo:g}"
        hi = "inf" if self.hi == math.inf else f"{self.hi:g}"
        kind = "an integer in " if self.integer else "in "  # read after "must be"
        return f"{kind}{left}{lo}, {hi}{right}"

    def contains(self, v: float) -> bool:
        """Whether the finite number ``v`` lies in the interval."""
        if not math.isfinite(v):
            return False
        if self.integer and v != int(v):
            return False
        above = v >= self.lo if self.lo_closed else v > self.lo
        below = v <= self.hi if self.hi_closed else v < self.hi
        return above and below


POSITIVE = Range(0.0, math.inf, lo_closed=False)
THETA = Range(0.0, 1.0, hi_closed=False)


def _show(value) -> str:
    """``repr(value)`` for a message, short for an integer too long to print."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        bits = abs(int(value)).bit_length()
        if bits > 1024:  # beyond any float64; Python refuses str() of the largest ones
            return f"<an integer of about {int(bits * math.log10(2.0)) + 1} digits>"
    return repr(value)


def check_real(name: str, value, allowed: Range) -> float:
    """Return ``value`` as a float if it is a real number inside ``allowed``.

    For an integer range (``allowed.integer``) the value must be an integer
    (a Python or numpy integer): a float, even a whole one, is refused, so
    that ``2.9`` is never truncated and ``2.0`` is written ``2``. It is then
    returned as an int.

    Raises
    ------
    TypeError
        If ``value`` is not a real number (bool included), or not an integer
        for an integer range.
    ValueError
        If it is not finite or lies outside ``allowed``; the message names the
        parameter, the value and the range.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "fiu":
            value = value.item()
        else:
            raise TypeError(f"{name} must be a real number, got {value!r} ({type(value).__name__})")
    if allowed.integer:
        if not isinstance(value, numbers.Integral):
            raise TypeError(f"{name}={_show(value)} ({type(value).__name__}) is not an integer: "
                            f"{name} must be {allowed}")
        v = int(value)
        try:
            inside = allowed.contains(float(v))
        except OverflowError:  # beyond the doubles, so beyond any range
            inside = False
        if not inside:
            raise ValueError(f"{name}={_show(value)} is out of range: {name} must be {allowed}")
        return v
    try:
        v = float(value)
    except OverflowError:  # an int (or Fraction) beyond the doubles
        raise ValueError(f"{name}={_show(value)} is out of range: {name} must be {allowed}") from None
    if not allowed.contains(v):
        raise ValueError(f"{name}={_show(value)} is out of range: {name} must be {allowed}")
    return v


def check_int(name: str, value, lo: int, hi: float = math.inf, note: str = "") -> int:
    """Return ``value`` as an int if it is an integer in ``[lo, hi]``.

    Only a Python int or a numpy integer is an integer here: a bool, a float
    (even a whole one) or a string raises TypeError, so that ``2.9`` is never
    truncated to 2. The messages name the argument, its value and the range
    (``note`` is appended to the range, e.g. to say where ``hi`` comes from).
    """
    allowed = f"an integer in [{lo}, {'inf)' if hi == math.inf else f'{hi}]'}{note}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}={value!r} ({type(value).__name__}) is not an integer: {name} must be {allowed}")
    v = int(value)
    if not lo <= v <= hi:
        raise ValueError(f"{name}={_show(value)} is out of range: {name} must be {allowed}")
    return v


def check_param(name: str, value, allowed):
    """Check one parameter of a method against its declared range.

    ``allowed`` is a :class:`Range` (a real or integer number, see
    :func:`check_real`) or any object with a ``check(name, value)`` method
    that returns the value to keep (e.g. :class:`Choice`).
    """
    if isinstance(allowed, Range):
        return check_real(name, value, allowed)
    return allowed.check(name, value)


@dataclass(frozen=True)
class Vector:
    """A parameter that takes a few real numbers, each inside ``elem`` (a scalar may stand for all)."""

    elem: Range = Range()

    def __str__(self) -> str:
        return f"a list of numbers {self.elem}"

    def check(self, name: str, value):
        """``value`` as a tuple of floats (a scalar as a 1-tuple); the messages name the entry at fault."""
        if isinstance(value, (str, bytes)):
            raise TypeError(f"{name} must be a number or a list of numbers, got {value!r}")
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if isinstance(value, (bool, np.bool_)) or isinstance(value, numbers.Real):
            return (check_real(name, value, self.elem),)
        try:
            items = list(value)
        except TypeError:
            raise TypeError(f"{name} must be a number or a list of numbers, got {value!r}") from None
        if not items:
            raise ValueError(f"{name} is empty: give at least one number")
        return tuple(check_real(f"{name}[{i}]", v, self.elem) for i, v in enumerate(items))


@dataclass(frozen=True)
class Choice:
    """A parameter that takes one of a few strings."""

    choices: tuple

    def __str__(self) -> str:
        return "one of " + ", ".join(repr(c) for c in self.choices)

    def check(self, name: str, value):
        return check_choice(name, value, self.choices)


def _real_array(x, name: str, what: str, unit: str, masked: str) -> np.ndarray:
    """``x`` as a numpy array of real numbers (bool excluded), not yet converted; else TypeError.

    The messages say that ``name`` must be an array of ``what`` (``unit``
    after it in the message on the dtype) and, for a masked array with masked
    entries, ``masked``.
    """
    if isinstance(x, (str, bytes)):
        raise TypeError(f"{name} must be an array of {what}, got {type(x).__name__}")
    if isinstance(x, np.ma.MaskedArray) and np.ma.getmaskarray(x).any():
        raise TypeError(f"{name} is a masked array with {masked}")
    try:
        a = np.asarray(x)
    except Exception as exc:  # ragged lists and the like
        raise TypeError(f"{name} must be an array of {what}: {exc}") from None
    if a.dtype.kind == "b" or a.dtype.kind not in "fiu":
        raise TypeError(f"{name} must hold {what}{unit}, got dtype {a.dtype}")
    return a


def as_signal(y, name: str = "y") -> tuple[np.ndarray, bool]:
    """Return ``y`` as a float64 (n, m) array and whether it was 1-D.

    Accepts any real array-like of shape (n,) or (n, m) with n >= 1, m >= 1.
    Values are not checked for finiteness here (the kernels do it per sample
    so that ``nan_policy`` applies).
    """
    a = _real_array(y, name, "real numbers", "", f"masked samples: pass {name}.filled(np.nan) with "
                    "nan_policy='predict' to treat them as missing")
    if a.ndim not in (1, 2):
        raise ValueError(f"{name} must have shape (n,) or (n, m), got shape {a.shape}")
    if a.shape[0] == 0 or (a.ndim == 2 and a.shape[1] == 0):
        raise ValueError(f"{name} is empty (shape {a.shape}): need at least one sample")
    one_d = a.ndim == 1
    a2 = np.ascontiguousarray(a.reshape(a.shape[0], -1), dtype=np.float64)
    return a2, one_d


def as_times(t, n: int, name: str = "t") -> np.ndarray:
    """Return timestamps as a float64 (n,) array, finite and strictly increasing."""
    raw = _real_array(t, name, "real timestamps", " in seconds", "masked timestamps: give every timestamp")
    a = raw.astype(np.float64)
    if a.ndim != 1 or a.shape[0] != n:
        raise ValueError(f"{name} must have shape ({n},) like the samples, got shape {a.shape}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ValueError(f"{name}[{bad[0]}]={float(a[bad[0]])!r} is not finite")
    with np.errstate(over="ignore"):  # a step beyond the doubles is reported below, not warned about
        d = np.diff(a)
    bad = np.flatnonzero(np.isinf(d))
    if bad.size:
        k = bad[0] + 1
        raise ValueError(f"{name}[{k}] - {name}[{k - 1}] = {float(a[k])!r} - {float(a[k - 1])!r} overflows "
                         "float64: a sampling step must be a finite number of seconds")
    bad = np.flatnonzero(~(d > 0))
    if bad.size:
        k = bad[0] + 1
        raise ValueError(
            f"{name} must be strictly increasing: {name}[{k}]={float(a[k])!r} <= {name}[{k - 1}]={float(a[k - 1])!r}"
        )
    return np.ascontiguousarray(a)


def as_real_values(name: str, value) -> np.ndarray:
    """``value`` (a real scalar or 1-D array-like) as a finite float64 array.

    Raises TypeError for str, bool, complex or other non-real values and
    ValueError for non-finite ones or more than one dimension; the message
    names ``name`` and the value.
    """
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be a real number or a 1-D array of them, got {value!r} (str)")
    if isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_)):
        try:
            value = float(value)
        except OverflowError:
            raise ValueError(f"{name}={_show(value)} is beyond the float64 range") from None
    try:
        raw = np.asarray(value)
    except Exception as exc:
        raise TypeError(f"{name} must be a real number or a 1-D array of them: {exc}") from None
    if raw.dtype.kind == "b" or raw.dtype.kind not in "fiu":
        raise TypeError(f"{name} must be a real number or a 1-D array of them, got {value!r} (dtype {raw.dtype})")
    a = raw.astype(np.float64)
    if a.ndim > 1 or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite scalar or a 1-D array, got {value!r}")
    return a


def check_choice(name: str, value, choices) -> str:
    """Return ``value`` if it is one of ``choices`` (strings)."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name}={value!r} is not allowed: {name} must be one of {sorted(choices)}")
    return value
