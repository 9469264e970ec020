"""``stchaos bifurcation SYSTEM --vary NAME=START:STOP:STEP``: maxima, largest exponent, Hopf points."""

import argparse
import json

from stchaos.errors import InputError
from stchaos.cli.common import Progress, finite_float, fmt, integer, parse_set, seed_number


def register(sub):
    p = sub.add_parser(
        "bifurcation", help="bifurcation diagram: maxima, largest exponent, Hopf points along one parameter",
        description="For each value of one parameter: the local maxima of a state variable after a transient "
                    "(maps: the iterates) from several seeded initial states, the largest Lyapunov exponent, "
                    "runaways; and the Hopf points of the origin from the eigenvalues of its Jacobian.")
    p.add_argument("system", help="system name (see 'stchaos systems')")
    p.add_argument("--vary", required=True, metavar="NAME=START:STOP:STEP", help="parameter and its values (STOP included)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override another parameter (repeatable; default: none)")
    p.add_argument("--observable", metavar="NAME", help="state variable whose maxima are recorded (default: the first)")
    p.add_argument("--n-initial", type=integer, default=3, metavar="N",
                   help="seeded initial states per value (default 3)")
    # --initial names a file of a state in spectrum and simulate; here it once was the count: refused with a pointer
    p.add_argument("--initial", dest="initial_file", metavar="FILE", help=argparse.SUPPRESS)
    p.add_argument("--init-scale", type=finite_float, default=1.0, metavar="S",
                   help="multiply the system's random initial states by S (default 1)")
    p.add_argument("--continue", dest="continuation", action="store_true",
                   help="start each value from the final states of the previous one (follow branches)")
    p.add_argument("--seed", type=seed_number, default=0,
                   help="seed (>= 0) of the initial states and tangent vectors (default 0)")
    p.add_argument("--dt", type=finite_float, help="time step (default: system's)")
    p.add_argument("--t-transient", type=finite_float, metavar="T", help="transient before recording (default: system's)")
    p.add_argument("--t-record", type=finite_float, metavar="T", help="recording time for the maxima (default: half the transient)")
    p.add_argument("--t-lyapunov", type=finite_float, metavar="T",
                   help="averaging time of the largest exponent; 0 skips it (default: a quarter of the system's t-total)")
    p.add_argument("--sample-every", type=integer, metavar="M", help="steps between samples of the observable (default 1)")
    p.add_argument("--runaway", type=finite_float, default=1e6, metavar="X",
                   help="a state component beyond X counts as a runaway (default 1e6)")
    p.add_argument("--plot", metavar="FILE.png", help="write the diagram as a PNG (default: no picture)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def print_result(res) -> None:
    d = res.to_dict()
    print(f"{d['system']}: {len(d['values'])} values of {d['parameter']}, maxima of {d['observable']}, "
          f"{res.numerics['n_initial']} initial states each, {d['wall_s']:.1f} s")
    print(f"{d['parameter']:>12s} {'states':>24s} {'distinct maxima':>16s} {'max exponent':>13s} {'stderr':>8s} "
          f"{'chaotic':>8s}")
    for i, value in enumerate(d["values"]):
        kinds = ",".join({"oscillation": "osc", "fixed point": "fix", "runaway": "RUN"}[s] for s in d["status"][i])
        distinct = ",".join(str(n) for n in d["n_distinct_maxima"][i])
        chaotic = {True: "yes", False: "no", None: "-"}[d["chaotic"][i]]
        print(f"{value:12.6g} {kinds:>24s} {distinct:>16s} {fmt(d['max_exponent'][i]):>13s} "
              f"{fmt(d['max_exponent_stderr'][i]):>8s} {chaotic:>8s}")
    print("chaotic: the largest exponent positive beyond 2 honest errors, with error bars the convergence "
          "diagnostics trust (exponent_reasons in --json say why not)")
    if not d["origin_fixed_point"]:
        print("the origin is not a fixed point: no Hopf analysis")
    elif not d["hopf"]:
        print("no Hopf point of the origin in this range")
    for h in d["hopf"]:
        print(f"Hopf point of the origin: {d['parameter']} = {h['value']:.8g}, period at onset {h['period']:.6g} "
              f"({h['direction']} as {d['parameter']} grows; {h['unstable_below']} -> {h['unstable_above']} unstable)")
    for r in d["real_crossings"]:
        print(f"real eigenvalue of the origin crosses 0 at {d['parameter']} = {r['value']:.8g} ({r['direction']})")
    n_run = sum(d["runaway"])
    if n_run:
        print(f"runaway at {n_run} of {len(d['values'])} values, first at {d['parameter']} = "
              f"{d['values'][d['runaway'].index(True)]:.6g}: {d['runaway_detail'][d['runaway'].index(True)][0]}")


def run(args) -> int:
    import stchaos.run.bifurcation as bif
    from stchaos.cli.parsing import parse_range

    if args.initial_file is not None:
        raise InputError(f"bifurcation counts its seeded initial states with --n-initial N (--initial {args.initial_file} "
                         "is not a count here: --initial names a state file in spectrum and simulate)")
    name, values = parse_range(args.vary)
    if args.plot is not None:
        from stchaos import storage

        if not args.plot.lower().endswith(".png"):
            raise InputError(f"--plot writes a PNG; give a FILE.png, got {args.plot!r}")
        storage.check_writable(args.plot)
    progress = Progress.for_args(args)
    try:
        res = bif.bifurcation_diagram(
            args.system, name, values, parse_set(args.set), observable=args.observable, n_initial=args.n_initial,
            seed=args.seed, init_scale=args.init_scale, continuation=args.continuation, dt=args.dt,
            t_transient=args.t_transient, t_record=args.t_record, t_lyapunov=args.t_lyapunov,
            sample_every=args.sample_every, runaway_threshold=args.runaway, progress=progress,
        )
    finally:
        progress.close()
    if args.plot:
        from stchaos.plots.bifurcation import plot_bifurcation

        plot_bifurcation(res, args.plot)
    if args.json:
        print(json.dumps(res.to_dict(), allow_nan=False))
    else:
        print_result(res)
    return 0
