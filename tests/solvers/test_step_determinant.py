"""The discrete identity: a full spectrum's sum is the time average of log|det| of the steps' Jacobians."""

import dataclasses
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from solvers.schemes import make_stepper
from solvers.schemes.tableaux import DELTA, GAMMA
from solvers.step_determinant import imex_step_reference, mean_step_log_det, step_log_det, tangent_basis, uncompiled
from stchaos.models.systems import get_system
from stchaos.models.systems.elastomer import EFFECTS


def _same_trajectory(system, scheme, dt, n_intervals, m, transient):
    stepper = make_stepper(scheme, system.kernels, dt)
    y = system.initial_state(np.random.default_rng(1))
    assert stepper.advance(y, transient) == transient
    y0 = y.copy()
    V = np.ascontiguousarray(tangent_basis(stepper).copy())
    done, log_r, div = stepper.run(y, V, n_intervals, m, qr=True)
    assert done == n_intervals
    T = n_intervals * m * stepper.dt
    det = mean_step_log_det(stepper, y0, n_intervals * m)
    return log_r.sum() / T, div.sum() / T, det, y


@pytest.mark.parametrize("name, params, scheme, dt, m, transient", [
    ("lorenz63", {}, "rk4", 0.01, 10, 2000),
    # QR every step: the stiff modes contract by up to e^-5.5 per step, and over longer intervals the QR (and
    # any dense determinant) would lose them below round-off
    ("ks", {"n": 16}, "etdrk4", 0.25, 1, 400),
])
def test_full_spectrum_sum_is_the_mean_step_log_det(name, params, scheme, dt, m, transient):
    system = get_system(name, params)
    total, divergence, det, y_end = _same_trajectory(system, scheme, dt, 400 // m, m, transient)
    # the same product of step Jacobians, factorised two ways: only round-off separates them
    assert det.mean == pytest.approx(total, rel=1e-10, abs=1e-12)
    np.testing.assert_allclose(det.state, y_end, rtol=1e-12, atol=1e-12)
    assert math.isfinite(det.stderr) and det.stderr > 0
    # the continuous divergence is the dt -> 0 limit: close for the resolved Lorenz-63, but not equal
    if name == "lorenz63":
        assert abs(det.mean - divergence) / abs(divergence) < 1e-3
        assert abs(det.mean - divergence) > 1e-9


def test_map_step_log_det_is_log_det_of_the_map():
    """Hénon: det J = -b everywhere, so log|det M| = log 0.3 exactly (to round-off) at every state."""
    system = get_system("henon")
    stepper = make_stepper("map", system.kernels, 1.0)
    det = mean_step_log_det(stepper, system.initial_state(np.random.default_rng(0)), 50)
    assert det.mean == pytest.approx(math.log(0.3), rel=1e-12)


def test_uncompiled_runs_the_same_step():
    system = get_system("lorenz63")
    stepper = make_stepper("rk4", system.kernels, 0.01)
    y = system.initial_state(np.random.default_rng(0))
    a, ya = step_log_det(stepper, y)
    b, yb = step_log_det(uncompiled(stepper), y)
    assert a == pytest.approx(b, rel=1e-12)
    np.testing.assert_allclose(ya, yb, rtol=1e-13)


def test_mean_step_log_det_needs_a_step():
    stepper = make_stepper("map", get_system("henon").kernels, 1.0)
    with pytest.raises(ValueError, match="n_steps"):
        mean_step_log_det(stepper, np.zeros(2), 0)


# --- the elastomer's IMEX step, against a dense reference written apart from its kernels ----------------------------
# The study over all 2^7 effect combinations (two grids) is benchmarks/bench_sum_check.py --identity (docs/numerics.md);
# here a representative few of the same checks, run as plain Python (nothing compiled, about 1 s each).

def _bench_sum_check():
    """benchmarks/bench_sum_check.py as a module (the checks of its --identity study, on a few combinations)."""
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_sum_check.py"
    spec = importlib.util.spec_from_file_location("bench_sum_check", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def bench():
    return _bench_sum_check()


ALL_OFF = dict.fromkeys(EFFECTS, False)


@pytest.mark.parametrize("effects, order, bc", [
    ({}, 2, "periodic"),                                                   # every effect
    ({}, 4, "no-flux"),                                                    # kymchaos's grid: mirrored stencils
    (ALL_OFF, 2, "periodic"),                                              # elasticity alone: no implicit part
    ({"viscosity": False, "diffusion": False}, 2, "periodic"),             # no Helmholtz, diagonal stage matrix
    ({"turnover": False}, 2, "periodic"),                                  # implicit part diffusion alone
    ({"strain_unbinding": False, "saturation": False, "mesh_feedback": False}, 4, "periodic"),
], ids=["all", "all-order4-noflux", "none", "no-viscosity-no-diffusion", "no-turnover", "plain-stress-rest-rate"])
def test_elastomer_imex_sum_is_the_mean_log_det_of_the_reference_step(bench, effects, order, bc):
    r = bench.elastomer_identity(effects, order=order, bc=bc, steps=30)
    tol = bench.IDENTITY_TOLERANCE  # a million ulps; measured below 1e-12 on all 256 cases of the benchmark
    # the sum of the 32 exponents (QR every step) is the mean log|det| of the stepper's own step Jacobian ...
    assert r["rel_SL"] <= tol, r
    # ... and that of the dense reference step (the scheme's stages on the model's NumPy references): the tangent
    # is the exact linearisation of the step, and both integrate the same trajectory
    assert r["rel_LR"] <= tol, r
    assert r["traj"] <= 1e-12, r
    # the continuous divergence differs by the scheme's truncation (second order in dt), not by round-off
    assert 1e-9 < abs(r["S"] - r["D"]) / abs(r["D"]) < 1e-3, r


def test_a_tangent_off_by_one_part_in_a_million_breaks_the_reference_identity(bench):
    """J_I V scaled by 1 + 1e-6: the stepper's sum still equals its own mean log|det| (S = L, the same wrong M),
    but not the reference step's (L != R): the reference is what sees a tangent that is not the step's derivative."""

    def tamper(kernels):
        implicit_tangent = kernels.implicit_tangent

        def wrong(y, p, V, out):
            implicit_tangent(y, p, V, out)
            out *= 1.0 + 1e-6

        return dataclasses.replace(kernels, implicit_tangent=wrong)

    r = bench.elastomer_identity({}, steps=20, tamper=tamper)
    assert r["rel_SL"] <= bench.IDENTITY_TOLERANCE
    assert r["rel_LR"] > 100 * bench.IDENTITY_TOLERANCE, r
    assert r["traj"] <= 1e-12  # the state is untouched: only the tangent is wrong


def test_imex_reference_step_is_the_scheme_on_a_linear_stiff_mode():
    """y' = a y + b y (a explicit, b implicit): one ARS(2,2,2) step multiplies by the pair's stability function,
    1 + z_E + z_I + ... ; here against the stages worked by hand: Y2 = (1 + g z_E) / (1 - g z_I) y and
    y' = (1 + d z_E + (1 - d) z_E Y2 + (1 - g) z_I Y2) / (1 - g z_I) (Ascher, Ruuth and Spiteri 1997, Sect. 2.6)."""
    a, b, h = 0.7, -40.0, 0.05
    g, d = GAMMA, DELTA
    zE, zI = a * h, b * h
    y2 = (1 + g * zE) / (1 - g * zI)
    expected = (1 + d * zE + (1 - d) * zE * y2 + (1 - g) * zI * y2) / (1 - g * zI)
    y1, M = imex_step_reference(np.array([2.0]), h, lambda y: a * y, lambda y: b * y,
                                lambda y: np.array([[a]]), lambda y: np.array([[b]]))
    assert y1[0] == pytest.approx(2.0 * expected, rel=1e-14)
    assert M[0, 0] == pytest.approx(expected, rel=1e-14)
