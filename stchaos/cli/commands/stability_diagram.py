"""``stchaos stability-diagram SCENE --vary ... --vary ... --q Q``: phase classes over two parameters."""

import json

from stchaos.errors import InputError
from stchaos.cli.common import finite_float, parse_set


def register(sub):
    from stchaos.elastomer.linear_stability import ANGLE_THRESHOLD, LINEAR_PARAMS

    p = sub.add_parser(
        "stability-diagram", help="phase class (i)-(v) of M(q) at one q over a grid of two parameters",
        description="Phase class of the homogeneous state's continuum M(q) at one wavenumber q over a grid of two "
                    "parameters (the scene's other parameters and effects fixed), with the region where the angle "
                    "between M's eigenvectors is below a threshold (near an exceptional point) marked. Parameters "
                    f"that enter M(q): {', '.join(LINEAR_PARAMS)}.")
    p.add_argument("scene", help="elastomer scene name or .toml path (see 'stchaos scenes'), or 'elastomer'")
    p.add_argument("--vary", action="append", required=True, metavar="NAME=START:STOP:STEP",
                   help="a parameter and its values, STOP included; give exactly two (the first is the x axis)")
    p.add_argument("--q", type=finite_float, required=True, metavar="Q", help="the wavenumber (> 0)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override another parameter (repeatable; default: none)")
    p.add_argument("--angle-threshold", type=finite_float, default=ANGLE_THRESHOLD, metavar="RAD",
                   help=f"mark points whose eigenvector angle is below RAD radians (default {ANGLE_THRESHOLD:g})")
    p.add_argument("--plot", metavar="FILE.png", help="write the diagram as a PNG (default: no picture)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=run)


def print_result(dia) -> None:
    from stchaos.elastomer.linear_stability import PHASE_CLASSES

    print(f"{dia.scene}: phase class of M(q) at q = {dia.q:g} over {dia.x_name} "
          f"[{dia.x_values[0]:g}, {dia.x_values[-1]:g}] ({dia.x_values.size} values) x {dia.y_name} "
          f"[{dia.y_values[0]:g}, {dia.y_values[-1]:g}] ({dia.y_values.size} values), {dia.wall_s * 1e3:.1f} ms")
    total = dia.phase_class.size
    for c, (roman, name) in PHASE_CLASSES.items():
        count = int((dia.phase_class == c).sum())
        print(f"  ({roman:>3s}) {name:24s} {count:8d} points ({100 * count / total:5.1f} %)")
    near = int(dia.near_exceptional.sum())
    print(f"  eigenvector angle < {dia.angle_threshold:g} rad (near an exceptional point): {near} points")


def run(args) -> int:
    import stchaos.elastomer.linear_stability as ls

    if len(args.vary) != 2:
        raise InputError(f"give --vary exactly twice (two parameters), got {len(args.vary)}")
    from stchaos.cli.parsing import parse_range

    (xn, xv), (yn, yv) = (parse_range(v) for v in args.vary)
    if args.q <= 0:
        raise InputError(f"--q must be positive, got {args.q:g}")
    if args.angle_threshold <= 0:
        raise InputError(f"--angle-threshold must be positive, got {args.angle_threshold:g}")
    if args.plot is not None:
        from stchaos import storage

        if not args.plot.lower().endswith(".png"):
            raise InputError(f"--plot writes a PNG; give a FILE.png, got {args.plot!r}")
        storage.check_writable(args.plot)
    overrides = parse_set(args.set)
    for name in (xn, yn):
        if name in overrides:
            raise InputError(f"parameter {name} is both varied and set with --set")
    name, values = ls.scene_values(args.scene, overrides)
    dia = ls.stability_diagram(values, xn, xv, yn, yv, args.q, scene=name, angle_threshold=args.angle_threshold)
    if args.plot:
        from stchaos.plots.stability import stability_diagram_plot

        stability_diagram_plot(dia, args.plot)
    if args.json:
        print(json.dumps(dia.to_dict()))
    else:
        print_result(dia)
    return 0
