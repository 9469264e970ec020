"""Rössler: ``x' = -y - z``, ``y' = x + a y``, ``z' = b + z (x - c)``.

References
----------
.. [1] O. E. Rössler, "An equation for continuous chaos", Phys. Lett. A 57, 397 (1976).
.. [2] J. C. Sprott, "Common chaotic systems" (tables): exponents 0.0714, 0, -5.3943.
"""

import numpy as np

from solvers.jit import kernel
from solvers.system import Kernels

from stchaos.models.systems.base import Numerics, Param, SystemSpec


@kernel
def rhs(y, p, out):
    a, b, c = p[0], p[1], p[2]
    out[0] = -y[1] - y[2]
    out[1] = y[0] + a * y[1]
    out[2] = b + y[2] * (y[0] - c)


@kernel
def tangent(y, p, V, out):
    a, c = p[0], p[2]
    for j in range(V.shape[1]):
        u, v, w = V[0, j], V[1, j], V[2, j]
        out[0, j] = -v - w
        out[1, j] = u + a * v
        out[2, j] = y[2] * u + (y[0] - c) * w


@kernel
def divergence(y, p):
    return p[0] + y[0] - p[2]


def _params(v):
    return np.array([v["a"], v["b"], v["c"]])


def rhs_reference(y, v):
    a, b, c = _params(v)
    return np.array([-y[1] - y[2], y[0] + a * y[1], b + y[2] * (y[0] - c)])


def jacobian_reference(y, v):
    a, b, c = _params(v)
    return np.array([[0.0, -1.0, -1.0], [1.0, a, 0.0], [y[2], 0.0, y[0] - c]])


SPEC = SystemSpec(
    name="rossler",
    description="Rössler attractor (3 ODEs); a = b = 0.2, c = 5.7",
    kind="flow",
    params=(Param("a", 0.2), Param("b", 0.2), Param("c", 5.7)),
    numerics=Numerics(scheme="rk4", dt=0.01, t_transient=500.0, t_align=200.0, t_total=2e4, qr_time=1.0),
    make_kernels=lambda v: Kernels("flow", 3, rhs, tangent, divergence, _params(v)),
    initial_state=lambda v, rng: np.array([1.0, 1.0, 0.0]) + 0.1 * rng.standard_normal(3),
    rhs_reference=rhs_reference,
    jacobian_reference=jacobian_reference,
    references="Sprott, Common chaotic systems: 0.0714, 0, -5.3943",
)
