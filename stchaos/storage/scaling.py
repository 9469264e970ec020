"""Size-scaling files (``stchaos scaling --out``), written after every length.

Layout (a killed or failed run keeps the lengths done)::

    /             attrs: kind="size_scaling", target, status ("running", "complete" or "failed: <message>"),
                         settings_json (what every length shares: target, --set values, numerics, exponents
                         or fraction), summary_json (the lengths done, with fits once two are), stchaos_version
    /L=<length>   one group per length done (or the one that failed): attrs length, n, status, wall_s,
                  system, is_map, full_spectrum, parameters_json, numerics_json, interval_time, t_averaged,
                  mean_divergence, error_method, stop_reason, resolution_json; datasets exponents, stderr,
                  local_exponents, final_state, final_tangent
"""

from __future__ import annotations

import json
from pathlib import Path

from solvers.lyapunov import LyapunovResult

from stchaos.errors import InputError
from stchaos.results import ScalingResult, SpectrumResult
from stchaos.storage.atomic import atomic_path, check_writable, open_hdf5


def write_scaling(path, result: ScalingResult, settings: dict | None = None, status: str = "complete", failed=None) -> Path:
    """Write a :class:`~stchaos.results.ScalingResult` (its lengths done so far) atomically.

    ``failed``, if given, is ``(length, n, SpectrumResult)`` of a length that
    failed, stored with what it computed and its status (not reused on resume).
    """
    import h5py

    from stchaos import __version__

    path = Path(path)
    check_writable(path)
    groups = list(zip(result.lengths, result.grid_points, result.spectra))
    if failed is not None and failed[2] is not None:
        groups.append(failed)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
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
    return path


def read_scaling(path) -> tuple[dict | None, dict]:
    """``(settings, {length: (n, SpectrumResult)})`` of the complete lengths in a size-scaling file."""
    import h5py

    path = Path(path)
    with open_hdf5(path) as f:
        if f.attrs.get("kind") != "size_scaling":
            raise InputError(f"{path} exists and is not a file written by 'stchaos scaling'; choose another output file")
        if "settings_json" not in f.attrs:
            raise InputError(f"{path} was written by an older stchaos without its settings; choose another output file")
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
