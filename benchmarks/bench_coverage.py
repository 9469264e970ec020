"""Benchmark: how often the stated interval of a time-series estimate covers the true exponent.

For each system and seed a series is made (its own initial state and, for
the noisy logistic map, its own noise), the estimator runs with every
choice automatic, and the interval ``exponent +- 2 uncertainty`` (about
95 %) either covers the true largest exponent or not. Reported per system
and method: the coverage (with its 95 % Wilson interval over the seeds),
the mean width of the interval, the mean exponent and its spread over the
seeds, and how many estimates failed. An honest interval covers about 95 %
of the time; much less means its uncertainty is too small.

Systems (5000 samples each) and where their true exponents come from:

- logistic map, r = 4: ln 2 (exact); clean, and with observational noise
  of standard deviation 1e-3;
- Hénon x (a = 1.4, b = 0.3): 0.41922 per iteration (J. C. Sprott, "Chaos
  and Time-Series Analysis", Oxford 2003; docs/references.md);
- Lorenz-63 x, dt = 0.01 (stchaos's RK4): 0.9056 per time unit (Sprott);
- Rössler x (a = b = 0.2, c = 5.7), sampled every 0.1 (RK4, dt 0.01):
  0.0714 per time unit (Sprott) -- the defaults were not tuned on it;
- Mackey-Glass, dx/dt = 0.2 x(t-17) / (1 + x(t-17)^10) - 0.1 x, sampled
  every time unit (Heun's method, step 0.1, the history on the same grid):
  the system and parameters of J. D. Farmer, Physica D 4, 366 (1982). Its
  exponent depends a little on the discretisation, so the truth for these
  series is computed here by tangent propagation of the same Heun scheme
  (Benettin renormalisation of the tangent history over t = 10^5: 0.0052
  per time unit) -- the defaults were not tuned on it either.

And series that are not chaotic (``--systems`` names them; they run the
chaos test, since there is no exponent to cover): iid noise, AR(1) with
phi = 0.5, 0.95 and 0.99 (``ar1_0.5``, ``ar1``, ``ar1_0.99``), a sine with
10 % noise (126 samples per period), and sin(t) + sin(sqrt(2) t) (dt
0.05). Reported: how often each verdict came out, the p-values, and for
the spectrum its n_positive; "chaotic" should never come out, and a
rejection of the linear-noise null about 5 % of the time for the linear
ones.

For the local-linear spectrum, also reported: how often the statistical
part of the uncertainty alone would have covered, its mean width, the
n_positive counts and how often time reversal confirmed the first
exponent.

``--surrogate-bias SERIES`` (``ar1``, ``ar1:PHI``, ``noise``; with
``--circular`` a circular Gaussian process of the same spectrum) measures
instead where the chaos test's statistic on the data falls among its
IAAFT and exact Fourier surrogates (:func:`surrogate_bias`; the embedding
chosen on each surrogate as the test does, or with ``--data-embedding``
the data's for all, as the test did before). With ``--periodic`` it also
computes the statistic on the periodic continuation of data and surrogates
(``chaos_test(periodic=True)``) on the same surrogates, so the two are
paired; with ``--chaos-test`` or on the not-chaotic systems, ``--periodic``
runs the chaos test that way.

Run (the full study, about an hour on 2 cores with every method):

    PYTHONPATH=. .venv/bin/python benchmarks/bench_coverage.py --seeds 20

a quick check: ``--seeds 3 --methods rosenstein``. ``--systems`` and
``--methods`` take comma-separated names; ``--chaos-test`` also tallies the
chaos test's verdicts (39 surrogates each: slower). Prints one JSON object
(``--out FILE`` also writes it).
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from analysis.chaos_test import estimate_with_test
from analysis.validation import EstimatorFailure
from solvers.schemes import make_stepper
from stchaos.models.systems import get_system

N = 5000
MG_TAU, MG_STEP = 17.0, 0.1


def logistic(seed, noise=0.0):
    rng = np.random.default_rng(seed)
    x = np.empty(N + 100)
    x[0] = rng.uniform(0.05, 0.95)
    for i in range(1, x.size):
        x[i] = 4.0 * x[i - 1] * (1.0 - x[i - 1])
    return x[100:] + noise * rng.standard_normal(N), None


def henon(seed):
    rng = np.random.default_rng(seed)
    x, y = rng.uniform(-0.1, 0.1, 2)
    out = np.empty(N + 1000)
    for i in range(out.size):
        x, y = 1.0 - 1.4 * x * x + y, 0.3 * x
        out[i] = x
    return out[1000:], None


def flow_x(name, seed, dt, every, transient):
    system = get_system(name)
    stepper = make_stepper("rk4", system.kernels, dt)
    y = system.initial_state(np.random.default_rng(seed))
    stepper.advance(y, int(round(transient / dt)))
    out = np.empty(N)
    for i in range(N):
        out[i] = y[0]
        stepper.advance(y, every)
    return out, dt * every


def _mg_f(x, y):
    return 0.2 * y / (1.0 + y ** 10) - 0.1 * x


def _mg_fy(y):
    return 0.2 * (1.0 - 9.0 * y ** 10) / (1.0 + y ** 10) ** 2


def mackey_glass(seed, n=N, every=10, transient=2000.0):
    """Heun's method on the grid of the delay (step tau / 170); a sample every ``every`` steps."""
    lag = int(round(MG_TAU / MG_STEP))
    rng = np.random.default_rng(seed)
    hist = list(0.5 + rng.uniform(0.0, 1.0, lag + 1))  # x(t - tau) .. x(t)
    h = MG_STEP
    skip = int(round(transient / h))
    out = np.empty(n)
    k = 0
    for step in range(skip + n * every):
        x, y0, y1 = hist[-1], hist[-1 - lag], hist[-lag]
        xt = x + h * _mg_f(x, y0)
        hist.append(x + 0.5 * h * (_mg_f(x, y0) + _mg_f(xt, y1)))
        hist.pop(0)
        if step >= skip and (step - skip) % every == 0:
            out[k] = hist[-1]
            k += 1
    return out, h * every


def mackey_glass_exponent(t_total=1e5, seed=0) -> float:
    """Largest exponent of the same Heun discretisation by its exact tangent (Benettin), per time unit."""
    lag = int(round(MG_TAU / MG_STEP))
    h = MG_STEP
    rng = np.random.default_rng(seed)
    x = list(0.5 + rng.uniform(0.0, 1.0, lag + 1))
    d = list(rng.standard_normal(lag + 1))
    for _ in range(int(2000 / h)):  # transient of the state
        x0, y0, y1 = x[-1], x[-1 - lag], x[-lag]
        xt = x0 + h * _mg_f(x0, y0)
        x.append(x0 + 0.5 * h * (_mg_f(x0, y0) + _mg_f(xt, y1)))
        x.pop(0)
    total, steps = 0.0, int(t_total / h)
    for step in range(1, steps + 1):
        x0, y0, y1 = x[-1], x[-1 - lag], x[-lag]
        d0, e0, e1 = d[-1], d[-1 - lag], d[-lag]
        xt = x0 + h * _mg_f(x0, y0)
        dt_ = d0 + h * (-0.1 * d0 + _mg_fy(y0) * e0)
        x.append(x0 + 0.5 * h * (_mg_f(x0, y0) + _mg_f(xt, y1)))
        d.append(d0 + 0.5 * h * (-0.1 * d0 + _mg_fy(y0) * e0 - 0.1 * dt_ + _mg_fy(y1) * e1))
        x.pop(0)
        d.pop(0)
        if step % lag == 0:
            norm = math.sqrt(sum(v * v for v in d))
            total += math.log(norm)
            d = [v / norm for v in d]
    return total / (steps * h)


def null_series(kind, seed):
    rng = np.random.default_rng(seed)
    if kind == "noise":
        return rng.standard_normal(N), None
    if kind.startswith("ar1"):  # "ar1" (phi = 0.95) or "ar1:PHI"
        phi = float(kind.partition(":")[2] or 0.95)
        burn = max(500, math.ceil(math.log(1e-6) / math.log(phi)))  # the start forgotten to 1e-6
        e = rng.standard_normal(N + burn)
        x = np.empty_like(e)
        x[0] = e[0]
        for i in range(1, e.size):
            x[i] = phi * x[i - 1] + e[i]
        return x[burn:], None
    t = 0.05 * np.arange(N) + rng.uniform(0, 100)
    if kind == "sine":
        return np.sin(t) + 0.1 * rng.standard_normal(N), 0.05
    return np.sin(t) + np.sin(np.sqrt(2.0) * t), 0.05


#: not chaotic: the verdicts are tallied (there is no exponent to cover)
NULL_SYSTEMS = {"iid_noise": "noise", "ar1": "ar1", "ar1_0.5": "ar1:0.5", "ar1_0.99": "ar1:0.99", "noisy_sine": "sine",
                "quasi_periodic": "quasi"}

SYSTEMS = {
    "logistic": (lambda s: logistic(s), math.log(2.0), "exact"),
    "logistic_noise": (lambda s: logistic(s, 1e-3), math.log(2.0), "exact (noise 1e-3)"),
    "henon": (henon, 0.41922, "Sprott 2003"),
    "lorenz_x": (lambda s: flow_x("lorenz63", s, 0.01, 1, 100.0), 0.9056, "Sprott 2003"),
    "rossler_x": (lambda s: flow_x("rossler", s, 0.01, 10, 500.0), 0.0714, "Sprott 2003"),
    "mackey_glass": (mackey_glass, None, "tangent of the same discretisation (computed here)"),
}
METHODS = ("rosenstein", "kantz", "spectrum")


def wilson(k: int, n: int, z: float = 1.96) -> list[float]:
    """95 % Wilson score interval of a binomial proportion ``k / n``."""
    if n == 0:
        return [0.0, 1.0]
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return [centre - half, centre + half]


def one(system: str, method: str, seed: int, truth: float, chaos: bool, periodic: bool = False) -> dict:
    make = SYSTEMS[system][0]
    x, dt = make(seed)
    t0 = time.perf_counter()
    try:
        if chaos:
            tested = estimate_with_test(x, method, dt=dt, seed=seed, periodic=periodic)
            res, verdict = tested.result, tested.verdict
        else:
            res, verdict = _estimator(method)(x, dt=dt), None
    except EstimatorFailure as err:
        return {"seed": seed, "failed": str(err), "wall_s": time.perf_counter() - t0}
    if res is None:
        return {"seed": seed, "failed": tested.error, "verdict": verdict, "wall_s": time.perf_counter() - t0}
    lam, u = (float(res.exponents[0]), float(res.uncertainty[0])) if method == "spectrum" else (res.exponent,
                                                                                               res.uncertainty)
    out = {"seed": seed, "exponent": lam, "uncertainty": u, "covers": bool(abs(lam - truth) <= 2 * u),
           "verdict": verdict, "wall_s": time.perf_counter() - t0}
    if method == "spectrum":
        stat = float(res.stderr[0])
        out.update(n_positive=res.n_positive, statistical=stat, covers_statistical=bool(abs(lam - truth) <= 2 * stat),
                   confirmed_by_time_reversal=(res.time_reversal or {}).get("confirmed", [None])[0])
    return out


def _estimator(method):
    if method == "spectrum":
        from analysis.local_linear_spectrum import lyapunov_spectrum_from_data

        return lyapunov_spectrum_from_data
    if method == "kantz":
        from analysis.kantz import kantz

        return kantz
    from analysis.rosenstein import rosenstein

    return rosenstein


def summary(runs: list[dict]) -> dict:
    ok = [r for r in runs if "exponent" in r]
    k = sum(r["covers"] for r in ok)
    lam = np.array([r["exponent"] for r in ok])
    out = {"n_seeds": len(runs), "n_failed": len(runs) - len(ok), "covered": k,
           "coverage": k / len(ok) if ok else None, "coverage_interval_95": wilson(k, len(ok)),
           "mean_width": float(np.mean([4 * r["uncertainty"] for r in ok])) if ok else None,
           "mean_exponent": float(lam.mean()) if ok else None,
           "spread_over_seeds": float(lam.std(ddof=1)) if lam.size > 1 else None,
           "wall_s": float(sum(r["wall_s"] for r in runs))}
    if ok and "n_positive" in ok[0]:  # the local-linear spectrum
        npos = [r["n_positive"] for r in ok]
        out.update(covered_by_statistical_part=sum(r["covers_statistical"] for r in ok),
                   mean_statistical_width=float(np.mean([4 * r["statistical"] for r in ok])),
                   n_positive={str(v): npos.count(v) for v in sorted(set(npos))},
                   confirmed_by_time_reversal=sum(bool(r["confirmed_by_time_reversal"]) for r in ok))
    verdicts = [r.get("verdict") for r in runs if r.get("verdict")]
    if verdicts:
        out["verdicts"] = {v: verdicts.count(v) for v in sorted(set(verdicts))}
    return out


def null_study(name: str, method: str, seeds: int, periodic: bool = False) -> dict:
    verdicts, rejected, wall, pvalues, npos = [], 0, 0.0, [], []
    for seed in range(seeds):
        x, dt = null_series(NULL_SYSTEMS[name], seed)
        t0 = time.perf_counter()
        tested = estimate_with_test(x, method, dt=dt, seed=seed, periodic=periodic)
        wall += time.perf_counter() - t0
        verdicts.append(tested.verdict)
        p = tested.chaos_test.p_value
        pvalues.append(p)
        if method == "spectrum":
            npos.append(None if tested.result is None else tested.result.n_positive)
        rejected += p is not None and p <= tested.chaos_test.alpha
    return {"n_seeds": seeds, "verdicts": {v: verdicts.count(v) for v in sorted(set(verdicts))},
            "rejected_null": rejected, "rejection_interval_95": wilson(rejected, seeds),
            "called_chaotic": verdicts.count("chaotic"), "p_values": pvalues, "wall_s": wall,
            **({"n_positive": {str(v): npos.count(v) for v in sorted(set(npos), key=str)}} if npos else {})}


def surrogate_bias(kind: str, seeds: int, n_surrogates: int = 39, circular: bool = False,
                   data_embedding: bool = False, periodic: bool = False) -> dict:
    """Where the data's test statistic falls among its surrogates', for a linear series (the test's null).

    Per seed: the statistic of :func:`analysis.chaos_test.chaos_test` on the
    data (end-matched, as the test does it) against IAAFT surrogates and
    against Fourier surrogates with random phases and the exact periodogram
    (no amplitude adjustment: for Gaussian data the ideal constrained
    realisations), as ``z = (data - mean) / sd`` of each. Under an exact
    null the mean z is 0. As the test does it, the embedding (delay by the
    autocorrelation, dimension by false nearest neighbours) and the Theiler
    window are chosen on the data and again on each surrogate;
    ``data_embedding=True``: the data's choice for all of them (the test
    before that change). ``circular=True`` replaces the AR(1) series by a
    circular Gaussian process with the same spectrum (coefficients drawn in
    the frequency domain), for which the Fourier surrogates are exact.
    ``periodic=True`` also computes the statistic on the periodic
    continuation (``prediction_error(periodic=True)``) of the data and of
    the same surrogates, in the same embeddings (``*_periodic`` keys). The
    ``p_*`` keys are the test's rank p-values against the IAAFT surrogates
    (the same surrogates as ``chaos_test(seed=seed)`` makes).
    """
    from scipy import fft

    from analysis import chaos_test as ct
    from analysis.surrogates import end_matched, iaaft

    def setup(y):
        dim, delay, _ = ct.fallback_embedding(y)
        return dim, delay, ct.theiler_window(y)

    def plain(y, dim, delay, theiler):
        refs = ct.default_references(y.size - dim * delay)
        return ct.prediction_error(y, dim, delay, delay, neighbours=ct.NEIGHBOURS, theiler=theiler, references=refs)

    def circ(y, dim, delay, theiler):
        return ct.prediction_error(y, dim, delay, delay, neighbours=ct.NEIGHBOURS, theiler=theiler, periodic=True)

    def stat(y, dim, delay, theiler):  # (plain, periodic) or (plain,)
        return tuple(f(y, dim, delay, theiler) for f in ((plain, circ) if periodic else (plain,)))

    z_ia, z_ft, dims, p_ia = [], [], [], []
    for seed in range(seeds):
        x, _ = null_series(kind, seed)
        rng = np.random.default_rng(seed)
        if circular:
            phi = float(kind.partition(":")[2] or 0.95)
            w = 2 * np.pi * np.arange(N // 2 + 1) / N
            c = (rng.standard_normal(w.size) + 1j * rng.standard_normal(w.size)) / np.abs(1 - phi * np.exp(-1j * w))
            c[0] = 0.0
            x = fft.irfft(c, n=N)
        a, b = end_matched(x, lag=ct.fallback_embedding(x, 1)[1])
        sub = x[a:b]
        mine = setup(sub)
        d = stat(sub, *mine)
        each = (lambda y: stat(y, *mine)) if data_embedding else (lambda y: stat(y, *setup(y)))  # noqa: E731
        v_ia = np.array([each(y) for y in iaaft(sub, n_surrogates, rng).values])  # (surrogates, variants)
        spec = fft.rfft(sub - sub.mean())
        ph = rng.uniform(0, 2 * np.pi, (n_surrogates, spec.size))
        ph[:, 0] = 0.0
        if sub.size % 2 == 0:
            ph[:, -1] = 0.0
        v_ft = np.array([each(y) for y in fft.irfft(spec * np.exp(1j * ph), n=sub.size)])
        d = np.array(d)
        z_ia.append((d - v_ia.mean(axis=0)) / v_ia.std(axis=0))
        z_ft.append((d - v_ft.mean(axis=0)) / v_ft.std(axis=0))
        p_ia.append((1 + np.sum(v_ia <= d, axis=0)) / (n_surrogates + 1))
        dims.append(mine[0])
        print(f"# {kind} seed {seed}: dim {mine[0]}, z vs IAAFT {z_ia[-1][0]:+.2f}, vs Fourier {z_ft[-1][0]:+.2f}, "
              f"p {p_ia[-1][0]:.3f}" + (f"; periodic: z {z_ia[-1][1]:+.2f}, {z_ft[-1][1]:+.2f}, p {p_ia[-1][1]:.3f}"
                                        if periodic else ""), flush=True)
    se = lambda z: float(np.std(z, ddof=1) / math.sqrt(len(z))) if len(z) > 1 else None  # noqa: E731
    out = {"series": kind, "circular": circular, "data_embedding": data_embedding, "n_seeds": seeds,
           "n_surrogates": n_surrogates, "data_dims": dims}
    for col, tail in enumerate(("", "_periodic")[:2 if periodic else 1]):
        zi, zf, pi = ([float(v[col]) for v in a] for a in (z_ia, z_ft, p_ia))
        out.update({f"mean_z_iaaft{tail}": float(np.mean(zi)), f"mean_z_iaaft{tail}_se": se(zi),
                    f"mean_z_fourier{tail}": float(np.mean(zf)), f"mean_z_fourier{tail}_se": se(zf),
                    f"rejected{tail}": sum(p <= 0.05 for p in pi), f"z_iaaft{tail}": zi, f"z_fourier{tail}": zf,
                    f"p_iaaft{tail}": pi})
    if periodic:
        diff = [a[1] - a[0] for a in z_ia]
        out.update(mean_z_iaaft_change=float(np.mean(diff)), mean_z_iaaft_change_se=se(diff))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--systems", default=",".join([*SYSTEMS, *NULL_SYSTEMS]))
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--chaos-test", action="store_true", help="also run the chaos test and tally its verdicts")
    ap.add_argument("--out", metavar="FILE.json")
    ap.add_argument("--surrogate-bias", metavar="SERIES",
                    help="instead: the chaos test's statistic on a linear series (ar1, ar1:PHI, noise) against its "
                         "IAAFT and exact Fourier surrogates (see surrogate_bias)")
    ap.add_argument("--circular", action="store_true", help="with --surrogate-bias: a circular Gaussian process")
    ap.add_argument("--data-embedding", action="store_true",
                    help="with --surrogate-bias: the data's embedding for every surrogate (the test before the change)")
    ap.add_argument("--periodic", action="store_true",
                    help="the chaos test's statistic on the periodic continuation (with --surrogate-bias: both, paired)")
    args = ap.parse_args(argv)
    if args.surrogate_bias:
        report = surrogate_bias(args.surrogate_bias, args.seeds, circular=args.circular,
                                data_embedding=args.data_embedding, periodic=args.periodic)
        text = json.dumps(report, allow_nan=False)
        if args.out:
            with open(args.out, "w") as f:
                f.write(text)
        print(text)
        return
    systems = [s for s in args.systems.split(",") if s]
    methods = [m for m in args.methods.split(",") if m]
    for name in systems:
        if name not in SYSTEMS and name not in NULL_SYSTEMS:
            ap.error(f"unknown system {name!r}; choose from {', '.join([*SYSTEMS, *NULL_SYSTEMS])}")
    for m in methods:
        if m not in METHODS:
            ap.error(f"unknown method {m!r}; choose from {', '.join(METHODS)}")
    report = {"n_samples": N, "periodic": args.periodic, "interval": "exponent +- 2 uncertainty", "systems": {}}
    for name in [s for s in systems if s in NULL_SYSTEMS]:
        report["systems"][name] = {"truth": None, "methods": {}}
        for m in methods:
            r = null_study(name, m, args.seeds, args.periodic)
            report["systems"][name]["methods"][m] = r
            print(f"# {name:15s} {m:10s} not chaotic: called chaotic {r['called_chaotic']}/{args.seeds}, null rejected "
                  f"{r['rejected_null']}/{args.seeds}, verdicts {r['verdicts']}, {r['wall_s']:.0f} s", flush=True)
    for name in [s for s in systems if s in SYSTEMS]:
        truth = SYSTEMS[name][1]
        if truth is None:  # Mackey-Glass: computed from the same discretisation
            t0 = time.perf_counter()
            truth = mackey_glass_exponent()
            print(f"# mackey_glass: true exponent {truth:.5f} per time unit ({time.perf_counter() - t0:.0f} s)",
                  flush=True)
        entry = {"truth": truth, "truth_source": SYSTEMS[name][2], "methods": {}}
        for m in methods:
            runs = [one(name, m, seed, truth, args.chaos_test, args.periodic) for seed in range(args.seeds)]
            entry["methods"][m] = {**summary(runs), "runs": runs}
            s = entry["methods"][m]
            cov = "n/a" if s["coverage"] is None else f"{s['coverage']:.2f}"
            width = "n/a" if s["mean_width"] is None else f"{s['mean_width']:.3g}"
            mean = "n/a" if s["mean_exponent"] is None else f"{s['mean_exponent']:.4g}"
            print(f"# {name:15s} {m:10s} truth {truth:.4g}: coverage {cov} ({s['covered']}/{s['n_seeds'] - s['n_failed']}),"
                  f" mean width {width}, mean {mean}, failed {s['n_failed']}, {s['wall_s']:.0f} s", flush=True)
        report["systems"][name] = entry
    text = json.dumps(report, allow_nan=False)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)
    print(text)


if __name__ == "__main__":
    main()
