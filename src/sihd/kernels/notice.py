"""A ``logging`` record when numba compiles one of the loops (not when it loads them from its cache).

The first call of a scheme's loops after installation compiles them, which
takes one to a few seconds; later runs load the machine code from numba's disk
cache. An INFO record of the logger ``sihd.kernels`` says so when compilation
starts; the command line prints it on stderr (unless ``--quiet``). numba's
event API (``numba:compile``) reports compilations only, so a cache hit logs
nothing.
"""

import logging

from numba.core import event

from .loops import LOOPS_MADE

#: the logger of the records
LOG = logging.getLogger("sihd.kernels")

_WHAT = {
    "run": "process() loop",
    "run_grouped": "multi-channel process() loop",
    "population_sse": "tuning loop",
    "population_sensitivity": "sensitivity loop",
}


class _Notice(event.Listener):
    def on_start(self, ev):
        data = ev.data or {}
        made = LOOPS_MADE.get(data.get("dispatcher"))
        if made is not None and LOG.isEnabledFor(logging.INFO):
            loop, kernel = made
            LOG.info("compiling the %s of %s (first use after installation; numba caches it)",
                     _WHAT[loop], kernel.label)

    def on_end(self, ev):
        pass


event.register("numba:compile", _Notice())
