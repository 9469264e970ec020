"""Benchmark: Lorenz-63 full spectrum, stchaos against jitcode (jitcode_lyap) and lyapynov.

Three tools compute the three exponents of Lorenz-63 (sigma, rho, beta = 10,
28, 8/3) from the same initial state (stchaos's seeded one); reference:
Sprott's 0.9056, 0, -14.5723, whose sum is exactly -(sigma + 1 + beta) =
-13.6667.

  stchaos   stchaos.run.spectrum.lyapunov_spectrum: numba RK4, exact tangent of the
            step, QR every ``qr`` time units; kernels compiled by numba
            (cached on disk).
  jitcode   jitcode.jitcode_lyap: C code generated from the symbolic
            equations and compiled with gcc, integrated by SciPy's ``ode``
            (dopri5 / dop853, adaptive, rtol = atol = tol); one call of
            ``integrate`` per QR interval (its documented use); one freshly
            compiled object per run, initial tangent vectors seeded.
  lyapynov  lyapynov.LCE on a ContinuousDS with NumPy f and Jacobian (its
            documented use): RK4 in pure Python, QR after every step (not
            adjustable).

Every run: a state transient of 100 time units, then 50 of tangent alignment
(stchaos; jitcode integrates both with tangent vectors and discards them;
lyapynov forwards the state 150 time units and has no alignment phase), then
T time units of averaging. Error bars: batch means over 20 batches of the
local exponents (solvers.lyapunov.batch_means, the same for all three).

Part 1, the same accuracy. Target: each of the three exponents within 0.01
of the reference, with its error bar small enough that this is not luck
(2 standard errors <= 0.01), and the sum within 0.01; a setting counts when
seeds 0 and 1 both reach the target. ``--search`` scans, per tool, the step
(or tolerance), the QR interval and T (5000, 10000, 20000): for each setting
the smallest T that passes; a setting whose predicted time exceeds the best
time found by more than 25% is skipped, and T is not raised further once an
error lies beyond 0.01 + 3 standard errors (a bias of the step, which a
longer T does not remove). It then times the cheapest passing setting of
each tool. Without ``--search`` the settings that search found on this
machine (SETTINGS below) are timed. Timings: seed 0, median of
``--repeats`` runs, the tools interleaved.

Part 2, fixed T for transparency: T = 1e4, dt = 0.01 (stchaos and lyapynov),
QR every 0.1 for stchaos and jitcode (dopri5 at SciPy's default tolerances,
rtol 1e-6, atol 1e-12), QR every step for lyapynov (its only choice), and
stchaos with QR every step too.

Compile time is reported apart from run time: numba's compilation of the
stchaos kernels (a child process with an empty NUMBA_CACHE_DIR), loading
them from the disk cache (a second child process with the cache the first
wrote), and jitcode's code generation + gcc compilation (``jitcode_lyap(...)``
+ ``compile_C``).
Run times exclude compilation; lyapynov has none.

Install the peers into a separate environment (not the project's .venv)::

    python3 -m venv /tmp/peers-venv
    /tmp/peers-venv/bin/pip install -e . jitcode lyapynov
    /tmp/peers-venv/bin/python benchmarks/bench_peers_lorenz63.py            # about 4 min on 2 cores
    /tmp/peers-venv/bin/python benchmarks/bench_peers_lorenz63.py --search   # the search first: 5-10 min

A missing peer is reported and its rows are skipped.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np

from solvers.lyapunov import batch_means
from stchaos.run.spectrum import lyapunov_spectrum
from stchaos.models.systems import get_system

SIGMA, RHO, BETA = 10.0, 28.0, 8.0 / 3.0
REF = np.array([0.9056, 0.0, -14.5723])
REF_SUM = -(SIGMA + 1.0 + BETA)
TARGET = 0.01
T_TRANSIENT, T_ALIGN = 100.0, 50.0
N_BATCHES = 20
#: T = 2000 is left out: its error bars (about 0.005 for lambda1) put 2 stderr <= 0.01 at a coin toss.
T_LADDER = (5000.0, 10000.0, 20000.0)
#: A setting is skipped when its predicted time exceeds the best passing time by this factor (timing noise).
PRUNE_MARGIN = 1.25
INSTALL_HINT = ("python3 -m venv /tmp/peers-venv && /tmp/peers-venv/bin/pip install -e . jitcode lyapynov, "
                "then run this script with /tmp/peers-venv/bin/python")

#: The cheapest settings that reached the target in ``--search`` on this machine (see docs/benchmarks.md).
SETTINGS = {
    "stchaos": {"dt": 0.02, "qr": 1.0, "T": 5000.0},
    "jitcode": {"integrator": "dop853", "tol": 1e-6, "qr": 0.5, "T": 5000.0},
    "lyapynov": {"dt": 0.02, "T": 5000.0},
}


# --- peers -------------------------------------------------------------------------------------------------

def import_peers():
    """The peer modules that import, and a message for each one that does not."""
    peers, missing = {}, {}
    try:
        import jitcode
        peers["jitcode"] = jitcode
    except ImportError as err:
        missing["jitcode"] = f"jitcode is not installed ({err}); {INSTALL_HINT}"
    try:
        import lyapynov
        peers["lyapynov"] = lyapynov
    except ImportError as err:
        missing["lyapynov"] = f"lyapynov is not installed ({err}); {INSTALL_HINT}"
    return peers, missing


def initial_state(seed: int) -> np.ndarray:
    """The initial state stchaos uses for this seed, given to every tool."""
    return get_system("lorenz63").initial_state(np.random.default_rng(seed))


def summary(local: np.ndarray, wall: float, **extra) -> dict:
    """Exponents (descending), batch-means error bars, errors against the reference."""
    mean = local.mean(axis=0)
    err, _ = batch_means(local, N_BATCHES)
    order = np.argsort(mean)[::-1]
    mean, err = mean[order], err[order]
    return {"exponents": mean, "stderr": err, "errors": mean - REF, "sum_error": float(mean.sum() - REF_SUM),
            "wall_s": wall, **extra}


def passes(res: dict) -> bool:
    return bool(np.all(np.abs(res["errors"]) <= TARGET) and np.all(2 * res["stderr"] <= TARGET)
                and abs(res["sum_error"]) <= TARGET)


def run_stchaos(seed, *, dt, qr, T):
    qr_every = max(1, int(round(qr / dt)))
    t0 = time.perf_counter()
    res = lyapunov_spectrum("lorenz63", t_total=T, dt=dt, qr_every=qr_every, t_transient=T_TRANSIENT,
                            t_align=T_ALIGN, seed=seed)
    wall = time.perf_counter() - t0
    return summary(res.lyapunov.local_exponents, wall, qr_interval=qr_every * dt)


def jitcode_compiled(jitcode):
    """A freshly generated and compiled jitcode_lyap for Lorenz-63, and the seconds that took."""
    y = jitcode.y
    f = [SIGMA * (y(1) - y(0)), y(0) * (RHO - y(2)) - y(1), y(0) * y(1) - BETA * y(2)]
    t0 = time.perf_counter()
    # simplify=False: SymEngine's simplify needs SymPy, which jitcode does not install; nothing to simplify here.
    ode = jitcode.jitcode_lyap(f, n_lyap=3, simplify=False, verbose=False)
    ode.compile_C(omp=False)
    return ode, time.perf_counter() - t0


def run_jitcode(jitcode, seed, *, integrator, tol, qr, T):
    """jitcode_lyap from the same initial state; tol None: SciPy's defaults. Compilation not in wall_s."""
    ode, compile_s = jitcode_compiled(jitcode)
    y0 = initial_state(seed)
    # jitcode_lyap.set_initial_value draws the initial tangent vectors from an unseeded generator; to make
    # runs repeatable, the state and seeded random tangent vectors go in through the base class (what
    # jitcode_lyap.set_initial_value does with its own random vectors).
    tangent = np.random.default_rng(seed).standard_normal((3, 3))
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    n_skip = int(round((T_TRANSIENT + T_ALIGN) / qr))
    n = int(round(T / qr))
    local = np.empty((n, 3))
    t0 = time.perf_counter()
    kwargs = {} if tol is None else {"rtol": tol, "atol": tol}
    ode.set_integrator(integrator, **kwargs)
    jitcode.jitcode.set_initial_value(ode, np.concatenate([y0, tangent.ravel()]), 0.0)
    for i in range(1, n_skip + 1):
        ode.integrate(i * qr)
    for i in range(n):
        local[i] = ode.integrate((n_skip + 1 + i) * qr)[1]
    wall = time.perf_counter() - t0
    return summary(local, wall, compile_s=compile_s, qr_interval=qr)


def lorenz_f(x, t):
    return np.array([SIGMA * (x[1] - x[0]), x[0] * (RHO - x[2]) - x[1], x[0] * x[1] - BETA * x[2]])


def lorenz_jac(x, t):
    return np.array([[-SIGMA, SIGMA, 0.0], [RHO - x[2], -1.0, -x[0]], [x[1], x[0], -BETA]])


def run_lyapynov(lyapynov, seed, *, dt, T):
    """lyapynov.LCE (keep=True, for the local exponents behind the error bars)."""
    n = int(round(T / dt))
    system = lyapynov.ContinuousDS(initial_state(seed), 0.0, lorenz_f, lorenz_jac, dt)
    t0 = time.perf_counter()
    _, history = lyapynov.LCE(system, 3, int(round((T_TRANSIENT + T_ALIGN) / dt)), n, True)
    wall = time.perf_counter() - t0
    cumulative = history * (np.arange(1, n + 1) * dt)[:, None]  # history holds running means
    local = np.diff(np.vstack([np.zeros(3), cumulative]), axis=0) / dt
    return summary(local, wall, qr_interval=dt)


# --- compile times -----------------------------------------------------------------------------------------

CHILD = r"""
import json, time
t0 = time.perf_counter()
from stchaos.run.spectrum import lyapunov_spectrum
t1 = time.perf_counter()
lyapunov_spectrum("lorenz63", t_total=10.0)
t2 = time.perf_counter()
lyapunov_spectrum("lorenz63", t_total=10.0)
t3 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "first_call_s": t2 - t1, "second_call_s": t3 - t2}))
"""


def stchaos_compile_times():
    """First call minus second call of a T = 10 run in a fresh process, with an empty numba cache (a new
    NUMBA_CACHE_DIR), then in a second process with the cache the first one wrote."""
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        for label in ("empty_cache", "warm_cache"):
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            r = subprocess.run([sys.executable, "-c", CHILD], env=env, check=True, capture_output=True, text=True)
            d = json.loads(r.stdout.strip().splitlines()[-1])
            d["compile_or_load_s"] = d["first_call_s"] - d["second_call_s"]
            out[label] = d
    return out


# --- the search --------------------------------------------------------------------------------------------

def candidates(peers):
    yield "stchaos", [{"dt": dt, "qr": qr} for dt in (0.04, 0.02, 0.01) for qr in (1.0, 0.5, 0.1)]
    if "jitcode" in peers:
        yield "jitcode", [{"integrator": i, "tol": tol, "qr": qr}
                          for i in ("dopri5", "dop853") for tol in (1e-3, 1e-4, 1e-6, 1e-8) for qr in (1.0, 0.5, 0.1)]
    if "lyapynov" in peers:
        yield "lyapynov", [{"dt": dt} for dt in (0.04, 0.02, 0.01)]


def runner(tool, peers):
    if tool == "stchaos":
        return run_stchaos
    if tool == "jitcode":
        return lambda seed, **kw: run_jitcode(peers["jitcode"], seed, **kw)
    return lambda seed, **kw: run_lyapynov(peers["lyapynov"], seed, **kw)


def search(peers, log):
    """Per tool: for each setting the smallest T of the ladder reaching the target on seeds 0 and 1."""
    found, rows = {}, []
    for tool, settings in candidates(peers):
        run = runner(tool, peers)
        best = None
        for s in settings:
            calib = run(0, **s, T=200.0)  # seconds per unit T, transients included in the prediction
            rate = calib["wall_s"] / (200.0 + T_TRANSIENT + T_ALIGN)
            for T in T_LADDER:
                predicted = rate * (T + T_TRANSIENT + T_ALIGN)
                if best is not None and predicted > PRUNE_MARGIN * best["wall_s"]:
                    rows.append({"tool": tool, **s, "T": T, "result": f"skipped (predicted {predicted:.1f} s)"})
                    break
                res = run(0, **s, T=T)
                ok = passes(res)
                row = {"tool": tool, **s, "T": T, "wall_s": res["wall_s"], "errors": res["errors"].tolist(),
                       "stderr": res["stderr"].tolist(), "sum_error": res["sum_error"]}
                if ok:
                    res1 = run(1, **s, T=T)
                    row["seed1_errors"] = res1["errors"].tolist()
                    ok = passes(res1)
                biased = bool(np.any(np.abs(res["errors"]) > TARGET + 3 * res["stderr"]))
                row["result"] = "pass (seeds 0, 1)" if ok else ("fail: biased" if biased else "fail")
                rows.append(row)
                log(row)
                if biased:  # the error is beyond its error bar: a longer T will not remove it
                    break
                if ok:
                    if best is None or res["wall_s"] < best["wall_s"]:
                        best = {**s, "T": T, "wall_s": res["wall_s"]}
                    break
        if best is not None:
            found[tool] = {k: v for k, v in best.items() if k != "wall_s"}
    return found, rows


# --- measurement -------------------------------------------------------------------------------------------

def timed_runs(jobs, repeats):
    """jobs: {label: callable(seed=0) -> summary}; run interleaved, ``repeats`` times each (dict label -> int)."""
    results = {label: [] for label in jobs}
    for r in range(max(repeats.values())):
        for label, fn in jobs.items():
            if r < repeats[label]:
                results[label].append(fn())
    out = {}
    for label, runs in results.items():
        walls = [x["wall_s"] for x in runs]
        best = dict(runs[0])
        best["wall_s"] = statistics.median(walls)
        best["runs_s"] = walls
        if "compile_s" in runs[0]:
            best["compile_s"] = statistics.median(x["compile_s"] for x in runs)
        out[label] = best
    return out


def fmt_row(label, settings, res, base):
    e = res["errors"]
    cells = [label, settings, f"{res['wall_s']:.3g}", f"{res['wall_s'] / base:.1f}",
             " / ".join(f"{x:+.4f}" for x in e), f"{max(res['stderr']):.4f}", f"{res['sum_error']:+.1e}",
             "yes" if passes(res) else "no"]
    return "| " + " | ".join(cells) + " |"


HEADER = ("| tool | settings | run s (median) | × stchaos | error λ1 / λ2 / λ3 | max stderr | sum error | "
          "target |\n| --- | --- | --- | --- | --- | --- | --- | --- |")


def describe(tool, s):
    if tool == "stchaos":
        return f"RK4 dt {s['dt']:g}, QR every {max(1, round(s['qr'] / s['dt'])) * s['dt']:.2g} t.u., T {s['T']:g}"
    if tool == "jitcode":
        tol = "SciPy defaults (rtol 1e-6, atol 1e-12)" if s["tol"] is None else f"rtol = atol = {s['tol']:g}"
        return f"{s['integrator']}, {tol}, QR every {s['qr']:.2g} t.u., T {s['T']:g}"
    return f"RK4 dt {s['dt']:g}, QR every step, T {s['T']:g}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--search", action="store_true", help="search the cheapest settings reaching the target first")
    ap.add_argument("--repeats", type=int, default=3, help="runs per timing (median), stchaos and jitcode")
    ap.add_argument("--lyapynov-repeats", type=int, default=3, help="runs per same-accuracy timing of lyapynov")
    ap.add_argument("--skip-fixed", action="store_true", help="leave out the fixed-T comparison")
    ap.add_argument("--json", help="also write everything into this JSON file")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")

    peers, missing = import_peers()
    for msg in missing.values():
        print("NOTE:", msg, file=sys.stderr)
    report = {"load_average_start": os.getloadavg(), "python": sys.version.split()[0], "missing": missing}
    print(f"load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)

    compile_info = stchaos_compile_times()
    report["stchaos_compile"] = compile_info
    lyapunov_spectrum("lorenz63", t_total=10.0)  # kernels into this process
    if "jitcode" in peers:
        _, first = jitcode_compiled(peers["jitcode"])
        later = [jitcode_compiled(peers["jitcode"])[1] for _ in range(3)]
        report["jitcode_compile"] = {"first_s": first, "later_median_s": statistics.median(later)}

    settings = {k: dict(v) for k, v in SETTINGS.items() if k == "stchaos" or k in peers}
    if args.search:
        def log(row):
            print("  search:", json.dumps(row), flush=True)
        found, rows = search(peers, log)
        report["search"] = rows
        for tool in settings:
            if tool in found:
                settings[tool] = found[tool]
            else:
                print(f"NOTE: search found no setting of {tool} reaching the target; timing SETTINGS", file=sys.stderr)
    report["same_accuracy_settings"] = settings

    jobs = {"stchaos": lambda: run_stchaos(0, **settings["stchaos"])}
    if "jitcode" in settings:
        jobs["jitcode"] = lambda: run_jitcode(peers["jitcode"], 0, **settings["jitcode"])
    if "lyapynov" in settings:
        jobs["lyapynov"] = lambda: run_lyapynov(peers["lyapynov"], 0, **settings["lyapynov"])
    reps = {k: (args.lyapynov_repeats if k == "lyapynov" else args.repeats) for k in jobs}
    same = timed_runs(jobs, reps)
    report["same_accuracy"] = same

    fixed = None
    if not args.skip_fixed:
        fixed_settings = {"stchaos": {"dt": 0.01, "qr": 0.1, "T": 1e4},
                          "stchaos, QR every step": {"dt": 0.01, "qr": 0.01, "T": 1e4}}
        jobs = {k: (lambda s=s: run_stchaos(0, **s)) for k, s in fixed_settings.items()}
        reps = {k: args.repeats for k in jobs}
        if "jitcode" in peers:
            s = {"integrator": "dopri5", "tol": None, "qr": 0.1, "T": 1e4}
            fixed_settings["jitcode"] = s
            jobs["jitcode"] = lambda s=s: run_jitcode(peers["jitcode"], 0, **s)
            reps["jitcode"] = args.repeats
        if "lyapynov" in peers:
            s = {"dt": 0.01, "T": 1e4}
            fixed_settings["lyapynov"] = s
            jobs["lyapynov"] = lambda s=s: run_lyapynov(peers["lyapynov"], 0, **s)
            reps["lyapynov"] = 1
        fixed = timed_runs(jobs, reps)
        report["fixed_T"] = fixed
        report["fixed_T_settings"] = fixed_settings
    report["load_average_end"] = os.getloadavg()

    # --- tables ---
    print()
    print(f"Lorenz-63, target: every exponent within {TARGET} of (0.9056, 0, -14.5723) with 2 stderr <= {TARGET}, "
          f"sum within {TARGET} of {REF_SUM:.4f}; seed 0 timed (median), seeds 0 and 1 passed in the search")
    print(HEADER)
    base = same["stchaos"]["wall_s"]
    for tool, res in same.items():
        print(fmt_row(tool, describe(tool, settings[tool]), res, base))
    if fixed is not None:
        print()
        print("Fixed T = 1e4 (transients 100 + 50 on top), dt 0.01, QR every 0.1 unless said")
        print(HEADER)
        base = fixed["stchaos"]["wall_s"]
        for label, res in fixed.items():
            tool = "jitcode" if label == "jitcode" else ("lyapynov" if label == "lyapynov" else "stchaos")
            print(fmt_row(label, describe(tool, report["fixed_T_settings"][label]), res, base))
    print()
    print("Compile / load (not in the run times above):")
    for k, d in compile_info.items():
        print(f"  stchaos {k.replace('_', ' ')}: import {d['import_s']:.2f} s, first T=10 call {d['first_call_s']:.2f} s,"
              f" second {d['second_call_s']:.3f} s -> compile/load {d['compile_or_load_s']:.2f} s")
    if "jitcode_compile" in report:
        jc = report["jitcode_compile"]
        print(f"  jitcode code generation + gcc: first {jc['first_s']:.2f} s (with imports), "
              f"later median {jc['later_median_s']:.2f} s")
        print(f"  jitcode compile per timed run (median): {same['jitcode']['compile_s']:.2f} s")
    if "lyapynov" in peers:
        print("  lyapynov: nothing compiled (pure Python/NumPy)")
    print(f"load average at end: {' '.join(f'{x:.2f}' for x in report['load_average_end'])}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(report, fh, indent=1, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))


if __name__ == "__main__":
    main()
