"""IMEX Runge–Kutta for flows split into a non-stiff part and a stiff part easy to solve.

The scheme is ARS(2,2,2) of Ascher, Ruuth and Spiteri: second order, its
implicit part L-stable and stiffly accurate, so stiff local decay (the
strain-dependent unbinding of the elastomer, thousands of times its rest
rate) is damped, never amplified, at any step. Each stage solves
``Y - h gamma F_I(Y) = r``; the model supplies that solve.

With a subsystem mask, every tangent stage is truncated to the subsystem
(explicit parts masked, implicit solves restricted to it), which is this
scheme applied to the truncated linear system ``dV/dt = P J P V``.

The tangent step is the derivative of this map: the same stages with
``F_E``, ``F_I`` and the stage solves linearised at the same stage states,

    dY2 = (I - h g J_I(Y2))^{-1} (V + h g J_E(y) V)
    dY3 = (I - h g J_I(Y3))^{-1} (V + h (d J_E(y) V + (1 - d) J_E(Y2) dY2) + h (1 - g) J_I(Y2) dY2)

References
----------
.. [1] U. M. Ascher, S. J. Ruuth, R. J. Spiteri, "Implicit-explicit
   Runge-Kutta methods for time-dependent partial differential equations",
   Appl. Numer. Math. 25, 151 (1997), Sect. 2.6 (the (2,2,2) scheme).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .jit import compile_closure, source_fingerprint
from .steppers import _apply_mask, _CompiledStepper, _finish_interval
from .system import Kernels

GAMMA = 1.0 - 1.0 / math.sqrt(2.0)
DELTA = 1.0 - 1.0 / (2.0 * GAMMA)


@functools.lru_cache(maxsize=None)
def _make_imex(explicit, explicit_tangent, implicit, implicit_tangent, solve, solve_tangent, divergence, fingerprint):
    g, d = GAMMA, DELTA

    def run(y, V, p, h, n_intervals, m, qr, n_fields, mean_free, mask, log_r, div_out):
        key = fingerprint  # noqa: F841  (keys the disk cache on the kernel sources)
        n, k = V.shape
        e1 = np.empty(n)
        e2 = np.empty(n)
        i2 = np.empty(n)
        r = np.empty(n)
        y2 = np.empty(n)
        E1 = np.empty((n, k))
        E2 = np.empty((n, k))
        I2 = np.empty((n, k))
        R = np.empty((n, k))
        V2 = np.empty((n, k))
        hg = h * g
        for it in range(n_intervals):
            acc = 0.0
            for _ in range(m):
                acc += h * divergence(y, p)
                explicit(y, p, e1)
                explicit_tangent(y, p, V, E1)
                _apply_mask(E1, mask)
                # stage 2
                for i in range(n):
                    r[i] = y[i] + hg * e1[i]
                    for j in range(k):
                        R[i, j] = V[i, j] + hg * E1[i, j]
                solve(r, p, hg, y2)
                solve_tangent(y2, p, hg, R, V2, mask)
                explicit(y2, p, e2)
                implicit(y2, p, i2)
                explicit_tangent(y2, p, V2, E2)
                implicit_tangent(y2, p, V2, I2)
                _apply_mask(E2, mask)
                _apply_mask(I2, mask)
                # stage 3 = the new state
                for i in range(n):
                    r[i] = y[i] + h * (d * e1[i] + (1.0 - d) * e2[i] + (1.0 - g) * i2[i])
                    for j in range(k):
                        R[i, j] = V[i, j] + h * (d * E1[i, j] + (1.0 - d) * E2[i, j] + (1.0 - g) * I2[i, j])
                solve(r, p, hg, y)
                solve_tangent(y, p, hg, R, V, mask)
            div_out[it] = acc
            if not _finish_interval(y, V, qr, n_fields, mean_free, mask, log_r, it):
                return it
        return n_intervals

    return compile_closure(run)


class IMEX(_CompiledStepper):
    """ARS(2,2,2) implicit-explicit Runge–Kutta with its exact tangent (split stiff flows)."""

    name = "imex"
    kinds = ("flow",)

    def __init__(self, kernels: Kernels, dt: float = 1.0):
        if not kernels.is_split:
            raise ValueError("scheme 'imex' needs a system with an implicit-explicit split; use 'rk4'")
        super().__init__(kernels, dt)

    def _build(self, k: Kernels):
        parts = (k.explicit, k.explicit_tangent, k.implicit, k.implicit_tangent,
                 k.implicit_solve, k.implicit_solve_tangent, k.divergence)
        return _make_imex(*parts, source_fingerprint(*parts, _finish_interval, _apply_mask))
