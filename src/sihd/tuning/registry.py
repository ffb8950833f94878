"""The search space of each method, by name, derived from the method classes.

Every class of :data:`sihd.METHODS` declares its default search space
(``search_space``; the paper's space for the SIHD schemes) and, where the
benchmark searches differently, ``bench_space``. This module looks them up by
method name (:data:`SPACES`, :func:`space_of`), holds the spaces a user
registers in their place (``SPACES[method] = space``), and applies what a run
adds: fixed values and bounds that depend on the sampling period
(:func:`get_space`).
"""

from __future__ import annotations

from collections.abc import Mapping, MutableMapping

import numpy as np

from .._validation import POSITIVE, Range, check_param, check_real
from ..methods import REGISTRY, RegistryView
from ..space import CUTOFF_MAX, SearchSpace

__all__ = ["SPACES", "KERNEL_CODES", "get_space", "space_of", "check_fixed", "check_admissible"]

#: spaces registered with ``SPACES[method] = space``, in place of the class's
_OVERRIDES: dict[str, SearchSpace] = {}


class _Spaces(MutableMapping):
    """method name -> default search space: the class's, unless one was registered."""

    def _all(self) -> dict[str, SearchSpace]:
        out = {m: cls.search_space for m, cls in REGISTRY.items() if cls.search_space is not None}
        out.update(_OVERRIDES)
        return out

    def __getitem__(self, method):
        return self._all()[method]

    def __setitem__(self, method, space):
        """Register (or replace) the default search space of ``method``."""
        if not isinstance(method, str) or method == "":
            raise TypeError(f"method must be a non-empty string, got {method!r} ({type(method).__name__})")
        if not isinstance(space, SearchSpace):
            raise TypeError(f"space must be a SearchSpace, got {type(space).__name__}")
        _OVERRIDES[method] = space

    def __delitem__(self, method):
        del _OVERRIDES[method]

    def __iter__(self):
        return iter(self._all())

    def __len__(self):
        return len(self._all())

    def __repr__(self):
        return f"SPACES({sorted(self._all())})"


#: method name -> default search space; ``SPACES[method] = space`` registers one in place of the class's
SPACES = _Spaces()
#: method name -> (kernel record, fixed parameters) of every method with a kernel, the trackers included
#: (which of them are scored through the kernel's population loop is each class's ``tune_by_kernel``)
KERNEL_CODES = RegistryView(lambda cls: (cls.kernel, dict(cls.fixed)), keep=lambda cls: cls.kernel is not None)


def space_of(method: str, purpose: str = "tune") -> SearchSpace:
    """The space ``method`` is searched in: ``purpose`` "tune" (the default
    space, :data:`SPACES`) or "bench" (the class's ``bench_space``, else the
    default one)."""
    if purpose not in ("tune", "bench"):
        raise ValueError(f"purpose={purpose!r} is not allowed: purpose must be 'tune' or 'bench'")
    if purpose == "bench" and method not in _OVERRIDES:
        cls = REGISTRY.get(method) if isinstance(method, str) else None
        if cls is not None and cls.bench_space is not None:
            return cls.bench_space
    if not isinstance(method, str) or method not in SPACES:
        raise ValueError(
            f"no search space registered for method={method!r}; pass space= or register one with "
            f"sihd.tuning.SPACES[name] = space (registered: {sorted(SPACES)})"
        )
    return SPACES[method]


def get_space(method: str, space: SearchSpace | None = None, fixed: dict | None = None,
              h: float | None = None, purpose: str = "tune") -> SearchSpace:
    """The search space to use: ``space`` or the method's, with ``fixed`` applied.

    Parameters
    ----------
    method : str
        The method searched.
    space : SearchSpace, optional
        Default: the method's (:func:`space_of` with ``purpose``).
    fixed : dict, optional
        Parameters to hold fixed (removed from the search). When ``method``
        is a name of :data:`sihd.METHODS` every key must be one of its
        parameters (``param_ranges``) and every value inside that
        parameter's range, with the messages of the method's constructor;
        otherwise every key must be searched or fixed by ``space``, and every
        value finite. A string, a bool or any other non-real value raises
        TypeError.
    h : float, optional
        Sampling period (s), > 0. The bounds of the class's own space are
        then scaled to it: a parameter of ``search_period_exponents`` (k) is
        searched over its declared bounds times ``h**k`` (the declared
        bounds hold at h = 1 s: a cutoff in cycles per sample, a Kalman jerk
        density q with ``q*h**5``, a gain in units of 1/h). A ``cutoff``
        searched in Hz is also kept below ``CUTOFF_MAX/h`` (the Nyquist
        frequency is ``0.5/h``). Without ``h`` the declared bounds are returned.
    purpose : {"tune", "bench"}
        Which of the method's spaces is the default.

    Returns
    -------
    SearchSpace

    Raises
    ------
    TypeError, ValueError
        As described above; the message names the argument, its value and
        what is allowed.
    """
    own = space is None and isinstance(method, str) and method not in _OVERRIDES
    if space is None:
        space = space_of(method, purpose)
    elif not isinstance(space, SearchSpace):
        raise TypeError(f"space must be a SearchSpace, got {space!r} ({type(space).__name__})")
    if h is not None:
        h = check_real("h", h, POSITIVE)
    if fixed is not None:
        fixed = check_fixed(method, fixed, space)
    if fixed:
        space = space.with_fixed(**fixed)
    cls = REGISTRY.get(method) if isinstance(method, str) else None
    if cls is not None:
        # a searched coordinate standing for a parameter held fixed (Levant's L_root for L) is searched no more
        gone = {name for name, param in cls.search_stands_for.items() if param in space.fixed and name in space.names}
        if gone:
            space = SearchSpace(tuple(p for p in space.params if p.name not in gone), space.fixed)
    exps = getattr(cls, "search_period_exponents", {}) if own and cls is not None else {}
    if h is not None and exps:
        scaled = {p.name: (p.lo * h ** exps[p.name], p.hi * h ** exps[p.name])
                  for p in space.params if p.name in exps and not p.integer}
        if scaled:
            space = space.with_bounds(**scaled)
    if h is not None and "cutoff" in space.names:
        p = space.params[space.names.index("cutoff")]
        hi = min(p.hi, CUTOFF_MAX / h)
        space = space.with_bounds(cutoff=(min(p.lo, hi / 100.0), hi))
    return space


def check_fixed(method, fixed, space: SearchSpace) -> dict:
    """Validate the ``fixed=`` argument against ``method``'s parameters (see :func:`get_space`)."""
    if not isinstance(fixed, Mapping):
        raise TypeError(f"fixed must be a dict of parameter values, got {fixed!r} ({type(fixed).__name__})")
    cls = REGISTRY.get(method) if isinstance(method, str) else None
    if cls is not None:
        ranges = dict(cls.param_ranges)
        whose = f"method={method!r}"
    else:
        ranges = {n: Range() for n in (*space.names, *space.fixed)}
        whose = "this search space"
    unknown = [k for k in fixed if not isinstance(k, str) or k not in ranges]
    if unknown:
        raise ValueError(f"fixed={dict(fixed)!r} names unknown parameter(s) {unknown}: "
                         f"the parameters of {whose} are {sorted(ranges)}")
    return {k: check_param(k, v, ranges[k]) for k, v in fixed.items()}


def check_admissible(cls, method: str, h: float, space: SearchSpace) -> None:
    """Check that ``space`` only holds parameters of ``cls`` with admissible values.

    Every searched name and fixed name must be one of ``cls.param_ranges``;
    every fixed value and both (natural) bounds of every searched parameter
    must lie in its range (so that every candidate does); and the
    constructor must accept at least one of the middle of the search box and
    its two extreme corners (it also checks relations between parameters,
    e.g. a cutoff below the Nyquist frequency or polyorder < window).
    """
    ranges = {**cls.param_ranges, **cls.search_ranges}
    allowed = sorted(ranges)
    bad = [n for n in space.names if n not in ranges]
    if bad:
        raise ValueError(f"searched parameter(s) {bad} are not parameters of method={method!r}: "
                         f"its parameters are {allowed}")
    bad = [n for n in space.fixed if n not in ranges]
    if bad:
        raise ValueError(f"fixed parameter(s) {bad} are not parameters of method={method!r}: "
                         f"its parameters are {allowed}")
    for k, v in space.fixed.items():
        check_param(k, v, ranges[k])
    for p in space.params:
        for which, v in zip(("lo", "hi"), p.natural_bounds):
            if not ranges[p.name].contains(v):
                raise ValueError(f"search bound {which} of {p.name!r} = {v!r} is out of range: "
                                 f"{p.name} must be {ranges[p.name]}")
    lo = np.array([b[0] for b in space.internal_bounds()])
    hi = np.array([b[1] for b in space.internal_bounds()])
    first = None
    for u in ((lo + hi) / 2.0, lo, hi):
        try:
            cls(h=h, **cls.from_search(space.as_dict(space.to_natural(u))))
            return
        except (ValueError, TypeError, OverflowError, ZeroDivisionError, FloatingPointError) as exc:
            first = first or exc
    raise ValueError(
        f"method={method!r} rejects the parameters of this search at the middle and at both ends of the "
        f"search bounds (fixed: {space.fixed}, searched: {list(space.names)}): {first}"
    ) from None


