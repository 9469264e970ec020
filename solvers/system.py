"""The system protocol: what a stepper needs to know about a model.

A model supplies *kernels* (functions marked with :func:`solvers.jit.kernel`)
that work on plain float64 arrays and a parameter vector ``p``:

``rhs(y, p, out)``
    Flows: writes ``dy/dt`` into ``out``. Maps: writes the image of ``y``.
``tangent(y, p, V, out)``
    Writes ``J(y) @ V`` into ``out`` for a block ``V`` of shape ``(n, k)``,
    matrix-free: ``J`` is never formed.
``divergence(y, p)``
    Flows: the trace of ``J(y)``. Maps: ``log|det J(y)|``. Used for the
    self-check that the full spectrum sums to its time average.

A semilinear flow ``dy/dt = L y + N(y)`` whose linear part is diagonal in
Fourier space (periodic finite differences) can also supply, for the
exponential integrators, ``nonlinear(y, p, out)``,
``nonlinear_tangent(y, p, V, out)`` and the Fourier symbol of ``L``.

A flow split as ``dy/dt = F_E(y) + F_I(y)`` into a non-stiff part and a
stiff part that is cheap to solve for (implicit-explicit schemes) supplies
``explicit(y, p, out)``, ``explicit_tangent(y, p, V, out)``,
``implicit(y, p, out)``, ``implicit_tangent(y, p, V, out)``,
``implicit_solve(r, p, hg, out)`` (the ``Y`` with ``Y - hg F_I(Y) = r``) and
``implicit_solve_tangent(Y, p, hg, R, out, mask)`` (the ``dY`` with
``dY - hg J_I(Y) dY = R``, at that solution ``Y``; with a non-empty 0/1
``mask``, ``J_I`` truncated to the masked variables, for subsystem spectra).
A model may also supply fused forms of these kernels for speed (one stress
solve for the explicit part, its tangent and the divergence; one
factorisation for the state and tangent stage solves): the optional
``fused_explicit`` and ``fused_stage_solve`` of :class:`Kernels` (contract
in :mod:`solvers.schemes.imex`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class Kernels:
    """Kernels and static facts of one model, ready for a stepper.

    Parameters
    ----------
    kind : {"flow", "map"}
        Continuous time or discrete time.
    dim : int
        Number of state variables.
    rhs, tangent, divergence : callable
        See the module docstring.
    params : ndarray
        Parameter vector passed to every kernel (layout defined by the model).
    nonlinear, nonlinear_tangent : callable, optional
        The semilinear split, for exponential integrators.
    linear_symbol : ndarray, optional
        Shape ``(n_fields, n // 2 + 1)``: eigenvalues of ``L`` for the real
        Fourier modes of each field (``numpy.fft.rfftfreq`` order), with
        ``n = dim // n_fields`` periodic points per field.
    mean_free_fields : tuple of int
        Fields whose spatial mean is conserved by the tangent dynamics and is
        projected out of the tangent vectors (so that the conserved mean does
        not add an exactly-zero exponent). The tangent space then has
        ``dim - len(mean_free_fields)`` dimensions.
    fused_explicit, fused_stage_solve : callable, optional
        Faster equivalents of the IMEX kernels' combinations (see :mod:`solvers.schemes.imex`).
    n_fields : int
        Number of fields: the state is the fields one after another, each on
        ``dim // n_fields`` points (``dim`` must be a multiple). Fixes where
        the ``mean_free_fields`` lie and the layout of ``linear_symbol``.

    Raises
    ------
    ValueError
        If ``kind`` is unknown, ``n_fields`` does not divide ``dim``, a mean-free
        field does not exist, or ``linear_symbol`` does not have one row of
        ``dim // n_fields // 2 + 1`` modes per field.
    """

    kind: str
    dim: int
    rhs: Callable
    tangent: Callable
    divergence: Callable
    params: np.ndarray
    nonlinear: Callable | None = None
    nonlinear_tangent: Callable | None = None
    linear_symbol: np.ndarray | None = None
    mean_free_fields: tuple = field(default=())
    explicit: Callable | None = None
    explicit_tangent: Callable | None = None
    implicit: Callable | None = None
    implicit_tangent: Callable | None = None
    implicit_solve: Callable | None = None
    implicit_solve_tangent: Callable | None = None
    fused_explicit: Callable | None = None
    fused_stage_solve: Callable | None = None
    n_fields: int = 1

    def __post_init__(self):
        if self.kind not in ("flow", "map"):
            raise ValueError(f"kind must be 'flow' or 'map', not {self.kind!r}")
        object.__setattr__(self, "params", np.ascontiguousarray(self.params, dtype=np.float64))
        nf = self.n_fields
        if isinstance(nf, bool) or int(nf) != nf or nf < 1 or self.dim % nf:
            raise ValueError(f"n_fields must be a positive integer dividing dim={self.dim}, got {nf!r}")
        object.__setattr__(self, "n_fields", int(nf))
        bad = [f for f in self.mean_free_fields if not 0 <= f < nf]
        if bad:
            raise ValueError(f"mean_free_fields {bad} do not exist among the {nf} field(s)")
        if self.linear_symbol is not None:
            modes = self.dim // nf // 2 + 1
            if np.ndim(self.linear_symbol) != 2 or np.shape(self.linear_symbol) != (nf, modes):
                raise ValueError(
                    f"linear_symbol must have shape (n_fields, n // 2 + 1) = ({nf}, {modes}), "
                    f"got {np.shape(self.linear_symbol)}"
                )

    @property
    def is_split(self) -> bool:
        """Has the implicit-explicit split."""
        return self.implicit_solve is not None

    @property
    def tangent_dim(self) -> int:
        """Dimension of the tangent space the exponents live in."""
        return self.dim - len(self.mean_free_fields)

    @property
    def is_semilinear(self) -> bool:
        return self.nonlinear is not None and self.linear_symbol is not None

    def project_tangent(self, V: np.ndarray) -> np.ndarray:
        """Remove the spatial mean of the ``mean_free_fields`` from ``V`` in place."""
        if self.mean_free_fields:
            n = self.dim // self.n_fields
            blocks = V.reshape(self.n_fields, n, V.shape[-1])
            for f in self.mean_free_fields:
                blocks[f] -= blocks[f].mean(axis=0)
        return V
