"""What a sweep point computes: measures as plug-ins.

A :class:`Measure` bundles a compute function (run on a worker), the
numerics options it takes, a check that validates a point without
computing, and how the result is stored (the file layout of
:mod:`stchaos.storage.sweep`). The built-in measures are ``spectrum`` and
``simulate``; other packages define their own :class:`Measure` and pass the
object (the paper's phase diagram: :data:`stchaos.elastomer.phase_diagram.PHASE_MEASURE`).
Measures are sent to dask workers, so their functions must be module-level.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from stchaos.errors import InputError
from stchaos.models.targets import Target
from stchaos.run.settings import SimulationSettings, SpectrumSettings
from stchaos.run.simulate import simulate
from stchaos.run.spectrum import lyapunov_spectrum


@dataclass(frozen=True)
class Measure:
    """One kind of sweep point.

    Attributes
    ----------
    name : str
    options : tuple of str
        The numerics options it takes (besides the model parameters).
    compute : callable
        ``compute(target, params, **numerics) -> result``; raises on failure
        (an ``IntegrationError`` may carry the partial result as ``partial``).
    check : callable
        ``check(target: Target, numerics: dict)``: raises InputError for what
        ``compute`` would reject, without computing.
    layout : {"spectrum", "simulate"}
        The storage layout of what a point's group holds.
    stored : callable, optional
        ``stored(result) -> (attributes, object to store)`` where the file
        keeps part of the result plus extra group attributes; default: the
        result itself.
    leading_exponent : bool
        The result has ``exponents`` whose first the sweep's records report.
    """

    name: str
    options: tuple[str, ...]
    compute: Callable
    check: Callable[[Target, dict], None]
    layout: str
    stored: Callable | None = None
    leading_exponent: bool = False


def _pick(numerics: dict, options) -> dict:
    return {k: numerics.get(k) for k in options if k in numerics}


def check_spectrum(target: Target, numerics: dict) -> None:
    """What :func:`stchaos.run.spectrum.lyapunov_spectrum` would reject at this point."""
    SpectrumSettings.resolve(target.system, target.numerics, **_pick(numerics, SpectrumSettings.OPTIONS))


def check_simulation(target: Target, numerics: dict) -> None:
    """What :func:`stchaos.run.simulate.simulate` would reject at this point."""
    SimulationSettings.resolve(target.system, target.numerics, **_pick(numerics, SimulationSettings.OPTIONS))


SPECTRUM = Measure("spectrum", SpectrumSettings.OPTIONS, lyapunov_spectrum, check_spectrum, "spectrum",
                   leading_exponent=True)
SIMULATE = Measure("simulate", SimulationSettings.OPTIONS, simulate, check_simulation, "simulate")

#: the built-in measures, by name
MEASURES: dict[str, Measure] = {m.name: m for m in (SPECTRUM, SIMULATE)}


def get_measure(measure: Measure | str) -> Measure:
    """A :class:`Measure`, given itself or the name of a built-in one."""
    if isinstance(measure, Measure):
        return measure
    try:
        return MEASURES[measure]
    except (KeyError, TypeError):
        raise InputError(f"measure must be one of {', '.join(MEASURES)} (or a Measure), got {measure!r}") from None
