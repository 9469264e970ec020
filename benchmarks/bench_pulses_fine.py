"""Benchmark (not a test): the travelling pulse at B = 5 with one pulse in the box, and its onset at n = 256.

    nice -n 10 .venv/bin/python benchmarks/bench_pulses_fine.py --part single   # ~1 core-minute
    nice -n 10 .venv/bin/python benchmarks/bench_pulses_fine.py --part onset    # ~20 core-minutes
    nice -n 10 .venv/bin/python benchmarks/bench_pulses_fine.py --part onset --B 7.5 --step 0.5
    nice -n 10 .venv/bin/python benchmarks/bench_pulses_fine.py --part bl-physics   # ~8 core-minutes

Same model and parameters as ``bench_pulses.py`` (the ``simplified`` scene at
the translation reduction's k = 1, D = 0.5, zeta2 = 0.2, alpha = 0.2, c = 0;
L = 10), and the same measurement (``bench_pulses.pde_point``).

* ``single`` writes ``docs/data/pulses_single.json``. The sweeps of
  ``bench_pulses.py`` at B = 5 hold two pulses in L = 10 (from noise). Here the
  run starts from one myosin bump (Gaussian of width 0.5, amplitude 1 over the
  homogeneous r = 1, total myosin kept) at zeta1 = 18 and is continued down
  (each point from the previous state plus mean-free noise of rms 1e-3; steps
  of 1, of 0.5 below 11) to the first point without a travelling pulse, then
  up from the bump at 18.5 to 24 in steps of 0.5, to the first collapse. So each
  pulse holds about twice the myosin of the two-pulse state's; the first-order
  boundary layer's v at each point's measured myosin per pulse R is set beside
  the PDE's speed, as in ``bench_pulses.py`` for two pulses.
* ``onset`` writes ``docs/data/pulses_onset_fine.json``: the onset and the
  hysteresis window at B = 5 on the fine grid (n = 256, fourth order,
  dt = 5e-4), in steps of 0.25 in zeta1: a sweep up from zeta1 = 10 from noise
  (continued, with the same perturbation) to the first travelling pulse and
  two steps beyond, then down from there to the first homogeneous point;
  t = 150 per point. The linear threshold of the fine grid is computed beside.
  ``--B 7.5`` (or another B; ``--step``) writes ``pulses_onset_fine_B7.5.json``
  from 1.5 below that B's threshold, without the profiles; ``--seed 1``
  another seed of the initial noise (``..._seed1.json``).
* ``bl-physics`` writes ``docs/data/pulses_bl_physics.json``: the PDE with
  exactly the boundary layer's physics, i.e. the same scene with
  ``saturation=false`` (active stress zeta1 rho) and ``turnover=false`` (the
  myosin conserved: all of it, R = r L = 10, can gather in one pulse), from
  the one bump, at zeta1 = 5-7.5 (B = 5) on n = 256, 512 and 1024 (fourth
  order, dt = 2.5e-4 x 256 / n, t = 40), beside the first-order boundary
  layer at the measured myosin per pulse. So the gap between the boundary
  layer and the full PDE can be split into what the reduction leaves out of
  the physics and what its expansion gets wrong.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bench_pulses as bp  # noqa: E402

#: the single pulse's start: one Gaussian bump of myosin over r = 1 (width, amplitude, centre)
BUMP = {"width": 0.5, "amplitude": 1.0, "centre": 5.0}


def bump_state(n: int, length: float) -> np.ndarray:
    """``(eps, rho)`` with eps = 0 and one myosin bump, its mean the homogeneous r = 1/k = 1."""
    x = np.arange(n) * length / n
    rho = 1.0 + BUMP["amplitude"] * np.exp(-(x - BUMP["centre"]) ** 2 / (2 * BUMP["width"] ** 2))
    return np.concatenate([np.zeros(n), rho / rho.mean()])


def single(path: str, *, data_dir: str = bp.DATA, t_total=100.0, perturbation=1e-3) -> dict:
    from stchaos import provenance

    data = {"provenance": provenance.record(), "parameters": bp._check_same_parameters(), "bump": BUMP,
            "settings": {"t_total": t_total, "t_window": 10.0, "perturbation": perturbation, "B": 5.0}, "points": []}
    rng = np.random.default_rng(4000)
    t0 = time.perf_counter()
    params = {**bp.TRANSLATION, **bp.GRID, "B": 5.0}
    down = [*np.arange(18.0, 10.9, -1.0), *np.arange(10.5, 5.9, -0.5)]  # steps of 0.5 near the lower end
    for tag, values in (("down", down), ("up", np.arange(18.5, 24.1, 0.5))):
        state = bump_state(bp.GRID["n"], bp.GRID["length"])  # each sweep starts from the one bump
        for z in values:
            out, last = bp.pde_point({**params, "zeta1": float(z)}, state, t_total=t_total, t_window=10.0,
                                     dt=1e-3, seed=0, tag=tag)
            data["points"].append(out)
            bp._write(path, data)
            if last is None or not bp._travelling(out):
                break
            state = bp.perturb(last, perturbation, rng)
    data["boundary_layer"] = bp.boundary_layer_at(data["points"], bp._load(os.path.join(data_dir,
                                                                                     "pulses_reductions.json")))
    data["wall_s"] = time.perf_counter() - t0
    bp._write(path, data)
    return data


def onset(path: str, *, B=5.0, t_total=150.0, perturbation=1e-3, step=0.25, seed=0) -> dict:
    """The sweeps up and down at one B (at B = 5 from zeta1 = 10, else from 1.5 below the linear threshold)."""
    from stchaos import provenance

    lin = bp.linear_threshold(B, bp.FINE)
    data = {"provenance": provenance.record(), "linear_threshold_fine_grid": lin,
            "settings": {"t_total": t_total, "t_window": 10.0, "perturbation": perturbation, "step": step,
                         "B": B, "grid": bp.FINE, "dt": 5e-4, "seed": seed}, "points": []}
    rng = np.random.default_rng(5000 + int(10 * B) - 50 + 1000 * seed)  # 5000 at B = 5, seed 0, as first run
    t0 = time.perf_counter()
    params = {**bp.TRANSLATION, **bp.FINE, "B": B}
    keep_profiles = B == 5.0 and seed == 0  # the first file was written with them; the others leave them out

    def run(z, state, tag):
        start = None if state is None else bp.perturb(state, perturbation, rng)
        out, last = bp.pde_point({**params, "zeta1": float(z)}, start, t_total=t_total, t_window=10.0, dt=5e-4,
                                 seed=seed, tag=tag, profile=keep_profiles)
        out["zeta1_linear_grid"] = lin["zeta1"]
        data["points"].append(out)
        bp._write(path, data)
        return out, last

    z = 10.0 if B == 5.0 else math.floor(2 * (lin["zeta1"] - 1.5)) / 2
    top, state, beyond = z + 4.0, None, None
    while z <= top and (beyond is None or z <= beyond):
        out, state = run(z, state, "up")
        if state is None:
            break
        if beyond is None and bp._travelling(out):
            beyond = z + 2 * step
        z += step
    z -= step
    while state is not None and z > 2.0:
        z -= step
        out, state = run(z, state, "down")
        if state is None or out.get("contrast_end", 0.0) < 1e-3:
            break
    data["wall_s"] = time.perf_counter() - t0
    bp._write(path, data)
    return data


def bl_physics(path: str, *, data_dir: str = bp.DATA, zeta1s=(5.0, 5.5, 6.0, 6.5, 7.0, 7.5), grids=(256, 512, 1024),
               t_total=40.0) -> dict:
    from stchaos import provenance

    data = {"provenance": provenance.record(), "bump": BUMP,
            "settings": {"t_total": t_total, "t_window": 10.0, "B": 5.0, "saturation": False, "turnover": False,
                         "order": 4, "dt": "2.5e-4 * 256 / n"}, "points": []}
    t0 = time.perf_counter()
    for z in zeta1s:
        for n in grids:
            params = {**bp.TRANSLATION, "n": n, "order": 4, "length": 10.0, "B": 5.0, "zeta1": float(z),
                      "saturation": False, "turnover": False}
            out, _ = bp.pde_point(params, bump_state(n, 10.0), t_total=t_total, t_window=10.0, dt=2.5e-4 * 256 / n,
                                  seed=0, tag=f"bl-physics n={n}", profile=False)  # 2 x 1024 floats a point
            data["points"].append(out)
            bp._write(path, data)
    data["boundary_layer"] = bp.boundary_layer_at(data["points"], bp._load(os.path.join(data_dir,
                                                                                     "pulses_reductions.json")))
    data["wall_s"] = time.perf_counter() - t0
    bp._write(path, data)
    return data


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=("single", "onset", "bl-physics"), required=True)
    ap.add_argument("--data", default=bp.DATA, help="folder of the JSON files (default docs/data)")
    ap.add_argument("--B", type=float, default=5.0, help="B of part onset (default 5)")
    ap.add_argument("--step", type=float, default=0.25, help="step in zeta1 of part onset (default 0.25)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the initial noise of part onset (default 0)")
    args = ap.parse_args(argv)
    from stchaos import provenance

    provenance.set_command(["benchmarks/bench_pulses_fine.py", *(argv if argv is not None else sys.argv[1:])])
    if args.part == "single":
        single(os.path.join(args.data, "pulses_single.json"), data_dir=args.data)
    elif args.part == "onset":
        name = "pulses_onset_fine" + ("" if args.B == 5.0 else f"_B{args.B:g}") + \
            ("" if args.seed == 0 else f"_seed{args.seed}") + ".json"
        onset(os.path.join(args.data, name), B=args.B, step=args.step, seed=args.seed)
    else:
        bl_physics(os.path.join(args.data, "pulses_bl_physics.json"), data_dir=args.data)


if __name__ == "__main__":
    main()
