"""Configuration of the benchmark: the methods, the signals and the budget of a run."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ...methods import RegistryNames

__all__ = ["METHODS", "SIHD_METHODS", "OUTPUT_FILES", "SignalSpec", "Config"]

#: every registered method (a live view of the registry)
REGISTERED_METHODS = RegistryNames()
#: every causal method benchmarked, in display order: the classes that say so (``benchmarked``);
#: a live view of the registry, so a class registered later is benchmarked too
METHODS = RegistryNames(lambda cls: cls.benchmarked)
#: the semi-implicit homogeneous differentiators among them (``semi_implicit_homogeneous``), a live view
SIHD_METHODS = RegistryNames(lambda cls: cls.benchmarked and cls.semi_implicit_homogeneous)

OUTPUT_FILES = ("leaderboard.csv", "leaderboard.md", "results.json", "excerpts.png", "rmse_vs_noise.png",
                "accuracy_vs_delay.png", "throughput.png")


@dataclass(frozen=True)
class SignalSpec:
    """One benchmark signal: a generator of :mod:`sihd.signals.testsignals`.

    ``kind`` is ``"rc"``, ``"chirp"``, ``"double_integrator"``, ``"rc_square"``,
    ``"noise_step"``, ``"growing_chirp"``, ``"servo"``, ``"servo_loo"`` or ``"pynumdiff"``;
    ``kwargs`` go to the generator (``h`` included); records differ only by their noise
    seed. ``"noise_step"`` and ``"growing_chirp"`` change half-way: they are tuned on the
    first half of the training record (its second half scored: samples n/4 to n/2) and
    scored on the second half of the held-out ones. ``"servo"`` tunes on the identification file and scores on experiment3;
    ``"servo_loo"`` tunes on the position run ``kwargs["train"]`` (``"experiment1"`` to
    ``"experiment4"``) and scores on the other runs.
    """

    kind: str
    kwargs: dict = field(default_factory=dict)


@dataclass
class Config:
    """What a benchmark run does.

    Attributes
    ----------
    signals : list of SignalSpec
    methods : tuple of str
        Methods to benchmark (names of :data:`sihd.METHODS`); default: the
        methods of :data:`METHODS` when the configuration is made.
    maxiter, popsize : int
        Tuning budget, the same for every method (see :func:`sihd.tuning.tune`).
    train_seed : int
        Noise seed of the training record.
    heldout_seeds : tuple of int
        Noise seeds of the held-out records.
    tune_seed : int
        Seed of the optimizer.
    max_lag : int
        Largest lag (samples) tried by the delay estimator (clipped to n/8).
    throughput_samples : int
        Length of the record timed for throughput.
    excerpt_methods : tuple of str
        Methods drawn in the excerpt figure (with the best of each signal).
    offline : bool
        Run PyNumDiff's offline block when ``pynumdiff`` is importable.
    label : str
        ``"quick"``, ``"full"`` or ``"custom"`` (recorded in the outputs).
    servo_dir : str, optional
        Folder of the servo recordings (default: ``$SIHD_SERVO_DIR``; the
        servo signals are skipped when neither names a folder holding them).
    """

    signals: list = field(default_factory=list)
    methods: tuple = field(default_factory=lambda: tuple(METHODS))
    maxiter: int = 40
    popsize: int = 8
    train_seed: int = 0
    heldout_seeds: tuple = (1, 2, 3)
    tune_seed: int = 0
    max_lag: int = 100
    throughput_samples: int = 20000
    excerpt_methods: tuple = ("sihd2", "butterworth_highpass", "kalman_ca")
    offline: bool = True
    label: str = "custom"
    servo_dir: str | None = None

    @classmethod
    def full(cls) -> "Config":
        """The full grid (about 10 to 20 minutes on 2 cores)."""
        sig = [SignalSpec("rc", dict(h=h, noise_std=s, duration=1.0)) for h in (2e-4, 2e-3) for s in (0.005, 0.05, 0.2)]
        sig += [
            SignalSpec("chirp", dict(h=1e-3, duration=4.0, f0=0.5, f1=20.0, noise_std=0.01)),
            SignalSpec("double_integrator", dict(h=1e-3, duration=2.0, p_max=10.0, period=0.2, noise_std=1e-3)),
            SignalSpec("rc_square", dict(h=2e-4, duration=0.5, noise_std=0.05)),
            SignalSpec("noise_step", dict(h=1e-3, duration=4.0, noise_std=0.005, factor=10.0)),
            SignalSpec("growing_chirp", dict(h=1e-3, duration=4.0, f0=0.5, f1=4.0, noise_std=0.01, growth=3.0)),
            SignalSpec("servo", {}),
        ]
        # leave-one-out over the servo's four position runs: tuned on one, scored on the three others
        sig += [SignalSpec("servo_loo", dict(train=f"experiment{k}")) for k in (1, 2, 3, 4)]
        sig += [SignalSpec("pynumdiff", dict(problem=p, dt=0.01, noise_std=s))
                for p in ("sine", "triangle", "pop_dyn", "linear_autonomous", "pi_cruise_control", "lorenz_x")
                for s in (0.01, 0.1)]
        return cls(signals=sig, maxiter=30, popsize=8, label="full")

    @classmethod
    def quick(cls) -> "Config":
        """A reduced grid (well under 2 minutes)."""
        sig = [
            SignalSpec("rc", dict(h=2e-3, noise_std=0.05, duration=1.0)),
            SignalSpec("rc", dict(h=2e-3, noise_std=0.2, duration=1.0)),
            SignalSpec("chirp", dict(h=2e-3, duration=2.0, f0=0.5, f1=10.0, noise_std=0.01)),
            SignalSpec("double_integrator", dict(h=2e-3, duration=1.0, p_max=10.0, period=0.2, noise_std=1e-3)),
            SignalSpec("rc_square", dict(h=1e-3, duration=0.4, noise_std=0.05)),
            SignalSpec("servo", {}),
        ]
        return cls(signals=sig, maxiter=6, popsize=4, heldout_seeds=(1,), throughput_samples=5000,
                   offline=False, label="quick")

    def validate(self) -> "Config":
        for m in self.methods:
            if m not in REGISTERED_METHODS:
                raise ValueError(f"method {m!r} is unknown: choose from {sorted(REGISTERED_METHODS)}")
        if int(self.maxiter) < 1 or int(self.popsize) < 2:
            raise ValueError(f"maxiter={self.maxiter} must be >= 1 and popsize={self.popsize} >= 2")
        if not self.heldout_seeds:
            raise ValueError("heldout_seeds must name at least one held-out record")
        if self.train_seed in self.heldout_seeds:
            raise ValueError(f"train_seed={self.train_seed} must differ from the held-out seeds {self.heldout_seeds}")
        if not self.signals:
            raise ValueError("no signal to benchmark")
        return self

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["signals"] = [{"kind": s.kind, **s.kwargs} for s in self.signals]
        return d

