"""Benchmark: Rosenstein's largest exponent, stchaos (KD-tree) against nolds.lyap_r (N x N matrix).

Measures, in one run on this machine, on the Lorenz-63 x series (dt = 0.01,
made by stchaos's own RK4, after a transient of t = 100):
  1. nolds.lyap_r and analysis.rosenstein.rosenstein with the same
     parameters (emb_dim 3, lag 10, min_tsep 100, trajectory_len 300, a
     least-squares line over the whole curve) at N = 10^4: the time of each
     (median of 3 for stchaos, one nolds run), their exponents and ratio;
  2. stchaos alone at N = 10^5 and 10^6 (nolds would need an N x N matrix of
     doubles: 80 GB at 10^5, 8 TB at 10^6);
  3. stchaos with every choice automatic at N = 2 * 10^4 and 10^6.
nolds' own time includes its N x N distance matrix (0.8 GB at 10^4).

    .venv/bin/python benchmarks/bench_estimators.py
"""

import json
import statistics
import time

import nolds
import numpy as np
from threadpoolctl import threadpool_limits

from analysis.rosenstein import rosenstein
from solvers.schemes import make_stepper
from stchaos.models.systems import get_system

PARAMS = dict(emb_dim=3, lag=10, min_tsep=100, trajectory_len=300)
DT = 0.01


def lorenz_x(n, seed=0):
    system = get_system("lorenz63")
    stepper = make_stepper("rk4", system.kernels, DT)
    y = system.initial_state(np.random.default_rng(seed))
    stepper.advance(y, 10000)
    out = np.empty(n)
    for i in range(n):
        out[i] = y[0]
        stepper.advance(y, 1)
    return out


def ours(x):
    p = PARAMS
    return rosenstein(x, dt=DT, dim=p["emb_dim"], delay=p["lag"], theiler=p["min_tsep"],
                      horizon=p["trajectory_len"], fit_region=(0, p["trajectory_len"]))


def timed(fn, *args, repeat=1):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(*args)
        times.append(time.perf_counter() - t0)
    return out, statistics.median(times)


def main():
    report = {"parameters": PARAMS, "dt": DT}
    x_all = lorenz_x(10 ** 6)
    with threadpool_limits(1):
        x4 = x_all[: 10 ** 4]
        lam_nolds, t_nolds = timed(lambda s: nolds.lyap_r(s, tau=DT, fit="poly", **PARAMS), x4)
        res4, t_ours4 = timed(ours, x4, repeat=3)
        report["N=1e4"] = {
            "nolds_s": t_nolds, "stchaos_s": t_ours4, "speedup": t_nolds / t_ours4,
            "nolds_exponent": lam_nolds, "stchaos_exponent": res4.exponent,
            "relative_difference": res4.exponent / lam_nolds - 1.0,
            "nolds_matrix_gb": (10 ** 4 - (PARAMS["emb_dim"] - 1) * PARAMS["lag"]) ** 2 * 8 / 1e9,
        }
        for n in (10 ** 5, 10 ** 6):
            res, t = timed(ours, x_all[:n])
            report[f"N=1e{int(np.log10(n))}"] = {"stchaos_s": t, "stchaos_exponent": res.exponent,
                                                 "uncertainty": res.uncertainty}
        for n in (2 * 10 ** 4, 10 ** 6):
            res, t = timed(lambda s: rosenstein(s, dt=DT), x_all[:n])
            report[f"automatic N={n:g}"] = {
                "stchaos_s": t, "exponent": res.exponent, "uncertainty": res.uncertainty,
                "dim": res.embedding.dim, "delay": res.embedding.delay, "theiler": res.theiler,
                "horizon": int(res.curve.size), "fit_region": list(res.fit_region),
            }
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
