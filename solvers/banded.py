"""Periodic (cyclic) and mirror-reflected banded linear systems, as jitted kernels.

Solves ``M x = b`` where ``M = diag(d) + a * C`` and ``C`` is the circulant
matrix of a stencil of half-width ``w`` on ``n`` periodic points: the
Helmholtz problem ``(1 - d2x) sigma = sigma0`` and implicit diffusion with a
state-dependent local rate both have this form. Such matrices are symmetric
positive definite here, so LU without pivoting is stable.

For no-flux boundaries the stencil is applied to the even mirror extension
of the cells (``x[-1 - j] = x[j]``, ``x[n + j] = x[n - 1 - j]``):
:func:`reflected_banded_factor_masked` folds the stencil onto the ``n``
cells, which keeps the matrix banded (no corners, no Woodbury step).

Method: ``M = T + S K S^T``, where ``T`` is ``M`` without its periodic
corners (banded, factored by banded LU) and the corners form a rank-``2w``
correction solved by the Sherman–Morrison–Woodbury formula. Cost
``O(n w^2)`` to factor and ``O(n w)`` per right-hand side. These kernels run
inside numba-compiled steppers, where LAPACK's banded solvers cannot be
called; the NumPy reference in the tests is ``numpy.linalg.solve`` on the
dense matrix.

References
----------
.. [1] G. H. Golub, C. F. Van Loan, Matrix Computations, 4th ed., Sect. 4.3
   (banded LU) and 2.1.4 (Sherman–Morrison–Woodbury).
"""

from __future__ import annotations

import math

import numpy as np

from .jit import kernel


@kernel
def cyclic_banded_factor(d, a, stencil):
    """Factor ``M = diag(d) + a * circulant(stencil)``."""
    return cyclic_banded_factor_masked(d, a, stencil, np.zeros(0))


@kernel
def cyclic_banded_factor_masked(d, a, stencil, keep):
    """Factor ``M = diag(d) + a * circulant(stencil)``, optionally restricted to a subsystem.

    With a non-empty 0/1 array ``keep``, the couplings of every variable with
    ``keep == 0`` are removed and its row becomes the identity: solving then
    gives the subsystem's own system on the kept variables (the matrix
    truncated to them) and leaves the others equal to the right-hand side.

    Parameters
    ----------
    d : ndarray, shape (n,)
        Diagonal addition.
    a : float
        Scale of the stencil.
    stencil : ndarray, shape (2w + 1,)
        Weights at offsets ``-w..w``.

    Returns
    -------
    lu : ndarray, shape (n, 2w + 1)
        Banded LU of the non-periodic part (row i, column ``w + j - i``).
    z : ndarray, shape (n, 2w)
        ``T^{-1} S``.
    ck : ndarray, shape (2w, 2w)
        ``(I + K S^T T^{-1} S)^{-1} K``.
    """
    n = d.size
    w = (stencil.size - 1) // 2
    lu = np.zeros((n, 2 * w + 1))
    masked = keep.size > 0
    for i in range(n):
        for o in range(-w, w + 1):
            if 0 <= i + o < n and not (masked and (keep[i] == 0.0 or keep[i + o] == 0.0)):
                lu[i, w + o] = a * stencil[w + o]
        lu[i, w] += d[i]
        if masked and keep[i] == 0.0:
            lu[i, w] = 1.0
    banded_factor_in_place(lu)
    m = 2 * w
    z = np.zeros((n, m))
    K = np.zeros((m, m))
    for r in range(w):
        z[r, r] = 1.0
        z[n - w + r, w + r] = 1.0
    # corners: row r < w, column n - w + c (offset c - w - r < 0 wraps); and the transpose pattern
    for r in range(w):
        for c in range(w):
            o = (n - w + c) - r - n  # offset of the wrapped top-right entry
            if -w <= o <= -1 and not (masked and (keep[r] == 0.0 or keep[n - w + c] == 0.0)):
                K[r, w + c] = a * stencil[w + o]
            o = c - (n - w + r) + n  # offset of the wrapped bottom-left entry
            if 1 <= o <= w and not (masked and (keep[n - w + r] == 0.0 or keep[c] == 0.0)):
                K[w + r, c] = a * stencil[w + o]
    banded_solve(lu, z)
    small = np.eye(m)
    for r in range(m):
        for c in range(m):
            s = 0.0
            for q in range(m):
                s += K[r, q] * z[q if q < w else n - m + q, c]
            small[r, c] += s
    finite = True
    for r in range(m):
        for c in range(m):
            if not math.isfinite(small[r, c]):
                finite = False
    if m > 0 and finite:
        ck = np.linalg.solve(small, K)
    else:  # a blown-up state: propagate non-finite numbers for the caller to detect, never raise here
        ck = K * math.nan if m > 0 else K
    return lu, z, ck


@kernel
def reflect_index(j, n):
    """Cell of the even mirror extension: ``-1 - j`` left of 0, ``2n - 1 - j`` right of ``n - 1``."""
    if j < 0:
        return -1 - j
    if j >= n:
        return 2 * n - 1 - j
    return j


@kernel
def reflected_banded_factor_masked(d, a, stencil, keep):
    """Factor ``M = diag(d) + a * R``, ``R`` the stencil on the mirror-extended cells.

    ``(R x)_i = sum_o stencil[w + o] x[reflect(i + o)]`` (see
    :func:`reflect_index`; needs ``n >= w``). ``keep`` as in
    :func:`cyclic_banded_factor_masked`. Returns factors in the layout of
    :func:`cyclic_banded_factor_masked` with an empty corner correction, so
    :func:`cyclic_banded_solve` solves with them.
    """
    n = d.size
    w = (stencil.size - 1) // 2
    lu = np.zeros((n, 2 * w + 1))
    masked = keep.size > 0
    for i in range(n):
        for o in range(-w, w + 1):
            j = reflect_index(i + o, n)
            if not (masked and (keep[i] == 0.0 or keep[j] == 0.0)):
                lu[i, w + j - i] += a * stencil[w + o]
        lu[i, w] += d[i]
        if masked and keep[i] == 0.0:
            lu[i, w] = 1.0
    banded_factor_in_place(lu)
    return lu, np.zeros((n, 0)), np.zeros((0, 0))


@kernel
def banded_factor_in_place(lu):
    """LU without pivoting of a banded matrix (row i, column ``w + j - i``), in place."""
    n, width = lu.shape
    w = (width - 1) // 2
    for col in range(n):
        piv = lu[col, w]
        for i in range(col + 1, min(col + w + 1, n)):
            factor = lu[i, w + col - i] / piv
            lu[i, w + col - i] = factor
            for j in range(col + 1, min(col + w + 1, n)):
                lu[i, w + j - i] -= factor * lu[col, w + j - col]


@kernel
def banded_solve(lu, B):
    """Solve ``T X = B`` in place for the banded LU ``lu``; ``B`` is (n, k)."""
    n, width = lu.shape
    w = (width - 1) // 2
    k = B.shape[1]
    for i in range(n):
        for j in range(max(0, i - w), i):
            f = lu[i, w + j - i]
            for c in range(k):
                B[i, c] -= f * B[j, c]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, min(n, i + w + 1)):
            f = lu[i, w + j - i]
            for c in range(k):
                B[i, c] -= f * B[j, c]
        inv = 1.0 / lu[i, w]
        for c in range(k):
            B[i, c] *= inv


@kernel
def cyclic_banded_solve(lu, z, ck, B):
    """Solve ``M X = B`` in place (``B`` is (n, k)) with the factors of :func:`cyclic_banded_factor`."""
    banded_solve(lu, B)
    n, m = z.shape
    w = m // 2
    k = B.shape[1]
    t = np.empty(m)
    for c in range(k):
        for q in range(m):
            t[q] = B[q if q < w else n - m + q, c]  # S^T y
        for r in range(m):
            u = 0.0
            for q in range(m):
                u += ck[r, q] * t[q]
            for i in range(n):
                B[i, c] -= z[i, r] * u
