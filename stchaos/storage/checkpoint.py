"""Checkpoints of a running spectrum: its settings and the engine's state, to resume exactly.

Written into the spectrum's own ``--out`` file while it runs (root attrs
kind="lyapunov_spectrum", status="running", settings_json; group
``/checkpoint`` with attrs phase, done, n_intervals_total and datasets
state, tangent, log_r, divergence); the finished run replaces it with the
spectrum layout of :mod:`stchaos.storage.spectrum`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from solvers.lyapunov import EngineState

from stchaos.errors import InputError
from stchaos.storage.atomic import atomic_path, open_hdf5


def write_checkpoint(path, settings: dict, state) -> Path:
    """A running spectrum's checkpoint: its settings (JSON) and the engine state (atomically)."""
    import h5py

    from stchaos import __version__

    path = Path(path)
    filled = state.done if state.phase == "average" else 0
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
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
    return path


def read_checkpoint(path):
    """``(settings, EngineState)`` from a file written by :func:`write_checkpoint`."""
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
