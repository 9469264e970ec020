"""The ``stchaos`` command line.

Exit status: 0 on success, 2 on a user error (one line on stderr, no
traceback), 1 on an internal failure.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from .errors import InputError, IntegrationError


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit status 2)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _parse_set(items) -> dict:
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise InputError(f"--set takes NAME=VALUE, got {item!r}")
        out[name.strip()] = value.strip()
    return out


class _Progress:
    """tqdm bars on stderr, one per phase; silent when stderr is not a terminal."""

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.bar = None
        self.phase = None

    def __call__(self, phase, done, total):
        if not self.enabled:
            return
        from tqdm import tqdm

        if phase != self.phase:
            self.close()
            self.phase = phase
            self.bar = tqdm(total=total, desc=phase, unit="t", file=sys.stderr, leave=False,
                            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.4g}/{total:.4g} [{elapsed}<{remaining}]")
        self.bar.n = done
        self.bar.refresh()

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _cmd_systems(args) -> int:
    from .systems import SYSTEMS

    if args.json:
        print(json.dumps({name: {"description": s.description, "kind": s.kind,
                                 "parameters": s.defaults(), "schemes": list(s.schemes)}
                          for name, s in SYSTEMS.items()}))
        return 0
    for name, spec in SYSTEMS.items():
        params = ", ".join(f"{p.name}={p.default:g}" for p in spec.params)
        print(f"{name:10s} {spec.description}\n{'':10s} parameters: {params}; schemes: {', '.join(spec.schemes)}")
    return 0


def _fmt(x):
    return "none" if x is None else f"{x:.6g}"


def _print_spectrum(res) -> None:
    d = res.to_dict()
    print(f"{d['system']}: {len(d['exponents'])} exponents ({d['units']}), "
          f"averaged over {d['t_total']:g} ({d['n_intervals']} QR intervals), {d['wall_s']:.2f} s")
    print(f"{'i':>4s} {'exponent':>14s} {'stderr':>10s}")
    for i, (lam, err) in enumerate(zip(d["exponents"], d["stderr"]), 1):
        print(f"{i:4d} {lam:14.6f} {err:10.2g}")
    print(f"positive: {d['n_positive']}   Kaplan-Yorke dimension: {_fmt(d['kaplan_yorke_dimension'])}   "
          f"KS entropy: {_fmt(d['ks_entropy'])}")
    if d["sum_check"]:
        sc = d["sum_check"]
        print(f"sum check: exponent sum {sc['exponent_sum']:.6f}, mean divergence {sc['mean_divergence']:.6f}")
    print(f"error bars: {d['error_method']}")


def _cmd_spectrum(args) -> int:
    from . import api, io

    if args.out:
        io.check_writable(args.out)
    progress = _Progress(enabled=not args.quiet and sys.stderr.isatty())
    try:
        res = api.lyapunov_spectrum(
            args.system, _parse_set(args.set), exponents=args.exponents, dt=args.dt,
            t_transient=args.t_transient, t_align=args.t_align, t_total=args.t_total,
            qr_every=args.qr_every, seed=args.seed, tol=args.tol, scheme=args.scheme,
            progress=progress,
        )
    except IntegrationError as err:
        progress.close()
        partial = getattr(err, "partial", None)
        if args.out and partial is not None:
            io.write_spectrum(args.out, partial)
            raise IntegrationError(f"{err}; the {partial.lyapunov.n_intervals} intervals computed before are in {args.out}",
                                   err.time, err.completed) from None
        raise
    progress.close()
    if args.out:
        io.write_spectrum(args.out, res)
    if args.json:
        print(json.dumps(res.to_dict()))
    else:
        _print_spectrum(res)
    return 0


def _finite_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite: {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = _Parser(prog="stchaos", description="Chaos in spatially extended systems: Lyapunov spectra and more.")
    parser.add_argument("--version", action="version", version=f"stchaos {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("systems", help="list the built-in systems")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_systems)

    p = sub.add_parser("spectrum", help="Lyapunov spectrum by tangent propagation and QR",
                       description="Lyapunov spectrum of a built-in system by exact tangent propagation and QR.")
    p.add_argument("system", help="system name (see 'stchaos systems')")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="override a parameter (repeatable)")
    p.add_argument("--exponents", type=int, metavar="K", help="number of leading exponents (default: system's)")
    p.add_argument("--dt", type=_finite_float, help="time step")
    p.add_argument("--scheme", help="time stepper (default: system's; see 'stchaos systems')")
    p.add_argument("--t-transient", type=_finite_float, metavar="T", help="state transient before the tangent vectors start")
    p.add_argument("--t-align", type=_finite_float, metavar="T", help="tangent transient, exponents discarded")
    p.add_argument("--t-total", type=_finite_float, metavar="T", help="averaging time (the maximum with --tol)")
    p.add_argument("--qr-every", type=int, metavar="M", help="steps between QR re-orthonormalisations")
    p.add_argument("--seed", type=int, default=0, help="seed of the initial state and tangent vectors (default 0)")
    p.add_argument("--tol", type=_finite_float, metavar="X", help="stop when every standard error is <= X")
    p.add_argument("--out", metavar="FILE.h5", help="write the result and the local exponents to HDF5")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_spectrum)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (InputError, IntegrationError) as err:
        print(f"stchaos {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"stchaos {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
