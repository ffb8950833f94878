"""A ``logging`` record when numba compiles one of the loops (not when it loads them from its cache).

The first call of a scheme's loops after installation compiles them, which
takes one to a few seconds; later runs load the machine code from numba's disk
cache. An INFO record of the logger ``sihd.kernels`` says so when compilation
starts; the command line prints it on stderr (unless ``--quiet``). numba's
event API (``numba:compile``) reports compilations only, so a cache hit logs
nothing.
"""

import logging
import re

from numba.core import event

from .registry import by_code

#: the logger of the records
LOG = logging.getLogger("sihd.kernels")

#: the loops' names carry their kernel's code (sihd.kernels.loops.make_kernels)
_LOOP = re.compile(r"^(run|run_grouped|population_sse|population_sensitivity)_k(\d+)_")

_WHAT = {
    "run": "process() loop",
    "run_grouped": "multi-channel process() loop",
    "population_sse": "tuning loop",
    "population_sensitivity": "sensitivity loop",
}


class _Notice(event.Listener):
    def on_start(self, ev):
        data = ev.data or {}
        disp = data.get("dispatcher")
        name = getattr(getattr(disp, "py_func", None), "__qualname__", "")
        m = _LOOP.match(name)
        if m and LOG.isEnabledFor(logging.INFO):
            LOG.info("compiling the %s of %s (first use after installation; numba caches it)",
                     _WHAT[m.group(1)], by_code(int(m.group(2))).label)

    def on_end(self, ev):
        pass


event.register("numba:compile", _Notice())
