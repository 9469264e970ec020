"""The Jacobian determinant of the step a scheme actually takes.

The QR engine multiplies the Jacobians ``M_s`` of the discrete steps
``y_{s+1} = Phi(y_s)`` that the scheme iterates, so the sum of the full
spectrum is exactly the time average of ``log|det M_s|`` along the same
trajectory (the product of the ``|R_ii|`` of a QR of ``M Q`` is
``|det M|``):

    sum_i lambda_i = lim (1 / (N dt)) sum_s log|det M_s|        (the discrete identity)

The continuous divergence ``tr J`` that the sum check compares with is only
the limit ``dt -> 0`` of ``log|det M| / dt``: for a resolved step the two
agree to the scheme's truncation error, for the unresolved stiff modes of an
exponential or implicit scheme they do not (``log|det M|`` counts what the
scheme does to those modes, ``tr J`` what the flow would do).

:func:`step_log_det` computes ``log|det M|`` at one state by propagating an
orthonormal basis of the tangent space through one step with the stepper's
own tangent and taking a dense ``slogdet``; :func:`mean_step_log_det`
averages it along a trajectory, per unit time. Both cost ``dim`` tangent
vectors per step: for small systems (up to a few hundred variables).

:func:`uncompiled` gives a stepper that runs its interval loop as plain
Python (no numba compilation), for a few steps of a check.

:func:`imex_step_reference` is the independent side of the identity for an
implicit-explicit scheme: one step of an IMEX Runge-Kutta pair and its
Jacobian ``M``, in dense NumPy, from a model's dense references of the two
parts and their Jacobians (no kernel, no stepper). A tangent that is not the
exact linearisation of the step the stepper takes shows as a sum of
exponents off the mean ``log|det M|`` of this reference along the same
trajectory (``benchmarks/bench_sum_check.py --identity``).

References
----------
.. [1] G. Benettin, L. Galgani, A. Giorgilli, J.-M. Strelcyn, Meccanica 15,
   9 (1980): the exponents from the QR of products of step Jacobians.
.. [2] E. Hairer, G. Wanner, *Solving Ordinary Differential Equations II*,
   2nd ed., Springer (1996), Sect. IV.2: the stability function of a scheme,
   the factor it applies to a stiff linear mode per step.
.. [3] U. M. Ascher, S. J. Ruuth, R. J. Spiteri, Appl. Numer. Math. 25, 151
   (1997), Sect. 2: the stages of an IMEX Runge-Kutta pair with a diagonally
   implicit part.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from analysis.correlated import batch_means  # the one leaf solvers may import (see solvers/__init__)
from solvers.schemes.base import Stepper
from solvers.schemes.tableaux import ARS222, ImexTableau

__all__ = ["StepDeterminant", "imex_step_reference", "mean_step_log_det", "step_log_det", "tangent_basis",
           "uncompiled"]

#: Newton's iteration of a reference stage solve stops when its update is below this many ulps of the state
#: (a stage linear in the implicit unknowns, as the elastomer's, is solved by the first update; the second
#: only measures the round-off of the first)
NEWTON_ULPS = 64.0
#: ... or fails after this many updates
NEWTON_MAX = 50


def uncompiled(stepper: Stepper) -> Stepper:
    """A shallow copy of ``stepper`` whose interval loop runs as plain Python (nothing is compiled).

    A compiled stepper's loop is ``_kernel`` and its ``py_func`` is the same
    loop in Python (:class:`solvers.schemes.base.CompiledStepper`); a Python
    stepper is returned unchanged. Slow per step, but free of compilation:
    for the few steps of a model check.
    """
    fn = getattr(getattr(stepper, "_kernel", None), "py_func", None)
    if fn is None:
        return stepper
    clone = copy.copy(stepper)
    clone._kernel = fn
    return clone


def tangent_basis(stepper: Stepper) -> np.ndarray:
    """An orthonormal basis of the tangent space, shape ``(dim, tangent_dim)``.

    The identity, less the directions of the conserved means of
    ``Kernels.mean_free_fields`` (which the engine projects out).
    """
    k = stepper.kernels
    if not k.mean_free_fields:
        return np.eye(k.dim)
    P = k.project_tangent(np.eye(k.dim))
    U, s, _ = np.linalg.svd(P)
    return np.ascontiguousarray(U[:, : k.tangent_dim])


def step_log_det(stepper: Stepper, y: np.ndarray, basis: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """``log|det M|`` of one step of ``stepper`` from ``y``, and the state after the step.

    Parameters
    ----------
    stepper : Stepper
        The scheme with its step size.
    y : ndarray, shape (dim,)
        The state (not modified).
    basis : ndarray, optional
        :func:`tangent_basis` of the stepper (computed if not given).

    Returns
    -------
    log_det : float
        ``log|det Q^T M Q|`` with ``Q`` the basis: the step's Jacobian on the
        tangent space the exponents live in (``-inf`` if it is singular).
    y_next : ndarray
        The state one step later.
    """
    Q = tangent_basis(stepper) if basis is None else basis
    y1 = np.array(y, dtype=np.float64)
    V = np.ascontiguousarray(Q.copy())
    done, _, _ = stepper.run(y1, V, 1, 1, qr=False)
    if done < 1:
        return float("nan"), y1
    _, log_det = np.linalg.slogdet(Q.T @ V)
    return float(log_det), y1


@dataclass(frozen=True)
class StepDeterminant:
    """The time average of ``log|det M|`` of the steps along a trajectory.

    Attributes
    ----------
    mean : float
        ``sum_s log|det M_s| / (N dt)`` (maps: per iteration).
    stderr : float
        Batch-means standard error of ``mean`` (:func:`analysis.correlated.batch_means`; inf for one step).
    n_steps : int
        Steps averaged.
    state : ndarray
        The state after the last step.
    """

    mean: float
    stderr: float
    n_steps: int
    state: np.ndarray


def mean_step_log_det(stepper: Stepper, y: np.ndarray, n_steps: int) -> StepDeterminant:
    """Average ``log|det M|`` per unit time over ``n_steps`` steps from ``y`` (see the module notes).

    Parameters
    ----------
    stepper : Stepper
    y : ndarray, shape (dim,)
        Initial state (not modified).
    n_steps : int
        Number of steps (at least 1).

    Returns
    -------
    StepDeterminant

    Raises
    ------
    ValueError
        If ``n_steps < 1``, or the trajectory becomes non-finite.
    """
    n_steps = int(n_steps)
    if n_steps < 1:
        raise ValueError(f"n_steps must be at least 1, got {n_steps}")
    Q = tangent_basis(stepper)
    values = np.empty(n_steps)
    state = np.array(y, dtype=np.float64)
    for s in range(n_steps):
        values[s], state = step_log_det(stepper, state, Q)
        if not np.isfinite(values[s]):
            raise ValueError(f"the step's Jacobian determinant is not finite at step {s}")
    per_time = values / stepper.dt
    stderr = float(batch_means(per_time)[0]) if n_steps >= 2 else float("inf")
    return StepDeterminant(float(per_time.mean()), stderr, n_steps, state)


def _stage_solve(r, hg, f_implicit, jac_implicit):
    """``Y - hg F_I(Y) = r`` by Newton's method, and ``dY/dr = (I - hg J_I(Y))^{-1}``."""
    eye = np.eye(r.size)
    Y = r.copy()
    for _ in range(NEWTON_MAX):
        update = np.linalg.solve(eye - hg * jac_implicit(Y), Y - hg * f_implicit(Y) - r)
        Y = Y - update
        if np.max(np.abs(update)) <= NEWTON_ULPS * np.finfo(float).eps * max(1.0, float(np.max(np.abs(Y)))):
            return Y, np.linalg.inv(eye - hg * jac_implicit(Y))
    raise ValueError(f"the reference stage solve did not converge in {NEWTON_MAX} Newton updates")


def imex_step_reference(y, h: float, f_explicit, f_implicit, jac_explicit, jac_implicit,
                        pair: ImexTableau = ARS222) -> tuple[np.ndarray, np.ndarray]:
    """One step of the IMEX pair ``pair`` and its Jacobian, in dense NumPy from a model's references.

    The general stages of an IMEX Runge-Kutta pair with an explicit tableau
    ``(a, b)`` and a diagonally implicit one ``(a~, b~)`` [3]_, and their
    derivative by the chain rule, stage by stage:

        Y_i = r_i + h a~_ii F_I(Y_i),   r_i = y + h sum_{j<i} (a_ij F_E(Y_j) + a~_ij F_I(Y_j))
        y'  = y + h sum_i (b_i F_E(Y_i) + b~_i F_I(Y_i))
        dY_i = (I - h a~_ii J_I(Y_i))^{-1} (I + h sum_{j<i} (a_ij J_E(Y_j) + a~_ij J_I(Y_j)) dY_j)
        M   = I + h sum_i (b_i J_E(Y_i) + b~_i J_I(Y_i)) dY_i

    Written apart from :mod:`solvers.schemes.imex` (which hard-codes the
    stages of ARS(2,2,2), using that both its tableaux are stiffly accurate):
    dense, for small systems (a few hundred variables at most).

    Parameters
    ----------
    y : ndarray, shape (dim,)
        The state (not modified).
    h : float
        The step.
    f_explicit, f_implicit : callable
        ``F_E(y)``, ``F_I(y)``: the two parts of the right-hand side.
    jac_explicit, jac_implicit : callable
        Their Jacobians, dense ``(dim, dim)``.
    pair : ImexTableau
        The scheme (default ARS(2,2,2), the one :class:`solvers.schemes.imex.IMEX` takes).

    Returns
    -------
    y_next : ndarray, shape (dim,)
    M : ndarray, shape (dim, dim)
        ``d y_next / d y``.

    Raises
    ------
    ValueError
        If a stage solve does not converge.
    """
    A, b = pair.explicit.A, pair.explicit.b
    Ai, bi = pair.implicit.A, pair.implicit.b
    y = np.array(y, dtype=np.float64)
    eye = np.eye(y.size)
    stages, tangents, fe, fi, je, ji = [], [], [], [], [], []
    for i in range(pair.explicit.stages):
        r = y.copy()
        dr = eye.copy()
        for j in range(i):
            if A[i][j] != 0.0:
                r += h * A[i][j] * fe[j]
                dr += h * A[i][j] * (je[j] @ tangents[j])
            if Ai[i][j] != 0.0:
                r += h * Ai[i][j] * fi[j]
                dr += h * Ai[i][j] * (ji[j] @ tangents[j])
        if Ai[i][i] != 0.0:
            Y, dS = _stage_solve(r, h * Ai[i][i], f_implicit, jac_implicit)
            dY = dS @ dr
        else:
            Y, dY = r, dr
        stages.append(Y)
        tangents.append(dY)
        fe.append(f_explicit(Y))
        fi.append(f_implicit(Y))
        je.append(jac_explicit(Y))
        ji.append(jac_implicit(Y))
    y_next = y.copy()
    M = eye.copy()
    for i in range(len(stages)):
        y_next += h * (b[i] * fe[i] + bi[i] * fi[i])
        M += h * ((b[i] * je[i] + bi[i] * ji[i]) @ tangents[i])
    return y_next, M
