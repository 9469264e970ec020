"""Conservative remapping of cell averages between grids (stchaos.run.regrid)."""

import numpy as np
import pytest

from stchaos.errors import InputError
from stchaos.run.regrid import remap_cells, remap_state


def test_remap_keeps_the_integral_and_the_sign(rng):
    values = rng.random(37) * 5.0
    for n_new in (8, 37, 64, 200):
        new = remap_cells(values, n_new)
        assert new.size == n_new
        assert abs(new.sum() / n_new - values.sum() / 37) < 1e-13  # integral over the domain
        assert np.all(new >= 0)
    np.testing.assert_allclose(remap_cells(values, 37), values, rtol=1e-13)


def test_remap_of_exact_cell_averages_converges():
    """Exact cell averages of sin(2 pi x) on 32 and 64 cells remapped to 256: the reconstruction is
    piecewise constant in the old cells, so the error is first order in the old spacing."""
    def averages(n):
        edges = np.linspace(0, 1, n + 1)
        return -np.diff(np.cos(2 * np.pi * edges)) / (2 * np.pi) * n
    errors = [np.max(np.abs(remap_cells(averages(n), 256) - averages(256))) for n in (32, 64)]
    assert 1.7 < errors[0] / errors[1] < 2.5


def test_remap_state_splits_fields():
    y = np.concatenate([np.zeros(10), np.full(10, 2.0)])
    np.testing.assert_allclose(remap_state(y, 2, 4), [0, 0, 0, 0, 2, 2, 2, 2])
    with pytest.raises(InputError, match="does not split"):
        remap_state(np.zeros(9), 2, 4)
