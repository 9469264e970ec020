"""Benchmark: how the cost of a Lyapunov run grows with the grid size n and the number k of exponents.

Two parts, timed separately, after compilation, one thread (as ``stchaos
spectrum`` runs them):

* the tangent step: one time step of the state together with k tangent
  vectors (``Stepper.run(y, V, 1, m, qr=False)``, the engine's own call
  without the QR), per step, for ``ks`` (L = 22, order 2, etdrk4, dt 0.25)
  and the ``kymchaos`` scene (elastomer, order 4, imex, dt 2e-3, L = 30);
* the QR of a (dim, k) matrix, dim = the state dimension (ks: n; elastomer:
  2n), both as the compiled steppers do it (``np.linalg.qr`` inside numba,
  rk4/imex/map) and as etdrk4 does it (NumPy's ``np.linalg.qr``).

Every time is the median of ``--repeats`` repeats; each repeat runs long
enough (``--min-time`` seconds) for the clock to be exact. Two clocks: the
wall time (``perf_counter``, what a user waits on an idle machine) and the
CPU time of this process (``process_time``; one thread, so on an idle
machine the two agree). On a shared machine the wall time also contains the
time other processes held the core, so the fits use the CPU time by
default (``--clock wall`` for the other). The points are measured in a
shuffled order, so that a load that drifts during the run does not bend
the fit along n or k. Fits:
least squares of log t = log C + a log n + b log k, with standard errors of
a and b from the residual scatter (which contains the model's misfit: fixed
overheads bend the power laws at small n and k, so fits are also given
over the large-size corner only). Expected: tangent step O(n k) (a = b = 1
asymptotically), QR O(n k^2).

    .venv/bin/python benchmarks/bench_cost_growth.py                     # both systems, full grid
    .venv/bin/python benchmarks/bench_cost_growth.py --systems kymchaos  # after changing the elastomer
    .venv/bin/python benchmarks/bench_cost_growth.py --quick             # a small grid, about a minute

Writes a JSON report to stdout (``--json FILE`` also to a file) and the figure
``--plot`` (default docs/figures/cost_growth.png).
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

ROOT = Path(__file__).resolve().parents[1]
KYM_STATE = ROOT / "data_samples" / "kymchaos_state.npy"

SYSTEMS = {
    # name: (target, base overrides, scheme, dt, transient steps for a generic state)
    "ks": ("ks", {"length": 22.0, "order": 2}, "etdrk4", 0.25, 800),
    "kymchaos": ("kymchaos", {}, "imex", 2e-3, 0),
}


@functools.lru_cache(maxsize=None)
def build(name: str, n: int):
    """(stepper, state on the attractor or near it) of system ``name`` at ``n`` grid points (cached: copy y)."""
    from solvers.schemes import make_stepper
    from stchaos.models.targets import resolve_target
    from stchaos.run.regrid import remap_state

    target, base, scheme, dt, transient = SYSTEMS[name]
    system = resolve_target(target, {**base, "n": n}).system
    stepper = make_stepper(scheme, system.kernels, dt)
    y = system.initial_state(np.random.default_rng(0))
    if name == "kymchaos" and KYM_STATE.is_file():
        s = np.load(KYM_STATE).ravel()
        if s.size % 2 == 0:
            half = s.size // 2
            y = remap_state(s, 2, n)
    if transient:
        stepper.advance(y, transient)
    if not np.all(np.isfinite(y)):
        raise RuntimeError(f"{name} at n={n}: the state is not finite after its transient")
    return stepper, y


def _median_time(call, min_time, repeats):
    """Medians over ``repeats`` of the wall and CPU time of ``call(reps)`` per repetition.

    ``reps`` is sized so that one repeat lasts about ``min_time`` seconds of CPU time.
    """
    reps, t = 1, 0.0
    while True:  # calibrate
        t0 = time.process_time()
        call(reps)
        t = time.process_time() - t0
        if t >= min_time or reps >= 1 << 20:
            break
        reps = max(reps * 2, int(reps * 1.2 * min_time / max(t, 1e-9)))
    wall, cpu = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        call(reps)
        wall.append((time.perf_counter() - w0) / reps)
        cpu.append((time.process_time() - c0) / reps)
    return {"wall": statistics.median(wall), "cpu": statistics.median(cpu), "reps": reps,
            "wall_min_max": [min(wall), max(wall)], "cpu_min_max": [min(cpu), max(cpu)]}


def time_tangent_step(name, n, k, min_time, repeats):
    stepper, y = build(name, n)
    y = y.copy()
    rng = np.random.default_rng(1)
    V = np.ascontiguousarray(np.linalg.qr(rng.standard_normal((y.size, k)))[0]) if k else np.zeros((y.size, 0))
    stepper.kernels.project_tangent(V)
    stepper.run(y.copy(), V.copy(), 1, 2, qr=False)  # compile or load

    def call(steps):
        yy, VV = y.copy(), V.copy()  # the same work every repeat; V is not re-orthonormalised over
        done, _, _ = stepper.run(yy, VV, 1, steps, qr=False)  # the few hundred steps of a repeat
        if done != 1:
            raise RuntimeError(f"{name} n={n} k={k}: the step became non-finite while timing")

    t = _median_time(call, min_time, repeats)
    return {"n": n, "k": k, "dim": int(y.size), "wall_s_per_step": t["wall"], "cpu_s_per_step": t["cpu"],
            "steps_per_repeat": t["reps"], "wall_min_max": t["wall_min_max"], "cpu_min_max": t["cpu_min_max"]}


def _numba_qr():
    import numba

    @numba.njit(cache=False)
    def qr_loop(A, reps):
        s = 0.0
        for _ in range(reps):
            Q, R = np.linalg.qr(A)
            s += R[0, 0]
        return s

    return qr_loop


def time_qr(dim, k, min_time, repeats, qr_loop):
    A = np.ascontiguousarray(np.random.default_rng(2).standard_normal((dim, k)))
    qr_loop(A, 1)

    def numba_call(reps):
        qr_loop(A, reps)

    def numpy_call(reps):
        for _ in range(reps):
            np.linalg.qr(A)

    nb = _median_time(numba_call, min_time, repeats)
    npy = _median_time(numpy_call, min_time, repeats)
    return {"dim": dim, "k": k, "numba_wall_s": nb["wall"], "numba_cpu_s": nb["cpu"],
            "numpy_wall_s": npy["wall"], "numpy_cpu_s": npy["cpu"],
            "numba_cpu_min_max": nb["cpu_min_max"], "numpy_cpu_min_max": npy["cpu_min_max"]}


def fit_power(rows, xkey, ykey, tkey, where=None):
    """log t = c + a log x + b log y; returns a, b with standard errors, and the rms log residual."""
    sel = [r for r in rows if r[ykey] > 0 and (where is None or where(r))]
    if len(sel) < 4:
        return None
    X = np.column_stack([np.ones(len(sel)), np.log([r[xkey] for r in sel]), np.log([r[ykey] for r in sel])])
    t = np.log([r[tkey] for r in sel])
    coef, *_ = np.linalg.lstsq(X, t, rcond=None)
    resid = t - X @ coef
    dof = len(sel) - 3
    s2 = float(resid @ resid / dof) if dof > 0 else float("nan")
    cov = s2 * np.linalg.inv(X.T @ X)
    return {"a_n": float(coef[1]), "a_n_err": float(np.sqrt(cov[1, 1])), "b_k": float(coef[2]),
            "b_k_err": float(np.sqrt(cov[2, 2])), "C": float(np.exp(coef[0])),
            "rms_log_residual": float(np.sqrt(np.mean(resid ** 2))), "points": len(sel),
            "range": {xkey: [min(r[xkey] for r in sel), max(r[xkey] for r in sel)],
                      ykey: [min(r[ykey] for r in sel), max(r[ykey] for r in sel)]}}


def _fit_line(x, y):
    """y = c + a x by least squares; (a, its standard error, c)."""
    X = np.column_stack([np.ones(len(x)), x])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    resid = y - X @ coef
    dof = len(x) - 2
    err = float(np.sqrt(resid @ resid / dof * np.linalg.inv(X.T @ X)[1, 1])) if dof > 0 else float("nan")
    return float(coef[1]), err, float(coef[0])


def fit_affine(rows, tkey):
    """t(n, k) = t0(n) + k t1(n) at each n (state step plus the cost of one more tangent vector),
    then t0 ~ n^a0 and t1 ~ n^a1 across n. O(n k) tangent propagation means a1 = 1."""
    per_n = []
    for n in sorted({r["n"] for r in rows}):
        sel = [r for r in rows if r["n"] == n]
        if len(sel) < 3:
            continue
        t1, t1_err, t0 = _fit_line(np.array([r["k"] for r in sel], float), np.array([r[tkey] for r in sel]))
        per_n.append({"n": n, "t0_s": t0, "t1_s_per_vector": t1, "t1_err": t1_err})
    out = {"per_n": per_n}
    ok = [e for e in per_n if e["t0_s"] > 0 and e["t1_s_per_vector"] > 0]
    if len(ok) >= 3:
        ln = np.log([e["n"] for e in ok])
        a0, a0_err, _ = _fit_line(ln, np.log([e["t0_s"] for e in ok]))
        a1, a1_err, _ = _fit_line(ln, np.log([e["t1_s_per_vector"] for e in ok]))
        out.update(a0_state=a0, a0_err=a0_err, a1_per_vector=a1, a1_err=a1_err)
    return out


def analyse(report, large_n, large_k):
    """All fits, from the measured rows (so that a saved report can be refitted: --from-json)."""
    for name, entry in report["tangent"].items():
        rows = entry["rows"]
        big = lambda r: r["n"] >= large_n and r["k"] >= large_k  # noqa: E731
        for clock in ("cpu", "wall"):
            entry[f"fit_all_{clock}"] = fit_power(rows, "n", "k", f"{clock}_s_per_step")
            entry[f"fit_large_{clock}"] = fit_power(rows, "n", "k", f"{clock}_s_per_step", big)
            entry[f"affine_{clock}"] = fit_affine(rows, f"{clock}_s_per_step")
    rows = report["qr"]["rows"]
    if rows:
        big = lambda r: r["dim"] >= 2 * large_n and r["k"] >= large_k  # noqa: E731
        for lib in ("numba", "numpy"):
            for clock in ("cpu", "wall"):
                report["qr"][f"fit_all_{lib}_{clock}"] = fit_power(rows, "dim", "k", f"{lib}_{clock}_s")
                report["qr"][f"fit_large_{lib}_{clock}"] = fit_power(rows, "dim", "k", f"{lib}_{clock}_s", big)
    report["settings"].update(large_n=large_n, large_k=large_k)
    return report


def plot(report, path):
    from stchaos.plots.backend import pyplot

    clock = report["settings"]["clock"]
    plt = pyplot()
    names = [s for s in ("ks", "kymchaos") if s in report["tangent"]]
    fig, axes = plt.subplots(1, len(names) + 1, figsize=(4.2 * (len(names) + 1), 3.8), squeeze=False)
    axes = axes[0]
    for ax, name in zip(axes, names):
        rows = report["tangent"][name]["rows"]
        for k in sorted({r["k"] for r in rows}):
            sel = sorted((r for r in rows if r["k"] == k), key=lambda r: r["n"])
            ax.loglog([r["n"] for r in sel], [r[f"{clock}_s_per_step"] * 1e6 for r in sel], "o-", ms=3,
                      label=f"k={k}")
        f = report["tangent"][name][f"fit_large_{clock}"] or report["tangent"][name][f"fit_all_{clock}"]
        aff = report["tangent"][name].get(f"affine_{clock}", {})
        if f:
            extra = (f"; per vector ~ n^{aff['a1_per_vector']:.2f}, state ~ n^{aff['a0_state']:.2f}"
                     if "a1_per_vector" in aff else "")
            ax.set_title(f"{name} ({SYSTEMS[name][2]}): t ~ n^{f['a_n']:.2f} k^{f['b_k']:.2f} "
                         f"(n >= {f['range']['n'][0]}, k >= {f['range']['k'][0]})\n"
                         f"t = t0(n) + k t1(n){extra}", fontsize=7)
        ax.set_xlabel("grid points n")
        ax.set_ylabel(f"state + k tangent vectors, µs per step ({clock})")
        ax.legend(fontsize=6, ncol=2)
    ax = axes[-1]
    rows = report["qr"]["rows"]
    for k in sorted({r["k"] for r in rows}):
        sel = sorted((r for r in rows if r["k"] == k), key=lambda r: r["dim"])
        line, = ax.loglog([r["dim"] for r in sel], [r[f"numba_{clock}_s"] * 1e6 for r in sel], "o-", ms=3,
                          label=f"k={k}")
        ax.loglog([r["dim"] for r in sel], [r[f"numpy_{clock}_s"] * 1e6 for r in sel], "x:", ms=3,
                  color=line.get_color())
    f = report["qr"][f"fit_large_numba_{clock}"] or report["qr"][f"fit_all_numba_{clock}"]
    if f:
        ax.set_title(f"QR of (dim, k), numba (o) and numpy (x):\nt ~ dim^{f['a_n']:.2f} k^{f['b_k']:.2f} "
                     f"(dim >= {f['range']['dim'][0]}, k >= {f['range']['k'][0]})", fontsize=8)
    ax.set_xlabel("dim")
    ax.set_ylabel(f"µs per QR ({clock})")
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--systems", default="ks,kymchaos")
    ap.add_argument("--n", default=None, help="grid sizes (default ks 64..1024, kymchaos 64..512)")
    ap.add_argument("--k", default="1,2,4,8,16,32", help="numbers of tangent vectors")
    ap.add_argument("--qr-dim", default="64,128,256,512,1024,2048")
    ap.add_argument("--qr-k", default="1,2,4,8,16,32,64")
    ap.add_argument("--no-qr", action="store_true")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--min-time", type=float, default=0.05, help="seconds per repeat")
    ap.add_argument("--large-n", type=int, default=128, help="smallest n (QR: dim) of the large-size fit")
    ap.add_argument("--large-k", type=int, default=4, help="smallest k of the large-size fit")
    ap.add_argument("--clock", choices=("cpu", "wall"), default="cpu", help="clock of the figure (both are fitted)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the shuffled measuring order")
    ap.add_argument("--quick", action="store_true", help="small grid, 3 repeats")
    ap.add_argument("--json", metavar="FILE")
    ap.add_argument("--plot", default=str(ROOT / "docs" / "figures" / "cost_growth.png"))
    ap.add_argument("--from-json", metavar="FILE", help="refit and replot a saved report instead of measuring")
    a = ap.parse_args(argv)
    if a.from_json:
        return finish(json.loads(Path(a.from_json).read_text()), a)
    ks_list = [int(v) for v in a.k.split(",")]
    default_n = {"ks": [64, 128, 256, 512, 1024], "kymchaos": [64, 128, 256, 512]}
    qr_dims, qr_ks = [int(v) for v in a.qr_dim.split(",")], [int(v) for v in a.qr_k.split(",")]
    if a.quick:
        default_n = {"ks": [64, 256, 1024], "kymchaos": [64, 256, 512]}
        ks_list, qr_dims, qr_ks, a.repeats = [1, 4, 16], [128, 512, 2048], [1, 4, 16, 64], 3
    start = time.perf_counter()
    # Load every BLAS/LAPACK before limiting the threads: threadpool_limits only reaches the libraries
    # already loaded, and numba's np.linalg.qr calls the OpenBLAS of scipy.linalg.cython_lapack, which
    # numba loads when the QR is first compiled. Left at its own thread count, that OpenBLAS goes
    # multithreaded from dim*k = 16384 on and, on this busy 2-core machine, took 100-700x longer.
    import scipy.linalg.cython_lapack  # noqa: F401

    qr_loop = _numba_qr()
    qr_loop(np.ones((4, 2)), 1)
    report = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(), "python": sys.version.split()[0],
                          "load_before": os.getloadavg()},
              "settings": {"repeats": a.repeats, "min_time_s": a.min_time, "threads": 1, "clock": a.clock,
                           "order": f"shuffled, seed {a.seed}"}, "tangent": {}}
    order_rng = np.random.default_rng(a.seed)
    with threadpool_limits(limits=1):
        report["settings"]["blas"] = [{"lib": i["filepath"].rsplit("/", 1)[-1], "threads": i["num_threads"]}
                                      for i in threadpool_info()]
        for name in a.systems.split(","):
            ns = [int(v) for v in a.n.split(",")] if a.n else default_n[name]
            points = [(n, k) for n in ns for k in [0] + ks_list]
            rows = []
            for i in order_rng.permutation(len(points)):
                n, k = points[i]
                r = time_tangent_step(name, n, k, a.min_time, a.repeats)
                rows.append(r)
                print(f"{name} n={n} k={k}: {r['cpu_s_per_step'] * 1e6:.1f} µs/step CPU, "
                      f"{r['wall_s_per_step'] * 1e6:.1f} wall", file=sys.stderr)
            rows.sort(key=lambda r: (r["n"], r["k"]))
            target, base, scheme, dt, _ = SYSTEMS[name]
            report["tangent"][name] = {"scheme": scheme, "dt": dt, "overrides": base, "rows": rows}
        if not a.no_qr:
            points = [(dim, k) for dim in qr_dims for k in qr_ks if k <= dim]
            rows = []
            for i in order_rng.permutation(len(points)):
                dim, k = points[i]
                r = time_qr(dim, k, a.min_time, a.repeats, qr_loop)
                rows.append(r)
                print(f"qr dim={dim} k={k}: numba {r['numba_cpu_s'] * 1e6:.1f} µs, numpy {r['numpy_cpu_s'] * 1e6:.1f} µs"
                      " (CPU)", file=sys.stderr)
            rows.sort(key=lambda r: (r["dim"], r["k"]))
            report["qr"] = {"rows": rows}
        else:
            report["qr"] = {"rows": []}
    report["machine"]["load_after"] = os.getloadavg()
    report["wall_s"] = time.perf_counter() - start
    finish(report, a)


def finish(report, a):
    analyse(report, a.large_n, a.large_k)
    report["settings"]["clock"] = a.clock
    text = json.dumps(report, indent=1)
    if a.json:
        Path(a.json).write_text(text)
    print(text)
    if a.plot and report["qr"]["rows"]:
        plot(report, a.plot)


if __name__ == "__main__":
    main()
