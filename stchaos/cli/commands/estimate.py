"""``stchaos estimate FILE``: Lyapunov exponents of a measured series (Rosenstein, Kantz, or the spectrum)."""

from __future__ import annotations

import json
import time

from stchaos.errors import InputError
from stchaos.cli.common import finite_float, json_safe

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
    p.add_argument("--dataset", metavar="PATH", help="HDF5 dataset path")
    p.add_argument("--dt", type=finite_float, help="sampling interval (overrides the file)")
    p.add_argument("--method", choices=METHODS, default="rosenstein", help="estimator (default rosenstein)")
    p.add_argument("--dim", type=int, metavar="M", help="embedding dimension (default: false nearest neighbours "
                   "for one series, 1 for several)")
    p.add_argument("--delay", type=int, metavar="TAU", help="embedding delay in samples (default: autocorrelation "
                   "1/e for one series, 1 for several)")
    p.add_argument("--theiler", type=int, metavar="W", help="Theiler window in samples (default: the mean period "
                   "for rosenstein/kantz, 0 for spectrum)")
    p.add_argument("--dim-method", choices=("fnn", "cao"), default="fnn", help="automatic dimension (default fnn)")
    p.add_argument("--delay-method", choices=("autocorrelation", "mutual_information"), default="autocorrelation",
                   help="automatic delay (default autocorrelation)")
    p.add_argument("--horizon", type=int, metavar="K", help="rosenstein/kantz: steps followed (default: until the "
                   "curve saturates)")
    p.add_argument("--fit-region", type=_region, metavar="START:STOP", help="rosenstein/kantz: steps fitted "
                   "(default: the automatic linear region)")
    p.add_argument("--eps", type=finite_float, help="kantz: neighbourhood radius (default: automatic)")
    p.add_argument("--step", type=int, default=1, help="spectrum: samples per fitted tangent map (default 1)")
    p.add_argument("--neighbours", type=int, metavar="K", help="spectrum: neighbours per local fit "
                   "(default max(30, 2 (D + 1)))")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=run)


def estimate(series, args) -> dict:
    """Run the chosen estimator on ``series`` (a :class:`stchaos.storage.series.Series`); the JSON dict."""
    from analysis.validation import DataError

    data = series.data
    common = dict(dt=series.dt, dim=args.dim, delay=args.delay)
    auto = dict(dim_method=args.dim_method, delay_method=args.delay_method)
    t0 = time.perf_counter()
    try:
        if args.method == "spectrum":
            from analysis.local_linear_spectrum import lyapunov_spectrum_from_data

            res = lyapunov_spectrum_from_data(data, step=args.step, neighbours=args.neighbours,
                                              theiler=0 if args.theiler is None else args.theiler,
                                              **common, **auto)
        else:
            if data.ndim == 2 and data.shape[1] > 1 and args.column is None:
                raise InputError(f"{series.source} has {data.shape[1]} columns; {args.method} takes one: "
                                 "choose it with --column")
            opts = dict(theiler=args.theiler, horizon=args.horizon, fit_region=args.fit_region, **common, **auto)
            if args.method == "kantz":
                from analysis.kantz import kantz

                res = kantz(data, eps=args.eps, **opts)
            else:
                from analysis.rosenstein import rosenstein

                res = rosenstein(data, **opts)
    except DataError as err:
        raise InputError(str(err)) from None
    wall = time.perf_counter() - t0
    params = {**res.parameters, "dt_source": series.dt_source, "source": series.source}
    units = "per sample" if series.dt is None else "per time unit"
    out = {"method": args.method}
    if args.method == "spectrum":
        out.update(max_exponent=res.max_exponent, exponents=res.exponents, uncertainty=float(res.stderr[0]),
                   exponents_uncertainty=res.stderr, n_positive=res.n_positive,
                   kaplan_yorke_dimension=res.kaplan_yorke_dimension, fit_rms=res.fit_rms)
    else:
        out.update(max_exponent=res.exponent, uncertainty=res.uncertainty, fit_region=list(res.fit_region),
                   fit_r2=res.fit.r2, saturated=res.saturated)
    out.update(parameters_used=params, n_points=res.n_points, wall_s=wall, units=units)
    return json_safe(out)


def print_estimate(d: dict) -> None:
    p = d["parameters_used"]
    print(f"{d['method']}: {p['source']}, {d['n_points']} points, {d['wall_s']:.2f} s")
    print(f"embedding: dim {p['dim']} ({p['dim_choice']}), delay {p['delay']} ({p['delay_choice']})")
    print(f"sampling interval: {p['dt']:g} ({p['dt_source']})")
    if d["method"] == "spectrum":
        print(f"{'i':>4s} {'exponent':>14s} {'stderr':>10s}   ({d['units']})")
        for i, (lam, err) in enumerate(zip(d["exponents"], d["exponents_uncertainty"]), 1):
            print(f"{i:4d} {lam:14.6f} {err:10.2g}")
        ky = d["kaplan_yorke_dimension"]
        print(f"positive: {d['n_positive']}   Kaplan-Yorke dimension: {'none' if ky is None else f'{ky:.4g}'}   "
              f"neighbours {p['neighbours']}, step {p['step']}, theiler {p['theiler']}")
    else:
        a, b = d["fit_region"]
        print(f"theiler window {p['theiler']} ({p['theiler_choice']}), horizon {p['horizon']}")
        print(f"fit region: steps {a} to {b} ({p['fit_region_choice']}), r^2 {d['fit_r2']:.4f}"
              + ("" if d["saturated"] else "  (the curve did not saturate: try a longer --horizon)"))
        print(f"largest exponent: {d['max_exponent']:.6g} +- {d['uncertainty']:.2g} ({d['units']})")


def run(args) -> int:
    from stchaos.storage.series import read_series

    if args.method != "spectrum" and args.column is not None and "," in str(args.column):
        raise InputError(f"{args.method} takes one column; several (--column {args.column}) need --method spectrum")
    series = read_series(args.file, column=args.column, dataset=args.dataset, dt=args.dt,
                         multi=args.method == "spectrum")
    d = estimate(series, args)
    if args.json:
        print(json.dumps(d))
    else:
        print_estimate(d)
    return 0
