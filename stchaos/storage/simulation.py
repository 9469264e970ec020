"""Simulation files (``stchaos simulate --out``): netCDF-4, readable with plain h5py and xarray.

Layout (conventions: :mod:`stchaos.storage.netcdf`)::

    /                       attrs: kind="simulation", system, scene (left out without one), status,
                                   save_every, wall_s, created,
                                   field_names (the fields' dataset names, in state order),
                                   settings_json (how to rebuild the run, for resuming),
                                   resolution_json (grid systems: per field, from
                                   which time its grid resolved it and the largest
                                   share of its variance at the grid's shortest
                                   wavelengths after that; analysis.resolution),
                                   parameter_<name> and numerics_<name> (one per entry),
                                   provenance (provenance_json, stchaos_version, git_commit, command)
    /parameters, /numerics  attrs: every setting (None entries left out)
    /t                      (n_saved,)     coordinate: times of the frames
    /x                      (n,)           coordinate: cell centres
    /<field>                (t, x)         one variable per field, named as the system names it
                                           (elastomer: /eps, /rho; one unnamed field: /u)

``xarray.open_dataset(path, engine="h5netcdf")`` shows the coordinates ``t``
and ``x`` and one data variable per field.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from stchaos.errors import InputError
from stchaos.results import Simulation
from stchaos.storage.atomic import atomic_path, check_writable, now, open_hdf5
from stchaos.storage.netcdf import (dimension, dumps, read_attrs, set_attrs, variable, write_provenance,
                                    write_settings)

KIND = "simulation"


def write_simulation_group(g, sim: Simulation) -> None:
    """The simulation layout (module docstring) in the h5py group ``g`` (a file's root or a point's group)."""
    set_attrs(g, {"kind": KIND, "system": sim.system, "scene": sim.scene, "status": sim.status,
                  "save_every": sim.numerics["save_every"], "wall_s": sim.wall_s,
                  "settings_json": json.dumps(sim.settings, allow_nan=False) if sim.settings else None,
                  "resolution_json": dumps(sim.resolution) if sim.resolution else None,
                  "field_names": list(sim.field_names), "created": now()})
    write_settings(g, sim.parameters, sim.numerics)
    t = dimension(g, "t", np.asarray(sim.times, dtype=float), "time", "time of the saved frame")
    x = dimension(g, "x", np.asarray(sim.x, dtype=float), "length", "position of the grid cell's centre")
    for name, data in sim.fields().items():
        variable(g, name, data, (t, x), "1", f"field {name} of {sim.system}", compression="gzip", chunks=True)


def write_simulation(path, sim: Simulation) -> Path:
    """Write a :class:`~stchaos.results.Simulation` to ``path`` (atomically).

    An existing file at ``path`` is replaced only if it is a simulation file;
    anything else is refused.
    """
    import h5py

    path = Path(path)
    check_writable(path, KIND)
    with atomic_path(path) as tmp, h5py.File(tmp, "w", track_order=True) as f:
        write_simulation_group(f, sim)
        write_provenance(f)
    return path


def read_simulation(path) -> dict:
    """Read a simulation file: ``{"t", "x", fields..., "attrs", "parameters"}``.

    ``attrs`` and ``parameters`` are the attributes as Python values
    (:func:`stchaos.storage.netcdf.read_value`: booleans as ``bool``, a
    missing value of an older file as None).
    """
    import h5py

    path = Path(path)
    with open_hdf5(path) as f:
        if f.attrs.get("kind") != KIND:
            raise InputError(f"{path} is not a simulation file written by 'stchaos simulate'")
        out = {name: f[name][()] for name in f if isinstance(f[name], h5py.Dataset)}
        out["attrs"] = read_attrs(f.attrs)
        out["parameters"] = read_attrs(f["parameters"].attrs)
    return out


def field_names(data: dict) -> list[str]:
    """The fields of a simulation read by :func:`read_simulation`, in state order."""
    names = data["attrs"].get("field_names")
    if names is not None:
        return [str(n) for n in names]
    # files written before the field names were recorded: the elastomer's, else one field u
    return [k for k in ("eps", "rho") if k in data] or [k for k in ("u",) if k in data]


def last_state(path) -> np.ndarray:
    """The last frame of a simulation file as a state vector (fields one after another).

    A ``.npy`` file is taken as the state vector itself.
    """
    if str(path).endswith(".npy"):
        if not Path(path).is_file():
            raise InputError(f"file {path} does not exist")
        return np.load(path)
    data = read_simulation(path)
    names = field_names(data)
    if not names:
        raise InputError(f"{path} holds no fields to start from")
    return np.concatenate([data[name][-1] for name in names])
