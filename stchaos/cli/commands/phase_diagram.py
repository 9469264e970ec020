"""``stchaos phase-diagram SCENE --vary NAME=VALUES ... --out FILE.h5``: the classified long-time state of a grid.

Every grid point is a point of a sweep (``stchaos.run.sweep``, measure
``phase``): simulated, measured on its last ``--t-window``, given a short
Lyapunov spectrum when it is time-dependent, and classified
(:mod:`analysis.pattern_class`). Exit status: 0 when the diagram ran to the
end (collapsed points are a class, not an error; points that failed for
another reason have the class ``failed`` and one line on stderr counts
them); 2 for a user error (nothing is started); 130 when interrupted (the
finished points stay in the file and a rerun skips them).
"""

import json
import sys

from stchaos.cli.common import Progress, add_grid_arguments, finite_float, integer, parse_set, seed_number


def register(sub):
    p = sub.add_parser(
        "phase-diagram", help="classify the long-time state (homogeneous, segregated, pulse, wavetrain, "
                              "coexistence, chaotic, collapse, ...) at every point of a parameter grid",
        description="Simulate an elastomer scene at every point of a cartesian grid of parameters (a sweep on "
                    "dask.distributed, one HDF5 group per point, resumable), measure the last part of each run "
                    "in a co-moving frame (shape, speed, spatial period, domains), compute a short Lyapunov "
                    "spectrum for time-dependent states, and classify each point by documented rules.")
    p.add_argument("target", help="elastomer scene name or .toml path (see 'stchaos scenes')")
    add_grid_arguments(p, "a parameter and its values, STOP included when on the grid; repeat for a grid over "
                          "several (the first varies slowest and is the x axis of --plot); seed=0,1 runs every "
                          "point from two seeds and combines them per cell (agree: that class, else multistable)")
    p.add_argument("--plot", metavar="FILE.png",
                   help="draw the diagram (one or two varied parameters; default: no picture)")
    p.add_argument("--reclassify", action="store_true",
                   help="classify the stored points again with the current rules (from their stored windows and "
                        "exponents, no new simulation)")
    p.add_argument("--title", help="title of the --plot picture (default: the scene and the number of points)")
    p.add_argument("--t-total", type=finite_float, metavar="T",
                   help="simulated time, window included (default: the scene's t_transient + the window)")
    p.add_argument("--t-window", type=finite_float, metavar="T", help="classified final part of the run (default 20)")
    p.add_argument("--save-every", type=finite_float, metavar="T",
                   help="frame interval in the window (default 0.05)")
    p.add_argument("--dt", type=finite_float, help="time step (default: the scene's)")
    p.add_argument("--scheme", help="time stepper (default: the scene's)")
    p.add_argument("--seed", type=seed_number, help="seed of the initial noise (default: the scene's)")
    p.add_argument("--exponents", type=integer, metavar="K",
                   help="Lyapunov exponents for time-dependent states (default 1; 0: no spectrum)")
    p.add_argument("--t-align", type=finite_float, metavar="T", help="spectrum: tangent alignment time (default 10)")
    p.add_argument("--t-spectrum", type=finite_float, metavar="T", help="spectrum: averaging time (default 150)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no note about skipped points")
    p.set_defaults(func=run)


def _numerics(args) -> dict:
    given = {"t_total": args.t_total, "t_window": args.t_window, "save_every": args.save_every, "dt": args.dt,
             "scheme": args.scheme, "seed": args.seed, "exponents": args.exponents, "t_align": args.t_align,
             "t_spectrum": args.t_spectrum}
    return {k: v for k, v in given.items() if v is not None}


def _fmt(x, spec=".3g"):
    return "" if x is None else format(x, spec)


def print_table(d) -> None:
    width = max([len("point")] + [len(p["group"]) for p in d["points"]])
    pw = max(len("class"), *(len(p["phase"]) for p in d["points"]))
    print(f"{d['target']}: phase diagram over {', '.join(d['vary'])}, {d['n_points']} points -> {d['out']}")
    print(f"{'point':<{width}s} {'class':<{pw}s} {'lambda1':>9s} {'+-':>7s} {'speed':>8s} {'shape':>7s} "
          f"{'wall_s':>7s}")
    for p in d["points"]:
        feats = p.get("features") or {}
        print(f"{p['group']:<{width}s} {p['phase']:<{pw}s} {_fmt(p.get('lambda1'), '.4f'):>9s} "
              f"{_fmt(p.get('lambda1_stderr'), '.4f'):>7s} {_fmt(p.get('speed'), '.3f'):>8s} "
              f"{_fmt(feats.get('shape_residual'), '.3f'):>7s} {_fmt(p.get('wall_s'), '.1f'):>7s}"
              f"{'' if p.get('computed', True) else ' (from file)'}")
    counts = ", ".join(f"{k} {v}" for k, v in d["counts"].items())
    print(f"classes: {counts}; computed {d['computed']}, skipped {d['skipped']}; {d['wall_s']:.1f} s")
    if "seed" in d["vary"]:
        cells = ", ".join(f"{k} {v}" for k, v in d["cell_counts"].items())
        print(f"cells (seeds {', '.join(map(str, d['vary']['seed']))} combined): {d['n_cells']}: {cells}")
        for c in d["cells"]:
            if c["phase"] == "multistable":
                where = ",".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in c["values"].items())
                seeds = ", ".join(f"seed {s}: {ph}" for s, ph in zip(c["seeds"], c["phases"]))
                print(f"  multistable at {where}: {seeds}")


def run(args) -> int:
    from stchaos.errors import InputError
    from stchaos.elastomer.phase_diagram import FAILED, phase_diagram
    from stchaos.cli.parsing import parse_varies

    vary = parse_varies(args.vary)
    if args.plot is not None:
        from stchaos import storage

        if not args.plot.lower().endswith(".png"):
            raise InputError(f"--plot writes a PNG; give a FILE.png, got {args.plot!r}")
        drawn = [k for k in vary if k != "seed"]  # the seeds of a cell are combined in one cell
        if len(drawn) > 2:
            raise InputError(f"--plot draws one or two varied parameters besides seed, got {len(drawn)}")
        storage.check_writable(args.plot)
    params = parse_set(args.set)
    progress = Progress.for_args(args)

    def plan(computing, skipped):
        if skipped and not args.quiet:
            print(f"stchaos phase-diagram: {skipped} of {computing + skipped} points are already in {args.out}, "
                  f"skipping them; computing {computing}", file=sys.stderr)

    try:
        dia = phase_diagram(args.target, vary, params, scheduler=args.scheduler, workers=args.workers, out=args.out,
                            progress=progress, on_plan=plan, retry_failed=args.retry_failed,
                            reclassify=args.reclassify, **_numerics(args))
    finally:
        progress.close()
    if args.plot:
        from stchaos.plots.phase import phase_diagram_plot

        phase_diagram_plot(dia.cell_diagram(), args.plot, title=args.title or "", params=params)
    d = dia.to_dict()
    if args.json:
        print(json.dumps(d))
    else:
        print_table(d)
    failed = [p for p in d["points"] if p["phase"] == FAILED]
    if failed:
        print(f"stchaos phase-diagram: {len(failed)} of {d['n_points']} points failed (status in {args.out}); "
              f"first: {failed[0]['group']}: {failed[0]['status']}", file=sys.stderr)
    return 0
