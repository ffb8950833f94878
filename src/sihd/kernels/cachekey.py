"""A key that ties numba's on-disk cache to the kernel sources.

numba files the machine code of a ``cache=True`` function under the file that
defines it, and reuses it while that file keeps its modification time and size
and the function keeps its bytecode and the values of its closure variables.
It does not look at the functions it inlines from other files (numba's
documentation lists this among the limits of caching): a loop of
:mod:`sihd.kernels.loops` inlines the steps of :mod:`sihd.kernels.paper`, and
a reinstall that replaces ``paper.py`` but keeps the package's
``__pycache__`` and an unchanged ``loops.py`` would run the old steps.

So every cached numba function that calls into a file other than its own
carries :data:`KEY`, a hash of every source file of this package: the loops
of :mod:`sihd.kernels.loops` in their names, through the key of their kernel
(:func:`sihd.kernels.register` hashes it with the captured sources of the
kernel's own functions, which may live outside the package), the other
functions by closing over it (numba hashes closure variables into the cache
index). Any change to those sources gives a new entry and a fresh
compilation. ``tests/test_cachekey.py`` checks that each such function
carries the key and that editing a step alone changes what a cached loop
computes.
"""

import hashlib
from pathlib import Path

_HERE = Path(__file__).resolve().parent

#: the files whose functions may be inlined into cached functions of other files
SOURCES = tuple(sorted(p for p in _HERE.glob("*.py") if p.name != "cachekey.py"))


def source_key(paths):
    """A 56-bit integer hash of the bytes of ``paths`` (files that cannot be
    read contribute their name: numba cannot cache without sources anyway)."""
    h = hashlib.sha256()
    for p in paths:
        try:
            h.update(Path(p).read_bytes())
        except OSError:
            h.update(str(p).encode("utf-8", "surrogateescape"))
        h.update(b"\0")
    return int.from_bytes(h.digest()[:7], "little")


#: the key closed over by every cached numba function that inlines :data:`SOURCES`
KEY = source_key(SOURCES)
