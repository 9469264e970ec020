"""Sweep files (``stchaos sweep --out``): one group per grid point, added as points finish.

Layout of a sweep file (netCDF-4 groups; conventions: :mod:`stchaos.storage.netcdf`)::

    /                       attrs: kind="sweep", sweep_json (target, measure, --set values, numerics, the
                                   varied names: what a resume must match), grid_json (name -> values of
                                   the grid of the run that last added points; absent in older
                                   files), created, updated, provenance (provenance_json,
                                   stchaos_version, git_commit, command: of the run that last added points)
    /<name>=<value>,...     one group per point, e.g. "rho=28,sigma=10" (floats to 12 significant digits
                            when those are exact, else in full); attrs: status ("complete" or
                            "failed: <message>"), point_json (the varied values, exactly: a resume
                            reuses the point only for equal values), wall_s, one attribute per
                            varied value; below it the layout of a ``stchaos spectrum --out`` file
                            (:func:`~stchaos.storage.spectrum.write_spectrum_group`: its root attributes,
                            summary_json included, on the group) or of a ``stchaos simulate --out`` file
                            (:func:`~stchaos.storage.simulation.write_simulation_group`); a point that failed
                            before computing anything holds attributes only.

``xarray.open_dataset(path, engine="h5netcdf", group="rho=28")`` opens one
point as a dataset (``xarray.open_datatree`` all of them).
"""

from __future__ import annotations

import json
from pathlib import Path

from stchaos.errors import InputError
from stchaos.storage.atomic import atomic_path, check_writable, now, open_hdf5
from stchaos.storage.netcdf import read_value, set_attrs, write_provenance
from stchaos.storage.simulation import write_simulation_group
from stchaos.storage.spectrum import write_spectrum_group

KIND = "sweep"

#: point-group attributes written by :func:`write_sweep_points`; a varied name equal to one of these is kept in
#: point_json only
SWEEP_POINT_ATTRS = ("status", "point_json", "wall_s", "kind", "system", "scene", "summary_json", "save_every",
                     "settings_json", "created", "field_names", "resolution_json", "convergence_json",
                     "warnings_json")


def write_sweep_points(path, settings: dict, points, layout: str, grid: dict | None = None) -> Path:
    """Add (or replace) point groups in the sweep file ``path``, atomically.

    The file is copied to a temporary name, the groups are added there, and
    the copy is moved into place, so a killed sweep leaves the file as it was
    after its last finished point.

    Parameters
    ----------
    path : path
        The sweep file; created (with no points) if it does not exist.
    settings : dict
        The sweep's settings, stored as the root attribute ``sweep_json``.
    points : iterable of (str, dict, result or None)
        Group name, attributes (``status``, ``point_json``, ``wall_s``, the
        varied values), and a :class:`~stchaos.results.SpectrumResult` or
        :class:`~stchaos.results.Simulation` (or None: attributes only).
    layout : {"spectrum", "simulate"}
        Which layout the point's group holds:
        :func:`~stchaos.storage.spectrum.write_spectrum_group` or
        :func:`~stchaos.storage.simulation.write_simulation_group`.
    grid : dict, optional
        name -> values of the grid that adds these points, stored as the
        root attribute ``grid_json`` (replacing the one there).

    Returns
    -------
    Path
    """
    import h5py

    path = Path(path)
    writer = {"spectrum": write_spectrum_group, "simulate": write_simulation_group}[layout]
    check_writable(path, KIND)
    exists = path.is_file()
    with atomic_path(path, copy_existing=True) as tmp, h5py.File(tmp, "a" if exists else "w", track_order=True) as f:
        if not exists:
            f.attrs["kind"] = KIND
            f.attrs["created"] = now()
        f.attrs["sweep_json"] = json.dumps(settings, allow_nan=False)
        if grid is not None:
            f.attrs["grid_json"] = json.dumps(grid, allow_nan=False)
        f.attrs["updated"] = now()
        write_provenance(f)
        for name, attrs, result in points:
            if name in f:
                del f[name]
            group = f.create_group(name, track_order=True)
            if result is not None:
                writer(group, result)
            set_attrs(group, attrs)
    return path


def read_sweep(path) -> tuple[dict | None, dict]:
    """``(settings, points)`` of a sweep file; ``(None, {})`` if ``path`` does not exist.

    ``points`` maps each group name to ``{"values", "status", "wall_s",
    "max_exponent"}`` (``max_exponent``: the first of the group's
    ``exponents``, None without them).
    """
    import h5py

    path = Path(path)
    if not path.exists():
        return None, {}
    with open_hdf5(path) as f:
        if f.attrs.get("kind") != KIND or "sweep_json" not in f.attrs:
            raise InputError(f"{path} exists and is not a sweep file written by 'stchaos sweep'; choose another output file")
        settings = json.loads(f.attrs["sweep_json"])
        points = {}
        for name, group in f.items():
            if not isinstance(group, h5py.Group) or "point_json" not in group.attrs:
                continue
            exps = group["exponents"][()] if isinstance(group.get("exponents"), h5py.Dataset) else None
            points[name] = {
                "values": json.loads(group.attrs["point_json"]),
                "status": str(read_value(group.attrs.get("status", "unknown"))),
                "wall_s": float(group.attrs.get("wall_s", float("nan"))),
                "max_exponent": float(exps[0]) if exps is not None and exps.size else None,
            }
    return settings, points


def read_sweep_grid(path) -> dict | None:
    """name -> values of the grid that last added points to the sweep file ``path`` (its ``grid_json``).

    None for a file written before sweep files recorded their grid (its
    points still carry their values, ``point_json``).
    """
    with open_hdf5(path) as f:
        if f.attrs.get("kind") != KIND:
            raise InputError(f"{path} is not a sweep file written by 'stchaos sweep'")
        return json.loads(f.attrs["grid_json"]) if "grid_json" in f.attrs else None
