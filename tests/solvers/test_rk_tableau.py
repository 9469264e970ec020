"""The explicit Runge-Kutta loop generated from a tableau: RK4 from its tableau agrees with
RK4 written out by hand (state, exact tangent, divergence integral) to round-off, and tableaux
with rows of several terms (the 3/8 rule, a six-stage one with rows of five), or fewer stages
(Heun), with a NumPy reference."""

import numpy as np
import pytest

from solvers.schemes import make_stepper, tableaux
from solvers.schemes.rk import MAX_STAGES, ExplicitRK, explicit_rk_loop
from solvers.schemes.tableaux import Tableau
from stchaos.models.systems import get_system


def _rk4_by_hand(system, y, V, h, steps):
    """Classical RK4 with its tangent and divergence written out (no tableau)."""
    f, J = system.rhs_reference, system.jacobian_reference
    acc = 0.0
    for _ in range(steps):
        k1, K1 = f(y), J(y) @ V
        y2, V2 = y + 0.5 * h * k1, V + 0.5 * h * K1
        k2, K2 = f(y2), J(y2) @ V2
        y3, V3 = y + 0.5 * h * k2, V + 0.5 * h * K2
        k3, K3 = f(y3), J(y3) @ V3
        y4, V4 = y + h * k3, V + h * K3
        k4, K4 = f(y4), J(y4) @ V4
        acc += h / 6 * (np.trace(J(y)) + 2 * np.trace(J(y2)) + 2 * np.trace(J(y3)) + np.trace(J(y4)))
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        V = V + h / 6 * (K1 + 2 * K2 + 2 * K3 + K4)
    return y, V, acc


def _erk_reference(tab, system, y, V, h, steps):
    """Any explicit tableau, straight from its definition."""
    A, b, _ = tab.arrays
    f, J = system.rhs_reference, system.jacobian_reference
    acc = 0.0
    for _ in range(steps):
        ks, Ks = [], []
        for s in range(tab.stages):
            u = y + h * sum(A[s, j] * ks[j] for j in range(s))
            U = V + h * sum(A[s, j] * Ks[j] for j in range(s))
            ks.append(f(u))
            Ks.append(J(u) @ U)
            acc += h * b[s] * np.trace(J(u))
        y = y + h * sum(b[s] * ks[s] for s in range(tab.stages))
        V = V + h * sum(b[s] * Ks[s] for s in range(tab.stages))
    return y, V, acc


def _compiled(stepper, y, V, steps):
    y, V = y.copy(), V.copy()
    completed, _, div = stepper.run(y, V, 1, steps, qr=False)
    assert completed == 1
    return y, V, div[0]


@pytest.mark.parametrize("name,over,dt", [("lorenz63", {}, 0.01), ("elastomer", {"n": 16}, 1e-3)])
def test_rk4_from_its_tableau_matches_rk4_by_hand(name, over, dt, rng):
    system = get_system(name, over)
    stepper = make_stepper("rk4", system.kernels, dt)
    y = system.initial_state(rng)
    stepper.advance(y, 20)
    V = np.ascontiguousarray(rng.standard_normal((y.size, 3)))
    got, ref = _compiled(stepper, y, V, 50), _rk4_by_hand(system, y, V, dt, 50)
    np.testing.assert_allclose(got[0], ref[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got[1], ref[1], rtol=1e-11, atol=1e-11 * np.abs(ref[1]).max())
    np.testing.assert_allclose(got[2], ref[2], rtol=1e-11, atol=1e-12)


class _RK38(ExplicitRK):
    name = "rk38-test"
    tableau = tableaux.RK38


class _Heun(ExplicitRK):
    name = "heun2-test"
    tableau = tableaux.HEUN2


class _Wide(ExplicitRK):
    """Six stages, rows of up to five nonzero entries: the combinations beyond four fused terms."""

    name = "wide-test"
    tableau = Tableau("wide", 1, A=[[0.1 * (j + 1) if j < s else 0.0 for j in range(6)] for s in range(6)],
                      b=[1 / 6] * 6, c=[0.05 * s * (s + 1) for s in range(6)])


@pytest.mark.parametrize("cls", [_RK38, _Heun, _Wide], ids=lambda c: c.tableau.name)
def test_other_tableaux_match_the_reference(cls, rng):
    system = get_system("lorenz63")
    stepper = cls(system.kernels, 0.005)
    y = system.initial_state(rng)
    V = np.ascontiguousarray(rng.standard_normal((3, 2)))
    got, ref = _compiled(stepper, y, V, 40), _erk_reference(cls.tableau, system, y, V, 0.005, 40)
    for a, b in zip(got, ref):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())


def test_the_loop_refuses_implicit_or_long_tableaux():
    system = get_system("lorenz63")
    k = system.kernels
    implicit = Tableau("midpoint", 2, A=((0.5,),), b=(1.0,), c=(0.5,))
    with pytest.raises(ValueError, match="not explicit"):
        explicit_rk_loop(implicit, k.rhs, k.tangent, k.divergence, "")
    s = MAX_STAGES + 1
    long = Tableau("long", 1, A=[[0.0] * s for _ in range(s)], b=[1.0 / s] * s, c=[0.0] * s)
    with pytest.raises(ValueError, match="at most"):
        explicit_rk_loop(long, k.rhs, k.tangent, k.divergence, "")
