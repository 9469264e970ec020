"""analysis.resolution: the share of a field's variance at the grid's shortest wavelengths."""

import numpy as np
import pytest

from analysis.resolution import UNDER_RESOLVED, grid_tail_fraction


def test_single_modes_and_white_noise():
    n = 128
    x = (np.arange(n) + 0.5) / n
    assert grid_tail_fraction(np.sin(2 * np.pi * 3 * x)) < 1e-25  # a low mode: nothing at high wavenumbers
    assert grid_tail_fraction(np.cos(2 * np.pi * 50 * x)) == pytest.approx(1.0)  # mode 50 of 64: upper half
    assert grid_tail_fraction((-1.0) ** np.arange(n)) == pytest.approx(1.0)  # the Nyquist mode
    assert grid_tail_fraction(np.full(n, 3.0)) == 0.0
    rng = np.random.default_rng(0)
    noise = [grid_tail_fraction(rng.standard_normal(n)) for _ in range(200)]
    assert np.mean(noise) == pytest.approx(0.5, abs=0.02)  # white noise: half its variance in each half
    # a Gaussian peak of half-width one cell is not resolved, of three cells it is
    narrow = np.exp(-((x - 0.5) / (1.0 / n)) ** 2)
    wide = np.exp(-((x - 0.5) / (3.0 / n)) ** 2)
    assert grid_tail_fraction(narrow) > UNDER_RESOLVED > 1e3 * grid_tail_fraction(wide)


def test_no_flux_fields_use_cosine_modes():
    """A cosine mode of the no-flux cells is one mode for the DCT, while the periodic transform sees
    the jump at the seam of a field that is not periodic."""
    n = 64
    x = (np.arange(n) + 0.5) / n
    f = np.cos(np.pi * 3 * x)  # even about both walls, odd mode number: f(0) = -f(L), a jump periodically
    assert grid_tail_fraction(f, "no-flux") < 1e-25
    assert grid_tail_fraction(f, "periodic") > 1e-4
    assert grid_tail_fraction(np.cos(np.pi * 50 * x), "no-flux") == pytest.approx(1.0)


def test_bad_input():
    with pytest.raises(ValueError, match="bc must be"):
        grid_tail_fraction(np.ones(8), "mirror")
    with pytest.raises(ValueError, match="no upper half"):
        grid_tail_fraction(np.ones(3))
