"""Benchmark: the time the chaos test adds to ``stchaos estimate``, at 10^4 and 10^5 samples.

For Lorenz-63 x (dt = 0.01, stchaos's RK4, after a transient of t = 100),
Hénon x and white noise (the dearest case: the dimension search on each
surrogate runs through every dimension), at each length: the default Rosenstein estimate (with its
neighbouring embeddings for the systematic uncertainty), then the chaos test
as ``stchaos estimate`` runs it (the embedding chosen on the tested series
and again on each surrogate) with the default 39 IAAFT surrogates (of at
most the first 16384 samples: analysis.chaos_test.MAX_TEST_SAMPLES), split
into making the surrogates, choosing one surrogate's embedding, and
computing the statistic on one series. One run each (the machine is shared; the figures are what one
call costs, not a best of several).

    PYTHONPATH=. .venv/bin/python benchmarks/bench_chaos_test.py [--lengths 10000,100000]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from analysis import chaos_test as ct
from analysis.rosenstein import rosenstein
from analysis.surrogates import iaaft
from analysis.validation import EstimatorFailure
from solvers.schemes import make_stepper
from stchaos.models.systems import get_system


def lorenz_x(n, dt=0.01, seed=0):
    system = get_system("lorenz63")
    stepper = make_stepper("rk4", system.kernels, dt)
    y = system.initial_state(np.random.default_rng(seed))
    stepper.advance(y, int(100 / dt))
    out = np.empty(n)
    for i in range(n):
        out[i] = y[0]
        stepper.advance(y, 1)
    return out, dt


def henon_x(n):
    x, y = 0.1, 0.1
    out = np.empty(n + 100)
    for i in range(out.size):
        x, y = 1.0 - 1.4 * x * x + y, 0.3 * x
        out[i] = x
    return out[100:], None


def white_noise(n, seed=0):
    return np.random.default_rng(seed).standard_normal(n), None


def measure(x, dt) -> dict:
    t0 = time.perf_counter()
    try:
        res, error = rosenstein(x, dt=dt), None
    except EstimatorFailure as err:  # white noise: no embedding dimension; the test still runs, as in the CLI
        res, error = None, str(err)
    t_est = time.perf_counter() - t0
    t0 = time.perf_counter()
    # as `stchaos estimate` runs it: the embedding chosen on the tested series and again on each surrogate
    test = ct.chaos_test(x, None if res is None else res.exponent, None if res is None else res.uncertainty,
                         estimate_error=error, seed=0)
    t_test = time.perf_counter() - t0
    # the parts of the test, again, separately (on the samples the test uses)
    a, b = test.surrogates["end_matched"]
    t0 = time.perf_counter()
    surr = iaaft(x[a:b], ct.N_SURROGATES, np.random.default_rng(0))
    t_surr = time.perf_counter() - t0
    s = test.statistic
    t0 = time.perf_counter()
    ct.fallback_embedding(surr.values[0])
    t_choice = time.perf_counter() - t0
    t0 = time.perf_counter()
    ct.prediction_error(x[a:b], s["dim"], s["delay"], s["horizon"], theiler=s["theiler"])
    t_stat = time.perf_counter() - t0
    return {"n": int(x.size), "estimate_s": t_est, "chaos_test_s": t_test, "surrogates_s": t_surr,
            "embedding_choice_per_surrogate_s": t_choice,
            "statistic_per_series_s": t_stat, "iaaft_iterations_max": int(surr.iterations.max()),
            "verdict": test.verdict, "p_value": test.p_value, "exponent": None if res is None else res.exponent,
            "uncertainty": None if res is None else res.uncertainty, "dim": s["dim"], "delay": s["delay"],
            "theiler": s["theiler"]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lengths", default="10000,100000")
    args = ap.parse_args(argv)
    out = {"n_surrogates": ct.N_SURROGATES, "max_references": ct.MAX_REFERENCES, "runs": []}
    for n in (int(v) for v in args.lengths.split(",")):
        for name, make in (("lorenz63 x", lorenz_x), ("henon x", henon_x), ("white noise", white_noise)):
            x, dt = make(n)
            r = {"series": name, **measure(x, dt)}
            out["runs"].append(r)
            print(f"# {name:10s} n={n:>6d}: estimate {r['estimate_s']:6.1f} s, chaos test {r['chaos_test_s']:6.1f} s "
                  f"(surrogates {r['surrogates_s']:.1f} s, embedding choice "
                  f"{r['embedding_choice_per_surrogate_s']:.2f} s and "
                  f"statistic {r['statistic_per_series_s']:.2f} s per series), "
                  f"{r['verdict']}", flush=True)
    print(json.dumps(out, allow_nan=False))


if __name__ == "__main__":
    main()
