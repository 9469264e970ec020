"""The grid of a sweep: every point's values, overrides and numerics, validated before anything runs."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from stchaos.errors import InputError
from stchaos.models.numerics import NUMERICS
from stchaos.models.scenes import is_scene
from stchaos.models.targets import Target, resolve_target
from stchaos.run.measures import Measure, get_measure

#: at most this many points in one grid (a guard against a mistyped STEP)
MAX_POINTS = 100_000


def format_value(value) -> str:
    """A parameter value as it appears in a group name (``28``, ``0.3``, ``true``, ``rk4``).

    A float is written to 12 significant digits when those give it back
    exactly, else in full (the shortest text that does: ``29.000000000001``),
    so two different floats never share a name.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        text = f"{value:.12g}"
        return text if float(text) == value else repr(value)
    return str(value)


def point_name(values: dict) -> str:
    """The HDF5 group name of a point: ``"rho=28,sigma=10"`` (the varied names in order)."""
    return ",".join(f"{k}={format_value(v)}" for k, v in values.items())


def point_key(values: dict) -> tuple:
    """What two points share exactly when they are the same point: every varied name and its value.

    Numbers compare by value, exactly (``64`` and ``64.0`` are one value;
    ``29`` and ``29.000000000001`` are two: floats as stored, the shortest
    text that gives the same double back, which is what JSON writes),
    booleans and strings as themselves. The order of the names does not
    matter.
    """
    def norm(v):
        v = v.item() if hasattr(v, "item") else v
        if isinstance(v, bool):
            return ("bool", v)
        if isinstance(v, (int, float)):
            return ("number", v)
        return ("text", str(v))

    return tuple(sorted((str(k), norm(v)) for k, v in values.items()))


@dataclass
class PointTask:
    """One point: its group name, its varied values, and the overrides and numerics it runs with."""

    group: str
    values: dict
    params: dict
    numerics: dict


def canonical_numeric(name, value):
    """A numerics option as its type: integers and strings where :data:`NUMERICS` says so, else a float."""
    kind = NUMERICS.get(name, float)
    try:
        if kind is str:
            return str(value)
        as_float = float(value)
        if kind is int:
            if not as_float.is_integer():
                raise ValueError
            return int(as_float)
        return as_float
    except (TypeError, ValueError):
        text = "a string" if kind is str else "an integer" if kind is int else "a number"
        raise InputError(f"{name.replace('_', '-')} must be {text}, got {value!r}") from None


def check_point(target, params: dict, numerics: dict, measure: Measure | str = "spectrum") -> Target:
    """Validate one point as the worker will run it, without computing; returns its :class:`Target`.

    Raises
    ------
    InputError
        What the measure itself would reject: bad parameters, non-positive
        times, too many exponents, a t-total shorter than 4 QR intervals or
        one save interval, a bad seed or tol.
    """
    measure = get_measure(measure)
    resolved = resolve_target(target, params)
    measure.check(resolved, numerics)
    return resolved


def build_points(target, vary: dict, params: dict | None = None, measure: Measure | str = "spectrum",
                 numerics: dict | None = None) -> list[PointTask]:
    """The cartesian grid of ``vary`` (first name slowest), every point validated.

    Parameters
    ----------
    target : str
        System or scene name, or scene TOML path.
    vary : dict
        name -> list of values. A name is a model parameter (or, for a scene,
        any of its numerics entries), or a numerics option of the measure
        (its ``options``, e.g. ``dt``, ``seed``).
    params : dict, optional
        Fixed overrides (``--set``); must not name a varied parameter.
    measure : Measure or str
        What each point computes (:mod:`stchaos.run.measures`).
    numerics : dict, optional
        Fixed numerics options of the measure (None entries are ignored).

    Returns
    -------
    list of PointTask
        In grid order, each with its canonical values (as the system parses
        them: ``n`` an int, booleans, floats).

    Raises
    ------
    InputError
        Unknown measure, target, parameter or numerics option; a name both
        varied and fixed; an empty or too large grid; a point the measure
        would reject (the message names the point).
    """
    measure = get_measure(measure)
    params = dict(params or {})
    numerics = {k: v for k, v in (numerics or {}).items() if v is not None}
    allowed = measure.options
    for key in numerics:
        if key not in allowed:
            raise InputError(f"{key.replace('_', '-')} does not apply to measure {measure.name} (it takes: "
                             f"{', '.join(a.replace('_', '-') for a in allowed)})")
    if not vary:
        raise InputError("give at least one varied parameter (vary=)")
    system = resolve_target(target, params).system
    known = {p.name for p in system.spec.params}
    scene = isinstance(target, str) and is_scene(target)
    kinds = {}
    for name, values in vary.items():
        if name in params:
            raise InputError(f"{name} is both varied (vary=) and fixed (set=); give it once")
        if name in numerics:
            raise InputError(f"{name} is both varied (vary=) and fixed ({name}=); give it once")
        if not len(values):
            raise InputError(f"vary={name}: no values")
        if name in known or (scene and name in NUMERICS and name not in allowed):
            kinds[name] = "param"
        elif name in allowed:
            kinds[name] = "numerics"
        else:
            raise InputError(f"cannot vary '{name}': not a parameter of {system.name} ({', '.join(sorted(known))}) "
                             f"nor a numerics option of measure {measure.name} ({', '.join(allowed)})")
    total = math.prod(len(v) for v in vary.values())
    if total > MAX_POINTS:
        raise InputError(f"the grid has {total} points, too many (at most {MAX_POINTS})")
    tasks, seen = [], set()
    for combo in itertools.product(*vary.values()):
        raw = dict(zip(vary, combo))
        p_params = {**params, **{k: v for k, v in raw.items() if kinds[k] == "param"}}
        p_num = {**numerics, **{k: canonical_numeric(k, v) for k, v in raw.items() if kinds[k] == "numerics"}}
        label = ",".join(f"{k}={v}" for k, v in raw.items())
        try:
            resolved = check_point(target, p_params, p_num, measure)
            sys_p, scene_num = resolved.system, resolved.numerics
        except InputError as err:
            raise InputError(f"point {label}: {err}") from None
        values = {}
        for k, v in raw.items():
            if kinds[k] == "numerics":
                values[k] = p_num[k]
            elif k in sys_p.values:
                values[k] = sys_p.values[k]
            else:
                values[k] = scene_num.get(k, v)
        values = {k: (v.item() if hasattr(v, "item") else v) for k, v in values.items()}
        group = point_name(values)
        if "/" in group or group.startswith("."):
            raise InputError(f"point {label}: a value holding '/' or a leading '.' cannot name an HDF5 group")
        if group in seen or point_key(values) in seen:
            raise InputError(f"point {group} appears twice in the grid (values equal once parsed)")
        seen.update((group, point_key(values)))
        tasks.append(PointTask(group=group, values=values,
                               params={k: (values[k] if k in values else v) for k, v in p_params.items()},
                               numerics=p_num))
    return tasks
