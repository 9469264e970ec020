"""Cyclic banded solver against numpy.linalg.solve on the dense matrix."""

import numpy as np
import pytest

from solvers.banded import cyclic_banded_factor, cyclic_banded_solve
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
