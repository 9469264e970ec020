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
``O(n w^2)`` to factor and ``O(n w)`` per right-hand side; the correction's
columns ``T^{-1} S`` decay away from the corners, and the rows where they
are negligible (below 1e-30 of their scale, :func:`corner_solve`) are
dropped, so for a strongly diagonally dominant matrix (the implicit stage
of the elastomer) the correction costs O(w^2) rows, whatever n. These kernels run
inside numba-compiled steppers, where LAPACK's banded solvers cannot be
called; the NumPy reference in the tests is ``numpy.linalg.solve`` on the
dense matrix.

Layout for speed: a block of right-hand sides is ``(n, k)`` in C order and
every loop runs over the columns innermost (contiguous, vectorised); a block
may sit at a row offset of a taller array (:func:`cyclic_banded_solve_rows`:
one field of a state-shaped tangent block, solved in place without copies).
One right-hand side has its own 1-D solver (:func:`cyclic_banded_solve_vector`),
without the per-row loop overhead of a width-1 block.

References
----------
.. [1] G. H. Golub, C. F. Van Loan, Matrix Computations, 4th ed., Sect. 4.3
   (banded LU) and 2.1.4 (Sherman–Morrison–Woodbury).
"""

from __future__ import annotations

import math

import numpy as np

from solvers.jit import kernel

#: entries of T^{-1} S below this (relative to their column's scale) are dropped (see corner_solve)
FLUSH = 1e-30


@kernel
def cyclic_banded_factor(d, a, stencil):
    """Factor ``M = diag(d) + a * circulant(stencil)``."""
    return cyclic_banded_factor_masked(d, a, stencil, np.zeros(0))


@kernel
def solve_small(A, B):
    """``A^{-1} B`` for a small dense ``A`` (m x m), Gaussian elimination with partial pivoting.

    Replaces ``numpy.linalg.solve`` for the ``2w x 2w`` Woodbury system: a
    LAPACK call from compiled code costs more than the elimination itself
    here (m = 6 at most). A zero pivot gives non-finite numbers, never an
    exception, for the caller to detect.
    """
    m = A.shape[0]
    k = B.shape[1]
    M = A.copy()
    X = B.copy()
    for col in range(m):
        piv = col
        for r in range(col + 1, m):
            if abs(M[r, col]) > abs(M[piv, col]):
                piv = r
        if piv != col:
            for c in range(m):
                M[col, c], M[piv, c] = M[piv, c], M[col, c]
            for c in range(k):
                X[col, c], X[piv, c] = X[piv, c], X[col, c]
        if M[col, col] == 0.0:
            return X * math.nan
        inv = 1.0 / M[col, col]
        for r in range(col + 1, m):
            f = M[r, col] * inv
            if f != 0.0:
                for c in range(col + 1, m):
                    M[r, c] -= f * M[col, c]
                for c in range(k):
                    X[r, c] -= f * X[col, c]
    for col in range(m - 1, -1, -1):
        inv = 1.0 / M[col, col]
        for c in range(k):
            s = X[col, c]
            for q in range(col + 1, m):
                s -= M[col, q] * X[q, c]
            X[col, c] = s * inv
    return X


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
        Banded LU of the non-periodic part (row i, column ``w + j - i``;
        the diagonal holds the reciprocal pivots, see
        :func:`banded_factor_in_place`).
    z : ndarray, shape (2t, 2w)
        The rows of ``T^{-1} S`` within ``t`` of either end (first the top
        ``t`` rows, then the bottom ``t``), ``2t = n`` when none is dropped;
        the rows between are negligible (see :func:`corner_solve`).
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
    K = np.zeros((m, m))
    # corners: row r < w, column n - w + c (offset c - w - r < 0 wraps); and the transpose pattern
    for r in range(w):
        for c in range(w):
            o = (n - w + c) - r - n  # offset of the wrapped top-right entry
            if -w <= o <= -1 and not (masked and (keep[r] == 0.0 or keep[n - w + c] == 0.0)):
                K[r, w + c] = a * stencil[w + o]
            o = c - (n - w + r) + n  # offset of the wrapped bottom-left entry
            if 1 <= o <= w and not (masked and (keep[n - w + r] == 0.0 or keep[c] == 0.0)):
                K[w + r, c] = a * stencil[w + o]
    full, t = corner_solve(lu, w)
    small = np.eye(m)
    for r in range(m):
        for c in range(m):
            s = 0.0
            for q in range(m):
                s += K[r, q] * full[q if q < w else n - m + q, c]
            small[r, c] += s
    finite = True
    for r in range(m):
        for c in range(m):
            if not math.isfinite(small[r, c]):
                finite = False
    if m > 0 and finite:
        ck = solve_small(small, K)
    else:  # a blown-up state: propagate non-finite numbers for the caller to detect, never raise here
        ck = K * math.nan if m > 0 else K
    return lu, compact_corner_rows(full, t), ck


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
    """LU without pivoting of a banded matrix (row i, column ``w + j - i``), in place.

    On return the strict lower band holds L (unit diagonal), the upper band
    U, and the diagonal the reciprocal pivots ``1 / u_ii``, which is what the
    solves multiply by (no division per row of a solve). Half-widths 1 and 3
    (the elastomer's stencils at order 2 and 4) have a row-by-row version
    whose loop-carried chain (reciprocal, multiplier, next pivot) stays in
    registers; other widths take the general column sweep.
    """
    n, width = lu.shape
    w = (width - 1) // 2
    if w == 3 and n >= 4:
        _factor_w3(lu)
        return
    if w == 1 and n >= 2:
        _factor_w1(lu)
        return
    for col in range(n):
        inv = 1.0 / lu[col, w]
        for i in range(col + 1, min(col + w + 1, n)):
            factor = lu[i, w + col - i] * inv
            lu[i, w + col - i] = factor
            for j in range(col + 1, min(col + w + 1, n)):
                lu[i, w + j - i] -= factor * lu[col, w + j - col]
        lu[col, w] = inv


@kernel
def _factor_w1(lu):
    """Tridiagonal case of :func:`banded_factor_in_place`."""
    n = lu.shape[0]
    r = 1.0 / lu[0, 1]
    lu[0, 1] = r
    for i in range(1, n):
        l1 = lu[i, 0] * r
        lu[i, 0] = l1
        r = 1.0 / (lu[i, 1] - l1 * lu[i - 1, 2])
        lu[i, 1] = r


@kernel
def _factor_w3(lu):
    """Half-width 3 case of :func:`banded_factor_in_place` (Doolittle, row by row).

    Row i: ``l_ij = (a_ij - sum_q l_iq u_qj) / u_jj`` for j = i-3..i-1, then
    ``u_ij = a_ij - sum_q l_iq u_qj`` for j = i..i+2 (q over the previous
    rows within the band). ``u_{q, j}`` sits at ``lu[q, 3 + j - q]``.
    """
    n = lu.shape[0]
    # rows 0..2: the same formulas without the rows above the matrix
    r0 = 1.0 / lu[0, 3]
    lu[0, 3] = r0
    l1 = lu[1, 2] * r0
    lu[1, 2] = l1
    r1 = 1.0 / (lu[1, 3] - l1 * lu[0, 4])
    lu[1, 3] = r1
    lu[1, 4] -= l1 * lu[0, 5]
    lu[1, 5] -= l1 * lu[0, 6]
    l2 = lu[2, 1] * r0
    l1 = (lu[2, 2] - l2 * lu[0, 4]) * r1
    lu[2, 1] = l2
    lu[2, 2] = l1
    r2 = 1.0 / (lu[2, 3] - l2 * lu[0, 5] - l1 * lu[1, 4])
    lu[2, 3] = r2
    lu[2, 4] -= l2 * lu[0, 6] + l1 * lu[1, 5]
    lu[2, 5] -= l1 * lu[1, 6]
    # rolling reciprocals r0, r1, r2 of rows i-3, i-2, i-1
    for i in range(3, n):
        l3 = lu[i, 0] * r0
        l2 = (lu[i, 1] - l3 * lu[i - 3, 4]) * r1
        l1 = (lu[i, 2] - l3 * lu[i - 3, 5] - l2 * lu[i - 2, 4]) * r2
        lu[i, 0] = l3
        lu[i, 1] = l2
        lu[i, 2] = l1
        r = 1.0 / (lu[i, 3] - l3 * lu[i - 3, 6] - l2 * lu[i - 2, 5] - l1 * lu[i - 1, 4])
        lu[i, 3] = r
        lu[i, 4] -= l2 * lu[i - 2, 6] + l1 * lu[i - 1, 5]
        lu[i, 5] -= l1 * lu[i - 1, 6]
        r0, r1, r2 = r1, r2, r


@kernel
def corner_solve(lu, w):
    """``Z = T^{-1} S`` (n, 2w) for the banded LU ``lu``, negligible entries set to zero.

    ``S`` holds the unit columns of the first and last ``w`` rows. The
    columns of Z decay geometrically away from their corner (for the implicit
    stage matrix of the elastomer by about 0.05 per cell, for its Helmholtz
    matrix by about 0.9), so entries below ``FLUSH`` times their column's
    scale (1 after the unit lower sweep, the largest inverse pivot after the
    upper sweep) are set to zero as they are computed, and a sweep stops
    once ``w`` consecutive rows are zero (every row beyond is then zero
    too). Dropping them changes a solution by about ``FLUSH`` relative to
    its norm (for these well-conditioned matrices), 14 orders of magnitude
    below round-off; it makes the corner correction cost O(w^2 log(1/FLUSH))
    instead of O(n w^2) per factorisation, and keeps the arithmetic out of
    subnormal numbers (about a hundred cycles per operation on x86;
    measured before: a 16-vector solve at n = 256 took 3.5 times its time
    at n = 128). NaN and inf are never dropped (a comparison with NaN is
    false).
    """
    n = lu.shape[0]
    if w == 3 and n >= 16:
        return _corner_w3(lu)
    m = 2 * w
    Z = np.zeros((n, m))
    for r in range(w):
        Z[r, r] = 1.0
        Z[n - w + r, w + r] = 1.0
    # lower sweep (unit L), top columns: from row 0 down, until w rows in a row are zero
    top = n  # rows [top, n) of the top columns are zero
    last = w - 1
    for i in range(1, n):
        if i > last + w:
            top = i
            break
        alive = False
        for c in range(w):
            s = Z[i, c]
            for j in range(max(0, i - w), i):
                s -= lu[i, w + j - i] * Z[j, c]
            if abs(s) < FLUSH:
                s = 0.0
            else:
                alive = True
            Z[i, c] = s
        if alive:
            last = i
    # lower sweep, bottom columns: zero above row n - w
    for i in range(n - w + 1, n):
        for c in range(w, m):
            s = Z[i, c]
            for j in range(max(n - w, i - w), i):
                s -= lu[i, w + j - i] * Z[j, c]
            Z[i, c] = s
    scale = 0.0
    for i in range(n):
        scale = max(scale, abs(lu[i, w]))  # the reciprocal pivots
    tiny = FLUSH * scale
    # upper sweep, bottom columns: from row n - 1 up, until w rows in a row are zero
    bottom = 0  # rows [0, bottom) of the bottom columns are zero
    first = n - w
    for i in range(n - 1, -1, -1):
        if i < n - w and i + w < first:
            bottom = i + 1
            break
        alive = False
        inv = lu[i, w]
        for c in range(w, m):
            s = Z[i, c]
            for j in range(i + 1, min(n, i + w + 1)):
                s -= lu[i, w + j - i] * Z[j, c]
            s *= inv
            if abs(s) < tiny:
                s = 0.0
            else:
                alive = True
            Z[i, c] = s
        if alive:
            first = i
    # upper sweep, top columns: rows [0, top)
    for i in range(min(top, n) - 1, -1, -1):
        inv = lu[i, w]
        for c in range(w):
            s = Z[i, c]
            for j in range(i + 1, min(n, i + w + 1)):
                s -= lu[i, w + j - i] * Z[j, c]
            s *= inv
            if abs(s) < tiny:
                s = 0.0
            Z[i, c] = s
    return Z, max(top, n - bottom)


@kernel
def _corner_w3(lu):
    """:func:`corner_solve` for half-width 3, the three previous rows of each column in registers."""
    n = lu.shape[0]
    Z = np.zeros((n, 6))
    for r in range(3):
        Z[r, r] = 1.0
        Z[n - 3 + r, 3 + r] = 1.0
    # lower sweep, top columns: rows 1, 2 by hand, then from row 3 until three rows in a row are zero
    for c in range(3):
        Z[1, c] -= lu[1, 2] * Z[0, c]
        Z[2, c] = (Z[2, c] - lu[2, 1] * Z[0, c]) - lu[2, 2] * Z[1, c]
    x30, x31, x32 = Z[0, 0], Z[0, 1], Z[0, 2]
    x20, x21, x22 = Z[1, 0], Z[1, 1], Z[1, 2]
    x10, x11, x12 = Z[2, 0], Z[2, 1], Z[2, 2]
    top = n
    zero_rows = 0
    for i in range(3, n):
        l3, l2, l1 = lu[i, 0], lu[i, 1], lu[i, 2]
        v0 = ((0.0 - l3 * x30) - l2 * x20) - l1 * x10
        v1 = ((0.0 - l3 * x31) - l2 * x21) - l1 * x11
        v2 = ((0.0 - l3 * x32) - l2 * x22) - l1 * x12
        if abs(v0) < FLUSH:
            v0 = 0.0
        if abs(v1) < FLUSH:
            v1 = 0.0
        if abs(v2) < FLUSH:
            v2 = 0.0
        Z[i, 0], Z[i, 1], Z[i, 2] = v0, v1, v2
        if v0 == 0.0 and v1 == 0.0 and v2 == 0.0:
            zero_rows += 1
            if zero_rows == 3:
                top = i + 1
                break
        else:
            zero_rows = 0
        x30, x31, x32, x20, x21, x22, x10, x11, x12 = x20, x21, x22, x10, x11, x12, v0, v1, v2
    # lower sweep, bottom columns: zero above row n - 3
    for c in range(3, 6):
        Z[n - 2, c] -= lu[n - 2, 2] * Z[n - 3, c]
        Z[n - 1, c] = (Z[n - 1, c] - lu[n - 1, 1] * Z[n - 3, c]) - lu[n - 1, 2] * Z[n - 2, c]
    scale = 0.0
    for i in range(n):
        scale = max(scale, abs(lu[i, 3]))  # the reciprocal pivots
    tiny = FLUSH * scale
    # upper sweep, both groups: the last three rows by hand
    for c in range(6):
        Z[n - 1, c] *= lu[n - 1, 3]
        Z[n - 2, c] = (Z[n - 2, c] - lu[n - 2, 4] * Z[n - 1, c]) * lu[n - 2, 3]
        Z[n - 3, c] = ((Z[n - 3, c] - lu[n - 3, 5] * Z[n - 1, c]) - lu[n - 3, 4] * Z[n - 2, c]) * lu[n - 3, 3]
        for i in range(n - 3, n):
            if abs(Z[i, c]) < tiny:
                Z[i, c] = 0.0
    # bottom columns: from row n - 4 up, until three rows in a row are zero
    x30, x31, x32 = Z[n - 1, 3], Z[n - 1, 4], Z[n - 1, 5]
    x20, x21, x22 = Z[n - 2, 3], Z[n - 2, 4], Z[n - 2, 5]
    x10, x11, x12 = Z[n - 3, 3], Z[n - 3, 4], Z[n - 3, 5]
    bottom = 0
    zero_rows = 0
    for i in range(n - 4, -1, -1):
        u3, u2, u1, r = lu[i, 6], lu[i, 5], lu[i, 4], lu[i, 3]
        v0 = (((0.0 - u3 * x30) - u2 * x20) - u1 * x10) * r
        v1 = (((0.0 - u3 * x31) - u2 * x21) - u1 * x11) * r
        v2 = (((0.0 - u3 * x32) - u2 * x22) - u1 * x12) * r
        if abs(v0) < tiny:
            v0 = 0.0
        if abs(v1) < tiny:
            v1 = 0.0
        if abs(v2) < tiny:
            v2 = 0.0
        Z[i, 3], Z[i, 4], Z[i, 5] = v0, v1, v2
        if v0 == 0.0 and v1 == 0.0 and v2 == 0.0:
            zero_rows += 1
            if zero_rows == 3:
                bottom = i
                break
        else:
            zero_rows = 0
        x30, x31, x32, x20, x21, x22, x10, x11, x12 = x20, x21, x22, x10, x11, x12, v0, v1, v2
    # top columns: rows [0, top), rows at and below top are zero
    start = min(top, n - 3) - 1
    x30, x31, x32 = Z[start + 3, 0], Z[start + 3, 1], Z[start + 3, 2]
    x20, x21, x22 = Z[start + 2, 0], Z[start + 2, 1], Z[start + 2, 2]
    x10, x11, x12 = Z[start + 1, 0], Z[start + 1, 1], Z[start + 1, 2]
    for i in range(start, -1, -1):
        u3, u2, u1, r = lu[i, 6], lu[i, 5], lu[i, 4], lu[i, 3]
        v0 = (((Z[i, 0] - u3 * x30) - u2 * x20) - u1 * x10) * r
        v1 = (((Z[i, 1] - u3 * x31) - u2 * x21) - u1 * x11) * r
        v2 = (((Z[i, 2] - u3 * x32) - u2 * x22) - u1 * x12) * r
        if abs(v0) < tiny:
            v0 = 0.0
        if abs(v1) < tiny:
            v1 = 0.0
        if abs(v2) < tiny:
            v2 = 0.0
        Z[i, 0], Z[i, 1], Z[i, 2] = v0, v1, v2
        x30, x31, x32, x20, x21, x22, x10, x11, x12 = x20, x21, x22, x10, x11, x12, v0, v1, v2
    return Z, max(top, n - bottom)


@kernel
def compact_corner_rows(Z, t):
    """The rows of ``Z`` that can be nonzero: the top and bottom ``t`` (or all ``n`` if ``2t >= n``)."""
    n, m = Z.shape
    if 2 * t >= n:
        return Z
    zc = np.empty((2 * t, m))
    for q in range(t):
        for c in range(m):
            zc[q, c] = Z[q, c]
            zc[t + q, c] = Z[n - t + q, c]
    return zc


@kernel
def banded_solve_rows(lu, B, r0):
    """Solve ``T X = B[r0:r0 + n]`` in place (``B`` is (N, k), N >= r0 + n), columns innermost."""
    n, width = lu.shape
    if width == 7 and n >= 4:
        _lower_w3(lu, B, r0)
        _upper_w3(lu, B, r0)
        return
    _lower_generic(lu, B, r0)
    _upper_generic(lu, B, r0)


@kernel
def _lower_generic(lu, B, r0):
    n, width = lu.shape
    w = (width - 1) // 2
    k = B.shape[1]
    for i in range(n):
        for j in range(max(0, i - w), i):
            f = lu[i, w + j - i]
            for c in range(k):
                B[r0 + i, c] -= f * B[r0 + j, c]


@kernel
def _upper_generic(lu, B, r0):
    n, width = lu.shape
    w = (width - 1) // 2
    k = B.shape[1]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, min(n, i + w + 1)):
            f = lu[i, w + j - i]
            for c in range(k):
                B[r0 + i, c] -= f * B[r0 + j, c]
        inv = lu[i, w]
        for c in range(k):
            B[r0 + i, c] *= inv


@kernel
def _lower_w3(lu, B, r0):
    """Lower sweep, half-width 3: one pass per row, the latest row last in each sum (the shortest
    loop-carried chain)."""
    n = lu.shape[0]
    k = B.shape[1]
    for c in range(k):
        B[r0 + 1, c] -= lu[1, 2] * B[r0, c]
    for c in range(k):
        B[r0 + 2, c] = (B[r0 + 2, c] - lu[2, 1] * B[r0, c]) - lu[2, 2] * B[r0 + 1, c]
    for i in range(3, n):
        l3, l2, l1 = lu[i, 0], lu[i, 1], lu[i, 2]
        q3, q2, q1, d = r0 + i - 3, r0 + i - 2, r0 + i - 1, r0 + i
        for c in range(k):
            B[d, c] = (B[d, c] - l3 * B[q3, c] - l2 * B[q2, c]) - l1 * B[q1, c]


@kernel
def _upper_w3(lu, B, r0):
    """Upper sweep, half-width 3 (the diagonal of ``lu`` holds the reciprocal pivots)."""
    n = lu.shape[0]
    k = B.shape[1]
    inv = lu[n - 1, 3]
    for c in range(k):
        B[r0 + n - 1, c] *= inv
    u1, inv = lu[n - 2, 4], lu[n - 2, 3]
    for c in range(k):
        B[r0 + n - 2, c] = (B[r0 + n - 2, c] - u1 * B[r0 + n - 1, c]) * inv
    u1, u2, inv = lu[n - 3, 4], lu[n - 3, 5], lu[n - 3, 3]
    for c in range(k):
        B[r0 + n - 3, c] = ((B[r0 + n - 3, c] - u2 * B[r0 + n - 1, c]) - u1 * B[r0 + n - 2, c]) * inv
    for i in range(n - 4, -1, -1):
        u1, u2, u3, inv = lu[i, 4], lu[i, 5], lu[i, 6], lu[i, 3]
        q3, q2, q1, d = r0 + i + 3, r0 + i + 2, r0 + i + 1, r0 + i
        for c in range(k):
            B[d, c] = ((B[d, c] - u3 * B[q3, c] - u2 * B[q2, c]) - u1 * B[q1, c]) * inv


@kernel
def banded_solve_vector(lu, b):
    """Solve ``T x = b`` in place for one right-hand side ``b`` (n,).

    Half-widths 1 and 3 carry the last rows in registers: each row then
    waits on one multiply-subtract of the row before, not on a reload.
    """
    n, width = lu.shape
    w = (width - 1) // 2
    if w == 3 and n >= 4:
        x3 = b[0]
        x2 = b[1] - lu[1, 2] * x3
        x1 = (b[2] - lu[2, 1] * x3) - lu[2, 2] * x2
        b[1] = x2
        b[2] = x1
        for i in range(3, n):
            x = (b[i] - lu[i, 0] * x3 - lu[i, 1] * x2) - lu[i, 2] * x1
            b[i] = x
            x3, x2, x1 = x2, x1, x
        x3 = b[n - 1] * lu[n - 1, 3]
        x2 = (b[n - 2] - lu[n - 2, 4] * x3) * lu[n - 2, 3]
        x1 = ((b[n - 3] - lu[n - 3, 5] * x3) - lu[n - 3, 4] * x2) * lu[n - 3, 3]
        b[n - 1] = x3
        b[n - 2] = x2
        b[n - 3] = x1
        for i in range(n - 4, -1, -1):
            x = ((b[i] - lu[i, 6] * x3 - lu[i, 5] * x2) - lu[i, 4] * x1) * lu[i, 3]
            b[i] = x
            x3, x2, x1 = x2, x1, x
        return
    if w == 1 and n >= 2:
        x1 = b[0]
        for i in range(1, n):
            x1 = b[i] - lu[i, 0] * x1
            b[i] = x1
        x1 = b[n - 1] * lu[n - 1, 1]
        b[n - 1] = x1
        for i in range(n - 2, -1, -1):
            x1 = (b[i] - lu[i, 2] * x1) * lu[i, 1]
            b[i] = x1
        return
    for i in range(n):
        s = b[i]
        for j in range(max(0, i - w), i):
            s -= lu[i, w + j - i] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, min(n, i + w + 1)):
            s -= lu[i, w + j - i] * b[j]
        b[i] = s * lu[i, w]


@kernel
def cyclic_banded_solve(lu, z, ck, B):
    """Solve ``M X = B`` in place (``B`` is (n, k)) with the factors of :func:`cyclic_banded_factor`."""
    cyclic_banded_solve_rows(lu, z, ck, B, 0)


@kernel
def cyclic_banded_solve_rows(lu, z, ck, B, r0):
    """Solve ``M X = B[r0:r0 + n]`` in place (``B`` is (N, k)), factors of :func:`cyclic_banded_factor`."""
    banded_solve_rows(lu, B, r0)
    _corner_correction(lu, z, ck, B, r0)


@kernel
def _corner_correction(lu, z, ck, B, r0):
    """The Woodbury correction ``X -= Z (ck S^T X)`` of a block: the small ``(2w, k)`` product
    first, then one sweep over the rows of Z kept by the factorisation, columns innermost."""
    n = lu.shape[0]
    rows, m = z.shape
    if m == 0:
        return
    w = m // 2
    t = rows // 2
    k = B.shape[1]
    U = np.zeros((m, k))
    for r in range(m):
        for q in range(m):
            a = ck[r, q]
            row = r0 + (q if q < w else n - m + q)  # S^T picks the first and last w rows
            for c in range(k):
                U[r, c] += a * B[row, c]
    for q in range(rows):
        i = r0 + (q if q < t else n - rows + q)
        if m == 6:  # half-width 3: one pass over the row
            z0, z1, z2, z3, z4, z5 = z[q, 0], z[q, 1], z[q, 2], z[q, 3], z[q, 4], z[q, 5]
            for c in range(k):
                B[i, c] -= (z0 * U[0, c] + z1 * U[1, c] + z2 * U[2, c]) + (z3 * U[3, c] + z4 * U[4, c] + z5 * U[5, c])
        else:
            for r in range(m):
                zr = z[q, r]
                for c in range(k):
                    B[i, c] -= zr * U[r, c]


@kernel
def cyclic_banded_solve_vector(lu, z, ck, b):
    """Solve ``M x = b`` in place for one right-hand side ``b`` (n,), factors of :func:`cyclic_banded_factor`."""
    banded_solve_vector(lu, b)
    n = lu.shape[0]
    rows, m = z.shape
    if m == 0:
        return
    w = m // 2
    t = rows // 2
    u = np.zeros(m)
    for r in range(m):
        s = 0.0
        for q in range(m):
            s += ck[r, q] * b[q if q < w else n - m + q]
        u[r] = s
    for q in range(rows):
        s = 0.0
        for r in range(m):
            s += z[q, r] * u[r]
        b[q if q < t else n - rows + q] -= s
