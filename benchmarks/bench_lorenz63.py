"""Benchmark: Lorenz-63 full spectrum, T = 1e4 at dt = 0.01.

Measures, in one run on this machine:
  1. stchaos after compilation (kernels loaded), median of 5 runs;
  2. a whole cold `stchaos spectrum lorenz63` process with a warm compile
     cache, median of 3;
  3. the plain alternative: scipy.integrate.solve_ivp (RK45, rtol = atol =
     1e-9) on the 12 variational equations, QR every 0.1 time units, at
     T = 1e3 (it is slow), compared per unit of averaging time.
Accuracy of each against Sprott's reference (0.9056, 0, -14.5723).

    .venv/bin/python benchmarks/bench_lorenz63.py
"""

import json
import statistics
import subprocess
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

from stchaos import lyapunov_spectrum

REF = np.array([0.9056, 0.0, -14.5723])
SIGMA, RHO, BETA = 10.0, 28.0, 8.0 / 3.0


def variational(t, s):
    x, y, z = s[:3]
    V = s[3:].reshape(3, 3)
    J = np.array([[-SIGMA, SIGMA, 0.0], [RHO - z, -1.0, -x], [y, x, -BETA]])
    return np.concatenate([[SIGMA * (y - x), x * (RHO - z) - y, x * y - BETA * z], (J @ V).ravel()])


def scipy_spectrum(t_total, tau=0.1, t_transient=100.0):
    y = solve_ivp(lambda t, s: variational(t, np.concatenate([s, np.eye(3).ravel()]))[:3],
                  (0, t_transient), [1.0, 1.0, 20.0], rtol=1e-9, atol=1e-9).y[:, -1]
    V = np.eye(3)
    sums = np.zeros(3)
    for _ in range(int(round(t_total / tau))):
        sol = solve_ivp(variational, (0, tau), np.concatenate([y, V.ravel()]), rtol=1e-9, atol=1e-9)
        s = sol.y[:, -1]
        y = s[:3]
        V, R = np.linalg.qr(s[3:].reshape(3, 3))
        sums += np.log(np.abs(np.diag(R)))
    return sums / t_total


def main():
    lyapunov_spectrum("lorenz63", t_total=10.0)  # load / compile kernels
    warm = []
    for seed in range(5):
        t0 = time.perf_counter()
        res = lyapunov_spectrum("lorenz63", t_total=1e4, dt=0.01, seed=seed)
        warm.append(time.perf_counter() - t0)
    cold = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "stchaos", "spectrum", "lorenz63", "--quiet", "--json"],
                       check=True, capture_output=True)
        cold.append(time.perf_counter() - t0)
    t_sc = 1e3
    t0 = time.perf_counter()
    lam_sc = scipy_spectrum(t_sc)
    scipy_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    res_short = lyapunov_spectrum("lorenz63", t_total=t_sc, dt=0.01, seed=0)
    ours_short = time.perf_counter() - t0
    report = {
        "stchaos_T1e4_median_s": statistics.median(warm),
        "stchaos_T1e4_runs_s": warm,
        "cold_process_median_s": statistics.median(cold),
        "stchaos_exponents_T1e4": res.exponents.tolist(),
        "stchaos_max_error_T1e4": float(np.max(np.abs(res.exponents - REF))),
        "scipy_T1e3_s": scipy_s,
        "stchaos_T1e3_s": ours_short,
        "scipy_exponents_T1e3": lam_sc.tolist(),
        "scipy_max_error_T1e3": float(np.max(np.abs(lam_sc - REF))),
        "stchaos_max_error_T1e3": float(np.max(np.abs(res_short.exponents - REF))),
        "speedup_vs_scipy_per_unit_time": (scipy_s / t_sc) / (statistics.median(warm) / 1e4),
    }
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
