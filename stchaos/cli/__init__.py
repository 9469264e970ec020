"""The ``stchaos`` command line.

Exit status: 0 on success, 2 on a user error (one line on stderr, no
traceback), 1 on an internal failure. Subcommands live in
:mod:`stchaos.cli.commands`, one module each.
"""

from __future__ import annotations

import argparse
import importlib
import re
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


def option_names(parser: argparse.ArgumentParser, command: str) -> dict[str, str]:
    """Keyword -> flag of a subcommand's options (``t_total`` -> ``--t-total``)."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[command]
    return {a.dest: max(a.option_strings, key=len) for a in sub._actions if a.option_strings}


def in_flags(message: str, flags: dict[str, str]) -> str:
    """A library message in the words of the command line: ``t_total=4`` becomes ``--t-total 4``.

    The library names settings as its keyword arguments (``name=value``); only
    the CLI knows the flags, so it translates the settings the command has.
    """
    def flag(match):
        name, value = match.group(1), match.group(2)
        return f"{flags[name]} {value}" if value else flags[name]

    if not flags:
        return message
    pattern = r"(?<![\w-])(" + "|".join(re.escape(n) for n in sorted(flags, key=len, reverse=True)) + r")=(\S*?)(?=[\s,;)]|$)"
    return re.sub(pattern, flag, message)


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (InputError, IntegrationError, DataError) as err:
        print(f"stchaos {args.command}: error: {in_flags(str(err), option_names(parser, args.command))}",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"stchaos {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
