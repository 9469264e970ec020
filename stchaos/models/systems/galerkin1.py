"""One-mode Galerkin truncation of the renewable active elastomer (``galerkin1``).

State ``(eps1, rho1)``: on the periodic unit cell (the paper's ``L = 1``
normalisation, wavenumber ``q = 2 pi``, hence the factors ``4 pi^2``),

    eps(x, t) = eps1(t) cos(2 pi x),   rho(x, t) = 1/k + rho1(t) cos(2 pi x),

and the amplitude equations are those of the source paper's Sect. IV,
eqs. (one_modeeps) and (one_moderho) of ``docs/galerkin.md``, with
the paper's ``d`` written ``D``. The origin is the homogeneous steady state.

What these equations are the truncation of (checked in
``tests/test_galerkin.py`` by an independent numerical projection): every
term of both Galerkin systems is the projection onto ``cos(2 pi n x)`` of

    d(eps)/dt = dx2 sigma0,   sigma0 = (B - c^2) eps + zeta1 rho (1 - zeta2 rho) chi(eps),
    d(rho)/dt = -dx(rho dx sigma0) + D dx2 rho + (1 - c eps) - k (1 + alpha (1 + alpha) eps) rho,

with ``chi`` as in docs/model.md. Against docs/model.md this has no viscous stress
(``h = q^2 / (1 + q^2)`` becomes ``q^2``), the saturation ``1/(1 + zeta2 rho)``
to first order in ``zeta2``, and the unbinding rate linearised with slope
``alpha (1 + alpha)`` where ``k exp(alpha eps)`` gives ``alpha``.

One typo of the paper is corrected here: in the ``eps1 rho1^2`` term of
``rho1'`` the paper prints ``(7 zeta2 + 2 k)``; the two-mode system
(Appendix A, same term) and the projection both give ``(7 zeta2 - 2 k)``.

Implementation. The right-hand side is a polynomial. :func:`terms` lists
its terms in the paper's order, each coefficient written in the paper's
grouping; those coefficients, computed once per build, are the parameter
vector ``p`` of the compiled kernels, which spell out every monomial
(``rhs``) and every entry of the analytic Jacobian (``_jacobian``: the
derivative of each monomial, term by term; ``tangent`` applies it to the
block ``V`` column by column). :func:`rhs_reference` is a second,
independent transcription, one NumPy expression per equation, term by term
as printed; the tests check the two against each other, the Jacobian
against central finite differences, and both truncations against an
independent numerical Galerkin projection of the reduced PDE.

References
----------
.. [1] Source paper ("renewable active elastomer"), Sect. IV (one-mode
   Galerkin truncation) and Appendix A (two-mode truncation); verbatim
   in ``docs/galerkin.md``.
"""

from __future__ import annotations

import math

import numpy as np

from solvers.jit import kernel
from solvers.system import Kernels

from stchaos.models.systems.base import Numerics, Param, SystemSpec

PI2 = math.pi**2

#: parameter names shared by both truncations, in docs/model.md's notation
PARAM_NAMES = ("B", "zeta1", "zeta2", "c", "chi0", "chi1", "chi2", "chi3", "D", "k", "alpha")


# --------------------------------------------------------------------------
# Helpers shared with galerkin2


def monomial(text: str, variables: tuple[str, ...]) -> tuple[int, ...]:
    """Exponents of a monomial written ``"e1*r1^2"`` (``"1"`` for a constant)."""
    exps = [0] * len(variables)
    if text.strip() != "1":
        for factor in text.split("*"):
            name, _, power = factor.strip().partition("^")
            exps[variables.index(name)] += int(power or 1)
    return tuple(exps)


def pack(table) -> np.ndarray:
    """Parameter vector of the compiled kernels: the coefficients of ``table``, in order."""
    return np.array([float(coef) for _, _, coef in table])


def polynomial_jacobian(table, variables: tuple[str, ...], y) -> np.ndarray:
    """NumPy Jacobian of the polynomial field ``table`` at ``y`` (exact derivative of each term)."""
    n = len(variables)
    J = np.zeros((n, n))
    for eq, mono, coef in table:
        exps = np.array(monomial(mono, variables))
        i = variables.index(eq)
        for v in range(n):
            if exps[v]:
                e = exps.copy()
                e[v] -= 1
                J[i, v] += coef * exps[v] * np.prod(np.asarray(y, dtype=float) ** e)
    return J


def unpack(v: dict):
    """The parameters in the order of the paper's formulas."""
    return tuple(float(v[name]) for name in PARAM_NAMES)


# --------------------------------------------------------------------------
# The one-mode system

VARIABLES = ("e1", "r1")

#: names of the state variables, in order (observables of ``stchaos bifurcation``)
STATE_NAMES = ("eps1", "rho1")

# Kernels: p[t] is the coefficient of term t of terms(v), so the kernels index terms by
# position; reorder both together (the tests compare them with rhs_reference).


@kernel
def rhs(y, p, out):
    e1, r1 = y[0], y[1]
    e1_2 = e1 * e1
    e1_3 = e1_2 * e1
    r1_2 = r1 * r1
    r1_3 = r1_2 * r1
    out[0] = p[0] * e1 + p[1] * e1_3 + p[2] * r1 + p[3] * e1_2 * r1 + p[4] * e1 * r1_2 + p[5] * e1_3 * r1_2
    out[1] = (
        p[6] * e1 + p[7] * r1 + p[8] * e1_3 + p[9] * e1_2 * r1 + p[10] * e1 * r1_2 + p[11] * e1_3 * r1_2
        + p[12] * e1_2 * r1_3 + p[13] * r1_3
    )


@kernel
def _jacobian(y, p):
    """The entries of J(y), row by row (term-by-term derivatives of :func:`rhs`)."""
    e1, r1 = y[0], y[1]
    e1_2 = e1 * e1
    e1_3 = e1_2 * e1
    r1_2 = r1 * r1
    r1_3 = r1_2 * r1
    j00 = p[0] + 3.0 * p[1] * e1_2 + 2.0 * p[3] * e1 * r1 + p[4] * r1_2 + 3.0 * p[5] * e1_2 * r1_2
    j01 = p[2] + p[3] * e1_2 + 2.0 * p[4] * e1 * r1 + 2.0 * p[5] * e1_3 * r1
    j10 = (
        p[6] + 3.0 * p[8] * e1_2 + 2.0 * p[9] * e1 * r1 + p[10] * r1_2 + 3.0 * p[11] * e1_2 * r1_2
        + 2.0 * p[12] * e1 * r1_3
    )
    j11 = (
        p[7] + p[9] * e1_2 + 2.0 * p[10] * e1 * r1 + 2.0 * p[11] * e1_3 * r1 + 3.0 * p[12] * e1_2 * r1_2
        + 3.0 * p[13] * r1_2
    )
    return j00, j01, j10, j11


@kernel
def tangent(y, p, V, out):
    j00, j01, j10, j11 = _jacobian(y, p)
    for j in range(V.shape[1]):
        u0, u1 = V[0, j], V[1, j]
        out[0, j] = j00 * u0 + j01 * u1
        out[1, j] = j10 * u0 + j11 * u1


@kernel
def divergence(y, p):
    e1, r1 = y[0], y[1]
    e1_2 = e1 * e1
    e1_3 = e1_2 * e1
    r1_2 = r1 * r1
    r1_3 = r1_2 * r1
    return (
        p[0] + 3.0 * p[1] * e1_2 + 2.0 * p[3] * e1 * r1 + p[4] * r1_2 + 3.0 * p[5] * e1_2 * r1_2 + p[7]
        + p[9] * e1_2 + 2.0 * p[10] * e1 * r1 + 2.0 * p[11] * e1_3 * r1 + 3.0 * p[12] * e1_2 * r1_2
        + 3.0 * p[13] * r1_2
    )


def terms(v: dict):
    """``[(equation, monomial, coefficient)]`` of the one-mode system, in the paper's order.

    eps1: the bracket of eq. (one_modeeps) times its prefactor ``pi^2/k^2``;
    rho1: eq. (one_moderho), the ``eps1 rho1^2`` sign corrected (module docstring).
    """
    B, z1, z2, c, x0, x1, x2, x3, D, k, a = unpack(v)
    pre = PI2 / k**2
    return [
        ("e1", "e1", pre * (-4 * (k**2 * (B - c**2) + c * z1 * x1 * (z2 - k)))),
        ("e1", "e1^3", pre * (0.5 * c**3 * z1 * x3 * (k - z2))),
        ("e1", "r1", pre * (-z1 * k * (k - 2 * z2) * 4 * x0)),
        ("e1", "e1^2*r1", pre * (-z1 * k * (k - 2 * z2) * 1.5 * c**2 * x2)),
        ("e1", "e1*r1^2", pre * (-c * z1 * z2 * k**2 * 3 * x1)),
        ("e1", "e1^3*r1^2", pre * (-c * z1 * z2 * k**2 * (5 / 12) * c**2 * x3)),
        ("r1", "e1", -(k**2 * (a * (a + 1) * k - 4 * PI2 * B) + 4 * PI2 * c**2 * k**2
                       + c * (-4 * PI2 * z1 * z2 * x1 + k**3 + 4 * PI2 * z1 * k * x1)) / k**3),
        ("r1", "r1", -(4 * PI2 * D * k**2 + 8 * PI2 * z1 * z2 * x0 + k**3 - 4 * PI2 * z1 * k * x0) / k**2),
        ("r1", "e1^3", -(PI2 * c**3 * z1 * x3 * (k - z2) / (2 * k**3))),
        ("r1", "e1^2*r1", PI2 * c**2 * z1 * x2 * (5 * k - 8 * z2) / (2 * k**2)),
        ("r1", "e1*r1^2", PI2 * c * z1 * x1 * (7 * z2 - 2 * k) / k),  # paper: (7 zeta2 + 2 k), a typo
        ("r1", "e1^3*r1^2", PI2 * c**3 * z1 * x3 * (13 * z2 - 4 * k) / (12 * k)),
        ("r1", "e1^2*r1^3", -PI2 * z1 * z2 * c**2 * x2),
        ("r1", "r1^3", -PI2 * z1 * z2 * 2 * x0),
    ]


def rhs_reference(y, v):
    """eqs. (one_modeeps), (one_moderho) as printed (one sign corrected, see module docstring)."""
    e1, r1 = y
    B, z1, z2, c, x0, x1, x2, x3, d, k, a = unpack(v)
    pi2 = PI2
    de1 = (pi2 / k**2) * (
        -4 * (k**2 * (B - c**2) + c * z1 * x1 * (z2 - k)) * e1
        + 0.5 * c**3 * z1 * x3 * (k - z2) * e1**3
        - z1 * k * (k - 2 * z2) * (4 * x0 * r1 + 1.5 * c**2 * x2 * e1**2 * r1)
        - c * z1 * z2 * k**2 * (3 * x1 * e1 * r1**2 + (5 / 12) * c**2 * x3 * e1**3 * r1**2)
    )
    dr1 = (
        -((k**2 * (a * (a + 1) * k - 4 * pi2 * B) + 4 * pi2 * c**2 * k**2
           + c * (-4 * pi2 * z1 * z2 * x1 + k**3 + 4 * pi2 * z1 * k * x1)) / k**3) * e1
        - ((4 * pi2 * d * k**2 + 8 * pi2 * z1 * z2 * x0 + k**3 - 4 * pi2 * z1 * k * x0) / k**2) * r1
        - (pi2 * c**3 * z1 * x3 * (k - z2) / (2 * k**3)) * e1**3
        + (pi2 * c**2 * z1 * x2 * (5 * k - 8 * z2) / (2 * k**2)) * e1**2 * r1
        + (pi2 * c * z1 * x1 * (7 * z2 - 2 * k) / k) * e1 * r1**2  # paper: (7 zeta2 + 2 k)
        + (pi2 * c**3 * z1 * x3 * (13 * z2 - 4 * k) / (12 * k)) * e1**3 * r1**2
        - pi2 * z1 * z2 * (c**2 * x2 * e1**2 + 2 * x0) * r1**3
    )
    return np.array([de1, dr1])


def jacobian_reference(y, v):
    """Exact Jacobian, term by term from :func:`terms`."""
    return polynomial_jacobian(terms(v), VARIABLES, y)


def params(**defaults) -> tuple[Param, ...]:
    """The eleven model parameters (docs/model.md names) with the given defaults."""
    docs = {
        "B": "bulk modulus", "zeta1": "active stress (contractility)", "zeta2": "saturation of the active stress",
        "c": "strain-to-mesh-density coupling", "chi0": "chi(eps) Taylor coefficient 0",
        "chi1": "chi(eps) Taylor coefficient 1", "chi2": "chi(eps) Taylor coefficient 2",
        "chi3": "chi(eps) Taylor coefficient 3", "D": "myosin diffusion (the paper's d)",
        "k": "unbinding rate (rho0 = 1/k)", "alpha": "strain sensitivity of unbinding (catch > 0)",
    }
    return tuple(
        Param(name, defaults[name], docs[name], positive=(name == "k"), minimum=(0.0 if name == "D" else None))
        for name in PARAM_NAMES
    )


#: the paper's one-mode parameters (Sect. IV); zeta1 = 12 is inside the oscillating range (Hopf point 9.2758)
DEFAULTS = dict(B=5.0, zeta1=12.0, zeta2=0.215, c=0.1, chi0=1.0, chi1=1.0, chi2=0.1, chi3=-0.01,
                D=1.0, k=1.0, alpha=1.0)

SPEC = SystemSpec(
    name="galerkin1",
    state_names=STATE_NAMES,
    description="elastomer one-mode Galerkin truncation (eps1, rho1); the paper's Sect. IV",
    kind="flow",
    params=params(**DEFAULTS),
    numerics=Numerics(scheme="rk4", dt=1e-3, t_transient=50.0, t_align=5.0, t_total=200.0, qr_time=0.05),
    make_kernels=lambda v: Kernels("flow", 2, rhs, tangent, divergence, pack(terms(v))),
    initial_state=lambda v, rng: 0.1 * rng.standard_normal(2),
    rhs_reference=rhs_reference,
    jacobian_reference=jacobian_reference,
    references="source paper, Sect. IV: one-mode Galerkin amplitude equations",
)
