"""Parameter files in TOML: what ``sihd tune`` writes and the other tools read.

Format::

    # written by sihd tune ...
    method = "sihd2"

    [params]
    h = 0.0002
    alpha = 0.76
    mu = 0.74
    lambda1 = 1000000.0
    lambda2 = 1000000.0
    theta1 = 0.98
    theta2 = 0.37

``method`` is optional (a tool then needs ``--method``); ``[params]`` holds the
keyword arguments of the method's class in the Python API (``h`` in seconds
included when known), and the stream's start when it is not the first sample
(``init = "fit"``, ``init_samples``, the length of the start-up fit, and
``init_noise``, the noise level that shrinks its derivatives, as
``sihd differentiate`` writes them when its tuning chose that start). Files are read with the standard library's
:mod:`tomllib`; :func:`dump_params` writes floats with :func:`repr`, so every
value reads back bit for bit.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from typing import Mapping

from ._validation import Choice, Range, Vector
from .base import INITS
from .errors import InputError
from .io import atomic_write_text
from .methods import REGISTRY, get_method

__all__ = ["load_params", "loads_params", "dump_params", "dumps_params", "validate_params"]

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
#: keys of [params] that set how the stream starts (keyword arguments of every method's class)
START_KEYS = ("init", "init_samples", "init_noise")


def loads_params(text: str, *, source: str = "<string>") -> tuple[str | None, dict]:
    """Parse TOML text into ``(method, params)``; see :func:`load_params`."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{source}: not valid TOML: {exc}") from None
    unknown = sorted(set(doc) - {"method", "params"})
    if unknown:
        raise InputError(f"{source}: unknown top-level key(s) {unknown}; allowed are 'method' and a [params] table")
    method = doc.get("method")
    if method is not None and not isinstance(method, str):
        raise InputError(f"{source}: method must be a string, got {method!r}")
    params = doc.get("params", {})
    if not isinstance(params, dict):
        raise InputError(f"{source}: params must be a table ([params]), got {type(params).__name__}")
    out = {}
    for k, v in params.items():
        out[k] = _value(f"{source}: [params] {k} = {v!r}", v, k)
    if method is not None:
        validate_params(method, out, source=source)
    return method, out


def _number(where: str, v):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(f"{where} is not a number")
    if not math.isfinite(v):
        raise InputError(f"{where} is not finite")
    return float(v) if isinstance(v, float) else int(v)


def _kinds(name: str) -> set:
    """The kinds of value a parameter of this name takes in some method: Range, Choice, Vector."""
    return {type(cls.param_ranges[name]) for cls in REGISTRY.values() if name in cls.param_ranges}


def _value(where: str, v, name: str):
    """A parameter value of a file: a number, a list of numbers, or a word (e.g. ``gate = "E1"``),
    each only for a parameter that takes it in some method."""
    if name == "init":
        if not isinstance(v, str) or v not in INITS:
            raise InputError(f"{where} must be one of {list(INITS)}")
        return v
    if name == "init_samples":
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise InputError(f"{where} must be an integer >= 1 (the samples of the start-up fit)")
        return v
    if name == "init_noise":
        v = _number(where, v)
        if v < 0:
            raise InputError(f"{where} must be >= 0 (the noise level of the start-up fit, unit of y)")
        return float(v)
    kinds = _kinds(name)
    if isinstance(v, str) and Choice in kinds:
        return v
    if isinstance(v, list) and Vector in kinds:
        if not v:
            raise InputError(f"{where} is an empty list")
        return [_number(where, u) for u in v]
    return _number(where, v)


def load_params(path) -> tuple[str | None, dict]:
    """Read a parameter file.

    Parameters
    ----------
    path : str or os.PathLike
        A TOML file as described in this module.

    Returns
    -------
    method : str or None
        The top-level ``method``, or None when the file has none.
    params : dict
        The ``[params]`` table (numbers only; ``h`` in seconds when present).

    Raises
    ------
    sihd.errors.InputError
        The file is missing or not valid TOML, a value is not a finite
        number, or (when ``method`` is given) a key is not a parameter of
        that method or ``method`` is unknown. Values are range-checked when
        the differentiator is built.

    Examples
    --------
    >>> import sihd.params_io as pio
    >>> pio.loads_params('method = "sihd2"\\n[params]\\nalpha = 0.75\\n')
    ('sihd2', {'alpha': 0.75})
    """
    label = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
    except FileNotFoundError:
        raise InputError(f"{label}: no such file") from None
    except OSError as exc:
        raise InputError(f"{label}: cannot read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{label}: not a UTF-8 text file") from None
    return loads_params(text, source=label)


def validate_params(method: str, params: Mapping, *, source: str = "parameters") -> None:
    """Check that every key of ``params`` is a parameter of ``method`` (or ``h``).

    Raises :class:`~sihd.errors.InputError` naming the unknown keys and the
    allowed ones, or the unknown method.
    """
    try:
        cls = get_method(method)
    except ValueError as exc:
        raise InputError(f"{source}: {exc}") from None
    allowed = {"h", *START_KEYS, *cls.param_ranges}
    unknown = sorted(set(params) - allowed)
    if unknown:
        raise InputError(
            f"{source}: unknown parameter(s) {unknown} for method {method!r}; its parameters are {sorted(allowed)}"
        )
    for k, v in params.items():  # the kind of each value (its range is checked when the method is built)
        if k in START_KEYS:
            _value(f"{source}: {k} = {v!r}", v, k)
            continue
        rng = Range() if k == "h" else cls.param_ranges[k]
        if isinstance(rng, Choice):
            if not isinstance(v, str):
                raise InputError(f"{source}: {k} = {v!r} must be {rng}")
        elif isinstance(rng, Vector):
            if isinstance(v, str) or isinstance(v, bool):
                raise InputError(f"{source}: {k} = {v!r} is not a number or a list of numbers")
        elif isinstance(v, (str, list)) or isinstance(v, bool):
            raise InputError(f"{source}: {k} = {v!r} is not a number")


def _fmt_value(v) -> str:
    if isinstance(v, str):
        if not _BARE_KEY.match(v):
            raise ValueError(f"parameter value {v!r} is not a plain word")
        return f'"{v}"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt_value(u) for u in v) + "]"
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise TypeError(f"parameter values must be numbers, words or lists of numbers, got {v!r}")
    if isinstance(v, int):
        return str(v)
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f"parameter value {v!r} is not finite")
    return repr(v)  # shortest repr round-trips exactly; TOML accepts it (e.g. 1e-06, 0.5)


def dumps_params(method: str | None, params: Mapping, *, comment: str | None = None) -> str:
    """TOML text for ``(method, params)``; floats written with ``repr``.

    ``comment`` (one or more lines) is written at the top as ``#`` comments.
    """
    lines = []
    if comment:
        lines += ["# " + ln if ln else "#" for ln in str(comment).splitlines()]
    if method is not None:
        if not isinstance(method, str) or not _BARE_KEY.match(method):
            raise ValueError(f"method={method!r} is not a valid method name")
        lines.append(f'method = "{method}"')
        lines.append("")
    lines.append("[params]")
    order = sorted(params, key=lambda k: (k != "h", 0))  # h first, then as given
    for k in order:
        if not isinstance(k, str) or not _BARE_KEY.match(k):
            raise ValueError(f"parameter name {k!r} cannot be a TOML bare key")
        lines.append(f"{k} = {_fmt_value(params[k])}")
    return "\n".join(lines) + "\n"


def dump_params(path, method: str | None, params: Mapping, *, force: bool = False,
                comment: str | None = None) -> None:
    """Write a parameter file atomically (never clobbering without ``force``)."""
    if method is not None:
        validate_params(method, params, source=os.fspath(path))
    atomic_write_text(path, dumps_params(method, params, comment=comment), force=force)
