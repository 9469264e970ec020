"""Cyclic and mirror-reflected banded solvers against numpy.linalg.solve on the dense matrix."""

import numpy as np
import pytest

from solvers.banded import cyclic_banded_factor, cyclic_banded_solve, reflected_banded_factor_masked
from solvers.jit import jit


def _dense(d, a, stencil):
    n, w = d.size, (stencil.size - 1) // 2
    M = np.diag(d).astype(float)
    for i in range(n):
        for o in range(-w, w + 1):
            M[i, (i + o) % n] += a * stencil[w + o]
    return M


@pytest.mark.parametrize("stencil", [
    np.array([-1.0, 2.0, -1.0]),                                   # -d2, 2nd order
    np.convolve([1, -27, 27, -1], [1, -27, 27, -1])[::-1] / -576.0,  # -d2 from 4th-order staggered d1
    np.array([0.3, -1.0, 2.5, -1.2, 0.2]),                         # non-symmetric
])
@pytest.mark.parametrize("n", [9, 32])
def test_cyclic_banded_solve_matches_dense(stencil, n, rng):
    d = 1.0 + rng.random(n) * 5
    a = 0.7
    lu, z, ck = jit(cyclic_banded_factor)(d, a, stencil)
    B = rng.standard_normal((n, 3))
    X = B.copy()
    jit(cyclic_banded_solve)(lu, z, ck, X)
    np.testing.assert_allclose(X, np.linalg.solve(_dense(d, a, stencil), B), rtol=1e-10, atol=1e-12)


def _dense_reflected(d, a, stencil):
    """The stencil on the even mirror extension (2n periodic cells, x[2n - 1 - j] = x[j]), restricted to n."""
    n = d.size
    circulant = _dense(np.zeros(2 * n), 1.0, stencil)
    extend = np.vstack([np.eye(n), np.eye(n)[::-1]])
    return np.diag(d) + a * (circulant @ extend)[:n]


@pytest.mark.parametrize("stencil", [
    np.array([-1.0, 2.0, -1.0]),
    np.convolve([1, -27, 27, -1], [1, -27, 27, -1])[::-1] / -576.0,
    np.array([0.3, -1.0, 2.5, -1.2, 0.2]),
])
@pytest.mark.parametrize("n", [7, 32])
def test_reflected_banded_solve_matches_dense(stencil, n, rng):
    d = 1.0 + rng.random(n) * 5
    lu, z, ck = jit(reflected_banded_factor_masked)(d, 0.7, stencil, np.zeros(0))
    B = rng.standard_normal((n, 3))
    X = B.copy()
    jit(cyclic_banded_solve)(lu, z, ck, X)
    np.testing.assert_allclose(X, np.linalg.solve(_dense_reflected(d, 0.7, stencil), B), rtol=1e-10, atol=1e-12)


def test_reflected_banded_solve_truncated_to_a_window(rng):
    """keep = 0 outside a window: the window's own system, identity elsewhere."""
    n, stencil = 16, np.array([-1.0, 2.0, -1.0])
    d = 1.0 + rng.random(n)
    keep = np.zeros(n)
    keep[:5] = 1.0  # a window touching the wall
    lu, z, ck = jit(reflected_banded_factor_masked)(d, 0.7, stencil, keep)
    B = rng.standard_normal((n, 2))
    X = B.copy()
    jit(cyclic_banded_solve)(lu, z, ck, X)
    M = _dense_reflected(d, 0.7, stencil)[:5, :5]
    np.testing.assert_allclose(X[:5], np.linalg.solve(M, B[:5]), rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(X[5:], B[5:])


@pytest.mark.parametrize("stencil", [
    np.array([-1.0, 2.0, -1.0]),
    np.convolve([1, -27, 27, -1], [1, -27, 27, -1])[::-1] / -576.0,
    np.array([0.3, -1.0, 2.5, -1.2, 0.2]),
])
@pytest.mark.parametrize("n", [9, 32])
def test_vector_and_row_offset_solves_match_dense(stencil, n, rng):
    """One right-hand side (cyclic_banded_solve_vector), and a block at a row offset of a taller
    array (cyclic_banded_solve_rows, the layout of a tangent block's second field)."""
    from solvers.banded import cyclic_banded_solve_rows, cyclic_banded_solve_vector

    d = 1.0 + rng.random(n) * 5
    lu, z, ck = jit(cyclic_banded_factor)(d, 0.7, stencil)
    M = _dense(d, 0.7, stencil)
    b = rng.standard_normal(n)
    x = b.copy()
    jit(cyclic_banded_solve_vector)(lu, z, ck, x)
    np.testing.assert_allclose(x, np.linalg.solve(M, b), rtol=1e-10, atol=1e-12)
    B = rng.standard_normal((2 * n + 3, 4))
    X = B.copy()
    jit(cyclic_banded_solve_rows)(lu, z, ck, X, n)
    np.testing.assert_allclose(X[n:2 * n], np.linalg.solve(M, B[n:2 * n]), rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(X[:n], B[:n])
    np.testing.assert_array_equal(X[2 * n:], B[2 * n:])


@pytest.mark.parametrize("n", [256, 1000])
def test_corner_rows_dropped_for_a_diagonally_dominant_matrix(n, rng):
    """The implicit stage matrix of the elastomer (1 + hg kappa - hg D G, G the fourth-order stencil):
    its corner correction decays fast, the factorisation keeps only the rows near the ends, and the
    solution still equals the dense solve to round-off; the Helmholtz matrix 1 - G keeps every row."""
    from solvers.banded import cyclic_banded_solve_vector

    g = np.convolve([1, -27, 27, -1], [1, -27, 27, -1])[::-1] / -576.0 / (30.0 / 256) ** 2
    hg = 2e-3 * (1 - 1 / np.sqrt(2))
    d = 1.0 + hg * 0.2 * np.exp(3 * rng.uniform(-2, 1.2, n))
    lu, z, ck = jit(cyclic_banded_factor)(d, -hg, g)
    assert z.shape[0] < 80  # about 25 rows at each end, whatever n
    M = _dense(d, -hg, g)
    B = rng.standard_normal((n, 3))
    X = B.copy()
    jit(cyclic_banded_solve)(lu, z, ck, X)
    np.testing.assert_allclose(X, np.linalg.solve(M, B), rtol=1e-12, atol=1e-13)
    x = B[:, 0].copy()
    jit(cyclic_banded_solve_vector)(lu, z, ck, x)
    np.testing.assert_allclose(x, X[:, 0], rtol=1e-13, atol=1e-14)
    lu, z, ck = jit(cyclic_banded_factor)(np.ones(256), -1.0, g)
    assert z.shape == (256, 6)


def test_small_solve_and_non_finite_factors(rng):
    """solve_small against numpy.linalg.solve; a NaN in the matrix gives NaN, never an exception."""
    from solvers.banded import solve_small

    A = rng.standard_normal((6, 6)) + 6 * np.eye(6)
    A[[0, 3]] = A[[3, 0]]  # needs a row exchange
    B = rng.standard_normal((6, 6))
    np.testing.assert_allclose(jit(solve_small)(A, B), np.linalg.solve(A, B), rtol=1e-12, atol=1e-12)
    d = np.ones(32)
    d[7] = np.nan
    lu, z, ck = jit(cyclic_banded_factor)(d, 0.1, np.array([-1.0, 2.0, -1.0]))
    x = np.ones(32)
    jit(cyclic_banded_solve)(lu, z, ck, x.reshape(32, 1))
    assert not np.all(np.isfinite(x))
