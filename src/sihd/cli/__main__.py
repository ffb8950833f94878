"""``python -m sihd.cli``: the ``sihd`` command."""

from __future__ import annotations

import os
import sys

from . import main


def _exit(code: int) -> None:
    """Leave with ``code``, also after an interrupt.

    CPython remembers a KeyboardInterrupt that propagated out of ``exec`` of
    a string (numba, dataclasses and namedtuple generate code that way) even
    when ``main`` then caught it, and under ``python -m`` it then exits by
    SIGINT (status -2) instead of the 130 that ``sys.exit`` asks for. So after
    an interrupt the streams are flushed and the process leaves at once with
    130; the ``sihd`` console script does not need this (``sys.exit`` from a
    file exits directly).
    """
    if code == 130:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(130)
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover - run as a subprocess by the tests
    _exit(main())
