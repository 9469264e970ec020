"""Benchmark: what each elastomer effect costs (switching it off removes its work).

For the kymchaos parameters at n = 256 (order 4), the wall time of IMEX
steps with 16 tangent vectors and of state-only steps, with all effects on
and with each effect off in turn; and, since an effect that acts cell by
cell (saturation, mesh feedback) saves less than the scatter of a whole
step, the same for the part of the step each effect lives in: the explicit
evaluation (F_E, J_E V and tr J at one state), the stage solve (state and
tangent vectors, one factorisation) and the pointwise stress (sigma0 and its
partial derivatives), each called repeatedly at one fixed state.

The variants are timed interleaved: every round times each of them once
(``steps`` steps, in an order rotated from round to round) and divides by
the all-on time of the same round, so a slow spell of the shared machine
falls on every variant alike instead of on whichever was measured during
it. Reported: the median over rounds of the time per step and of that
ratio, a 95 % bootstrap interval of that median, and the ratio's quartiles
and extremes over the rounds.

    .venv/bin/python benchmarks/bench_effects.py [--rounds 41] [--no-parts] [--json FILE]
"""

import argparse
import json
import statistics
import time

import numpy as np

from solvers.schemes.imex import GAMMA
from solvers.jit import compile_closure
from solvers.schemes import make_stepper
from stchaos.models.scenes import load_scene
from stchaos.models.systems.elastomer import EFFECTS


#: steps timed from the start state at a time: viscosity off is ill-posed (grid-scale modes grow by
#: about 1.3 per step at h = 1e-4 and reach 1e5 by step 60), so every variant is restarted before that
CHUNK = 20


def prepared_step(overrides, k):
    """A function timing IMEX steps from one fixed start (compiled or loaded first), CHUNK steps at
    a time from that start, each chunk checked to end finite (no variant is timed on inf or NaN)."""
    scene = load_scene("kymchaos", overrides)
    # a small step (the cost of a step does not depend on its size, except through the stage
    # matrices' corner columns: they decay faster for a smaller step)
    stepper = make_stepper("imex", scene.system.kernels, 1e-4)
    rng = np.random.default_rng(0)
    y = scene.system.initial_state(rng)
    V = np.ascontiguousarray(np.linalg.qr(rng.standard_normal((y.size, k)))[0]) if k else np.zeros((y.size, 0))
    stepper.run(y.copy(), V.copy(), 1, 1, qr=False)  # compile / load

    def run(steps):
        total = 0.0
        for _ in range(max(1, steps // CHUNK)):
            yy, VV = y.copy(), V.copy()
            t0 = time.perf_counter()
            stepper.run(yy, VV, 1, CHUNK, qr=False)
            total += time.perf_counter() - t0
            if not (np.all(np.isfinite(yy)) and np.all(np.isfinite(VV))):
                raise RuntimeError(f"{overrides or 'all on'}: the state left the finite numbers within {CHUNK} steps")
        return total / (max(1, steps // CHUNK) * CHUNK)

    return run


def median_interval(values, resamples=2000, seed=0):
    """A 95 % bootstrap interval of the median (percentiles of the medians of resamples)."""
    values = np.asarray(values)
    rng = np.random.default_rng(seed)
    medians = np.median(rng.choice(values, size=(resamples, values.size)), axis=1)
    return [float(q) for q in np.percentile(medians, [2.5, 97.5])]


def interleaved(runs, steps, rounds):
    """Median time per call of each of ``runs`` (name -> run(steps) -> seconds per step) and of
    its ratio to the first one, timed in rounds that visit every run once in a rotated order."""
    names = list(runs)
    times = {name: [] for name in names}
    ratios = {name: [] for name in names}
    for r in range(rounds):
        order = names[r % len(names):] + names[:r % len(names)]
        this = {name: runs[name](steps) for name in order}
        for name in names:
            times[name].append(this[name])
            ratios[name].append(this[name] / this[names[0]])
    return {
        name: {
            "s_per_step": statistics.median(times[name]),
            "ratio": statistics.median(ratios[name]),
            "ratio_ci95": median_interval(ratios[name]),
            "ratio_quartiles": statistics.quantiles(ratios[name], n=4)[::2],
            "ratio_min": min(ratios[name]),
            "ratio_max": max(ratios[name]),
        }
        for name in names
    }


def variants():
    """(name, scene overrides): all effects on, then each effect off in turn."""
    return [("all on", {})] + [(f"{effect} off", {effect: False}) for effect in EFFECTS]


def part_timers(overrides, k):
    """Timers of parts of an IMEX step, each called at one fixed state (nothing evolves): the
    explicit evaluation (F_E, J_E V and tr J: viscosity, saturation, mesh feedback, advection), the
    stage solve of the state and the k vectors (diffusion, turnover, strain unbinding) and, for
    k = 0, the pointwise stress sigma0 and its partial derivatives (saturation, mesh feedback; ten
    calls per timed call)."""
    scene = load_scene("kymchaos", overrides)
    kernels = scene.system.kernels
    fused_explicit = kernels.fused_explicit
    fused_solve = kernels.fused_stage_solve
    state_solve = kernels.implicit_solve

    def explicit_loop(y, p, V, reps):
        out, Vout = np.empty(y.size), np.empty(V.shape)
        total = 0.0
        for _ in range(reps):
            total += fused_explicit(y, p, out, V, Vout, True)
        return total

    def solve_loop(y, p, hg, V, reps):
        out, Vout, mask = np.empty(y.size), np.empty(V.shape), np.zeros(0)
        for _ in range(reps):
            if V.shape[1] > 0:
                fused_solve(y, p, hg, out, V, Vout, mask)
            else:
                state_solve(y, p, hg, out)
        return out[0]

    stress = captured(captured(fused_explicit, "state_part"), "stress0_partials")

    def stress_loop(y, p, reps):
        n = y.size // 2
        s0, de, dr = np.empty(n), np.empty(n), np.empty(n)
        for _ in range(reps):
            stress(y[:n], y[n:], p, s0, de, dr)
        return s0[0]

    explicit_loop, solve_loop = compile_closure(explicit_loop), compile_closure(solve_loop)
    stress_loop = compile_closure(stress_loop)
    rng = np.random.default_rng(0)
    y = scene.system.initial_state(rng)
    V = np.ascontiguousarray(np.linalg.qr(rng.standard_normal((y.size, k)))[0]) if k else np.zeros((y.size, 0))
    p, hg = kernels.params, GAMMA * 1e-4
    explicit_loop(y, p, V, 1)
    solve_loop(y, p, hg, V, 1)
    stress_loop(y, p, 1)

    def timed(call):
        def run(reps):
            t0 = time.perf_counter()
            call(reps)
            return (time.perf_counter() - t0) / reps
        return run

    timers = {"explicit evaluation": timed(lambda reps: explicit_loop(y, p, V, reps)),
              "stage solve": timed(lambda reps: solve_loop(y, p, hg, V, reps))}
    if k == 0:  # the stress does not see the tangent vectors
        timers["pointwise stress"] = timed(lambda reps: stress_loop(y, p, 10 * reps))
    return timers


def captured(fn, name):
    """The function ``fn`` (a kernel closure) calls as ``name``."""
    return fn.__closure__[fn.__code__.co_freevars.index(name)].cell_contents


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=41, help="interleaved rounds (default 41)")
    parser.add_argument("--no-parts", action="store_true",
                        help="time whole steps only, not also the explicit evaluation and the stage solve")
    parser.add_argument("--json", help="also write the report to this file")
    args = parser.parse_args()
    if args.rounds < 2:
        parser.error("--rounds must be at least 2 (the quartiles and the interval need two rounds)")
    report = {}
    for k, steps in ((0, 2000), (16, 600)):  # about 0.1 s per timing
        runs = {name: prepared_step(overrides, k) for name, overrides in variants()}
        report[f"step, tangent vectors = {k}"] = interleaved(runs, steps, args.rounds)
    if not args.no_parts:
        for k, calls in ((0, 2000), (16, 1000)):
            timers = {name: part_timers(overrides, k) for name, overrides in variants()}
            for part in timers["all on"]:
                runs = {name: parts[part] for name, parts in timers.items()}
                report[f"{part}, tangent vectors = {k}"] = interleaved(runs, calls, args.rounds)
    text = json.dumps(report, indent=1)
    print(text)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()
