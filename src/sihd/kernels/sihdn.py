"""One step of SIHD-n, the semi-implicit homogeneous differentiator of order n.

The state ``s`` (a tuple of n floats) is the estimate xhat at the last sample
of ``(y, y', ..., y^(n-1))``. With the new sample ``y`` taken ``h``
seconds later:

1. prediction ``z = Phi(h) xhat``, the exact chain of integrators,
   ``Phi_ij = h^(j-i)/(j-i)!`` for ``j >= i``;
2. error ``e = y - z_1``;
3. row q (1-based) of the projector: inside its domain iff
   ``|e| < thr_q = (l_q (mu h)^q / |c_q|)^(1/(q(1-alpha)))``; the correction
   is ``g_q = c_q e / h^(q-1)`` inside (no power, no 0*inf) and
   ``g_q = sign(c_q) h l_q mu^q [e]^(1 - q(1-alpha))`` outside (continuous
   at the threshold); the powers of a step share one ``exp2`` and one ``log2``:
   ``[e]^(1 - q(1-alpha)) = sign(e) |e| t^q`` with ``t = |e|^-(1-alpha)``, the
   product formed left to right (its error is within about 2x that of one
   ``exp2`` per row, both bounded by the condition of the power itself); with the E1 gate, ``g_q = 0`` for ``q >= 2`` unless row 1 is
   inside (the paper's E of SIHD-2);
4. estimate ``xhat = z + g``.

Parameter vector ``p`` (length :data:`N_PARAMS`)::

    p[0] n       model order, 2..8
    p[1] gate    1 for the E1 gate, 0 for none
    p[2] alpha
    p[3] mu
    p[4 + q]     l_{q+1}, q = 0..7 (unused beyond n)
    p[12 + q]    c_{q+1}, the in-domain coefficients

Constants ``c`` (filled by :func:`sihdn_consts`)::

    c[0] h, c[1] n, c[2] gate
    c[THR + q]   thr_{q+1}
    c[CIN + q]   c_{q+1} / h^q          (inside gain)
    c[COUT + q]  h l_{q+1} mu^(q+1)     (outside gain)
    c[EXP + q]   1 - (q+1)(1-alpha)     (outside exponent)
    c[TAY + j]   h^j / j!, j = 0..7     (the prediction)
"""

import math

import numba as nb

from .python import capture_source, remember_source
from .registry import Kernel, register


#: largest model order
N_MAX = 8
N_PARAMS = 4 + 2 * N_MAX
THR = 3
CIN = THR + N_MAX
COUT = CIN + N_MAX
EXP = COUT + N_MAX
TAY = EXP + N_MAX
N_CONSTS = TAY + N_MAX

_JIT = dict(cache=True, nogil=True, inline="always", error_model="numpy")


@nb.njit(cache=True, nogil=True, error_model="numpy")
def sihdn_consts(code, p, h, c):
    """Fill ``c`` with the constants of SIHD-n at period ``h`` (s) from ``p`` (see the module notes).

    The thresholds and the outside gains are computed from logarithms, so that
    a partial product does not overflow where the whole one would not; a
    threshold that overflows is +inf (the row never saturates), one that
    underflows 0. The Taylor terms and the inside gains are products (the
    class refuses a period for which they are not finite).
    """
    n = int(p[0])
    alpha = p[2]
    mu = p[3]
    c[0] = h
    c[1] = p[0]
    c[2] = p[1]
    t = 1.0
    hq = 1.0  # h**q
    for j in range(N_MAX):
        if j > 0:
            t = t * h / j
        c[TAY + j] = t
    for q in range(N_MAX):
        if q >= n:
            c[THR + q] = 0.0
            c[CIN + q] = 0.0
            c[COUT + q] = 0.0
            c[EXP + q] = 0.0
            continue
        if q > 0:
            hq = hq * h
        lq = p[4 + q]
        cq = p[12 + q]
        k = q + 1
        c[CIN + q] = cq / hq
        # the outside correction has the sign of c_q: continuous at the threshold
        c[COUT + q] = math.copysign(math.exp(math.log(h) + math.log(lq) + k * math.log(mu)), cq)
        c[EXP + q] = 1.0 - k * (1.0 - alpha)
        if cq == 0.0:
            c[THR + q] = math.inf  # no correction of this row in its domain, and the domain is everything
        else:
            c[THR + q] = math.exp((math.log(lq) + k * (math.log(mu) + math.log(h)) - math.log(abs(cq)))
                                  / (k * (1.0 - alpha)))


def _source(n: int) -> str:
    """The source of the step and the prediction of order ``n``, the state a tuple of n floats.

    Written out per order so that the state stays in registers (a tuple) and
    every loop over the rows is unrolled; the sums are formed left to right.
    """
    z = [f"s{i}" for i in range(n)]
    unpack = f"    {', '.join(z)}, = s\n"
    pred = ""
    for i in range(n):
        terms = [f"s{i}"] + [f"c[{TAY + j - i}] * s{j}" for j in range(i + 1, n)]
        pred += f"    z{i} = " + " + ".join(terms) + "\n"
    out = f"    return ({', '.join(f'z{i}' for i in range(n))},)\n"
    predict = f"def predict_n{n}(c, s):\n" + unpack + pred + out
    # t = |e|^-(1-alpha) (c[EXP] - 1 is -(1-alpha) exactly) and a_k = a_{k-1} t from a_0 = |e|:
    # one exp2 and one log2 for all the rows; every partial product lies between |e| and
    # a_n, so none overflows or underflows where the powers themselves do not
    chain = "; ".join(f"a{k} = a{k - 1} * t" if k > 1 else "a1 = ae * t" for k in range(1, n + 1))
    powers = f"t = math.exp2((c[{EXP}] - 1.0) * math.log2(ae)); {chain}"
    rows = ""
    for q in range(n):
        ind = "    "
        if q == 1:
            rows += "    if not gated:\n"
        if q >= 1:
            ind = "        "
        rows += (f"{ind}if ae < c[{THR + q}]:\n"
                 f"{ind}    z{q} += c[{CIN + q}] * e\n"
                 f"{ind}elif ae > 0.0:\n"
                 f"{ind}    if not powers:\n"
                 f"{ind}        {powers}\n"
                 f"{ind}        powers = True\n"
                 f"{ind}    z{q} += c[{COUT + q}] * math.copysign(a{q + 1}, e)\n")
    step = (f"def step_n{n}(c, s, y):\n" + unpack + pred
            + "    e = y - z0\n    ae = abs(e)\n"
            + f"    gated = c[2] != 0.0 and not ae < c[{THR}]\n"
            + "    powers = False  # |e|^(1 - k(1-alpha)), k = 1..n: computed once, at the first saturated row\n"
            + f"    {' = '.join(f'a{k}' for k in range(1, n + 1))} = 0.0\n"
            + rows + out)
    return predict + "\n" + step


def _compile(n: int):
    namespace = {"math": math}
    name = f"<sihd.kernels.sihdn order {n}>"
    text = _source(n)
    exec(compile(remember_source(name, text), name, "exec"), namespace)
    # inlined into the loops, which numba caches under names that carry the source key
    jit = dict(nogil=True, inline="always", error_model="numpy")
    step = nb.njit(**jit)(namespace[f"step_n{n}"])
    predict = nb.njit(**jit)(namespace[f"predict_n{n}"])
    capture_source(step, text)  # the text step() is specialized from, kept with the step (not in linecache)
    capture_source(predict, text)  # and the C export's prediction (sihd.kernels.c99)
    return register(Kernel(name=f"sihdn{n}", step=step, predict=predict, consts=sihdn_consts, width=n, nout=n,
                           nconst=N_CONSTS, prior=False, label=f"SIHD-{n}"))


#: order -> the kernel of SIHD-n (:func:`sihd.kernels.register`): the step ``(c, s, y) -> s`` and the
#: prediction ``(c, s) -> s``, the state a tuple of n floats. Each is the sequence of (4) below, at
#: every row: the prediction, the error, the corrections (inside: ``c_q e / h^(q-1)``; outside:
#: ``sign(c_q) h l_q mu^q [e]^(1-q(1-alpha))``, at e = 0 nothing; with the E1 gate, rows >= 2 only
#: while row 1 is inside).
BY_ORDER = {n: _compile(n) for n in range(2, N_MAX + 1)}
