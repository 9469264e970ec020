"""Is a field resolved by its grid? The share of its variance at the grid's shortest wavelengths.

A smooth field discretised on a fine enough grid has a spectrum that has
decayed long before the grid's Nyquist wavenumber; a field the grid cannot
resolve (a front or peak narrower than a few cells, or a grid-scale
instability) puts a sizeable share of its variance in the upper half of the
wavenumbers. :func:`grid_tail_fraction` measures that share, on Fourier
modes for a periodic grid and on cosine modes (DCT-II, the eigenmodes of the
no-flux Laplacian on cells) for a no-flux grid.

Measured on the elastomer scenes (``stchaos simulate SCENE --t-total 60``,
largest value over the last ten frames of each field): kymchaos at n = 256
(order 4) 2e-5 (eps) and 1.6e-4 (rho), at n = 128 3e-4 and 2e-3, at order 2
4e-5 and 5e-4; pulse, wavetrain and segregated below 5e-8; simplified 1e-3.
The kymchaos parameters at n = 64 (dx 0.47), whose |eps| runs to 750 by
t = 60 (grid-scale compression), give 0.50 and 0.73. :data:`UNDER_RESOLVED`
sits between the two groups, a factor of 25 above the worst resolved field
and 10 below the failed run.

References
----------
.. [1] J. P. Boyd, Chebyshev and Fourier Spectral Methods, 2nd ed., Dover
   (2001), Sect. 2.12 (the decay of spectral coefficients as the measure of
   resolution).
"""

from __future__ import annotations

import numpy as np
from scipy import fft

#: a field with more than this share of its variance in the upper half of the wavenumbers is not resolved
UNDER_RESOLVED = 0.05


def grid_tail_fraction(field, bc: str = "periodic") -> float:
    """Share of the variance of ``field`` (1-D, one value per cell) in the upper half of the grid's modes.

    Parameters
    ----------
    field : array_like, shape (n,)
    bc : {"periodic", "no-flux"}
        Fourier modes (periodic) or cosine modes (no-flux: the field is even
        about both walls).

    Returns
    -------
    float
        In [0, 1]; 0 for a constant field. White noise gives about 0.5, a
        single mode 0 (lower half) or 1 (upper half).
    """
    f = np.asarray(field, dtype=float).ravel()
    if f.size < 4:
        raise ValueError(f"a field of {f.size} values has no upper half of wavenumbers to measure")
    if bc == "periodic":
        power = np.abs(np.fft.rfft(f - f.mean()))[1:] ** 2
        if f.size % 2 == 0:
            power[-1] *= 0.5  # the Nyquist mode counts once, the others twice (their conjugates)
    elif bc == "no-flux":
        power = fft.dct(f - f.mean(), type=2, norm="ortho")[1:] ** 2
    else:
        raise ValueError(f"bc must be 'periodic' or 'no-flux', got {bc!r}")
    total = float(power.sum())
    if total == 0.0 or not np.isfinite(total):
        return 0.0 if total == 0.0 else 1.0
    return float(power[power.size // 2:].sum() / total)
