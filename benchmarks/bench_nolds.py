"""Benchmark: stchaos's time-series estimators against nolds (lyap_r, lyap_e) on the same series.

Series (made by stchaos's own steppers, as data_samples/make_samples.py does):
  Lorenz-63 x, RK4 at dt = 0.01 after t = 100 discarded (reference lambda1 = 0.9056 per time unit);
  Henon x, a = 1.4, b = 0.3, after 1000 iterations discarded (reference lambda1 = 0.4192 per iteration).
N = 1e3, 1e4, 2e4 (where nolds.lyap_r reaches about 8 GB), 1e5 points: the first N of one series
of each.

Pairs, with the same parameters for both tools:
  lyap_r   nolds.lyap_r(emb_dim, lag, min_tsep, trajectory_len, fit="poly", fit_offset, tau=dt)
           against analysis.rosenstein.rosenstein(dim=emb_dim, delay=lag, theiler=min_tsep,
           horizon=trajectory_len, fit_region=(fit_offset, trajectory_len), dt=dt): the same pairs and
           the same least-squares line, so the same number is expected; the difference is the
           neighbour search (nolds: an N x N distance matrix; stchaos: a KD-tree).
  lyap_e   nolds.lyap_e(emb_dim=(matrix_dim - 1) m + 1, matrix_dim, min_nb, min_tsep, tau=dt) against
           analysis.local_linear_spectrum.lyapunov_spectrum_from_data(dim=matrix_dim, delay=m, step=m,
           neighbours=min_nb, theiler=min_tsep, dt=dt). Comparable, not identical: nolds searches the
           min_nb neighbours in the lag-1 embedding of dimension emb_dim (max norm), fits the last row
           of a companion matrix through the reference point, and multiplies the maps of successive
           samples (each spanning m samples, the result divided by m); stchaos searches in the
           matrix_dim-dimensional delay-m embedding (max norm), fits an affine map on the reference
           point and its neighbours, and steps m samples from one map to the next.
Also, for the record: each tool with its own automatic choices / defaults (nolds up to N = 1e4;
lyap_r: emb_dim 10, lag and min_tsep automatic, trajectory_len 20, fit "RANSAC", which without
scikit-learn falls back to "poly"; lyap_e: emb_dim 10, matrix_dim 4; stchaos: every choice automatic,
Rosenstein and Kantz).

Every estimator call runs in a forked child process (BLAS limited to one thread) under a wall-clock
limit (--limit-s, default 150 s); the child's peak resident memory is reported (it includes about the
parent's resident size, printed as "baseline"). A call predicted to need more than --mem-gb (default
8 GB) or more than twice the time limit is not started and its prediction is printed instead: nolds
lyap_r keeps at least 2 x 8 m^2 bytes for m delay vectors (the list of rows and the array made from
it; measured: about 21 m^2 bytes, 8.4 GB at N = 2e4, just over 8 GB); nolds lyap_e's time grows as
N^2 (extrapolated from the largest smaller N). As a safety net the child's address space is limited
to twice --mem-gb above the parent's (address space, not resident memory: with exactly 8 GB of
address space nolds.lyap_r at N = 2e4 fails to allocate). Times: median of 3 runs when a run takes
under 5 s, else one run.

    /tmp/peers-venv/bin/python benchmarks/bench_nolds.py           # about 5 min on 2 cores (nolds 0.6.2)
    .venv/bin/python benchmarks/bench_nolds.py                     # works as well: nolds is a dependency

A missing nolds is reported and only the stchaos rows are computed.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import resource
import select
import signal
import statistics
import sys
import time
import warnings

import numpy as np
from threadpoolctl import threadpool_limits

from analysis.kantz import kantz
from analysis.local_linear_spectrum import lyapunov_spectrum_from_data
from analysis.rosenstein import rosenstein
from solvers.schemes import make_stepper
from stchaos.models.systems import get_system

SIZES = (10 ** 3, 10 ** 4, 2 * 10 ** 4, 10 ** 5)
#: nolds with its own defaults only up to here (the same cost as the rows with given parameters).
NOLDS_DEFAULTS_MAX_N = 10 ** 4

#: Series: sampling, reference exponents, and the parameters both tools get.
SERIES = {
    "lorenz63 x": {
        "system": "lorenz63", "dt": 0.01, "transient": 10000, "reference": (0.9056, 0.0, -14.5723),
        "lyap_r": {"emb_dim": 3, "lag": 10, "min_tsep": 100, "trajectory_len": 250, "fit_offset": 50},
        "lyap_e": {"matrix_dim": 3, "m": 10, "min_nb": 6, "min_tsep": 100},
    },
    "henon x": {
        "system": "henon", "dt": 1.0, "transient": 1000, "reference": (0.41922, -1.62319),
        "lyap_r": {"emb_dim": 2, "lag": 1, "min_tsep": 4, "trajectory_len": 8, "fit_offset": 1},
        "lyap_e": {"matrix_dim": 2, "m": 1, "min_nb": 4, "min_tsep": 0},
    },
}
FAST_S = 5.0  # runs shorter than this are repeated 3 times (median)


def make_series(name: str, n: int, seed: int = 0) -> np.ndarray:
    spec = SERIES[name]
    system = get_system(spec["system"])
    stepper = make_stepper(system.spec.numerics.scheme, system.kernels, spec["dt"])
    y = system.initial_state(np.random.default_rng(seed))
    stepper.advance(y, spec["transient"])
    out = np.empty(n)
    for i in range(n):
        out[i] = y[0]
        stepper.advance(y, 1)
    return out


# --- one estimator call in a child process ----------------------------------------------------------------

def _vm_bytes() -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0


def _rss_bytes() -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


def in_child(fn, limit_s: float, mem_bytes: float) -> dict:
    """Run ``fn()`` in a forked child: {'status', 'value', 'wall_s', 'peak_rss_gb'}."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # child
        os.close(r)
        try:
            soft, hard = resource.getrlimit(resource.RLIMIT_AS)
            limit = int(_vm_bytes() + 2 * mem_bytes)
            if hard != resource.RLIM_INFINITY:
                limit = min(limit, hard)
            resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
            with threadpool_limits(limits=1), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t0 = time.perf_counter()
                value = fn()
                wall = time.perf_counter() - t0
            payload = pickle.dumps({"status": "ok", "value": value, "wall_s": wall})
        except BaseException as err:  # noqa: BLE001 - reported, not hidden
            payload = pickle.dumps({"status": f"error: {type(err).__name__}: {str(err)[:160]}"})
        with os.fdopen(w, "wb") as fh:
            fh.write(payload)
        os._exit(0)
    os.close(w)
    data, deadline, timed_out = b"", time.monotonic() + limit_s, False
    with os.fdopen(r, "rb", buffering=0) as fh:
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                timed_out = True
                break
            ready, _, _ = select.select([fh], [], [], left)
            if ready:
                chunk = fh.read(1 << 16)
                if not chunk:
                    break
                data += chunk
    if timed_out:
        os.kill(pid, signal.SIGKILL)
    _, _, usage = os.wait4(pid, 0)
    out = {"status": f"stopped after {limit_s:g} s"} if timed_out else pickle.loads(data)
    out["peak_rss_gb"] = usage.ru_maxrss * 1024 / 1e9
    return out


def measured(fn, limit_s, mem_bytes) -> dict:
    """Median of 3 child runs if the first is under FAST_S seconds, else the one run."""
    first = in_child(fn, limit_s, mem_bytes)
    if first["status"] != "ok" or first["wall_s"] >= FAST_S:
        first["runs_s"] = [first.get("wall_s")]
        return first
    runs = [first] + [in_child(fn, limit_s, mem_bytes) for _ in range(2)]
    out = dict(first)
    out["runs_s"] = [x["wall_s"] for x in runs]
    out["wall_s"] = statistics.median(out["runs_s"])
    out["peak_rss_gb"] = max(x["peak_rss_gb"] for x in runs)
    return out


# --- the estimator calls ----------------------------------------------------------------------------------

def nolds_lyap_r(nolds, x, dt, p):
    return [float(nolds.lyap_r(x, emb_dim=p["emb_dim"], lag=p["lag"], min_tsep=p["min_tsep"], tau=dt,
                               trajectory_len=p["trajectory_len"], fit="poly", fit_offset=p["fit_offset"]))]


def stchaos_rosenstein(x, dt, p):
    r = rosenstein(x, dt=dt, dim=p["emb_dim"], delay=p["lag"], theiler=p["min_tsep"], horizon=p["trajectory_len"],
                   fit_region=(p["fit_offset"], p["trajectory_len"]))
    return [r.exponent], r.uncertainty


def nolds_lyap_e(nolds, x, dt, p):
    emb_dim = (p["matrix_dim"] - 1) * p["m"] + 1
    lam = nolds.lyap_e(x, emb_dim=emb_dim, matrix_dim=p["matrix_dim"], min_nb=p["min_nb"],
                       min_tsep=p["min_tsep"], tau=dt)
    return sorted((float(v) for v in lam), reverse=True)


def stchaos_spectrum(x, dt, p):
    r = lyapunov_spectrum_from_data(x, dt=dt, dim=p["matrix_dim"], delay=p["m"], step=p["m"],
                                    neighbours=p["min_nb"], theiler=p["min_tsep"])
    return [float(v) for v in r.exponents], float(r.stderr[0])


def nolds_r_default(nolds, x, dt):
    return [float(nolds.lyap_r(x, tau=dt))]


def nolds_e_default(nolds, x, dt):
    return sorted((float(v) for v in nolds.lyap_e(x, tau=dt)), reverse=True)


def stchaos_auto(method, x, dt):
    r = (rosenstein if method == "rosenstein" else kantz)(x, dt=dt)
    return [r.exponent], r.uncertainty, (f"dim {r.embedding.dim}, delay {r.embedding.delay}, W {r.theiler}, "
                                         f"region {r.fit_region[0]}-{r.fit_region[1]}")


# --- predictions of what does not fit -----------------------------------------------------------------------

def lyap_r_peak_gb(n, p):
    m = n - (p["emb_dim"] - 1) * p["lag"]
    return 2 * 8.0 * m * m / 1e9  # the list of rows and the array made from it (a lower bound)


def extrapolate(prev, n):
    """Time at n from the largest smaller N measured (N^2 scaling): (seconds, from_n) or None."""
    if not prev:
        return None
    n0, t0 = max(prev.items())
    return t0 * (n / n0) ** 2, n0


# --- main ---------------------------------------------------------------------------------------------------

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default=",".join(str(n) for n in SIZES), help="series lengths, comma-separated")
    ap.add_argument("--limit-s", type=float, default=150.0, help="wall-clock limit of one estimator call")
    ap.add_argument("--mem-gb", type=float, default=8.0, help="address space a call may add (GB)")
    ap.add_argument("--no-defaults", action="store_true", help="leave out the rows with each tool's own defaults")
    ap.add_argument("--json", help="also write everything into this JSON file")
    args = ap.parse_args(argv)
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    mem = args.mem_gb * 1e9
    try:
        import nolds
        from importlib.metadata import version
        nolds_version = version("nolds")
    except ImportError as err:
        nolds_version = "missing"
        nolds = None
        print(f"NOTE: nolds is not installed ({err}); only stchaos is measured. nolds 0.6.2 is a dependency of "
              "stchaos (pip install -e .), or: python3 -m venv /tmp/peers-venv && "
              "/tmp/peers-venv/bin/pip install -e . jitcode lyapynov", file=sys.stderr)
    print(f"load average at start: {' '.join(f'{v:.2f}' for v in os.getloadavg())}; "
          f"nolds {nolds_version}", flush=True)

    series = {name: make_series(name, max(sizes)) for name in SERIES}
    # compile the numba parts of the estimators in the parent, so that children do not compile
    for name, spec in SERIES.items():
        x = series[name][:2000]
        stchaos_rosenstein(x, spec["dt"], spec["lyap_r"])
        stchaos_spectrum(x, spec["dt"], spec["lyap_e"])
    report = {"baseline_rss_gb": _rss_bytes() / 1e9, "load_average_start": os.getloadavg(), "rows": []}
    print(f"parent resident memory (baseline of the peaks): {report['baseline_rss_gb']:.2f} GB", flush=True)

    def record(**row):
        report["rows"].append(row)
        brief = {k: row.get(k) for k in ("series", "N", "pair", "tool", "status", "wall_s", "value")}
        print("  ", json.dumps(brief, default=str), flush=True)

    for name, spec in SERIES.items():
        dt, ref = spec["dt"], spec["reference"]
        times = {"nolds lyap_r": {}, "nolds lyap_e": {}, "nolds lyap_r defaults": {}, "nolds lyap_e defaults": {}}
        for n in sizes:
            x = series[name][:n]
            pr, pe = spec["lyap_r"], spec["lyap_e"]
            calls = [("lyap_r", "stchaos", lambda: stchaos_rosenstein(x, dt, pr))]
            calls.append(("lyap_e", "stchaos", lambda: stchaos_spectrum(x, dt, pe)))
            if nolds is not None:
                calls.insert(0, ("lyap_r", "nolds", lambda: nolds_lyap_r(nolds, x, dt, pr)))
                calls.insert(2, ("lyap_e", "nolds", lambda: nolds_lyap_e(nolds, x, dt, pe)))
            if not args.no_defaults:
                calls.append(("defaults", "stchaos rosenstein", lambda: stchaos_auto("rosenstein", x, dt)))
                calls.append(("defaults", "stchaos kantz", lambda: stchaos_auto("kantz", x, dt)))
                if nolds is not None and n <= NOLDS_DEFAULTS_MAX_N:
                    calls.append(("defaults", "nolds lyap_r", lambda: nolds_r_default(nolds, x, dt)))
                    calls.append(("defaults", "nolds lyap_e", lambda: nolds_e_default(nolds, x, dt)))
            for pair, tool, fn in calls:
                key = tool if pair != "defaults" else tool + " defaults"
                key = {"nolds": f"nolds {pair}"}.get(key, key)
                if key in ("nolds lyap_r", "nolds lyap_r defaults"):
                    p = pr if key == "nolds lyap_r" else {"emb_dim": 10, "lag": 1}
                    need = lyap_r_peak_gb(n, p)
                    if need > args.mem_gb:
                        record(series=name, N=n, pair=pair, tool=tool, status=(
                            f"not run: needs about {need:.0f} GB (N x N matrix of {need / 2:.0f} GB, kept twice)"))
                        continue
                if key in times:
                    guess = extrapolate(times[key], n)
                    if guess is not None and guess[0] > 2 * args.limit_s:
                        record(series=name, N=n, pair=pair, tool=tool, status=(
                            f"not run: predicted {guess[0]:.0f} s (N^2 from {guess[1]:g} points)"))
                        continue
                res = measured(fn, args.limit_s, mem)
                if res["status"] == "ok":
                    val = res["value"]
                    if tool.startswith("stchaos"):
                        res["exponents"], res["uncertainty"] = val[0], val[1]
                        if len(val) > 2:
                            res["choices"] = val[2]
                    else:
                        res["exponents"] = val
                    res["error_lambda1"] = res["exponents"][0] - ref[0]
                    if key in times:
                        times[key][n] = res["wall_s"]
                record(series=name, N=n, pair=pair, tool=tool, **res)
    report["load_average_end"] = os.getloadavg()

    # --- tables ---
    def cell(row):
        if row is None:
            return "", "", ""
        if row["status"] != "ok":
            return row["status"], "", ""
        e = row["exponents"]
        unc = f" ± {row['uncertainty']:.3f}" if row.get("uncertainty") is not None else ""
        lam = ", ".join(f"{v:.4f}" if i == 0 else f"{v:.3g}" for i, v in enumerate(e)) + unc
        return f"{row['wall_s']:.3g} s", lam, f"{row['peak_rss_gb']:.2f}"

    find = {(r["series"], r["N"], r["pair"], r["tool"]): r for r in report["rows"]}
    for name, spec in SERIES.items():
        print()
        print(f"{name} (reference lambda1 = {spec['reference'][0]}); lyap_r parameters {spec['lyap_r']}; "
              f"lyap_e parameters {spec['lyap_e']} (nolds emb_dim = (matrix_dim - 1) m + 1)")
        print("| N | pair | nolds time | nolds exponents | nolds peak GB | stchaos time | stchaos exponents | "
              "stchaos peak GB | nolds / stchaos |")
        print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        for n in sizes:
            for pair in ("lyap_r", "lyap_e"):
                a, b = find.get((name, n, pair, "nolds")), find.get((name, n, pair, "stchaos"))
                ca, cb = cell(a), cell(b)
                ratio = ""
                if a and b and a["status"] == "ok" and b["status"] == "ok":
                    ratio = f"{a['wall_s'] / b['wall_s']:.0f}×"
                label = "lyap_r / rosenstein" if pair == "lyap_r" else "lyap_e / local linear spectrum"
                print(f"| {n:g} | {label} | {ca[0]} | {ca[1]} | {ca[2]} | {cb[0]} | {cb[1]} | {cb[2]} | {ratio} |")
        if not args.no_defaults:
            print()
            print(f"{name}, each tool's own defaults / automatic choices")
            print("| N | tool | time | exponents | peak GB | choices |")
            print("| --- | --- | --- | --- | --- | --- |")
            for n in sizes:
                for tool in ("nolds lyap_r", "nolds lyap_e", "stchaos rosenstein", "stchaos kantz"):
                    r = find.get((name, n, "defaults", tool))
                    if r is None:
                        continue
                    c = cell(r)
                    print(f"| {n:g} | {tool} | {c[0]} | {c[1]} | {c[2]} | {r.get('choices', '')} |")
    print()
    print(f"baseline resident memory {report['baseline_rss_gb']:.2f} GB; load average at end: "
          f"{' '.join(f'{v:.2f}' for v in report['load_average_end'])}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(report, fh, indent=1, default=str)


if __name__ == "__main__":
    main()
