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

Files are written to a temporary name and moved into place, so a crash never
leaves a half-written file under the final name.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from .errors import InputError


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
    """Write a :class:`stchaos.api.SpectrumResult` to ``path`` (atomically)."""
    import h5py

    from . import __version__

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
        g = f.create_group("parameters")
        for name, value in result.parameters.items():
            g.attrs[name] = _attr(value)
        g = f.create_group("numerics")
        for name, value in result.numerics.items():
            g.attrs[name] = _attr(value)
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
