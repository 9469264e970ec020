"""Hard cases stay numerically stable. Each test says what it checks and why it is hard."""

import math

import h5py
import numpy as np
import pytest

from solvers.jit import kernel
from solvers.lyapunov import lyapunov_spectrum
from solvers.schemes import IntegrationError, make_stepper
from solvers.system import Kernels
import stchaos.run.spectrum as api
from stchaos.run.simulate import simulate
from stchaos.models.systems import get_system


def test_lorenz63_long_run_no_overflow_and_stable_exponents():
    """T = 1e5 (1e7 steps): the contracting direction shrinks by e^-14.6 per unit time, so without
    re-orthonormalisation it would underflow within a few dozen units; the exponents of the first and
    second halves must agree within their error bars (Sprott: 0.9056, 0, -14.5723)."""
    res = api.lyapunov_spectrum("lorenz63", t_total=1e5, seed=11)
    local = res.lyapunov.local_exponents
    assert np.all(np.isfinite(local))
    half = local.shape[0] // 2
    a, b = local[:half].mean(axis=0), local[half:].mean(axis=0)
    # each half has sqrt(2) times the error of the whole, their difference 2 times: allow 4 sigma
    assert np.all(np.abs(a - b) < 8 * res.stderr)
    np.testing.assert_allclose(res.exponents, [0.9056, 0.0, -14.5723], atol=0.01)


# two identical, uncoupled Lorenz-63 copies: a degenerate spectrum (every exponent twice)
@kernel
def _twin_rhs(y, p, out):
    for c in range(2):
        o = 3 * c
        out[o] = 10.0 * (y[o + 1] - y[o])
        out[o + 1] = y[o] * (28.0 - y[o + 2]) - y[o + 1]
        out[o + 2] = y[o] * y[o + 1] - 8.0 / 3.0 * y[o + 2]


@kernel
def _twin_tangent(y, p, V, out):
    for c in range(2):
        o = 3 * c
        for j in range(V.shape[1]):
            a, b, d = V[o, j], V[o + 1, j], V[o + 2, j]
            out[o, j] = 10.0 * (b - a)
            out[o + 1, j] = (28.0 - y[o + 2]) * a - b - y[o] * d
            out[o + 2, j] = y[o + 1] * a + y[o] * b - 8.0 / 3.0 * d


@kernel
def _twin_div(y, p):
    return -2.0 * (10.0 + 1.0 + 8.0 / 3.0)


def test_identical_uncoupled_copies_give_every_exponent_twice(rng):
    """Degenerate exponents: QR must not split a double exponent into two different values."""
    kern = Kernels("flow", 6, _twin_rhs, _twin_tangent, _twin_div, np.zeros(1))
    y0 = np.array([1.0, 1.0, 20.0, -3.0, 2.0, 25.0])  # different points on the same attractor
    res = lyapunov_spectrum(make_stepper("rk4", kern, 0.01), y0, 6, t_total=2e4, t_transient=50.0,
                            t_align=50.0, qr_every=10, rng=rng)
    lam = res.exponents
    np.testing.assert_allclose(lam[[0, 2, 4]], lam[[1, 3, 5]], atol=0.02)
    np.testing.assert_allclose(lam[[0, 2, 4]], [0.9056, 0.0, -14.5723], atol=0.02)


# Arnold's cat map on the torus: exponents exactly +-ln((3 + sqrt 5) / 2)
@kernel
def _cat_step(y, p, out):
    out[0] = (2.0 * y[0] + y[1]) % 1.0
    out[1] = (y[0] + y[1]) % 1.0


@kernel
def _cat_tangent(y, p, V, out):
    for j in range(V.shape[1]):
        out[0, j] = 2.0 * V[0, j] + V[1, j]
        out[1, j] = V[0, j] + V[1, j]


@kernel
def _cat_log_det(y, p):
    return 0.0


def test_cat_map_exponents_exact(rng):
    """A uniformly hyperbolic map: the exponents are known exactly, to round-off."""
    kern = Kernels("map", 2, _cat_step, _cat_tangent, _cat_log_det, np.zeros(1))
    res = lyapunov_spectrum(make_stepper("map", kern, 1.0), np.array([0.1, 0.7]), 2, t_total=1e4,
                            t_align=50, qr_every=5, rng=rng)
    golden = math.log((3 + math.sqrt(5)) / 2)
    np.testing.assert_allclose(res.exponents, [golden, -golden], atol=1e-12)


def test_ks_symmetry_exponents_stay_near_zero():
    """Two exact zeros (time and space translation) converge only as 1/T; they must not drift."""
    res = api.lyapunov_spectrum("ks", {"n": 64}, exponents=4, t_total=4000.0, t_transient=200.0, seed=2)
    zeros = np.sort(np.abs(res.exponents[1:3]))
    assert zeros[1] < 0.006


@pytest.mark.parametrize("scale", [1e-12, 1e6])
def test_tiny_or_huge_tangent_scale_does_not_matter(scale, rng):
    """The exponents do not depend on the size of the initial perturbation (the tangent is linear):
    the engine normalises, so 1e-12 or 1e6 initial vectors give the same numbers to round-off."""
    system = get_system("lorenz63")
    stepper = make_stepper("rk4", system.kernels, 0.01)
    y = system.initial_state(np.random.default_rng(0))
    stepper.advance(y, 5000)
    V0 = np.linalg.qr(np.random.default_rng(1).standard_normal((3, 3)))[0]
    ref_y, ref_V = y.copy(), np.ascontiguousarray(V0)
    big_y, big_V = y.copy(), np.ascontiguousarray(V0 * scale)
    _, lr_ref, _ = stepper.run(ref_y, ref_V, 200, 10)
    _, lr_big, _ = stepper.run(big_y, big_V, 200, 10)
    np.testing.assert_allclose(lr_big[1:], lr_ref[1:], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(lr_big[0] - lr_ref[0], math.log(scale), rtol=1e-9)


@pytest.mark.parametrize("over", [
    {"n": 32},                          # coarse grid: dx ~ 0.94, under-resolved peaks
    {"alpha": 8.0, "n": 64},            # very strong catch bond: k exp(alpha eps) up to ~1e9
    {"zeta1": 40.0, "n": 64},           # near the contractile collapse
    {"alpha": -8.0, "n": 64},           # very strong slip bond: k exp(alpha eps) explodes under compression
    {"n": 512},                         # fine grid: dx ~ 0.06, the diffusion and Helmholtz symbols ~ 3e2
])
def test_elastomer_hard_scenes_integrate_or_stop_clearly(over, tmp_path):
    """Stiff elastomer cases: either the run ends with finite fields, or it stops with an
    IntegrationError naming time and field, and the file keeps finite frames. Never NaN written."""
    out = tmp_path / "hard.h5"
    try:
        sim = simulate("kymchaos", over, t_total=30.0, save_every=1.0, out=out)
        finished = True
    except IntegrationError as err:
        finished = False
        assert "t=" in str(err) and ("eps" in str(err) or "rho" in str(err))
    with h5py.File(out, "r") as f:
        assert np.all(np.isfinite(f["eps"][()])) and np.all(np.isfinite(f["rho"][()]))
        assert f.attrs["status"] == "complete" if finished else f.attrs["status"].startswith("failed")
    if finished:
        assert np.all(np.isfinite(sim.fields()["rho"]))


def test_extreme_parameter_magnitudes_lorenz63():
    """rho = 1e4 (a huge Rayleigh number): the attractor is 1e4 large, the orbit fast; with a step
    small enough for it the spectrum is finite and the sum check still holds to round-off."""
    res = api.lyapunov_spectrum("lorenz63", {"rho": 1e4}, dt=2e-5, t_total=2.0, t_transient=0.5, t_align=0.5,
                                qr_every=50, seed=0)
    assert np.all(np.isfinite(res.exponents))
    assert abs(res.exponents.sum() + (10 + 1 + 8 / 3)) < 1e-3


def test_blow_up_inside_the_implicit_solve_is_reported_not_raised(tmp_path):
    """Without viscosity the strain equation is ill-posed (growth ~ q^2): the run blows up, and the
    failure must come back as a clear IntegrationError, not as an exception from inside LAPACK."""
    with pytest.raises(IntegrationError, match="stopped being finite"):
        simulate("kymchaos", {"n": 64, "viscosity": False}, t_total=50.0, save_every=1.0, out=tmp_path / "v.h5")
