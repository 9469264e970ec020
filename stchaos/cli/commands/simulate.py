"""``stchaos simulate SCENE --out FILE.h5``: fields saved as the run goes."""

import json
import sys

from stchaos.cli.common import (INITIAL_HELP, INITIAL_METAVAR, NUMERICS_DEFAULT, Progress, finite_float, parse_set,
                                positive_float, seed_number)


def register(sub):
    p = sub.add_parser("simulate", help="simulate a scene, fields into HDF5",
                       description="Simulate a scene (or system); the fields eps and rho are saved every "
                                   "--save-every into FILE.h5, rewritten atomically as the run goes.")
    p.add_argument("scene", nargs="?", help="scene name or .toml path (see 'stchaos scenes'); omit with --resume")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override a parameter or numerics entry (repeatable; default: none)")
    p.add_argument("--t-total", type=finite_float, metavar="T", help=f"simulated time {NUMERICS_DEFAULT}")
    p.add_argument("--save-every", type=finite_float, metavar="DT",
                   help="time between saved frames, rounded to whole steps (default: the scene's, else 1)")
    p.add_argument("--dt", type=finite_float, help=f"time step {NUMERICS_DEFAULT}")
    p.add_argument("--scheme", help=f"time stepper {NUMERICS_DEFAULT}")
    p.add_argument("--seed", type=seed_number, help="seed (>= 0) of the initial noise (default: the scene's, else 0)")
    p.add_argument("--checkpoint-every", type=positive_float, default=10.0, metavar="SECONDS",
                   help="rewrite the file at most this often (default 10 s of wall time)")
    p.add_argument("--out", metavar="FILE.h5", help="output file (required unless --resume; no default)")
    p.add_argument("--resume", metavar="FILE.h5",
                   help="continue the interrupted run in FILE.h5 (default: a new run)")
    p.add_argument("--initial", metavar=INITIAL_METAVAR, help=INITIAL_HELP)
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    from stchaos import storage
    from stchaos.errors import InputError
    from stchaos.run.simulate import resume_simulation, simulate

    if args.resume:
        if args.scene:
            raise InputError("--resume continues a run with its own settings: give no SCENE")
        args.out = args.resume
    elif not (args.scene and args.out):
        raise InputError("give a SCENE and --out FILE.h5, or --resume FILE.h5")
    progress = Progress.for_args(args)
    try:
        if args.resume:
            sim = resume_simulation(args.resume, progress=progress, checkpoint_every=args.checkpoint_every)
        else:
            sim = simulate(args.scene, parse_set(args.set), t_total=args.t_total, save_every=args.save_every,
                           dt=args.dt, scheme=args.scheme, seed=args.seed, out=args.out,
                           checkpoint_every=args.checkpoint_every, progress=progress,
                           initial_state=storage.last_state(args.initial) if args.initial else None)
    finally:
        progress.close()
    fields = sim.fields()
    summary = {
        "out": args.out, "system": sim.system, "scene": sim.scene, "status": sim.status,
        "n_frames": len(sim.times), "t_final": sim.times[-1], "wall_s": sim.wall_s,
        "numerics": sim.numerics,
        "fields": {name: {"min": float(a.min()), "max": float(a.max()), "mean_last": float(a[-1].mean())}
                   for name, a in fields.items()},
        "resolution": sim.resolution,
    }
    n = sim.parameters.get("n")
    for name, r in sim.lost_resolution().items():
        print(f"stchaos simulate: warning: {name} is not resolved by the grid (n = {n}) from t = {r['lost_at']:g}: "
              f"up to {100 * r['worst']:.0f} % of its variance in the upper half of the wavenumbers (t = "
              f"{r['t_worst']:g}; the named scenes stay below 0.2 %); refine the grid (--set n={2 * n})",
              file=sys.stderr)
    for name, r in sim.never_resolved().items():
        print(f"stchaos simulate: warning: {name} was not resolved by the grid (n = {n}) at any saved time up to "
              f"t = {sim.times[-1]:g}: {100 * r['last']:.0f} % of its variance in the upper half of the wavenumbers "
              f"at the end (the initial noise, if the run is short; else refine the grid: --set n={2 * n})",
              file=sys.stderr)
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{sim.scene or sim.system}: t = 0..{sim.times[-1]:g}, {len(sim.times)} frames in {args.out} "
              f"({sim.wall_s:.1f} s)")
        for name, st in summary["fields"].items():
            print(f"  {name}: min {st['min']:.4g}, max {st['max']:.4g}, mean at end {st['mean_last']:.4g}")
    return 0
