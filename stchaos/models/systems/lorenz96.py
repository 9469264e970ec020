"""Lorenz-96: ``x_i' = (x_{i+1} - x_{i-2}) x_{i-1} - x_i + F`` on a ring of n sites.

References
----------
.. [1] E. N. Lorenz, K. A. Emanuel, "Optimal sites for supplementary weather
   observations", J. Atmos. Sci. 55, 399 (1998).
.. [2] A. Karimi, M. R. Paul, "Extensive chaos in the Lorenz-96 model",
   Chaos 20, 043105 (2010).
"""

import numpy as np

from solvers.jit import kernel
from solvers.system import Kernels

from stchaos.models.systems.base import Numerics, Param, SystemSpec


@kernel
def rhs(y, p, out):
    n = y.size
    forcing = p[0]
    for i in range(n):
        out[i] = (y[(i + 1) % n] - y[i - 2]) * y[i - 1] - y[i] + forcing


@kernel
def tangent(y, p, V, out):
    n, k = V.shape
    for i in range(n):
        ip, im1, im2 = (i + 1) % n, i - 1, i - 2
        a = y[im1]
        b = y[ip] - y[im2]
        for j in range(k):
            out[i, j] = (V[ip, j] - V[im2, j]) * a + b * V[im1, j] - V[i, j]


@kernel
def divergence(y, p):
    return -float(y.size)


def rhs_reference(y, v):
    return (np.roll(y, -1) - np.roll(y, 2)) * np.roll(y, 1) - y + v["forcing"]


def jacobian_reference(y, v):
    n = y.size
    J = -np.eye(n)
    for i in range(n):
        J[i, (i + 1) % n] += y[(i - 1) % n]
        J[i, (i - 2) % n] -= y[(i - 1) % n]
        J[i, (i - 1) % n] += y[(i + 1) % n] - y[(i - 2) % n]
    return J


def _initial(v, rng):
    y = np.full(v["n"], v["forcing"])
    y += 0.01 * rng.standard_normal(v["n"])
    return y


SPEC = SystemSpec(
    name="lorenz96",
    description="Lorenz-96 ring of n sites with forcing F; n = 40, F = 8",
    kind="flow",
    params=(
        Param("n", 40, "number of sites", kind=int, minimum=4),
        Param("forcing", 8.0, "forcing F"),
    ),
    numerics=Numerics(scheme="rk4", dt=0.01, t_transient=100.0, t_align=50.0, t_total=500.0, qr_time=0.1),
    make_kernels=lambda v: Kernels("flow", v["n"], rhs, tangent, divergence, np.array([v["forcing"]])),
    initial_state=_initial,
    rhs_reference=rhs_reference,
    jacobian_reference=jacobian_reference,
    references="Lorenz & Emanuel 1998; Karimi & Paul 2010: lambda_1 about 1.7 for n=40, F=8",
)
