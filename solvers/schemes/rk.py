"""Explicit Runge–Kutta schemes generated from their tableaux, with the exact tangent.

One generic step serves every explicit :class:`~solvers.schemes.tableaux.Tableau`:
stage ``s`` evaluates ``k_s = f(u_s)`` at ``u_s = y + h sum_j a_sj k_j``, and
the tangent block follows on the same stages,

    K_s = J(u_s) U_s,    U_s = V + h sum_j a_sj K_j,

so that ``V`` is advanced by the Jacobian of the Runge–Kutta map itself. The
divergence is integrated with the same weights, ``h sum_s b_s div(u_s)``.

The loop is generated from the tableau when it is built: the number of
stages and each stage's combination ``x + h sum_j a_sj K_j`` (its nonzero
coefficients only, up to four terms in one fused pass over the state or the
flattened tangent block) are compile-time constants, so that the compiled
step is what a loop written by hand for that tableau would be.

References
----------
.. [1] J. C. Butcher, *Numerical Methods for Ordinary Differential
   Equations*, 3rd ed., Wiley (2016), Sect. 23.
.. [2] E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary Differential
   Equations I*, 2nd ed., Springer (1993), Sect. II.1.
"""

from __future__ import annotations

import functools

import numpy as np

from solvers.jit import compile_closure, kernel
from solvers.schemes import tableaux
from solvers.schemes.base import CompiledStepper, apply_mask, finish_interval
from solvers.system import Kernels


#: The most stages an explicit tableau may have (the loop is written out for up to this many).
MAX_STAGES = 7


def _combination(row):
    """A kernel ``comb(out, x, K, h)``: ``out = x + h sum_j row[j] K[j]`` over the nonzero entries of ``row``.

    The columns and coefficients are compile-time constants of the closure;
    up to four terms are one fused pass, added left to right.
    """
    nt, (j0, a0, j1, a1, j2, a2, j3, a3), cols, coefs = _terms(row)

    @kernel
    def comb(out, x, K, h):
        if nt == 0:
            for e in range(out.size):
                out[e] = x[e]
        elif nt == 1:
            c0 = h * a0
            for e in range(out.size):
                out[e] = x[e] + c0 * K[j0, e]
        elif nt == 2:
            c0, c1 = h * a0, h * a1
            for e in range(out.size):
                out[e] = x[e] + c0 * K[j0, e] + c1 * K[j1, e]
        elif nt == 3:
            c0, c1, c2 = h * a0, h * a1, h * a2
            for e in range(out.size):
                out[e] = x[e] + c0 * K[j0, e] + c1 * K[j1, e] + c2 * K[j2, e]
        else:
            c0, c1, c2, c3 = h * a0, h * a1, h * a2, h * a3
            for e in range(out.size):
                out[e] = x[e] + c0 * K[j0, e] + c1 * K[j1, e] + c2 * K[j2, e] + c3 * K[j3, e]
            for q in range(cols.size):
                cq = h * coefs[q]
                for e in range(out.size):
                    out[e] += cq * K[cols[q], e]

    return comb


def _increment(row):
    """A kernel ``inc(x, K, h)``: ``x += h sum_j row[j] K[j]``, as :func:`_combination` with ``out = x``.

    Separate because a combination whose output is one of its inputs would
    not be vectorised (the compiler cannot rule out a partial overlap).
    """
    nt, (j0, a0, j1, a1, j2, a2, j3, a3), cols, coefs = _terms(row)

    @kernel
    def inc(x, K, h):
        if nt == 1:
            c0 = h * a0
            for e in range(x.size):
                x[e] = x[e] + c0 * K[j0, e]
        elif nt == 2:
            c0, c1 = h * a0, h * a1
            for e in range(x.size):
                x[e] = x[e] + c0 * K[j0, e] + c1 * K[j1, e]
        elif nt == 3:
            c0, c1, c2 = h * a0, h * a1, h * a2
            for e in range(x.size):
                x[e] = x[e] + c0 * K[j0, e] + c1 * K[j1, e] + c2 * K[j2, e]
        elif nt >= 4:
            c0, c1, c2, c3 = h * a0, h * a1, h * a2, h * a3
            for e in range(x.size):
                x[e] = x[e] + c0 * K[j0, e] + c1 * K[j1, e] + c2 * K[j2, e] + c3 * K[j3, e]
            for q in range(cols.size):
                cq = h * coefs[q]
                for e in range(x.size):
                    x[e] += cq * K[cols[q], e]

    return inc


def _terms(row):
    """The nonzero entries of a tableau row: their count (at most 4 counted), the first four
    ``(column, coefficient)`` pairs (zero-padded) flattened, and the columns and coefficients of the rest."""
    terms = [(j, float(a)) for j, a in enumerate(row) if a != 0.0]
    head, tail = terms[:4], terms[4:]
    flat = tuple(x for pair in head + [(0, 0.0)] * (4 - len(head)) for x in pair)
    return len(head), flat, np.array([j for j, _ in tail], dtype=np.int64), np.array([a for _, a in tail])


@functools.lru_cache(maxsize=None)
def explicit_rk_loop(tableau: tableaux.Tableau, rhs, tangent, divergence, fingerprint):
    """The jitted interval loop of the explicit Runge–Kutta scheme ``tableau`` (template: :mod:`.base`).

    The loop is written for ``MAX_STAGES`` stages; the tableau fixes, as
    compile-time constants, how many run and each stage's combination
    kernel (:func:`_combination`), so the compiled step is the straight-line
    code of a loop written by hand for this tableau.

    Parameters
    ----------
    tableau : Tableau
        An explicit tableau of at most ``MAX_STAGES`` stages.
    rhs, tangent, divergence : callable
        The model's kernels (:mod:`solvers.system`).
    fingerprint : str
        Keys the disk cache on the kernel sources (:func:`solvers.jit.source_fingerprint`).
    """
    if not tableau.is_explicit:
        raise ValueError(f"tableau {tableau.name} is not explicit")
    S = tableau.stages
    if S > MAX_STAGES:
        raise ValueError(f"tableau {tableau.name} has {S} stages; the explicit loop takes at most {MAX_STAGES}")
    rows = [tableau.A[s] if s < S else () for s in range(MAX_STAGES)]
    _, c1, c2, c3, c4, c5, c6 = (_combination(row) for row in rows)
    update = _increment(tableau.b)
    b = tableau.b + (0.0,) * (MAX_STAGES - S)
    b0, b1, b2, b3, b4, b5, b6 = b
    w0, w1, w2, w3, w4, w5, w6 = (x != 0.0 for x in b)

    def run(y, V, p, h, n_intervals, m, qr, n_fields, mean_free, mask, log_r, div_out):
        key = fingerprint  # noqa: F841  (keys the disk cache on the kernel sources)
        n, k = V.shape
        Ks = np.empty((S, n))
        KV = np.empty((S, n, k))
        ys = np.empty(n)
        Vs = np.empty((n, k))
        # flat views: a combination of tangent blocks is one loop over all n k entries
        Vf, Vsf, KVf = V.reshape(n * k), Vs.reshape(n * k), KV.reshape((S, n * k))
        # per-stage views, made once (a view made in the loop costs reference counting every step)
        k0, k1, k2, k3, k4, k5, k6 = (Ks[0], Ks[min(1, S - 1)], Ks[min(2, S - 1)], Ks[min(3, S - 1)],
                                      Ks[min(4, S - 1)], Ks[min(5, S - 1)], Ks[min(6, S - 1)])
        K0, K1, K2, K3, K4, K5, K6 = (KV[0], KV[min(1, S - 1)], KV[min(2, S - 1)], KV[min(3, S - 1)],
                                      KV[min(4, S - 1)], KV[min(5, S - 1)], KV[min(6, S - 1)])
        for it in range(n_intervals):
            acc = 0.0
            for _ in range(m):
                rhs(y, p, k0)
                tangent(y, p, V, K0)
                apply_mask(K0, mask)
                if w0:
                    acc += h * b0 * divergence(y, p)
                if S > 1:
                    c1(ys, y, Ks, h)
                    c1(Vsf, Vf, KVf, h)
                    rhs(ys, p, k1)
                    tangent(ys, p, Vs, K1)
                    apply_mask(K1, mask)
                    if w1:
                        acc += h * b1 * divergence(ys, p)
                if S > 2:
                    c2(ys, y, Ks, h)
                    c2(Vsf, Vf, KVf, h)
                    rhs(ys, p, k2)
                    tangent(ys, p, Vs, K2)
                    apply_mask(K2, mask)
                    if w2:
                        acc += h * b2 * divergence(ys, p)
                if S > 3:
                    c3(ys, y, Ks, h)
                    c3(Vsf, Vf, KVf, h)
                    rhs(ys, p, k3)
                    tangent(ys, p, Vs, K3)
                    apply_mask(K3, mask)
                    if w3:
                        acc += h * b3 * divergence(ys, p)
                if S > 4:
                    c4(ys, y, Ks, h)
                    c4(Vsf, Vf, KVf, h)
                    rhs(ys, p, k4)
                    tangent(ys, p, Vs, K4)
                    apply_mask(K4, mask)
                    if w4:
                        acc += h * b4 * divergence(ys, p)
                if S > 5:
                    c5(ys, y, Ks, h)
                    c5(Vsf, Vf, KVf, h)
                    rhs(ys, p, k5)
                    tangent(ys, p, Vs, K5)
                    apply_mask(K5, mask)
                    if w5:
                        acc += h * b5 * divergence(ys, p)
                if S > 6:
                    c6(ys, y, Ks, h)
                    c6(Vsf, Vf, KVf, h)
                    rhs(ys, p, k6)
                    tangent(ys, p, Vs, K6)
                    apply_mask(K6, mask)
                    if w6:
                        acc += h * b6 * divergence(ys, p)
                update(y, Ks, h)
                update(Vf, KVf, h)
            div_out[it] = acc
            if not finish_interval(y, V, qr, n_fields, mean_free, mask, log_r, it):
                return it
        return n_intervals

    return compile_closure(run)


class ExplicitRK(CompiledStepper):
    """An explicit Runge–Kutta scheme with its exact tangent, from its ``tableau`` (non-stiff flows).

    Subclass with a ``name`` and a ``tableau`` for a new scheme.
    """

    kinds = ("flow",)
    tableau: tableaux.Tableau = tableaux.RK4

    def _build(self, k: Kernels, fingerprint: str):
        return explicit_rk_loop(self.tableau, k.rhs, k.tangent, k.divergence, fingerprint)


class RK4(ExplicitRK):
    """Classical fourth-order Runge–Kutta with its exact tangent (non-stiff flows).

    The tangent stages are ``K_s = J(y_s) (V + c_s h K_{s-1})`` at the same
    stage states ``y_s`` as the state step, so ``V`` is advanced by the
    Jacobian of the RK4 map itself.
    """

    name = "rk4"
    tableau = tableaux.RK4
