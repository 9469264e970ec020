"""Time-stepping schemes with exact tangents, and their explicit registry.

Each scheme is a :class:`~solvers.schemes.base.Stepper` subclass in a module of
its own; :data:`SCHEMES` lists them by name (no registration by import side
effect).
"""

from __future__ import annotations

from solvers.errors import IntegrationError
from solvers.schemes.base import Stepper
from solvers.schemes.etdrk4 import ETDRK4
from solvers.schemes.imex import IMEX
from solvers.schemes.map import MapIteration
from solvers.schemes.rk import RK4
from solvers.system import Kernels

#: name -> Stepper subclass
SCHEMES: dict[str, type[Stepper]] = {cls.name: cls for cls in (RK4, MapIteration, IMEX, ETDRK4)}


def make_stepper(scheme: str, kernels: Kernels, dt: float) -> Stepper:
    """Build the stepper registered under ``scheme``."""
    try:
        cls = SCHEMES[scheme]
    except KeyError:
        raise ValueError(
            f"unknown scheme '{scheme}'; known: {', '.join(sorted(SCHEMES))}"
        ) from None
    return cls(kernels, dt)


__all__ = ["SCHEMES", "IntegrationError", "Stepper", "make_stepper"]
