"""``stchaos spectrum SYSTEM``: Lyapunov spectrum by exact tangent propagation and QR."""

import json
import sys

from stchaos.errors import IntegrationError
from stchaos.cli.common import Progress, finite_float, fmt, parse_set


def register(sub):
    p = sub.add_parser("spectrum", help="Lyapunov spectrum by tangent propagation and QR",
                       description="Lyapunov spectrum of a built-in system by exact tangent propagation and QR.")
    p.add_argument("system", nargs="?", help="system name, scene name or scene .toml path (see 'stchaos systems', "
                                             "'stchaos scenes'); omit with --resume")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="override a parameter (repeatable)")
    p.add_argument("--exponents", type=int, metavar="K", help="number of leading exponents (default: system's)")
    p.add_argument("--dt", type=finite_float, help="time step")
    p.add_argument("--scheme", help="time stepper (default: system's; see 'stchaos systems')")
    p.add_argument("--t-transient", type=finite_float, metavar="T", help="state transient before the tangent vectors start")
    p.add_argument("--t-align", type=finite_float, metavar="T", help="tangent transient, exponents discarded")
    p.add_argument("--t-total", type=finite_float, metavar="T", help="averaging time (the maximum with --tol)")
    p.add_argument("--qr-every", type=int, metavar="M", help="steps between QR re-orthonormalisations")
    p.add_argument("--seed", type=int, help="seed of the initial state and tangent vectors (default: the scene's, else 0)")
    p.add_argument("--tol", type=finite_float, metavar="X", help="stop when every standard error is <= X")
    p.add_argument("--out", metavar="FILE.h5", help="write the result and the local exponents to HDF5 "
                                                    "(and checkpoints while running)")
    p.add_argument("--checkpoint-every", type=finite_float, default=60.0, metavar="SECONDS",
                   help="with --out: write a checkpoint at most this often (default 60 s)")
    p.add_argument("--resume", metavar="FILE.h5", help="continue the run whose checkpoint is in FILE.h5")
    p.add_argument("--initial", metavar="FILE.h5", help="start from the last frame of a simulation file")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def print_spectrum(res) -> None:
    d = res.to_dict()
    print(f"{d['system']}: {len(d['exponents'])} exponents ({d['units']}), "
          f"averaged over {d['t_total']:g} ({d['n_intervals']} QR intervals), {d['wall_s']:.2f} s")
    print(f"{'i':>4s} {'exponent':>14s} {'stderr':>10s}")
    for i, (lam, err) in enumerate(zip(d["exponents"], d["stderr"]), 1):
        print(f"{i:4d} {lam:14.6f} {err:10.2g}")
    print(f"positive: {d['n_positive']}   Kaplan-Yorke dimension: {fmt(d['kaplan_yorke_dimension'])}   "
          f"KS entropy: {fmt(d['ks_entropy'])}")
    if d["sum_check"]:
        sc = d["sum_check"]
        print(f"sum check: exponent sum {sc['exponent_sum']:.6f}, mean divergence {sc['mean_divergence']:.6f}")
    print(f"error bars: {d['error_method']}")


def run(args) -> int:
    import stchaos.run.spectrum as api
    from stchaos import storage
    from stchaos.errors import InputError

    if args.resume:
        if args.system:
            raise InputError("--resume continues a run with its own settings: give no SYSTEM")
        args.out = args.out or args.resume
    elif not args.system:
        raise InputError("give a SYSTEM (or scene), or --resume FILE.h5")
    if args.out:
        storage.check_writable(args.out)
    progress = Progress.for_args(args)
    try:
        if args.resume:
            res = api.resume_spectrum(args.resume, progress=progress, checkpoint_every=args.checkpoint_every)
        else:
            res = api.lyapunov_spectrum(
                args.system, parse_set(args.set), exponents=args.exponents, dt=args.dt,
                t_transient=args.t_transient, t_align=args.t_align, t_total=args.t_total,
                qr_every=args.qr_every, seed=args.seed, tol=args.tol, scheme=args.scheme,
                progress=progress,
                initial_state=storage.last_state(args.initial) if args.initial else None,
                checkpoint_path=args.out, checkpoint_every=args.checkpoint_every,
            )
    except IntegrationError as err:
        progress.close()
        partial = getattr(err, "partial", None)
        if args.out and partial is not None:
            storage.write_spectrum(args.out, partial)
            raise IntegrationError(
                f"{err}; the {partial.lyapunov.n_intervals} intervals computed before are in {args.out}",
                err.time, err.completed) from None
        raise
    progress.close()
    if args.out:
        storage.write_spectrum(args.out, res)
    warn_unresolved(res)
    if args.json:
        print(json.dumps(res.to_dict()))
    else:
        print_spectrum(res)
    return 0


def warn_unresolved(res) -> None:
    """One stderr line per field that the grid does not resolve at the run's final state."""
    from analysis.resolution import UNDER_RESOLVED

    n = res.parameters.get("n")
    for name, tail in res.resolution.items():
        if tail > UNDER_RESOLVED:
            print(f"stchaos spectrum: warning: {name} is not resolved by the grid (n = {n}) at the final state: "
                  f"{100 * tail:.0f} % of its variance in the upper half of the wavenumbers (the named scenes "
                  f"stay below 0.2 %); the exponents are those of the discretisation, refine the grid "
                  f"(--set n={2 * n})", file=sys.stderr)
