"""Observed order of every time-stepping scheme, for the state and for the tangent.

Quantity: the state y(t) and the tangent block V(t) = Dphi_t(y0) V0 (no QR) at a fixed time t,
each by its relative 2-norm error against the same scheme at a step 16 times finer than the
finest one. The observed order log2(e(h) / e(h/2)) at the two finest steps must be within 0.3 of
the nominal order. The map (iteration) is exact and has no step to refine.
"""

import numpy as np
import pytest

from solvers.schemes import SCHEMES, make_stepper
from stchaos.models.systems import get_system

# (system, overrides, scheme, nominal order, time, steps (coarse to fine), warm-up (dt, steps))
CASES = [
    ("lorenz63", {}, "rk4", 4, 0.5, (0.01, 0.005, 0.0025), (0.01, 100)),
    ("ks", {"n": 32}, "etdrk4", 4, 4.0, (0.05, 0.025, 0.0125), (0.25, 40)),
    ("elastomer", {"n": 16}, "imex", 2, 0.5, (0.02, 0.01, 0.005), (0.01, 50)),
]


def _final(stepper, t, y0, V0):
    y, V = y0.copy(), V0.copy()
    completed, _, _ = stepper.run(y, V, 1, int(round(t / stepper.dt)), qr=False)
    assert completed == 1
    return y, V


def test_every_scheme_with_a_step_has_a_convergence_case():
    assert {c[2] for c in CASES} == set(SCHEMES) - {"map"}


@pytest.mark.parametrize("name,over,scheme,order,t,dts,warm", CASES, ids=[c[2] for c in CASES])
def test_observed_order_of_state_and_tangent(name, over, scheme, order, t, dts, warm):
    rng = np.random.default_rng(1)
    system = get_system(name, over)
    y0 = system.initial_state(rng)
    assert make_stepper(scheme, system.kernels, warm[0]).advance(y0, warm[1]) == warm[1]  # onto the attractor
    V0 = system.kernels.project_tangent(np.ascontiguousarray(rng.standard_normal((y0.size, 2))))
    y_ref, V_ref = _final(make_stepper(scheme, system.kernels, dts[-1] / 16), t, y0, V0)
    errors = []
    for dt in dts:
        y, V = _final(make_stepper(scheme, system.kernels, dt), t, y0, V0)
        errors.append((np.linalg.norm(y - y_ref) / np.linalg.norm(y_ref),
                       np.linalg.norm(V - V_ref) / np.linalg.norm(V_ref)))
    errors = np.array(errors)
    observed = np.log2(errors[:-1] / errors[1:])  # rows: successive halvings; columns: state, tangent
    assert np.all(np.abs(observed[-1] - order) <= 0.3), (scheme, errors, observed)
    assert np.all(observed > order - 1), (scheme, errors, observed)  # the coarser halving is converging too
