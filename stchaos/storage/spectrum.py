"""Spectrum files (``stchaos spectrum --out``): netCDF-4, readable with plain h5py and xarray.

Layout (conventions: :mod:`stchaos.storage.netcdf`)::

    /                       attrs: kind="lyapunov_spectrum", system, status, created, summary_json
                                   (the --json output), parameter_<name> and numerics_<name> (one per
                                   entry), convergence_json and warnings_json (when the result has them),
                                   provenance (provenance_json, stchaos_version, git_commit, command)
    /parameters             attrs: one per model parameter
    /numerics               attrs: scheme, dt, qr_every, t_transient, ... (None entries left out)
    /exponent               (k,)              coordinate: 1..k
    /interval               (n_intervals,)    coordinate: 1..n, the QR intervals averaged
    /component              (dim,)            coordinate: 0..dim-1, the state vector's entries
    /exponents              (exponent,)       attrs: units, long_name
    /stderr                 (exponent,)       attrs: units, long_name, method
    /local_exponents        (interval, exponent)  attrs: units, long_name, interval_time
    /final_state            (component,)      attrs: units, long_name

``xarray.open_dataset(path, engine="h5netcdf")`` shows the three
coordinates and the four data variables. A running spectrum's checkpoint
uses the same file (:mod:`stchaos.storage.checkpoint`); a sweep's point
groups and an ensemble's members hold this layout below their group
(:func:`write_spectrum_group`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stchaos.results import SpectrumResult
from stchaos.storage.atomic import atomic_path, check_writable, now
from stchaos.storage.netcdf import (dimension, dumps, index_dimension, set_attrs, variable, write_provenance,
                                    write_settings)

KIND = "lyapunov_spectrum"


def exponent_units(is_map: bool) -> str:
    """The units of exponents: per iteration of a map, per time unit of a flow."""
    return "1/iteration" if is_map else "1/time"


def write_spectrum_group(g, result: SpectrumResult) -> None:
    """The spectrum layout (module docstring) in the h5py group ``g`` (a file's root or a point's group)."""
    lyap = result.lyapunov
    units = exponent_units(result.is_map)
    set_attrs(g, {"kind": KIND, "system": result.system, "status": result.status, "created": now(),
                  "summary_json": dumps(result.to_dict())})
    for name in ("convergence", "warnings"):  # diagnostics of newer results, kept apart for readers
        value = getattr(result, name, None)
        if value is not None:
            g.attrs[f"{name}_json"] = dumps(value.to_dict() if hasattr(value, "to_dict") else value)
    write_settings(g, result.parameters, result.numerics)
    k = lyap.exponents.shape[0]
    exponent = index_dimension(g, "exponent", k, "index of the Lyapunov exponent, largest first")
    interval = index_dimension(g, "interval", lyap.local_exponents.shape[0],
                               f"QR interval of the averaging, in time order (each {lyap.interval_time:g} long)")
    component = dimension(g, "component", np.arange(lyap.state.shape[0], dtype=np.int64), "1",
                          "index of the state vector's component (fields one after another)")
    variable(g, "exponents", lyap.exponents, (exponent,), units, "Lyapunov exponents")
    d = variable(g, "stderr", lyap.stderr, (exponent,), units, "standard error of the Lyapunov exponents")
    d.attrs["method"] = lyap.error_method
    d = variable(g, "local_exponents", lyap.local_exponents, (interval, exponent), units,
                 "exponents of each QR interval (log |R_ii| / interval_time)", compression="gzip")
    d.attrs["interval_time"] = lyap.interval_time
    variable(g, "final_state", lyap.state, (component,), "1", "state at the end of the run")


def write_spectrum(path, result: SpectrumResult) -> Path:
    """Write a :class:`~stchaos.results.SpectrumResult` to ``path`` (atomically).

    An existing file at ``path`` is replaced only if it is a spectrum file
    (for example this run's checkpoint); anything else is refused.
    """
    import h5py

    path = Path(path)
    check_writable(path, KIND)
    with atomic_path(path) as tmp, h5py.File(tmp, "w", track_order=True) as f:
        write_spectrum_group(f, result)
        write_provenance(f)
    return path
