"""The one rule for every JSON file sihd writes: strict JSON, non-finite numbers as ``null``."""

from __future__ import annotations

import json
import math
from typing import Mapping

import numpy as np

from ._atomic import atomic_write_text

__all__ = ["json_ready", "json_text", "write_json"]

def json_ready(obj):
    """A copy of ``obj`` that :mod:`json` writes as strict JSON.

    The one rule for every JSON file sihd writes: a non-finite float (NaN,
    +-inf) becomes ``null``; NumPy scalars become Python numbers (and
    ``numpy.bool_`` a Python bool); NumPy arrays become ``null`` (results
    keep their arrays for the figures, the JSON files do not); tuples become
    lists. Mappings and sequences are copied recursively; anything else is
    left for :func:`json.dumps` to accept or refuse.
    """
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.ndarray):
        return None
    if isinstance(obj, Mapping):
        return {k: json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    return obj


def json_text(obj, *, indent: int | None = 1) -> str:
    """``obj`` as strict JSON text (:func:`json_ready`, ``allow_nan=False``), newline-terminated."""
    return json.dumps(json_ready(obj), indent=indent, allow_nan=False) + "\n"


def write_json(path, obj, *, indent: int | None = 1, force: bool = False) -> None:
    """Write ``obj`` to ``path`` as strict JSON (:func:`json_text`), atomically (:func:`atomic_open`)."""
    atomic_write_text(path, json_text(obj, indent=indent), force=force)
