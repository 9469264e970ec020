"""The renewable active elastomer (../shared/MODEL.md), finite differences in flux form.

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
homogeneous state has exactly MODEL.md's M(q) with q^2 replaced by the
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
   specified in ../shared/MODEL.md.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from solvers.banded import (cyclic_banded_factor_masked, cyclic_banded_solve, reflect_index,
                            reflected_banded_factor_masked)
from solvers.jit import kernel
from solvers.system import Kernels

from .base import Numerics, Param, SystemSpec

#: effect name -> what switching it off does (MODEL.md, "Effects a scene may switch off")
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
    """Cell read by a stencil at cell offset ``j``: periodic wrap, or the even mirror image."""
    if reflect:
        return reflect_index(j, n)
    return j % n


@kernel
def face_index(f, n, reflect):
    """(slot, sign) of face ``f`` (face f lies between cells f and f + 1).

    Periodic: slot ``f mod n``, sign 1. No-flux: the walls are faces -1 and
    n - 1 (sign 0: nothing flows through them); beyond them the odd mirror
    images, ``F[-2 - f] = -F[f]`` and ``F[2n - 2 - f] = -F[f]``.
    """
    if reflect:
        if f == -1 or f == n - 1:
            return 0, 0.0
        if f < -1:
            return -2 - f, -1.0
        if f > n - 1:
            return 2 * n - 2 - f, -1.0
        return f, 1.0
    return f % n, 1.0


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


def _grid_data(v) -> np.ndarray:
    """[dx, mlo, ms, n, grad (ms), interp (ms), wg, g (2wg+1), trG, dgh (n), ca (n ms), cg (n ms)].

    The last four are for the exact divergence: the trace of the stencil G,
    the diagonal of Div Grad H (H = (1 - G)^{-1}, H = 1 without viscosity),
    and per cell i and stencil entry m the sign-carrying entries of I and of
    Grad H at (face read by Div, cell i).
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
    return np.concatenate([[dx, mlo, grad.size, n], grad, interp, [wg], g, [np.trace(G)], dgh,
                           ca.ravel(), cg.ravel()])


# ---------------------------------------------------------------------------
# kernels (built per effect combination)
@functools.lru_cache(maxsize=None)
def make_kernels(reflect, viscosity, saturation, mesh_feedback, advection, diffusion, turnover, strain_unbinding):
    """Kernels of the elastomer for one boundary condition (``reflect``: no-flux) and one
    combination of effects (flags fixed at compile time)."""

    @kernel
    def layout(p):
        base = _NM
        mlo = int(p[base + 1])
        ms = int(p[base + 2])
        n = int(p[base + 3])
        b = base + 4
        grad = p[b: b + ms]
        interp = p[b + ms: b + 2 * ms]
        wg = int(p[b + 2 * ms])
        b += 2 * ms + 1
        g = p[b: b + 2 * wg + 1]
        b += 2 * wg + 1
        trg = p[b]
        dgh = p[b + 1: b + 1 + n]
        b += 1 + n
        ca = p[b: b + n * ms]
        cg = p[b + n * ms: b + 2 * n * ms]
        return mlo, grad, interp, g, trg, dgh, ca, cg

    @kernel
    def cell(j, n):
        return cell_index(j, n, reflect)

    @kernel
    def factor(d, a, stencil, keep):
        """Banded factors of diag(d) + a * stencil, on the periodic or mirrored cells."""
        if reflect:
            return reflected_banded_factor_masked(d, a, stencil, keep)
        return cyclic_banded_factor_masked(d, a, stencil, keep)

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
    def stress0(eps, rho, p, s0, ds_de, ds_dr):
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
    def stress_terms(y, p):
        """Split the state; sigma0 as an (n, 1) column and its partial derivatives."""
        n = y.size // 2
        eps, rho = y[:n], y[n:]
        s0 = np.empty((n, 1))
        de = np.empty(n)
        dr = np.empty(n)
        stress0(eps, rho, p, s0[:, 0], de, dr)
        return n, eps, rho, s0, de, dr

    @kernel
    def total_stress(S, p):
        """sigma from sigma0, in place, for each column of S (n, k): (1 - G) sigma = sigma0."""
        if viscosity:
            g = layout(p)[3]
            lu, z, ck = factor(np.ones(S.shape[0]), -1.0, g, np.zeros(0))
            cyclic_banded_solve(lu, z, ck, S)

    @kernel
    def to_faces(X, mlo, w, out):
        """out[f, j] = sum_m w_m X[f + mlo + m, j] (cells -> faces)."""
        n, k = X.shape
        for f in range(n):
            for j in range(k):
                out[f, j] = 0.0
            for m in range(w.size):
                c = cell(f + mlo + m, n)
                wm = w[m]
                for j in range(k):
                    out[f, j] += wm * X[c, j]

    @kernel
    def div_add(F, mlo, grad, scale, out, col0):
        """out[i, col0 + j] += scale * Div F = -scale * sum_m grad_m F[i - mlo - m, j]."""
        n, k = F.shape
        for i in range(n):
            for m in range(grad.size):
                f, sign = face_index(i - mlo - m, n, reflect)
                if sign != 0.0:
                    gm = scale * sign * grad[m]
                    for j in range(k):
                        out[i, col0 + j] -= gm * F[f, j]

    @kernel
    def kappa(e, p):
        if strain_unbinding:
            return p[9] * math.exp(p[10] * e)
        return p[9]

    @kernel
    def explicit(y, p, out):
        n, eps, rho, s0, de, dr = stress_terms(y, p)
        mlo, grad, interp, g, trg, dgh, ca, cg = layout(p)
        total_stress(s0, p)
        v = np.empty((n, 1))
        to_faces(s0, mlo, grad, v)
        o = out.reshape((2 * n, 1))
        o[:, 0] = 0.0
        div_add(v, mlo, grad, 1.0, o[:n], 0)  # d eps/dt = Div v
        if advection:
            rf = np.empty((n, 1))
            to_faces(rho.reshape((n, 1)), mlo, interp, rf)
            for f in range(n):
                rf[f, 0] *= v[f, 0]
            div_add(rf, mlo, grad, -1.0, o[n:], 0)  # -Div(I(rho) v)
        if turnover:
            for i in range(n):
                out[n + i] += 1.0 - p[3] * eps[i]

    @kernel
    def explicit_tangent(y, p, V, out):
        n, eps, rho, s0, de, dr = stress_terms(y, p)
        k = V.shape[1]
        mlo, grad, interp, g, trg, dgh, ca, cg = layout(p)
        dS = np.empty((n, k))
        for i in range(n):
            for j in range(k):
                dS[i, j] = de[i] * V[i, j] + dr[i] * V[n + i, j]
        # one banded solve for the state stress and all tangent stresses
        both = np.empty((n, k + 1))
        both[:, 0] = s0[:, 0]
        both[:, 1:] = dS
        total_stress(both, p)
        faces = np.empty((n, k + 1))
        to_faces(both, mlo, grad, faces)  # v and dv
        for i in range(2 * n):
            for j in range(k):
                out[i, j] = 0.0
        div_add(faces[:, 1:], mlo, grad, 1.0, out[:n], 0)
        if advection:
            rf = np.empty((n, 1))
            to_faces(rho.reshape((n, 1)), mlo, interp, rf)
            drf = np.empty((n, k))
            to_faces(V[n:], mlo, interp, drf)
            for f in range(n):
                for j in range(k):
                    drf[f, j] = drf[f, j] * faces[f, 0] + rf[f, 0] * faces[f, 1 + j]
            div_add(drf, mlo, grad, -1.0, out[n:], 0)
        if turnover:
            for i in range(n):
                for j in range(k):
                    out[n + i, j] -= p[3] * V[i, j]

    @kernel
    def implicit(y, p, out):
        n = y.size // 2
        mlo, grad, interp, g, trg, dgh, ca, cg = layout(p)
        wg = (g.size - 1) // 2
        for i in range(n):
            out[i] = 0.0
            s = 0.0
            if diffusion:
                for o in range(-wg, wg + 1):
                    s += g[wg + o] * y[n + cell(i + o, n)]
                s *= p[8]
            if turnover:
                s -= kappa(y[i], p) * y[n + i]
            out[n + i] = s

    @kernel
    def implicit_tangent(y, p, V, out):
        n = y.size // 2
        k = V.shape[1]
        mlo, grad, interp, g, trg, dgh, ca, cg = layout(p)
        wg = (g.size - 1) // 2
        for i in range(n):
            kap = kappa(y[i], p)
            for j in range(k):
                out[i, j] = 0.0
                s = 0.0
                if diffusion:
                    for o in range(-wg, wg + 1):
                        s += g[wg + o] * V[n + cell(i + o, n), j]
                    s *= p[8]
                if turnover:
                    s -= kap * V[n + i, j]
                    if strain_unbinding:
                        s -= p[10] * kap * y[n + i] * V[i, j]
                out[n + i, j] = s

    @kernel
    def implicit_matrix(eps, p, hg, keep):
        """Factors of (1 + hg kappa(eps)) - hg D G, the rho block of each stage solve
        (truncated to the cells where ``keep`` is 1, if ``keep`` is not empty)."""
        n = eps.size
        mlo, grad, interp, g, trg, dgh, ca, cg = layout(p)
        d = np.ones(n)
        if turnover:
            for i in range(n):
                d[i] += hg * kappa(eps[i], p)
        scale = -hg * p[8] if diffusion else 0.0
        return factor(d, scale, g, keep)

    @kernel
    def implicit_solve(r, p, hg, out):
        n = r.size // 2
        for i in range(n):
            out[i] = r[i]
        lu, z, ck = implicit_matrix(r[:n], p, hg, np.zeros(0))
        b = np.empty((n, 1))
        b[:, 0] = r[n:]
        cyclic_banded_solve(lu, z, ck, b)
        out[n:] = b[:, 0]

    @kernel
    def implicit_solve_tangent(Y, p, hg, R, out, mask):
        n = Y.size // 2
        k = R.shape[1]
        lu, z, ck = implicit_matrix(Y[:n], p, hg, mask[n:] if mask.size > 0 else mask)
        b = np.empty((n, k))
        for i in range(n):
            kap = kappa(Y[i], p)
            for j in range(k):
                out[i, j] = R[i, j]
                b[i, j] = R[n + i, j]
                if turnover and strain_unbinding:
                    b[i, j] -= hg * p[10] * kap * Y[n + i] * R[i, j]
        cyclic_banded_solve(lu, z, ck, b)
        out[n:, :] = b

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
        tmp = np.empty(V.shape)
        implicit_tangent(y, p, V, tmp)
        for i in range(V.shape[0]):
            for j in range(V.shape[1]):
                out[i, j] += tmp[i, j]

    @kernel
    def divergence(y, p):
        """tr J, exactly (see _grid_data for the precomputed pieces)."""
        n, eps, rho, s0, de, dr = stress_terms(y, p)
        mlo, grad, interp, g, trg, dgh, ca, cg = layout(p)
        total = 0.0
        for i in range(n):
            total += dgh[i] * de[i]
        if advection:
            total_stress(s0, p)
            v = np.empty((n, 1))
            to_faces(s0, mlo, grad, v)
            rf = np.empty((n, 1))
            to_faces(rho.reshape((n, 1)), mlo, interp, rf)
            ms = grad.size
            for i in range(n):
                for m in range(ms):
                    f = face_index(i - mlo - m, n, reflect)[0]
                    total += grad[m] * (ca[i * ms + m] * v[f, 0] + rf[f, 0] * cg[i * ms + m] * dr[i])
        if diffusion:
            total += p[8] * trg
        if turnover:
            for i in range(n):
                total -= kappa(eps[i], p)
        return total

    return dict(
        rhs=rhs, tangent=tangent, divergence=divergence, explicit=explicit,
        explicit_tangent=explicit_tangent, implicit=implicit, implicit_tangent=implicit_tangent,
        implicit_solve=implicit_solve, implicit_solve_tangent=implicit_solve_tangent,
    )


def parameter_vector(v) -> np.ndarray:
    return np.concatenate([[float(v[name]) for name in MODEL_PARAMS], _grid_data(v)])


def _kernels(v):
    from ..errors import InputError

    wmin = 8 if v["order"] == 2 else 16
    if v["n"] < wmin:
        raise InputError(f"elastomer needs n >= {wmin} at order {v['order']}")
    flags = tuple(bool(v[e]) for e in EFFECTS)
    kern = make_kernels(BOUNDARY_CONDITIONS[v["bc"]], *flags)
    return Kernels("flow", 2 * v["n"], params=parameter_vector(v), n_fields_override=2, **kern)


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


SPEC = SystemSpec(
    name="elastomer",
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
    schemes=("imex", "rk4"),
    references="../shared/MODEL.md",
)
