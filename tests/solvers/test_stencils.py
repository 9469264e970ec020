"""Stencils: NumPy application against the Fourier symbol, and order of accuracy."""

import numpy as np
import pytest

from solvers.stencils import STENCILS, combine


@pytest.mark.parametrize("key", sorted(STENCILS))
def test_symbol_matches_application_to_fourier_modes(key):
    st = STENCILS[key]
    n, dx = 32, 0.37
    x = np.arange(n) * dx
    for m in range(n // 2 + 1):
        wave = np.exp(2j * np.pi * m * x / (n * dx))
        applied = st.apply(wave.real, dx) + 1j * st.apply(wave.imag, dx)
        np.testing.assert_allclose(applied, st.grid_symbol(n, dx)[m] * wave, atol=1e-9 / dx**st.order)


@pytest.mark.parametrize("key", sorted(STENCILS))
def test_order_of_accuracy(key):
    deriv, order = key
    st = STENCILS[key]
    errors = []
    for n in (32, 64):
        dx = 2 * np.pi / n
        x = np.arange(n) * dx
        exact = np.real((1j) ** deriv * np.exp(1j * x))  # d^k/dx^k cos x
        errors.append(np.max(np.abs(st.apply(np.cos(x), dx) - exact)))
    observed = np.log2(errors[0] / errors[1])
    assert abs(observed - order) < 0.1, observed


def test_combine_adds_weights():
    offs, w = combine((-1.0, STENCILS[(2, 2)]), (-1.0, STENCILS[(4, 2)]), dx=1.0)
    assert offs.tolist() == [-2, -1, 0, 1, 2]
    np.testing.assert_allclose(w, [-1.0, 3.0, -4.0, 3.0, -1.0])
