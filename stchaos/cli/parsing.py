"""Parsers of the command line's compact notations: ``NAME=START:STOP:STEP``, ``NAME=V1,V2,...``.

These read what a user types after ``--vary`` or ``--knob``; the library
functions take the parsed values (lists, arrays), so the messages here may
name the options.
"""

from __future__ import annotations

import math
from decimal import Decimal, InvalidOperation

import numpy as np

from stchaos.errors import InputError
from stchaos.run.grid import MAX_POINTS


def parse_vary(text: str) -> tuple[str, list]:
    """Parse ``NAME=START:STOP:STEP`` or ``NAME=V1,V2,...`` into ``(name, values)``.

    A range includes STOP when STOP lies on the grid (the arithmetic is done
    in decimal on the numbers as typed, so ``0:1:0.1`` gives 11 values ending
    at exactly 1.0 and its fourth value is 0.3). A list keeps its order;
    its values are floats when all are numbers, else strings (``true,false``,
    scheme names), converted by the parameter itself later.

    Raises
    ------
    InputError
        Bad syntax, a non-finite number, STEP <= 0, an empty grid (STOP below
        START), a repeated value, or more than :data:`MAX_POINTS` values.
    """
    name, sep, spec = str(text).partition("=")
    name, spec = name.strip(), spec.strip()
    if not sep or not name or not spec:
        raise InputError(f"--vary takes NAME=START:STOP:STEP or NAME=V1,V2,..., got {text!r}")
    if ":" in spec:
        parts = [p.strip() for p in spec.split(":")]
        if len(parts) != 3:
            raise InputError(f"--vary {name}: a range is START:STOP:STEP (three numbers), got {spec!r}")
        try:
            start, stop, step = (Decimal(p) for p in parts)
        except InvalidOperation:
            raise InputError(f"--vary {name}: START:STOP:STEP must be numbers, got {spec!r}") from None
        if not all(v.is_finite() for v in (start, stop, step)):
            raise InputError(f"--vary {name}: START, STOP and STEP must be finite, got {spec!r}")
        if step <= 0:
            raise InputError(f"--vary {name}: STEP must be positive, got {parts[2]}")
        if stop < start:
            raise InputError(f"--vary {name}: empty grid, STOP {parts[1]} is below START {parts[0]}")
        count = int((stop - start) / step + Decimal("1e-9")) + 1
        if count > MAX_POINTS:
            raise InputError(f"--vary {name}: {count} values is too many (at most {MAX_POINTS}); use a larger STEP")
        return name, [float(start + i * step) for i in range(count)]
    items = [v.strip() for v in spec.split(",")]
    if any(not v for v in items):
        raise InputError(f"--vary {name}: empty value in the list {spec!r}")
    try:
        values = [float(v) for v in items]
    except ValueError:
        values = items
    else:
        if not all(math.isfinite(v) for v in values):
            raise InputError(f"--vary {name}: values must be finite, got {spec!r}")
    if len(set(values)) != len(values):
        raise InputError(f"--vary {name}: a value is repeated in {spec!r}")
    return name, values


def parse_varies(texts) -> dict:
    """``--vary`` options (each ``NAME=...``, :func:`parse_vary`) -> ``{name: values}`` in the given order.

    Raises
    ------
    InputError
        A name given twice (all its values belong in one ``--vary``), or a bad option.
    """
    vary = {}
    for text in texts:
        name, values = parse_vary(text)
        if name in vary:
            raise InputError(f"--vary {name} is given twice; give all its values in one --vary")
        vary[name] = values
    return vary


def parse_range(text: str) -> tuple[str, np.ndarray]:
    """``"NAME=START:STOP:STEP"`` -> (name, values from START to STOP inclusive)."""
    name, sep, spec = str(text).partition("=")
    parts = spec.split(":")
    if not sep or not name.strip() or len(parts) != 3:
        raise InputError(f"--vary takes NAME=START:STOP:STEP, got {text!r}")
    try:
        start, stop, step = (float(p) for p in parts)
    except ValueError:
        raise InputError(f"--vary takes numbers in NAME=START:STOP:STEP, got {text!r}") from None
    return name.strip(), value_range(start, stop, step)


def value_range(start: float, stop: float, step: float, max_values: int = 10000) -> np.ndarray:
    """Values ``start, start + step, ...`` up to ``stop`` inclusive (within 1e-9 of a step)."""
    if not all(math.isfinite(x) for x in (start, stop, step)):
        raise InputError(f"START, STOP and STEP must be finite, got {start:g}:{stop:g}:{step:g}")
    if step <= 0:
        raise InputError(f"STEP must be positive, got {step:g}")
    if stop < start:
        raise InputError(f"STOP must be at least START, got {start:g}:{stop:g}")
    n = int(math.floor((stop - start) / step + 1e-9)) + 1
    if n > max_values:
        raise InputError(f"{n} parameter values is too many (at most {max_values}); use a larger STEP")
    return np.array([float(f"{start + step * i:.12g}") for i in range(n)])  # 0.30000000000000004 -> 0.3


def parse_knob(text: str) -> tuple[str, list]:
    """``"dt=0.01,0.005"`` -> ``("dt", [0.01, 0.005])`` (numbers where possible)."""
    name, sep, values = text.partition("=")
    name = name.strip()
    items = [v.strip() for v in values.split(",") if v.strip()]
    if not sep or not name or not items:
        raise InputError(f"--knob takes NAME=V1,V2,..., got {text!r}")
    parsed = []
    for v in items:
        try:
            parsed.append(int(v) if v.lstrip("-").isdigit() else float(v))
        except ValueError:
            parsed.append(v)
    return name, parsed
