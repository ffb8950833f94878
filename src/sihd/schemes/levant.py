"""Levant's arbitrary-order differentiator and its filtering version (explicit Euler, Taylor terms)."""

from __future__ import annotations

import numpy as np

from .. import kernels as K
from .._validation import POSITIVE, Range
from ..kernels.levant import BAK, EW, EZ, GW, GZ, N_MAX, N_PARAMS, TAY
from ..kernels.levant import BY_ORDER as LEVANT_KERNELS
from ..space import Param, SearchSpace
from . import design
from ._kernel import KernelScheme

__all__ = ["Levant", "LevantFiltering"]

#: the largest order the tuner tries
N_SEARCHED = 5
#: the order searched over [1.5, 5.49], rounded: each of 2..5 gets about the same share of the interval (whole
#: bounds would give the two ends half of it), and its middle is the default order 3
_N = Param("n", 1.5, N_SEARCHED + 0.49, integer=True)
#: ``L_root = L^(1/n)`` in 1/s at h = 1 s, i.e. per sample (scaled by 1/h). L bounds |y^(n)|: for a
#: signal of amplitude A varying at w rad/s, L ~ A w^n and L_root ~ A^(1/n) w, with w h in
#: [1e-4, pi] (from 1e4 samples per radian to Nyquist) and A in [1e-6, 1e6] units (A^(1/n) in
#: [1e-3, 1e3] for n >= 2): [1e-7, 3e3] per sample
_L_ROOT = Param("L_root", 1e-7, 3e3, log=True)


class Levant(KernelScheme):
    """Levant's arbitrary-order homogeneous differentiator, discretized by explicit Euler with Taylor terms.

    The discrete differentiator of Livne and Levant (2014) with
    ``n = n_d + 1`` states ``z_0..z_nd`` (``n = 2`` is the super-twisting
    differentiator)::

        z_i+  = z_i - h lambda_(nd-i) L^((i+1)/(nd+1)) [z_0 - y_k]^((nd-i)/(nd+1))
                    + sum_(j=1..nd-i) h^j/j! z_(i+j)
        z_nd+ = z_nd - h lambda_0 L sign(z_0 - y_k)

    with the gains of :func:`sihd.schemes.design.levant_gains` (n_d = 2:
    1.1, 2.12, 2). L bounds ``|y^(n_d+1)|`` (the Lipschitz constant of the
    n_d-th derivative). ``z`` is the estimate at t_k made before ``y_k`` is
    used, ``z+`` the one at t_(k+1). After sample k the estimates ``x1..xn``
    are those of the sample time t_k, as for every other method's
    derivatives: ``z+`` taken back one period, ``Phi(-h) z+ = z + h Phi(-h) D``
    (D the corrections above, ``Phi(t)_ij = t^(j-i)/(j-i)!``), and the next
    step predicts ``z = Phi(h) xhat`` from them, so that at a constant period
    the recursion is Levant's exactly. Noise-free, a polynomial of degree
    ``<= n - 1`` is tracked with its exact derivatives at the sample times
    once the differentiator has converged (``sigma = 0`` is a fixed point).
    With timestamps each prediction is made over the period that actually
    elapsed, and the correction of a sample is sized by the period into it.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    n : int
        Number of states, 2 to 8: n - 1 derivatives are estimated. Default 3.
    L : float
        Lipschitz constant of the (n-1)-th derivative, > 0. Default 1.
    nan_policy : {"raise", "predict"}
        See :class:`sihd.base.Differentiator`; a missing sample advances the
        estimates by the Taylor terms alone.

    Notes
    -----
    Noise-free, the error of the i-th derivative is of order ``h^(n_d+1-i)``;
    with noise of amplitude eps, of order ``eps^((n_d+1-i)/(n_d+1))``
    (``tests/test_levant.py`` checks both slopes by simulation).

    The tuner searches the order n (2 to 5) and ``L_root = L^(1/n)`` (a
    rate, 1/s times the unit of y to the power 1/n) over
    ``[1e-7, 3e3] / h`` on a log scale, and returns ``n`` and
    ``L = L_root^n`` (docs/theory.md, "Tuning Levant's differentiators").

    See Also
    --------
    LevantFiltering : the same with filter states, for large noise.
    SIHDN : the semi-implicit scheme of arbitrary order.
    """

    method = "levant"
    label = "Levant"
    kernel = LEVANT_KERNELS[2, 0]
    n_default = 3
    n_estimates = 3
    nf_default = 0
    kernel_params = ("nd", "nf", "L", *(f"lambda_{i}" for i in range(N_MAX + 1)))
    param_ranges = {"n": Range(2, N_MAX + 1, integer=True), "L": POSITIVE}
    defaults = {"n": 3, "L": 1.0}
    #: the tuner searches the order n and ``L_root = L^(1/n)`` (see :meth:`from_search`)
    search_space = SearchSpace((_N, _L_ROOT), {})
    search_ranges = {"L_root": POSITIVE}
    search_stands_for = {"L_root": "L"}
    #: L_root is a rate (1/s): declared per period, scaled by 1/h, the same for every n
    search_period_exponents = {"L_root": -1}
    #: the orders are searched: a population mixes kernels, so the tuner builds each candidate
    tune_by_kernel = False
    c_export = True

    @classmethod
    def from_search(cls, params: dict) -> dict:
        """Constructor parameters of a tuner's candidate: ``L = L_root**n`` (an L held fixed is kept)."""
        p = dict(params)
        if "L" in p:
            p.pop("L_root", None)
        elif "L_root" in p:
            n = int(round(float(p.get("n", cls.n_default))))
            p["n"] = n
            p["L"] = float(p.pop("L_root")) ** n
        return p

    @classmethod
    def _orders(cls, params) -> tuple[int, int]:
        n = int(np.asarray(params.get("n", cls.n_default)).ravel()[0])
        nf = int(np.asarray(params.get("nf", cls.nf_default)).ravel()[0])
        return n - 1, nf

    @classmethod
    def kernel_for(cls, params):
        return LEVANT_KERNELS[cls._orders(params)]

    @classmethod
    def kernel_rows(cls, params, npop: int) -> np.ndarray:
        """The kernel's parameter vectors (npop, N_PARAMS) of candidates of one order (columns or scalars;
        ``L_root`` in the tuner's layout is taken to the power n)."""
        full = {**cls.defaults, **params}
        nd, nf = cls._orders(full)
        P = np.zeros((npop, N_PARAMS))
        P[:, 0] = nd
        P[:, 1] = nf
        P[:, 2] = np.asarray(full["L_root"], dtype=np.float64) ** (nd + 1) if "L_root" in params else full["L"]
        P[:, 3:3 + nd + nf + 1] = design.levant_gains(nd + nf)
        return P

    def _setup(self) -> None:
        nd, nf = self._orders(self._params)
        if nd + nf > N_MAX:
            raise ValueError(f"n={self._params['n']} and nf={nf} are out of range: n - 1 + nf must be at most "
                             f"{N_MAX} (Levant's gains are tabled up to that order)")
        self.n_estimates = nd + 1
        self.kernel = LEVANT_KERNELS[nd, nf]
        super()._setup()
        c = self._c
        bad = [f"h**{j}/{j}!" for j in range(1, nd + 1) if not np.isfinite(c[TAY + j]) or c[TAY + j] == 0.0]
        bad += [f"the gain of row {i}" for i in range(nd + 1) if not np.isfinite(c[GZ + i])]
        bad += [f"the gain of filter state {j}" for j in range(1, nf + 1) if not np.isfinite(c[GW + j])]
        if bad:
            raise ValueError(f"h={self.h!r} and L={self._params['L']!r} are out of range for {type(self).__name__}: "
                             f"{', '.join(bad)} is not a finite, non-zero double")

    @property
    def consts(self) -> dict:
        """The constants at the nominal period: the Taylor terms, the gains and exponents of each row, and
        ``back``, the terms ``h (-h)^j/j!`` that take the correction back to the sample time."""
        nd, nf = self._orders(self._params)
        c = self._c
        return {"h": float(c[0]), "taylor": [float(c[TAY + j]) for j in range(nd + 1)],
                "gains": [float(c[GZ + i]) for i in range(nd + 1)], "exponents": [float(c[EZ + i]) for i in range(nd)],
                "filter_gains": [float(c[GW + j]) for j in range(1, nf + 1)],
                "filter_exponents": [float(c[EW + j]) for j in range(1, nf + 1)],
                "back": [float(c[BAK + j]) for j in range(nd + 1)]}

    @property
    def gains(self) -> tuple[float, ...]:
        """Levant's gains ``(lambda_0, ..., lambda_N)`` in use."""
        nd, nf = self._orders(self._params)
        return design.levant_gains(nd + nf)

    def _init_state(self, y0, x1=None, x2=None, *higher):
        # the given estimates (the signal, derivatives 0 unless given) are the prediction at the
        # first sample: the state is the estimate one period before, Phi(-h) times them; the
        # filter states start at 0
        m = y0.shape[0]
        nd, nf = self._orders(self._params)
        vals = (x1, x2, *higher)
        z = np.zeros((m, nd + 1))
        z[:, 0] = y0 if x1 is None else np.broadcast_to(np.asarray(x1, dtype=np.float64), (m,))
        for q in range(1, nd + 1):
            v = vals[q] if q < len(vals) else None
            if v is not None:
                z[:, q] = np.broadcast_to(np.asarray(v, dtype=np.float64), (m,))
        st = np.zeros((m, nd + 1 + nf))
        st[:, : nd + 1] = design.apply_start_matrix(self.start_matrix()[: nd + 1], z) if np.any(z[:, 1:]) else z
        return st

    def start_matrix(self) -> np.ndarray:
        """The state that :meth:`reset` sets from the given estimates, as a matrix, (n + nf, n).

        The estimates are the prediction at the first sample, so the state is
        the estimate one period before, ``Phi(-h) x`` (``Phi(t)_ij =
        t^(j-i)/(j-i)!``); the filter states start at 0.
        """
        nd, nf = self._orders(self._params)
        return np.vstack([design.taylor_matrix(nd + 1, -self.h), np.zeros((nf, nd + 1))])


class LevantFiltering(Levant):
    """Levant and Livne's filtering differentiator: Levant's with ``nf`` filter states.

    ``N = n_d + nf``, the gains of the table for N; filter states
    ``w_1..w_nf``::

        w_j+  = w_j + h(-lambda_(N+1-j) L^(j/(N+1)) [w_1]^((N+1-j)/(N+1)) + w_(j+1))     j < nf
        w_nf+ = w_nf + h(-lambda_(nd+1) L^(nf/(N+1)) [w_1]^((nd+1)/(N+1)) + z_0 - y_k)
        z_i+  = z_i - h lambda_(nd-i) L^((nf+i+1)/(N+1)) [w_1]^((nd-i)/(N+1))
                    + sum_(j=1..nd-i) h^j/j! z_(i+j)
        z_nd+ = z_nd - h lambda_0 L sign(w_1)

    The filter states integrate the error before it drives the
    differentiator, which attenuates large zero-mean high-frequency noise.
    As for :class:`Levant`, the estimates after sample k are those of t_k,
    ``z+`` taken back one period; the filter states are kept as ``w+``.

    Parameters
    ----------
    h : float
        Sampling period in seconds, > 0.
    n : int
        Number of differentiator states (n_d + 1), 2 to 8. Default 3.
    nf : int
        Filtering order, >= 1, with ``n - 1 + nf <= 7``. Default 1.
    L : float
        Lipschitz constant of the (n-1)-th derivative, > 0. Default 1.
    nan_policy : {"raise", "predict"}
        See :class:`sihd.base.Differentiator`.

    See Also
    --------
    Levant : nf = 0.
    """

    method = "levant_filtering"
    label = "Levant filtering"
    kernel = LEVANT_KERNELS[2, 1]
    nf_default = 1
    param_ranges = {"n": Range(2, N_MAX + 1, integer=True), "nf": Range(1, N_MAX - 1, integer=True), "L": POSITIVE}
    defaults = {"n": 3, "nf": 1, "L": 1.0}
    search_space = SearchSpace((_N, _L_ROOT), {"nf": 1})
