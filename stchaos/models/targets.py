"""What a run is computed on: a system or a scene, given by name, path or object.

:func:`resolve_target` turns what a user names (``"lorenz63"``,
``"kymchaos"``, ``"my_scene.toml"``, a built :class:`System` or
:class:`Scene`) into one :class:`Target`: the built system, the numerics the
scene asks for, and the names needed to rebuild it (for resumable files).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from stchaos.errors import InputError, did_you_mean
from stchaos.models.scenes import Scene, is_scene, load_scene, scene_names
from stchaos.models.systems import SYSTEMS, System, get_system


@dataclass(frozen=True)
class Target:
    """A built system and the numerics its scene asks for.

    Attributes
    ----------
    system : System
    numerics : dict
        The scene's numerics entries (:data:`stchaos.models.numerics.NUMERICS`); empty for a bare system.
    scene : str or None
        The scene's name (None for a bare system).
    """

    system: System
    numerics: dict = field(default_factory=dict)
    scene: str | None = None


def resolve_target(target, params: dict | None = None) -> Target:
    """A system name, scene name, scene path, System or Scene (with ``params`` overrides) -> :class:`Target`.

    Raises
    ------
    InputError
        An unknown name, or ``params`` given with an already built object.
    """
    if isinstance(target, str):
        if is_scene(target):
            target = load_scene(target, params)
        elif target in SYSTEMS:
            return Target(get_system(target, params))
        else:
            raise InputError(
                f"'{target}' is neither a scene ({', '.join(scene_names())}, or a .toml path) "
                f"nor a system ({', '.join(SYSTEMS)}){did_you_mean(target, [*scene_names(), *SYSTEMS])}"
            )
    elif params:
        raise InputError("params can only be given with a system or scene name")
    if isinstance(target, Scene):
        return Target(target.system, dict(target.numerics), target.name)
    if isinstance(target, System):
        return Target(target)
    raise InputError(f"expected a system or scene name, got {target!r}")


def check_initial_state(system: System, y) -> np.ndarray:
    """A user-given initial state, checked against the system's dimension and finiteness (real numbers only)."""
    if np.iscomplexobj(y):
        raise InputError("the initial state holds complex values; a state is real: save its real part (np.real)")
    try:
        y = np.ascontiguousarray(y, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise InputError(f"the initial state must be numbers, got {np.asarray(y).dtype} values") from None
    if y.size != system.dim:
        raise InputError(f"initial state has {y.size} values, {system.name} with these parameters has {system.dim}")
    if not np.all(np.isfinite(y)):
        raise InputError("initial state holds NaN or inf values")
    return y
