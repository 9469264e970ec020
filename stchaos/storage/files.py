"""HDF5 files written by stchaos, readable with plain h5py.

Layout of a spectrum file (``stchaos spectrum --out``)::

    /                       attrs: kind="lyapunov_spectrum", system, status,
                                   stchaos_version, created, summary_json
    /parameters             attrs: one per model parameter
    /numerics               attrs: scheme, dt, qr_every, t_transient, ...
    /exponents              (k,)   attrs: units
    /stderr                 (k,)   attrs: method
    /local_exponents        (n_intervals, k)  attrs: interval_time, units
    /final_state            (dim,)

Layout of a simulation file (``stchaos simulate --out``)::

    /                       attrs: kind="simulation", system, scene, status,
                                   save_every, stchaos_version, created,
                                   resolution_json (grid systems: per field, from
                                   which time its grid resolved it and the largest
                                   share of its variance at the grid's shortest
                                   wavelengths after that; analysis.resolution)
    /parameters, /numerics  attrs: every setting
    /t                      (n_saved,)     times of the frames
    /x                      (n,)           cell centres
    /eps, /rho              (n_saved, n)   the fields (elastomer; other systems: /u, ...)

The layouts of size-scaling files (``stchaos scaling --out``) and sweep
files (``stchaos sweep --out``) are given with their writers below.

Files are written to a temporary name and moved into place, so a crash never
leaves a half-written file under the final name.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from stchaos.errors import InputError


def _attr(value):
    """A value h5py can store as an attribute (None becomes the string 'none')."""
    if value is None:
        return "none"
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    return value


def check_writable(path) -> None:
    """Raise InputError unless a file can be created at ``path`` (checked before long runs)."""
    path = Path(path)
    parent = path.resolve().parent
    if not parent.is_dir():
        raise InputError(f"cannot write {path}: directory {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise InputError(f"cannot write {path}: directory {parent} is not writable")


def write_spectrum(path, result) -> Path:
    """Write a :class:`stchaos.run.spectrum.SpectrumResult` to ``path`` (atomically)."""
    import h5py

    from stchaos import __version__

    path = Path(path)
    check_writable(path)
    tmp = path.with_name(path.name + ".partial")
    lyap = result.lyapunov
    units = "1/iteration" if result.is_map else "1/time"
    with h5py.File(tmp, "w") as f:
        f.attrs["kind"] = "lyapunov_spectrum"
        f.attrs["system"] = result.system
        f.attrs["status"] = result.status
        f.attrs["stchaos_version"] = __version__
        f.attrs["created"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        f.attrs["summary_json"] = json.dumps(result.to_dict())
        _write_settings(f, result.parameters, result.numerics)
        f.create_dataset("exponents", data=lyap.exponents).attrs["units"] = units
        f.create_dataset("stderr", data=lyap.stderr).attrs["method"] = lyap.error_method
        d = f.create_dataset("local_exponents", data=lyap.local_exponents, compression="gzip")
        d.attrs["interval_time"] = lyap.interval_time
        d.attrs["units"] = units
        f.create_dataset("final_state", data=lyap.state)
    os.replace(tmp, path)
    return path


def read_summary(path) -> dict:
    """The JSON summary stored in a file written by :func:`write_spectrum`."""
    import h5py

    with h5py.File(path, "r") as f:
        return json.loads(f.attrs["summary_json"])


def _write_settings(f, parameters: dict, numerics: dict):
    g = f.create_group("parameters")
    for name, value in parameters.items():
        g.attrs[name] = _attr(value)
    g = f.create_group("numerics")
    for name, value in numerics.items():
        g.attrs[name] = _attr(value)


def write_simulation(path, sim) -> Path:
    """Write a :class:`stchaos.run.simulate.Simulation` to ``path`` (atomically)."""
    import h5py

    from stchaos import __version__

    path = Path(path)
    tmp = path.with_name(path.name + ".partial")
    with h5py.File(tmp, "w") as f:
        f.attrs["kind"] = "simulation"
        f.attrs["system"] = sim.system
        f.attrs["scene"] = _attr(sim.scene)
        f.attrs["status"] = sim.status
        f.attrs["save_every"] = sim.numerics["save_every"]
        f.attrs["wall_s"] = sim.wall_s
        if sim.settings:
            f.attrs["settings_json"] = json.dumps(sim.settings)
        if sim.resolution:
            f.attrs["resolution_json"] = json.dumps(sim.resolution, allow_nan=False)
        f.attrs["stchaos_version"] = __version__
        f.attrs["created"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        _write_settings(f, sim.parameters, sim.numerics)
        f.create_dataset("t", data=np.asarray(sim.times)).attrs["units"] = "time"
        f.create_dataset("x", data=sim.x).attrs["units"] = "length"
        for name, data in sim.fields().items():
            f.create_dataset(name, data=data, compression="gzip", chunks=True)
    os.replace(tmp, path)
    return path


def open_hdf5(path):
    """Open an HDF5 file for reading, or raise InputError saying why not."""
    import h5py

    path = Path(path)
    if not path.is_file():
        raise InputError(f"file {path} does not exist")
    try:
        return h5py.File(path, "r")
    except OSError:
        raise InputError(f"{path} is not a readable HDF5 file") from None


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


def last_state(path) -> np.ndarray:
    """The last frame of a simulation file as a state vector (fields one after another).

    A ``.npy`` file is taken as the state vector itself.
    """
    if str(path).endswith(".npy"):
        if not Path(path).is_file():
            raise InputError(f"file {path} does not exist")
        return np.load(path)
    data = read_simulation(path)
    names = [k for k in ("eps", "rho") if k in data] or [k for k in ("u",) if k in data]
    if not names:
        raise InputError(f"{path} holds no fields to start from")
    return np.concatenate([data[name][-1] for name in names])


# --- size scaling (``stchaos scaling --out``) ------------------------------------------------------------------
#
# Layout of a size-scaling file, written after every length (a killed or failed run keeps the lengths done)::
#
#     /             attrs: kind="size_scaling", target, status ("running", "complete" or "failed: <message>"),
#                          settings_json (what every length shares: target, --set values, numerics, exponents
#                          or fraction), summary_json (the lengths done, with fits once two are), stchaos_version
#     /L=<length>   one group per length done (or the one that failed): attrs length, n, status, wall_s,
#                   system, is_map, full_spectrum, parameters_json, numerics_json, interval_time, t_averaged,
#                   mean_divergence, error_method, stop_reason, resolution_json; datasets exponents, stderr, local_exponents,
#                   final_state, final_tangent

def write_scaling(path, result, settings: dict | None = None, status: str = "complete", failed=None) -> Path:
    """Write a :class:`stchaos.run.size_scaling.ScalingResult` (its lengths done so far) atomically.

    ``failed``, if given, is ``(length, n, SpectrumResult)`` of a length that
    failed, stored with what it computed and its status (not reused on resume).
    """
    import h5py

    from stchaos import __version__

    path = Path(path)
    check_writable(path)
    tmp = path.with_name(path.name + ".partial")
    groups = list(zip(result.lengths, result.grid_points, result.spectra))
    if failed is not None and failed[2] is not None:
        groups.append(failed)
    with h5py.File(tmp, "w") as f:
        f.attrs["kind"] = "size_scaling"
        f.attrs["target"] = result.target
        f.attrs["status"] = status
        f.attrs["stchaos_version"] = __version__
        f.attrs["settings_json"] = json.dumps(settings)
        f.attrs["summary_json"] = json.dumps(result.to_dict(), allow_nan=False)
        for L, n, res in groups:
            g = f.create_group(f"L={L:g}")
            lyap = res.lyapunov
            g.attrs.update({"length": L, "n": n, "status": res.status, "wall_s": res.wall_s, "system": res.system,
                            "is_map": int(res.is_map), "full_spectrum": int(res.full_spectrum),
                            "parameters_json": json.dumps(res.parameters, default=str),
                            "numerics_json": json.dumps(res.numerics, default=str),
                            "interval_time": lyap.interval_time, "t_averaged": lyap.t_averaged,
                            "mean_divergence": lyap.mean_divergence, "error_method": lyap.error_method,
                            "stop_reason": lyap.stop_reason, "resolution_json": json.dumps(res.resolution)})
            g.create_dataset("exponents", data=lyap.exponents)
            g.create_dataset("stderr", data=lyap.stderr)
            g.create_dataset("local_exponents", data=lyap.local_exponents, compression="gzip")
            g.create_dataset("final_state", data=lyap.state)
            g.create_dataset("final_tangent", data=lyap.tangent)
    os.replace(tmp, path)
    return path


def read_scaling(path) -> tuple[dict | None, dict]:
    """``(settings, {length: (n, SpectrumResult)})`` of the complete lengths in a size-scaling file."""
    import h5py

    from solvers.lyapunov import LyapunovResult

    from stchaos.run.spectrum import SpectrumResult

    path = Path(path)
    with open_hdf5(path) as f:
        if f.attrs.get("kind") != "size_scaling":
            raise InputError(f"{path} exists and is not a file written by 'stchaos scaling'; give another --out")
        if "settings_json" not in f.attrs:
            raise InputError(f"{path} was written by an older stchaos without its settings; give another --out")
        settings = json.loads(f.attrs["settings_json"])
        done = {}
        for g in f.values():
            if not isinstance(g, h5py.Group) or g.attrs.get("status") != "complete":
                continue
            lyap = LyapunovResult(
                exponents=g["exponents"][()], stderr=g["stderr"][()], local_exponents=g["local_exponents"][()],
                interval_time=float(g.attrs["interval_time"]), t_averaged=float(g.attrs["t_averaged"]),
                mean_divergence=float(g.attrs["mean_divergence"]), error_method=str(g.attrs["error_method"]),
                stop_reason=str(g.attrs["stop_reason"]), state=g["final_state"][()], tangent=g["final_tangent"][()])
            res = SpectrumResult(system=str(g.attrs["system"]), parameters=json.loads(g.attrs["parameters_json"]),
                                 numerics=json.loads(g.attrs["numerics_json"]), lyapunov=lyap,
                                 wall_s=float(g.attrs["wall_s"]), status="complete", is_map=bool(g.attrs["is_map"]),
                                 full_spectrum=bool(g.attrs["full_spectrum"]),
                                 resolution=json.loads(g.attrs.get("resolution_json", "{}")))
            done[float(g.attrs["length"])] = (int(g.attrs["n"]), res)
    return settings, done


def write_checkpoint(path, settings: dict, state) -> Path:
    """A running spectrum's checkpoint: its settings (JSON) and the engine state (atomically)."""
    import h5py

    from stchaos import __version__

    path = Path(path)
    tmp = path.with_name(path.name + ".partial")
    filled = state.done if state.phase == "average" else 0
    with h5py.File(tmp, "w") as f:
        f.attrs["kind"] = "lyapunov_spectrum"
        f.attrs["status"] = "running"
        f.attrs["stchaos_version"] = __version__
        f.attrs["settings_json"] = json.dumps(settings)
        g = f.create_group("checkpoint")
        g.attrs["phase"] = state.phase
        g.attrs["done"] = state.done
        g.attrs["n_intervals_total"] = state.log_r.shape[0]
        g.create_dataset("state", data=state.state)
        g.create_dataset("tangent", data=state.tangent)
        g.create_dataset("log_r", data=state.log_r[:filled])
        g.create_dataset("divergence", data=state.div[:filled])
    os.replace(tmp, path)
    return path


def read_checkpoint(path):
    """``(settings, EngineState)`` from a file written by :func:`write_checkpoint`."""
    from solvers.lyapunov import EngineState

    path = Path(path)
    with open_hdf5(path) as f:
        if "checkpoint" not in f:
            status = f.attrs.get("status", "unknown")
            raise InputError(f"{path} holds no checkpoint to resume (status: {status})")
        settings = json.loads(f.attrs["settings_json"])
        g = f["checkpoint"]
        total = int(g.attrs["n_intervals_total"])
        log_r_part, div_part = g["log_r"][()], g["divergence"][()]
        k = settings["exponents"]
        log_r, div = np.empty((total, k)), np.empty(total)
        log_r[: log_r_part.shape[0]] = log_r_part
        div[: div_part.shape[0]] = div_part
        state = EngineState(str(g.attrs["phase"]), int(g.attrs["done"]), np.ascontiguousarray(g["state"][()]),
                            np.ascontiguousarray(g["tangent"][()]), log_r, div)
    return settings, state


# --- sweeps (``stchaos sweep``) -------------------------------------------------------------------------------
#
# Layout of a sweep file::
#
#     /                       attrs: kind="sweep", sweep_json (target, measure, --set values, numerics, the
#                                    varied names), stchaos_version, created, updated
#     /<name>=<value>,...     one group per point, e.g. "rho=28,sigma=10"; attrs: status ("complete" or
#                             "failed: <message>"), point_json (the varied values), wall_s, one attribute per
#                             varied value; below it the layout of a ``stchaos spectrum --out`` file (its root
#                             attributes, summary_json included, on the group) or of a ``stchaos simulate
#                             --out`` file; a point that failed before computing anything holds attributes only.

#: point-group attributes written by :func:`write_sweep_points`; a varied name equal to one of these is kept in
#: point_json only
SWEEP_POINT_ATTRS = ("status", "point_json", "wall_s", "kind", "system", "scene", "summary_json", "save_every",
                     "settings_json", "stchaos_version", "created")


def write_sweep_points(path, settings: dict, points, measure: str) -> Path:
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
        varied values), and a :class:`stchaos.run.spectrum.SpectrumResult` or
        :class:`stchaos.run.simulate.Simulation` (or None: attributes only).
    measure : {"spectrum", "simulate"}
        Which writer lays out the results: :func:`write_spectrum` or
        :func:`write_simulation`.

    Returns
    -------
    Path
    """
    import shutil
    import tempfile

    import h5py

    from stchaos import __version__

    path = Path(path)
    tmp = path.with_name(path.name + ".partial")
    writer = {"spectrum": write_spectrum, "simulate": write_simulation}[measure]
    exists = path.is_file()
    if exists:
        shutil.copyfile(path, tmp)
    try:
        with tempfile.TemporaryDirectory(prefix="stchaos-sweep-") as scratch, h5py.File(tmp, "a" if exists else "w") as f:
            if not exists:
                f.attrs["kind"] = "sweep"
                f.attrs["created"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
            f.attrs["sweep_json"] = json.dumps(settings)
            f.attrs["stchaos_version"] = __version__
            f.attrs["updated"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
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
                    group.attrs[key] = _attr(value)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    os.replace(tmp, path)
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
        raise InputError(f"{path} exists and is not a readable HDF5 file; give another --out") from None
    with f:
        if f.attrs.get("kind") != "sweep" or "sweep_json" not in f.attrs:
            raise InputError(f"{path} exists and is not a sweep file written by 'stchaos sweep'; give another --out")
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
