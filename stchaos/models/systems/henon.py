"""Hénon map: ``x' = 1 + y - a x^2``, ``y' = b x`` (a map: exponents per iteration).

References
----------
.. [1] M. Hénon, "A two-dimensional mapping with a strange attractor",
   Commun. Math. Phys. 50, 69 (1976).
.. [2] J. C. Sprott, "Common chaotic systems" (tables): 0.41922, -1.62319.
"""

import math

import numpy as np

from solvers.jit import kernel
from solvers.system import Kernels

from stchaos.models.systems.base import Numerics, Param, SystemSpec


@kernel
def step(y, p, out):
    out[0] = 1.0 + y[1] - p[0] * y[0] * y[0]
    out[1] = p[1] * y[0]


@kernel
def tangent(y, p, V, out):
    for j in range(V.shape[1]):
        out[0, j] = -2.0 * p[0] * y[0] * V[0, j] + V[1, j]
        out[1, j] = p[1] * V[0, j]


@kernel
def log_det(y, p):
    return math.log(abs(p[1]))


def _params(v):
    return np.array([v["a"], v["b"]])


def rhs_reference(y, v):
    a, b = _params(v)
    return np.array([1.0 + y[1] - a * y[0] ** 2, b * y[0]])


def jacobian_reference(y, v):
    a, b = _params(v)
    return np.array([[-2.0 * a * y[0], 1.0], [b, 0.0]])


def _kernels(v):
    if v["b"] == 0:
        from stchaos.errors import InputError

        raise InputError("parameter b of henon must be non-zero (b = 0 makes the map singular)")
    return Kernels("map", 2, step, tangent, log_det, _params(v))


SPEC = SystemSpec(
    name="henon",
    description="Hénon map (2D, discrete time); a = 1.4, b = 0.3",
    kind="map",
    params=(Param("a", 1.4), Param("b", 0.3)),
    numerics=Numerics(scheme="map", dt=1.0, t_transient=1000, t_align=100, t_total=1e6, qr_time=1),
    make_kernels=_kernels,
    initial_state=lambda v, rng: np.array([0.1, 0.1]) + 0.01 * rng.standard_normal(2),
    rhs_reference=rhs_reference,
    jacobian_reference=jacobian_reference,
    references="Sprott, Common chaotic systems: 0.41922, -1.62319",
)
