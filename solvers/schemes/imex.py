"""IMEX Runge–Kutta for flows split into a non-stiff part and a stiff part easy to solve.

The scheme is ARS(2,2,2) of Ascher, Ruuth and Spiteri: second order, its
implicit part L-stable and stiffly accurate, so stiff local decay (the
strain-dependent unbinding of the elastomer, thousands of times its rest
rate) is damped, never amplified, at any step. Each stage solves
``Y - h gamma F_I(Y) = r``; the model supplies that solve.

With a subsystem mask, every tangent stage is truncated to the subsystem
(explicit parts masked, implicit solves restricted to it), which is this
scheme applied to the truncated linear system ``dV/dt = P J P V``.

A model may supply fused kernels (optional fields of
:class:`~solvers.system.Kernels`; the results are the same without them):

* ``fused_stage_solve(r, p, hg, out, R, Rout, mask)`` does exactly
  ``implicit_solve(r, p, hg, out)`` and then
  ``implicit_solve_tangent(out, p, hg, R, Rout, mask)`` with one
  factorisation of the stage matrix (the protocol's two kernels must each
  factor it; the stage matrix depends on the stage state only through what
  ``r`` already fixes, e.g. the elastomer's eps). Called whenever there are
  tangent vectors.
* ``fused_explicit(y, p, out, V, Vout, with_divergence) -> float`` does
  exactly ``explicit(y, p, out)``, ``explicit_tangent(y, p, V, Vout)``
  (nothing for k = 0) and returns ``divergence(y, p)`` if
  ``with_divergence`` (else 0.0), computing what the three share once (for
  the elastomer its stress and Helmholtz solve).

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

from solvers.jit import compile_closure, kernel, source_fingerprint
from solvers.schemes.base import CompiledStepper, apply_mask, finish_interval
from solvers.system import Kernels

GAMMA = 1.0 - 1.0 / math.sqrt(2.0)
DELTA = 1.0 - 1.0 / (2.0 * GAMMA)

@functools.lru_cache(maxsize=None)
def _make_imex(explicit, explicit_tangent, implicit, implicit_tangent, solve, solve_tangent, fused, divergence,
               fused_explicit, fingerprint):
    g, d = GAMMA, DELTA

    if fused_explicit is None:
        @kernel
        def evaluate(y, p, out, V, Vout, with_divergence):
            total = divergence(y, p) if with_divergence else 0.0
            explicit(y, p, out)
            if V.shape[1] > 0:  # state alone: no tangent kernel is called
                explicit_tangent(y, p, V, Vout)
            return total
    else:
        @kernel
        def evaluate(y, p, out, V, Vout, with_divergence):
            return fused_explicit(y, p, out, V, Vout, with_divergence)

    if fused is None:
        @kernel
        def stage_solve(r, p, hg, y, R, V, mask):
            solve(r, p, hg, y)
            if R.shape[1] > 0:  # state alone: the tangent solve would still factor the stage matrix
                solve_tangent(y, p, hg, R, V, mask)
    else:
        @kernel
        def stage_solve(r, p, hg, y, R, V, mask):
            if R.shape[1] > 0:
                fused(r, p, hg, y, R, V, mask)
            else:
                solve(r, p, hg, y)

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
        # flat views of the blocks: the stage combinations are one loop over all n k entries
        # (a loop per row would pay its setup 2n times per step)
        nk = n * k
        Vf, E1f, E2f, I2f, Rf = V.reshape(nk), E1.reshape(nk), E2.reshape(nk), I2.reshape(nk), R.reshape(nk)
        hg = h * g
        for it in range(n_intervals):
            acc = 0.0
            for _ in range(m):
                acc += h * evaluate(y, p, e1, V, E1, True)
                apply_mask(E1, mask)
                # stage 2
                for i in range(n):
                    r[i] = y[i] + hg * e1[i]
                for q in range(nk):
                    Rf[q] = Vf[q] + hg * E1f[q]
                stage_solve(r, p, hg, y2, R, V2, mask)
                evaluate(y2, p, e2, V2, E2, False)
                implicit(y2, p, i2)
                if k > 0:
                    implicit_tangent(y2, p, V2, I2)
                    apply_mask(E2, mask)
                    apply_mask(I2, mask)
                # stage 3 = the new state
                for i in range(n):
                    r[i] = y[i] + h * (d * e1[i] + (1.0 - d) * e2[i] + (1.0 - g) * i2[i])
                for q in range(nk):
                    Rf[q] = Vf[q] + h * (d * E1f[q] + (1.0 - d) * E2f[q] + (1.0 - g) * I2f[q])
                stage_solve(r, p, hg, y, R, V, mask)
            div_out[it] = acc
            if not finish_interval(y, V, qr, n_fields, mean_free, mask, log_r, it):
                return it
        return n_intervals

    return compile_closure(run)


class IMEX(CompiledStepper):
    """ARS(2,2,2) implicit-explicit Runge–Kutta with its exact tangent (split stiff flows)."""

    name = "imex"
    kinds = ("flow",)

    def __init__(self, kernels: Kernels, dt: float = 1.0):
        if not kernels.is_split:
            raise ValueError("scheme 'imex' needs a system with an implicit-explicit split; use 'rk4'")
        super().__init__(kernels, dt)

    def _build(self, k: Kernels):
        parts = (k.explicit, k.explicit_tangent, k.implicit, k.implicit_tangent,
                 k.implicit_solve, k.implicit_solve_tangent, k.fused_stage_solve, k.divergence, k.fused_explicit)
        fp = source_fingerprint(*(f for f in parts if f is not None), finish_interval, apply_mask)
        return _make_imex(*parts, fp)
