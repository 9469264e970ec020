"""The renewable active elastomer: exact tangent for every effect combination, effects that
vanish with their coefficient, conservation, the discrete dispersion relation, grid convergence.

Exact properties from docs/model.md ("Exact properties to test against").
"""

import itertools

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from solvers.jit import jit
from solvers.schemes import make_stepper
import stchaos.run.spectrum as api
from stchaos.models.systems import get_system
from stchaos.elastomer.linear_stability import discrete_dispersion
from stchaos.run.subsystems_tangent import site_mask
from stchaos.models.systems.elastomer import EFFECTS, homogeneous_state

COMBOS = list(itertools.product((True, False), repeat=len(EFFECTS)))


def _python_run(stepper, y, V, steps):
    """Run a compiled stepper's loop as plain Python (same code, no compilation)."""
    log_r = np.zeros((1, V.shape[1]))
    div = np.zeros(1)
    k = stepper.kernels
    done = stepper._kernel.py_func(y, V, k.params, stepper.dt, 1, steps, False, k.n_fields,
                                   np.asarray(k.mean_free_fields, dtype=np.int64), np.zeros(0), log_r, div)
    assert done == 1


def _state(system, rng):
    n = system.values["n"]
    x = np.arange(n) / n
    eps = 0.4 * np.sin(2 * np.pi * x) + 0.1 * rng.standard_normal(n)
    rho = 5.0 + 1.5 * np.cos(2 * np.pi * x) + 0.2 * rng.standard_normal(n)
    return np.concatenate([eps - eps.mean(), rho])


@pytest.mark.parametrize("bc", ["periodic", "no-flux"])
@pytest.mark.parametrize("order", [2, 4])
def test_every_effect_combination_rhs_and_exact_tangent(order, bc, rng):
    """All 2^7 effect combinations, both boundary conditions: kernels (as plain Python) against
    the dense NumPy reference (for no-flux built independently, from the mirror-doubled periodic
    grid), and the IMEX tangent step against a central difference of the state step."""
    n = 8 if order == 2 else 16
    worst = 0.0
    for combo in COMBOS:
        flags = dict(zip(EFFECTS, combo))
        system = get_system("elastomer", dict(n=n, order=order, length=6.0, bc=bc, **flags))
        kern = system.kernels
        y = _state(system, rng)
        out = np.empty(y.size)
        kern.rhs(y, kern.params, out)
        np.testing.assert_allclose(out, system.rhs_reference(y), rtol=1e-10, atol=1e-10, err_msg=str(flags))
        J = system.jacobian_reference(y)
        assert abs(kern.divergence(y, kern.params) - np.trace(J)) < 1e-9 * max(1, abs(np.trace(J))), flags
        stepper = make_stepper("imex", kern, 5e-3)
        V = rng.standard_normal((y.size, 2))
        yt, Vt = y.copy(), V.copy()
        _python_run(stepper, yt, Vt, 2)
        for j in range(2):
            eps_fd = 1e-6
            yp, ym = y + eps_fd * V[:, j], y - eps_fd * V[:, j]
            empty = np.zeros((y.size, 0))
            _python_run(stepper, yp, empty, 2)
            _python_run(stepper, ym, empty.copy(), 2)
            fd = (yp - ym) / (2 * eps_fd)
            err = np.linalg.norm(fd - Vt[:, j]) / np.linalg.norm(Vt[:, j])
            worst = max(worst, err)
            assert err <= 1e-6, (flags, err)
    assert worst > 0  # the comparison ran


@pytest.mark.parametrize("effect,coefficients", [
    ("diffusion", {"D": 0.0}),
    ("strain_unbinding", {"alpha": 0.0}),
    ("saturation", {"zeta2": 0.0}),
    ("mesh_feedback", {"chi1": 0.0, "chi2": 0.0, "chi3": 0.0}),
])
def test_effect_off_equals_zero_coefficient(effect, coefficients, rng):
    """Switching an effect off gives the trajectory of the full model with its coefficient zero."""
    off = get_system("elastomer", {"n": 8, "length": 6.0, effect: False})
    zero = get_system("elastomer", {"n": 8, "length": 6.0, **coefficients})
    y0 = _state(off, rng)
    a, b = y0.copy(), y0.copy()
    empty = np.zeros((y0.size, 0))
    _python_run(make_stepper("imex", off.kernels, 5e-3), a, empty, 20)
    _python_run(make_stepper("imex", zero.kernels, 5e-3), b, empty.copy(), 20)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    assert np.max(np.abs(a - y0)) > 1e-3  # it moved


@pytest.mark.parametrize("bc", ["periodic", "no-flux"])
@pytest.mark.parametrize("diffusion,turnover,strain_unbinding", list(itertools.product((True, False), repeat=3)))
def test_implicit_stage_solves_match_dense(diffusion, turnover, strain_unbinding, bc, rng):
    """The stage solves (state, tangent block, tangent block truncated to a subsystem) against dense
    solves of (I - hg J_I) and (I - hg P J_I P) (P the subsystem's 0/1 diagonal), for the implicit
    part's effect combinations: banded (diffusion), diagonal (turnover only), identity (neither)."""
    n = 16
    flags = dict(diffusion=diffusion, turnover=turnover, strain_unbinding=strain_unbinding)
    system = get_system("elastomer", dict(n=n, length=6.0, bc=bc, **flags))
    kern, p, hg = system.kernels, system.kernels.params, 0.3
    r = _state(system, rng)
    y = np.empty(2 * n)
    kern.implicit_solve(r, p, hg, y)
    # eps is unchanged and the rho rows solve (I - hg J_I(y)) y = r: J_I is linear in rho at fixed eps
    J_I = np.empty((2 * n, 2 * n))
    kern.implicit_tangent(y, p, np.eye(2 * n), J_I)
    rates = np.empty(2 * n)
    kern.implicit(y, p, rates)
    np.testing.assert_allclose(y - hg * rates, r, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(y[:n], r[:n], rtol=0, atol=0)
    P = np.diag(site_mask(n, 2, np.arange(3, 9)))
    for mask, M in ((np.zeros(0), np.eye(2 * n) - hg * J_I), (np.diag(P).copy(), np.eye(2 * n) - hg * P @ J_I @ P)):
        R = rng.standard_normal((2 * n, 3))
        if mask.size:
            R = P @ R
        out = np.empty_like(R)
        kern.implicit_solve_tangent(y, p, hg, R, out, mask)
        np.testing.assert_allclose(out, np.linalg.solve(M, R), rtol=1e-11, atol=1e-12, err_msg=str(flags))


@pytest.mark.parametrize("bc", ["periodic", "no-flux"])
def test_strain_integral_conserved_to_round_off(bc, rng):
    # L = 10 at n = 64 (dx 0.16, as fine as the scenes): on L = 30 at n = 64 (dx 0.47) the kymchaos
    # parameters run into a grid-scale compression (eps down to -700 by t = 40) for some seeds, either bc
    system = get_system("elastomer", {"n": 64, "length": 10.0, "bc": bc})
    y = system.initial_state(rng)
    start = y[:64].sum()
    stepper = make_stepper("imex", system.kernels, 2e-3)
    for _ in range(20):
        assert stepper.advance(y, 1000) == 1000
        assert abs(y[:64].sum() - start) < 1e-10
    assert np.max(np.abs(y[:64])) > 0.5  # far from the homogeneous state


@pytest.mark.parametrize("bc", ["periodic", "no-flux"])
def test_myosin_integral_conserved_without_turnover(bc, rng):
    system = get_system("elastomer", {"n": 32, "length": 10.0, "turnover": False, "bc": bc})
    y = _state(system, rng)
    total = y[32:].sum()
    stepper = make_stepper("imex", system.kernels, 2e-3)
    assert stepper.advance(y, 5000) == 5000
    assert abs(y[32:].sum() - total) < 1e-10 * total
    assert abs(y[:32].sum()) < 1e-11


def _dispersion(values):
    """docs/model.md's M(q) with q^2 replaced by the discrete symbol, every real Fourier mode
    (closed form, written independently of the kernels: stchaos.elastomer.linear_stability)."""
    return discrete_dispersion(values).eigenvalues()


def _tangent_matrix(system, y):
    kern = system.kernels
    I = np.eye(y.size)
    J = np.empty_like(I)
    jit(kern.tangent)(y, kern.params, I, J)
    return J


@pytest.mark.parametrize("over", [
    {"zeta1": 4.25, "alpha": 3.0, "order": 2},
    {"zeta1": 17.0, "alpha": -2.32, "order": 2},
    {"zeta1": 4.25, "alpha": 3.0, "order": 4},
    {"zeta1": 4.25, "alpha": 3.0, "order": 2, "bc": "no-flux"},  # cosine modes q = pi m / L
    {"zeta1": 17.0, "alpha": -2.32, "order": 4, "bc": "no-flux"},
])
def test_homogeneous_state_eigenvalues_match_discrete_dispersion(over):
    system = get_system("elastomer", {"n": 32, "length": 10.0, **over})
    J = _tangent_matrix(system, homogeneous_state(system.values))
    numeric = np.linalg.eigvals(J)
    exact = _dispersion(system.values)
    cost = np.abs(numeric[:, None] - exact[None, :])
    rows, cols = linear_sum_assignment(cost)
    rel = cost[rows, cols] / np.maximum(1.0, np.abs(exact[cols]))
    assert rel.max() < 1e-8, rel.max()


def test_stable_homogeneous_state_spectrum_is_real_parts_of_dispersion():
    over = {"n": 12, "length": 6.0, "zeta1": 0.3, "noise": 0.0}
    system = get_system("elastomer", over)
    exact = np.sort(_dispersion(system.values).real)[::-1]
    assert exact[1] < 0 and abs(exact[0]) < 1e-12  # stable but for the conserved mean strain
    res = api.lyapunov_spectrum(system, exponents=24, dt=2e-3, t_transient=0, t_align=5.0,
                                t_total=200.0, qr_every=50, seed=0)
    np.testing.assert_allclose(res.exponents, exact, atol=0.01)


def _smooth_state(n, length, bc):
    x = (np.arange(n) + 0.5) * length / n
    if bc == "no-flux":  # smooth with its even mirror image: cosines of the wall-to-wall length
        eps = 0.3 * np.cos(np.pi * x / length) + 0.1 * np.cos(2 * np.pi * x / length)
        rho = 5.0 + 0.5 * np.cos(3 * np.pi * x / length)
    else:
        eps = 0.3 * np.sin(2 * np.pi * x / length) + 0.1 * np.cos(4 * np.pi * x / length)
        rho = 5.0 + 0.5 * np.cos(2 * np.pi * x / length)
    return np.concatenate([eps, rho]), x


def _low_modes(y, x, n, length, bc, modes=4):
    """Continuous Fourier (no-flux: cosine) coefficients of both fields from the cell values."""
    m = np.arange(modes)[:, None]
    if bc == "no-flux":
        phase = np.cos(np.pi * m * x[None, :] / length)
    else:
        phase = np.exp(-2j * np.pi * m * x[None, :] / length)
    return np.concatenate([(phase * y[:n]).mean(axis=1), (phase * y[n:]).mean(axis=1)])


@pytest.mark.parametrize("order,grids,bc", [(2, (16, 32, 64), "periodic"), (4, (16, 32, 64), "periodic"),
                                            (2, (16, 32, 64), "no-flux"), (4, (16, 32, 64), "no-flux")])
def test_grid_convergence_order(order, grids, bc):
    """On a smooth short run the state converges at the stencils' order (no-flux: up to the walls too)."""
    length, t_end, dt = 10.0, 0.5, 2.5e-4
    coeffs = {}
    for n in grids + (256,):
        system = get_system("elastomer", {"n": n, "length": length, "order": order, "bc": bc})
        y, x = _smooth_state(n, length, bc)
        assert make_stepper("imex", system.kernels, dt).advance(y, int(round(t_end / dt))) == int(round(t_end / dt))
        coeffs[n] = _low_modes(y, x, n, length, bc)
    errors = [np.max(np.abs(coeffs[n] - coeffs[256])) for n in grids]
    observed = [np.log2(errors[i] / errors[i + 1]) for i in range(len(errors) - 1)]
    assert all(abs(o - order) < 0.35 for o in observed), (errors, observed)
