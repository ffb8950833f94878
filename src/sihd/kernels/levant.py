"""Levant's arbitrary-order differentiator and its filtering version, explicit Euler with Taylor terms.

The homogeneous discrete differentiator of Livne and Levant (2014), with
``n_d + 1`` states ``z_0..z_nd`` (estimates of y and its derivatives) and, in
the filtering version, ``n_f`` filter states ``w_1..w_nf`` (``N = n_d + n_f``,
gains ``lambda_0..lambda_N`` of the table of that N)::

    sigma = z_0 - y                 (n_f = 0)      sigma = w_1        (n_f >= 1)
    w_j+  = w_j + h(-lambda_(N+1-j) L^(j/(N+1)) [sigma]^((N+1-j)/(N+1)) + w_(j+1))       j < n_f
    w_nf+ = w_nf + h(-lambda_(nd+1) L^(nf/(N+1)) [sigma]^((nd+1)/(N+1)) + z_0 - y)
    z_i+  = z_i - h lambda_(nd-i) L^((nf+i+1)/(N+1)) [sigma]^((nd-i)/(N+1))
                + sum_(j=1..nd-i) h^j/j! z_(i+j)                                         i < n_d
    z_nd+ = z_nd - h lambda_0 L sign(sigma)

Each step is ``s+ = T(h) s + h D(s, y)``: a Taylor shift of the z states
plus the correction ``D``. The state a loop carries (a tuple) is the
prediction ``s+`` (z first, then w: the first n_d + 1 values are the
estimates), the state it was made from, and ``D``: with timestamps, a step
whose period differs from the previous one first redoes the prediction over
the period that actually elapsed (``move``).

Parameter vector ``p = [nd, nf, L, lambda_0, ..., lambda_7]``. Constants ``c``::

    c[0] h, c[1] nd, c[2] nf
    c[TAY + j]  h^j/j!, j = 0..7
    c[GZ + i]   lambda_(nd-i) L^((nf+i+1)/(N+1)), i = 0..nd (i = nd: lambda_0 L)
    c[EZ + i]   (nd-i)/(N+1)
    c[GW + j]   lambda_(N+1-j) L^(j/(N+1)), j = 1..nf (j = nf: lambda_(nd+1) L^(nf/(N+1)))
    c[EW + j]   (N+1-j)/(N+1) (j = nf: (nd+1)/(N+1))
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
N_CONSTS = EW + N_MAX + 1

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
    """The source of the step, the prediction and the move of order ``nd`` with ``nf`` filter states.

    State tuple: the prediction (z_0..z_nd, w_1..w_nf), the states it was made
    from (same layout), the corrections D (same layout). Sums are formed left
    to right; the powers share one logarithm.
    """
    m = nd + 1 + nf
    P = [f"p{i}" for i in range(m)]
    B = [f"b{i}" for i in range(m)]
    D = [f"d{i}" for i in range(m)]
    unpack = f"    {', '.join(P + B + D)}, = s\n"

    def taylor(src, inc):
        """Lines ``q{i} = ...``: the prediction T(h) src + h inc, for z then w."""
        out = ""
        for i in range(nd + 1):
            terms = [src[i]] + [f"c[{TAY + j}] * {src[i + j]}" for j in range(1, nd - i + 1)]
            out += f"    q{i} = " + " + ".join(terms) + (f" + c[0] * {inc[i]}" if inc else "") + "\n"
        for j in range(nf):
            out += f"    q{nd + 1 + j} = {src[nd + 1 + j]}" + (f" + c[0] * {inc[nd + 1 + j]}" if inc else "") + "\n"
        return out

    Q = [f"q{i}" for i in range(m)]
    pack = lambda a, b, d: f"    return ({', '.join(a + b + d)},)\n"  # noqa: E731
    sigma = "p0 - y" if nf == 0 else f"p{nd + 1}"
    corr = f"    sg = {sigma}\n    asg = abs(sg)\n    lg = math.log2(asg) if asg > 0.0 else 0.0\n"

    def spw(exp_index):  # [sigma]^c[exp_index]
        return f"(math.copysign(math.exp2(c[{exp_index}] * lg), sg) if asg > 0.0 else 0.0)"

    for i in range(nd):
        corr += f"    e{i} = -c[{GZ + i}] * {spw(EZ + i)}\n"
    corr += f"    e{nd} = -c[{GZ + nd}] * (math.copysign(1.0, sg) if asg > 0.0 else 0.0)\n"
    for j in range(1, nf + 1):
        nxt = f"p{nd + 1 + j}" if j < nf else "(p0 - y)"
        corr += f"    e{nd + j} = -c[{GW + j}] * {spw(EW + j)} + {nxt}\n"
    E = [f"e{i}" for i in range(m)]
    step = (f"def step_l{nd}_{nf}(c, s, y):\n" + unpack + corr + taylor(P, E) + pack(Q, P, E))
    zero = ["0.0"] * m
    predict = (f"def predict_l{nd}_{nf}(c, s):\n" + unpack + taylor(P, None) + pack(Q, P, zero))
    move = (f"def move_l{nd}_{nf}(c, s, dh):\n" + unpack + taylor(B, D) + pack(Q, B, D))
    return step + "\n" + predict + "\n" + move


def _compile(nd: int, nf: int):
    namespace = {"math": math}
    name = f"<sihd.kernels.levant {nd} {nf}>"
    text = _source(nd, nf)
    exec(compile(remember_source(name, text), name, "exec"), namespace)
    # inlined into the loops, which numba caches under names that carry the source key
    jit = dict(nogil=True, inline="always", error_model="numpy")
    made = tuple(nb.njit(**jit)(namespace[f"{k}_l{nd}_{nf}"]) for k in ("step", "predict", "move"))
    capture_source(made[0], text)  # the text step() is specialized from, kept with the step (not in linecache)
    capture_source(made[1], text)  # and the C export's prediction (sihd.kernels.c99)
    capture_source(made[2], text)
    step, predict, move = made
    label = f"Levant's differentiator of order {nd}" + (f" with {nf} filter state(s)" if nf else "")
    return register(Kernel(name=f"levant{nd}_{nf}", step=step, predict=predict, consts=levant_consts,
                           width=3 * (nd + 1 + nf), nout=nd + 1, nconst=N_CONSTS, prior=True, move=move, label=label))


#: (nd, nf) -> the kernel (:func:`sihd.kernels.register`): step, prediction and move, the state a
#: tuple of 3 (nd + 1 + nf) floats
BY_ORDER = {o: _compile(*o) for o in ORDERS}
