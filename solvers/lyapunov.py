"""The QR engine: Lyapunov spectra by repeated re-orthonormalisation.

Works on a prebuilt :class:`solvers.schemes.Stepper`, so that sweeps reuse
compiled kernels. The state first relaxes onto the attractor (state
transient), then ``k`` random orthonormal tangent vectors align with the
leading Oseledets directions (tangent transient, exponents discarded), then
the averaging phase records ``log|R_ii| / tau`` of every QR interval of
length ``tau``: the *local exponents*. Their means are the exponents; their
spread gives the error bars.

References
----------
.. [1] G. Benettin, L. Galgani, A. Giorgilli, J.-M. Strelcyn, Meccanica 15,
   9 and 21 (1980).
.. [2] I. Shimada, T. Nagashima, "A numerical approach to ergodic problem of
   dissipative dynamical systems", Prog. Theor. Phys. 61, 1605 (1979).
.. [3] H. Flyvbjerg, H. G. Petersen, "Error estimates on averages of
   correlated data", J. Chem. Phys. 91, 461 (1989): batch means
   (:func:`analysis.correlated.batch_means`, re-exported here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from analysis.correlated import batch_means  # the one leaf solvers may import (see solvers/__init__)
from solvers.errors import IntegrationError
from solvers.schemes.base import Stepper

__all__ = ["EngineState", "LyapunovResult", "N_BATCHES", "batch_means", "lyapunov_spectrum", "random_orthonormal"]

#: Default number of batches for the batch-means error bars.
N_BATCHES = 20


@dataclass
class LyapunovResult:
    """Exponents with their error bars and the record they came from.

    Attributes
    ----------
    exponents : ndarray, shape (k,)
        Mean local exponents, descending (per time unit; maps: per iteration).
    stderr : ndarray, shape (k,)
        Standard error of each exponent, by :attr:`error_method`.
    local_exponents : ndarray, shape (n_intervals, k)
        ``log|R_ii| / interval_time`` of every QR interval of the averaging
        phase, columns ordered as :attr:`exponents`.
    interval_time : float
        Length of one QR interval.
    t_averaged : float
        Length of the averaging phase actually run.
    mean_divergence : float
        Time average of the divergence (maps: of ``log|det J|``) along the
        same trajectory; equals the sum of the full spectrum.
    error_method : str
        How :attr:`stderr` was estimated.
    stop_reason : str
        ``"t_total"`` (ran to the end) or ``"tol"`` (every exponent known to ``tol``).
    state, tangent : ndarray
        Final state and orthonormal tangent vectors (to continue a run).
    """

    exponents: np.ndarray
    stderr: np.ndarray
    local_exponents: np.ndarray
    interval_time: float
    t_averaged: float
    mean_divergence: float
    error_method: str
    stop_reason: str
    state: np.ndarray = field(repr=False)
    tangent: np.ndarray = field(repr=False)

    @property
    def n_intervals(self) -> int:
        return self.local_exponents.shape[0]


def random_orthonormal(dim: int, k: int, rng: np.random.Generator, project=None) -> np.ndarray:
    """``k`` random orthonormal vectors in ``R^dim`` (optionally projected first)."""
    V = rng.standard_normal((dim, k))
    if project is not None:
        project(V)
    Q, _ = np.linalg.qr(V)
    return np.ascontiguousarray(Q)


@dataclass
class EngineState:
    """Everything needed to continue a run exactly where it stopped.

    ``phase`` is ``"transient"``, ``"align"`` or ``"average"``; ``done`` counts
    the steps (transient) or QR intervals (align, average) completed in it.
    ``log_r`` and ``div`` hold the averaging phase's records so far.
    """

    phase: str
    done: int
    state: np.ndarray
    tangent: np.ndarray
    log_r: np.ndarray
    div: np.ndarray


def lyapunov_spectrum(
    stepper: Stepper,
    y0: np.ndarray,
    k: int,
    *,
    t_total: float,
    t_transient: float = 0.0,
    t_align: float = 0.0,
    qr_every: int = 1,
    rng: np.random.Generator | None = None,
    tol: float | None = None,
    n_batches: int = N_BATCHES,
    progress: Callable[[str, float, float], None] | None = None,
    checkpoint: Callable[[EngineState], None] | None = None,
    resume: EngineState | None = None,
    tangent_mask: np.ndarray | None = None,
) -> LyapunovResult:
    """The ``k`` leading Lyapunov exponents of the map or flow behind ``stepper``.

    Parameters
    ----------
    stepper : Stepper
        The scheme and model (with its step ``dt``).
    y0 : ndarray
        Initial state.
    k : int
        Number of exponents, ``1 <= k <= kernels.tangent_dim``.
    t_total : float
        Length of the averaging phase (the maximum, with ``tol``).
    t_transient : float
        State transient before the tangent vectors start.
    t_align : float
        Tangent transient: QR intervals whose exponents are discarded.
    qr_every : int
        Steps per QR interval.
    rng : numpy.random.Generator
        Source of the random initial tangent vectors.
    tol : float, optional
        Stop as soon as every standard error is at most ``tol`` (checked
        after each chunk, once at least ``2 * n_batches`` intervals exist).
    n_batches : int
        Batches for the batch-means error bars.
    progress : callable, optional
        ``progress(phase, done, total)`` in time units, after each chunk.
    checkpoint : callable, optional
        ``checkpoint(EngineState)`` after each chunk (about 1% of a phase);
        the caller decides whether to store it.
    resume : EngineState, optional
        Continue from a checkpoint of a run with the same arguments; the
        result equals that of the uninterrupted run (the chunks are the same
        steps in the same order).
    tangent_mask : ndarray, shape (dim,), optional
        Subsystem spectra (Carretero-González et al. 1999): the state evolves
        unchanged while the tangent vectors live on the variables where the
        mask is 1 and see the step's Jacobian truncated to them; ``k`` is then
        at most the number of those variables.

    Returns
    -------
    LyapunovResult

    Raises
    ------
    ValueError
        On inconsistent arguments.
    IntegrationError
        If the state or the tangent vectors become non-finite; its
        ``partial`` attribute holds the result of the completed intervals
        (or None before the averaging phase).
    """
    kern = stepper.kernels
    dt = stepper.dt
    k, m = int(k), int(qr_every)
    mask = None
    if tangent_mask is not None:
        mask = (np.asarray(tangent_mask, dtype=np.float64) != 0).astype(np.float64)
        if mask.shape != (kern.dim,):
            raise ValueError(f"tangent_mask must have {kern.dim} entries")
        if not 1 <= k <= int(mask.sum()):
            raise ValueError(f"number of exponents must be between 1 and the subsystem dimension {int(mask.sum())}, got {k}")
    elif not 1 <= k <= kern.tangent_dim:
        raise ValueError(
            f"number of exponents must be between 1 and the tangent dimension "
            f"{kern.tangent_dim}, got {k}"
        )
    if m < 1:
        raise ValueError(f"qr_every must be a positive integer, got {qr_every}")
    for name, value in (("t_total", t_total), ("t_transient", t_transient), ("t_align", t_align)):
        if not math.isfinite(value) or value < 0 or (name == "t_total" and value <= 0):
            raise ValueError(f"{name} must be a {'positive' if name == 't_total' else 'non-negative'} finite time, got {value}")
    tau = m * dt
    n_avg = int(t_total / tau + 1e-9)
    if n_avg < 4:
        raise ValueError(
            f"t_total={t_total:g} holds only {n_avg} QR intervals of {tau:g}; "
            f"use t_total >= {4 * tau:g} (or a smaller qr_every)"
        )
    if tol is not None and not (tol > 0):
        raise ValueError(f"tol must be positive, got {tol}")
    rng = np.random.default_rng() if rng is None else rng
    n_tr = int(round(t_transient / dt))
    n_al = int(round(t_align / tau))
    phases = ("transient", "align", "average")
    if resume is None:
        y = np.array(y0, dtype=np.float64, copy=True)
        if y.shape != (kern.dim,):
            raise ValueError(f"initial state must have shape ({kern.dim},), got {y.shape}")
        st = EngineState("transient", 0, y, np.zeros((kern.dim, 0)), np.empty((n_avg, k)), np.empty(n_avg))
    else:
        if resume.phase not in phases or resume.log_r.shape != (n_avg, k):
            raise ValueError("the checkpoint does not belong to a run with these settings")
        st = resume
    y = st.state

    def chunks(total, done):
        size = max(1, total // 100)
        while done < total:
            step = min(size, total - done)
            yield done, step
            done += step

    def save(phase, done, V):
        if checkpoint is not None:
            checkpoint(EngineState(phase, done, y, V, st.log_r, st.div))

    # 1. state transient
    if st.phase == "transient":
        empty = np.zeros((kern.dim, 0))
        for done, step in chunks(n_tr, st.done):
            completed, _, _ = stepper.run(y, empty, step, 1, qr=False)
            if completed < step:
                t_fail = (done + completed) * dt
                raise _failure(f"the state became non-finite during the transient at t={t_fail:g}", t_fail, None)
            save("transient", done + step, empty)
            if progress:
                progress("transient", (done + step) * dt, n_tr * dt)
        project = kern.project_tangent if mask is None else (lambda V: V.__imul__(mask[:, None]))
        st = EngineState("align", 0, y, random_orthonormal(kern.dim, k, rng, project), st.log_r, st.div)
        save("align", 0, st.tangent)
    V = st.tangent

    # 2. tangent transient
    if st.phase == "align":
        for done, step in chunks(n_al, st.done):
            completed, _, _ = stepper.run(y, V, step, m, qr=True, mask=mask)
            if completed < step:
                t_fail = n_tr * dt + (done + completed) * tau
                raise _failure(f"the integration became non-finite while aligning the tangent vectors at t={t_fail:g}", t_fail, None)
            save("align", done + step, V)
            if progress:
                progress("align", (done + step) * tau, n_al * tau)
        st = EngineState("average", 0, y, V, st.log_r, st.div)

    # 3. averaging
    t0 = n_tr * dt + n_al * tau
    log_r, div = st.log_r, st.div
    filled = st.done
    stop_reason = "t_total"
    for done, step in chunks(n_avg, st.done):
        completed, lr, dv = stepper.run(y, V, step, m, qr=True, mask=mask)
        log_r[done : done + completed] = lr[:completed]
        div[done : done + completed] = dv[:completed]
        filled = done + completed
        if completed < step:
            t_fail = t0 + filled * tau
            partial = _result(log_r[:filled], div[:filled], tau, n_batches, "failed", y, V) if filled >= 2 else None
            raise _failure(f"the integration became non-finite at t={t_fail:g}", t_fail, partial)
        save("average", filled, V)
        if progress:
            progress("spectrum", filled * tau, n_avg * tau)
        if tol is not None and filled >= 2 * n_batches and filled < n_avg:
            stderr, _ = batch_means(log_r[:filled] / tau, n_batches)
            if np.all(stderr <= tol):
                stop_reason = "tol"
                break
    return _result(log_r[:filled], div[:filled], tau, n_batches, stop_reason, y, V)


def _result(log_r, div, tau, n_batches, stop_reason, y, V) -> LyapunovResult:
    local = log_r / tau
    t_avg = local.shape[0] * tau
    exponents = log_r.sum(axis=0) / t_avg
    stderr, method = batch_means(local, n_batches)
    order = np.argsort(-exponents, kind="stable")
    return LyapunovResult(
        exponents=exponents[order],
        stderr=stderr[order],
        local_exponents=local[:, order],
        interval_time=tau,
        t_averaged=t_avg,
        mean_divergence=float(div.sum() / t_avg),
        error_method=method,
        stop_reason=stop_reason,
        state=y.copy(),
        tangent=V.copy(),
    )


def _failure(message, time, partial) -> IntegrationError:
    return IntegrationError(message, time, 0 if partial is None else partial.n_intervals, partial=partial)
