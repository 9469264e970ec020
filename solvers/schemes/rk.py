"""Classical fourth-order Runge–Kutta with its exact tangent."""

from __future__ import annotations

import functools

import numpy as np

from solvers.jit import compile_closure
from solvers.schemes.base import CompiledStepper, apply_mask, finish_interval


@functools.lru_cache(maxsize=None)
def _make_rk4(rhs, tangent, divergence, fingerprint):
    """Jitted RK4 for state and tangent block, with QR every ``m`` steps."""

    def run(y, V, p, h, n_intervals, m, qr, n_fields, mean_free, mask, log_r, div_out):
        key = fingerprint  # noqa: F841  (keys the disk cache on the kernel sources)
        n, k = V.shape
        k1 = np.empty(n)
        k2 = np.empty(n)
        k3 = np.empty(n)
        k4 = np.empty(n)
        ys = np.empty(n)
        K1 = np.empty((n, k))
        K2 = np.empty((n, k))
        K3 = np.empty((n, k))
        K4 = np.empty((n, k))
        Vs = np.empty((n, k))
        for it in range(n_intervals):
            acc = 0.0
            for _ in range(m):
                rhs(y, p, k1)
                tangent(y, p, V, K1)
                apply_mask(K1, mask)
                d1 = divergence(y, p)
                for i in range(n):
                    ys[i] = y[i] + 0.5 * h * k1[i]
                    for j in range(k):
                        Vs[i, j] = V[i, j] + 0.5 * h * K1[i, j]
                rhs(ys, p, k2)
                tangent(ys, p, Vs, K2)
                apply_mask(K2, mask)
                d2 = divergence(ys, p)
                for i in range(n):
                    ys[i] = y[i] + 0.5 * h * k2[i]
                    for j in range(k):
                        Vs[i, j] = V[i, j] + 0.5 * h * K2[i, j]
                rhs(ys, p, k3)
                tangent(ys, p, Vs, K3)
                apply_mask(K3, mask)
                d3 = divergence(ys, p)
                for i in range(n):
                    ys[i] = y[i] + h * k3[i]
                    for j in range(k):
                        Vs[i, j] = V[i, j] + h * K3[i, j]
                rhs(ys, p, k4)
                tangent(ys, p, Vs, K4)
                apply_mask(K4, mask)
                d4 = divergence(ys, p)
                for i in range(n):
                    y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                    for j in range(k):
                        V[i, j] += h / 6.0 * (K1[i, j] + 2.0 * K2[i, j] + 2.0 * K3[i, j] + K4[i, j])
                acc += h / 6.0 * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
            div_out[it] = acc
            if not finish_interval(y, V, qr, n_fields, mean_free, mask, log_r, it):
                return it
        return n_intervals

    return compile_closure(run)


class RK4(CompiledStepper):
    """Classical fourth-order Runge–Kutta with its exact tangent (non-stiff flows).

    The tangent stages are ``K_s = J(y_s) (V + c_s h K_{s-1})`` at the same
    stage states ``y_s`` as the state step, so ``V`` is advanced by the
    Jacobian of the RK4 map itself.
    """

    name = "rk4"
    kinds = ("flow",)
    _factory = staticmethod(_make_rk4)
