"""Where a result came from: the versions that computed it and the command or call that asked for it.

Every file stchaos writes records :func:`record` (HDF5 files as root
attributes, JSON files under a ``provenance`` key)::

    {"stchaos_version": "0.1.0", "git_commit": "6e2334a..." or None, "git_dirty": False or None,
     "python": "3.11.9", "numpy": "2.4.6", "numba": "0.68.1", "h5py": "3.16.0", "scipy": "1.17.1",
     "command": "stchaos spectrum lorenz63 --t-total 100 --out a.h5"}

``command`` is the command line when the run came from the ``stchaos``
command (its ``main`` calls :func:`set_command`); from Python it describes
the outermost recorded call (:func:`records_call`, e.g. ``"python:
lyapunov_spectrum('lorenz63', t_total=100)"``), else the script that runs
(``"python: script.py"``). ``git_commit`` is the commit of the checkout the
package runs from (None for an installed package); ``git_dirty`` says
whether that checkout had uncommitted changes to tracked files.
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import importlib
import inspect
import platform
import shlex
import subprocess
import sys
from importlib import metadata
from pathlib import Path

_command: str | None = None
_call: contextvars.ContextVar[str | None] = contextvars.ContextVar("stchaos_call", default=None)
_git: tuple | None = None


def set_command(argv) -> None:
    """Record the command line (``["stchaos", "spectrum", ...]``) as what asked for this process's results
    (None: no command line, the Python calls are described again)."""
    global _command
    _command = None if argv is None else " ".join(shlex.quote(str(a)) for a in argv)


@contextlib.contextmanager
def command_line(argv):
    """``with command_line(["stchaos", ...])``: :func:`set_command` for the block, then back to none."""
    set_command(argv)
    try:
        yield
    finally:
        set_command(None)


def command() -> str:
    """The command line, else the outermost recorded Python call, else the running script."""
    if _command is not None:
        return _command
    call = _call.get()
    if call is not None:
        return f"python: {call}"
    script = sys.argv[0] if sys.argv and sys.argv[0] else "<interactive>"
    return f"python: {script}"


def _short(value) -> str:
    """``repr`` of an argument, arrays and long values summarised (the description stays one short line)."""
    shape = getattr(value, "shape", None)
    if shape is not None and getattr(value, "ndim", 0) > 0:
        return f"<array {'x'.join(str(s) for s in shape)}>"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def describe_call(name: str, bound: inspect.BoundArguments) -> str:
    """``name(arg, keyword=value, ...)`` of the arguments given (defaults left out)."""
    parts = []
    for param_name, value in bound.arguments.items():
        kind = bound.signature.parameters[param_name].kind
        if kind is inspect.Parameter.VAR_KEYWORD:
            parts.extend(f"{k}={_short(v)}" for k, v in value.items())
        elif kind is inspect.Parameter.VAR_POSITIONAL:
            parts.extend(_short(v) for v in value)
        elif kind is inspect.Parameter.POSITIONAL_ONLY or (kind is inspect.Parameter.POSITIONAL_OR_KEYWORD
                                                          and not parts):
            parts.append(_short(value))
        else:
            parts.append(f"{param_name}={_short(value)}")
    return f"{name}({', '.join(parts)})"


def records_call(func):
    """Decorator: while ``func`` runs, :func:`command` describes this call (unless an outer call or the CLI does)."""
    signature = inspect.signature(func)

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        if _command is not None or _call.get() is not None:
            return func(*args, **kwargs)
        try:
            text = describe_call(func.__name__, signature.bind(*args, **kwargs))
        except TypeError:  # a wrong call: let the function itself say so
            return func(*args, **kwargs)
        token = _call.set(text)
        try:
            return func(*args, **kwargs)
        finally:
            _call.reset(token)

    return wrapper


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:  # not installed as a distribution: the module may still say
        try:
            return getattr(importlib.import_module(package), "__version__", None)
        except ImportError:
            return None


def git_state() -> tuple[str | None, bool | None]:
    """``(commit, dirty)`` of the git checkout the package runs from; ``(None, None)`` outside one (cached).

    Only a checkout whose top directory holds the package counts, not some
    other repository an installed copy happens to sit in.
    """
    global _git
    if _git is None:
        _git = (None, None)
        here = Path(__file__).resolve().parent
        try:
            top = subprocess.run(["git", "-C", str(here), "rev-parse", "--show-toplevel", "HEAD"],
                                 capture_output=True, text=True, timeout=10)
            lines = top.stdout.split()
            if top.returncode == 0 and len(lines) == 2 and Path(lines[0]).resolve() == here.parent:
                dirty = subprocess.run(["git", "-C", str(here.parent), "diff", "--quiet", "HEAD", "--"],
                                       capture_output=True, timeout=10)
                _git = (lines[1], {0: False, 1: True}.get(dirty.returncode))
        except (OSError, subprocess.SubprocessError):
            pass
    return _git


def record() -> dict:
    """The provenance of a result written now (see the module docstring)."""
    from stchaos import __version__

    commit, dirty = git_state()
    return {"stchaos_version": __version__, "git_commit": commit, "git_dirty": dirty,
            "python": platform.python_version(), "numpy": _version("numpy"), "numba": _version("numba"),
            "h5py": _version("h5py"), "scipy": _version("scipy"), "command": command()}
