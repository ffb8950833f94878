"""Shared test set-up: the hypothesis profiles and the folder of the servo recordings.

``SIHD_HYPOTHESIS_PROFILE`` chooses the profile:

- ``ci`` (default): derandomized, with no example database, so that every
  machine and every xdist worker runs the same examples (each test's seed is
  derived from the test itself); the example counts each test sets for CI.
- ``full``: random, with the exhaustive counts of the ``slow`` twins. One seed
  drives every test of the run: ``--hypothesis-seed=N`` gives it, else one is
  drawn; the report header prints it, so that a failing run can be repeated
  with ``SIHD_HYPOTHESIS_PROFILE=full python -m pytest --hypothesis-seed=N``.

Both run without a deadline (the first example of a numba kernel pays its
compilation) and without the health checks that flag slow or heavily filtered
strategies, which these signals and parameter ranges are by design.

The servo recordings are not part of the repository: tests that need them
read ``SIHD_SERVO_DIR`` and skip when it names no folder. When the variable is
unset and the recordings sit in the workspace beside the checkout
(``<checkout>/../shared/data/inteco_servo``), it is set to that folder.
"""

import os
import secrets
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

PROFILE = os.environ.get("SIHD_HYPOTHESIS_PROFILE", "ci")
if PROFILE not in ("ci", "full"):
    raise pytest.UsageError(f"SIHD_HYPOTHESIS_PROFILE={PROFILE!r}: the profiles are 'ci' (default) and 'full'")
#: whether the exhaustive example counts are asked for
FULL = PROFILE == "full"

_COMMON = dict(deadline=None, database=None,
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large,
                                      HealthCheck.function_scoped_fixture])
settings.register_profile("ci", derandomize=True, **_COMMON)
settings.register_profile("full", derandomize=False, print_blob=True, **_COMMON)
settings.load_profile(PROFILE)

_SERVO = Path(__file__).resolve().parents[2] / "shared" / "data" / "inteco_servo"
if not os.environ.get("SIHD_SERVO_DIR") and _SERVO.is_dir():
    os.environ["SIHD_SERVO_DIR"] = str(_SERVO)


#: the environment variable that hands a drawn seed to the xdist workers (they inherit the environment)
_SEED_VAR = "SIHD_TEST_HYPOTHESIS_SEED"


@pytest.hookimpl(tryfirst=True)
def pytest_configure(config):
    # The full profile's seed, drawn here when none is given, and stored as if given on the command
    # line: hypothesis's plugin, configured after this hook, then forces it on every test. A drawn
    # seed goes to the environment first, where the xdist workers, started later, find it.
    if FULL and config.getoption("hypothesis_seed", None) is None:
        seed = os.environ.setdefault(_SEED_VAR, str(secrets.randbelow(2**32)))
        config.option.hypothesis_seed = seed


def pytest_report_header(config):
    if FULL:
        seed = config.getoption("hypothesis_seed")
        return [f"sihd hypothesis profile 'full', seed {seed} (repeat the run with --hypothesis-seed={seed})"]
    return ["sihd hypothesis profile 'ci': derandomized"]
