"""Benchmark: how far a correct full spectrum's sum is from the mean divergence, per scheme, system and step.

For each case the state relaxes onto the attractor, then the full tangent
space is propagated with QR every ``qr_time`` over ``T`` (one trajectory)
and three numbers are taken along it:

- ``S``: the sum of the exponents, ``sum log|R_ii| / T``;
- ``D``: the time average of the continuous divergence (``tr J``, maps
  ``log|det J|``), integrated by the scheme's own stage weights: what the
  sum check of every run compares ``S`` with;
- ``L``: the time average of ``log|det M|`` of the steps actually taken
  (:func:`solvers.step_determinant.mean_step_log_det`, the same steps);
- ``S1``: the sum again on the same trajectory with a QR after every step.

``S = L`` in exact arithmetic (the discrete identity), so ``|S - L| / |L|``
measures round-off; where it is not small the QR interval is too long for
the spread of the spectrum (the stiff modes contract below round-off within
one interval, and the run's QR-interval check warns), and ``S1`` shows the
sum that a QR every step recovers; ``|S - D| / |D|`` is the scheme's
truncation of the divergence, deterministic, and what the threshold
:data:`analysis.convergence.SUM_CHECK_RELATIVE` must stay above on correct
runs. Each case runs at the system's default step ``dt`` and at ``dt / 2``.
Two wrong tangents (one coefficient each, on the diagonal, so that the trace
changes) show what the check must catch: Lorenz-63 with ``-(beta + 1)`` for
``-beta`` and the forced Duffing oscillator with ``-2 delta`` for
``-delta``. A wrong off-diagonal coefficient leaves the trace and so the sum
unchanged: only :func:`stchaos.check_tangent` finds it.

The Heun and 3/8-rule schemes are the tableaux of
:mod:`solvers.schemes.tableaux` run through the explicit Runge-Kutta loop
(registered schemes where :data:`solvers.schemes.SCHEMES` has them).

Run (about 3 minutes on 2 cores, most of it compiling):

    PYTHONPATH=. .venv/bin/python benchmarks/bench_sum_check.py

``--quick`` runs the shortest averaging times (a smoke test); the table is
printed as Markdown (docs/numerics.md, "The sum check").

``--identity`` checks the discrete identity for the elastomer's IMEX step
instead, at every combination of its effects (``EFFECTS``: 2^7 = 128), at
``n = 16`` (periodic, order 2) and ``n = 16`` (no-flux, order 4), by
:func:`elastomer_identity`: along one trajectory of ``--steps`` steps of dt
2e-3 from a perturbed homogeneous state (noise 0.3), the full spectrum's sum
``S`` (QR every step), the mean ``log|det|`` of the stepper's own step
Jacobian ``L`` (:func:`solvers.step_determinant.mean_step_log_det`) and of
the dense reference step ``R``
(:func:`solvers.step_determinant.imex_step_reference` on the model's NumPy
references of the explicit and implicit parts, :func:`elastomer_split`),
which shares no code with the kernels. Everything runs as plain Python
(:func:`solvers.step_determinant.uncompiled`, nothing compiled): about 3 s
a combination. ``tests/solvers/test_step_determinant.py`` runs a
representative few of the same checks.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_sum_check.py --identity
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
import time

import numpy as np

from solvers.jit import kernel
from solvers.schemes import SCHEMES, make_stepper, tableaux
from solvers.schemes.rk import ExplicitRK
from solvers.step_determinant import imex_step_reference, mean_step_log_det, tangent_basis, uncompiled
from solvers.system import Kernels
from stchaos.models.checks import ROUND_OFF_TOLERANCE
from stchaos.models.numerics import whole_steps
from stchaos.models.systems import get_system
from stchaos.models.systems.elastomer import EFFECTS
from stchaos.models.targets import resolve_target


class _RK38(ExplicitRK):
    name = "rk38"
    tableau = tableaux.RK38


class _Heun(ExplicitRK):
    name = "heun"
    tableau = tableaux.HEUN2


def _stepper(scheme: str, kernels: Kernels, dt: float):
    if scheme in SCHEMES:
        return make_stepper(scheme, kernels, dt)
    return {"rk38": _RK38, "heun": _Heun}[scheme](kernels, dt)


# --- the wrong tangents (one diagonal coefficient each) ----------------------------------------------------------

@kernel
def lorenz63_wrong_tangent(y, p, V, out):
    sigma, rho, beta = p[0], p[1], p[2]
    for j in range(V.shape[1]):
        a, b, c = V[0, j], V[1, j], V[2, j]
        out[0, j] = sigma * (b - a)
        out[1, j] = (rho - y[2]) * a - b - y[0] * c
        out[2, j] = y[1] * a + y[0] * b - (beta + 1.0) * c   # should be - beta * c


@kernel
def duffing_rhs(y, p, out):
    out[0] = y[1]
    out[1] = y[0] - y[0] ** 3 - p[0] * y[1] + p[1] * np.cos(y[2])
    out[2] = p[2]


@kernel
def duffing_wrong_tangent(y, p, V, out):
    for j in range(V.shape[1]):
        out[0, j] = V[1, j]
        out[1, j] = (1.0 - 3.0 * y[0] ** 2) * V[0, j] - 2.0 * p[0] * V[1, j] - p[1] * np.sin(y[2]) * V[2, j]
        out[2, j] = 0.0   # the 2.0 above should be 1.0


@kernel
def duffing_divergence(y, p):
    return -p[0]


def _wrong_lorenz63(system):
    k = system.kernels
    return Kernels("flow", 3, k.rhs, lorenz63_wrong_tangent, k.divergence, k.params), np.array([1.0, 1.0, 20.0])


def _wrong_duffing(system):
    """Duffing (delta 0.3, gamma 0.5, omega 1.2) on Lorenz-63's numerics (dt 0.01, QR every 0.1)."""
    k = Kernels("flow", 3, duffing_rhs, duffing_wrong_tangent, duffing_divergence, np.array([0.3, 0.5, 1.2]))
    return k, np.array([0.1, 0.0, 0.0])


# --- the cases: (label, target, params, scheme, T at the default dt, kernels override) -------------------------

CASES = [
    ("lorenz63", "lorenz63", {}, "rk4", 200.0, None),
    ("lorenz63", "lorenz63", {}, "rk38", 200.0, None),
    ("lorenz63", "lorenz63", {}, "heun", 200.0, None),
    ("rossler", "rossler", {}, "rk4", 500.0, None),
    ("rossler", "rossler", {}, "heun", 500.0, None),
    ("lorenz96 n=40", "lorenz96", {}, "rk4", 20.0, None),
    ("henon", "henon", {}, "map", 2e4, None),
    ("ks n=32", "ks", {"n": 32}, "etdrk4", 500.0, None),
    ("ks n=64", "ks", {"n": 64}, "etdrk4", 200.0, None),
    ("elastomer segregated n=16", "segregated", {"n": 16}, "imex", 10.0, None),
    ("lorenz63, wrong tangent", "lorenz63", {}, "rk4", 200.0, _wrong_lorenz63),
    ("duffing, wrong tangent", "lorenz63", {}, "rk4", 500.0, _wrong_duffing),
]


def measure(target, params, scheme, t_avg, kernels_override, dt_factor):
    tgt = resolve_target(target, params or None)
    system = tgt.system
    if kernels_override:
        kernels, y = kernels_override(system)
    else:
        kernels, y = system.kernels, system.initial_state(np.random.default_rng(0))
    y = np.ascontiguousarray(y, dtype=np.float64)
    num = system.spec.numerics
    dt = tgt.numerics.get("dt", num.dt) * dt_factor
    qr_time = tgt.numerics.get("qr_time", num.qr_time)
    is_map = kernels.kind == "map"
    if is_map:
        dt = 1.0
    stepper = _stepper(scheme, kernels, dt)
    qr_every, interval = whole_steps(qr_time, dt)
    t_transient = min(tgt.numerics.get("t_transient", num.t_transient), 100.0 if not is_map else 1000.0)
    stepper.advance(y, int(round(t_transient / dt)))
    n_intervals = max(4, int(round(t_avg / interval)))
    y0 = y.copy()
    V = np.ascontiguousarray(tangent_basis(stepper).copy())
    t0 = time.perf_counter()
    done, log_r, div = stepper.run(y, V, n_intervals, qr_every, qr=True)
    if done < n_intervals:
        raise RuntimeError(f"{target} {scheme}: the run became non-finite")
    T = n_intervals * interval
    S = float(log_r.sum() / T)
    D = float(div.sum() / T)
    L = mean_step_log_det(stepper, y0, n_intervals * qr_every).mean
    S1 = float(stepper.run(y0.copy(), np.ascontiguousarray(tangent_basis(stepper).copy()), n_intervals * qr_every, 1,
                           qr=True)[1].sum() / T)
    return dict(dt=dt, T=T, S=S, D=D, L=L, S1=S1, rel_div=abs(S - D) / abs(D), rel_det=abs(S - L) / abs(L),
                rel_det1=abs(S1 - L) / abs(L), wall=time.perf_counter() - t0)


# --- the discrete identity of the elastomer's IMEX step, every effect combination ---------------------------------

#: relative tolerance of S = L and L = R (the same product of step Jacobians, factorised or assembled two ways):
#: a million ulps, the checks' round-off tolerance; measured at n = 16 the differences stay below
#: 1e-12 (docs/numerics.md), while one wrong coefficient of a tangent changes log|det| by far more than 1e-6
IDENTITY_TOLERANCE = ROUND_OFF_TOLERANCE


def elastomer_split(system):
    """The elastomer's explicit and implicit parts and their Jacobians, dense, from the model's NumPy references.

    The implicit part (the scheme's split, stchaos/models/systems/elastomer.py) is diffusion and unbinding in
    the rho rows, ``F_I = D G rho - kappa(eps) rho``; the reference's rho rows without advection are exactly
    that plus the binding ``1 - c eps`` (with turnover), which is explicit. The explicit part is the rest of
    ``rhs_reference``, its Jacobian the rest of ``jacobian_reference``. Returns ``(f_E, f_I, J_E, J_I)``.
    """
    v = system.values
    n = v["n"]
    rho_rows = dict(v, advection=False)
    c = v["c"] if v["turnover"] else 0.0
    ref = system.spec

    def f_implicit(y):
        out = np.zeros(2 * n)
        out[n:] = ref.rhs_reference(y, rho_rows)[n:]
        if v["turnover"]:
            out[n:] -= 1.0 - c * y[:n]
        return out

    def jac_implicit(y):
        J = np.zeros((2 * n, 2 * n))
        J[n:] = ref.jacobian_reference(y, rho_rows)[n:]
        J[n:, :n] += c * np.eye(n)
        return J

    return (lambda y: system.rhs_reference(y) - f_implicit(y), f_implicit,
            lambda y: system.jacobian_reference(y) - jac_implicit(y), jac_implicit)


def elastomer_identity(effects: dict, n: int = 16, order: int = 2, bc: str = "periodic", steps: int = 50,
                       dt: float = 2e-3, noise: float = 0.3, seed: int = 0, tamper=None) -> dict:
    """The discrete identity for the elastomer's IMEX step at one combination of effects (module notes).

    Returns ``S`` (full spectrum's sum, QR every step), ``L`` (mean log|det| of the stepper's step Jacobian),
    ``R`` (of the dense reference step), ``D`` (mean divergence), per unit time, the relative differences
    ``rel_SL = |S - L| / |L|`` and ``rel_LR = |L - R| / |L|``, ``traj`` (largest difference of the stepper's
    and the reference's final state, relative to its largest entry) and the wall time. ``tamper``, if given,
    maps the system's kernels to those the stepper integrates (a deliberately wrong tangent: what R catches).
    """
    t0 = time.perf_counter()
    system = get_system("elastomer", dict(effects, n=n, order=order, bc=bc, noise=noise))
    kernels = system.kernels if tamper is None else tamper(system.kernels)
    stepper = uncompiled(make_stepper("imex", kernels, dt))
    y0 = system.initial_state(np.random.default_rng(seed))
    y = y0.copy()
    V = np.ascontiguousarray(tangent_basis(stepper).copy())
    done, log_r, div = stepper.run(y, V, steps, 1, qr=True)
    if done < steps:
        raise RuntimeError(f"elastomer {effects}: the run became non-finite")
    T = steps * dt
    S, D = float(log_r.sum() / T), float(div.sum() / T)
    L = mean_step_log_det(stepper, y0, steps).mean
    parts = elastomer_split(system)
    yr, total = y0.copy(), 0.0
    for _ in range(steps):
        yr, M = imex_step_reference(yr, dt, *parts)
        total += np.linalg.slogdet(M)[1]
    R = total / T
    return dict(S=S, L=L, R=R, D=D, rel_SL=abs(S - L) / abs(L), rel_LR=abs(L - R) / abs(L),
                traj=float(np.max(np.abs(yr - y)) / np.max(np.abs(y))), wall=time.perf_counter() - t0)


def identity_table(steps: int) -> int:
    """Every effect combination at two grids; prints a Markdown table, returns the number of failures."""
    print("| grid | effects off | S | L | R | D | \\|S−L\\|/\\|L\\| | \\|L−R\\|/\\|L\\| | state | ok |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    failures, worst = 0, {"rel_SL": 0.0, "rel_LR": 0.0, "traj": 0.0}
    for order, bc in ((2, "periodic"), (4, "no-flux")):
        for flags in itertools.product((True, False), repeat=len(EFFECTS)):
            effects = dict(zip(EFFECTS, flags))
            r = elastomer_identity(effects, order=order, bc=bc, steps=steps)
            ok = r["rel_SL"] <= IDENTITY_TOLERANCE and r["rel_LR"] <= IDENTITY_TOLERANCE and r["traj"] <= 1e-12
            failures += not ok
            worst = {k: max(worst[k], r[k]) for k in worst}
            off = ", ".join(e for e, on in effects.items() if not on) or "none"
            print(f"| n 16, {bc}, order {order} | {off} | {r['S']:.10g} | {r['L']:.10g} | {r['R']:.10g} | "
                  f"{r['D']:.6g} | {r['rel_SL']:.1e} | {r['rel_LR']:.1e} | {r['traj']:.1e} | {'yes' if ok else 'NO'} |",
                  flush=True)
            print(f"  ({r['wall']:.1f} s)", file=sys.stderr, flush=True)
    print(f"\nworst: |S-L|/|L| {worst['rel_SL']:.1e}, |L-R|/|L| {worst['rel_LR']:.1e}, state {worst['traj']:.1e}; "
          f"{failures} of {2 * 2 ** len(EFFECTS)} beyond the tolerance {IDENTITY_TOLERANCE:.1e}")
    return failures


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="averaging times / 10 (a smoke test)")
    ap.add_argument("--only", metavar="TEXT", help="only the cases whose label contains TEXT")
    ap.add_argument("--identity", action="store_true",
                    help="the discrete identity of the elastomer's IMEX step at every effect combination")
    ap.add_argument("--steps", type=int, default=50, help="steps of the --identity trajectories (default 50)")
    args = ap.parse_args(argv)
    if args.identity:
        if args.steps < 1:
            ap.error(f"--steps must be at least 1, got {args.steps}")
        return 1 if identity_table(args.steps) else 0
    print("| system | scheme | dt | T | sum S | divergence D | step log det L | \\|S−D\\|/\\|D\\| | \\|S−L\\|/\\|L\\| "
          "| \\|S1−L\\|/\\|L\\| |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for label, target, params, scheme, t_avg, override in CASES:
        if args.only and args.only not in label:
            continue
        for factor in (1.0, 0.5):
            if scheme == "map" and factor != 1.0:
                continue
            r = measure(target, params, scheme, t_avg / (10 if args.quick else 1), override, factor)
            print(f"| {label} | {scheme} | {r['dt']:g} | {r['T']:g} | {r['S']:.6g} | {r['D']:.6g} | {r['L']:.6g} | "
                  f"{r['rel_div']:.2g} | {r['rel_det']:.2g} | {r['rel_det1']:.2g} |", flush=True)
            print(f"  ({r['wall']:.1f} s)", file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
