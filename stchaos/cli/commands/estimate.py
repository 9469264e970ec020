"""``stchaos estimate FILE``: Lyapunov exponents of a measured series (Rosenstein, Kantz, or the spectrum).

Every estimate comes with a chaos test by default (:mod:`analysis.chaos_test`:
IAAFT surrogates, then the exponent's interval); its verdict is printed
first. A verdict that the series is not chaotic is a result (exit 0), also
when the estimator found nothing to estimate (white noise has no embedding
dimension): then ``max_exponent`` is null and ``estimate_error`` says why.
"""

from __future__ import annotations

import json
import time

from stchaos.errors import InputError
from stchaos.cli.common import finite_float, integer, json_safe, print_verdict, seed_number

METHODS = ("rosenstein", "kantz", "spectrum")


def _region(text):
    import argparse

    start, sep, stop = text.partition(":")
    try:
        if not sep:
            raise ValueError
        return int(start), int(stop)
    except ValueError:
        raise argparse.ArgumentTypeError(f"takes START:STOP steps, got {text!r}") from None


def register(sub):
    p = sub.add_parser(
        "estimate", help="Lyapunov exponents of a time series in a file",
        description="Largest Lyapunov exponent (Rosenstein, Kantz) or the spectrum (local linear fits, "
                    "Sano-Sawada / TISEAN lyap_spec) of a series read from CSV, NPY or HDF5. Exponents are per "
                    "time unit when the sampling interval is known (file attributes, a time column, or --dt), "
                    "else per sample.")
    p.add_argument("file", help="CSV / text, .npy or .h5 file")
    p.add_argument("--column", metavar="C",
                   help="column name or 0-based index (the spectrum takes several, comma-separated; "
                        "default: every column that is not time)")
    p.add_argument("--dataset", metavar="PATH", help="HDF5 dataset path (default: the file's only data set)")
    p.add_argument("--dt", type=finite_float, help="sampling interval (overrides the file; default: the file's, "
                                                   "else exponents per sample)")
    p.add_argument("--method", choices=METHODS, default="rosenstein", help="estimator (default rosenstein)")
    p.add_argument("--dim", type=integer, metavar="M", help="embedding dimension (default: false nearest neighbours "
                   "for one series, 1 for several)")
    p.add_argument("--delay", type=integer, metavar="TAU", help="embedding delay in samples (default: autocorrelation "
                   "1/e for one series, 1 for several)")
    p.add_argument("--theiler", type=integer, metavar="W", help="Theiler window in samples (default: the mean period "
                   "for rosenstein/kantz, 0 for spectrum)")
    p.add_argument("--dim-method", choices=("fnn", "cao"), default="fnn", help="automatic dimension (default fnn)")
    p.add_argument("--delay-method", choices=("autocorrelation", "mutual_information"),
                   help="automatic delay (default: autocorrelation for rosenstein/kantz; for spectrum the earlier "
                        "of the mutual information's first minimum and the autocorrelation's 1/e lag)")
    p.add_argument("--horizon", type=integer, metavar="K", help="rosenstein/kantz: steps followed (default: until the "
                   "curve saturates)")
    p.add_argument("--fit-region", type=_region, metavar="START:STOP", help="rosenstein/kantz: steps fitted "
                   "(default: the automatic linear region)")
    p.add_argument("--eps", type=finite_float, help="kantz: neighbourhood radius (default: automatic)")
    p.add_argument("--step", type=integer, help="spectrum: samples per fitted tangent map (default: the delay)")
    p.add_argument("--neighbours", type=integer, metavar="K", help="spectrum: neighbours per local fit "
                   "(default max(30, 2 (D + 1)))")
    p.add_argument("--surrogates", type=integer, default=39, metavar="N",
                   help="IAAFT surrogates of the chaos test (default 39: p >= 1/40)")
    p.add_argument("--no-chaos-test", action="store_true", help="estimate only, without the surrogate test")
    p.add_argument("--seed", type=seed_number, default=0, help="seed (>= 0) of the surrogates (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=run)


def _options(series, args) -> dict:
    """The estimator's keyword arguments from the command line."""
    opts = dict(dt=series.dt, dim=args.dim, delay=args.delay, dim_method=args.dim_method)
    if args.method == "spectrum":
        return dict(opts, delay_method=args.delay_method, step=args.step, neighbours=args.neighbours,
                    theiler=0 if args.theiler is None else args.theiler)
    data = series.data
    if data.ndim == 2 and data.shape[1] > 1 and args.column is None:
        raise InputError(f"{series.source} has {data.shape[1]} columns; {args.method} takes one: "
                         "choose it with --column")
    opts.update(delay_method=args.delay_method or "autocorrelation", theiler=args.theiler, horizon=args.horizon,
                fit_region=args.fit_region)
    if args.method == "kantz":
        opts["eps"] = args.eps
    return opts


def estimate(series, args) -> dict:
    """Run the chosen estimator (and by default the chaos test) on ``series``; the JSON dict.

    ``series`` is a :class:`stchaos.storage.series.Series`.
    """
    from analysis.chaos_test import estimate_with_test
    from analysis.validation import DataError

    if not args.no_chaos_test and args.surrogates < 1:
        raise InputError(f"--surrogates {args.surrogates}: the chaos test needs at least 1 surrogate "
                         "(39 by default); to skip the test, use --no-chaos-test")
    opts = _options(series, args)
    t0 = time.perf_counter()
    try:
        if args.no_chaos_test:
            res, error, test = _estimator(args.method)(series.data, **opts), None, None
        else:
            tested = estimate_with_test(series.data, args.method, n_surrogates=args.surrogates, seed=args.seed,
                                        **opts)
            res, error, test = tested.result, tested.error, tested.chaos_test
    except DataError as err:
        raise InputError(str(err)) from None
    wall = time.perf_counter() - t0
    units = "per sample" if series.dt is None else "per time unit"
    n_points = int(series.data.shape[0])
    out = {"method": args.method}
    if res is None:
        params = {"dt": 1.0 if series.dt is None else series.dt}
        if args.method == "spectrum":
            out.update(max_exponent=None, exponents=None, uncertainty=None, uncertainty_statistical=None,
                       uncertainty_systematic=None, exponents_uncertainty=None,
                       exponents_uncertainty_statistical=None, systematic=None, time_reversal=None,
                       n_positive=None, kaplan_yorke_dimension=None, fit_rms=None)
        else:
            out.update(max_exponent=None, uncertainty=None, uncertainty_statistical=None,
                       uncertainty_systematic=None, systematic=None, fit_region=None, fit_r2=None, saturated=None)
        interval, warnings = None, [f"no estimate: {error}"]
    elif args.method == "spectrum":
        params = res.parameters
        u = float(res.uncertainty[0])
        out.update(max_exponent=res.max_exponent, exponents=res.exponents, uncertainty=u,
                   uncertainty_statistical=float(res.stderr[0]),
                   uncertainty_systematic=float(res.uncertainty_systematic[0]), exponents_uncertainty=res.uncertainty,
                   exponents_uncertainty_statistical=res.stderr, systematic=res.systematic,
                   time_reversal=res.time_reversal, n_positive=res.n_positive,
                   kaplan_yorke_dimension=res.kaplan_yorke_dimension, fit_rms=res.fit_rms)
        z = 2.0
        interval = [res.max_exponent - z * u, res.max_exponent + z * u]
        warnings = []
        n_points = res.n_points
    else:
        params = res.parameters
        out.update(max_exponent=res.exponent, uncertainty=res.uncertainty,
                   uncertainty_statistical=res.uncertainty_statistical,
                   uncertainty_systematic=res.uncertainty_systematic, systematic=res.systematic,
                   fit_region=list(res.fit_region), fit_r2=res.fit.r2, saturated=res.saturated)
        interval, warnings = list(res.interval), list(res.warnings)
        n_points = res.n_points
    if test is not None and test.verdict != "chaotic" and args.method == "spectrum" and res is not None \
            and res.n_positive > 0:
        warnings.append(f"n_positive={res.n_positive} counts exponents beyond 2 uncertainties; the chaos test's verdict "
                        f"is '{test.verdict}': they are no evidence of chaos")
    if test is not None:
        warnings += test.warnings
    out.update(interval=interval, estimate_error=error, warnings=warnings,
               chaos_test=None if test is None else test.to_dict(),
               parameters_used={**params, "dt_source": series.dt_source, "source": series.source},
               n_points=n_points, wall_s=wall, units=units)
    return json_safe(out)


def _estimator(method: str):
    if method == "spectrum":
        from analysis.local_linear_spectrum import lyapunov_spectrum_from_data

        return lyapunov_spectrum_from_data
    if method == "kantz":
        from analysis.kantz import kantz

        return kantz
    from analysis.rosenstein import rosenstein

    return rosenstein


def print_estimate(d: dict) -> None:
    p = d["parameters_used"]
    print_verdict(d["chaos_test"])
    print(f"{d['method']}: {p['source']}, {d['n_points']} points, {d['wall_s']:.2f} s")
    if d["max_exponent"] is None:
        print(f"no estimate: {d['estimate_error']}")
        return
    print(f"embedding: dim {p['dim']} ({p['dim_choice']}), delay {p['delay']} ({p['delay_choice']})")
    print(f"sampling interval: {p['dt']:g} ({p['dt_source']})")
    if d["method"] == "spectrum":
        rev = d["time_reversal"] or {}
        print(f"{'i':>4s} {'exponent':>14s} {'uncertainty':>11s} {'statistical':>11s} {'reversed':>10s}   ({d['units']})")
        for i, (lam, err, stat) in enumerate(zip(d["exponents"], d["exponents_uncertainty"],
                                                 d["exponents_uncertainty_statistical"]), 1):
            back = f"{rev['exponents'][i - 1]:10.4g}{'' if rev['confirmed'][i - 1] else ' (not confirmed)'}" \
                if "confirmed" in rev else ""
            print(f"{i:4d} {lam:14.6f} {err:11.2g} {stat:11.2g} {back}")
        ky = d["kaplan_yorke_dimension"]
        print(f"positive: {d['n_positive']}   Kaplan-Yorke dimension: {'none' if ky is None else f'{ky:.4g}'}   "
              f"neighbours {p['neighbours']}, step {p['step']}, theiler {p['theiler']}")
    else:
        a, b = d["fit_region"]
        print(f"theiler window {p['theiler']} ({p['theiler_choice']}), horizon {p['horizon']}")
        print(f"fit region: steps {a} to {b} ({p['fit_region_choice']}), r^2 {d['fit_r2']:.4f}")
        print(f"largest exponent: {d['max_exponent']:.6g} +- {d['uncertainty']:.2g} ({d['units']}; statistical "
              f"{d['uncertainty_statistical']:.2g}, systematic {d['uncertainty_systematic']:.2g} from the fit region, "
              "the embedding and the neighbourhood)")


def print_warnings(warnings) -> None:
    """One line on stderr per warning, in the words of the command line."""
    from stchaos.cli import warn

    warn("estimate", warnings)


def run(args) -> int:
    from stchaos.storage.series import read_series

    if args.method != "spectrum" and args.column is not None and "," in str(args.column):
        raise InputError(f"{args.method} takes one column; several (--column {args.column}) need --method spectrum")
    series = read_series(args.file, column=args.column, dataset=args.dataset, dt=args.dt,
                         multi=args.method == "spectrum")
    d = estimate(series, args)
    print_warnings(d["warnings"])
    if args.json:
        print(json.dumps(d, allow_nan=False))
    else:
        print_estimate(d)
    return 0
