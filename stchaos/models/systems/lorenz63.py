"""Lorenz-63: ``x' = sigma (y - x)``, ``y' = x (rho - z) - y``, ``z' = x y - beta z``.

References
----------
.. [1] E. N. Lorenz, "Deterministic nonperiodic flow", J. Atmos. Sci. 20, 130 (1963).
.. [2] J. C. Sprott, "Common chaotic systems" (tables): exponents 0.9056, 0, -14.5723.
"""

import numpy as np

from solvers.jit import kernel
from solvers.system import Kernels

from stchaos.models.systems.base import Numerics, Param, SystemSpec


@kernel
def rhs(y, p, out):
    sigma, rho, beta = p[0], p[1], p[2]
    out[0] = sigma * (y[1] - y[0])
    out[1] = y[0] * (rho - y[2]) - y[1]
    out[2] = y[0] * y[1] - beta * y[2]


@kernel
def tangent(y, p, V, out):
    sigma, rho, beta = p[0], p[1], p[2]
    for j in range(V.shape[1]):
        a, b, c = V[0, j], V[1, j], V[2, j]
        out[0, j] = sigma * (b - a)
        out[1, j] = (rho - y[2]) * a - b - y[0] * c
        out[2, j] = y[1] * a + y[0] * b - beta * c


@kernel
def divergence(y, p):
    return -(p[0] + 1.0 + p[2])


def _params(v):
    return np.array([v["sigma"], v["rho"], v["beta"]])


def rhs_reference(y, v):
    s, r, b = _params(v)
    return np.array([s * (y[1] - y[0]), y[0] * (r - y[2]) - y[1], y[0] * y[1] - b * y[2]])


def jacobian_reference(y, v):
    s, r, b = _params(v)
    return np.array([[-s, s, 0.0], [r - y[2], -1.0, -y[0]], [y[1], y[0], -b]])


SPEC = SystemSpec(
    name="lorenz63",
    description="Lorenz-63 convection model (3 ODEs); classic chaotic parameters",
    kind="flow",
    params=(
        Param("sigma", 10.0, "Prandtl number"),
        Param("rho", 28.0, "Rayleigh number ratio"),
        Param("beta", 8.0 / 3.0, "geometric factor"),
    ),
    numerics=Numerics(scheme="rk4", dt=0.01, t_transient=100.0, t_align=50.0, t_total=1e4, qr_time=0.1),
    make_kernels=lambda v: Kernels("flow", 3, rhs, tangent, divergence, _params(v)),
    initial_state=lambda v, rng: np.array([1.0, 1.0, 20.0]) + rng.standard_normal(3),
    rhs_reference=rhs_reference,
    jacobian_reference=jacobian_reference,
    references="Sprott, Common chaotic systems: 0.9056, 0, -14.5723",
)
