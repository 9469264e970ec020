"""Benchmark: the elastomer's tangent propagation against what this machine can do.

Times the IMEX step of the kymchaos scene (order 4, periodic, all effects,
dt 2e-3) at n = 256 and 512 cells with k = 0, 4, 16, 32 tangent vectors,
after compilation, through ``Stepper.run`` as ``solvers.lyapunov`` calls it
(here without QR: the step alone). The cost of the tangent part is the slope
of the time per step in k (fitted over k >= 4; k = 0 calls no tangent
kernel); divided by the cells and by the two right-hand-side evaluations of
an ARS(2,2,2) step it gives the time per (grid point x tangent vector x
tangent evaluation). The same unit from (t(16) - t(0)) / 16, the "k16
average", also carries the costs of 16 vectors that do not grow with k.
:func:`flop_count` counts the floating-point operations of that unit and
:func:`traffic_count` its passes over memory; :func:`machine_bounds`
measures, with simple numba kernels compiled with the project's options,
the rate at which this machine streams multiply-adds through arrays of the
tangent working set's size (the bound asked for), its arithmetic peak with
the data in registers, and its memory bandwidth out of cache. Printed: the
ratio measured / bound for the flops at the stream rate, the flops at the
peak and the bytes at the stream's bandwidth.

    .venv/bin/python benchmarks/bench_elastomer_tangent.py
    .venv/bin/python benchmarks/bench_elastomer_tangent.py --n 256 --k 0 16 --repeats 7
    .venv/bin/python benchmarks/bench_elastomer_tangent.py --baseline /tmp/before   # an older copy, same run

``--baseline DIR`` times an older version of the kernels in the same run,
interleaved with the current one: DIR holds ``old_elastomer.py`` and
``old_imex.py`` (with ``old_banded.py``), copies of
``stchaos/systems/elastomer.py``, ``solvers/imex.py`` and
``solvers/banded.py`` whose imports are rewritten to import each other
(``from old_banded import``; ``from stchaos.models.systems.base import``;
``from solvers.jit/steppers/system import``) and whose scheme is renamed
(``name = "imex_before"``), as docs/cost.md shows.

Timings are medians over repeats of the thread's CPU time (``time.thread_time``),
which a machine shared with other jobs inflates less than wall time (that is
printed too); every ratio is between numbers measured in the same run. One
thread: numba's ``prange`` would need ``parallel=True`` in the project's
options (solvers/jit.py), and on a 2-core machine shared with other jobs a
second thread mostly waits.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from solvers.jit import jit
from solvers.schemes import make_stepper
from solvers.system import Kernels
from stchaos.models.scenes import load_scene

ROOT = Path(__file__).resolve().parents[1]
STATE = ROOT / "data_samples" / "kymchaos_state.npy"
GAMMA = 1.0 - 1.0 / math.sqrt(2.0)
EVALUATIONS_PER_STEP = 2  # ARS(2,2,2): two explicit stages, each a tangent (right-hand-side) evaluation


# ---------------------------------------------------------------------------
# the system and its step
def scene_values(n: int) -> dict:
    return load_scene("kymchaos", {"n": n}).system.values


def build_kernels(values: dict, module=None) -> Kernels:
    """Kernels of the current code, or of an older copy of elastomer.py (``module``)."""
    if module is None:
        from stchaos.models.systems import get_system

        return get_system("elastomer", values).kernels
    flags = tuple(bool(values[e]) for e in module.EFFECTS)
    kern = module.make_kernels(module.BOUNDARY_CONDITIONS[values["bc"]], *flags)
    return Kernels("flow", 2 * values["n"], params=module.parameter_vector(values), n_fields=2, **kern)


def start_state(n: int) -> np.ndarray:
    """The chaotic kymchaos state at t = 1100 (n = 256), periodically interpolated onto n cells."""
    y = np.load(STATE)
    m = y.size // 2
    if n == m:
        return y.copy()
    x_old = (np.arange(m) + 0.5) / m
    x_new = (np.arange(n) + 0.5) / n
    fields = [np.interp(x_new, x_old, f, period=1.0) for f in (y[:m], y[m:])]
    fields[0] -= fields[0].mean()
    return np.concatenate(fields)


def tangent_block(dim: int, k: int, seed: int = 0) -> np.ndarray:
    if k == 0:
        return np.zeros((dim, 0))
    return np.ascontiguousarray(np.linalg.qr(np.random.default_rng(seed).standard_normal((dim, k)))[0])


def time_steps(stepper, y, V, steps: int):
    """(CPU s, wall s) per step of ``steps`` steps from copies of y, V."""
    yy, VV = y.copy(), V.copy()
    c0, w0 = time.thread_time(), time.perf_counter()
    done, _, _ = stepper.run(yy, VV, 1, steps, qr=False)
    c1, w1 = time.thread_time(), time.perf_counter()
    if done != 1:
        raise RuntimeError("the benchmark state blew up")
    return (c1 - c0) / steps, (w1 - w0) / steps


# ---------------------------------------------------------------------------
# what one tangent evaluation costs
def flop_count(ms: int = 4, wg: int = 3, helmholtz_rows: float = 1.0, implicit_rows: float = 1.0) -> dict:
    """Floating-point operations per cell and tangent vector of one IMEX step (all effects on).

    ``ms``: taps of the staggered stencils Grad, I (4 at order 4); ``wg``:
    half-width of G = Div Grad (3 at order 4). A banded solve of half-width w
    costs 2w (lower sweep, one multiply and one subtract per band entry),
    2w + 1 (upper sweep and the pivot) and, for periodic cells, 2 * 2w per
    kept row for the Woodbury correction ``X -= Z U`` (``*_rows``: the
    fraction of rows of Z kept, see solvers/banded.py; the small products
    ``U = ck S^T X`` cost O(w^2 / n) per cell and are left out). A t-tap
    stencil costs t multiplies and t - 1 adds. Returns the operations per
    part (dict), with ``"step"`` the total and ``"evaluation"`` the total
    divided by the two right-hand-side evaluations of the step.
    """
    tap = 2 * ms - 1
    w = wg
    solve = lambda rows: 2 * w + 2 * w + 1 + 2 * 2 * w * rows  # noqa: E731
    explicit = {
        "tangent stress de V_eps + dr V_rho": 3,
        "Helmholtz solve": solve(helmholtz_rows),
        "face velocity Grad dsigma": tap,
        "face flux v I(dV_rho) + I(rho) dv": tap + 3,
        "Div of both, - c V_eps": 2 * tap + 2,
    }
    implicit = {"D G V_rho (2wg+1 taps) - kappa V_rho - alpha kappa rho V_eps": (2 * (2 * w + 1) - 1) + 1 + 2 + 2}
    stage_solve = {"rhs R_rho - hg alpha kappa rho R_eps": 2, "stage solve": solve(implicit_rows)}
    combos = {"stage 2: V + hg E1 (2 fields)": 2 * 2, "stage 3: V + h (d E1 + (1-d) E2 + (1-g) I2) (2 fields)": 2 * 7}
    per_step = (EVALUATIONS_PER_STEP * sum(explicit.values()) + sum(implicit.values())
                + 2 * sum(stage_solve.values()) + sum(combos.values()))
    return {"explicit_tangent (x2)": explicit, "implicit_tangent (x1)": implicit,
            "implicit_solve_tangent (x2)": stage_solve, "IMEX combinations": combos,
            "step": per_step, "evaluation": per_step / EVALUATIONS_PER_STEP}


def traffic_count(implicit_rows: float = 1.0) -> dict:
    """Passes over a (cells, k) field block per IMEX step (all effects on): each reads or writes
    8 bytes per cell and vector once (stencil neighbours and the rows a sweep revisits come from
    L1). The minimum data movement of this implementation, for the bandwidth bound."""
    explicit = {"de V_eps + dr V_rho": 3, "Helmholtz lower, upper sweep, corner correction": 6,
                "Grad d sigma": 2, "v I(dV_rho) + I(rho) dv": 3, "Div (eps), Div - c V_eps (rho)": 5}
    implicit = {"zero eps rows": 1, "D G V_rho": 2, "- kappa V_rho - alpha kappa rho V_eps": 4}
    stage_solve = {"copy eps rows, rho rows minus the cross term": 5, "lower, upper sweep": 4,
                   "corner correction": 2 * implicit_rows}
    combos = {"stage 2": 6, "stage 3": 10}
    per_step = (EVALUATIONS_PER_STEP * sum(explicit.values()) + sum(implicit.values())
                + 2 * sum(stage_solve.values()) + sum(combos.values()))
    return {"explicit_tangent (x2)": explicit, "implicit_tangent (x1)": implicit,
            "stage solve, tangent part (x2)": stage_solve, "IMEX combinations": combos,
            "step": per_step, "bytes_per_evaluation": 8.0 * per_step / EVALUATIONS_PER_STEP}


def kept_rows(values: dict, y: np.ndarray) -> tuple[float, float]:
    """Fractions of the rows of Z kept by the Helmholtz and the implicit-stage factorisations at y."""
    from solvers.banded import cyclic_banded_factor_masked
    from stchaos.models.systems.elastomer import laplacian_weights, staggered_weights

    n = values["n"]
    g = laplacian_weights(staggered_weights(values["order"], values["length"] / n)[1])
    fac = jit(cyclic_banded_factor_masked)
    hz = fac(np.ones(n), -1.0, g, np.zeros(0))[1]
    hg = scene_dt() * GAMMA
    kap = values["k"] * np.exp(values["alpha"] * y[:n])
    iz = fac(1.0 + hg * kap, -hg * values["D"], g, np.zeros(0))[1]
    return hz.shape[0] / n, iz.shape[0] / n


def scene_dt() -> float:
    return float(load_scene("kymchaos").numerics["dt"])


# ---------------------------------------------------------------------------
# what the machine can do
def _bound_kernels():
    def stream(arrays, a, reps):
        """arrays[s + 1] += a * arrays[s] over a ring of (rows, k) arrays, k innermost."""
        na, rows, k = arrays.shape
        for _ in range(reps):
            for s in range(na):
                X = arrays[s]
                Y = arrays[(s + 1) % na]
                for i in range(rows):
                    ai = a[i]
                    for j in range(k):
                        Y[i, j] += ai * X[i, j]
        return arrays[0, 0, 0]

    def peak(x, reps, a, b):
        """Multiply-adds with the data in registers: x is (8, m) in L1; per rep and element,
        8 independent chains of 8 steps (2 flops each), vectorised over the elements."""
        m = x.shape[1]
        x0, x1, x2, x3, x4, x5, x6, x7 = x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7]
        for _ in range(reps):
            for i in range(m):
                a0, a1, a2, a3, a4, a5, a6, a7 = x0[i], x1[i], x2[i], x3[i], x4[i], x5[i], x6[i], x7[i]
                for _ in range(8):
                    a0 = a0 * a + b
                    a1 = a1 * a + b
                    a2 = a2 * a + b
                    a3 = a3 * a + b
                    a4 = a4 * a + b
                    a5 = a5 * a + b
                    a6 = a6 * a + b
                    a7 = a7 * a + b
                x0[i], x1[i], x2[i], x3[i], x4[i], x5[i], x6[i], x7[i] = a0, a1, a2, a3, a4, a5, a6, a7

    def triad(x, y, z, a):
        for i in range(x.size):
            x[i] = y[i] + a * z[i]

    return jit(stream), jit(peak), jit(triad)


def machine_bounds(n_cells: int, k: int, n_arrays: int = 8, repeats: int = 7) -> dict:
    """Measured rates, median of ``repeats``, CPU time of this thread.

    ``stream``: flop/s of ``Y += a X`` (2 flops per element, k innermost) over
    a ring of ``n_arrays`` arrays of V's shape (2n, k): the IMEX step's own
    working set (V, E1, E2, I2, R, V2 and the kernels' temporaries: about 8
    such arrays, 0.5 MiB at n = 256, k = 16, in L2). ``peak``: flop/s of
    independent multiply-adds in registers (no FMA contraction: the project
    compiles without fastmath). ``dram``: bytes/s of a triad over arrays far
    larger than the caches (3 x 64 MiB; write-allocate not counted).
    """
    stream, peak, triad = _bound_kernels()
    rows = 2 * n_cells
    arrays = np.random.default_rng(1).standard_normal((n_arrays, rows, k)) * 1e-3
    a = np.full(rows, 1e-9)
    stream(arrays, a, 1)
    reps = max(1, int(4e7 / arrays.size))
    t_stream = []
    for _ in range(repeats):
        c0 = time.thread_time()
        stream(arrays, a, reps)
        t_stream.append(time.thread_time() - c0)
    stream_rate = 2.0 * arrays.size * reps / statistics.median(t_stream)
    x = np.random.default_rng(2).random((8, 256))
    peak(x, 2, 0.999999, 1e-9)
    preps = 2_000
    t_peak = []
    for _ in range(repeats):
        c0 = time.thread_time()
        peak(x, preps, 0.999999, 1e-9)
        t_peak.append(time.thread_time() - c0)
    peak_rate = 2.0 * 8 * x.size * preps / statistics.median(t_peak)
    big = 8 * 1024 * 1024  # 64 MiB per array
    x, y, z = np.zeros(big), np.ones(big), np.ones(big)
    triad(x, y, z, 0.5)
    t_dram = []
    for _ in range(max(3, repeats // 2)):
        c0 = time.thread_time()
        triad(x, y, z, 0.5)
        t_dram.append(time.thread_time() - c0)
    return {"stream_flops": stream_rate, "peak_flops": peak_rate, "dram_bytes": 24.0 * big / statistics.median(t_dram),
            "stream_working_set_bytes": arrays.nbytes}


# ---------------------------------------------------------------------------
def _load_baseline(path: str):
    sys.path.insert(0, str(Path(path).resolve()))
    return importlib.import_module("old_elastomer"), importlib.import_module("old_imex")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[256, 512])
    parser.add_argument("--k", type=int, nargs="+", default=[0, 4, 16, 32])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=0.3, help="target length of one timed run")
    parser.add_argument("--baseline", help="directory with old_elastomer.py, old_imex.py (see the docstring)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    base = _load_baseline(args.baseline) if args.baseline else None
    dt = scene_dt()
    report = {"load_average_start": os.getloadavg(), "runs": {}}
    for n in args.n:
        values = scene_values(n)
        y = start_state(n)
        variants = {"current": make_stepper("imex", build_kernels(values), dt)}
        if base is not None:
            variants["baseline"] = base[1].IMEX(build_kernels(values, base[0]), dt)
        rows = {}
        for k in args.k:
            V = tangent_block(y.size, k)
            steps = {}
            for name, st in variants.items():
                time_steps(st, y, V, 1)  # compile or load
                t = time_steps(st, y, V, 5)[0]
                steps[name] = int(min(5000, max(5, args.seconds / t)))
            samples = {name: [] for name in variants}
            for _ in range(args.repeats):  # interleaved: the machine's load hits both alike
                for name, st in variants.items():
                    samples[name].append(time_steps(st, y, V, steps[name]))
            rows[k] = {name: {"cpu_s": statistics.median(s[0] for s in v), "wall_s": statistics.median(s[1] for s in v),
                              "steps": steps[name]} for name, v in samples.items()}
        hrows, irows = kept_rows(values, y)
        flops = flop_count(helmholtz_rows=hrows, implicit_rows=irows)
        traffic = traffic_count(implicit_rows=irows)
        kk = [k for k in args.k if k >= 4]
        res = {"per_k": rows, "flops_per_cell_vector": flops, "traffic_per_cell_vector": traffic,
               "kept_rows": {"helmholtz": hrows, "implicit": irows}}
        if len(kk) >= 2:
            bounds = machine_bounds(n, 16)
            res["bounds"] = bounds
            # what one (point x vector x evaluation) may cost at best: the flops at the in-cache stream
            # rate (the bound asked for), the flops at the arithmetic peak, the bytes at the stream's bandwidth
            res["bound_stream_s"] = flops["evaluation"] / bounds["stream_flops"]
            res["bound_peak_s"] = flops["evaluation"] / bounds["peak_flops"]
            res["bound_traffic_s"] = traffic["bytes_per_evaluation"] / (12.0 * bounds["stream_flops"])  # 24 B per 2 flops
            for name in variants:
                slope = np.polyfit(kk, [rows[k][name]["cpu_s"] for k in kk], 1)[0]
                per_unit = slope / (n * EVALUATIONS_PER_STEP)
                measured = {"slope": per_unit}
                if 0 in rows and 16 in rows:  # everything the 16 vectors add to a state step, per vector
                    measured["k16_average"] = ((rows[16][name]["cpu_s"] - rows[0][name]["cpu_s"])
                                               / (16 * n * EVALUATIONS_PER_STEP))
                res[name] = {key: {"s": t, "gflops": flops["evaluation"] / t / 1e9,
                                   "ratio_stream": t / res["bound_stream_s"], "ratio_peak": t / res["bound_peak_s"],
                                   "ratio_traffic": t / res["bound_traffic_s"]} for key, t in measured.items()}
        report["runs"][n] = res
    report["load_average_end"] = os.getloadavg()
    if args.json:
        print(json.dumps(report, indent=1, default=float))
        return
    print(f"load average at start {report['load_average_start']}, at end {report['load_average_end']}")
    for n, res in report["runs"].items():
        print(f"\nn = {n}: time per IMEX step, median of {args.repeats} (CPU time of the thread; wall in brackets)")
        for k, row in res["per_k"].items():
            line = "  ".join(f"{name} {v['cpu_s'] * 1e6:8.1f} us ({v['wall_s'] * 1e6:8.1f})" for name, v in row.items())
            if "baseline" in row:
                line += f"   speed-up {row['baseline']['cpu_s'] / row['current']['cpu_s']:.2f}x"
            print(f"  k = {k:3d}: {line}")
        f, tr = res["flops_per_cell_vector"], res["traffic_per_cell_vector"]
        print(f"  per cell and vector: {f['step']:.1f} flops and {tr['step']:.0f} block passes per step; per evaluation "
              f"{f['evaluation']:.1f} flops, {tr['bytes_per_evaluation']:.0f} bytes (kept rows of Z: Helmholtz "
              f"{res['kept_rows']['helmholtz']:.2f}, implicit {res['kept_rows']['implicit']:.2f})")
        if "bounds" in res:
            b = res["bounds"]
            print(f"  machine: stream {b['stream_flops'] / 1e9:.2f} GFlop/s ({12 * b['stream_flops'] / 1e9:.0f} GB/s; working set "
                  f"{b['stream_working_set_bytes'] / 2**20:.2f} MiB), peak {b['peak_flops'] / 1e9:.2f} GFlop/s, "
                  f"DRAM {b['dram_bytes'] / 1e9:.1f} GB/s")
            print(f"  bound per (point x vector x evaluation): {res['bound_stream_s'] * 1e9:.2f} ns (flops at the stream rate), "
                  f"{res['bound_peak_s'] * 1e9:.2f} ns (flops at the peak), {res['bound_traffic_s'] * 1e9:.2f} ns (bytes at the stream bandwidth)")
            for name in [v for v in ("current", "baseline") if v in res]:
                for key, m in res[name].items():
                    print(f"  {name}, {key.replace('_', ' ')}: {m['s'] * 1e9:.2f} ns per (point x vector x evaluation), "
                          f"{m['gflops']:.2f} GFlop/s; ratio to the bounds: stream {m['ratio_stream']:.2f}, "
                          f"peak {m['ratio_peak']:.2f}, traffic {m['ratio_traffic']:.2f}")


if __name__ == "__main__":
    main()
