"""The kernels by name: for each scheme, its step, prediction and constants, registered once.

A scheme run by the generic loops of :mod:`sihd.kernels.loops` is a
:class:`Kernel` record given to :func:`register`, in the module that defines
its functions. The record says:

- ``step(c, s, y) -> s``: one step with a new finite sample ``y``;
- ``predict(c, s) -> s``: one step over a missing sample
  (``nan_policy="predict"``);
- ``consts(code, p, h, c)``: fill the constants ``c`` of the sampling period
  ``h`` (s) from the parameter vector ``p`` (``code`` is the kernel's code,
  assigned in registration order: a consts function shared by several kernels
  may read it, none of the package's does);
- ``width``: the number of values of the state, a tuple carried in registers,
  ``nout`` the number of estimates (the first ``nout`` values), and ``nconst``
  the number of constants (the steps read them as a tuple);
- ``prior``: whether the state after a step predicts the next sample over one
  period (see :func:`sihd.kernels.loops.make_kernels`), and then ``move(c, s, dh)``:
  that prediction moved to the horizon of a period longer by ``dh`` (s), with
  ``c`` the constants of the new period;
- ``label``: how compile notices name the kernel.

:func:`register` fills in the rest: ``code``, the integer the loops are
compiled for; ``source``, the source of the step (and of the kernel functions
it calls) captured as the record is registered
(:func:`sihd.kernels.python.capture_source`), the text the one-sample path of
``step()`` and the C export (:mod:`sihd.kernels.c99`) are made from; and
``key``, a hash of the sources of the four functions and of the layout,
which the names of the kernel's cached loops carry, so that two kernels never
share a loop in numba's disk cache, whatever order they were registered in.

The step contract (checked by :func:`register`; docs/core.md):

- ``step``, ``predict`` (and ``move``) are ``numba.njit`` functions with
  ``inline="always"`` defined at the top level of a module (or of a text that
  :func:`~sihd.kernels.python.capture_source` is given);
- ``step`` takes exactly ``(c, s, y)``, reads the constants only as ``c[i]``
  with an integer literal ``i``, uses no name that starts with ``_``, and
  every ``return`` is a tuple of ``width`` values, and it calls only
  :mod:`math`, ``abs``, ``min``, ``max`` and other numba functions by their bare names (the C export, :mod:`sihd.kernels.c99`,
  also needs it free of loops; branches are fine);
- ``consts`` is a ``numba.njit`` function that fills every one of the
  ``nconst`` constants.

A step that breaks a rule the specializer of ``step()`` relies on is refused
with a message naming the construct; a step whose source cannot be read
(an install without ``.py`` files) is registered, and ``step()`` then runs
through ``process()`` (logged).
"""

from __future__ import annotations

import hashlib
import logging
import operator
import re
from typing import Callable, NamedTuple

from numba.core.registry import CPUDispatcher

from .cachekey import KEY
from .python import KernelSource, SourceProblem, Unsupported, capture_source, check_step_contract

__all__ = ["Kernel", "register", "registered", "KERNELS", "by_code"]

LOG = logging.getLogger("sihd.kernels")

_NAME = re.compile(r"[a-z][a-z0-9_]*")


class Kernel(NamedTuple):
    """What the loops need to run one scheme (see the module notes).

    Build it with the fields up to ``label`` and give it to
    :func:`register`, which returns the record with ``code``, ``source`` and
    ``key`` filled in.
    """

    name: str
    step: Callable
    predict: Callable
    consts: Callable
    width: int
    nout: int
    nconst: int
    prior: bool = False
    move: Callable | None = None
    label: str = ""
    code: int = -1
    source: KernelSource | None = None
    key: int = 0


#: kernel name -> its registered record, in registration order
KERNELS: dict[str, Kernel] = {}
_BY_CODE: list[Kernel] = []


def by_code(code: int) -> Kernel:
    """The registered kernel whose ``code`` is ``code`` (an integer; ValueError if there is none)."""
    try:
        i = operator.index(code)
    except TypeError:
        raise TypeError(f"code={code!r} must be an integer") from None
    if not 0 <= i < len(_BY_CODE):
        raise ValueError(f"no kernel is registered with code={code!r}; codes are 0 to {len(_BY_CODE) - 1}")
    return _BY_CODE[i]


def registered(kernel: Kernel) -> Kernel:
    """``kernel`` itself if it is a registered record (ValueError otherwise: pass it to :func:`register`)."""
    got = KERNELS.get(getattr(kernel, "name", None)) if isinstance(kernel, Kernel) else None
    if got is None or got != kernel:
        raise ValueError(f"{kernel!r} is not a registered kernel: register(Kernel(...)) returns the record to use")
    return got


def _int_field(kernel: Kernel, field: str, lo: int, hi: float = float("inf")) -> None:
    v = getattr(kernel, field)
    if type(v) is not int or not lo <= v <= hi:
        rng = f"in [{lo}, {hi}]" if hi != float("inf") else f">= {lo}"
        raise ValueError(f"kernel {kernel.name!r}: {field}={v!r} must be an integer {rng}")


def _function_field(kernel: Kernel, field: str, inline: bool = False) -> None:
    v = getattr(kernel, field)
    if not isinstance(v, CPUDispatcher):
        raise TypeError(f"kernel {kernel.name!r}: {field}={v!r} must be a numba function (numba.njit)")
    if inline and v.targetoptions.get("inline") != "always":
        # the loops inline it in numba's IR where LLVM would not (long steps, the interleaved loop):
        # a step called there costs a call per sample
        raise ValueError(f"kernel {kernel.name!r}: {field} must be compiled with numba.njit(inline=\"always\"), "
                         "so that the loops inline it")


def _text_of(src: KernelSource) -> bytes:
    """What the cache key hashes of one function: its captured source, else its bytecode."""
    if src.text is not None:
        return src.text.encode("utf-8", "surrogatepass")
    code = src.fn.py_func.__code__
    return code.co_code + repr(code.co_consts).encode("utf-8", "backslashreplace")


def _key(kernel: Kernel, sources) -> int:
    """The hash of KEY, the layout, and the sources of the kernel's functions and of every kernel
    function they call (which may live in other files than theirs)."""
    h = hashlib.sha256()
    h.update(KEY.to_bytes(8, "little"))
    h.update(repr((kernel.name, kernel.width, kernel.nout, kernel.nconst, kernel.prior)).encode())
    seen: set = set()
    todo = list(sources)
    while todo:
        src = todo.pop(0)
        if src is not None and id(src) in seen:
            continue
        h.update(_text_of(src) if src is not None else b"-")
        h.update(b"\0")
        h.update(src.fn.py_func.__qualname__.encode() if src is not None else b"-")
        h.update(b"\0")
        if src is not None:
            seen.add(id(src))
            todo += list(src.callees)
    return int.from_bytes(h.digest()[:7], "little")


def register(kernel: Kernel) -> Kernel:
    """Register a kernel and return its record with ``code``, ``source`` and ``key`` assigned.

    Parameters
    ----------
    kernel : Kernel
        The kernel's functions and layout (see the module notes); ``name``
        is lower-case letters, digits and ``_``, starting with a letter, and
        not yet registered.

    Returns
    -------
    Kernel
        The registered record: a class that runs the kernel says
        ``kernel = <this record>``.

    Raises
    ------
    ValueError
        For a name already registered or malformed, a layout out of range
        (``width >= 1``, ``1 <= nout <= width``, ``nconst >= 1``), ``prior``
        without ``move``, or a step that breaks the step contract (the
        message names the construct).
    TypeError
        When a function is not a numba function.
    """
    if not isinstance(kernel, Kernel):
        raise TypeError(f"register() takes a Kernel record, got {kernel!r}")
    if not isinstance(kernel.name, str) or not _NAME.fullmatch(kernel.name):
        raise ValueError(f"kernel name={kernel.name!r} must be lower-case letters, digits and '_', "
                         "starting with a letter")
    if kernel.name in KERNELS:
        raise ValueError(f"a kernel named {kernel.name!r} is already registered; choose another name")
    _function_field(kernel, "step", inline=True)
    _function_field(kernel, "predict", inline=True)
    _function_field(kernel, "consts")
    _int_field(kernel, "width", 1)
    _int_field(kernel, "nout", 1, kernel.width)
    _int_field(kernel, "nconst", 1)
    if not isinstance(kernel.prior, bool):
        raise TypeError(f"kernel {kernel.name!r}: prior={kernel.prior!r} must be True or False")
    if kernel.prior:
        if kernel.move is None:
            raise ValueError(f"kernel {kernel.name!r}: prior=True needs move, the prediction moved "
                             "to a longer horizon (move(c, s, dh) -> s)")
        _function_field(kernel, "move", inline=True)
    elif kernel.move is not None:
        raise ValueError(f"kernel {kernel.name!r}: move is used only with prior=True")
    if not isinstance(kernel.label, str):
        raise TypeError(f"kernel {kernel.name!r}: label={kernel.label!r} must be a string")
    source = capture_source(kernel.step)
    others = [capture_source(f) if f is not None else None for f in (kernel.predict, kernel.consts, kernel.move)]
    # the contract is checked on the captured text as parsed; whether that text compiles to the code
    # numba compiled is checked when step() first needs it (sihd.kernels.python), as compiling every
    # kernel's text at import would cost a noticeable part of the import
    try:
        check_step_contract(kernel.step, kernel.width)
    except SourceProblem as exc:
        LOG.info("kernel %s is registered without a one-sample path (step() runs through process()): %s",
                 kernel.name, exc)
    except Unsupported as exc:
        raise ValueError(f"kernel {kernel.name!r}: its step breaks the step contract: {exc}") from None
    rec = kernel._replace(code=len(_BY_CODE), source=source, key=_key(kernel, [source, *others]),
                          label=kernel.label or kernel.name.replace("_", " "))
    KERNELS[rec.name] = rec
    _BY_CODE.append(rec)
    return rec
