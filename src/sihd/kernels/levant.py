"""Levant's arbitrary-order differentiator and its filtering version, explicit Euler with Taylor terms.

The homogeneous discrete differentiator of Livne and Levant (2014), with
``n_d + 1`` states ``z_0..z_nd`` (estimates of y and its derivatives) and, in
the filtering version, ``n_f`` filter states ``w_1..w_nf`` (``N = n_d + n_f``,
gains ``lambda_0..lambda_N`` of the table of that N). With ``z``, ``w`` the
states at sample k (before ``y_k`` is used) and the correction ``D``::

    sigma = z_0 - y_k               (n_f = 0)      sigma = w_1        (n_f >= 1)
    D_w_j  = -lambda_(N+1-j) L^(j/(N+1)) [sigma]^((N+1-j)/(N+1)) + w_(j+1)         j < n_f
    D_w_nf = -lambda_(nd+1) L^(nf/(N+1)) [sigma]^((nd+1)/(N+1)) + z_0 - y_k
    D_z_i  = -lambda_(nd-i) L^((nf+i+1)/(N+1)) [sigma]^((nd-i)/(N+1))               i < n_d
    D_z_nd = -lambda_0 L sign(sigma)

Levant's step to the next sample is ``z+ = Phi(h) z + h D_z``, ``w+ = w + h D_w``
(``Phi(h)_ij = h^(j-i)/(j-i)!``: the Taylor terms). ``z+`` estimates the
signal at t_(k+1); what the step keeps, and returns as the estimates, is the
same state taken back to the time of the sample it used::

    xhat = Phi(-h) z+ = z + h Phi(-h) D_z,     what = w + h D_w

and the next step predicts from it over the period that actually elapsed,
``z = Phi(t_(k+1) - t_k) xhat``, ``w = what``. At a constant period this is
Levant's recursion exactly (``Phi(h) Phi(-h) = I``), with the estimates at the
sample times: noise-free, a polynomial of degree <= n_d is a fixed point
(``sigma = 0``, ``D = 0``) with ``xhat`` its exact value and derivatives at t_k.
With timestamps the correction of sample k is sized by the period into that
sample, the one known when it arrives.

State ``s``: ``xhat_0..xhat_nd`` (the estimates) then ``what_1..what_nf``.
Parameter vector ``p = [nd, nf, L, lambda_0, ..., lambda_7]``. Constants ``c``::

    c[0] h, c[1] nd, c[2] nf
    c[TAY + j]  h^j/j!, j = 0..7                      (the prediction Phi(h))
    c[GZ + i]   lambda_(nd-i) L^((nf+i+1)/(N+1)), i = 0..nd (i = nd: lambda_0 L)
    c[EZ + i]   (nd-i)/(N+1)
    c[GW + j]   lambda_(N+1-j) L^(j/(N+1)), j = 1..nf (j = nf: lambda_(nd+1) L^(nf/(N+1)))
    c[EW + j]   (N+1-j)/(N+1) (j = nf: (nd+1)/(N+1))
    c[BAK + j]  h (-h)^j/j!, j = 0..7                  (the correction taken back, h Phi(-h))
"""

import math

import numba as nb

from .python import capture_source, remember_source
from .registry import Kernel, register

#: largest N = nd + nf (the gains are tabled up to 7)
N_MAX = 7
N_PARAMS = 3 + N_MAX + 1
TAY = 3
GZ = TAY + N_MAX + 1
EZ = GZ + N_MAX + 1
GW = EZ + N_MAX + 1
EW = GW + N_MAX + 1
BAK = EW + N_MAX + 1
N_CONSTS = BAK + N_MAX + 1

#: every (nd, nf) with nd >= 1, nf >= 0, nd + nf <= N_MAX, in registration order
ORDERS = tuple((nd, nf) for nd in range(1, N_MAX + 1) for nf in range(0, N_MAX - nd + 1))


@nb.njit(cache=True, nogil=True, error_model="numpy")
def levant_consts(code, p, h, c):
    """Fill ``c`` with the constants at period ``h`` (s) from ``p`` (see the module notes)."""
    nd = int(p[0])
    nf = int(p[1])
    L = p[2]
    N = nd + nf
    c[0] = h
    c[1] = p[0]
    c[2] = p[1]
    t = 1.0
    for j in range(N_MAX + 1):
        if j > 0:
            t = t * h / j
        c[TAY + j] = t
        c[BAK + j] = h * t if j % 2 == 0 else -(h * t)
    for i in range(N_MAX + 1):
        c[GZ + i] = 0.0
        c[EZ + i] = 0.0
        c[GW + i] = 0.0
        c[EW + i] = 0.0
    for i in range(nd + 1):
        c[GZ + i] = p[3 + nd - i] * L ** ((nf + i + 1) / (N + 1)) if i < nd else p[3] * L
        c[EZ + i] = (nd - i) / (N + 1)
    for j in range(1, nf + 1):
        c[GW + j] = p[3 + N + 1 - j] * L ** (j / (N + 1))
        c[EW + j] = (N + 1 - j) / (N + 1)


def _source(nd: int, nf: int) -> str:
    """The source of the step and of the prediction of order ``nd`` with ``nf`` filter states.

    State tuple: the estimates at the last sample ``xhat_0..xhat_nd``, then the
    filter states ``what_1..what_nf``. Sums are formed left to right; the
    powers share one logarithm.
    """
    X = [f"x{i}" for i in range(nd + 1)] + [f"w{j}" for j in range(1, nf + 1)]
    unpack = f"    {', '.join(X)}, = s\n"
    # the prediction z = Phi(h) xhat (the filter states are carried as they are)
    pred = ""
    for i in range(nd + 1):
        terms = [f"x{i}"] + [f"c[{TAY + j}] * x{i + j}" for j in range(1, nd - i + 1)]
        pred += f"    z{i} = " + " + ".join(terms) + "\n"
    Z = [f"z{i}" for i in range(nd + 1)]
    W = [f"w{j}" for j in range(1, nf + 1)]
    sigma = "z0 - y" if nf == 0 else "w1"
    corr = f"    sg = {sigma}\n    asg = abs(sg)\n    lg = math.log2(asg) if asg > 0.0 else 0.0\n"

    def spw(exp_index):  # [sigma]^c[exp_index]
        return f"(math.copysign(math.exp2(c[{exp_index}] * lg), sg) if asg > 0.0 else 0.0)"

    for i in range(nd):
        corr += f"    e{i} = -c[{GZ + i}] * {spw(EZ + i)}\n"
    corr += f"    e{nd} = -c[{GZ + nd}] * (math.copysign(1.0, sg) if asg > 0.0 else 0.0)\n"
    for j in range(1, nf + 1):
        nxt = f"w{j + 1}" if j < nf else "(z0 - y)"
        corr += f"    e{nd + j} = -c[{GW + j}] * {spw(EW + j)} + {nxt}\n"
    # the estimates at the sample: xhat = z + h Phi(-h) D_z (Levant's z+ taken back one period), what = w + h D_w
    est = ""
    for i in range(nd + 1):
        terms = [f"c[{BAK + j}] * e{i + j}" for j in range(nd - i + 1)]
        est += f"    r{i} = z{i} + (" + " + ".join(terms) + ")\n"
    for j in range(1, nf + 1):
        est += f"    v{j} = w{j} + c[0] * e{nd + j}\n"
    R = [f"r{i}" for i in range(nd + 1)] + [f"v{j}" for j in range(1, nf + 1)]
    step = (f"def step_l{nd}_{nf}(c, s, y):\n" + unpack + pred + corr + est + f"    return ({', '.join(R)},)\n")
    predict = f"def predict_l{nd}_{nf}(c, s):\n" + unpack + pred + f"    return ({', '.join(Z + W)},)\n"
    return step + "\n" + predict


def _compile(nd: int, nf: int):
    namespace = {"math": math}
    name = f"<sihd.kernels.levant {nd} {nf}>"
    text = _source(nd, nf)
    exec(compile(remember_source(name, text), name, "exec"), namespace)
    # inlined into the loops, which numba caches under names that carry the source key
    jit = dict(nogil=True, inline="always", error_model="numpy")
    step, predict = (nb.njit(**jit)(namespace[f"{k}_l{nd}_{nf}"]) for k in ("step", "predict"))
    capture_source(step, text)  # the text step() is specialized from, kept with the step (not in linecache)
    capture_source(predict, text)  # and the C export's prediction (sihd.kernels.c99)
    label = f"Levant's differentiator of order {nd}" + (f" with {nf} filter state(s)" if nf else "")
    # prior=False: the state after a step is the estimate at the sample just used, and each step
    # predicts from it over its own period
    return register(Kernel(name=f"levant{nd}_{nf}", step=step, predict=predict, consts=levant_consts,
                           width=nd + 1 + nf, nout=nd + 1, nconst=N_CONSTS, prior=False, label=label))


#: (nd, nf) -> the kernel (:func:`sihd.kernels.register`): step and prediction, the state a tuple of
#: nd + 1 + nf floats (the estimates at the last sample, then the filter states)
BY_ORDER = {o: _compile(*o) for o in ORDERS}
