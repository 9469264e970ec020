"""``stchaos reproduce SCENE -o DIR``: the paper's figure of spatiotemporal chaos."""

import json

from stchaos.cli.common import Progress, finite_float, integer, parse_set, subsystem_sizes


def register(sub):
    p = sub.add_parser("reproduce", help="simulate a scene and make the subsystem-scaling figure",
                       description="Simulate SCENE, then write into DIR: the kymograph, subsystem spectra from "
                                   "the data and from the truncated tangent dynamics (same windows, same "
                                   "trajectory), their scaling with subsystem size, the tangent-space spectrum, "
                                   "and summary.json.")
    p.add_argument("scene", help="scene name or .toml path")
    p.add_argument("-o", "--output", required=True, metavar="DIR")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override a parameter or numerics entry (repeatable; default: none)")
    p.add_argument("--t-total", type=finite_float, default=600.0, metavar="T", help="simulated time (default 600)")
    p.add_argument("--t-skip", type=finite_float, default=200.0, metavar="T", help="transient left out (default 200)")
    p.add_argument("--sizes", type=subsystem_sizes, default=[1, 2, 4, 8, 16], metavar="S1,S2,...",
                   help="subsystem sizes in sites")
    p.add_argument("--placements", type=integer, default=2, metavar="P", help="windows per size")
    p.add_argument("--field", default="rho", help="field for the data-based spectra (default rho)")
    p.add_argument("--window-time", type=finite_float, default=100.0, metavar="T",
                   help="averaging time of each tangent subsystem (default 100)")
    p.add_argument("--exponents", type=integer, default=16, metavar="K", help="exponents of the full spectrum")
    p.add_argument("--spectrum-time", type=finite_float, default=300.0, metavar="T",
                   help="averaging time of the full spectrum")
    p.add_argument("--json", action="store_true", help="print the summary")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def figures() -> dict:
    """The picture functions :func:`stchaos.elastomer.reproduce.reproduce` draws with, by its names for them."""
    from stchaos.plots.fields import kymograph
    from stchaos.plots.spectrum import plot_spectrum
    from stchaos.plots.subsystems import plot_rescaled, plot_subsystems

    return {"kymograph": kymograph, "subsystems": plot_subsystems, "rescaled": plot_rescaled,
            "spectrum": plot_spectrum}


def run(args) -> int:
    from stchaos.elastomer.reproduce import reproduce

    progress = Progress.for_args(args)
    try:
        summary = reproduce(args.scene, args.output, parse_set(args.set), t_total=args.t_total,
                            t_skip=args.t_skip, sizes=args.sizes, placements=args.placements, field=args.field,
                            window_time=args.window_time, spectrum_exponents=args.exponents,
                            spectrum_time=args.spectrum_time, progress=progress, figures=figures())
    finally:
        progress.close()
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"{args.scene}: files in {args.output} ({summary['wall_s']:.0f} s): {', '.join(summary['files'])}")
    for key in ("subsystems_data", "subsystems_tangent"):
        d = summary[key]
        f = d["fits"]["n_positive"]
        print(f"{key}: n_positive {['%.2f' % v for v in d['n_positive']['mean']]} for s = {d['sizes']}"
              + (f"; slope {f['slope']:.3g}, r² {f['r2']:.3f}" if f else ""))
    s = summary["spectrum"]
    print(f"spectrum: lambda1 = {s['exponents'][0]:.4f} ± {s['stderr'][0]:.2g}, positive {s['n_positive']}")
    return 0
