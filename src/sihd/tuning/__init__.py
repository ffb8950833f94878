"""Tuning a differentiator's parameters: search spaces, objectives, optimizer.

- :mod:`.registry`: the space of each method by name (:data:`SPACES`,
  derived from the method classes; ``SPACES[method] = space`` registers one;
  :func:`get_space`);
- :mod:`.objectives`: what is minimized, the paper's SSE against a reference
  (:class:`SSEObjective`);
- :mod:`.criteria`: the objective without a reference, the error against a
  proxy of the derivative fitted to the next samples;
- :mod:`.events`: the SSE of a method run on an event stream
  (:class:`EventObjective`, the samples of
  :func:`sihd.signals.events.send_on_delta`);
- :mod:`.sensitivity`: the 1-ulp sensitivity of an output to one input
  sample, with which the tuner breaks ties between equal scores;
- :mod:`.optimizer`: :func:`tune`, seeded differential evolution, and its
  :class:`TuneResult`;
- :mod:`.options`: the settings of :func:`tune` beyond the data,
  :class:`DEOptions` (the search) and :class:`Scoring` (what is minimized
  against a reference);
- :mod:`.reference_free`: :func:`tune_reference_free`, tuning without a
  reference with the criterion's window (:func:`choose_window`) and the
  method chosen from the data;
- :mod:`.default`: :func:`default_tuning`, the parameters of a record given
  without any (what ``sihd differentiate`` runs on such a file).

A space itself, :class:`~sihd.space.Param` and :class:`~sihd.space.SearchSpace`
(which parameters are searched, over which bounds, on a linear or a log
scale, and which are held fixed), is in :mod:`sihd.space`, a leaf the method
classes build their spaces from without importing the tuner. The names here
are loaded on first use.

Examples
--------
>>> import numpy as np
>>> from sihd.tuning import DEOptions, tune
>>> h = 1e-3
>>> t = np.arange(2000) * h
>>> y = np.sin(2 * np.pi * 2 * t) + 1e-3 * np.random.default_rng(0).standard_normal(t.size)
>>> r = tune("sihd2", y, h, reference=4 * np.pi * np.cos(4 * np.pi * t), options=DEOptions(maxiter=5, popsize=6))
>>> sorted(r.params)
['alpha', 'lambda1', 'lambda2', 'mu', 'theta1', 'theta2']
>>> r.params["lambda1"]
1000000.0
"""

import importlib

#: public name -> submodule that defines it (imported on first use)
_LAZY = {
    "SPACES": "registry", "KERNEL_CODES": "registry", "get_space": "registry",
    "space_of": "registry", "Objective": "objectives", "SSEObjective": "objectives",
    "TuneResult": "optimizer", "tune": "optimizer", "AmplitudeObjective": "objectives",
    "edge_weights": "objectives", "tune_reference_free": "reference_free", "choose_window": "reference_free",
    "DEOptions": "options", "Scoring": "options", "default_tuning": "default", "EventObjective": "events",
}


def __getattr__(name):
    sub = _LAZY.get(name)
    if sub is None:
        raise AttributeError(f"module 'sihd.tuning' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{sub}"), name)
    globals()[name] = value
    return value


__all__ = [
    "SPACES", "KERNEL_CODES",
    "get_space", "space_of", "Objective", "SSEObjective", "AmplitudeObjective", "edge_weights", "TuneResult", "tune",
    "DEOptions", "Scoring", "tune_reference_free", "choose_window", "default_tuning", "EventObjective",
]
