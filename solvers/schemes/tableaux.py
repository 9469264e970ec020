"""Butcher tableaux as data: the coefficients of the Runge–Kutta schemes.

A scheme's coefficients live here, not in its stage code: the explicit
Runge–Kutta loop (:mod:`solvers.schemes.rk`) is generated from a
:class:`Tableau`, and the IMEX stages (:mod:`solvers.schemes.imex`) read
theirs from an :class:`ImexTableau` pair. The order conditions are checked
in the tests (``tests/solvers/test_tableaux.py``).

References
----------
.. [1] J. C. Butcher, *Numerical Methods for Ordinary Differential
   Equations*, 3rd ed., Wiley (2016), Sect. 23 and 31 (tableaux, order
   conditions).
.. [2] E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary Differential
   Equations I*, 2nd ed., Springer (1993), Sect. II.1–II.2 (RK4, the 3/8
   rule, order conditions) and II.15 (partitioned methods).
.. [3] U. M. Ascher, S. J. Ruuth, R. J. Spiteri, "Implicit-explicit
   Runge-Kutta methods for time-dependent partial differential equations",
   Appl. Numer. Math. 25, 151 (1997), Sect. 2.6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _floats(values) -> tuple:
    return tuple(float(v) for v in values)


@dataclass(frozen=True)
class Tableau:
    """A Butcher tableau ``(A, b, c)`` with its name and classical order.

    Stage ``i`` is evaluated at ``t + c_i h`` from ``y + h sum_j A_ij k_j``;
    the step is ``y + h sum_i b_i k_i``. Stored as tuples (hashable, so
    compiled loops can be cached per tableau).

    Parameters
    ----------
    name : str
    order : int
        Classical order of the step.
    A : sequence of sequences, shape (s, s)
    b, c : sequence, shape (s,)

    Raises
    ------
    ValueError
        If the shapes disagree or ``c`` is not the row sums of ``A``.

    References
    ----------
    .. [1] J. C. Butcher, *Numerical Methods for Ordinary Differential
       Equations*, 3rd ed. (2016), Sect. 23.
    """

    name: str
    order: int
    A: tuple
    b: tuple
    c: tuple

    def __post_init__(self):
        A = tuple(_floats(row) for row in self.A)
        b, c = _floats(self.b), _floats(self.c)
        s = len(b)
        if s < 1 or len(c) != s or len(A) != s or any(len(row) != s for row in A):
            raise ValueError(f"tableau {self.name}: A must be {s}x{s} and c of length {s}")
        if any(abs(sum(row) - ci) > 1e-14 for row, ci in zip(A, c)):
            raise ValueError(f"tableau {self.name}: c must be the row sums of A")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "c", c)

    @property
    def stages(self) -> int:
        return len(self.b)

    @property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``A, b, c`` as float64 arrays."""
        return np.array(self.A), np.array(self.b), np.array(self.c)

    @property
    def is_explicit(self) -> bool:
        """``A`` strictly lower triangular: every stage from the earlier ones alone."""
        return all(self.A[i][j] == 0.0 for i in range(self.stages) for j in range(i, self.stages))

    @property
    def is_stiffly_accurate(self) -> bool:
        """``b`` equals the last row of ``A``: the step's result is the last stage."""
        return self.b == self.A[-1]


@dataclass(frozen=True)
class ImexTableau:
    """An implicit-explicit pair: one tableau for ``F_E``, one for ``F_I``, on the same stages.

    Parameters
    ----------
    name : str
    order : int
        Order of the combined (partitioned) scheme.
    explicit : Tableau
        Explicit tableau for the non-stiff part.
    implicit : Tableau
        Diagonally implicit tableau for the stiff part.

    References
    ----------
    .. [1] U. M. Ascher, S. J. Ruuth, R. J. Spiteri, Appl. Numer. Math. 25, 151 (1997), Sect. 2.
    """

    name: str
    order: int
    explicit: Tableau
    implicit: Tableau

    def __post_init__(self):
        E, I = self.explicit, self.implicit
        if E.stages != I.stages or E.c != I.c:
            raise ValueError(f"IMEX pair {self.name}: both tableaux need the same stages (same c)")
        if not E.is_explicit:
            raise ValueError(f"IMEX pair {self.name}: the explicit tableau is not explicit")
        if any(I.A[i][j] != 0.0 for i in range(I.stages) for j in range(i + 1, I.stages)):
            raise ValueError(f"IMEX pair {self.name}: the implicit tableau is not diagonally implicit")


#: Classical fourth-order Runge–Kutta (Kutta 1901; Hairer–Nørsett–Wanner I, Table II.1.2 left).
RK4 = Tableau(
    "rk4", 4,
    A=((0, 0, 0, 0), (0.5, 0, 0, 0), (0, 0.5, 0, 0), (0, 0, 1, 0)),
    b=(1 / 6, 1 / 3, 1 / 3, 1 / 6),
    c=(0, 0.5, 0.5, 1),
)

#: Kutta's 3/8 rule, fourth order (Hairer–Nørsett–Wanner I, Table II.1.2 right). Not registered as a
#: scheme; its rows of several terms exercise the general stage combinations in the tests.
RK38 = Tableau(
    "rk38", 4,
    A=((0, 0, 0, 0), (1 / 3, 0, 0, 0), (-1 / 3, 1, 0, 0), (1, -1, 1, 0)),
    b=(1 / 8, 3 / 8, 3 / 8, 1 / 8),
    c=(0, 1 / 3, 2 / 3, 1),
)

#: Heun's second-order method (explicit trapezoidal rule). Not registered; a low-order check of the loop.
HEUN2 = Tableau("heun2", 2, A=((0, 0), (1, 0)), b=(0.5, 0.5), c=(0, 1))

#: The diagonal of ARS(2,2,2): the root of ``gamma^2 - 2 gamma + 1/2 = 0`` in (0, 1), for L-stability.
GAMMA = 1.0 - 1.0 / math.sqrt(2.0)
#: ARS(2,2,2)'s explicit weight, ``1 - 1/(2 gamma)``, for second order of the pair.
DELTA = 1.0 - 1.0 / (2.0 * GAMMA)

#: ARS(2,2,2) (Ascher–Ruuth–Spiteri 1997, Sect. 2.6): L-stable, stiffly accurate SDIRK part with an
#: explicit first stage; both tableaux stiffly accurate, so the step is the last stage.
ARS222 = ImexTableau(
    "ars222", 2,
    explicit=Tableau(
        "ars222-explicit", 2,
        A=((0, 0, 0), (GAMMA, 0, 0), (DELTA, 1 - DELTA, 0)),
        b=(DELTA, 1 - DELTA, 0),
        c=(0, GAMMA, 1),
    ),
    implicit=Tableau(
        "ars222-implicit", 2,
        A=((0, 0, 0), (0, GAMMA, 0), (0, 1 - GAMMA, GAMMA)),
        b=(0, 1 - GAMMA, GAMMA),
        c=(0, GAMMA, 1),
    ),
)
