"""The QR engine against exact exponents and published reference values.

Reference values: docs/references.md (Sprott's tables for Lorenz-63, Rössler
and Hénon; Cvitanović, Davidchack & Siminos 2010 for Kuramoto–Sivashinsky at
L = 22; Karimi & Paul 2010 for Lorenz-96).
"""

import math

import numpy as np
import pytest

from solvers.jit import kernel
from solvers.lyapunov import batch_means, lyapunov_spectrum
from solvers.schemes import IntegrationError, make_stepper
from solvers.system import Kernels
import stchaos.run.spectrum as api

# --- a linear flow y' = A y with A upper triangular: exponents are diag(A) exactly
A = np.array([[0.5, 1.0, 0.3], [0.0, -0.2, 2.0], [0.0, 0.0, -1.5]])


@kernel
def _lin_rhs(y, p, out):
    for i in range(3):
        s = 0.0
        for j in range(3):
            s += p[3 * i + j] * y[j]
        out[i] = s


@kernel
def _lin_tangent(y, p, V, out):
    for c in range(V.shape[1]):
        for i in range(3):
            s = 0.0
            for j in range(3):
                s += p[3 * i + j] * V[j, c]
            out[i, c] = s


@kernel
def _lin_div(y, p):
    return p[0] + p[4] + p[8]


def test_linear_flow_exponents_recovered_to_1e8(rng):
    kern = Kernels("flow", 3, _lin_rhs, _lin_tangent, _lin_div, A.ravel())
    res = lyapunov_spectrum(make_stepper("rk4", kern, 0.005), np.ones(3), 3,
                            t_total=20.0, t_align=60.0, qr_every=20, rng=rng)
    np.testing.assert_allclose(res.exponents, [0.5, -0.2, -1.5], atol=1e-8)
    assert abs(res.mean_divergence - np.trace(A)) < 1e-12


def test_lorenz63_reference_exponents_and_sum():
    # Sprott: 0.9056, 0, -14.5723; sum = -(sigma + 1 + beta) exactly
    res = api.lyapunov_spectrum("lorenz63", t_total=2e4, dt=0.005, seed=3)
    np.testing.assert_allclose(res.exponents, [0.9056, 0.0, -14.5723], atol=0.01)
    assert abs(res.exponents.sum() + (10 + 1 + 8 / 3)) < 1e-4
    assert res.n_positive == 1
    assert abs(res.kaplan_yorke_dimension - 2.06215) < 0.002


def test_rossler_reference_exponents():
    # Sprott: 0.0714, 0, -5.3943
    res = api.lyapunov_spectrum("rossler", t_total=2e4, seed=1)
    np.testing.assert_allclose(res.exponents, [0.0714, 0.0, -5.3943], atol=0.01)
    sc = res.sum_check
    assert abs(sc["exponent_sum"] - sc["mean_divergence"]) < 1e-3


def test_henon_sum_is_log_b_and_largest_exponent():
    # Sprott: 0.41922, -1.62319; sum = ln b exactly
    res = api.lyapunov_spectrum("henon", t_total=1e6, seed=2)
    assert abs(res.exponents.sum() - math.log(0.3)) < 1e-10
    assert abs(res.exponents[0] - 0.4192) < 0.005
    assert res.is_map and res.to_dict()["units"] == "per iteration"


def test_lorenz96_sum_is_minus_n_and_leading_exponent():
    # Karimi & Paul 2010 / Lorenz & Emanuel 1998: lambda_1 about 1.7 for n = 40, F = 8
    res = api.lyapunov_spectrum("lorenz96", t_total=200.0, seed=4)
    assert res.exponents.size == 40
    assert abs(res.exponents.sum() + 40) < 1e-3
    assert abs(res.exponents[0] - 1.7) < 0.15


@pytest.mark.slow
def test_ks_l22_leading_and_zero_exponents():
    # Cvitanovic et al. 2010: 0.048, 0, 0, -0.003, -0.189 (mean mode excluded: 2 zeros)
    res = api.lyapunov_spectrum("ks", exponents=6, t_total=2e4, seed=5)
    lam = res.exponents
    assert abs(lam[0] - 0.048) < 0.005
    assert abs(lam[1]) < 0.003 and abs(lam[2]) < 0.003
    assert abs(lam[4] + 0.189) < 0.02
    assert res.numerics["tangent_dim"] == 127  # n - 1: the mean mode is projected out


def test_tol_stops_early_and_reports_it():
    res = api.lyapunov_spectrum("lorenz63", t_total=1e4, tol=0.05, seed=0)
    assert res.lyapunov.stop_reason == "tol"
    assert res.lyapunov.t_averaged < 1e4
    assert np.all(res.stderr <= 0.05)


def test_same_seed_same_result_and_other_seed_differs():
    a = api.lyapunov_spectrum("lorenz63", t_total=50.0, seed=7)
    b = api.lyapunov_spectrum("lorenz63", t_total=50.0, seed=7)
    c = api.lyapunov_spectrum("lorenz63", t_total=50.0, seed=8)
    np.testing.assert_array_equal(a.exponents, b.exponents)
    assert not np.array_equal(a.exponents, c.exponents)


def test_local_exponents_average_to_the_exponents():
    res = api.lyapunov_spectrum("lorenz63", t_total=100.0, seed=0)
    np.testing.assert_allclose(res.lyapunov.local_exponents.mean(axis=0), res.exponents, rtol=1e-12)


def test_batch_means_of_independent_samples(rng):
    x = rng.standard_normal((20000, 2))
    err, method = batch_means(x, 20)
    np.testing.assert_allclose(err, 1 / math.sqrt(20000), rtol=0.4)
    assert "batch means" in method


@kernel
def _blowup_rhs(y, p, out):
    out[0] = y[0] * y[0]  # y = 1 / (2 - t) from y(0) = 1/2: infinite at t = 2


@kernel
def _blowup_tangent(y, p, V, out):
    for c in range(V.shape[1]):
        out[0, c] = 2.0 * y[0] * V[0, c]


@kernel
def _blowup_div(y, p):
    return 2.0 * y[0]


def test_blow_up_raises_with_time_and_keeps_partial_result(rng):
    kern = Kernels("flow", 1, _blowup_rhs, _blowup_tangent, _blowup_div, np.zeros(1))
    with pytest.raises(IntegrationError) as info:
        lyapunov_spectrum(make_stepper("rk4", kern, 0.01), np.array([0.5]), 1,
                          t_total=10.0, qr_every=10, rng=rng)
    err = info.value
    assert "non-finite" in str(err)
    assert 1.5 < err.time <= 2.1
    assert err.partial is not None and err.partial.n_intervals >= 15
    assert np.all(np.isfinite(err.partial.exponents)) and err.partial.stop_reason == "failed"


def test_api_blow_up_names_a_step_that_would_work():
    with pytest.raises(IntegrationError, match=r"smaller step would do, e\.g\. dt=0\.05"):
        api.lyapunov_spectrum("lorenz63", dt=0.2, t_total=100.0)


@pytest.mark.parametrize("kwargs,match", [
    ({"exponents": 4}, "tangent dimension"),
    ({"exponents": 0}, "tangent dimension"),
    ({"dt": -0.01}, "dt"),
    ({"t_total": 0}, "t-total"),
    ({"t_total": 0.2}, "QR intervals"),
    ({"qr_every": 0}, "qr-every"),
    ({"scheme": "etdrk4"}, "scheme"),
    ({"tol": -1}, "tol"),
])
def test_bad_numerics_raise_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        api.lyapunov_spectrum("lorenz63", **kwargs)


def test_bad_system_and_parameter():
    with pytest.raises(ValueError, match="neither a scene"):
        api.lyapunov_spectrum("lorenz64")
    with pytest.raises(ValueError, match="unknown parameter"):
        api.lyapunov_spectrum("lorenz63", {"gamma": 1})
    with pytest.raises(ValueError, match="must be a number"):
        api.lyapunov_spectrum("lorenz63", {"rho": "abc"})
    with pytest.raises(ValueError, match="integer"):
        api.lyapunov_spectrum("lorenz96", {"n": 4.5})
