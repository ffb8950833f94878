"""The machinery shared by the methods run by the numba loops of :mod:`sihd.kernels`.

The schemes of this package and the recursive baselines of :mod:`sihd.baselines`
(backward difference, zero, the tracking filters) are its subclasses.
"""

from __future__ import annotations

import math

import numpy as np

from .. import kernels as K
from .._status import status_error
from ..base import Differentiator

#: channel count and sample count above which channels run on several threads
_PARALLEL_MIN_CHANNELS = 2
#: ``last`` of the loops without a band: empty (no band)
_NO_LAST = np.empty((0, 0))
_PARALLEL_MIN_WORK = 200_000

class KernelScheme(Differentiator):
    """A method run by the loops of :mod:`sihd.kernels.loops`.

    A subclass declares, besides the attributes of
    :class:`~sihd.base.Differentiator`:

    - ``kernel``: its kernel record (:func:`sihd.kernels.register`);
    - ``kernel_params``: the names of the kernel's parameter vector, in order
      (a name the class neither has nor fixes is 0);
    - ``const_names``: the names of the kernel's constants (:attr:`consts`);
    - ``tune_by_kernel``: whether the tuner scores it by the kernel's
      population loops (default True).

    Attributes
    ----------
    consts : dict
        The constants of the nominal period, by name (thresholds, gains).
    """

    supports_band = True

    kernel_params: tuple = ()
    const_names: tuple = ()

    # ------------------------------------------------------------ the kernel
    @classmethod
    def kernel_rows(cls, params, npop: int) -> np.ndarray:
        """The kernel's parameter vectors of ``npop`` candidates, shape (npop, len(kernel_params)).

        ``params`` maps parameter names to scalars or (npop,) arrays; the
        class's defaults and fixed values fill the rest.
        """
        full = {**cls.defaults, **cls.fixed, **params}
        P = np.empty((npop, len(cls.kernel_params)))
        for j, name in enumerate(cls.kernel_params):
            P[:, j] = full.get(name, 0.0)
        return P

    @classmethod
    def kernel_sizes(cls, params) -> tuple[int, int]:
        """``(number of constants, state width)`` of the kernel for these parameters."""
        k = cls.kernel_for(params)
        return k.nconst, k.width

    def _kernel_vector(self) -> np.ndarray:
        """This object's kernel parameter vector: :meth:`kernel_rows` of its parameters."""
        return self.kernel_rows(self._params, 1)[0]

    def _setup(self) -> None:
        kern = self.kernel
        # a class that does not match its kernel would have the loops write outside its arrays
        if kern.nout != self.n_estimates or (self.const_names and len(self.const_names) != kern.nconst):
            raise TypeError(f"{type(self).__name__} does not match its kernel {kern.name!r}: n_estimates="
                            f"{self.n_estimates} and {len(self.const_names)} const_names, the kernel has "
                            f"nout={kern.nout} and nconst={kern.nconst}")
        self._p = np.ascontiguousarray(self._kernel_vector(), dtype=np.float64)
        self._c = np.full(kern.nconst, np.nan)
        K.compute_consts(kern, self._p, self.h, self._c)
        unset = np.flatnonzero(np.isnan(self._c))
        if unset.size:
            raise ValueError(f"the constants {unset.tolist()} of kernel {kern.name!r} are NaN at h={self.h!r} "
                             f"with {type(self).__name__}({self._describe()}): its consts function must set "
                             f"all {kern.nconst} to numbers")
        self._k = K.kernels_for(kern)
        self._check_consts()

    def _check_consts(self) -> None:
        """Refuse parameters whose constants cannot be used (subclasses)."""

    @property
    def consts(self) -> dict[str, float]:
        """The precomputed constants at the nominal period (for export and checks)."""
        return dict(zip(self.const_names, (float(x) for x in self._c)))

    def _python_step(self):
        return K.python_version(self.kernel.step), tuple(self._c.tolist()), self.kernel.width

    def _specialized_step(self, state, fallback, general):
        # the kernel's step source with this object's constants bound (sihd.kernels.python); a
        # source it does not rewrite, or none captured and checked at the kernel's definition
        # (SourceProblem, logged there once per kernel), leaves step() on the process path
        try:
            return K.one_sample_step(self.kernel.step, self._c, state, self.n_estimates,
                                     fallback, general)
        except K.Unsupported:
            return None

    def _init_state(self, y0, x1=None, x2=None, *higher):
        # the estimates given to reset() (x1 defaults to the first sample, the others to 0), then
        # the kernel's internal states, 0
        m = y0.shape[0]
        st = np.zeros((m, self.kernel.width))
        for q, v in enumerate((x1, x2, *higher)[: self.n_estimates]):
            if v is not None:
                st[:, q] = np.broadcast_to(np.asarray(v, dtype=np.float64), (m,))
            elif q == 0:
                st[:, 0] = y0
        return st

    # ------------------------------------------------------------ running
    def _describe(self) -> str:
        return ", ".join(f"{k}={v:g}" for k, v in self.params.items())

    def _overflow_text(self, k: int, j: int) -> str:
        """The message of the OverflowError when the state overflows at sample ``k`` of channel ``j``."""
        gains = [g for g in ("mu", "lambda1", "lambda2") if g in self._params]  # the paper's gains, if it has them
        named = f" ({', '.join(gains)})" if gains else ""
        return (f"the estimate overflowed to a non-finite value at sample {k} (channel {j}); "
                f"{type(self).__name__}({self._describe()}) is unstable on this input: "
                f"reduce the gains{named} or h")

    def _raise(self, status: int, k: int, j: int, y: np.ndarray) -> None:
        raise status_error(status, k, j, y, overflow=self._overflow_text(k, j))

    def _run(self, y, t, t_prev):
        n, m = y.shape
        h_prev = self._h_last
        st = self._st
        saved = None
        if t.shape[0] == 0 and h_prev != self.h:
            # a regular block after an irregular one: its first step has period h
            saved = st.copy()
            self._move_horizon(self.h - h_prev)
            h_prev = self.h
        out = np.empty((n, m, self.n_estimates))
        predict = self.nan_policy == "predict"
        band, last = (math.inf, _NO_LAST) if self.band is None else (self.band, self._sent_rows(y))
        nthreads = K.thread_count()
        if m >= _PARALLEL_MIN_CHANNELS and n * m >= _PARALLEL_MIN_WORK and nthreads > 1:
            s, k, j = self._run_threads(y, t, t_prev, h_prev, predict, band, last, out, min(nthreads, m))
        else:
            run = self._k.run_grouped if m >= 4 else self._k.run
            s, k, j = run(self._p, self._c, y, t, t_prev, h_prev, st, predict, band, last, out, 0, m)
        if s != K.OK:
            if saved is not None:
                st[:] = saved
            self._raise(s, k, j, y)
        if last.shape[0]:
            self._sent = last[-1].copy()
        return out

    def _run_threads(self, y, t, t_prev, h_prev, predict, band, last, out, nchunks):
        # channel groups on threads; the state is committed only if every group succeeded
        m = y.shape[1]
        st = self._st
        work = st.copy()
        bounds = [((g * m) // nchunks, ((g + 1) * m) // nchunks) for g in range(nchunks)]
        futures = [
            K.thread_pool("channels").submit(self._k.run_grouped, self._p, self._c, y, t, t_prev, h_prev, work,
                                             predict, band, last, out, j0, j1)
            for j0, j1 in bounds
        ]
        results = [f.result() for f in futures]
        bad = [r for r in results if r[0] != K.OK]
        if bad:
            return min(bad, key=lambda r: (r[1], r[2]))
        st[:] = work
        return K.OK, -1, -1

    def _move_horizon(self, dh: float) -> None:
        # a state that predicts the next sample over one period (the kernel's prior: SIHD-1/2, the
        # explicit schemes) is moved by the kernel's own move when the period changes
        # (see make_kernels), with the constants of the nominal period
        if self.kernel.prior:
            st = self._st
            move = K.python_version(self.kernel.move)
            c = tuple(self._c.tolist())
            for i in range(st.shape[0]):
                st[i] = move(c, tuple(st[i].tolist()), dh)
