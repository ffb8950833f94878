"""Configuration of the PyNumDiff suite: the problems, the grid, the methods and the optimizer's budget."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

__all__ = ["PROBLEMS", "DTS", "SIGMAS", "SEEDS", "CAUSAL_METHODS", "OFFLINE_METHODS", "SMOOTHERS", "METHODS",
           "RATIOS", "OUTPUT_FILES", "BUDGETS", "Config"]

#: PyNumDiff's simulated problems (functions of ``pynumdiff.utils.simulate``)
PROBLEMS = ("sine", "triangle", "pop_dyn", "linear_autonomous", "pi_cruise_control", "lorenz_x")
#: sampling periods (s), noise standard deviations and noise seeds of the whole grid
DTS = (0.01, 0.001)
SIGMAS = (0.01, 0.1, 0.5)
SEEDS = (0, 1, 2, 3, 4)

#: the causal track: sihd without parameters, SIHD-2 tuned with the truth (every sample scored, or
#: the second half only: ``start=n // 2``), PyNumDiff's Kalman filter (forward estimate) optimized
#: without and with the truth
CAUSAL_METHODS = ("sihd_default", "sihd2_truth", "sihd2_truth_half", "kalman_tvgamma", "kalman_truth")
#: PyNumDiff's smoothers of the offline track (tvrdiff needs cvxpy)
SMOOTHERS = ("rtsdiff", "savgoldiff", "butterdiff", "splinediff", "tvrdiff")
#: the offline track: the sihd adapter's default, then every smoother optimized without and with the truth
OFFLINE_METHODS = ("sihd_offline",) + tuple(f"{s}_{how}" for s in SMOOTHERS for how in ("tvgamma", "truth"))
#: every method name of a row, the zero estimator (the floor) first
METHODS = ("zero",) + CAUSAL_METHODS + OFFLINE_METHODS

#: the ratios reported: (name, numerator, denominator); ``best_tvgamma`` / ``best_truth`` is the
#: smoother of least RMSE on that record among those optimized without / with the truth
RATIOS = (
    ("causal default / Kalman (tvgamma)", "sihd_default", "kalman_tvgamma"),
    ("SIHD-2 with truth / Kalman with truth", "sihd2_truth", "kalman_truth"),
    ("SIHD-2 with truth (second half) / Kalman with truth", "sihd2_truth_half", "kalman_truth"),
    ("offline default / best smoother (tvgamma)", "sihd_offline", "best_tvgamma"),
    ("offline default / best smoother (truth)", "sihd_offline", "best_truth"),
) + tuple((f"offline default / {s} ({how})", "sihd_offline", f"{s}_{how}")
          for s in SMOOTHERS for how in ("tvgamma", "truth"))

OUTPUT_FILES = ("leaderboard.csv", "ratios.csv", "results.json")

#: budgets of PyNumDiff's optimizer: ``"pynumdiff"`` its own seed lists, ``"bounded"`` every other
#: seed of each list (the first and the last kept), ``"quick"`` the bounded lists thinned once more
BUDGETS = ("pynumdiff", "bounded", "quick")


@dataclass
class Config:
    """What a run of the suite does.

    Attributes
    ----------
    problems : tuple of str
        Names of :data:`PROBLEMS`.
    dts : tuple of float
        Sampling periods (s).
    sigmas : tuple of float
        Standard deviations of the additive normal noise (unit of the signal).
    seeds : tuple of int
        Noise seeds (``random_seed`` of the simulation).
    duration : float
        Length of every record (s).
    methods : tuple of str
        Methods run (names of :data:`METHODS`; ``zero`` is always run).
    budget : str
        How PyNumDiff's optimizer searches (:data:`BUDGETS`): ``"pynumdiff"``
        from every seed of its search space, ``"bounded"`` from every other
        seed of each numerical list (categorical choices all kept),
        ``"quick"`` from the bounded lists thinned once more.
    maxiter : int
        Nelder-Mead iterations per start of PyNumDiff's optimizer (its default 10).
    label : str
        ``"default"``, ``"quick"``, ``"full"`` or ``"custom"`` (recorded in the outputs).
    """

    problems: tuple = PROBLEMS
    dts: tuple = (0.01,)
    sigmas: tuple = SIGMAS
    seeds: tuple = (0,)
    duration: float = 4.0
    methods: tuple = METHODS
    budget: str = "bounded"
    maxiter: int = 10
    label: str = "custom"

    @classmethod
    def default(cls) -> "Config":
        """The run of ``sihd bench --suite pynumdiff``: six problems, dt 0.01, three noise levels, seed 0,
        PyNumDiff's optimizer from every other seed of its spaces.

        Measured: about 200 CPU seconds per record (more than half of them
        tvrdiff's), about an hour of CPU time for the 18 records; the whole grid
        (:meth:`full`) takes days.
        """
        return cls(label="default")

    @classmethod
    def full(cls) -> "Config":
        """The whole grid (6 problems x 2 periods x 3 noise levels x 5 seeds, PyNumDiff's own search): days of
        CPU (the records at dt 0.001 are ten times as long)."""
        return cls(dts=DTS, seeds=SEEDS, budget="pynumdiff", label="full")

    @classmethod
    def quick(cls) -> "Config":
        """A reduced form (well under a minute): two problems, dt 0.01, noise 0.1, seed 0, a few methods."""
        return cls(problems=("sine", "pop_dyn"), dts=(0.01,), sigmas=(0.1,), seeds=(0,),
                   methods=("zero", "sihd_default", "kalman_tvgamma", "kalman_truth", "sihd_offline",
                            "splinediff_tvgamma", "splinediff_truth"),
                   budget="quick", label="quick")

    def validate(self) -> "Config":
        """Check every field; return the config (ValueError naming the field, the value and the choices)."""
        for p in self.problems:
            if p not in PROBLEMS:
                raise ValueError(f"problem {p!r} is unknown: choose from {', '.join(PROBLEMS)}")
        for m in self.methods:
            if m not in METHODS:
                raise ValueError(f"method {m!r} is unknown: choose from {', '.join(METHODS)}")
        for name, vals in (("dts", self.dts), ("sigmas", self.sigmas)):
            if not vals:
                raise ValueError(f"{name} is empty: give at least one value")
            for v in vals:
                if isinstance(v, bool) or not (isinstance(v, (int, float)) and v > 0 and v == v and v != float("inf")):
                    raise ValueError(f"{name}: {v!r} must be a positive finite number")
        if not self.problems or not self.seeds:
            raise ValueError("problems and seeds must each name at least one value")
        for s in self.seeds:
            if not isinstance(s, int) or isinstance(s, bool) or s < 0:
                raise ValueError(f"seeds: {s!r} must be an integer >= 0")
        d = self.duration
        if isinstance(d, bool) or not (isinstance(d, (int, float)) and d > 0 and d == d and d != float("inf")):
            raise ValueError(f"duration={d!r} must be a positive finite number of seconds")
        for dt in self.dts:
            if self.duration / dt < 20:
                raise ValueError(f"duration={self.duration} s over dt={dt} s gives fewer than 20 samples")
        if self.budget not in BUDGETS:
            raise ValueError(f"budget {self.budget!r} is unknown: choose from {', '.join(BUDGETS)}")
        if not isinstance(self.maxiter, int) or isinstance(self.maxiter, bool) or self.maxiter < 1:
            raise ValueError(f"maxiter={self.maxiter!r} must be an integer >= 1")
        return self

    def as_dict(self) -> dict:
        """The fields as a dict of JSON values."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(self).items()}

