"""Design numerics of the arbitrary-order schemes, apart from the objects that run them.

SIHD-n inside every row's domain is linear: with the error of the prediction
``eps = x - z`` and the chain-of-integrators model ``Phi(h)``, one step gives
``eps+ = Phi (I - D c e_1^T) eps`` with ``D = diag(1, 1/h, ..., 1/h^(n-1))``.
In the scaled coordinates ``w_q = h^(q-1) eps_q`` the map is
``M(c) = P (I - c e_1^T)``, ``P_ij = 1/(j-i)!``: its spectrum does not depend
on h, and its characteristic polynomial is affine in the coefficients c.
This module gives that map, the coefficients that place its poles, the
deadbeat coefficients, and the gains of Levant's arbitrary-order
differentiator.
"""

from __future__ import annotations

import functools
import math

import numpy as np

__all__ = ["taylor_matrix", "in_domain_map", "spectral_radius", "coefficients_for_poles", "deadbeat_coefficients",
           "poles_of", "pole_layout", "poles_from_layout", "LEVANT_SEQUENCE", "levant_gains"]


def taylor_matrix(n: int, h: float = 1.0) -> np.ndarray:
    """``Phi(h)``, (n, n): ``Phi_ij = h^(j-i)/(j-i)!`` for ``j >= i``, else 0 (the chain of integrators)."""
    P = np.zeros((n, n))
    for i in range(n):
        for j in range(i, n):
            P[i, j] = h ** (j - i) / math.factorial(j - i)
    return P


def apply_start_matrix(M, z) -> np.ndarray:
    """``s = M z`` row by row in a fixed order: the start state from given estimates, (m, rows).

    ``M`` is (rows, k) (a class's ``start_matrix()``), ``z`` (m, k) the
    estimates of m channels. Each value is the sum, formed left to right, of
    the diagonal term ``M_ii z_i`` (for ``i < k``) and then the terms
    ``M_ij z_j`` with ``M_ij != 0`` in increasing j; a term with ``M_ij = 1``
    is ``z_j`` itself. The C export's ``init_at`` evaluates the same sums in
    the same order, so both give the same bits (a matrix product leaves its
    order, and any fused multiply-add, to the library).
    """
    M = np.asarray(M, dtype=np.float64)
    z = np.asarray(z, dtype=np.float64)
    out = np.zeros((z.shape[0], M.shape[0]))
    for i in range(M.shape[0]):
        order = ([i] if i < M.shape[1] else []) + [j for j in range(M.shape[1]) if j != i]
        acc = None
        for j in order:
            if M[i, j] == 0.0:
                continue
            term = z[:, j] if M[i, j] == 1.0 else M[i, j] * z[:, j]
            acc = term.copy() if acc is None else acc + term
        if acc is not None:
            out[:, i] = acc
    return out


def in_domain_map(c) -> np.ndarray:
    """``M(c) = P (I - c e_1^T)``, the in-domain error map of SIHD-n in scaled coordinates, (n, n)."""
    c = np.asarray(c, dtype=np.float64)
    n = c.shape[0]
    return taylor_matrix(n) @ (np.eye(n) - np.outer(c, np.eye(n)[0]))


def spectral_radius(c) -> float:
    """The largest modulus of the eigenvalues of :func:`in_domain_map` (< 1: the error decays)."""
    return float(np.max(np.abs(np.linalg.eigvals(in_domain_map(c)))))


def poles_of(c) -> np.ndarray:
    """The eigenvalues of the in-domain map of coefficients ``c`` (complex, sorted by modulus)."""
    ev = np.linalg.eigvals(in_domain_map(c))
    return ev[np.argsort(np.abs(ev))]


def _rows(n: int) -> np.ndarray:
    """``R`` with ``R[k] = e_1^T N^k P``, N = P - I: the characteristic polynomial of M(c) is
    ``(l-1)^n + sum_k (R c)_k (l-1)^(n-1-k)`` (the matrix determinant lemma, with
    ``(lI - P)^-1 = sum_k N^k / (l-1)^(k+1)``)."""
    P = taylor_matrix(n)
    N = P - np.eye(n)
    R = np.empty((n, n))
    v = np.eye(n)[0]
    for k in range(n):
        R[k] = v @ P
        v = v @ N
    return R


def coefficients_for_poles(poles) -> np.ndarray:
    """The in-domain coefficients c whose map has the given poles, (n,) float64.

    ``poles``: n complex numbers (conjugate pairs for the complex ones) in the
    open unit disc. Solved exactly from the characteristic polynomial, which
    is affine in c (see :func:`_rows`): with ``Q(l) = prod(l - p_i) - (l-1)^n``
    written in powers of ``(l - 1)``, ``R c`` equals its coefficients.

    Examples
    --------
    >>> coefficients_for_poles([0.0, 0.0, 0.0]).tolist()      # deadbeat, n = 3
    [1.0, 1.5, 1.0]
    """
    p = np.asarray(poles, dtype=np.complex128).ravel()
    n = p.size
    rows, unit, binomials = _order_parts(n)
    target = np.real_if_close(np.poly(p), tol=1e6).real  # highest power first
    q = target - unit  # minus (l-1)^n
    # Q(l) in powers of m = l - 1: Q(m + 1)
    coef_low = q[::-1]  # lowest power first
    shifted = np.zeros(n + 1)
    for k, a in enumerate(coef_low):  # a * (m + 1)^k
        shifted[: k + 1] += a * binomials[k]
    beta = np.array([shifted[n - 1 - k] for k in range(n)])
    return np.linalg.solve(rows, beta)


@functools.cache
def _order_parts(n: int) -> tuple:
    """What :func:`coefficients_for_poles` needs of the order n alone, computed once per n (the tuner
    solves one candidate's poles at a time): ``_rows(n)``, the coefficients of ``(l-1)^n`` and the
    binomial rows ``comb(k, 0..k)``, k = 0..n, as read-only arrays."""
    parts = (_rows(n), np.poly(np.ones(n)), *[np.array([math.comb(k, i) for i in range(k + 1)]) for k in range(n + 1)])
    for a in parts:
        a.setflags(write=False)
    return parts[0], parts[1], parts[2:]


def deadbeat_coefficients(n: int) -> np.ndarray:
    """The coefficients whose in-domain map is nilpotent (every pole at 0): n = 3 gives (1, 3/2, 1)."""
    return coefficients_for_poles(np.zeros(n))


def pole_layout(n: int) -> tuple[int, int]:
    """``(complex pairs, real poles)`` of the tuner's pole parametrization of order n:
    ``n // 2`` pairs by radius and angle, and one real pole when n is odd."""
    return n // 2, n % 2


def poles_from_layout(radii, angles, real=()) -> np.ndarray:
    """Poles ``r e^(+-i phi)`` for each (radius, angle) pair, then the real ones."""
    out = []
    for r, phi in zip(radii, angles):
        out += [r * np.exp(1j * phi), r * np.exp(-1j * phi)]
    out += [complex(v) for v in real]
    return np.array(out, dtype=np.complex128)


#: the recursive sequence of Levant's gains: lambda_(j-1) = r_(j-1) lambda_j^((j-1)/j)
LEVANT_SEQUENCE = (1.1, 1.5, 2.0, 3.0, 5.0, 7.0, 10.0, 12.0)


def levant_gains(nd: int) -> tuple[float, ...]:
    """Levant's gains ``(lambda_0, ..., lambda_nd)`` of a differentiator of order nd, 1..7.

    ``lambda_nd = r_nd`` and ``lambda_(j-1) = r_(j-1) lambda_j^((j-1)/j)`` with
    r = :data:`LEVANT_SEQUENCE`: nd = 2 gives (1.1, 2.12, 2), nd = 5 (1.1,
    6.75, 20.26, 32.24, 23.72, 7) (Levant, Livne 2014).
    """
    if not 1 <= nd <= len(LEVANT_SEQUENCE) - 1:
        raise ValueError(f"the differentiator order {nd} is out of range: Levant's gains are tabled for 1 to "
                         f"{len(LEVANT_SEQUENCE) - 1}")
    lam = [0.0] * (nd + 1)
    lam[nd] = LEVANT_SEQUENCE[nd]
    for j in range(nd, 0, -1):
        lam[j - 1] = LEVANT_SEQUENCE[j - 1] * lam[j] ** ((j - 1) / j)
    return tuple(lam)
