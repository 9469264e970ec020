"""The scheme contract of solvers.schemes.base: what the registry derives from the schemes'
declared needs, the base's end of interval shared by every scheme, exact resume, and the
small shared pieces (Kernels.n_fields, IntegrationError.partial, one batch-means implementation)."""

import pickle

import numpy as np
import pytest

from analysis.correlated import batch_means
from analysis.validation import DataError, batch_stderr
from solvers import lyapunov
from solvers.errors import IntegrationError
from solvers.lyapunov import EngineState, lyapunov_spectrum
from solvers.schemes import PREFERENCE, SCHEMES, available_schemes, make_stepper
from solvers.schemes.base import finish_interval_compiled
from solvers.system import Kernels
from stchaos.models.systems import SYSTEMS, get_system

SMALL = {"lorenz96": {"n": 10}, "ks": {"n": 32}, "elastomer": {"n": 16}}

# (system, overrides, scheme, dt): one case per scheme
ONE_PER_SCHEME = [
    ("lorenz63", {}, "rk4", 0.01),
    ("henon", {}, "map", 1.0),
    ("ks", {"n": 32}, "etdrk4", 0.25),
    ("elastomer", {"n": 16}, "imex", 1e-2),
]


def test_available_schemes_of_the_builtin_systems():
    expected = {"henon": ("map",), "ks": ("etdrk4", "rk4"), "elastomer": ("imex", "rk4")}
    for name in SYSTEMS:
        kern = get_system(name, SMALL.get(name, {})).kernels
        assert available_schemes(kern) == expected.get(name, ("rk4",)), name
        for scheme in SCHEMES:
            assert SCHEMES[scheme].supports(kern) == (scheme in expected.get(name, ("rk4",)))
    assert set(PREFERENCE) == set(SCHEMES)


def test_a_scheme_without_its_kernels_says_what_it_needs():
    kern = get_system("lorenz63").kernels
    with pytest.raises(ValueError, match="implicit-explicit split.*implicit_solve"):
        make_stepper("imex", kern, 0.01)
    with pytest.raises(ValueError, match="semilinear.*nonlinear"):
        make_stepper("etdrk4", kern, 0.01)


@pytest.mark.parametrize("name,over,scheme,dt", ONE_PER_SCHEME, ids=[c[2] for c in ONE_PER_SCHEME])
def test_end_of_interval_is_the_bases_for_every_scheme(name, over, scheme, dt, rng):
    """One QR path: an interval with QR equals the interval without it followed by the base's
    finish step, for every scheme (ETDRK4's Python loop included)."""
    system = get_system(name, over)
    kern = system.kernels
    stepper = make_stepper(scheme, kern, dt)
    y0 = system.initial_state(rng)
    stepper.advance(y0, 10)
    k = min(3, kern.tangent_dim)
    V0 = np.ascontiguousarray(rng.standard_normal((y0.size, k)))
    y, V = y0.copy(), V0.copy()
    completed, log_r, div = stepper.run(y, V, 1, 4, qr=True)
    y2, V2 = y0.copy(), V0.copy()
    assert stepper.run(y2, V2, 1, 4, qr=False)[0] == completed == 1
    log_r2 = np.zeros((1, k))
    mean_free = np.asarray(kern.mean_free_fields, dtype=np.int64)
    assert finish_interval_compiled(y2, V2, True, kern.n_fields, mean_free, np.zeros(0), log_r2, 0)
    np.testing.assert_array_equal(y, y2)
    np.testing.assert_allclose(V, V2, rtol=0, atol=1e-13)
    np.testing.assert_allclose(log_r, log_r2, rtol=0, atol=1e-13)
    np.testing.assert_allclose(V.T @ V, np.eye(k), atol=1e-13)
    for f in kern.mean_free_fields:  # mean-free tangent vectors (KS)
        n = kern.dim // kern.n_fields
        assert np.abs(V[f * n:(f + 1) * n].sum(axis=0)).max() < 1e-13


@pytest.mark.parametrize("name,over,scheme,dt", [ONE_PER_SCHEME[0], ONE_PER_SCHEME[2]], ids=["rk4", "etdrk4"])
def test_resume_from_a_checkpoint_is_exact(name, over, scheme, dt):
    system = get_system(name, over)
    stepper = make_stepper(scheme, system.kernels, dt)
    y0 = system.initial_state(np.random.default_rng(3))
    kw = dict(t_total=200 * dt, t_transient=20 * dt, t_align=20 * dt, qr_every=2)
    saved = []

    def keep(st):
        saved.append(EngineState(st.phase, st.done, st.state.copy(), st.tangent.copy(), st.log_r.copy(), st.div.copy()))

    full = lyapunov_spectrum(stepper, y0, 2, rng=np.random.default_rng(4), checkpoint=keep, **kw)
    mids = [[s for s in saved if s.phase == phase and s.done > 0] for phase in ("transient", "align", "average")]
    for mid in (m[len(m) // 2] for m in mids):
        again = lyapunov_spectrum(stepper, y0, 2, rng=np.random.default_rng(4), resume=mid, **kw)
        np.testing.assert_array_equal(again.exponents, full.exponents)
        np.testing.assert_array_equal(again.state, full.state)


def _kernels(**kw):
    sys = get_system("lorenz63").kernels
    base = dict(kind="flow", dim=6, rhs=sys.rhs, tangent=sys.tangent, divergence=sys.divergence, params=np.zeros(1))
    return Kernels(**{**base, **kw})


def test_kernels_n_fields_is_explicit_and_checked():
    assert _kernels().n_fields == 1 and _kernels(n_fields=2).n_fields == 2
    assert get_system("elastomer", {"n": 16}).kernels.n_fields == 2
    assert get_system("ks", {"n": 32}).kernels.n_fields == 1
    with pytest.raises(ValueError, match="dividing"):
        _kernels(n_fields=4)
    with pytest.raises(ValueError, match="dividing"):
        _kernels(n_fields=0)
    with pytest.raises(ValueError, match="mean_free_fields"):
        _kernels(n_fields=2, mean_free_fields=(2,))
    with pytest.raises(ValueError, match="linear_symbol"):
        _kernels(n_fields=2, linear_symbol=np.zeros((1, 2)))
    assert _kernels(n_fields=2, linear_symbol=np.zeros((2, 2))).n_fields == 2


def test_integration_error_carries_its_partial_result():
    err = IntegrationError("blew up", 1.5, 7, partial={"some": "result"})
    assert (err.time, err.completed, err.partial, str(err)) == (1.5, 7, {"some": "result"}, "blew up")
    assert IntegrationError("x", 0.0, 0).partial is None
    back = pickle.loads(pickle.dumps(err))
    assert (back.time, back.completed, back.partial, str(back)) == (1.5, 7, {"some": "result"}, "blew up")


def test_one_batch_means_implementation(rng):
    x = rng.standard_normal((1003, 3)).cumsum(axis=0)  # correlated
    err, method = batch_means(x, 20)
    assert method == "batch means (20 batches of 50 intervals)"
    means = x[:1000].reshape(20, 50, 3).mean(axis=1)
    np.testing.assert_array_equal(err, means.std(axis=0, ddof=1) / np.sqrt(20))
    assert lyapunov.batch_means is batch_means
    np.testing.assert_array_equal(batch_stderr(x, 20), err)
    assert batch_stderr(x[:, 0], 20).shape == () and batch_stderr(x[:, 0], 20) == err[0]
    with pytest.raises(DataError):
        batch_stderr(x[:1], 20)
    with pytest.raises(ValueError):
        batch_means(x[:1], 20)
