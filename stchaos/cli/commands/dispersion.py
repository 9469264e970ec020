"""``stchaos dispersion SCENE``: growth rates of the homogeneous state, phase class, exceptional points."""

import json

from stchaos.errors import InputError
from stchaos.cli.common import finite_float, integer, parse_set


def register(sub):
    p = sub.add_parser(
        "dispersion", help="linear stability of an elastomer scene: lambda(q), phase class, exceptional points",
        description="Growth rates lambda+-(q) of the homogeneous state eps = 0, rho = 1/k of an elastomer scene "
                    "(docs/model.md's M(q), with the effects the scene switches off removed), for the continuum and for "
                    "the modes of the scene's grid; the phase class (i)-(v) of the scene (its grid modes); the "
                    "angle between M's eigenvectors and its zeros, the exceptional points.")
    p.add_argument("scene", help="elastomer scene name or .toml path (see 'stchaos scenes'), or 'elastomer'")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="override a parameter (repeatable; default: none)")
    p.add_argument("--q-max", type=finite_float, metavar="Q",
                   help="end of the continuum's q range (default: the smaller of 10 and the grid's pi/dx)")
    p.add_argument("--points", type=integer, default=2001, metavar="N",
                   help="points of the continuum's q grid (default 2001)")
    p.add_argument("--plot", metavar="FILE.png",
                   help="write Re, Im lambda and the eigenvector angle against q (default: no picture)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=run)


def print_report(rep) -> None:
    d, c = rep.discrete, rep.continuum
    roman, name = _cls(rep.phase_class)
    print(f"{rep.scene}: homogeneous state eps = 0, rho0 = {1 / rep.parameters['k']:.6g}; B' = {rep.B_prime:.6g}")
    print(f"phase class (grid modes): ({roman}) {name}; most unstable mode q = {d.most_unstable_q:.6g} "
          f"(m = {int(d.m[d.q == d.most_unstable_q][0])}), Re lambda+ = {d.max_growth_rate:.6g}")
    roman, name = _cls(c.phase_class)
    edge = " (at the end of the range: raise --q-max)" if rep.most_unstable_at_q_max else ""
    print(f"continuum (q <= {rep.q_max:g}): ({roman}) {name}; most unstable q = {c.most_unstable_q:.6g}, "
          f"Re lambda+ = {c.max_growth_rate:.6g}{edge}")
    eps = ", ".join(f"{q:.6g}" for q in rep.exceptional_points) or "none"
    print(f"exceptional points of the continuum (eigenvector angle 0): q = {eps}")
    growing = [j for j in range(d.q.size) if d.q[j] > 0 and d.lambda_plus[j].real > 0]
    print(f"growing grid modes: {len(growing)} of {d.q.size - 1}")
    if growing:
        print(f"{'m':>5s} {'q':>9s} {'Re lambda+':>12s} {'Im lambda+':>12s} {'Re lambda-':>12s} {'angle':>8s}")
        for j in growing:
            print(f"{int(d.m[j]):5d} {d.q[j]:9.4f} {d.lambda_plus[j].real:12.6g} {d.lambda_plus[j].imag:12.6g} "
                  f"{d.lambda_minus[j].real:12.6g} {d.eigenvector_angle[j]:8.4f}")


def _cls(number):
    from stchaos.elastomer.linear_stability import PHASE_CLASSES

    return PHASE_CLASSES[number]


def run(args) -> int:
    import stchaos.elastomer.linear_stability as ls

    if args.plot is not None:
        from stchaos import storage

        if not args.plot.lower().endswith(".png"):
            raise InputError(f"--plot writes a PNG; give a FILE.png, got {args.plot!r}")
        storage.check_writable(args.plot)
    if args.q_max is not None and args.q_max <= 0:
        raise InputError(f"--q-max must be positive, got {args.q_max:g}")
    if args.points < 3:
        raise InputError(f"--points must be at least 3, got {args.points}")
    name, values = ls.scene_values(args.scene, parse_set(args.set))
    rep = ls.dispersion_report(values, name, q_max=args.q_max, points=args.points)
    if args.plot:
        from stchaos.plots.stability import dispersion_plot

        dispersion_plot(rep, args.plot)
    if args.json:
        print(json.dumps(rep.to_dict()))
    else:
        print_report(rep)
    return 0
