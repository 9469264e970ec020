"""Spectrum files (``stchaos spectrum --out``), readable with plain h5py.

Layout::

    /                       attrs: kind="lyapunov_spectrum", system, status,
                                   stchaos_version, created, summary_json
    /parameters             attrs: one per model parameter
    /numerics               attrs: scheme, dt, qr_every, t_transient, ...
    /exponents              (k,)   attrs: units
    /stderr                 (k,)   attrs: method
    /local_exponents        (n_intervals, k)  attrs: interval_time, units
    /final_state            (dim,)

A running spectrum's checkpoint uses the same file (:mod:`stchaos.storage.checkpoint`).
"""

from __future__ import annotations

import json
from pathlib import Path

from stchaos.results import SpectrumResult
from stchaos.storage.atomic import atomic_path, check_writable, now, write_settings


def write_spectrum(path, result: SpectrumResult) -> Path:
    """Write a :class:`~stchaos.results.SpectrumResult` to ``path`` (atomically)."""
    import h5py

    from stchaos import __version__

    path = Path(path)
    check_writable(path)
    lyap = result.lyapunov
    units = "1/iteration" if result.is_map else "1/time"
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["kind"] = "lyapunov_spectrum"
        f.attrs["system"] = result.system
        f.attrs["status"] = result.status
        f.attrs["stchaos_version"] = __version__
        f.attrs["created"] = now()
        f.attrs["summary_json"] = json.dumps(result.to_dict())
        write_settings(f, result.parameters, result.numerics)
        f.create_dataset("exponents", data=lyap.exponents).attrs["units"] = units
        f.create_dataset("stderr", data=lyap.stderr).attrs["method"] = lyap.error_method
        d = f.create_dataset("local_exponents", data=lyap.local_exponents, compression="gzip")
        d.attrs["interval_time"] = lyap.interval_time
        d.attrs["units"] = units
        f.create_dataset("final_state", data=lyap.state)
    return path
