"""Butcher tableaux: every tableau satisfies the order conditions of its order, and the IMEX
pair those of a second-order partitioned scheme with an L-stable, stiffly accurate implicit part.

Order conditions: Butcher, Numerical Methods for ODEs (2016), Sect. 31; Hairer-Nørsett-Wanner I,
Sect. II.2 (Table 2.2) and II.15 (partitioned methods); ARS 1997, Sect. 2.6.
"""

import numpy as np
import pytest

from solvers.schemes import tableaux
from solvers.schemes.imex import IMEX
from solvers.schemes.rk import RK4
from solvers.schemes.tableaux import ARS222, GAMMA, ImexTableau, Tableau

TABLEAUX = [t for t in vars(tableaux).values() if isinstance(t, Tableau)]
PAIRS = [t for t in vars(tableaux).values() if isinstance(t, ImexTableau)]
ALL = TABLEAUX + [t for pair in PAIRS for t in (pair.explicit, pair.implicit)]


def _conditions(t: Tableau):
    """(order, residual) of every rooted-tree condition up to order 4."""
    A, b, c = t.arrays
    return [
        (1, b.sum() - 1),
        (2, b @ c - 1 / 2),
        (3, b @ c**2 - 1 / 3),
        (3, b @ A @ c - 1 / 6),
        (4, b @ c**3 - 1 / 4),
        (4, b @ (c * (A @ c)) - 1 / 8),
        (4, b @ A @ c**2 - 1 / 12),
        (4, b @ A @ A @ c - 1 / 24),
    ]


def test_the_tableaux_are_found():
    assert {t.name for t in TABLEAUX} >= {"rk4", "rk38", "heun2"} and PAIRS == [ARS222]


@pytest.mark.parametrize("t", ALL, ids=lambda t: t.name)
def test_row_sums_are_the_nodes(t):
    A, _, c = t.arrays
    np.testing.assert_allclose(A.sum(axis=1), c, rtol=0, atol=1e-15)


@pytest.mark.parametrize("t", ALL, ids=lambda t: t.name)
def test_order_conditions_up_to_the_order(t):
    for order, residual in _conditions(t):
        if order <= t.order:
            assert abs(residual) < 1e-14, (t.name, order, residual)
    if t.order < 4:  # the order claimed is the order: some condition of the next order fails
        assert any(abs(r) > 1e-3 for o, r in _conditions(t) if o == t.order + 1)


def test_rk4_is_the_registered_schemes_tableau():
    assert RK4.tableau is tableaux.RK4 and RK4.tableau.is_explicit and RK4.tableau.stages == 4
    A, b, c = tableaux.RK4.arrays
    np.testing.assert_array_equal(b * 6, [1, 2, 2, 1])
    np.testing.assert_array_equal(c, [0, 0.5, 0.5, 1])


@pytest.mark.parametrize("pair", PAIRS, ids=lambda p: p.name)
def test_imex_pair_coupling_conditions(pair):
    """Order 2 of the partitioned scheme: sum_i b_i^nu c_i^mu = 1/2 for nu, mu in {E, I}."""
    E, I = pair.explicit, pair.implicit
    assert E.order >= pair.order and I.order >= pair.order
    cE, cI = E.arrays[0].sum(axis=1), I.arrays[0].sum(axis=1)
    for b in (E.arrays[1], I.arrays[1]):
        for c in (cE, cI):
            assert abs(b @ c - 0.5) < 1e-14


def _stability(t: Tableau, z):
    """R(z) = 1 + z b^T (I - z A)^{-1} 1 (Hairer-Wanner II, Sect. IV.3)."""
    A, b, _ = t.arrays
    one = np.ones(t.stages)
    return np.array([1 + zi * b @ np.linalg.solve(np.eye(t.stages) - zi * A, one) for zi in np.atleast_1d(z)])


def test_ars222_implicit_part_is_stiffly_accurate_and_l_stable():
    I, E = ARS222.implicit, ARS222.explicit
    assert I.is_stiffly_accurate and E.is_stiffly_accurate  # the step is the last stage (imex.py relies on it)
    A = I.arrays[0]
    assert np.all(A[:, 0] == 0) and A[1, 1] == A[2, 2] == GAMMA  # explicit first stage, one diagonal
    assert abs(GAMMA**2 - 2 * GAMMA + 0.5) < 1e-15
    # A-stable: |R| <= 1 on the imaginary axis, the only pole 1/gamma in the right half-plane
    y = np.concatenate([-np.logspace(-3, 6, 400), np.logspace(-3, 6, 400)])
    assert np.all(np.abs(_stability(I, 1j * y)) <= 1 + 1e-12)
    assert 1 / GAMMA > 0
    # L-stable: R(z) -> 0 as z -> -infinity
    assert np.all(np.abs(_stability(I, [-1e8, -1e10, -1e12])) < 1e-7)


def test_imex_scheme_uses_the_pair():
    assert IMEX.pair is ARS222


def test_tableau_rejects_inconsistent_data():
    with pytest.raises(ValueError, match="row sums"):
        Tableau("bad", 1, A=((0, 0), (1, 0)), b=(0.5, 0.5), c=(0, 0.5))
    with pytest.raises(ValueError, match="x"):
        Tableau("bad", 1, A=((0, 0),), b=(0.5, 0.5), c=(0, 0))
    with pytest.raises(ValueError, match="not explicit"):
        ImexTableau("bad", 1, explicit=ARS222.implicit, implicit=ARS222.implicit)


def test_imex_stages_assume_the_ars_structure():
    from solvers.schemes.imex import _ars_coefficients

    euler = ImexTableau(  # IMEX(1,1,1): forward-backward Euler, two stages
        "euler", 1,
        explicit=Tableau("fe", 1, A=((0, 0), (1, 0)), b=(1, 0), c=(0, 1)),
        implicit=Tableau("be", 1, A=((0, 0), (0, 1)), b=(0, 1), c=(0, 1)),
    )
    with pytest.raises(ValueError, match="structure"):
        _ars_coefficients(euler)
    assert _ars_coefficients(ARS222) == (GAMMA, tableaux.DELTA, 1 - tableaux.DELTA, 1 - GAMMA, GAMMA)


def _imex_by_the_book(pair, kern, y, h, steps):
    """Any diagonally implicit IMEX pair straight from its tableaux: Y_s solves
    Y_s - h a~_ss F_I(Y_s) = y + h sum_{j<s} (a_sj F_E(Y_j) + a~_sj F_I(Y_j)); y' = y + h sum_s (b_s F_E + b~_s F_I)."""
    (AE, bE, _), (AI, bI, _) = pair.explicit.arrays, pair.implicit.arrays
    p = kern.params

    def F(f, Y):
        out = np.empty_like(Y)
        f(Y, p, out)
        return out

    for _ in range(steps):
        FE, FI = [], []
        for s in range(pair.explicit.stages):
            r = y + h * sum(AE[s, j] * FE[j] + AI[s, j] * FI[j] for j in range(s))
            Y = np.empty_like(y)
            if AI[s, s] == 0:
                Y[:] = r
            else:
                kern.implicit_solve(r, p, h * AI[s, s], Y)
            FE.append(F(kern.explicit, Y))
            FI.append(F(kern.implicit, Y))
        y = y + h * sum(bE[s] * FE[s] + bI[s] * FI[s] for s in range(pair.explicit.stages))
    return y


def test_imex_step_is_the_pair_applied_by_the_book():
    """The compiled IMEX stages (written for the ARS structure) against the generic tableau formula."""
    from solvers.schemes import make_stepper
    from stchaos.models.systems import get_system

    system = get_system("elastomer", {"n": 16})
    y0 = system.initial_state(np.random.default_rng(2))
    stepper = make_stepper("imex", system.kernels, 1e-2)
    stepper.advance(y0, 20)
    y = y0.copy()
    stepper.advance(y, 5)
    ref = _imex_by_the_book(ARS222, system.kernels, y0, 1e-2, 5)
    np.testing.assert_allclose(y, ref, rtol=1e-11, atol=1e-11 * np.abs(ref).max())
