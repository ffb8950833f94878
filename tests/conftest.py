"""Shared test set-up: the hypothesis profiles.

``SIHD_HYPOTHESIS_PROFILE`` chooses one: ``ci`` (default; the example counts
each test sets for the CI run) or ``full`` (the exhaustive counts of the
``slow`` twins, for every property test). Both run without a deadline (the
first example of a numba kernel pays its compilation) and without the health
checks that flag slow or heavily filtered strategies, which these signals and
parameter ranges are by design.
"""

import os

from hypothesis import HealthCheck, settings

PROFILE = os.environ.get("SIHD_HYPOTHESIS_PROFILE", "ci")
#: whether the exhaustive example counts are asked for
FULL = PROFILE == "full"

_COMMON = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                                     HealthCheck.data_too_large,
                                                     HealthCheck.function_scoped_fixture])
settings.register_profile("ci", **_COMMON)
settings.register_profile("full", **_COMMON)
settings.load_profile(PROFILE if PROFILE in ("ci", "full") else "ci")
