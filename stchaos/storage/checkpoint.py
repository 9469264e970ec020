"""Checkpoints of a running spectrum: its settings and the engine's state, to resume exactly.

Written into the spectrum's own ``--out`` file while it runs; the finished
run replaces it with the spectrum layout of :mod:`stchaos.storage.spectrum`.
Layout (conventions: :mod:`stchaos.storage.netcdf`)::

    /              attrs: kind="lyapunov_spectrum", status ("running", or "failed: <message>" for a run that
                          failed before it had a spectrum to store), settings_json (how to resume), created,
                          provenance (provenance_json, stchaos_version, git_commit, command)
    /checkpoint    attrs: phase, done, n_intervals_total
        component  (dim,)       coordinate: 0..dim-1
        exponent   (k,)         coordinate: 1..k
        interval   (filled,)    coordinate: 1..filled, the averaging intervals done
        state      (component,)            the state
        tangent    (component, exponent)   the tangent vectors
        log_r      (interval, exponent)    log |R_ii| of each interval done
        divergence (interval,)             phase-space divergence integrated over each interval done
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from solvers.lyapunov import EngineState

from stchaos.errors import InputError
from stchaos.storage.atomic import atomic_path, check_writable, now, open_hdf5
from stchaos.storage.netcdf import dimension, index_dimension, set_attrs, variable, write_provenance
from stchaos.storage.spectrum import KIND


def write_checkpoint(path, settings: dict, state) -> Path:
    """A running spectrum's checkpoint: its settings (JSON) and the engine state (atomically)."""
    import h5py

    path = Path(path)
    check_writable(path, KIND)
    filled = state.done if state.phase == "average" else 0
    k = state.tangent.shape[1]
    with atomic_path(path) as tmp, h5py.File(tmp, "w", track_order=True) as f:
        set_attrs(f, {"kind": KIND, "status": "running", "settings_json": json.dumps(settings, allow_nan=False),
                      "created": now()})
        write_provenance(f)
        g = f.create_group("checkpoint", track_order=True)
        set_attrs(g, {"phase": state.phase, "done": state.done, "n_intervals_total": state.log_r.shape[0]})
        component = dimension(g, "component", np.arange(state.state.shape[0], dtype=np.int64), "1",
                              "index of the state vector's component (fields one after another)")
        exponent = index_dimension(g, "exponent", k, "index of the Lyapunov exponent, largest first")
        interval = index_dimension(g, "interval", filled, "QR interval of the averaging done so far")
        variable(g, "state", state.state, (component,), "1", "state at the checkpoint")
        variable(g, "tangent", state.tangent, (component, exponent), "1", "orthonormal tangent vectors")
        variable(g, "log_r", state.log_r[:filled], (interval, exponent), "1", "log |R_ii| of each QR interval")
        variable(g, "divergence", state.div[:filled], (interval,), "1",
                 "phase-space divergence integrated over each QR interval")
    return path


def mark_failed(path, message: str) -> bool:
    """Record in a running spectrum's checkpoint file that the run failed (its checkpoint kept).

    Returns whether ``path`` held such a file.
    """
    import h5py

    path = Path(path)
    try:
        with h5py.File(path, "r") as f:
            running = f.attrs.get("kind") == KIND and f.attrs.get("status") == "running"
    except OSError:
        return False
    if not running:
        return False
    with atomic_path(path, copy_existing=True) as tmp, h5py.File(tmp, "a") as f:
        f.attrs["status"] = f"failed: {message}"
    return True


def read_checkpoint(path):
    """``(settings, EngineState)`` from a file written by :func:`write_checkpoint`."""
    path = Path(path)
    with open_hdf5(path) as f:
        if f.attrs.get("kind") != KIND:
            raise InputError(f"{path} is not a spectrum file written by 'stchaos spectrum --out'")
        if "checkpoint" not in f:
            status = f.attrs.get("status", "unknown")
            raise InputError(f"{path} holds no checkpoint to resume (status: {status})")
        try:
            settings = json.loads(f.attrs["settings_json"])
        except (json.JSONDecodeError, TypeError):
            raise InputError(f"{path}: its settings_json attribute is not valid JSON, so the run cannot be "
                             "resumed; start it again") from None
        if not isinstance(settings, dict) or "exponents" not in settings or "target" not in settings:
            raise InputError(f"{path}: its settings_json attribute does not describe a run; start it again")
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
