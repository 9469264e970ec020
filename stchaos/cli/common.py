"""Helpers shared by the subcommands: argument types, --set parsing, JSON output, progress bars."""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from stchaos.errors import InputError


def finite_float(text):
    """argparse type: a finite float."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite: {text!r}")
    return value


def subsystem_sizes(text):
    """argparse type of ``--sizes``: comma-separated positive integers, e.g. ``"1,2,4"`` -> ``[1, 2, 4]``."""
    try:
        sizes = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"takes comma-separated integers, got {text!r}") from None
    if not sizes or min(sizes) < 1:
        raise argparse.ArgumentTypeError(f"sizes must be positive integers, got {text!r}")
    return sizes


def add_grid_arguments(p, vary_help: str) -> None:
    """The options every command on the sweep machinery shares: the grid (--vary, --set), where it runs
    (--scheduler, --workers) and its resumable file (--out, --retry-failed)."""
    p.add_argument("--vary", action="append", required=True, metavar="NAME=START:STOP:STEP|V1,V2,...",
                   help=vary_help)
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="fix another parameter (repeatable)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="use the existing dask cluster at ADDRESS "
                                                          "(e.g. tcp://HOST:8786) instead of a local one")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes of the local cluster (default: the cores, at most one per point)")
    p.add_argument("--out", required=True, metavar="FILE.h5", help="the sweep file (one group per point)")
    p.add_argument("--retry-failed", action="store_true", help="compute again the points stored as failed")


def parse_set(items) -> dict:
    """``["a=1", "b=x"]`` -> ``{"a": "1", "b": "x"}`` (values stay strings)."""
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise InputError(f"--set takes NAME=VALUE, got {item!r}")
        out[name.strip()] = value.strip()
    return out


def json_safe(value):
    """``value`` made JSON-safe: numpy scalars and arrays to Python, NaN and inf to None (``null``).

    Dicts (keys become strings), lists and tuples are converted recursively.
    """
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def fmt(x) -> str:
    return "none" if x is None else f"{x:.6g}"


class Progress:
    """tqdm bars on stderr, one per phase; silent when disabled.

    Call as ``progress(phase, done, total)``; ``close()`` at the end.
    """

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.bar = None
        self.phase = None

    @classmethod
    def for_args(cls, args) -> "Progress":
        """Enabled unless --quiet or stderr is not a terminal."""
        return cls(enabled=not getattr(args, "quiet", False) and sys.stderr.isatty())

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
