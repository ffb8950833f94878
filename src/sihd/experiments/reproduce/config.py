"""Configuration of the Section VI experiment: :class:`Config` and the names of its outputs."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from ..._validation import POSITIVE, Range, check_choice, check_real
from ...published import PAPER
from ...plots.reproduce import LABELS
from ...signals import rc as rcmod
from ...space import Param, SearchSpace
from .baseline import CUTOFF_DEFAULT

__all__ = ["Config", "PAPER", "METHODS", "BEYOND", "BEYOND_SPACES", "PAPER_RESTARTS", "restarts_of",
           "SIMULATION_ONLY", "LABELS", "FIGURES", "OUTPUT_FILES", "DATA_PREFIXES", "MARKER", "OPTIONS", "h_name",
           "simulation_only_error"]

#: the rows of the paper's Section VI
METHODS = ("butterworth", "sihd1", "sihd2")
#: the rows beyond the paper (``"beyond_paper": true``): SIHD-n of orders 3 and 4, the three-gain tracker
BEYOND = ("sihd3", "sihd4", "alpha_beta")
#: search spaces of the rows beyond the paper that differ from their class's own. The alpha-beta class
#: fixes gamma = 0; here the acceleration gain is searched too, on a log scale (unstable gain triples are
#: refused by the class and score +inf). Its lower bound 1e-7: below it the acceleration correction does
#: not change the SSE of a 1 s record to 4 digits (the two-gain tracker), and a wider log range gives that
#: flat region most of the population: at h1 = 2e-4 s the search then often ends there, gamma on its bound.
BEYOND_SPACES = {
    "alpha_beta": SearchSpace((Param("alpha", 1e-4, 1.5, log=True), Param("beta", 1e-8, 1.0, log=True),
                               Param("gamma", 1e-7, 1.0, log=True))),
}
#: rows beyond the paper tuned with ``restarts`` (as the paper's rows) rather than ``restarts_beyond``: the
#: three-gain tracker is cheap to score, and its SSE has two basins (gamma -> 0 and gamma near 1e-3 at h1)
PAPER_RESTARTS = ("alpha_beta",)
#: config fields that only describe the simulation (rejected with ``data``)
SIMULATION_ONLY = ("h1", "h2", "omega", "amplitude", "duration", "noise_std", "noise_std_r", "bits", "full_scale",
                   "hum_amplitude", "hum_frequency", "robust", "heldout")
FIGURES = ("fig4.png", "fig5.png", "fig6.png", "fig7.png", "fig8.png")
OUTPUT_FILES = ("results.json", "table.md", "report.md") + FIGURES  # plus data_h, train_h, heldout_h<h>.csv per period
DATA_PREFIXES = ("data_h", "train_h", "heldout_h")  # <prefix><h>.csv, one of each per period
#: how every results.json of a run begins its ``program`` field
MARKER = "sihd reproduce"

#: config field -> command-line option
OPTIONS = {
    "seed": "seed", "robust": "robust", "heldout": "heldout", "data": "data", "decimate": "decimate",
    "h1": "h1", "h2": "h2", "R": "R", "C": "C", "omega": "omega", "amplitude": "amplitude",
    "duration": "duration", "noise_std": "noise-std", "noise_std_r": "noise-std-r", "bits": "bits",
    "full_scale": "full-scale", "hum_amplitude": "hum", "hum_frequency": "hum-frequency", "cutoff": "cutoff",
    "reference": "reference", "maxiter": "maxiter", "popsize": "popsize", "restarts": "restarts",
    "restarts_beyond": "restarts-beyond",
}


def restarts_of(cfg, method: str) -> int:
    """Independent optimizer runs of ``method``'s tunings under config ``cfg`` (a :class:`Config`
    or its dict): ``restarts`` for the paper's rows and :data:`PAPER_RESTARTS`, else ``restarts_beyond``."""
    get = cfg.get if isinstance(cfg, dict) else lambda k, d=None: getattr(cfg, k, d)
    if method in BEYOND and method not in PAPER_RESTARTS:
        return int(get("restarts_beyond", 1))
    return int(get("restarts", 1))


def h_name(h: float) -> str:
    """The period as it appears in file names and reports (``data_h<h>.csv``)."""
    return f"{h:g}"


def simulation_only_error(names: list[str]) -> ValueError:
    """The error for simulation options given with a recording (``names`` as the caller spells them)."""
    return ValueError(", ".join(names) + (" applies" if len(names) == 1 else " apply")
                      + " to the simulation only: a recording sets its own sampling period and noise, and is split "
                      "into a training first half and a held-out second half")


@dataclass
class Config:
    """Every input that determines a ``sihd reproduce`` run.

    Circuit and scope (simulation): ``R`` (ohm), ``C`` (F), ``omega``
    (rad/s), ``amplitude`` (V peak), ``duration`` (s), ``noise_std`` and
    ``noise_std_r`` (V, on v_c and v_r; None = same as v_c), ``bits`` and
    ``full_scale`` (ADC, V), ``hum_amplitude`` (V) and ``hum_frequency``
    (Hz); ``h1``, ``h2`` the sampling periods (s).

    Real data: ``data`` (path of a CSV/npz with t, v_c, v_r) and
    ``decimate`` (the second period is the file's period times this, by
    keeping every ``decimate``-th sample; 1 = one period only).

    Protocol: ``seed`` (noise and optimizer), ``robust`` (K training
    realizations for ``robust_params``), ``heldout`` (fresh realizations
    scoring them), ``reference`` ("measured": v_r/(RC) as the paper;
    "true": the noiseless derivative), ``cutoff`` (Butterworth, Hz),
    ``maxiter``/``popsize``/``restarts`` (optimizer budget: generations,
    population multiplier, independent differential-evolution runs).

    Rows: ``methods`` (the paper's tuned schemes, a subset of
    ``("sihd1", "sihd2")``), ``beyond`` (the rows beyond the paper, a subset
    of :data:`BEYOND`; tuned with the same generations and population;
    SIHD-3 and SIHD-4 with ``restarts_beyond`` independent runs, default 1,
    the alpha-beta-gamma tracker with ``restarts``: :func:`restarts_of`).
    """

    seed: int = 0
    robust: int = 3
    heldout: int = 16
    data: str | None = None
    decimate: int = 10
    h1: float = 2e-4
    h2: float = 2e-3
    R: float = rcmod.R_DEFAULT
    C: float = rcmod.C_DEFAULT
    omega: float = rcmod.OMEGA_DEFAULT
    amplitude: float = rcmod.AMPLITUDE_DEFAULT
    duration: float = rcmod.DURATION_DEFAULT
    noise_std: float = rcmod.NOISE_DEFAULT
    noise_std_r: float | None = None
    bits: int | None = None
    full_scale: float | None = None
    hum_amplitude: float = 0.0
    hum_frequency: float = 50.0
    cutoff: float = CUTOFF_DEFAULT
    reference: str = "measured"
    maxiter: int = 60
    popsize: int = 12
    restarts: int = 2
    methods: tuple = ("sihd1", "sihd2")
    beyond: tuple = BEYOND
    restarts_beyond: int = 1

    @classmethod
    def quick(cls) -> "Config":
        """A small run of every row and every output, in seconds once the kernels are compiled.

        The paper's circuit and periods, on 0.3 s records (1500 and 150
        samples) with a budget of 4 generations of 4 candidates per searched
        parameter, one optimizer run per tuning, 2 training and 2 held-out
        realizations. It checks an installation and shows what a run writes;
        its numbers are far from converged and are not the paper's.
        """
        return cls(duration=0.3, maxiter=4, popsize=4, restarts=1, robust=2, heldout=2)

    def validate(self) -> "Config":
        nonneg = Range(0.0, math.inf)
        for name in ("h1", "h2", "R", "C", "duration", "cutoff", "hum_frequency"):
            setattr(self, name, check_real(name, getattr(self, name), POSITIVE))
        for name in ("noise_std", "hum_amplitude", "omega"):
            setattr(self, name, check_real(name, getattr(self, name), nonneg))
        self.amplitude = check_real("amplitude", self.amplitude, Range())
        if self.noise_std_r is not None:
            self.noise_std_r = check_real("noise_std_r", self.noise_std_r, nonneg)
        for name, lo in (("seed", 0), ("robust", 1), ("heldout", 1), ("decimate", 1), ("maxiter", 1),
                         ("popsize", 2), ("restarts", 1), ("restarts_beyond", 1)):
            setattr(self, name, int(check_real(name, getattr(self, name), Range(lo, math.inf, integer=True))))
        if self.bits is not None:
            self.bits = int(check_real("bits", self.bits, Range(2, 32, integer=True)))
            if self.full_scale is None:
                raise ValueError("bits needs full_scale (the ADC range half-width in V)")
        if self.full_scale is not None:
            self.full_scale = check_real("full_scale", self.full_scale, POSITIVE)
            if self.bits is None:
                raise ValueError(f"full_scale={self.full_scale:g} V needs bits (the ADC resolution); "
                                 "without bits there is no quantization")
        check_choice("reference", self.reference, ("measured", "true"))
        if self.data is not None and self.reference == "true":
            raise ValueError("reference='true' needs the simulation: a real recording has no noiseless derivative")
        defaults = Config()
        if self.data is not None:
            extra = [k for k in SIMULATION_ONLY if getattr(self, k) != getattr(defaults, k)]
            if extra:
                raise simulation_only_error([f"{k} (--{OPTIONS[k]})" for k in extra])
        elif self.decimate != defaults.decimate:
            raise ValueError(f"decimate={self.decimate} (--decimate) applies with data (--data) only")
        if self.data is None:
            if h_name(self.h1) == h_name(self.h2):
                raise ValueError(f"h1={self.h1!r} s and h2={self.h2!r} s must differ (to 6 significant digits, "
                                 f"which name the files data_h<h>.csv): the experiment compares two sampling periods")
            for name in ("h1", "h2"):
                h = getattr(self, name)
                if self.cutoff >= 0.5 / h:
                    raise ValueError(f"cutoff={self.cutoff:g} Hz must be below the Nyquist frequency of {name}={h:g} s, "
                                     f"{0.5 / h:g} Hz")
                if round(self.duration / h) < 8:
                    raise ValueError(f"duration={self.duration:g} s gives fewer than 8 samples at {name}={h:g} s")
        self.methods = tuple(self.methods)
        for m in self.methods:
            check_choice("method", m, ("sihd1", "sihd2"))
        self.beyond = tuple(self.beyond)
        for m in self.beyond:
            check_choice("beyond", m, BEYOND)
        if len(set(self.beyond)) != len(self.beyond):
            raise ValueError(f"beyond={list(self.beyond)} names a method twice")
        return self

    def as_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["methods"] = list(self.methods)
        d["beyond"] = list(self.beyond)
        return d

