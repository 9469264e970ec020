"""Simulation files (``stchaos simulate --out``), readable with plain h5py.

Layout::

    /                       attrs: kind="simulation", system, scene, status,
                                   save_every, wall_s, stchaos_version, created,
                                   field_names (the fields' dataset names, in state order),
                                   settings_json (how to rebuild the run, for resuming),
                                   resolution_json (grid systems: per field, from
                                   which time its grid resolved it and the largest
                                   share of its variance at the grid's shortest
                                   wavelengths after that; analysis.resolution)
    /parameters, /numerics  attrs: every setting
    /t                      (n_saved,)     times of the frames
    /x                      (n,)           cell centres
    /<field>                (n_saved, n)   one dataset per field, named as the system names it
                                           (elastomer: /eps, /rho; one unnamed field: /u)
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from stchaos.errors import InputError
from stchaos.results import Simulation
from stchaos.storage.atomic import atomic_path, h5_attr, now, open_hdf5, write_settings


def write_simulation(path, sim: Simulation) -> Path:
    """Write a :class:`~stchaos.results.Simulation` to ``path`` (atomically)."""
    import h5py

    from stchaos import __version__

    path = Path(path)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["kind"] = "simulation"
        f.attrs["system"] = sim.system
        f.attrs["scene"] = h5_attr(sim.scene)
        f.attrs["status"] = sim.status
        f.attrs["save_every"] = sim.numerics["save_every"]
        f.attrs["wall_s"] = sim.wall_s
        if sim.settings:
            f.attrs["settings_json"] = json.dumps(sim.settings)
        if sim.resolution:
            f.attrs["resolution_json"] = json.dumps(sim.resolution, allow_nan=False)
        f.attrs["field_names"] = list(sim.field_names)
        f.attrs["stchaos_version"] = __version__
        f.attrs["created"] = now()
        write_settings(f, sim.parameters, sim.numerics)
        f.create_dataset("t", data=np.asarray(sim.times)).attrs["units"] = "time"
        f.create_dataset("x", data=sim.x).attrs["units"] = "length"
        for name, data in sim.fields().items():
            f.create_dataset(name, data=data, compression="gzip", chunks=True)
    return path


def read_simulation(path) -> dict:
    """Read a simulation file: ``{"t", "x", fields..., "attrs", "parameters"}``."""
    import h5py

    path = Path(path)
    with open_hdf5(path) as f:
        if f.attrs.get("kind") != "simulation":
            raise InputError(f"{path} is not a simulation file written by 'stchaos simulate'")
        out = {name: f[name][()] for name in f if isinstance(f[name], h5py.Dataset)}
        out["attrs"] = dict(f.attrs)
        out["parameters"] = dict(f["parameters"].attrs)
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
