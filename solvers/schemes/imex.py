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

The coefficients come from the tableau pair :data:`~solvers.schemes.tableaux.ARS222`
(explicit ``a``, implicit ``a~``); the stage code is written for its
structure, checked when the step is built (:func:`_ars_coefficients`): three
stages, the first explicit (``a~_i1 = 0``), one diagonal ``g = a~_22 = a~_33``
and both tableaux stiffly accurate, so the new state is the last stage:

    Y2 = (I - h g F_I)^{-1} (y + h a_21 F_E(y))
    Y3 = (I - h g F_I)^{-1} (y + h (a_31 F_E(y) + a_32 F_E(Y2) + a~_32 F_I(Y2)))

The tangent step is the derivative of this map: the same stages with
``F_E``, ``F_I`` and the stage solves linearised at the same stage states,

    dY2 = (I - h g J_I(Y2))^{-1} (V + h a_21 J_E(y) V)
    dY3 = (I - h g J_I(Y3))^{-1} (V + h (a_31 J_E(y) V + a_32 J_E(Y2) dY2 + a~_32 J_I(Y2) dY2))

References
----------
.. [1] U. M. Ascher, S. J. Ruuth, R. J. Spiteri, "Implicit-explicit
   Runge-Kutta methods for time-dependent partial differential equations",
   Appl. Numer. Math. 25, 151 (1997), Sect. 2.6 (the (2,2,2) scheme).
"""

from __future__ import annotations

import functools

import numpy as np

from solvers.jit import compile_closure, kernel
from solvers.schemes.base import CompiledStepper, apply_mask, finish_interval
from solvers.schemes.tableaux import ARS222, DELTA, GAMMA, ImexTableau
from solvers.system import Kernels

__all__ = ["ARS222", "DELTA", "GAMMA", "IMEX", "imex_loop"]


def _ars_coefficients(pair: ImexTableau):
    """The coefficients the stage code uses, after checking that ``pair`` has the structure it is written for.

    Returns ``(a21, a31, a32, ai32, g)``: explicit ``a_21, a_31, a_32``, implicit ``a~_32`` and the diagonal.
    """
    E, I = pair.explicit.A, pair.implicit.A
    ok = (
        pair.explicit.stages == 3
        and all(I[i][0] == 0.0 for i in range(3))  # explicit first stage: F_I(y) never needed
        and I[1][1] == I[2][2] > 0.0  # one stage matrix (I - h g J_I)
        and pair.explicit.is_stiffly_accurate and pair.implicit.is_stiffly_accurate  # new state = last stage
    )
    if not ok:
        raise ValueError(f"IMEX pair {pair.name} does not have the structure of ARS(2,2,2) that the stages assume")
    return E[1][0], E[2][0], E[2][1], I[2][1], I[1][1]


@functools.lru_cache(maxsize=None)
def imex_loop(pair, explicit, explicit_tangent, implicit, implicit_tangent, solve, solve_tangent, fused,
              divergence, fused_explicit, fingerprint):
    """The jitted interval loop of the IMEX pair ``pair`` for a split model (template: :mod:`.base`).

    ``fused`` and ``fused_explicit`` are the optional fused kernels (None: the plain ones are used).
    """
    a21, a31, a32, ai32, g = _ars_coefficients(pair)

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
        h21 = h * a21
        for it in range(n_intervals):
            acc = 0.0
            for _ in range(m):
                acc += h * evaluate(y, p, e1, V, E1, True)
                apply_mask(E1, mask)
                # stage 2
                for i in range(n):
                    r[i] = y[i] + h21 * e1[i]
                for q in range(nk):
                    Rf[q] = Vf[q] + h21 * E1f[q]
                stage_solve(r, p, hg, y2, R, V2, mask)
                evaluate(y2, p, e2, V2, E2, False)
                implicit(y2, p, i2)
                if k > 0:
                    implicit_tangent(y2, p, V2, I2)
                    apply_mask(E2, mask)
                    apply_mask(I2, mask)
                # stage 3 = the new state (both tableaux stiffly accurate)
                for i in range(n):
                    r[i] = y[i] + h * (a31 * e1[i] + a32 * e2[i] + ai32 * i2[i])
                for q in range(nk):
                    Rf[q] = Vf[q] + h * (a31 * E1f[q] + a32 * E2f[q] + ai32 * I2f[q])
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
    needs = ("explicit", "explicit_tangent", "implicit", "implicit_tangent", "implicit_solve",
             "implicit_solve_tangent")
    requirement = "a system with an implicit-explicit split"
    pair: ImexTableau = ARS222

    def _build(self, k: Kernels, fingerprint: str):
        return imex_loop(self.pair, k.explicit, k.explicit_tangent, k.implicit, k.implicit_tangent,
                         k.implicit_solve, k.implicit_solve_tangent, k.fused_stage_solve, k.divergence,
                         k.fused_explicit, fingerprint)
