"""The renewable active elastomer (docs/model.md), finite differences in flux form.

State: the strain ``eps`` and the bound-myosin density ``rho`` on ``n``
cells of width ``dx = length / n``, stored one field after the other.
Fluxes live on the faces between cells:

    sigma0 = (B - c^2) eps + zeta1 rho chi(eps) / (1 + zeta2 rho)      (cells)
    (1 - G) sigma = sigma0,   G = Div Grad                               (viscosity)
    v = Grad sigma                                                        (faces)
    d eps / dt = Div v
    d rho / dt = -Div(I(rho) v) + D G rho + (1 - c eps) - k exp(alpha eps) rho

``Grad`` is the staggered difference from cells to faces, ``Div = -Grad^T``
its negative adjoint from faces to cells, and ``I`` the interpolation to
faces (second order: two-point; fourth order: four-point stencils). Every
cell update is a difference of face fluxes, so the sums of eps (and of rho
without turnover) are conserved to round-off, and the linearisation about the
homogeneous state has exactly docs/model.md's M(q) with q^2 replaced by the
symbol of ``-G`` (``(2 - 2 cos(q dx)) / dx^2`` at second order).

Boundary conditions: ``periodic``, or ``no-flux``: no myosin flux through
the walls and a clamped mesh (``u = 0`` at both walls, so ``v = 0`` there and
the integral of eps, ``u(L) - u(0)``, stays zero). The equations are
invariant under the reflection ``x -> -x`` (eps, rho even, v odd), so the
no-flux problem is the periodic problem on the mirror-doubled domain
restricted to even fields: the stencils read cells through the even mirror
(``cell[-1 - j] = cell[j]``) and faces through the odd mirror (walls zero),
which keeps every stencil's order up to the walls, the flux form (sums
conserved), and gives cosine modes ``q = pi m / L`` at the homogeneous state.

Effects switched off are removed at build time (the kernels are compiled
for the chosen effects only): see :data:`EFFECTS`.

Implicit-explicit split for the stiff events: the local unbinding
``-k exp(alpha eps) rho`` (thousands of times its rest rate at large
extension) and the diffusion ``D G rho`` are the implicit part, a cyclic
banded solve per stage (:mod:`solvers.banded`); the rest is explicit.

References
----------
.. [1] The source paper (renewable active matter: an elastic actin mesh on
   which myosin binds, contracts and unbinds under strain); model as
   specified in docs/model.md.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from solvers.banded import cyclic_banded_factor_masked, cyclic_banded_solve_rows, cyclic_banded_solve_vector, reflect_index, reflected_banded_factor_masked
from solvers.jit import kernel
from solvers.system import Kernels

from stchaos.models.systems.base import Numerics, Param, SystemSpec

#: effect name -> what switching it off does (docs/model.md, "Effects a scene may switch off")
EFFECTS = {
    "viscosity": "sigma = sigma0, no Helmholtz solve",
    "saturation": "active stress zeta1 rho chi, no 1/(1 + zeta2 rho)",
    "mesh_feedback": "chi = chi0",
    "advection": "myosin does not move with the mesh",
    "diffusion": "no D d2x rho",
    "turnover": "no binding (1 - c eps) and no unbinding: mean rho conserved",
    "strain_unbinding": "unbinding rate k, no exponential evaluated",
}

MODEL_PARAMS = ("B", "zeta1", "zeta2", "c", "chi0", "chi1", "chi2", "chi3", "D", "k", "alpha")
#: boundary conditions: name -> whether the stencils read through mirror images
BOUNDARY_CONDITIONS = {"periodic": False, "no-flux": True}
# parameter-vector layout: the model parameters, then the grid data (see _grid_data)
_NM = len(MODEL_PARAMS)


# ---------------------------------------------------------------------------
# stencils of the staggered grid
def staggered_weights(order: int, dx: float):
    """Offsets and weights of Grad (cells -> face f+1/2) and I (interpolation to faces).

    Returns ``mlo, grad, interp``: face ``f`` uses cells ``f + mlo + m``.
    """
    if order == 2:
        return 0, np.array([-1.0, 1.0]) / dx, np.array([0.5, 0.5])
    if order == 4:
        return -1, np.array([1.0, -27.0, 27.0, -1.0]) / (24.0 * dx), np.array([-1.0, 9.0, 9.0, -1.0]) / 16.0
    raise ValueError(f"order must be 2 or 4, got {order}")


def laplacian_weights(grad: np.ndarray) -> np.ndarray:
    """Weights of ``G = Div Grad = -Grad^T Grad`` at offsets ``-w..w`` (w = len(grad) - 1)."""
    return -np.correlate(grad, grad, mode="full")


def laplacian_symbol(n: int, dx: float, order: int) -> np.ndarray:
    """Eigenvalues of ``-G`` for the real-FFT modes: the discrete stand-in for q^2."""
    _, grad, _ = staggered_weights(order, dx)
    g = laplacian_weights(grad)
    w = (g.size - 1) // 2
    theta = 2 * np.pi * np.arange(n // 2 + 1) / n
    return -np.real(sum(g[w + o] * np.exp(1j * o * theta) for o in range(-w, w + 1)))


@kernel
def cell_index(j, n, reflect):
    """Cell read by a stencil at cell offset ``j``: periodic wrap, or the even mirror image.

    Valid for ``-n <= j < 2n`` (stencils are narrower than the grid); a wrap
    by comparison, not ``j % n``: an integer division in the innermost loops
    of the stencils would cost more than the arithmetic it indexes.
    """
    if reflect:
        return reflect_index(j, n)
    if j < 0:
        return j + n
    if j >= n:
        return j - n
    return j


@kernel
def face_index(f, n, reflect):
    """(slot, sign) of face ``f`` (face f lies between cells f and f + 1).

    Periodic: slot ``f mod n``, sign 1. No-flux: the walls are faces -1 and
    n - 1 (sign 0: nothing flows through them); beyond them the odd mirror
    images, ``F[-2 - f] = -F[f]`` and ``F[2n - 2 - f] = -F[f]``. Valid for
    ``-n <= f < 2n``.
    """
    if reflect:
        if f == -1 or f == n - 1:
            return 0, 0.0
        if f < -1:
            return -2 - f, -1.0
        if f > n - 1:
            return 2 * n - 2 - f, -1.0
        return f, 1.0
    if f < 0:
        return f + n, 1.0
    if f >= n:
        return f - n, 1.0
    return f, 1.0


def _stencil_matrices(n, mlo, grad, interp, g, reflect):
    """Dense Grad, I (cells -> faces), Div (faces -> cells) and G (the stencil) through the kernels' index maps."""
    Gr, In, Dv, G = (np.zeros((n, n)) for _ in range(4))
    wg = (g.size - 1) // 2
    for f in range(n):
        for m in range(grad.size):
            c = cell_index(f + mlo + m, n, reflect)
            Gr[f, c] += grad[m]
            In[f, c] += interp[m]
            slot, sign = face_index(f - mlo - m, n, reflect)  # the faces Div reads at cell f
            Dv[f, slot] -= sign * grad[m]
        for o in range(-wg, wg + 1):
            G[f, cell_index(f + o, n, reflect)] += g[wg + o]
    return Gr, In, Dv, G


# Grid data in the parameter vector, after the model parameters: a header (_DX.._HM), the start of
# each block of _BLOCKS (absolute indices into p), then the blocks (see _grid_data).
_DX, _MLO, _MS, _N, _WG, _HROWS, _HM = range(7)
_BLOCKS = ("grad", "interp", "g", "trg", "dgh", "ca", "cg", "hlu", "hz", "hck")
_GRAD, _INTERP, _G, _TRG, _DGH, _CA, _CG, _HLU, _HZ, _HCK = range(len(_BLOCKS))
_OFFSETS = _NM + 7


def _grid_data(v) -> np.ndarray:
    """Header, block offsets and blocks: grad, interp (ms each), g (2wg+1), trG, dgh (n), ca, cg (n ms),
    and the factors of the Helmholtz matrix 1 - G (hlu, hz, hck; empty without viscosity).

    trG, dgh, ca, cg are for the exact divergence: the trace of the stencil G,
    the diagonal of Div Grad H (H = (1 - G)^{-1}, H = 1 without viscosity),
    and per cell i and stencil entry m the sign-carrying entries of I and of
    Grad H at (face read by Div, cell i). The Helmholtz matrix depends on the
    grid only, so it is factored here once (banded LU, and for periodic cells
    the Woodbury corner correction), not in every kernel call; the factors
    travel in the parameter vector, an argument, so numba's disk cache keys
    stay the same (see solvers/jit.py).
    """
    n, dx, order = v["n"], v["length"] / v["n"], v["order"]
    reflect = BOUNDARY_CONDITIONS[v["bc"]]
    mlo, grad, interp = staggered_weights(order, dx)
    g = laplacian_weights(grad)
    wg = (g.size - 1) // 2
    Gr, In, Dv, G = _stencil_matrices(n, mlo, grad, interp, g, reflect)
    GH = Gr @ np.linalg.inv(np.eye(n) - G) if v["viscosity"] else Gr
    dgh = np.einsum("if,fi->i", Dv, GH)
    ca = np.zeros((n, grad.size))
    cg = np.zeros((n, grad.size))
    for i in range(n):
        for m in range(grad.size):
            slot, sign = face_index(i - mlo - m, n, reflect)
            ca[i, m] = sign * In[slot, i]
            cg[i, m] = sign * GH[slot, i]
    if v["viscosity"]:
        fac = reflected_banded_factor_masked if reflect else cyclic_banded_factor_masked
        hlu, hz, hck = fac(np.ones(n), -1.0, g, np.zeros(0))  # plain Python, once per system
    else:
        hlu, hz, hck = np.zeros((0, 2 * wg + 1)), np.zeros((0, 0)), np.zeros((0, 0))
    blocks = [grad, interp, g, [np.trace(G)], dgh, ca.ravel(), cg.ravel(), hlu.ravel(), hz.ravel(), hck.ravel()]
    head = [dx, mlo, grad.size, n, wg, hlu.shape[0], hz.shape[1]]
    offsets, start = [], _OFFSETS + len(blocks)
    for b in blocks:
        offsets.append(start)
        start += len(b)
    return np.concatenate([head, offsets, *[np.asarray(b, dtype=float) for b in blocks]])


@kernel
def _grid(p):
    """n, mlo, ms, wg: cells, first cell offset of a face stencil, its width, half-width of G."""
    return int(p[_NM + _N]), int(p[_NM + _MLO]), int(p[_NM + _MS]), int(p[_NM + _WG])


@kernel
def _block(p, b, size):
    start = int(p[_OFFSETS + b])
    return p[start: start + size]


@kernel
def _stencils(p):
    """grad, interp (cells -> faces) and g (the stencil of G)."""
    n, mlo, ms, wg = _grid(p)
    return _block(p, _GRAD, ms), _block(p, _INTERP, ms), _block(p, _G, 2 * wg + 1)


@kernel
def _trace_data(p):
    """trG, dgh, ca, cg (see _grid_data)."""
    n, mlo, ms, wg = _grid(p)
    return (p[int(p[_OFFSETS + _TRG])], _block(p, _DGH, n), _block(p, _CA, n * ms),
            _block(p, _CG, n * ms))


@kernel
def _helmholtz(p):
    """The precomputed factors (lu, z, ck) of 1 - G, in the layout of solvers.banded."""
    n, mlo, ms, wg = _grid(p)
    rows, m, width = int(p[_NM + _HROWS]), int(p[_NM + _HM]), 2 * wg + 1
    return (_block(p, _HLU, rows * width).reshape((rows, width)), _block(p, _HZ, rows * m).reshape((rows, m)),
            _block(p, _HCK, m * m).reshape((m, m)))


# ---------------------------------------------------------------------------
# flat passes over the interior rows: 1-D views of C-ordered (rows, k) blocks, one loop for all rows
# (a loop per row pays its setup, about 10 ns, per row; and measured, a loop indexing x[q - k] was not
# vectorised where the same loop over the offset view x[k:] indexed by q alone was)
@kernel
def _sum2(dst, a, b, wa, wb, count):
    for q in range(count):
        dst[q] = wa * a[q] + wb * b[q]


@kernel
def _sum4(dst, a, b, c, d, wa, wb, wc, wd, count):
    for q in range(count):
        dst[q] = wa * a[q] + wb * b[q] + wc * c[q] + wd * d[q]


@kernel
def _sum2_sub(dst, a, b, wa, wb, e, we, count):
    for q in range(count):
        dst[q] = (wa * a[q] + wb * b[q]) - we * e[q]


@kernel
def _sum4_sub(dst, a, b, c, d, wa, wb, wc, wd, e, we, count):
    for q in range(count):
        dst[q] = (wa * a[q] + wb * b[q] + wc * c[q] + wd * d[q]) - we * e[q]


@kernel
def _scaled_sum3(dst, x, k, g, s, count):
    """dst[q] = s * (g0 x[q] + g1 x[q + k] + g2 x[q + 2k])."""
    x1, x2 = x[k:], x[2 * k:]
    g0, g1, g2 = g[0], g[1], g[2]
    for q in range(count):
        dst[q] = s * (g0 * x[q] + g1 * x1[q] + g2 * x2[q])


@kernel
def _scaled_sum7(dst, x, k, g, s, count):
    """dst[q] = s * sum_o g_o x[q + o k], o = 0..6."""
    x1, x2, x3, x4, x5, x6 = x[k:], x[2 * k:], x[3 * k:], x[4 * k:], x[5 * k:], x[6 * k:]
    g0, g1, g2, g3, g4, g5, g6 = g[0], g[1], g[2], g[3], g[4], g[5], g[6]
    for q in range(count):
        dst[q] = s * (g0 * x[q] + g1 * x1[q] + g2 * x2[q] + g3 * x3[q] + g4 * x4[q] + g5 * x5[q] + g6 * x6[q])


@kernel
def _copy(dst, src, count):
    for q in range(count):
        dst[q] = src[q]


# ---------------------------------------------------------------------------
# kernels (built per effect combination)
@functools.lru_cache(maxsize=None)
def make_kernels(reflect, viscosity, saturation, mesh_feedback, advection, diffusion, turnover, strain_unbinding):
    """Kernels of the elastomer for one boundary condition (``reflect``: no-flux) and one
    combination of effects (flags fixed at compile time).

    Layout and speed. A block of k tangent vectors is (2n, k) in C order (the
    eps rows, then the rho rows); the state is the same with k = 1, so one
    set of field operators serves both. The operators work on flat 1-D views
    with a row offset: the stencils over the interior rows are one loop over
    all of them (:func:`_sum4` and friends), the few rows next to the
    periodic seam or the walls go through the index maps. Banded sweeps,
    which run row after row, and the passes with a coefficient per row loop
    over the rows with the k vectors innermost. The eps rows of ``out`` hold
    the tangent stress until the last pass overwrites them. Tangent kernels
    return at once for k = 0. The Helmholtz matrix is factored once per
    system (:func:`_grid_data`), the implicit stage matrix once per stage:
    the fused kernels handed to :mod:`solvers.schemes.imex`
    (``explicit_all``: F_E, J_E V and tr J from one stress and Helmholtz
    solve; ``implicit_solve_pair``: the state's and the tangent's stage solve
    from one factorisation) give the IMEX stepper the same results as the
    protocol's kernels with that work shared.
    """

    @kernel
    def cell(j, n):
        return cell_index(j, n, reflect)

    @kernel
    def face(f, n):
        return face_index(f, n, reflect)

    @kernel
    def factor(d, a, stencil, keep):
        """Banded factors of diag(d) + a * stencil, on the periodic or mirrored cells."""
        if reflect:
            return reflected_banded_factor_masked(d, a, stencil, keep)
        return cyclic_banded_factor_masked(d, a, stencil, keep)

    @kernel
    def to_faces(X, xr, w, mlo, n, k, F, fr):
        """F[fr + f] = sum_m w_m X[xr + cell(f + mlo + m)] for the n faces (flat, rows of k)."""
        ms = w.size
        flo, fhi = -mlo, n - ms - mlo + 1  # faces whose cells need no index map
        cnt = (fhi - flo) * k
        dst = F[(fr + flo) * k:]
        b = (xr + flo + mlo) * k
        if ms == 4:
            _sum4(dst, X[b:], X[b + k:], X[b + 2 * k:], X[b + 3 * k:], w[0], w[1], w[2], w[3], cnt)
        else:
            _sum2(dst, X[b:], X[b + k:], w[0], w[1], cnt)
        for f in range(n):
            if flo <= f < fhi:
                continue
            for j in range(k):
                s = 0.0
                for m in range(ms):
                    s += w[m] * X[(xr + cell(f + mlo + m, n)) * k + j]
                F[(fr + f) * k + j] = s

    @kernel
    def div_cells(F, fr, g, mlo, n, k, sc, O, orow, E, erow, c):
        """O[orow + i] = sc * sum_m sign_m g_m F[fr + face(i - mlo - m)] - c E[erow + i] (flat, rows of k).

        With sc = -1 this is Div F (``Div = -Grad^T``); the face signs are 0 at
        a no-flux wall and -1 for a mirrored face. ``c == 0`` leaves out E.
        """
        ms = g.size
        ilo, ihi = ms - 1 + mlo, n - 1 + mlo  # cells whose faces need no index map (nor a wall)
        cnt = (ihi - ilo) * k
        dst = O[(orow + ilo) * k:]
        b = (fr + ilo - mlo) * k
        w0, w1 = sc * g[0], sc * g[1]
        if ms == 4:
            w2, w3 = sc * g[2], sc * g[3]
            if c != 0.0:
                _sum4_sub(dst, F[b:], F[b - k:], F[b - 2 * k:], F[b - 3 * k:], w0, w1, w2, w3,
                          E[(erow + ilo) * k:], c, cnt)
            else:
                _sum4(dst, F[b:], F[b - k:], F[b - 2 * k:], F[b - 3 * k:], w0, w1, w2, w3, cnt)
        else:
            if c != 0.0:
                _sum2_sub(dst, F[b:], F[b - k:], w0, w1, E[(erow + ilo) * k:], c, cnt)
            else:
                _sum2(dst, F[b:], F[b - k:], w0, w1, cnt)
        for i in range(n):
            if ilo <= i < ihi:
                continue
            for j in range(k):
                s = 0.0
                for m in range(ms):
                    f, sign = face(i - mlo - m, n)
                    s += (sc * sign * g[m]) * F[(fr + f) * k + j]
                if c != 0.0:
                    s -= c * E[(erow + i) * k + j]
                O[(orow + i) * k + j] = s

    @kernel
    def apply_g(X, xr, g, n, k, s, O, orow):
        """O[orow + i] = s * sum_o g_o X[xr + cell(i + o)], o = -wg..wg (flat, rows of k)."""
        wg = (g.size - 1) // 2
        cnt = (n - 2 * wg) * k
        dst = O[(orow + wg) * k:]
        src = X[xr * k:]
        if wg == 3:
            _scaled_sum7(dst, src, k, g, s, cnt)
        else:
            _scaled_sum3(dst, src, k, g, s, cnt)
        for i in range(n):
            if wg <= i < n - wg:
                continue
            for j in range(k):
                t = 0.0
                for o in range(-wg, wg + 1):
                    t += g[wg + o] * X[(xr + cell(i + o, n)) * k + j]
                O[(orow + i) * k + j] = s * t

    @kernel
    def chi(e, p):
        """chi(eps) and d chi / d eps."""
        if mesh_feedback:
            c = p[3]
            x = c * e
            val = p[4] - p[5] * x + 0.5 * p[6] * x * x - p[7] * x * x * x / 6.0
            der = c * (-p[5] + p[6] * x - 0.5 * p[7] * x * x)
            return val, der
        return p[4], 0.0

    @kernel
    def stress0_partials(eps, rho, p, s0, ds_de, ds_dr):
        """sigma0 and its pointwise partial derivatives."""
        elastic = p[0] - p[3] * p[3]
        z1, z2 = p[1], p[2]
        for i in range(eps.size):
            ch, dch = chi(eps[i], p)
            if saturation:
                sat = 1.0 / (1.0 + z2 * rho[i])
                s0[i] = elastic * eps[i] + z1 * rho[i] * ch * sat
                ds_de[i] = elastic + z1 * rho[i] * dch * sat
                ds_dr[i] = z1 * ch * sat * sat
            else:
                s0[i] = elastic * eps[i] + z1 * rho[i] * ch
                ds_de[i] = elastic + z1 * rho[i] * dch
                ds_dr[i] = z1 * ch

    @kernel
    def helmholtz_vector(s, p):
        """sigma from sigma0 in place: (1 - G) sigma = sigma0 (precomputed factors)."""
        if viscosity:
            lu, z, ck = _helmholtz(p)
            cyclic_banded_solve_vector(lu, z, ck, s)

    @kernel
    def state_faces(s, rho, p, v, rf):
        """v = Grad sigma and, with advection, rf = I(rho) on the faces."""
        n, mlo, ms, wg = _grid(p)
        grad, interp, g = _stencils(p)
        to_faces(s, 0, grad, mlo, n, 1, v, 0)
        if advection:
            to_faces(rho, 0, interp, mlo, n, 1, rf, 0)

    @kernel
    def kappa(e, p):
        if strain_unbinding:
            return p[9] * math.exp(p[10] * e)
        return p[9]

    @kernel
    def state_part(y, p, work):
        """The state's pieces that the explicit kernels share, in work (5n): sigma0's partial
        derivatives de, dr (rows 1, 2), and with advection or for the rhs the face velocity
        v = Grad sigma and rf = I(rho) (rows 3, 4; row 0 holds sigma)."""
        n = y.size // 2
        s, de, dr, v, rf = work[:n], work[n:2 * n], work[2 * n:3 * n], work[3 * n:4 * n], work[4 * n:]
        stress0_partials(y[:n], y[n:], p, s, de, dr)
        helmholtz_vector(s, p)
        state_faces(s, y[n:], p, v, rf)

    @kernel
    def explicit_from(y, p, work, out):
        """F_E(y) from the state's pieces (state_part)."""
        n, mlo, ms, wg = _grid(p)
        grad, interp, g = _stencils(p)
        faces = work[3 * n:]  # v, then I(rho) v over rf (not needed after this)
        div_cells(faces, 0, grad, mlo, n, 1, -1.0, out, 0, y, 0, 0.0)  # d eps/dt = Div v
        if advection:
            for f in range(n):
                faces[n + f] *= faces[f]
            div_cells(faces, n, grad, mlo, n, 1, 1.0, out, n, y, 0, 0.0)  # -Div(I(rho) v)
        else:
            for i in range(n):
                out[n + i] = 0.0
        if turnover:
            c = p[3]
            for i in range(n):
                out[n + i] += 1.0 - c * y[i]

    @kernel
    def divergence_from(y, p, work):
        """tr J, exactly, from the state's pieces (see _grid_data for the precomputed ones)."""
        n, mlo, ms, wg = _grid(p)
        grad, interp, g = _stencils(p)
        trg, dgh, ca, cg = _trace_data(p)
        de, dr, v, rf = work[n:2 * n], work[2 * n:3 * n], work[3 * n:4 * n], work[4 * n:]
        total = 0.0
        for i in range(n):
            total += dgh[i] * de[i]
        if advection:
            for i in range(n):
                for m in range(ms):
                    f = face(i - mlo - m, n)[0]
                    total += grad[m] * (ca[i * ms + m] * v[f] + rf[f] * cg[i * ms + m] * dr[i])
        if diffusion:
            total += p[8] * trg
        if turnover:
            for i in range(n):
                total -= kappa(y[i], p)
        return total

    @kernel
    def tangent_from(y, p, work, V, out):
        """J_E(y) V from the state's pieces (state_part)."""
        n, mlo, ms, wg = _grid(p)
        k = V.shape[1]
        grad, interp, g = _stencils(p)
        de, dr, v, rf = work[n:2 * n], work[2 * n:3 * n], work[3 * n:4 * n], work[4 * n:]
        # tangent of sigma0, then of sigma (one banded solve for all k), in the eps rows of out
        for i in range(n):
            a = de[i]
            b = dr[i]
            for j in range(k):
                out[i, j] = a * V[i, j] + b * V[n + i, j]
        if viscosity:
            lu, z, ck = _helmholtz(p)
            cyclic_banded_solve_rows(lu, z, ck, out, 0)
        # faces: rows f: d v = Grad d sigma; rows n + f: d(I(rho) v) = v I(d rho) + I(rho) d v
        F = np.empty((2 * n if advection else n, k))
        Ff, Of, Vf = F.reshape(F.size), out.reshape(out.size), V.reshape(V.size)
        to_faces(Of, 0, grad, mlo, n, k, Ff, 0)
        if advection:
            w0, w1 = interp[0], interp[1]
            w2 = interp[2] if ms == 4 else 0.0
            w3 = interp[3] if ms == 4 else 0.0
            for f in range(n):
                c0 = n + cell(f + mlo, n)
                c1 = n + cell(f + mlo + 1, n)
                vf, rff = v[f], rf[f]
                if ms == 4:
                    c2 = n + cell(f + mlo + 2, n)
                    c3 = n + cell(f + mlo + 3, n)
                    for j in range(k):
                        F[n + f, j] = vf * (w0 * V[c0, j] + w1 * V[c1, j] + w2 * V[c2, j] + w3 * V[c3, j]) + rff * F[f, j]
                else:
                    for j in range(k):
                        F[n + f, j] = vf * (w0 * V[c0, j] + w1 * V[c1, j]) + rff * F[f, j]
        # cells: d eps/dt = Div d v; d rho/dt = -Div d(I(rho) v) - c d eps
        c = p[3] if turnover else 0.0
        div_cells(Ff, 0, grad, mlo, n, k, -1.0, Of, 0, Vf, 0, 0.0)
        if advection:
            div_cells(Ff, n, grad, mlo, n, k, 1.0, Of, n, Vf, 0, c)
        else:
            for q in range(n * k):
                Of[n * k + q] = -c * Vf[q]

    @kernel
    def explicit(y, p, out):
        work = np.empty(5 * (y.size // 2))
        state_part(y, p, work)
        explicit_from(y, p, work, out)

    @kernel
    def explicit_tangent(y, p, V, out):
        if V.shape[1] == 0:
            return
        work = np.empty(5 * (y.size // 2))
        state_part(y, p, work)
        tangent_from(y, p, work, V, out)

    @kernel
    def divergence(y, p):
        work = np.empty(5 * (y.size // 2))
        state_part(y, p, work)
        return divergence_from(y, p, work)

    @kernel
    def explicit_all(y, p, out, V, Vout, with_divergence):
        """explicit(y, p, out), explicit_tangent(y, p, V, Vout) and, if asked, divergence(y, p) (returned;
        else 0): the state's stress, Helmholtz solve and faces computed once for the three."""
        work = np.empty(5 * (y.size // 2))
        state_part(y, p, work)
        total = divergence_from(y, p, work) if with_divergence else 0.0
        if V.shape[1] > 0:
            tangent_from(y, p, work, V, Vout)
        explicit_from(y, p, work, out)
        return total

    @kernel
    def implicit(y, p, out):
        n, mlo, ms, wg = _grid(p)
        grad, interp, g = _stencils(p)
        for i in range(n):
            out[i] = 0.0
        if diffusion:
            apply_g(y, n, g, n, 1, p[8], out, n)
        else:
            for i in range(n):
                out[n + i] = 0.0
        if turnover:
            for i in range(n):
                out[n + i] -= kappa(y[i], p) * y[n + i]

    @kernel
    def implicit_rho(y, p, V, O, orow):
        """The rho rows of J_I V into the rows [orow, orow + n) of O ((rows, k))."""
        n, mlo, ms, wg = _grid(p)
        k = V.shape[1]
        grad, interp, g = _stencils(p)
        Of = O.reshape(O.size)
        if diffusion:
            apply_g(V.reshape(V.size), n, g, n, k, p[8], Of, orow)
        else:
            for q in range(n * k):
                Of[orow * k + q] = 0.0
        if turnover:
            for i in range(n):
                kap = kappa(y[i], p)
                r = orow + i
                if strain_unbinding:
                    cross = p[10] * kap * y[n + i]
                    for j in range(k):
                        O[r, j] = (O[r, j] - kap * V[n + i, j]) - cross * V[i, j]
                else:
                    for j in range(k):
                        O[r, j] -= kap * V[n + i, j]

    @kernel
    def implicit_tangent(y, p, V, out):
        n = y.size // 2
        k = V.shape[1]
        if k == 0:
            return
        Of = out.reshape(out.size)
        for q in range(n * k):
            Of[q] = 0.0
        implicit_rho(y, p, V, out, n)

    @kernel
    def kappas(eps, p, kap):
        for i in range(eps.size):
            kap[i] = kappa(eps[i], p)

    @kernel
    def implicit_factor(kap, p, hg, keep):
        """Factors of (1 + hg kappa) - hg D G, the rho block of each stage solve
        (truncated to the cells where ``keep`` is 1, if ``keep`` is not empty).

        Without diffusion the block is diagonal and is factored as a band of
        half-width 0 (no banded sweep, no corner correction); without
        diffusion and turnover it is the identity: not factored, and
        :func:`rho_solve_rows` / :func:`rho_solve_vector` leave the rho rows as they are.
        """
        n = kap.size
        if not (diffusion or turnover):
            return np.zeros((0, 1)), np.zeros((0, 0)), np.zeros((0, 0))
        d = np.ones(n)
        if turnover:
            for i in range(n):
                d[i] = 1.0 + hg * kap[i]
        if diffusion:
            return factor(d, -hg * p[8], _stencils(p)[2], keep)
        return factor(d, 0.0, np.zeros(1), keep)

    @kernel
    def rho_solve_rows(lu, z, ck, B, r0):
        """The rho block's stage solve on rows [r0, r0 + n) of B, with the factors of implicit_factor."""
        if diffusion or turnover:
            cyclic_banded_solve_rows(lu, z, ck, B, r0)

    @kernel
    def rho_solve_vector(lu, z, ck, b):
        if diffusion or turnover:
            cyclic_banded_solve_vector(lu, z, ck, b)

    @kernel
    def tangent_stage_solve(Y, p, hg, kap, lu, z, ck, R, out):
        """dY with dY - hg J_I(Y) dY = R, given the factors of the stage matrix at Y: eps rows
        unchanged, rho rows (1 + hg kappa - hg D G) drho = R_rho - hg alpha kappa rho R_eps."""
        n = Y.size // 2
        k = R.shape[1]
        Of, Rf = out.reshape(out.size), R.reshape(R.size)
        _copy(Of, Rf, n * k)
        if turnover and strain_unbinding:
            for i in range(n):
                cf = hg * p[10] * kap[i] * Y[n + i]
                for j in range(k):
                    out[n + i, j] = R[n + i, j] - cf * R[i, j]
        else:
            _copy(Of[n * k:], Rf[n * k:], n * k)
        rho_solve_rows(lu, z, ck, out, n)

    @kernel
    def state_stage_solve(r, p, hg, out):
        """The state's stage solve; returns the rates and the factors for a tangent solve to reuse."""
        n = r.size // 2
        kap = np.empty(n)
        if turnover:
            kappas(r[:n], p, kap)
        lu, z, ck = implicit_factor(kap, p, hg, np.zeros(0))
        for i in range(2 * n):
            out[i] = r[i]
        rho_solve_vector(lu, z, ck, out[n:])
        return kap, lu, z, ck

    @kernel
    def implicit_solve(r, p, hg, out):
        state_stage_solve(r, p, hg, out)

    @kernel
    def implicit_solve_tangent(Y, p, hg, R, out, mask):
        n = Y.size // 2
        k = R.shape[1]
        if k == 0:
            return
        kap = np.empty(n)
        if turnover:
            kappas(Y[:n], p, kap)
        lu, z, ck = implicit_factor(kap, p, hg, mask[n:] if mask.size > 0 else mask)
        tangent_stage_solve(Y, p, hg, kap, lu, z, ck, R, out)

    @kernel
    def implicit_solve_pair(r, p, hg, out, R, Rout, mask):
        """implicit_solve(r, p, hg, out), then implicit_solve_tangent(out, p, hg, R, Rout, mask), with
        one kappa per cell and one factorisation (the stage matrix depends on eps, which the solve
        copies from r); a subsystem mask truncates the tangent's matrix, factored apart."""
        n = r.size // 2
        k = R.shape[1]
        kap, lu, z, ck = state_stage_solve(r, p, hg, out)
        if k == 0:
            return
        if mask.size > 0:
            lu, z, ck = implicit_factor(kap, p, hg, mask[n:])
        tangent_stage_solve(out, p, hg, kap, lu, z, ck, R, Rout)

    @kernel
    def rhs(y, p, out):
        explicit(y, p, out)
        tmp = np.empty(y.size)
        implicit(y, p, tmp)
        for i in range(y.size):
            out[i] += tmp[i]

    @kernel
    def tangent(y, p, V, out):
        explicit_tangent(y, p, V, out)
        n = y.size // 2
        k = V.shape[1]
        if k > 0:
            tmp = np.empty((n, k))
            implicit_rho(y, p, V, tmp, 0)
            for i in range(n):
                for j in range(k):
                    out[n + i, j] += tmp[i, j]

    return dict(
        rhs=rhs, tangent=tangent, divergence=divergence, explicit=explicit,
        explicit_tangent=explicit_tangent, implicit=implicit, implicit_tangent=implicit_tangent,
        implicit_solve=implicit_solve, implicit_solve_tangent=implicit_solve_tangent,
        fused_explicit=explicit_all, fused_stage_solve=implicit_solve_pair,
    )


def parameter_vector(v) -> np.ndarray:
    return np.concatenate([[float(v[name]) for name in MODEL_PARAMS], _grid_data(v)])


def _kernels(v):
    from stchaos.errors import InputError

    wmin = 8 if v["order"] == 2 else 16
    if v["n"] < wmin:
        raise InputError(f"elastomer needs n >= {wmin} at order {v['order']}")
    flags = tuple(bool(v[e]) for e in EFFECTS)
    kern = make_kernels(BOUNDARY_CONDITIONS[v["bc"]], *flags)
    return Kernels("flow", 2 * v["n"], params=parameter_vector(v), n_fields=2, **kern)


# ---------------------------------------------------------------------------
# NumPy reference: dense operators, written independently of the kernels
def _periodic_operators(n, dx, order):
    mlo, grad, interp = staggered_weights(order, dx)
    Gr = np.zeros((n, n))
    In = np.zeros((n, n))
    for f in range(n):
        for m in range(grad.size):
            Gr[f, (f + mlo + m) % n] += grad[m]
            In[f, (f + mlo + m) % n] += interp[m]
    return Gr, In, -Gr.T


def _operators(v):
    n, dx = v["n"], v["length"] / v["n"]
    if v["bc"] == "periodic":
        Gr, In, Dv = _periodic_operators(n, dx, v["order"])
    else:
        # no-flux: the periodic operators of the mirror-doubled domain (2n cells, face f between cells
        # f and f + 1), applied to even cell data and odd face data (walls: faces n - 1 and 2n - 1)
        Gr2, In2, Dv2 = _periodic_operators(2 * n, dx, v["order"])
        even = np.vstack([np.eye(n), np.eye(n)[::-1]])
        odd = np.zeros((2 * n, n))
        for f in range(n - 1):
            odd[f, f] = 1.0
            odd[2 * n - 2 - f, f] = -1.0
        Gr, In, Dv = (Gr2 @ even)[:n], (In2 @ even)[:n], (Dv2 @ odd)[:n]
    Lap = Dv @ Gr
    H = np.linalg.inv(np.eye(n) - Lap) if v["viscosity"] else np.eye(n)
    return Gr, In, Dv, Lap, H


def _chi_ref(e, v):
    if not v["mesh_feedback"]:
        return np.full_like(e, v["chi0"]), np.zeros_like(e)
    c = v["c"]
    val = v["chi0"] - c * v["chi1"] * e + c**2 * v["chi2"] / 2 * e**2 - c**3 * v["chi3"] / 6 * e**3
    der = -c * v["chi1"] + c**2 * v["chi2"] * e - c**3 * v["chi3"] / 2 * e**2
    return val, der


def _sigma0_ref(eps, rho, v):
    ch, dch = _chi_ref(eps, v)
    sat = 1.0 / (1.0 + v["zeta2"] * rho) if v["saturation"] else np.ones_like(rho)
    s0 = (v["B"] - v["c"] ** 2) * eps + v["zeta1"] * rho * ch * sat
    ds_de = (v["B"] - v["c"] ** 2) + v["zeta1"] * rho * dch * sat
    ds_dr = v["zeta1"] * ch * sat**2
    return s0, ds_de, ds_dr


def _kappa_ref(eps, v):
    return v["k"] * np.exp(v["alpha"] * eps) if v["strain_unbinding"] else np.full_like(eps, v["k"])


def rhs_reference(y, v):
    n = v["n"]
    eps, rho = y[:n], y[n:]
    Gr, In, Dv, Lap, H = _operators(v)
    s0, _, _ = _sigma0_ref(eps, rho, v)
    vel = Gr @ (H @ s0)
    deps = Dv @ vel
    drho = np.zeros(n)
    if v["advection"]:
        drho -= Dv @ ((In @ rho) * vel)
    if v["diffusion"]:
        drho += v["D"] * (Lap @ rho)
    if v["turnover"]:
        drho += 1.0 - v["c"] * eps - _kappa_ref(eps, v) * rho
    return np.concatenate([deps, drho])


def jacobian_reference(y, v):
    n = v["n"]
    eps, rho = y[:n], y[n:]
    Gr, In, Dv, Lap, H = _operators(v)
    s0, ds_de, ds_dr = _sigma0_ref(eps, rho, v)
    vel = Gr @ (H @ s0)
    dvel_de = Gr @ H @ np.diag(ds_de)
    dvel_dr = Gr @ H @ np.diag(ds_dr)
    J = np.zeros((2 * n, 2 * n))
    J[:n, :n] = Dv @ dvel_de
    J[:n, n:] = Dv @ dvel_dr
    if v["advection"]:
        rf = In @ rho
        J[n:, :n] -= Dv @ (np.diag(rf) @ dvel_de)
        J[n:, n:] -= Dv @ (np.diag(vel) @ In + np.diag(rf) @ dvel_dr)
    if v["diffusion"]:
        J[n:, n:] += v["D"] * Lap
    if v["turnover"]:
        kap = _kappa_ref(eps, v)
        J[n:, :n] += np.diag(-v["c"] - (v["alpha"] * kap * rho if v["strain_unbinding"] else np.zeros(n)))
        J[n:, n:] -= np.diag(kap)
    return J


def homogeneous_state(v) -> np.ndarray:
    """eps = 0, rho = 1/k (with turnover; without it, rho = 1/k is kept as the mean)."""
    return np.concatenate([np.zeros(v["n"]), np.full(v["n"], 1.0 / v["k"])])


def _initial(v, rng):
    y = homogeneous_state(v)
    y += v["noise"] * rng.standard_normal(y.size)
    n = v["n"]
    y[:n] -= y[:n].mean()  # the mean strain is conserved: start it at zero
    return y


def ill_posed_cells(v: dict, y: np.ndarray) -> np.ndarray:
    """Cells where, without viscosity, short waves grow at a rate ~ q^2 (the equations are ill-posed there).

    Without viscosity ``v = d sigma0 / dx``, and a perturbation ``exp(iqx)``
    of large q about the local state evolves as ``-q^2 P`` with the
    principal symbol ``P = [[a, b], [-rho a, D - rho b]]`` (advection on; its
    second row is ``[0, D]`` without), ``a = d sigma0 / d eps`` and ``b = d
    sigma0 / d rho`` at the cell: at the homogeneous state, the q^2 terms of
    docs/model.md's M(q) with ``h = q^2``. Growth needs an eigenvalue of ``-P``
    with positive real part: ``det P < 0`` or ``trace P < 0``. With
    viscosity (``h = q^2 / (1 + q^2)`` is bounded) no cell is ill-posed.
    Returns a boolean array over the cells (all False with viscosity).
    """
    n = v["n"]
    if v["viscosity"]:
        return np.zeros(n, dtype=bool)
    eps, rho = np.asarray(y[:n], dtype=float), np.asarray(y[n:2 * n], dtype=float)
    _, a, b = _sigma0_ref(eps, rho, v)
    D = v["D"] if v["diffusion"] else 0.0
    if v["advection"]:
        trace, det = a + D - rho * b, a * D
    else:
        trace, det = a + D, a * D
    return np.isfinite(a) & np.isfinite(b) & ((det < 0) | (trace < 0))


def stable_step(v: dict, y: np.ndarray) -> float:
    """A step size RK4 could take at state ``y``: 2.5 over the fastest local rate; 0 where none would do.

    The rates: the local unbinding rate ``k exp(alpha eps)`` (its largest value
    on the grid), the diffusive rate ``4 D / dx^2`` and, without viscosity, the
    elastic rate ``4 |B| / dx^2``; 1 at the least. 0 when the state has an
    ill-posed cell (:func:`ill_posed_cells`): there the grid's shortest waves
    grow fastest, and a smaller step only follows them further.
    """
    n = v["n"]
    dx = v["length"] / n
    if np.all(np.isfinite(y)) and ill_posed_cells(v, y).any():
        return 0.0
    rates = [1.0]
    eps = y[:n][np.isfinite(y[:n])]
    if v["turnover"] and eps.size:
        rates.append(v["k"] * math.exp(min(700.0, v["alpha"] * float(eps.max() if v["alpha"] > 0 else eps.min())))
                     if v["strain_unbinding"] else v["k"])
    if v["diffusion"]:
        rates.append(4.0 * v["D"] / dx**2)
    if not v["viscosity"]:
        rates.append(4.0 * abs(v["B"]) / dx**2)
    return 2.5 / max(rates)


SPEC = SystemSpec(
    name="elastomer",
    grid_fields=True,
    description="renewable active elastomer (strain eps, bound myosin rho), 1D finite differences, periodic or no-flux",
    kind="flow",
    params=(
        Param("B", 2.0, "bulk modulus"),
        Param("zeta1", 4.25, "active stress scale"),
        Param("zeta2", 0.215, "active stress saturation"),
        Param("c", 0.1, "mesh-density coupling"),
        Param("chi0", 1.0), Param("chi1", 1.0), Param("chi2", 0.01), Param("chi3", -0.001),
        Param("D", 1.0, "myosin diffusion", minimum=0.0),
        Param("k", 0.2, "unbinding rate at rest", positive=True),
        Param("alpha", 3.0, "strain sensitivity of unbinding (>0 catch, <0 slip bond)"),
        Param("length", 30.0, "domain length", positive=True),
        Param("n", 256, "grid cells", kind=int, minimum=8),
        Param("order", 2, "accuracy order of the stencils", kind=int, choices=(2, 4)),
        Param("bc", "periodic", "boundary condition (no-flux: no myosin flux, clamped mesh u = 0 at the walls)",
              kind=str, choices=tuple(BOUNDARY_CONDITIONS)),
        Param("noise", 0.01, "amplitude of the initial random perturbation", minimum=0.0),
        *(Param(name, True, f"effect; off: {off}", kind=bool) for name, off in EFFECTS.items()),
    ),
    numerics=Numerics(scheme="imex", dt=2e-3, t_transient=200.0, t_align=50.0, t_total=500.0,
                      qr_time=0.1, exponents=16),
    make_kernels=_kernels,
    initial_state=_initial,
    rhs_reference=rhs_reference,
    jacobian_reference=jacobian_reference,
    field_names=("eps", "rho"),
    stable_step=stable_step,
    references="docs/model.md",
)
