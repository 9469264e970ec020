"""``stchaos cost TARGET --knob NAME=V1,V2,...``: error of the leading exponents against wall time."""

import json

from stchaos.cli.common import (INITIAL_HELP, INITIAL_METAVAR, NUMERICS_DEFAULT, Progress, finite_float, integer,
                                parse_set, seed_number)


def register(sub):
    p = sub.add_parser("cost", help="what accuracy costs in time, knob by knob",
                       description="Vary each knob on its own around the base settings; report the error of "
                                   "the leading exponents against a reference and the wall time, side by side, "
                                   "with the Pareto front.")
    p.add_argument("target", help="system or scene")
    p.add_argument("--knob", action="append", required=True, metavar="NAME=V1,V2,...",
                   help="dt, n, order, scheme, qr_time (a time) or qr_every (steps), t_total, exponents, or any "
                        "parameter (repeatable)")
    p.add_argument("--reference", default="auto", metavar="auto|FILE.json",
                   help="auto: the finest value of every knob (checked with a second seed); or a JSON file "
                        "with 'exponents' (e.g. from stchaos spectrum --json)")
    p.add_argument("--ensemble", type=integer, metavar="N",
                   help="with --reference auto: the reference is an ensemble of N independent members at the finest "
                        "settings, its uncertainty the pooled honest error (default: one run checked with a "
                        "second seed)")
    p.add_argument("--workers", type=integer, metavar="W",
                   help="with --ensemble: worker processes of the embedded dask cluster (default: the cores)")
    p.add_argument("--leading", type=integer, default=1, metavar="K", help="exponents the error covers (default 1)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="base parameter or numerics entry (repeatable; default: none)")
    p.add_argument("--dt", type=finite_float, help=f"base time step {NUMERICS_DEFAULT}")
    p.add_argument("--t-total", type=finite_float, metavar="T", help=f"base averaging time {NUMERICS_DEFAULT}")
    p.add_argument("--t-transient", type=finite_float, metavar="T", help=f"base state transient {NUMERICS_DEFAULT}")
    p.add_argument("--t-align", type=finite_float, metavar="T", help=f"base tangent transient {NUMERICS_DEFAULT}")
    p.add_argument("--exponents", type=integer, metavar="K", help=f"base number of exponents {NUMERICS_DEFAULT}")
    p.add_argument("--seed", type=seed_number, default=0, help="seed (>= 0) of every run (default 0)")
    p.add_argument("--initial", metavar=INITIAL_METAVAR,
                   help=INITIAL_HELP.replace("start from", "every run starts from") + "; remapped conservatively "
                        "where a knob changes n")
    p.add_argument("--plot", metavar="FILE.png", help="error against time with the Pareto front (default: no picture)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    from stchaos import storage
    from stchaos.plots.cost import plot_cost
    from stchaos.cli.parsing import parse_knob
    from stchaos.run.cost import accuracy_cost

    if args.plot:
        storage.check_writable(args.plot)
    knobs = dict(parse_knob(k) for k in args.knob)
    progress = Progress.for_args(args)
    try:
        d = accuracy_cost(args.target, parse_set(args.set), knobs=knobs, reference=args.reference,
                          leading=args.leading, seed=args.seed, progress=progress, dt=args.dt,
                          t_total=args.t_total, t_transient=args.t_transient, t_align=args.t_align,
                          exponents=args.exponents, ensemble=args.ensemble, workers=args.workers,
                          initial_state=storage.last_state(args.initial) if args.initial else None)
    finally:
        progress.close()
    if args.plot:
        plot_cost(d, args.plot)
    if args.json:
        print(json.dumps(d, allow_nan=False))
        return 0
    ref = d["reference"]
    print(f"{d['target']}: reference {ref['kind']}; lambda = {', '.join(f'{v:.6g}' for v in ref['exponents'][:d['leading']])}"
          + (f"; {ref['check']}" if "check" in ref else ""))
    print(f"{'knob':>10s} {'value':>10s} {'error':>11s} {'wall_s':>8s}  pareto")
    for r in d["rows"]:
        error = f"{r['error']:11.3g}" if r["error"] is not None else f"{'failed':>11s}"
        print(f"{r['knob']:>10s} {str(r['value']):>10s} {error} {r['wall_s']:8.3f}  {'*' if r['pareto'] else ''}")
    return 0
