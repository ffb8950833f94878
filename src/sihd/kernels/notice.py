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

#: the logger of the records
LOG = logging.getLogger("sihd.kernels")

#: the loops' names carry their kernel code (sihd.kernels.loops.make_kernels)
_LOOP = re.compile(r"^(run|run_grouped|population_sse|population_sensitivity)_code(\d+)_")

_WHAT = {
    "run": "process() loop",
    "run_grouped": "multi-channel process() loop",
    "population_sse": "tuning loop",
    "population_sensitivity": "sensitivity loop",
}


def scheme_name(code: int) -> str:
    """A readable name of kernel ``code``, from its step function's name."""
    from .steps import KERNELS  # at call time: this module is imported before the table is built

    spec = KERNELS.get(code)
    name = getattr(getattr(spec, "step", None), "__name__", "")
    name = name[5:] if name.startswith("step_") else f"kernel {code}"
    m = re.fullmatch(r"n(\d+)", name)
    if m:
        return f"SIHD-{m.group(1)}"
    m = re.fullmatch(r"l(\d+)_(\d+)", name)
    if m:
        nf = int(m.group(2))
        return f"Levant's differentiator of order {m.group(1)}" + (f" with {nf} filter state(s)" if nf else "")
    return name.replace("_", " ")


class _Notice(event.Listener):
    def on_start(self, ev):
        data = ev.data or {}
        disp = data.get("dispatcher")
        name = getattr(getattr(disp, "py_func", None), "__qualname__", "")
        m = _LOOP.match(name)
        if m and LOG.isEnabledFor(logging.INFO):
            LOG.info("compiling the %s of %s (first use after installation; numba caches it)",
                     _WHAT[m.group(1)], scheme_name(int(m.group(2))))

    def on_end(self, ev):
        pass


event.register("numba:compile", _Notice())
