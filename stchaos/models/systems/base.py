"""What every built-in system declares: parameters, numerics defaults, kernels.

A system module defines kernels (``solvers.jit.kernel``), NumPy references of
its right-hand side and Jacobian (for the tests), and one :class:`SystemSpec`.
:func:`SystemSpec.build` validates user values and returns a :class:`System`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from solvers.system import Kernels

from stchaos.errors import InputError


@dataclass(frozen=True)
class Param:
    """One model parameter: its default, type and admissible range."""

    name: str
    default: Any
    doc: str = ""
    kind: type = float
    minimum: float | None = None  # inclusive
    positive: bool = False
    choices: tuple | None = None

    def parse(self, value) -> Any:
        """Convert a user value (number or string) and check its range."""
        if self.kind is bool:
            return _parse_bool(self.name, value)
        if self.kind is str:
            if self.choices is not None and str(value) not in self.choices:
                raise InputError(f"parameter {self.name} must be one of {', '.join(self.choices)}, got {value!r}")
            return str(value)
        try:
            if self.kind is int:
                as_float = float(value)
                if not as_float.is_integer():
                    raise ValueError
                parsed = int(as_float)
            else:
                parsed = float(value)
        except (TypeError, ValueError):
            raise InputError(
                f"parameter {self.name} must be {'an integer' if self.kind is int else 'a number'}, got {value!r}"
            ) from None
        if not math.isfinite(parsed):
            raise InputError(f"parameter {self.name} must be finite, got {value!r}")
        if self.positive and parsed <= 0:
            raise InputError(f"parameter {self.name} must be positive, got {value!r}")
        if self.minimum is not None and parsed < self.minimum:
            raise InputError(f"parameter {self.name} must be at least {self.minimum:g}, got {value!r}")
        if self.choices is not None and parsed not in self.choices:
            raise InputError(
                f"parameter {self.name} must be one of {', '.join(map(str, self.choices))}, got {value!r}"
            )
        return parsed


_TRUE = {"true", "yes", "on", "1"}
_FALSE = {"false", "no", "off", "0"}


def _parse_bool(name, value) -> bool:
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    raise InputError(f"parameter {name} must be true or false, got {value!r}")


@dataclass(frozen=True)
class Numerics:
    """Default numerics of a system (each can be overridden per run).

    ``exponents=None`` means the whole tangent space.
    """

    scheme: str
    dt: float
    t_transient: float
    t_align: float
    t_total: float
    qr_time: float
    exponents: int | None = None


@dataclass(frozen=True)
class SystemSpec:
    """A built-in system: name, parameters and how to build its kernels."""

    name: str
    description: str
    kind: str  # "flow" | "map"
    params: tuple[Param, ...]
    numerics: Numerics
    make_kernels: Callable[[dict], Kernels]
    initial_state: Callable[[dict, np.random.Generator], np.ndarray]
    rhs_reference: Callable[[np.ndarray, dict], np.ndarray]
    jacobian_reference: Callable[[np.ndarray, dict], np.ndarray]
    schemes: tuple[str, ...] = ("rk4",)
    references: str = ""
    #: the state is fields on a 1-D grid of a PDE (n cells each), whose resolution can be checked
    #: (:mod:`analysis.resolution`); False for ODEs, maps and lattices of coupled sites
    grid_fields: bool = False

    def defaults(self) -> dict:
        return {p.name: p.default for p in self.params}

    def build(self, overrides: dict | None = None) -> "System":
        """Validate ``overrides`` against the parameters and build the system."""
        values = self.defaults()
        known = {p.name: p for p in self.params}
        for name, value in (overrides or {}).items():
            if name not in known:
                raise InputError(
                    f"unknown parameter '{name}' for {self.name}; known: {', '.join(known)}"
                )
            values[name] = known[name].parse(value)
        return System(self, values, self.make_kernels(values))


@dataclass
class System:
    """A system with its parameter values, ready to integrate."""

    spec: SystemSpec
    values: dict
    kernels: Kernels = field(repr=False)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def dim(self) -> int:
        return self.kernels.dim

    def initial_state(self, rng: np.random.Generator) -> np.ndarray:
        return np.ascontiguousarray(self.spec.initial_state(self.values, rng), dtype=np.float64)

    def rhs_reference(self, y):
        return self.spec.rhs_reference(np.asarray(y, dtype=float), self.values)

    def jacobian_reference(self, y):
        return self.spec.jacobian_reference(np.asarray(y, dtype=float), self.values)
