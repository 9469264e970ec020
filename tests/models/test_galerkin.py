"""The paper's one- and two-mode Galerkin truncations (galerkin1, galerkin2).

Transcription: both systems equal an independent numerical Galerkin projection
of the reduced PDE they truncate; the one-mode system is the two-mode system
restricted to eps2 = rho2 = 0; the linear parts agree and are compared with
docs/model.md's M(q). Dynamics: the paper's one-mode claims (source paper,
Sect. IV), in short robust versions.
"""

import math

import numpy as np
import pytest

from solvers.jit import jit
from solvers.schemes import make_stepper
from stchaos.run.bifurcation import bifurcation_diagram, stability_crossings
from stchaos.models.systems import SYSTEMS, get_system

NAMES = ("B", "zeta1", "zeta2", "c", "chi0", "chi1", "chi2", "chi3", "D", "k", "alpha")


def _random_params(rng):
    """Generic parameters: every term of the truncations contributes."""
    return dict(zip(NAMES, rng.uniform(0.3, 1.5, len(NAMES))))


# --------------------------------------------------------------------------
# an independent derivation: numerical projection of the reduced PDE

N_GRID = 64  # exact for the trigonometric polynomials involved (degree <= 3 * 2 + 2 harmonics)


def _projected_rhs(y, v, modes):
    """Galerkin projection onto cos(2 pi n x), n = 1..modes, of the PDE the paper truncates.

    eps_t = dx2 sigma0, sigma0 = (B - c^2) eps + zeta1 rho (1 - zeta2 rho) chi(eps);
    rho_t = -dx(rho dx sigma0) + D dx2 rho + (1 - c eps) - k (1 + alpha (1 + alpha) eps) rho,
    with eps = sum eps_n cos(2 pi n x), rho = 1/k + sum rho_n cos(2 pi n x); spectral
    derivatives on N_GRID points, projections by the trapezoidal rule (exact here).
    """
    x = np.arange(N_GRID) / N_GRID
    q = 2 * np.pi * np.fft.rfftfreq(N_GRID, 1.0 / N_GRID)

    def dx(f):
        return np.fft.irfft(1j * q * np.fft.rfft(f), n=N_GRID)

    cos = [np.cos(2 * np.pi * (n + 1) * x) for n in range(modes)]
    eps = sum(y[n] * cos[n] for n in range(modes))
    rho = 1 / v["k"] + sum(y[modes + n] * cos[n] for n in range(modes))
    c = v["c"]
    chi = v["chi0"] - c * v["chi1"] * eps + (c**2 * v["chi2"] / 2) * eps**2 - (c**3 * v["chi3"] / 6) * eps**3
    sigma0 = (v["B"] - c**2) * eps + v["zeta1"] * rho * (1 - v["zeta2"] * rho) * chi
    vel = dx(sigma0)
    eps_t = dx(vel)
    slope = v["alpha"] * (1 + v["alpha"])
    rho_t = -dx(rho * vel) + v["D"] * dx(dx(rho)) + (1 - c * eps) - v["k"] * (1 + slope * eps) * rho
    return np.array([2 * np.mean(f * cn) for f in (eps_t, rho_t) for cn in cos])


@pytest.mark.parametrize("name,modes", [("galerkin1", 1), ("galerkin2", 2)])
def test_equations_are_the_projection_of_the_reduced_pde(name, modes, rng):
    """Every coefficient of the (typo-corrected) transcription, compiled and NumPy,
    is that of the projection: a slip in any of the 14 + 146 terms would show."""
    for _ in range(4):
        v = _random_params(rng)
        system = get_system(name, v)
        for _ in range(3):
            y = rng.uniform(-1, 1, 2 * modes)
            ref = system.rhs_reference(y)
            out = np.empty_like(y)
            jit(system.kernels.rhs)(y, system.kernels.params, out)
            proj = _projected_rhs(y, v, modes)
            scale = np.max(np.abs(proj))
            np.testing.assert_allclose(ref, proj, rtol=0, atol=1e-12 * scale)
            np.testing.assert_allclose(out, proj, rtol=0, atol=1e-12 * scale)


def test_the_printed_one_mode_sign_contradicts_the_projection(rng):
    """The paper prints (7 zeta2 + 2k) in the eps1 rho1^2 term of rho1'; that
    term would differ from the projection by exactly 4 pi^2 c zeta1 chi1 eps1 rho1^2."""
    v = _random_params(rng)
    system = get_system("galerkin1", v)
    y = rng.uniform(-1, 1, 2)
    # pi^2 c zeta1 chi1 [(7 zeta2 + 2k) - (7 zeta2 - 2k)] / k = 4 pi^2 c zeta1 chi1
    printed = system.rhs_reference(y)[1] + 4 * math.pi**2 * v["c"] * v["zeta1"] * v["chi1"] * y[0] * y[1] ** 2
    proj = _projected_rhs(y, v, 1)[1]
    assert abs(printed - proj) > 1e-3 * abs(proj)
    assert system.rhs_reference(y)[1] == pytest.approx(proj, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("name", ["galerkin1", "galerkin2"])
def test_origin_is_a_fixed_point(name, rng):
    for v in ({}, _random_params(rng)):
        system = get_system(name, v)
        zero = np.zeros(system.dim)
        out = np.ones(system.dim)
        jit(system.kernels.rhs)(zero, system.kernels.params, out)
        assert np.all(out == 0.0)
        assert np.all(system.rhs_reference(zero) == 0.0)


def test_one_mode_is_the_two_mode_system_restricted(rng):
    """eps1' and rho1' of the two-mode system at eps2 = rho2 = 0 are the one-mode system (all terms)."""
    for _ in range(5):
        v = _random_params(rng)
        one, two = get_system("galerkin1", v), get_system("galerkin2", v)
        e1, r1 = rng.uniform(-1.5, 1.5, 2)
        f1 = one.rhs_reference(np.array([e1, r1]))
        f2 = two.rhs_reference(np.array([e1, 0.0, r1, 0.0]))
        np.testing.assert_allclose(f2[[0, 2]], f1, rtol=1e-12, atol=1e-12 * np.max(np.abs(f1)))


def test_linear_parts_agree_and_the_modes_decouple(rng):
    for _ in range(5):
        v = _random_params(rng)
        J1 = get_system("galerkin1", v).jacobian_reference(np.zeros(2))
        J2 = get_system("galerkin2", v).jacobian_reference(np.zeros(4))
        np.testing.assert_allclose(J2[np.ix_([0, 2], [0, 2])], J1, rtol=1e-13, atol=1e-13)
        assert np.all(J2[np.ix_([0, 2], [1, 3])] == 0) and np.all(J2[np.ix_([1, 3], [0, 2])] == 0)


def _model_md_matrix(v, q, *, viscous=True, exact_saturation=True, unbinding_slope=None):
    """docs/model.md's M(q) at eps = 0, rho = rho0 = 1/k, with switches for the paper's conventions."""
    rho0 = 1 / v["k"]
    if exact_saturation:
        A = v["B"] - v["c"] ** 2 - v["c"] * v["chi1"] * v["zeta1"] * rho0 / (1 + v["zeta2"] * rho0)
        Z = v["zeta1"] * v["chi0"] / (1 + v["zeta2"] * rho0) ** 2
    else:  # rho / (1 + zeta2 rho) -> rho (1 - zeta2 rho): its value over rho0 and its slope
        A = v["B"] - v["c"] ** 2 - v["c"] * v["chi1"] * v["zeta1"] * rho0 * (1 - v["zeta2"] * rho0)
        Z = v["zeta1"] * v["chi0"] * (1 - 2 * v["zeta2"] * rho0)
    h = q**2 / (1 + q**2) if viscous else q**2
    slope = v["alpha"] if unbinding_slope is None else unbinding_slope
    return np.array([[-h * A, -h * Z], [rho0 * h * A - (slope + v["c"]), rho0 * h * Z - v["k"] - v["D"] * q**2]])


@pytest.mark.parametrize("mode", [1, 2])
def test_linear_part_against_model_md(mode, rng):
    """What the comparison with docs/model.md's M(q) at q = 2 pi n finds (docs/galerkin.md).

    The truncation's linear part is M(q) without the viscous factor (h -> q^2),
    with the saturation to first order in zeta2, and with unbinding slope
    alpha (1 + alpha) where docs/model.md has alpha. With those three conventions
    it agrees entry by entry. With only the first two, only the rho-eps entry
    differs, by exactly -alpha^2.
    """
    for _ in range(4):
        v = _random_params(rng)
        J = get_system("galerkin2", v).jacobian_reference(np.zeros(4))
        block = J[np.ix_([mode - 1, mode + 1], [mode - 1, mode + 1])]
        q = 2 * np.pi * mode
        paper = _model_md_matrix(v, q, viscous=False, exact_saturation=False,
                                 unbinding_slope=v["alpha"] * (1 + v["alpha"]))
        np.testing.assert_allclose(block, paper, rtol=1e-12, atol=1e-12)
        diff = block - _model_md_matrix(v, q, viscous=False, exact_saturation=False)
        np.testing.assert_allclose(diff, [[0, 0], [-v["alpha"] ** 2, 0]], atol=1e-10)
        assert not np.allclose(block, _model_md_matrix(v, q), rtol=1e-3)


def test_half_period_shift_symmetry(rng):
    """x -> x + 1/2 flips mode 1 and keeps mode 2: the fields must be equivariant."""
    v = _random_params(rng)
    one, two = get_system("galerkin1", v), get_system("galerkin2", v)
    y = rng.uniform(-1, 1, 2)
    np.testing.assert_allclose(one.rhs_reference(-y), -one.rhs_reference(y), rtol=1e-13)
    y = rng.uniform(-1, 1, 4)
    flip = np.array([-1.0, 1.0, -1.0, 1.0])
    np.testing.assert_allclose(two.rhs_reference(flip * y), flip * two.rhs_reference(y), rtol=1e-12, atol=1e-12)
    f = two.rhs_reference(np.array([0.0, y[1], 0.0, y[3]]))  # eps1 = rho1 = 0 is invariant
    assert f[0] == 0.0 and f[2] == 0.0


def test_systems_are_registered_with_the_papers_defaults():
    one, two = SYSTEMS["galerkin1"].defaults(), SYSTEMS["galerkin2"].defaults()
    paper = dict(B=5.0, c=0.1, chi0=1.0, chi1=1.0, chi2=0.1, D=1.0, k=1.0, alpha=1.0, zeta2=0.215)
    assert {k: one[k] for k in paper} == paper and {k: two[k] for k in paper} == paper
    assert one["chi3"] == -0.01 and two["chi3"] == -0.001


# --------------------------------------------------------------------------
# the paper's one-mode claims (Sect. IV), short versions


def test_one_mode_hopf_point_matches_the_closed_form():
    """For a 2x2 Jacobian the Hopf point is where the trace (linear in zeta1) vanishes
    with a positive determinant; the bisection must find it, with period 2 pi / sqrt(det)."""
    spec = SYSTEMS["galerkin1"]
    hopf, real, _ = stability_crossings(spec, {}, "zeta1", np.arange(5.0, 20.0, 1.0))
    assert len(hopf) == 1 and real == []

    def trace_det(z1):
        J = spec.build({"zeta1": z1}).jacobian_reference(np.zeros(2))
        return np.trace(J), np.linalg.det(J)

    t0, t1 = trace_det(0.0)[0], trace_det(1.0)[0]
    z_hopf = -t0 / (t1 - t0)
    det = trace_det(z_hopf)[1]
    assert det > 0
    assert hopf[0].value == pytest.approx(z_hopf, rel=1e-8)
    assert hopf[0].period == pytest.approx(2 * np.pi / np.sqrt(det), rel=1e-6)
    assert hopf[0].direction == "loses stability"
    assert 9.2 < hopf[0].value < 9.35 and 0.078 < hopf[0].period < 0.080  # docs/galerkin.md's numbers


def test_one_mode_stable_origin_then_bounded_oscillation_then_contracted_fixed_point():
    """zeta1 = 9 (below the Hopf point 9.276): back to the origin; 9.5: a bounded
    oscillation about it, one maximum per period, period close to the onset
    period; 30: a contracted fixed point |eps1| ~ 7.5 (docs/galerkin.md, one mode)."""
    res = bifurcation_diagram("galerkin1", "zeta1", [9.0, 9.5, 30.0], n_initial=2, t_transient=15.0,
                              t_record=2.0, t_lyapunov=0.0, seed=3)
    below, above, high = res.orbits
    assert all(o.status == "fixed point" and abs(o.final) < 1e-6 for o in below)
    for o in above:
        assert o.status == "oscillation" and o.n_distinct == 1
        assert 0.3 < o.maxima.mean() < 0.7 and o.maxima.size >= 20  # ~25 periods of 0.079 in 2 time units
    for o in high:
        assert o.status == "fixed point" and abs(o.final) > 5
    assert not res.runaway.any()
    system = get_system("galerkin1", {"zeta1": 30.0})
    stepper = make_stepper("rk4", system.kernels, 1e-3)
    y = 0.1 * np.ones(2)
    stepper.advance(y, 15000)
    assert np.max(np.abs(system.rhs_reference(y))) < 1e-8
    assert np.max(np.linalg.eigvals(system.jacobian_reference(y)).real) < 0


# --------------------------------------------------------------------------
# the two-mode system (Appendix A): what we find (docs/galerkin.md)


def test_two_mode_origin_has_two_hopf_points():
    """Mode 2 (q = 4 pi) goes unstable first, at zeta1 = 9.2465 with period 0.0194;
    mode 1 at the one-mode system's Hopf point 9.2758 (the linear modes decouple)."""
    hopf, real, _ = stability_crossings(SYSTEMS["galerkin2"], {}, "zeta1", np.arange(5.0, 20.0, 1.0))
    one, _, _ = stability_crossings(SYSTEMS["galerkin1"], {}, "zeta1", np.arange(5.0, 20.0, 1.0))
    assert real == [] and len(hopf) == 2
    assert (hopf[0].unstable_below, hopf[0].unstable_above, hopf[1].unstable_above) == (0, 2, 4)
    assert 9.24 < hopf[0].value < 9.25 and 0.0193 < hopf[0].period < 0.0195
    assert hopf[1].value == pytest.approx(one[0].value, rel=1e-9)
    assert hopf[1].period == pytest.approx(one[0].period, rel=1e-9)


@pytest.mark.parametrize("zeta1,n_eps2", [(10.5, 2), (12.0, 3)])
def test_two_mode_mixed_state_is_periodic(zeta1, n_eps2):
    """The mixed mode-1/mode-2 oscillation, reached from eps1 = 1, rho1 = 0.5: eps1 has
    one maximum per period (no period doubling) and the largest exponent is zero
    (a periodic orbit); eps2 shows n_eps2 maxima per period, a harmonic of mode 1.
    The paper reports period 2 for 10.2 < zeta1 < 11.5 and chaos near 12: not found."""
    from solvers.lyapunov import lyapunov_spectrum as engine
    from stchaos.run.bifurcation import count_distinct, local_maxima

    system = get_system("galerkin2", {"zeta1": zeta1})
    stepper = make_stepper("rk4", system.kernels, 5e-4)
    y = np.array([1.0, 0.01, 0.5, 0.01])
    assert stepper.advance(y, 40000) == 40000  # t = 20
    rec = np.empty((4000, 4))  # t = 2, about 25 periods
    for i in range(rec.shape[0]):
        stepper.advance(y, 1)
        rec[i] = y
    assert np.ptp(rec[:, 0]) > 1.0  # mode 1 is active
    eps1_max, eps2_max = local_maxima(rec[:, 0]), local_maxima(rec[:, 1])
    assert count_distinct(eps1_max, np.ptp(rec[:, 0])) == 1
    assert count_distinct(eps2_max, np.ptp(rec[:, 1])) == n_eps2
    res = engine(stepper, y, 1, t_total=30.0, t_align=1.0, qr_every=100, rng=np.random.default_rng(0))
    assert abs(res.exponents[0]) < max(3 * res.stderr[0], 0.05), (res.exponents, res.stderr)
    assert res.exponents[0] < 0.1
