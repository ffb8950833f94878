"""Draw and check Section II and Theorems 1-2 (Figs. 1-3, bounds versus h and theta) and the arbitrary-order schemes.

A run (``sihd theory [--out DIR] [--force] [--quick]``) writes to DIR:

- ``fig1.png``: z+ versus z of (5) for h*a = 1e-3, h*b = 1.7783,
  alpha = 0.75, with the quarters, the limit cycle (diamonds) and the orbit
  from z0 = 0.2 (the paper's Fig. 1);
- ``fig2.png``: z versus t from z(0) = 1 with bound (9) and the measured
  amplitude (Fig. 2);
- ``fig3.png``: the same curve for alpha = 2 with the diamonds bounding the
  attraction domain, one orbit from inside and one from outside (Fig. 3);
- ``theorem_vs_h.png``: steady-state max|e1| and max|e2| of SIHD-2, SIHD-1,
  the explicit scheme (14) and ImplicitLevant on the double integrator (13)
  versus h, with the bounds of Theorems 1 and 2;
- ``theorem_vs_theta.png``: the same errors versus theta on a noisy input,
  and the settling time on a clean one (the trade-off of Section V);
- ``in_domain_map.png``: the spectral radius of SIHD-n's in-domain map
  ``M(c) = P (I - c e_1^T)`` over the n = 2 coefficient plane and an n = 3
  slice, and the stable fraction of boxes of coefficients versus n;
- ``accuracy.png``: the errors of y' and y'' on sin t of Levant's
  differentiator and of SIHD-3 versus h (noise-free) and versus the noise
  amplitude;
- ``filtering.png``: the same noisy errors of Levant's filtering
  differentiator for the filtering orders 0, 1, 2;
- ``theory.json``: every number behind the figures, and Theorem 1 as
  printed against SIHD-1 at the paper's periods with the RC circuit's p_M
  (key ``theorem1_paper``).

Python API, the same for every experiment: :class:`Config` (every input of
a run; :meth:`Config.quick` the small one of ``--quick``), :func:`run` (a
config in, the results dict out, nothing written), :func:`report` (the
summary printed at the end of a run), :func:`check_out` (refuses an output
directory before any work), :func:`write_outputs` (the results in, the
output directory written) and :data:`OUTPUT_FILES` (the names of the files a
run writes). Modules: :mod:`.config`, :mod:`.experiment` (the computation),
:mod:`.text` (the printed summary) and :mod:`.outputs` (the files;
``sihd reproduce`` adds the quick report's to its own).
"""

from .config import OUTPUT_FILES, Config
from .experiment import run
from .outputs import check_out, write_outputs
from .text import report

__all__ = ["Config", "run", "report", "check_out", "write_outputs", "OUTPUT_FILES"]
