"""Real data: the Inteco DC servo recordings (encoder angle and tachogenerator).

The files live outside the repository, in ``../shared/data/inteco_servo/``
(or the folder named by the environment variable ``SIHD_SERVO_DIR``; see
:func:`candidate_folders` for the search order); see that folder's README
for their origin and licence. Sampling period 0.01 s.

- ``identification_tacho.mat``: ``enc`` shaft angle (rad), ``tach`` speed
  (rad/s), a staircase of steady speeds;
- ``experiment3.mat``: ``angle_real`` (rad) and ``tach_raw`` (rad/s) of a
  position-servo run; ``experiment1.mat``, ``experiment2.mat`` and
  ``experiment4.mat`` are three more runs with the same variables
  (:func:`load_servo_experiments`).

The signal to differentiate is the encoder angle, the reference is the
tachogenerator. The tach has its own gain and a small lag relative to the
shaft angle, so, as the data's README prescribes, one gain ``g`` and one
integer lag ``L`` are fitted **once, on the identification file only**
(:func:`fit_tach_alignment`): ``g*tach[k - L]`` is matched in least squares
to the encoder's central difference ``(enc[k+1] - enc[k-1]) / (2 Ts)``, a
non-causal but unbiased slope at sample k. The aligned reference
``g*tach[k - L]`` is then used for both files. The first sample of
``experiment3``'s ``angle_real`` is a logging artefact (0.2746 rad followed
by zeros) and is dropped; the other experiments start with the same artefact,
dropped the same way.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from .testsignals import TestSignal

__all__ = ["TS", "candidate_folders", "default_folder", "servo_available", "load_mat_columns",
           "fit_tach_alignment", "ServoData", "load_servo", "EXPERIMENTS", "load_servo_experiments"]

TS = 0.01  # s, sampling period of both recordings
IDENT = "identification_tacho.mat"
EXPERIMENT = "experiment3.mat"
#: the position-servo runs, each a leave-one-out record of the benchmark
EXPERIMENTS = ("experiment1.mat", "experiment2.mat", "experiment3.mat", "experiment4.mat")
MAX_LAG = 5


def candidate_folders() -> list[Path]:
    """The folders searched for the recordings, in order.

    1. ``$SIHD_SERVO_DIR`` when it is set (and then only it);
    2. ``<repository>/../shared/data/inteco_servo`` when ``sihd`` runs from a
       source checkout (``pip install -e .`` or ``PYTHONPATH=src``);
    3. ``../shared/data/inteco_servo`` relative to the current directory, for
       a regular ``pip install .`` run from the repository's root, as the
       README's commands are.
    """
    env = os.environ.get("SIHD_SERVO_DIR")
    if env:
        return [Path(env)]
    rel = Path("shared") / "data" / "inteco_servo"
    out = [Path(__file__).resolve().parents[3].parent / rel, Path.cwd().resolve().parent / rel]
    return list(dict.fromkeys(out))


def default_folder() -> Path:
    """The first of :func:`candidate_folders` that holds both recordings, else the first one."""
    cands = candidate_folders()
    for f in cands:
        if servo_available(f):
            return f
    return cands[0]


def servo_available(folder=None) -> bool:
    """Whether both recordings exist in ``folder`` (default :func:`default_folder`)."""
    f = Path(folder) if folder is not None else default_folder()
    return (f / IDENT).is_file() and (f / EXPERIMENT).is_file()


def load_mat_columns(path, names) -> dict[str, np.ndarray]:
    """Read 1-D float64 columns ``names`` from a MATLAB v5 file.

    Raises
    ------
    InputError
        If the file cannot be read, a column is missing, the columns differ
        in length, or a value is not finite; the message names the file,
        the column and the sample.
    """
    from scipy.io import loadmat  # scipy.io only when the recordings are read

    path = Path(path)
    try:
        d = loadmat(str(path))
    except Exception as exc:  # scipy raises several types for a bad file
        raise InputError(f"{path}: not a readable MATLAB file ({exc})") from None
    out = {}
    for nm in names:
        if nm not in d:
            raise InputError(f"{path}: no variable {nm!r} (found {sorted(k for k in d if not k.startswith('__'))})")
        a = np.asarray(d[nm])
        if a.dtype.kind not in "fiu" or a.ndim > 2 or min(a.shape) != 1:
            raise InputError(f"{path}: variable {nm!r} must be a real vector, got shape {a.shape} ({a.dtype})")
        a = a.astype(np.float64).ravel()
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise InputError(f"{path}: {nm}[{bad[0]}]={a[bad[0]]!r} is not finite")
        out[nm] = a
    lengths = {nm: a.size for nm, a in out.items()}
    if len(set(lengths.values())) != 1:
        raise InputError(f"{path}: columns have different lengths {lengths}")
    if next(iter(lengths.values())) < 4 * MAX_LAG:
        raise InputError(f"{path}: too few samples ({lengths})")
    return out


def fit_tach_alignment(angle, tach, h: float = TS, max_lag: int = MAX_LAG) -> tuple[float, int, float]:
    """Fit one gain and one integer lag mapping the tach onto the angle's slope.

    Minimizes ``mean((c[k] - g*tach[k - L])**2)`` over ``g`` (closed-form
    least squares) and ``L`` in ``[-max_lag, max_lag]``, where ``c`` is the
    central difference of ``angle``, over the samples where every lag is
    defined.

    Returns
    -------
    (gain, lag, rms) : float, int, float
        ``lag > 0`` means the tach leads the angle's slope by that many
        samples; ``rms`` is the residual (rad/s).
    """
    a = np.asarray(angle, dtype=np.float64)
    s = np.asarray(tach, dtype=np.float64)
    c = (a[2:] - a[:-2]) / (2.0 * h)  # slope at samples 1..n-2
    n = a.size
    k = np.arange(1 + max_lag, n - 1 - max_lag)
    best = None
    for L in range(-max_lag, max_lag + 1):
        x = s[k - L]
        yy = c[k - 1]
        den = float(x @ x)
        g = float(x @ yy) / den if den > 0 else 1.0
        r = float(np.sqrt(np.mean((yy - g * x) ** 2)))
        if best is None or r < best[2]:
            best = (g, L, r)
    return best


@dataclass
class ServoData:
    """Both recordings as benchmark records, with the alignment used.

    Attributes
    ----------
    identification, experiment : TestSignal
        ``y`` the encoder angle (rad), ``reference`` the aligned tach
        ``gain*tach[k - lag]`` (rad/s), period 0.01 s. Samples without an
        aligned reference (the first ``lag`` ones) are dropped.
    gain, lag, fit_rms : float, int, float
        The alignment fitted on the identification file
        (:func:`fit_tach_alignment`).
    """

    identification: TestSignal
    experiment: TestSignal
    gain: float
    lag: int
    fit_rms: float


def _aligned(name, angle, tach, gain, lag, config):
    n = angle.size
    if lag >= 0:
        y = angle[lag:]
        ref = gain * tach[: n - lag]
    else:
        y = angle[: n + lag]
        ref = gain * tach[-lag:]
    return TestSignal(name, TS, np.ascontiguousarray(y), np.ascontiguousarray(ref), None, float("nan"), config)


def load_servo(folder=None) -> ServoData:
    """Load both servo recordings and align the tach (fitted on identification only).

    Parameters
    ----------
    folder : path-like, optional
        Folder holding the two ``.mat`` files (default :func:`default_folder`).

    Raises
    ------
    FileNotFoundError
        If the folder or a file is absent (check :func:`servo_available`).
    InputError
        If a file is malformed.
    """
    f = Path(folder) if folder is not None else default_folder()
    for nm in (IDENT, EXPERIMENT):
        if not (f / nm).is_file():
            raise FileNotFoundError(f"servo recording {f / nm} not found")
    ident = load_mat_columns(f / IDENT, ("enc", "tach"))
    exp = load_mat_columns(f / EXPERIMENT, ("angle_real", "tach_raw"))
    gain, lag, rms = fit_tach_alignment(ident["enc"], ident["tach"])
    cfg = dict(kind="servo", folder=str(f), gain=gain, lag=lag, fit_rms=rms, h=TS)
    a = _aligned("servo_identification", ident["enc"], ident["tach"], gain, lag, {**cfg, "file": IDENT})
    e = _aligned("servo_experiment3", exp["angle_real"][1:], exp["tach_raw"][1:], gain, lag,
                 {**cfg, "file": EXPERIMENT, "dropped_first_sample": True})
    return ServoData(a, e, gain, lag, rms)


def load_servo_experiments(folder=None) -> dict:
    """The position-servo runs of ``folder`` that exist, aligned as :func:`load_servo` aligns experiment3.

    Returns
    -------
    dict
        ``"servo_experiment<k>"`` -> :class:`~sihd.signals.testsignals.TestSignal`
        for each of :data:`EXPERIMENTS` present (the encoder angle ``y`` in
        rad, the aligned tach ``reference`` in rad/s, the first sample
        dropped), with the gain and lag fitted on the identification file;
        empty when the identification file is absent.

    Raises
    ------
    InputError
        If a file is malformed.
    """
    f = Path(folder) if folder is not None else default_folder()
    if not (f / IDENT).is_file():
        return {}
    ident = load_mat_columns(f / IDENT, ("enc", "tach"))
    gain, lag, rms = fit_tach_alignment(ident["enc"], ident["tach"])
    cfg = dict(kind="servo", folder=str(f), gain=gain, lag=lag, fit_rms=rms, h=TS)
    out = {}
    for nm in EXPERIMENTS:
        if not (f / nm).is_file():
            continue
        d = load_mat_columns(f / nm, ("angle_real", "tach_raw"))
        name = "servo_" + nm[: -len(".mat")]
        out[name] = _aligned(name, d["angle_real"][1:], d["tach_raw"][1:], gain, lag,
                             {**cfg, "file": nm, "dropped_first_sample": True})
    return out
