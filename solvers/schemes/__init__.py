"""Time-stepping schemes with exact tangents, and their explicit registry.

Each scheme is a :class:`~solvers.schemes.base.Stepper` subclass in a module of
its own (the contract a scheme fulfils is in :mod:`solvers.schemes.base`);
:data:`SCHEMES` lists them by name (no registration by import side effect),
and :func:`available_schemes` says which of them can integrate a model.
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

#: Preferred order when several schemes fit: the model's natural scheme first (the map for maps; the
#: exponential integrator for semilinear flows, the IMEX scheme for split stiff flows), the general one last.
PREFERENCE = ("map", "etdrk4", "imex", "rk4")


def available_schemes(kernels: Kernels) -> tuple[str, ...]:
    """The names of the schemes whose needs ``kernels`` meets, the natural scheme first.

    Parameters
    ----------
    kernels : Kernels
        The model.

    Returns
    -------
    tuple of str
        In the order of :data:`PREFERENCE` (schemes not listed there follow in
        registry order): ``("map",)`` for a map, ``("etdrk4", "rk4")`` for a
        semilinear flow, ``("imex", "rk4")`` for a split flow, ``("rk4",)``
        otherwise.
    """
    order = [name for name in PREFERENCE if name in SCHEMES]
    order += [name for name in SCHEMES if name not in PREFERENCE]
    return tuple(name for name in order if SCHEMES[name].supports(kernels))


def make_stepper(scheme: str, kernels: Kernels, dt: float) -> Stepper:
    """Build the stepper registered under ``scheme``.

    Raises
    ------
    ValueError
        If ``scheme`` is unknown or cannot integrate ``kernels`` (see :meth:`Stepper.supports`).
    """
    try:
        cls = SCHEMES[scheme]
    except KeyError:
        raise ValueError(
            f"unknown scheme '{scheme}'; known: {', '.join(sorted(SCHEMES))}"
        ) from None
    return cls(kernels, dt)


__all__ = ["PREFERENCE", "SCHEMES", "IntegrationError", "Stepper", "available_schemes", "make_stepper"]
