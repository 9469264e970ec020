"""The boundary-layer pulse: the inner hierarchy derived and checked, the paper's printed solutions and constants."""

import numpy as np
import pytest

from stchaos.elastomer import pulse_boundary_layer as bl
from stchaos.elastomer import pulse_boundary_layer_printed as blp
from stchaos.errors import InputError

C2, V, D = 8.03, -5.3, 0.5  # the paper's fitted c2 and v (any c2 > 0, v < 0 would do for the hierarchy checks)


def test_printed_inner_solutions_are_reproduced():
    X = np.linspace(-2.0, 2.0, 41)
    mine = bl.inner(X, C2, V)
    printed = blp.printed_inner(X * D / abs(V), C2, V)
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
    """One step from zeta1 = 4 to 20 fails for Newton and is halved until it converges; the same solution as
    small steps."""
    assert bl.speed_curve("zeta1", [4.0, 20.0], order=1, max_halvings=0)[-1] is None  # the one step fails
    big = bl.speed_curve("zeta1", [4.0, 20.0], order=1)
    small = bl.speed_curve("zeta1", [4.0, 8.0, 12.0, 16.0, 20.0], order=1)
    for f in (big[-1], small[-1]):
        assert f is not None and np.max(np.abs(f.residual)) < 1e-9
    assert big[-1].constants["v"] == pytest.approx(small[-1].constants["v"], abs=1e-8)
    # regression value of this code (bench_pulses.py --part reductions: |v| = 9.668 at 8), not a reference
    assert small[1].constants["v"] == pytest.approx(-9.668, abs=2e-3)
    assert [f.constants["v"] for f in small] == sorted(f.constants["v"] for f in small)[::-1]  # |v| grows


def test_hierarchy_is_the_expansion_of_the_comoving_equations():
    """sympy expands the once-integrated comoving equations in Delta (X = xi / Delta, v < 0, c3 held fixed, as the
    paper does); the module's fields satisfy each O(Delta^n) equation, n <= 2, by 4th-order finite differences."""
    sp = pytest.importorskip("sympy")
    Xs, dl = sp.symbols("X Delta")
    e, r = sp.symbols("e0:3"), sp.symbols("r0:3")
    de, dr, d2e = sp.symbols("de0:3"), sp.symbols("dr0:3"), sp.symbols("d2e0:3")
    A, zeta1, v = 5.0, 4.0, V
    eps, rho = sum(dl ** n * e[n] for n in range(3)), sum(dl ** n * r[n] for n in range(3))
    eps_X, rho_X = sum(dl ** n * de[n] for n in range(3)), sum(dl ** n * dr[n] for n in range(3))
    eps_XX = sum(dl ** n * d2e[n] for n in range(3))
    # v eps'' = v eps - A eps' - zeta1 rho' (times Delta^2) and (D / v) rho' = rho (1 + eps), d/dxi = d/dX / Delta
    strain = sp.expand(v * eps_XX - dl ** 2 * v * eps + dl * (A * eps_X + zeta1 * rho_X))
    myosin = sp.expand((D / v) * rho_X / (D / abs(v)) - rho * (1 + eps))
    X = np.linspace(-1.5, 1.5, 6001)
    s = bl.inner(X, C2, V)
    h = X[1] - X[0]

    def d(f):  # 4th-order central differences, the ends dropped below
        return (np.roll(f, 2) - 8 * np.roll(f, 1) + 8 * np.roll(f, -1) - np.roll(f, -2)) / (12 * h)

    fields = {**dict(zip(e, (s.eps0, s.eps1, s.eps2))), **dict(zip(r, (s.rho0, s.rho1, s.rho2)))}
    fields.update({de[n]: d(fields[e[n]]) for n in range(3)})
    fields.update({dr[n]: d(fields[r[n]]) for n in range(3)})
    fields.update({d2e[n]: d(fields[de[n]]) for n in range(3)})
    inner_ = slice(8, -8)

    def value(expr):
        names = sorted(expr.free_symbols, key=str)
        return np.broadcast_to(sp.lambdify(names, expr)(*(fields[z] for z in names)), X.shape)[inner_]

    for eq in (strain, myosin):
        for n in range(3):
            term = eq.coeff(dl, n)
            scale = sum(np.max(np.abs(value(t))) for t in sp.Add.make_args(term))  # the largest parts' size
            scale = max(scale, np.max(np.abs(s.eps0)))  # v eps0'' = 0 alone: the round-off of d(d(eps0))
            assert np.max(np.abs(value(term))) < 1e-7 * scale, (eq is strain, n)
    assert np.trapezoid(s.rho0, X) * s.delta == pytest.approx(10.0, rel=1e-4)  # int rho0 dxi = R (tails: 2e-5)


def test_second_order_fields_by_quadrature_and_the_two_methods_agree():
    """The closed forms (default) against quadrature of their own lower orders, and against the ODE integration."""
    from scipy.integrate import cumulative_simpson

    A, zeta1 = 5.0, 4.0
    X = np.linspace(0.0, 2.0, 4001)
    s = bl.inner(X, C2, V)
    w1, w2 = s.rho1 / s.rho0, s.rho2 / s.rho0
    q = lambda f: cumulative_simpson(f, x=X, initial=0.0)  # noqa: E731  int_0^X
    checks = [(w2, -q(w1 * s.eps1 + s.eps2)),  # w2' = -(w1 eps1 + eps2), w2(0) = 0
              (s.deps[2], q(s.eps0) - (A * s.eps1 + zeta1 * s.rho1) / V),  # eps2'' once (eps1, rho1 = 0 at 0)
              (s.eps2, q(s.deps[2])), (w1, -q(s.eps1))]
    checks += [(s.integral[n], q(f)) for n, f in enumerate((s.eps0, s.eps1, s.eps2))]
    for mine, quad in checks:
        assert np.max(np.abs(mine - quad)) < 1e-8 * np.max(np.abs(mine))
    Xb = np.linspace(-2.0, 2.0, 81)
    a, b = bl.inner(Xb, C2, V), bl.inner(Xb, C2, V, method="ode")
    for name in ("eps1", "eps2", "rho1", "rho2", "deps", "d2eps", "integral"):
        ref = getattr(b, name)
        assert np.max(np.abs(getattr(a, name) - ref)) < 1e-9 * np.max(np.abs(ref)), name


def test_printed_rho2_is_reproduced_after_three_corrections():
    """As printed, rho2 solves neither the O(Delta^2) myosin equation nor rho2(0) = 0; corrected (a duplicated
    term dropped, a parenthesis moved, one sign) it equals the derived rho2, here at three parameter sets."""
    X = np.linspace(-2.0, 2.0, 41)
    other = {"B": 2.0, "zeta1": 12.0, "R": 7.0, "D": 0.8}
    for c2, v, params in ((C2, V, None), (4.98, -6.44, None), (3.0, -9.0, other)):
        Dp = (params or {}).get("D", D)
        mine = bl.inner(X, c2, v, params).rho2
        corrected = blp.printed_rho2(X * Dp / abs(v), c2, v, params)
        assert np.max(np.abs(corrected - mine)) < 1e-9 * np.max(np.abs(mine))
        printed = blp.printed_rho2(X * Dp / abs(v), c2, v, params, as_printed=True)
        assert abs(printed[20]) > 50 * np.max(np.abs(mine))  # at X = 0, where rho2 = 0
    # a regression value of the transcription as printed (it must be 0 there), not an independent reference
    assert blp.printed_rho2(0.0, C2, V, as_printed=True) == pytest.approx(45601.54, rel=1e-6)


def test_second_order_branch_folds_before_the_second_order():
    """Switching the second-order terms on (weight s) from the first-order solution: the branch turns back at
    s = 0.954 < 1, so no second-order solution is connected to the first-order one (bench_pulses_bl2.py)."""
    h = bl.order_homotopy()
    # the fold and its v: regression values of this code (bench_pulses_bl2.py), not independent references
    assert h.second_order is None and h.fold == pytest.approx(0.95373, abs=2e-4)
    assert np.max(h.s) < 0.954 and h.s[-1] < h.fold - 0.04  # it turned back
    assert h.fold_constants["v"] == pytest.approx(-6.794, abs=2e-3)
    for i in (0, len(h.s) // 2, -1):  # every point of the branch solves its conditions
        assert np.max(np.abs(bl.conditions(h.constants[i], weight2=h.s[i]))) < 1e-9
