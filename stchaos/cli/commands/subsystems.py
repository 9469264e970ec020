"""``stchaos subsystems FILE.h5``: spectra of windows of s adjacent sites of a field, and their scaling with s."""

from __future__ import annotations

import json
import sys
import os
import time

from stchaos.errors import InputError
from stchaos.cli.common import (INITIAL_HELP, INITIAL_METAVAR, NUMERICS_DEFAULT, add_qr_arguments, finite_float,
                                integer, json_safe, seed_number, subsystem_sizes)


def register(sub):
    p = sub.add_parser(
        "subsystems", help="subsystem Lyapunov spectra of a space-time field",
        description="Split a (time, space) field into windows of s adjacent sites, estimate each window's "
                    "Lyapunov spectrum from the data (local linear fits, TISEAN lyap_spec), at several "
                    "placements, and fit the number of positive exponents and the largest exponent against s.")
    p.add_argument("file", help="HDF5 file: what 'stchaos simulate' writes, or any file with a (time, space) "
                                "dataset (spectra from the data); or a scene or system name (spectra from the "
                                "tangent dynamics truncated to each window)")
    p.add_argument("--field", default="rho", help="field of a simulation file (default rho)")
    p.add_argument("--dataset", metavar="PATH", help="any (time, space) dataset (overrides --field; default: none)")
    p.add_argument("--sizes", type=subsystem_sizes, default=[1, 2, 4, 8, 16], metavar="S1,S2,...",
                   help="window sizes in sites (default 1,2,4,8,16)")
    p.add_argument("--placements", type=integer, default=4, metavar="P", help="windows per size (default 4)")
    p.add_argument("--dt", type=finite_float, help="time between rows (default: save_every or the spacing of t; "
                                                   "with a scene or system: its time step)")
    p.add_argument("--skip", type=integer, default=0, metavar="N", help="leave out the first N rows (a transient)")
    p.add_argument("--no-wrap", action="store_true", help="the domain is not periodic: windows do not wrap around")
    p.add_argument("--dim", type=integer, default=1, metavar="M", help="delays per site (default 1: no embedding)")
    p.add_argument("--delay", type=integer, default=1, metavar="TAU", help="delay in samples (default 1)")
    p.add_argument("--step", type=integer, default=1, help="samples per fitted tangent map (default 1)")
    p.add_argument("--neighbours", type=integer, metavar="K", help="neighbours per local fit (default max(30, 2 (D + 1)))")
    p.add_argument("--theiler", type=integer, default=0, metavar="W", help="Theiler window in samples (default 0)")
    p.add_argument("--plot", metavar="FILE.png", help="draw both scalings against s (default: no picture)")
    p.add_argument("--surrogates", type=integer, default=39, metavar="N",
                   help="from data: multivariate IAAFT surrogates of the chaos test of the largest windows "
                        "(default 39: p >= 1/40)")
    p.add_argument("--no-chaos-test", action="store_true", help="from data: spectra only, without the surrogate test")
    tg = p.add_argument_group("tangent dynamics (when FILE is a scene or system)")
    tg.add_argument("--set", action="append", metavar="NAME=VALUE",
                    help="override a parameter or numerics entry (repeatable; default: none)")
    tg.add_argument("--exponents", type=integer, metavar="K", help="exponents per window (default: all)")
    tg.add_argument("--t-total", type=finite_float, metavar="T", help=f"averaging time per window {NUMERICS_DEFAULT}")
    tg.add_argument("--t-transient", type=finite_float, metavar="T", help=f"state transient {NUMERICS_DEFAULT}")
    tg.add_argument("--t-align", type=finite_float, metavar="T", help=f"tangent transient {NUMERICS_DEFAULT}")
    add_qr_arguments(tg)
    tg.add_argument("--seed", type=seed_number, help="seed (>= 0) of the initial state, or from data of the "
                                                      "surrogates (default: the scene's, else 0)")
    tg.add_argument("--initial", metavar=INITIAL_METAVAR, help=INITIAL_HELP)
    tg.add_argument("--rescaled-plot", metavar="FILE.png",
                    help="subsystem spectra against j/s on one plot (default: no picture)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=run)


def _fit(f):
    return None if f is None else f.to_dict()


def to_dict(res, series, wall: float, skip: int = 0, test=None) -> dict:
    """The JSON contract of ``stchaos subsystems --json`` (from data; ``test``: the chaos test or None)."""
    units = "per sample" if series.dt is None else "per time unit"
    return json_safe({
        "sizes": res.sizes,
        "placements": [p.tolist() for p in res.placements],
        "spectra": [s.tolist() for s in res.spectra],
        "spectra_stderr": [e.tolist() for e in res.stderr],
        "n_positive": {"mean": res.n_positive_mean, "spread": res.n_positive_spread, "values": res.n_positive},
        "max_exponent": {"mean": res.max_exponent_mean, "spread": res.max_exponent_spread,
                         "values": res.max_exponent},
        "fits": {"n_positive": _fit(res.fit_n_positive), "max_exponent": _fit(res.fit_max_exponent)},
        "parameters_used": {**res.parameters, "dt_source": series.dt_source, "source": series.source,
                            "skipped_rows": skip},
        "units": units,
        "n_points": int(res.parameters["n_times"]),
        "wall_s": wall,
        "chaos_test": None if test is None else test.to_dict(),
    })


def print_table(d: dict, header: str | None = None) -> None:
    p = d["parameters_used"]
    print(header or f"subsystems of {p['source']}: {p['n_times']} times x {p['n_sites']} sites, "
          f"{p['placements']} placements, {d['wall_s']:.1f} s; dt {p['dt']:g} ({p['dt_source']})")
    print(f"{'s':>4s} {'positive':>10s} {'spread':>8s} {'largest':>12s} {'spread':>9s}   ({d['units']})")
    for i, s in enumerate(d["sizes"]):
        print(f"{s:4d} {d['n_positive']['mean'][i]:10.2f} {d['n_positive']['spread'][i]:8.2f} "
              f"{d['max_exponent']['mean'][i]:12.5g} {d['max_exponent']['spread'][i]:9.2g}")
    for key in ("n_positive", "max_exponent"):
        f = d["fits"][key]
        if f is not None:
            err = "nan" if f["slope_stderr"] is None else f"{f['slope_stderr']:.2g}"
            print(f"fit {key} = {f['slope']:.4g} (+- {err}) s + {f['intercept']:.4g}, r^2 {f['r2']:.3f}")


def run(args) -> int:
    from analysis.subsystems import subsystem_spectra, subsystems_chaos_test
    from analysis.validation import DataError

    from stchaos.storage import check_writable
    from stchaos.storage.series import read_field

    for path in (args.plot, args.rescaled_plot):
        if path:
            check_writable(path)
    if _is_model(args.file):
        return _run_tangent(args)
    if not args.file.endswith((".h5", ".hdf5")) and not os.path.exists(args.file):
        from stchaos.errors import did_you_mean
        from stchaos.models.scenes import scene_names
        from stchaos.models.systems import SYSTEMS

        hint = did_you_mean(args.file, [*scene_names(), *SYSTEMS])
        raise InputError(f"{args.file} is neither a file nor a scene or system{hint}")
    if not args.no_chaos_test and args.surrogates < 1:
        raise InputError(f"--surrogates {args.surrogates}: the chaos test needs at least 1 surrogate "
                         "(39 by default); to skip the test, use --no-chaos-test")
    series = read_field(args.file, field=args.field, dataset=args.dataset, dt=args.dt)
    if args.skip:
        if not 0 <= args.skip < series.data.shape[0] - 1:
            raise InputError(f"--skip {args.skip} leaves no rows of the {series.data.shape[0]} in {series.source}")
        series.data = series.data[args.skip:]
    t0 = time.perf_counter()
    try:
        res = subsystem_spectra(series.data, args.sizes, placements=args.placements, dt=series.dt,
                                periodic=not args.no_wrap, dim=args.dim, delay=args.delay, step=args.step,
                                neighbours=args.neighbours, theiler=args.theiler)
        test = None if args.no_chaos_test else subsystems_chaos_test(
            series.data, res, n_surrogates=args.surrogates, seed=0 if args.seed is None else args.seed)
    except DataError as err:
        raise InputError(str(err)) from None
    d = to_dict(res, series, time.perf_counter() - t0, args.skip, test)
    if test is not None:
        for w in test.warnings:
            print(f"stchaos subsystems: warning: {w}", file=sys.stderr)
        if test.verdict != "chaotic":
            print(f"stchaos subsystems: warning: the chaos test's verdict is '{test.verdict}' ({test.reason}); the "
                  "positive counts are no evidence of chaos", file=sys.stderr)
    if args.plot:
        from stchaos.plots.subsystems import plot_subsystems

        plot_subsystems(d, args.plot)
    if args.json:
        print(json.dumps(d, allow_nan=False))
    else:
        from stchaos.cli.common import print_verdict

        print_verdict(d["chaos_test"])
        print_table(d)
    return 0


def _is_model(name: str) -> bool:
    from stchaos.models.scenes import is_scene
    from stchaos.models.systems import SYSTEMS

    return not name.endswith((".h5", ".hdf5")) and (is_scene(name) or name in SYSTEMS)


def _run_tangent(args) -> int:
    from stchaos import storage
    from stchaos.plots.subsystems import plot_rescaled, plot_subsystems
    from stchaos.run.subsystems_tangent import tangent_subsystems
    from stchaos.cli.common import Progress, parse_set

    progress = Progress.for_args(args)
    try:
        d = tangent_subsystems(args.file, parse_set(args.set), sizes=args.sizes, placements=args.placements,
                               exponents=args.exponents, dt=args.dt, t_total=args.t_total,
                               t_transient=args.t_transient, t_align=args.t_align, seed=args.seed,
                               qr_every=args.qr_every, qr_time=args.qr_time,
                               progress=progress,
                               initial_state=storage.last_state(args.initial) if args.initial else None)
    finally:
        progress.close()
    from stchaos.cli import warn

    warn("subsystems", d.get("warnings"))  # the windows' convergence diagnostics (settings named as keywords)
    if args.plot:
        plot_subsystems(d, args.plot)
    if args.rescaled_plot:
        plot_rescaled(d, args.rescaled_plot)
    if args.json:
        print(json.dumps(json_safe(d)))
        return 0
    print_table(d, f"tangent subsystem spectra of {d['parameters_used']['source']}: "
                   f"{d['parameters_used']['n_sites']} sites, {args.placements} placements, {d['wall_s']:.1f} s")
    return 0
