"""The moving-basis Hermite-Gauss projection: derivation against the PDE operator by quadrature, the reduction."""

import math

import numpy as np
import pytest

from stchaos.elastomer import pulse_translation as pt
from stchaos.errors import InputError


def test_basis_is_the_papers_orthonormal_hermite_gauss():
    y = np.linspace(-12, 12, 4801)
    h = pt.hermite_functions(y, 3)
    gram = h @ h.T * (y[1] - y[0])
    assert np.allclose(gram, np.eye(4), atol=1e-12)
    # psi_n = N_n exp(y^2/2) d^n/dy^n exp(-y^2): psi_1 = -sqrt(2) pi^(-1/4) y exp(-y^2/2)
    assert np.allclose(h[1], -math.sqrt(2) * math.pi ** -0.25 * y * np.exp(-y ** 2 / 2))


def test_derivation_against_the_pde_operator_by_quadrature():
    """M(q) q' - F(q) from the Gaussian moments equals the projections of the PDE residual of the ansatz."""
    rng = np.random.default_rng(7)
    for params in ({}, {"zeta1": 11.0, "c": 0.1, "k": 0.7, "alpha": -0.5, "D": 1.3}):
        for _ in range(3):
            state, rate = 0.8 * rng.normal(size=5), rng.normal(size=6)
            M, F = pt.mass_and_force(state, params)
            symbolic = M @ rate - F
            numeric = pt.quadrature_residual(state, rate, params)
            assert np.max(np.abs(symbolic - numeric)) < 1e-10 * max(1.0, np.max(np.abs(symbolic)))


def test_strain_integral_and_the_printed_relation():
    state = np.array([0.4, -0.3, 0.7, 0.2, 0.1])
    y = np.linspace(-14, 14, 5601)
    h = pt.hermite_functions(y, 2)
    integral = np.sum(state[:3] @ h) * (y[1] - y[0])
    assert pt.strain_integral(state) == pytest.approx(integral, rel=1e-12)
    printed = math.pi ** 0.25 * (state[0] + math.sqrt(2) * state[2])
    assert abs(printed - integral) > 0.1  # the paper's pi^(1/4) (e0 + sqrt(2) e2) is not the integral


def test_the_truncation_does_not_conserve_the_strain():
    """The reduction imposes the conservation: the projected system alone changes sqrt(2) e0 + e2."""
    r = pt.rates([0.3, 0.2, -0.1, 0.8, 0.5])
    assert abs(math.sqrt(2) * r[0] + r[2]) > 0.1


def test_pulse_fixed_point_at_zeta1_20():
    f = pt.pulse_fixed_point({"zeta1": 20.0}, starts=[(0.5, -0.5, 1.5)])
    assert f is not None and f.residual < 1e-9
    # the paper: a' = 1.6 (reproduced); rho0* = 0.822, rho1* = 0.509 (not reproduced)
    assert f.speed == pytest.approx(1.636, abs=0.002)
    assert (f.p0, f.p1) == pytest.approx((0.4441, -0.6461), abs=2e-4)
    assert f.stable_2d and not f.stable  # stable with e0, e1 slaved; the unreduced amplitudes are not
    assert f.rho_min > 0
    assert pt.strain_integral((f.e0, f.e1, f.e2, f.p0, f.p1)) == pytest.approx(0.0, abs=1e-12)
    rates = pt.reduced_rates((f.e0, f.e1, f.p0, f.p1), {"zeta1": 20.0})
    assert np.max(np.abs(rates[:4])) < 1e-9 and rates[4] == pytest.approx(f.speed, rel=1e-9)


def test_translation_threshold_at_b5():
    z = pt.translation_threshold(zeta1_start=17.0, step=0.5, tol=2e-3, starts=[(0.1, -0.15, 1.55)])
    assert z == pytest.approx(16.53, abs=0.01)  # the paper: 16
    assert pt.pulse_fixed_point({"zeta1": 16.0}, starts=[(0.05, -0.1, 1.55)]) is None


def test_parameters_are_checked():
    with pytest.raises(InputError, match="not a parameter"):
        pt.rates([0, 0, 0, 0, 0], {"zeta3": 1.0})
    with pytest.raises(InputError, match="conservation"):
        pt.reduced_rates([0, 0, 0.1, 0.1], conservation="other")


def test_onset_from_below_has_a_finite_speed_and_a_vanishing_amplitude():
    """zeta1^trans at B = 2 found from below (a scan from zeta1 = 40 finds no stable pulse at B = 2): the branch
    leaves the homogeneous state (amplitude -> 0) at a finite speed, the paper's discontinuous transition."""
    z, f = pt.translation_onset({"B": 2.0}, zeta1_values=[11.0, 12.0], tol=2e-3)
    # regression values of this code (docs/travelling-pulses.md, bench_pulses.py --part reductions), not references
    assert z == pytest.approx(11.553, abs=3e-3)
    assert f.p0 ** 2 + f.p1 ** 2 < 1e-4 and f.speed == pytest.approx(0.844, abs=0.01)
    assert pt.translation_onset({"B": 2.0}, zeta1_values=[12.0, 13.0])[0] is None  # the scan started above onset


def test_the_slaved_system_has_a_pole_on_the_branch():
    """Between zeta1 = 27 and 28 (B = 5) the branch goes on smoothly, but an eigenvalue of the slaved (g0, g1)
    system passes through infinity: stable_2d flips without a bifurcation of the fixed point."""
    a, b = pt.continue_branch(values=[27.0, 28.0], start=(0.8711, -1.025, 2.011))
    assert b.speed - a.speed == pytest.approx(0.051, abs=0.005) and abs(b.p0 - a.p0) < 0.05  # regression value
    assert a.stable_2d and not b.stable_2d
    assert min(z.real for z in a.eigenvalues_2d) < -1000 and max(z.real for z in b.eigenvalues_2d) > 300
