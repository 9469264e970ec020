"""Benchmark: what each elastomer effect costs (switching it off removes its work).

For the kymchaos parameters at n = 256, the wall time of IMEX steps with 16
tangent vectors (and of state-only steps), with all effects on and with each
effect off in turn; median of 5 repeats, ratios to all-on from the same run.

    .venv/bin/python benchmarks/bench_effects.py
"""

import json
import statistics
import time

import numpy as np

from solvers.steppers import make_stepper
from stchaos.scenes import load_scene
from stchaos.systems.elastomer import EFFECTS


def timing(overrides, k, steps, repeats=5):
    scene = load_scene("kymchaos", overrides)
    # a small step keeps every variant finite over the timed steps (viscosity off is ill-posed
    # and blows up within a few time units); the cost of a step does not depend on its size
    stepper = make_stepper("imex", scene.system.kernels, 1e-4)
    rng = np.random.default_rng(0)
    y = scene.system.initial_state(rng)
    V = np.ascontiguousarray(np.linalg.qr(rng.standard_normal((y.size, k)))[0]) if k else np.zeros((y.size, 0))
    stepper.run(y, V, 1, 1, qr=False)  # compile / load
    times = []
    for _ in range(repeats):
        yy, VV = y.copy(), V.copy()
        t0 = time.perf_counter()
        stepper.run(yy, VV, 1, steps, qr=False)
        times.append((time.perf_counter() - t0) / steps)
    return statistics.median(times)


def main():
    report = {}
    for k, steps in ((0, 2000), (16, 300)):
        base = timing({}, k, steps)
        rows = {"all on": {"s_per_step": base, "ratio": 1.0}}
        for effect in EFFECTS:
            t = timing({effect: False}, k, steps)
            rows[f"{effect} off"] = {"s_per_step": t, "ratio": t / base}
        report[f"tangent vectors = {k}"] = rows
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
