"""Time steppers that advance a state together with its exact tangent.

Every scheme implements one operation, :meth:`Stepper.run`: advance the
state ``y`` and a block of tangent vectors ``V`` through ``n_intervals``
intervals of ``m`` steps, optionally re-orthonormalising ``V`` by QR after
each interval and recording ``log|R_ii|``. The tangent step is the
derivative of the state step itself (discretise, then linearise), evaluated
on the same stages, so the exponents are those of the map actually iterated.
With zero tangent vectors the same call advances the state alone.

The schemes are listed in the explicit registry :data:`solvers.schemes.SCHEMES`;
the generic tests run over all of them.

References
----------
.. [1] G. Benettin, L. Galgani, A. Giorgilli, J.-M. Strelcyn, "Lyapunov
   characteristic exponents for smooth dynamical systems and for Hamiltonian
   systems; a method for computing all of them", Meccanica 15 (1980).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from solvers.jit import compile_closure, kernel, source_fingerprint
from solvers.system import Kernels

_NONE = np.zeros(0, dtype=np.int64)  # no mean-free fields (a subsystem mask replaces that projection)


class Stepper:
    """Base class: owns argument checks and the result status; a scheme supplies ``_run``.

    Parameters
    ----------
    kernels : Kernels
        The model.
    dt : float
        Step size (ignored for maps, whose step is one iteration).
    """

    name = ""
    kinds: tuple = ("flow",)

    def __init__(self, kernels: Kernels, dt: float = 1.0):
        if kernels.kind not in self.kinds:
            raise ValueError(
                f"scheme '{self.name}' integrates {'/'.join(self.kinds)} systems, "
                f"not a {kernels.kind}"
            )
        dt = 1.0 if kernels.kind == "map" else float(dt)
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive finite number, got {dt}")
        self.kernels = kernels
        self.dt = dt
        self._mean_free = np.asarray(kernels.mean_free_fields, dtype=np.int64)

    def run(self, y, V, n_intervals: int, m: int, qr: bool = True, mask=None):
        """Advance ``y`` and ``V`` in place.

        Parameters
        ----------
        y : ndarray, shape (dim,)
            State, float64, C-contiguous; updated in place.
        V : ndarray, shape (dim, k)
            Tangent vectors; updated in place (orthonormal on return if ``qr``).
        n_intervals, m : int
            Number of intervals and steps per interval.
        qr : bool
            Re-orthonormalise after each interval and record ``log|R_ii|``.
        mask : ndarray, shape (dim,), optional
            0/1 per state variable: subsystem spectra. The state evolves
            unchanged; the tangent vectors live on the variables where the
            mask is 1 and follow the Jacobian truncated to them (flows: every
            stage of the tangent step truncated, i.e. the scheme applied to
            ``dV/dt = P J P V``; maps: ``P DF P``).

        Returns
        -------
        completed : int
            Intervals completed; fewer than ``n_intervals`` means the state or
            the tangent vectors became non-finite in the next one.
        log_r : ndarray, shape (n_intervals, k)
            ``log|R_ii|`` of each interval's QR (rows past ``completed`` unset).
        divergence : ndarray, shape (n_intervals,)
            Integral of the divergence over each interval (maps: sum of
            ``log|det J|``), for the sum check.
        """
        if y.dtype != np.float64 or not y.flags.c_contiguous or y.shape != (self.kernels.dim,):
            raise ValueError(f"y must be a C-contiguous float64 array of shape ({self.kernels.dim},)")
        if V.dtype != np.float64 or not V.flags.c_contiguous or V.ndim != 2 or V.shape[0] != y.size:
            raise ValueError(f"V must be a C-contiguous float64 array of shape ({y.size}, k)")
        n_intervals, m = int(n_intervals), int(m)
        if n_intervals < 0 or m < 1:
            raise ValueError("need n_intervals >= 0 and m >= 1")
        log_r = np.zeros((n_intervals, V.shape[1]))
        div = np.zeros(n_intervals)
        mask = np.zeros(0) if mask is None else np.ascontiguousarray(mask, dtype=np.float64)
        if mask.size not in (0, y.size):
            raise ValueError(f"mask must have {y.size} entries")
        completed = self._run(y, V, n_intervals, m, bool(qr and V.shape[1] > 0), mask, log_r, div)
        return int(completed), log_r, div

    def advance(self, y, n_steps: int) -> int:
        """Advance the state alone by ``n_steps``; returns the steps completed (all, unless non-finite)."""
        completed, _, _ = self.run(y, np.zeros((y.size, 0)), n_steps, 1, qr=False)
        return completed

    def _run(self, y, V, n_intervals, m, qr, mask, log_r, div):  # pragma: no cover - abstract
        raise NotImplementedError


@kernel
def apply_mask(V, mask):
    """Truncate the tangent vectors to a subsystem: zero the rows where ``mask`` is 0 (no-op if empty)."""
    if mask.size > 0:
        n, k = V.shape
        for i in range(n):
            if mask[i] == 0.0:
                for j in range(k):
                    V[i, j] = 0.0


@kernel
def finish_interval(y, V, qr, n_fields, mean_free, mask, log_r, it):
    """End of an interval: finiteness check, mean projection, QR. False on failure."""
    for i in range(y.size):
        if not math.isfinite(y[i]):
            return False
    n, k = V.shape
    if k == 0:
        return True
    npts = n // n_fields
    for f in mean_free:
        for j in range(k):
            s = 0.0
            for i in range(f * npts, (f + 1) * npts):
                s += V[i, j]
            s /= npts
            for i in range(f * npts, (f + 1) * npts):
                V[i, j] -= s
    if qr:
        for i in range(n):
            for j in range(k):
                if not math.isfinite(V[i, j]):
                    return False
        Q, R = np.linalg.qr(V)
        for j in range(k):
            r = abs(R[j, j])
            if not (r > 0.0 and math.isfinite(r)):
                return False
            log_r[it, j] = math.log(r)
        V[:, :] = Q
        # the reflectors leave round-off outside a subsystem: an invariant, neutral
        # direction that would otherwise grow into a spurious zero exponent
        apply_mask(V, mask)
    return True


class CompiledStepper(Stepper):
    """A scheme whose whole loop is one jitted closure built by ``_factory``."""

    _factory = None

    def __init__(self, kernels: Kernels, dt: float = 1.0):
        super().__init__(kernels, dt)
        self._kernel = self._build(kernels)

    def _build(self, k: Kernels):
        fp = source_fingerprint(k.rhs, k.tangent, k.divergence, finish_interval, apply_mask)
        return type(self)._factory(k.rhs, k.tangent, k.divergence, fp)

    def _run(self, y, V, n_intervals, m, qr, mask, log_r, div):
        return self._kernel(
            y, V, self.kernels.params, self.dt, n_intervals, m, qr,
            self.kernels.n_fields, self._mean_free if mask.size == 0 else _NONE, mask, log_r, div,
        )
