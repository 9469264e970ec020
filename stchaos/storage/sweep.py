"""Sweep files (``stchaos sweep --out``): one group per grid point, added as points finish.

Layout of a sweep file::

    /                       attrs: kind="sweep", sweep_json (target, measure, --set values, numerics, the
                                   varied names), stchaos_version, created, updated
    /<name>=<value>,...     one group per point, e.g. "rho=28,sigma=10"; attrs: status ("complete" or
                            "failed: <message>"), point_json (the varied values), wall_s, one attribute per
                            varied value; below it the layout of a ``stchaos spectrum --out`` file (its root
                            attributes, summary_json included, on the group) or of a ``stchaos simulate
                            --out`` file; a point that failed before computing anything holds attributes only.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from stchaos.errors import InputError
from stchaos.storage.atomic import atomic_path, h5_attr, now
from stchaos.storage.simulation import write_simulation
from stchaos.storage.spectrum import write_spectrum


#: point-group attributes written by :func:`write_sweep_points`; a varied name equal to one of these is kept in
#: point_json only
SWEEP_POINT_ATTRS = ("status", "point_json", "wall_s", "kind", "system", "scene", "summary_json", "save_every",
                     "settings_json", "stchaos_version", "created", "field_names", "resolution_json")


def write_sweep_points(path, settings: dict, points, layout: str) -> Path:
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
        Which writer lays out the results:
        :func:`~stchaos.storage.spectrum.write_spectrum` or
        :func:`~stchaos.storage.simulation.write_simulation`.

    Returns
    -------
    Path
    """
    import h5py

    from stchaos import __version__

    path = Path(path)
    writer = {"spectrum": write_spectrum, "simulate": write_simulation}[layout]
    exists = path.is_file()
    with atomic_path(path, copy_existing=True) as tmp, tempfile.TemporaryDirectory(prefix="stchaos-sweep-") as scratch, \
            h5py.File(tmp, "a" if exists else "w") as f:
        if not exists:
            f.attrs["kind"] = "sweep"
            f.attrs["created"] = now()
        f.attrs["sweep_json"] = json.dumps(settings)
        f.attrs["stchaos_version"] = __version__
        f.attrs["updated"] = now()
        for name, attrs, result in points:
            if name in f:
                del f[name]
            if result is None:
                group = f.create_group(name)
            else:
                single = writer(Path(scratch) / "point.h5", result)
                with h5py.File(single, "r") as src:
                    f.copy(src["/"], f, name=name)
                single.unlink()
                group = f[name]
            for key, value in attrs.items():
                group.attrs[key] = h5_attr(value)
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
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise InputError(f"{path} exists and is not a readable HDF5 file; choose another output file") from None
    with f:
        if f.attrs.get("kind") != "sweep" or "sweep_json" not in f.attrs:
            raise InputError(f"{path} exists and is not a sweep file written by 'stchaos sweep'; choose another output file")
        settings = json.loads(f.attrs["sweep_json"])
        points = {}
        for name, group in f.items():
            if not isinstance(group, h5py.Group) or "point_json" not in group.attrs:
                continue
            exps = group["exponents"][()] if isinstance(group.get("exponents"), h5py.Dataset) else None
            points[name] = {
                "values": json.loads(group.attrs["point_json"]),
                "status": str(group.attrs.get("status", "unknown")),
                "wall_s": float(group.attrs.get("wall_s", float("nan"))),
                "max_exponent": float(exps[0]) if exps is not None and exps.size else None,
            }
    return settings, points
