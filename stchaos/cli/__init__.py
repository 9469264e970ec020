"""The ``stchaos`` command line.

Exit status: 0 on success, 2 on a user error (one line on stderr, no
traceback), 1 on an internal failure, 130 when interrupted. Output piped
into a reader that stops early (``| head``) ends quietly. Subcommands live
in :mod:`stchaos.cli.commands`, one module each.

When numba compiles a kernel (its first run; later runs load it from the disk
cache) one line on stderr says so, also when stderr is not a terminal;
``--quiet`` or the environment variable ``STCHAOS_COMPILE_NOTICE=0`` turns it
off.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import importlib
import os
import re
import sys

from analysis.validation import DataError

from stchaos import provenance
from stchaos.cli.commands import COMMANDS
from stchaos.errors import InputError, IntegrationError, did_you_mean

#: what the compile notice says (measured on 2 cores, empty cache: lorenz63 spectrum 8 s, henon 10 s in all;
#: simulate kymchaos 87 s)
COMPILE_NOTICE = ("stchaos: compiling numba kernels (first run only, about 10 s for a small system to 90 s for "
                  "the elastomer; cached on disk for the next runs)")


class _HelpFormatter(argparse.HelpFormatter):
    """Help that ends with ``(default: X)`` where an option has a default its help does not state.

    Options without a default (None) say in their help what they default to
    (the system's, the scene's, ...): ``tests/cli/test_interface.py`` checks that
    every option's help names its default.
    """

    def _get_help_string(self, action):
        text = action.help or ""
        if ("default" in text or not action.option_strings or action.default is None or action.default is False
                or action.default == argparse.SUPPRESS
                or isinstance(action, (argparse._StoreTrueAction, argparse._VersionAction))):
            return text
        default = action.default
        if isinstance(default, (list, tuple)):
            default = ",".join(str(v) for v in default)
        return f"{text} (default: {str(default).replace('%', '%%')})"


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit status 2), defaults in the help, and "did you mean"."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):
        choice = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
        if choice:
            message += did_you_mean(choice.group(1), re.findall(r"'([^']*)'", choice.group(2)))
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    from stchaos import __version__

    parser = _Parser(prog="stchaos", description="Chaos in spatially extended systems: Lyapunov spectra and more.")
    parser.add_argument("--version", action="version", version=f"stchaos {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"stchaos.cli.commands.{name}").register(sub)
    return parser


def warn(command: str, warnings) -> None:
    """One line on stderr per warning of a result, in the words of the command line (settings as its flags)."""
    flags = _flags_of(command)
    for w in warnings or ():
        print(f"stchaos {command}: warning: {in_flags(w, flags)}", file=sys.stderr)


@functools.lru_cache(maxsize=None)
def _flags_of(command: str) -> dict[str, str]:
    return option_names(build_parser(), command)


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


def _subparser(parser: argparse.ArgumentParser, command: str) -> argparse.ArgumentParser:
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[command]


def _parse(parser: argparse.ArgumentParser, argv):
    """Parse ``argv``; an unknown option is reported by its subcommand, with the closest known one."""
    args, extra = parser.parse_known_args(argv)
    if extra:
        sub = _subparser(parser, args.command)
        known = [s for a in sub._actions for s in a.option_strings]
        first = next((e.partition("=")[0] for e in extra if e.startswith("-")), extra[0])
        sub.error(f"unrecognized arguments: {' '.join(extra)}{did_you_mean(first, known)}")
    return args


def install_compile_notice(quiet: bool = False) -> None:
    """Print :data:`COMPILE_NOTICE` on stderr before the first numba compilation of this process.

    Off with ``quiet`` or ``STCHAOS_COMPILE_NOTICE=0`` (the test suite sets it, so that
    tests of one-line errors do not depend on the state of the disk cache).
    """
    from solvers.jit import on_compile

    if quiet or os.environ.get("STCHAOS_COMPILE_NOTICE", "1") == "0":
        on_compile(None)
        return

    said = []

    def notice(name):
        if not said:  # once per process
            said.append(name)
            print(COMPILE_NOTICE, file=sys.stderr, flush=True)

    on_compile(notice)


def _quiet_stdout() -> None:
    """After a reader closed the pipe: point stdout at /dev/null, so that the exit's flush does not fail."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # not a real file (e.g. captured by a test)
        pass


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = _parse(parser, argv)
    except BrokenPipeError:  # --help into a closed pipe
        _quiet_stdout()
        return 141
    install_compile_notice(getattr(args, "quiet", False))
    try:  # the command line is recorded in every file; one run per output file, checked before computing
        with provenance.command_line(["stchaos", *(sys.argv[1:] if argv is None else argv)]), \
                contextlib.ExitStack() as held:
            outputs = {p for p in (getattr(args, "out", None), getattr(args, "resume", None)) if isinstance(p, str)}
            if outputs:
                from stchaos.storage.lock import output_lock

                for path in sorted(outputs):
                    held.enter_context(output_lock(path))
            status = args.func(args)
        sys.stdout.flush()
        return status
    except BrokenPipeError:  # e.g. | head: the reader has what it wanted
        _quiet_stdout()
        return 141  # 128 + SIGPIPE, what a shell reports for a writer stopped by a closed pipe
    except (InputError, IntegrationError, DataError) as err:
        print(f"stchaos {args.command}: error: {in_flags(str(err), option_names(parser, args.command))}",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"stchaos {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
