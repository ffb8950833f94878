"""Real data: the Inteco DC servo recordings (encoder angle and tachogenerator).

The recordings are not part of the package. Their folder is named by the
environment variable ``SIHD_SERVO_DIR`` (or passed as ``folder``, or to
``sihd bench --servo-dir DIR``); see that folder's README for their origin and
licence. Nothing else is searched: without either, :func:`servo_available`
is False and the loaders raise an error saying how to name the folder.
Sampling period 0.01 s.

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

__all__ = ["TS", "ENV_VAR", "default_folder", "absent_reason", "servo_available", "load_mat_columns",
           "fit_tach_alignment", "ServoData", "load_servo", "EXPERIMENTS", "load_servo_experiments"]

TS = 0.01  # s, sampling period of both recordings
IDENT = "identification_tacho.mat"
EXPERIMENT = "experiment3.mat"
#: the position-servo runs, each a leave-one-out record of the benchmark
EXPERIMENTS = ("experiment1.mat", "experiment2.mat", "experiment3.mat", "experiment4.mat")
MAX_LAG = 5


#: the environment variable naming the folder of the recordings
ENV_VAR = "SIHD_SERVO_DIR"
_HOW = (f"set the environment variable {ENV_VAR} to the folder holding {IDENT} and {EXPERIMENT}, "
        "or pass that folder as folder=... or to sihd bench --servo-dir DIR")


def default_folder() -> Path | None:
    """The folder named by ``$SIHD_SERVO_DIR``, or None when the variable is unset or empty."""
    env = os.environ.get(ENV_VAR)
    return Path(env) if env else None


def absent_reason(folder=None) -> str:
    """Why the recordings cannot be read from ``folder`` (default :func:`default_folder`), and how to fix it.

    Returns a sentence naming the folder looked in (or saying none was named)
    and the way to name one; meant for a skip reason or an error message.
    """
    f = Path(folder) if folder is not None else default_folder()
    if f is None:
        return f"servo recordings absent: no folder is named; {_HOW}"
    missing = [nm for nm in (IDENT, EXPERIMENT) if not (f / nm).is_file()]
    if not missing:
        return f"servo recordings present in {f}"
    return f"servo recordings absent from {f} (no {' or '.join(missing)}; {_HOW})"


def servo_available(folder=None) -> bool:
    """Whether both recordings exist in ``folder`` (default :func:`default_folder`; False when none is named)."""
    f = Path(folder) if folder is not None else default_folder()
    return f is not None and (f / IDENT).is_file() and (f / EXPERIMENT).is_file()


def _folder(folder) -> Path:
    """``folder`` as a Path, else :func:`default_folder`; FileNotFoundError saying how to name one when neither."""
    f = Path(folder) if folder is not None else default_folder()
    if f is None:
        raise FileNotFoundError(absent_reason(None))
    return f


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
        Folder holding the two ``.mat`` files (default: ``$SIHD_SERVO_DIR``).

    Raises
    ------
    FileNotFoundError
        If no folder is named, or the folder or a file is absent (check
        :func:`servo_available`); the message says how to name the folder.
    InputError
        If a file is malformed.
    """
    f = _folder(folder)
    if not servo_available(f):
        raise FileNotFoundError(absent_reason(f))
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
        empty when no folder is named (``folder`` None and ``$SIHD_SERVO_DIR``
        unset) or when the identification file is absent from it.

    Raises
    ------
    InputError
        If a file is malformed.
    """
    f = Path(folder) if folder is not None else default_folder()
    if f is None or not (f / IDENT).is_file():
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
