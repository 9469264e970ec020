"""Numerics entries: the one list of what a run's numerics may set, and the systems' defaults.

Scenes (their ``[numerics]`` table), ``--set`` overrides of a scene, the run
settings of :mod:`stchaos.run.settings` and the sweeps all take their names
from :data:`NUMERICS`.
"""

from __future__ import annotations

from dataclasses import dataclass

from stchaos.errors import InputError

#: every numerics entry a scene may set, with its type
NUMERICS: dict[str, type] = {
    "scheme": str, "dt": float, "t_transient": float, "t_align": float, "t_total": float,
    "qr_time": float, "qr_every": int, "exponents": int, "save_every": float, "seed": int,
}


@dataclass(frozen=True)
class Numerics:
    """Default numerics of a system (each can be overridden per run).

    ``exponents=None`` means the whole tangent space; ``qr_time`` is the QR
    interval as a time (rounded to whole steps of ``dt``).
    """

    scheme: str
    dt: float
    t_transient: float
    t_align: float
    t_total: float
    qr_time: float
    exponents: int | None = None


def parse_numeric(name: str, value):
    """A numerics entry converted to its type (:data:`NUMERICS`), or InputError."""
    kind = NUMERICS[name]
    if kind is not str and isinstance(value, str) and "_" in value:  # float("2_8") is 28: refuse the typo
        raise InputError(f"numerics entry {name} must be a plain number (no '_' in it), got {value!r}")
    try:
        if kind is int:
            as_float = float(value)
            if not as_float.is_integer():
                raise ValueError
            return int(as_float)
        return kind(value)
    except (TypeError, ValueError):
        raise InputError(f"numerics entry {name} must be {kind.__name__}, got {value!r}") from None


def whole_steps(interval: float, dt: float) -> tuple[int, float]:
    """``interval`` rounded to a whole number (at least 1) of steps ``dt``: ``(steps, steps * dt)``."""
    steps = max(1, int(round(interval / dt)))
    return steps, steps * dt
