"""Section II and Theorems 1-2 of the paper, as functions and simulators, and the arbitrary-order analysis.

Nothing here plots (figures live in :mod:`sihd.plots.theory`). The package
has four parts in the order of the paper, and a fifth beyond it; every name
is importable from ``sihd.theory``:

1. :mod:`.scalar_map`: the scalar explicit-Euler error map (4)-(5) of
   Section II-A: iterate it (:func:`iterate_map`), its equilibrium e_eq
   (:func:`equilibrium`), its limit cycle z_os1, z_os2 (:func:`limit_cycle`),
   the quarters of the (z, z+) plane of Fig. 1 (:func:`quarter`), the
   oscillation bounds (9) and (10) for 0 < alpha < 1 (:func:`bound9`,
   :func:`bound10`) and the attraction domain of Fig. 3 for alpha > 1
   (:func:`attraction_domain`).
2. :mod:`.theorem1`: Theorem 1 (SIHD-1): the set SD (20)
   (:func:`sd_radius`), the quantities e_2O1, e_2O2 (22)-(23)
   (:func:`theorem1_e2O`) and the sets SD_1, SD_2 (:func:`theorem1_bounds`);
   the conditions (26)-(27) (:func:`check_conditions`) and a gain that
   satisfies them (:func:`propose_lambda1_mu`).
3. :mod:`.theorem2`: Theorem 2 (SIHD-2): |e2| <= h*p_M, |e1| <= h^2*p_M
   (:func:`theorem2_bounds`).
4. :mod:`.simulate`: a simulator of the error dynamics of any scheme of
   :mod:`sihd.schemes` on the double integrator (13)
   (:func:`discrete_double_integrator`, :func:`simulate_error_dynamics`).
5. :mod:`.arbitrary_order`: SIHD-n's in-domain map over its coefficient
   space (:func:`spectral_radii`, :func:`stable_fraction`,
   :func:`theta_limit`, :func:`spectrum_deviation_over_h`; the map itself is
   in :mod:`sihd.schemes.design`) and the accuracy of arbitrary-order
   schemes on a sine (:func:`sine_errors`).

Notation: ``[x]^a = |x|^a sign(x)``; ``h`` is the sampling period in seconds.
In the map (4) only the products ``h*a`` and ``h*b`` matter; the functions
take ``h``, ``a`` and ``b`` separately so that time axes are in seconds.

Where the code departs from the printed text, the part concerned says so:
the exponents of (22)-(23) and the reading of (27) in :mod:`.theorem1`, which
true sample an estimate is compared with in :mod:`.simulate`. The reading of
the paper as a whole is in docs/core.md.

:func:`discrete_double_integrator` is the plant (13) of Theorem 2; the test
signal of the same plant is :func:`sihd.signals.testsignals.double_integrator`.
"""

from .scalar_map import (
    QUARTER_STABLE,
    AttractionDomain,
    LimitCycle,
    attraction_domain,
    bound9,
    bound10,
    equilibrium,
    error_map,
    iterate_map,
    limit_cycle,
    quarter,
    shifted_map,
    signed_power,
)
from .theorem1 import (
    THEOREM1_READINGS,
    Bounds,
    Condition,
    ConditionReport,
    check_conditions,
    propose_lambda1_mu,
    sd_radius,
    theorem1_bounds,
    theorem1_e2O,
)
from .theorem2 import theorem2_bounds
from .simulate import ErrorSimulation, alignment_of, discrete_double_integrator, simulate_error_dynamics
from .arbitrary_order import sine_errors, spectral_radii, spectrum_deviation_over_h, stable_fraction, theta_limit

__all__ = [
    "signed_power", "equilibrium", "error_map", "shifted_map", "iterate_map", "LimitCycle",
    "limit_cycle", "quarter", "QUARTER_STABLE", "bound9", "bound10", "AttractionDomain",
    "attraction_domain", "sd_radius", "theorem1_e2O", "Bounds", "theorem1_bounds",
    "theorem2_bounds", "Condition", "ConditionReport", "check_conditions", "propose_lambda1_mu",
    "discrete_double_integrator", "ErrorSimulation", "simulate_error_dynamics", "alignment_of",
    "THEOREM1_READINGS", "spectral_radii", "stable_fraction", "theta_limit", "spectrum_deviation_over_h",
    "sine_errors",
]

