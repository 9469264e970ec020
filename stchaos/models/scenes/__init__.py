"""Scenes: a system with parameters, chosen effects and numerics, in a TOML file.

Named scenes ship in this folder (``kymchaos``, ``pulse``, ...); a scene can
also be the path of a user's TOML file with the same layout::

    description = "one line"
    system = "elastomer"
    [parameters]      # any parameter of the system, effects included (booleans)
    [numerics]        # scheme, dt, t_transient, t_align, t_total, qr_time or
                      # qr_every, exponents, save_every, seed

Overrides (``--set NAME=VALUE``) name a parameter or a numerics entry.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from stchaos.errors import InputError, did_you_mean
from stchaos.models.numerics import NUMERICS, parse_numeric
from stchaos.models.systems import SYSTEMS, System

HERE = Path(__file__).resolve().parent

@dataclass
class Scene:
    """A built system plus the numerics the scene asks for."""

    name: str
    description: str
    system: System
    numerics: dict = field(default_factory=dict)
    source: str = ""


def scene_names() -> list[str]:
    return sorted(p.stem for p in HERE.glob("*.toml"))


def is_scene(name: str) -> bool:
    """A named scene or an existing .toml path."""
    return name in scene_names() or name.endswith(".toml")


def _read(name: str) -> tuple[dict, str]:
    path = HERE / f"{name}.toml" if name in scene_names() else Path(name)
    if not path.is_file():
        raise InputError(f"scene file {name} does not exist; named scenes: {', '.join(scene_names())}")
    try:
        with open(path, "rb") as f:
            return tomllib.load(f), str(path)
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"scene file {path} is not valid TOML: {err}") from None


def load_scene(name: str, overrides: dict | None = None) -> Scene:
    """Load a named scene or a TOML path, with ``overrides`` of parameters or numerics."""
    data, source = _read(name)
    sections = ("description", "system", "parameters", "numerics")
    unknown = sorted(set(data) - set(sections))
    if unknown:
        raise InputError(f"scene {name}: unknown section(s) {', '.join(unknown)}{did_you_mean(unknown[0], sections)}; "
                         f"a scene has {', '.join(sections)}")
    system_name = data.get("system")
    if system_name not in SYSTEMS:
        hint = did_you_mean(system_name, SYSTEMS) if isinstance(system_name, str) else ""
        raise InputError(f"scene {name}: system must be one of {', '.join(SYSTEMS)}, got {system_name!r}{hint}")
    spec = SYSTEMS[system_name]
    for table in ("parameters", "numerics"):
        if not isinstance(data.get(table, {}), dict):
            raise InputError(f"scene {name}: {table} must be a table ([{table}] with NAME = VALUE lines), "
                             f"got {data[table]!r}")
    params = dict(data.get("parameters", {}))
    numerics = dict(data.get("numerics", {}))
    for key in numerics:
        if key not in NUMERICS:
            raise InputError(f"scene {name}: unknown numerics entry '{key}'{did_you_mean(key, NUMERICS)}; "
                             f"known: {', '.join(NUMERICS)}")
    known_params = {p.name for p in spec.params}
    for key, value in (overrides or {}).items():
        if key in known_params:
            params[key] = value
        elif key in NUMERICS:
            numerics[key] = value
        else:
            raise InputError(
                f"unknown entry '{key}' for scene {Path(name).stem}{did_you_mean(key, [*known_params, *NUMERICS])}: "
                f"not a parameter of {system_name} ({', '.join(sorted(known_params))}) nor a numerics entry "
                f"({', '.join(NUMERICS)})"
            )
    numerics = {k: parse_numeric(k, v) for k, v in numerics.items()}
    return Scene(
        name=Path(name).stem, description=str(data.get("description", "")),
        system=spec.build(params), numerics=numerics, source=source,
    )
