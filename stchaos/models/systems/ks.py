"""Kuramoto–Sivashinsky ``u_t = -u u_x - u_xx - u_xxxx`` on a periodic domain, finite differences.

Space is discretised on ``n`` points with central differences of second
(default) or fourth order; the advection is in conservative form
``-(1/2) D1(u^2)``, so the mean of ``u`` is conserved exactly. The linear
part ``L = -D2 - D4`` is circulant, which the ETDRK4 scheme diagonalises by
FFT.

Convention for the mean mode: the state keeps mean zero, and the tangent
vectors are kept mean-free (the conserved mean would add one more exactly
zero exponent), as in the 62-mode references with the mean fixed at zero.
The tangent space therefore has ``n - 1`` dimensions.

References
----------
.. [1] P. Cvitanović, R. L. Davidchack, E. Siminos, SIAM J. Appl. Dyn. Syst.
   9, 1 (2010): L = 22 exponents 0.048, 0, 0, -0.003, -0.189, ...
.. [2] A.-K. Kassam, L. N. Trefethen, SIAM J. Sci. Comput. 26, 1214 (2005).
"""

import numpy as np

from solvers.jit import kernel
from solvers.stencils import STENCILS, combine
from solvers.system import Kernels

from stchaos.models.systems.base import Numerics, Param, SystemSpec

# Parameter vector layout: [h1, d1 weights (2*h1+1), hL, L weights (2*hL+1)],
# half-widths h and weights at offsets -h..h on the actual grid spacing.


@kernel
def _apply(p, start, y, out, add):
    """out (+)= sum_j w_j y[i + j] with the stencil stored at p[start]."""
    h = int(p[start])
    n = y.size
    for i in range(n):
        s = 0.0
        for j in range(-h, h + 1):
            s += p[start + 1 + h + j] * y[(i + j) % n]
        out[i] = out[i] + s if add else s


@kernel
def _apply_block(p, start, V, out, add):
    h = int(p[start])
    n, k = V.shape
    for i in range(n):
        for c in range(k):
            s = 0.0
            for j in range(-h, h + 1):
                s += p[start + 1 + h + j] * V[(i + j) % n, c]
            out[i, c] = out[i, c] + s if add else s


@kernel
def nonlinear(y, p, out):
    """-(1/2) D1(u^2)."""
    sq = -0.5 * y * y
    _apply(p, 0, sq, out, False)


@kernel
def nonlinear_tangent(y, p, V, out):
    """-D1(u * V) for each column of V."""
    n, k = V.shape
    w = np.empty((n, k))
    for i in range(n):
        for c in range(k):
            w[i, c] = -y[i] * V[i, c]
    _apply_block(p, 0, w, out, False)


@kernel
def rhs(y, p, out):
    nonlinear(y, p, out)
    _apply(p, 2 * int(p[0]) + 2, y, out, True)


@kernel
def tangent(y, p, V, out):
    nonlinear_tangent(y, p, V, out)
    _apply_block(p, 2 * int(p[0]) + 2, V, out, True)


@kernel
def divergence(y, p):
    # tr(-D1(u .)) = 0 for a central stencil; tr L = n * (weight at offset 0)
    start = 2 * int(p[0]) + 2
    hl = int(p[start])
    return y.size * p[start + 1 + hl]


def _stencils(v):
    """(d1 offsets, weights), (L offsets, weights) for the grid of ``v``."""
    dx = v["length"] / v["n"]
    order = v["order"]
    d1 = combine((1.0, STENCILS[(1, order)]), dx=dx)
    lin = combine((-1.0, STENCILS[(2, order)]), (-1.0, STENCILS[(4, order)]), dx=dx)
    return d1, lin


def _dense(offsets, weights, n):
    half = int(np.max(np.abs(offsets)))
    full = np.zeros(2 * half + 1)
    full[offsets + half] = weights
    return half, full


def _params(v):
    (o1, w1), (ol, wl) = _stencils(v)
    h1, f1 = _dense(o1, w1, v["n"])
    hl, fl = _dense(ol, wl, v["n"])
    return np.concatenate([[h1], f1, [hl], fl])


def _linear_symbol(v):
    dx, order = v["length"] / v["n"], v["order"]
    sym = -(STENCILS[(2, order)].grid_symbol(v["n"], dx) + STENCILS[(4, order)].grid_symbol(v["n"], dx))
    return sym.real[None, :]  # L is symmetric: its symbol is real


def _kernels(v):
    (o1, _), (ol, _) = _stencils(v)
    if v["n"] < 2 * max(np.max(np.abs(ol)), 1) + 1:
        from stchaos.errors import InputError

        raise InputError(f"ks needs n >= {2 * np.max(np.abs(ol)) + 1} for order {v['order']}")
    return Kernels(
        "flow", v["n"], rhs, tangent, divergence, _params(v),
        nonlinear=nonlinear, nonlinear_tangent=nonlinear_tangent,
        linear_symbol=_linear_symbol(v), mean_free_fields=(0,),
    )


def rhs_reference(y, v):
    (o1, w1), (ol, wl) = _stencils(v)
    shift = lambda u, o: np.roll(u, -o)  # noqa: E731  (u[i + o])
    lin = sum(w * shift(y, o) for o, w in zip(ol, wl))
    adv = sum(w * shift(-0.5 * y * y, o) for o, w in zip(o1, w1))
    return lin + adv


def jacobian_reference(y, v):
    (o1, w1), (ol, wl) = _stencils(v)
    n = v["n"]
    J = np.zeros((n, n))
    for i in range(n):
        for o, w in zip(ol, wl):
            J[i, (i + o) % n] += w
        for o, w in zip(o1, w1):
            J[i, (i + o) % n] += -w * y[(i + o) % n]
    return J


def _initial(v, rng):
    x = np.arange(v["n"]) * v["length"] / v["n"]
    u = np.zeros(v["n"])
    for j in range(1, 5):
        u += 0.3 * rng.standard_normal() * np.cos(2 * np.pi * j * x / v["length"] + 2 * np.pi * rng.random())
    return u - u.mean()


SPEC = SystemSpec(
    name="ks",
    grid_fields=True,
    description="Kuramoto-Sivashinsky u_t = -u u_x - u_xx - u_xxxx, periodic, finite differences; length 22",
    kind="flow",
    params=(
        Param("length", 22.0, "domain length", positive=True),
        Param("n", 128, "grid points", kind=int, minimum=8),
        Param("order", 2, "accuracy order of the stencils", kind=int, choices=(2, 4)),
    ),
    numerics=Numerics(
        scheme="etdrk4", dt=0.25, t_transient=500.0, t_align=200.0, t_total=1e4, qr_time=1.0, exponents=16
    ),
    make_kernels=_kernels,
    initial_state=_initial,
    rhs_reference=rhs_reference,
    jacobian_reference=jacobian_reference,
    field_names=("u",),
    references="Cvitanovic, Davidchack, Siminos 2010: L=22: 0.048, 0, 0, -0.003, -0.189",
)
