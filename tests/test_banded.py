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
