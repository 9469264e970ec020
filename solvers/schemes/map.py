"""Iteration of a map with its tangent map."""

from __future__ import annotations

import functools

import numpy as np

from solvers.jit import compile_closure
from solvers.schemes.base import CompiledStepper, apply_mask, finish_interval
from solvers.system import Kernels


@functools.lru_cache(maxsize=None)
def map_loop(step, tangent, log_det, fingerprint):
    """Jitted iteration of a map with its tangent map, QR every ``m`` iterations (template: :mod:`.base`).

    The divergence of an iteration is ``log|det DF(y)|``.
    """

    def run(y, V, p, h, n_intervals, m, qr, n_fields, mean_free, mask, log_r, div_out):
        key = fingerprint  # noqa: F841  (keys the disk cache on the kernel sources)
        n, k = V.shape
        y_next = np.empty(n)
        V_next = np.empty((n, k))
        for it in range(n_intervals):
            acc = 0.0
            for _ in range(m):
                step(y, p, y_next)
                tangent(y, p, V, V_next)
                acc += log_det(y, p)
                y[:] = y_next
                V[:, :] = V_next
                apply_mask(V, mask)
            div_out[it] = acc
            if not finish_interval(y, V, qr, n_fields, mean_free, mask, log_r, it):
                return it
        return n_intervals

    return compile_closure(run)


class MapIteration(CompiledStepper):
    """Iteration of a map ``y -> F(y)`` with its tangent map ``V -> DF(y) V``."""

    name = "map"
    kinds = ("map",)

    def _build(self, k: Kernels, fingerprint: str):
        return map_loop(k.rhs, k.tangent, k.divergence, fingerprint)
