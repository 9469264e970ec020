"""The boundary-layer pulse: the inner hierarchy derived and checked, the paper's printed solutions and constants."""

import numpy as np
import pytest

from stchaos.elastomer import pulse_boundary_layer as bl
from stchaos.errors import InputError

C2, V, D = 8.03, -5.3, 0.5  # the paper's fitted c2 and v (any c2 > 0, v < 0 would do for the hierarchy checks)


def test_each_order_solves_its_equation():
    """Finite differences of the returned orders against the O(1), O(Delta), O(Delta^2) inner equations."""
    X = np.linspace(-1.5, 1.5, 3001)
    s = bl.inner(X, C2, V)
    A, zeta1 = 5.0, 4.0
    d = lambda f: np.gradient(f, X, edge_order=2)  # noqa: E731
    eps0, eps1, eps2, rho0, rho1, rho2 = s.eps0, s.eps1, s.eps2, s.rho0, s.rho1, s.rho2
    inner_ = slice(5, -5)
    checks = [d(rho0) + rho0 * (1 + eps0),  # rho_X = -rho (1 + eps) at each order (v < 0)
              d(rho1) + rho1 * (1 + eps0) + rho0 * eps1,
              d(rho2) + rho2 * (1 + eps0) + rho1 * eps1 + rho0 * eps2,
              V * d(d(eps1)) + A * d(eps0) + zeta1 * d(rho0),  # v eps_XX = Delta^2 v eps - Delta (A eps_X + zeta1 rho_X)
              V * d(d(eps2)) - V * eps0 + A * d(eps1) + zeta1 * d(rho1)]
    for res, scale in zip(checks, (rho0, rho1, rho2, eps1, eps2)):
        assert np.max(np.abs(res[inner_])) < 1e-3 * np.max(np.abs(scale))
    assert np.trapezoid(rho0, X) * s.delta == pytest.approx(10.0, rel=1e-4)  # int rho0 dxi = R (tails beyond |X| = 1.5: 2e-5)


def test_printed_inner_solutions_are_reproduced():
    X = np.linspace(-2.0, 2.0, 41)
    mine = bl.inner(X, C2, V)
    printed = bl.printed_inner(X * D / abs(V), C2, V)
    for name in ("eps0", "rho0", "eps1", "rho1", "eps2"):
        ref = getattr(mine, name)
        assert np.max(np.abs(printed[name] - ref)) < 1e-9 * np.max(np.abs(ref)), name


def test_the_papers_constants_do_not_satisfy_the_matching_conditions():
    res = bl.conditions([bl.PAPER[k] for k in bl.CONSTANTS])
    assert np.max(np.abs(res[:2])) < 2e-3  # continuity of eps holds to the printed digits
    assert np.max(np.abs(res[2:])) > 3.0  # the slopes (and the zero mean strain) do not


def test_first_order_matching_has_an_exact_solution():
    """The paper says first order cannot match the slopes; the six conditions solve exactly at first order."""
    f = bl.fit(order=1)
    assert f.success and np.max(np.abs(f.residual)) < 1e-10
    c = f.constants
    assert c["v"] == pytest.approx(-6.442, abs=2e-3) and c["c2"] == pytest.approx(4.979, abs=2e-3)
    prof = bl.profile(c, xi=np.linspace(-40.0, 40.0, 160001), order=1)
    assert np.trapezoid(prof["eps"], prof["xi"]) == pytest.approx(0.0, abs=1e-3)  # the zero mean strain


def test_right_moving_only():
    with pytest.raises(InputError, match="v < 0"):
        bl.inner([0.1], C2, 5.3)


def test_speed_curve_continues_by_newton_with_step_halving():
    """One step from zeta1 = 4 to 8 is halved until Newton converges; the same solution as small steps."""
    big = bl.speed_curve("zeta1", [4.0, 8.0], order=1)
    small = bl.speed_curve("zeta1", [4.0, 6.0, 8.0], order=1)
    for f in (big[-1], small[-1]):
        assert f is not None and np.max(np.abs(f.residual)) < 1e-9
    assert big[-1].constants["v"] == pytest.approx(small[-1].constants["v"], abs=1e-8)
    assert big[-1].constants["v"] == pytest.approx(-9.668, abs=2e-3)  # bench_pulses.py --part reductions
    assert [f.constants["v"] for f in small] == sorted(f.constants["v"] for f in small)[::-1]  # |v| grows
