"""Periodic finite-difference stencils and their Fourier symbols.

A stencil is a set of offsets and weights for unit spacing; on a grid of
spacing ``dx`` the weights of a derivative of order ``d`` scale by
``dx**-d``. Applied to ``exp(i q x)`` on the grid a stencil returns
``symbol(q dx) / dx**d`` times the same wave, which is how the exact
discrete dispersion relations (and the diagonal form used by exponential
integrators) are obtained.

The NumPy :meth:`Stencil.apply` is the reference the jitted kernels are
tested against.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Stencil:
    """Weights ``coefficients[j]`` at grid offsets ``offsets[j]`` (unit spacing)."""

    name: str
    order: int  # derivative order
    offsets: tuple
    coefficients: tuple

    def weights(self, dx: float) -> np.ndarray:
        """Weights on a grid of spacing ``dx``."""
        return np.asarray(self.coefficients, dtype=float) / dx**self.order

    def apply(self, u: np.ndarray, dx: float, axis: int = 0) -> np.ndarray:
        """Apply to periodic data along ``axis`` (NumPy reference)."""
        out = np.zeros_like(u, dtype=float)
        for off, w in zip(self.offsets, self.weights(dx)):
            out += w * np.roll(u, -off, axis=axis)
        return out

    def symbol(self, theta) -> np.ndarray:
        """Fourier symbol for unit spacing at ``theta = q dx`` (complex)."""
        theta = np.asarray(theta, dtype=float)
        return sum(w * np.exp(1j * off * theta) for off, w in zip(self.offsets, self.coefficients))

    def grid_symbol(self, n: int, dx: float) -> np.ndarray:
        """Eigenvalues on ``n`` periodic points for the real-FFT modes (``rfftfreq`` order)."""
        theta = 2 * np.pi * np.arange(n // 2 + 1) / n
        return self.symbol(theta) / dx**self.order


def combine(*terms: tuple[float, Stencil], dx: float):
    """Offsets and weights of ``sum(c * stencil)`` on spacing ``dx``.

    Returns
    -------
    offsets : ndarray of int
    weights : ndarray of float
    """
    table: dict[int, float] = {}
    for c, st in terms:
        for off, w in zip(st.offsets, st.weights(dx)):
            table[off] = table.get(off, 0.0) + c * w
    offs = np.array(sorted(table), dtype=np.int64)
    return offs, np.array([table[o] for o in offs])


# Second order
D1_2 = Stencil("d1 central, 2nd order", 1, (-1, 1), (-0.5, 0.5))
D2_2 = Stencil("d2, 2nd order", 2, (-1, 0, 1), (1.0, -2.0, 1.0))
D4_2 = Stencil("d4, 2nd order", 4, (-2, -1, 0, 1, 2), (1.0, -4.0, 6.0, -4.0, 1.0))
# Fourth order
D1_4 = Stencil("d1 central, 4th order", 1, (-2, -1, 1, 2), (1 / 12, -2 / 3, 2 / 3, -1 / 12))
D2_4 = Stencil("d2, 4th order", 2, (-2, -1, 0, 1, 2), (-1 / 12, 4 / 3, -5 / 2, 4 / 3, -1 / 12))
D4_4 = Stencil(
    "d4, 4th order", 4, (-3, -2, -1, 0, 1, 2, 3),
    (-1 / 6, 2.0, -13 / 2, 28 / 3, -13 / 2, 2.0, -1 / 6),
)

#: stencils by (derivative order, accuracy order)
STENCILS = {
    (1, 2): D1_2, (2, 2): D2_2, (4, 2): D4_2,
    (1, 4): D1_4, (2, 4): D2_4, (4, 4): D4_4,
}
