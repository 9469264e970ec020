"""Ensemble files (``stchaos spectrum --ensemble N --out``), written after every member.

Layout (a killed run keeps the members done; a rerun with the same settings reuses them)::

    /                       attrs: kind="lyapunov_ensemble", system, status ("running", "complete"),
                                   settings_json (target, --set values, numerics, base seed: compared on resume),
                                   summary_json (the pooled result so far), created, provenance
    /exponent               (k,)       1..k (dimension)
    /member                 (N,)       member indices (dimension)
    /exponents, /stderr     (exponent) the pooled exponents and their honest error
    /member_exponents       (member, exponent)  each member's exponents (_FillValue NaN: members that failed)
    /members/m=<i>          one group per member done or failed: attrs index, seed, status, member_wall_s,
                            regime, regime_features_json; a member that computed a spectrum holds the
                            spectrum layout (:func:`stchaos.storage.spectrum.write_spectrum_group`) and
                            t_averaged, mean_divergence, interval_time, error_method, stop_reason, wall_s,
                            is_map, full_spectrum, parameters_json, numerics_json, resolution_json

The conventions (dimensions, units, booleans, missing values) are those of :mod:`stchaos.storage.netcdf`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from solvers.lyapunov import LyapunovResult

from stchaos.errors import InputError
from stchaos.results import EnsembleMember, EnsembleResult, SpectrumResult
from stchaos.storage.atomic import atomic_path, check_writable, now, open_hdf5
from stchaos.storage.netcdf import (dumps, index_dimension, member_dimension, read_flag, set_attrs, variable,
                                    write_provenance)
from stchaos.storage.spectrum import exponent_units, write_spectrum_group

KIND = "lyapunov_ensemble"


def write_ensemble(path, result: EnsembleResult, settings: dict, status: str = "complete") -> Path:
    """Write an :class:`~stchaos.results.EnsembleResult` (its members so far) atomically."""
    import h5py

    path = Path(path)
    check_writable(path, KIND)
    k = result.exponents.size
    units = exponent_units(result.is_map)
    with atomic_path(path) as tmp, h5py.File(tmp, "w", track_order=True) as f:
        set_attrs(f, {"kind": KIND, "system": result.system, "status": status, "created": now(),
                      "settings_json": json.dumps(settings), "summary_json": dumps(result.to_dict())})
        write_provenance(f)
        exponent = index_dimension(f, "exponent", k, "index of the Lyapunov exponent, largest first")
        member = member_dimension(f, [m.index for m in result.members])
        variable(f, "exponents", result.exponents, (exponent,), units, "pooled Lyapunov exponents", fill=np.nan)
        variable(f, "stderr", result.stderr, (exponent,), units,
                 "honest standard error of the pooled exponents (see error_method in summary_json)", fill=np.nan)
        rows = np.full((len(result.members), k), np.nan)
        for j, m in enumerate(result.members):
            if m.result is not None:
                rows[j, : m.result.exponents.size] = m.result.exponents[:k]
        variable(f, "member_exponents", rows, (member, exponent), units,
                 "each member's exponents (missing: no spectrum)", fill=np.nan)
        members = f.create_group("members")
        for m in result.members:
            g = members.create_group(f"m={m.index}", track_order=True)
            if m.result is not None:
                write_spectrum_group(g, m.result)
                lyap = m.result.lyapunov
                set_attrs(g, {"t_averaged": lyap.t_averaged, "mean_divergence": lyap.mean_divergence,
                              "interval_time": lyap.interval_time, "error_method": lyap.error_method,
                              "stop_reason": lyap.stop_reason, "wall_s": m.result.wall_s,
                              "is_map": m.result.is_map, "full_spectrum": m.result.full_spectrum,
                              "parameters_json": dumps(m.result.parameters, default=str),
                              "numerics_json": dumps(m.result.numerics, default=str),
                              "resolution_json": dumps(m.result.resolution)})
            set_attrs(g, {"index": m.index, "seed": m.seed, "status": m.status, "member_wall_s": m.wall_s,
                          "regime": m.regime, "regime_features_json": dumps(m.regime_features)})
    return path


def read_ensemble(path) -> tuple[dict, dict[int, EnsembleMember]]:
    """``(settings, {index: EnsembleMember})`` of the complete members in an ensemble file."""
    import h5py

    path = Path(path)
    with open_hdf5(path) as f:
        if f.attrs.get("kind") != KIND or "settings_json" not in f.attrs:
            raise InputError(f"{path} exists and is not an ensemble file written by 'stchaos spectrum --ensemble'; "
                             "choose another output file")
        try:
            settings = json.loads(f.attrs["settings_json"])
        except json.JSONDecodeError:
            raise InputError(f"{path}: its settings_json attribute is not valid JSON; choose another output file") from None
        done = {}
        for g in f["members"].values():
            if not isinstance(g, h5py.Group) or g.attrs.get("status") != "complete" or "exponents" not in g:
                continue
            lyap = LyapunovResult(
                exponents=g["exponents"][()], stderr=g["stderr"][()], local_exponents=g["local_exponents"][()],
                interval_time=float(g.attrs["interval_time"]), t_averaged=float(g.attrs["t_averaged"]),
                mean_divergence=float(g.attrs["mean_divergence"]), error_method=str(g.attrs["error_method"]),
                stop_reason=str(g.attrs["stop_reason"]), state=g["final_state"][()],
                tangent=np.zeros((g["final_state"].shape[0], 0)))
            res = SpectrumResult(system=str(g.attrs["system"]), parameters=json.loads(g.attrs["parameters_json"]),
                                 numerics=json.loads(g.attrs["numerics_json"]), lyapunov=lyap,
                                 wall_s=float(g.attrs["wall_s"]), status="complete", is_map=read_flag(g.attrs["is_map"]),
                                 full_spectrum=read_flag(g.attrs["full_spectrum"]),
                                 resolution=json.loads(g.attrs.get("resolution_json", "{}")))
            index = int(g.attrs["index"])
            done[index] = EnsembleMember(index=index, seed=int(g.attrs["seed"]), status="complete", result=res,
                                         wall_s=float(g.attrs["member_wall_s"]), reused=True,
                                         regime_features=json.loads(g.attrs.get("regime_features_json", "{}")))
    return settings, done
