"""The ``stchaos`` command line.

Exit status: 0 on success, 2 on a user error (one line on stderr, no
traceback), 1 on an internal failure. Subcommands live in
:mod:`stchaos.cli.commands`, one module each.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from analysis.validation import DataError

from stchaos.cli.commands import COMMANDS
from stchaos.errors import InputError, IntegrationError


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit status 2)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    from stchaos import __version__

    parser = _Parser(prog="stchaos", description="Chaos in spatially extended systems: Lyapunov spectra and more.")
    parser.add_argument("--version", action="version", version=f"stchaos {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"stchaos.cli.commands.{name}").register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (InputError, IntegrationError, DataError) as err:
        print(f"stchaos {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"stchaos {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
