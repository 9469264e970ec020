"""The paper's figure of spatiotemporal chaos, by one call.

One simulation of a scene; after its transient, the same trajectory gives
(i) data-based subsystem spectra of the saved field (as the paper did with
its data), (ii) subsystem spectra from the tangent dynamics truncated to the
same windows, and (iii) the tangent-space spectrum of the whole system. The
tangent runs start from the simulation's frame at the end of the transient,
so they follow the very trajectory the data came from.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from stchaos import provenance
from stchaos.errors import InputError


def reproduce(scene: str, out_dir, params=None, *, t_total: float = 600.0, t_skip: float = 200.0,
              sizes=(1, 2, 4, 8, 16), placements: int = 2, field: str = "rho", window_time: float = 100.0,
              spectrum_exponents: int = 16, spectrum_time: float = 300.0, progress=None,
              figures: dict | None = None) -> dict:
    """Simulate ``scene`` and write the kymograph, both kinds of subsystem spectra and the spectrum.

    Files in ``out_dir``: ``simulation.h5``, ``spectrum.h5``, ``summary.json`` and, with
    ``figures``, ``kymograph.png``, ``subsystems_data.png``, ``subsystems_tangent.png``,
    ``subsystems_tangent_rescaled.png``, ``spectrum.png``. Returns the summary.

    Parameters
    ----------
    scene : str
        Scene name or .toml path.
    out_dir : path
        Created if missing.
    params : dict, optional
        Parameter and numerics overrides.
    t_total, t_skip : float
        Simulated time and the transient left out of every spectrum.
    sizes, placements :
        Subsystem windows (sites) and windows per size.
    field : str
        Field of the data-based subsystem spectra.
    window_time : float
        Averaging time of each tangent subsystem.
    spectrum_exponents, spectrum_time :
        Exponents and averaging time of the whole system's spectrum.
    progress : callable, optional
        ``progress(phase, done, total)``.
    figures : dict, optional
        The functions that draw the pictures, by name: ``"kymograph"``
        (``f(data, path, title=...)``, the simulation's fields),
        ``"subsystems"`` (``f(d, path)``, a subsystem dict), ``"rescaled"``
        (``f(d, path)``, the tangent one) and ``"spectrum"`` (``f(spec, path)``),
        as :mod:`stchaos.plots` has them; the command line passes those (this
        module sits below the pictures and imports none). Without them no
        picture is drawn.
    """
    from analysis.subsystems import subsystem_spectra
    from analysis.validation import DataError

    from stchaos import storage
    from stchaos.run.spectrum import lyapunov_spectrum
    from stchaos.run.simulate import simulate
    from stchaos.run.subsystems_tangent import tangent_subsystems

    start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    storage.check_writable(out / "summary.json")
    if not 0 <= t_skip < t_total:
        raise InputError(f"the transient t_skip={t_skip:g} must be shorter than t_total={t_total:g}")
    say = progress or (lambda phase, done, total: None)

    def draw(name, *args, **kwargs):
        if figures is not None:
            figures[name](*args, **kwargs)

    sim = simulate(scene, params, t_total=t_total, out=out / "simulation.h5", progress=progress)
    data = storage.read_simulation(out / "simulation.h5")
    draw("kymograph", data, out / "kymograph.png", title=f"{scene}")
    times = np.asarray(sim.times)
    first = int(np.searchsorted(times, t_skip - 1e-9))
    if field not in data:
        raise InputError(f"field {field!r} is not in the simulation; fields: {', '.join(sim.field_names)}")
    start_state = np.concatenate([data[name][first] for name in sim.field_names])
    save_every = sim.numerics["save_every"]

    say("data subsystems", 0, 1)
    try:
        ds = subsystem_spectra(data[field][first:], list(sizes), placements=placements, dt=save_every)
    except DataError as err:
        raise InputError(f"data-based subsystem spectra: {err}") from None
    fit = lambda f: None if f is None else f.to_dict()  # noqa: E731
    data_sub = {
        "method": "data", "field": field, "sizes": [int(s) for s in ds.sizes],
        "spectra": [s.tolist() for s in ds.spectra],
        "n_positive": {"mean": ds.n_positive_mean.tolist(), "spread": ds.n_positive_spread.tolist(),
                       "values": ds.n_positive.tolist()},
        "max_exponent": {"mean": ds.max_exponent_mean.tolist(), "spread": ds.max_exponent_spread.tolist(),
                         "values": ds.max_exponent.tolist()},
        "fits": {"n_positive": fit(ds.fit_n_positive), "max_exponent": fit(ds.fit_max_exponent)},
        "units": "per time unit", "parameters_used": {"source": f"{scene} ({field}, data)"},
    }
    draw("subsystems", data_sub, out / "subsystems_data.png")

    numerics = dict(t_transient=0.0, t_align=min(10.0, window_time / 4), t_total=window_time)
    tan_sub = tangent_subsystems(scene, params, sizes=sizes, placements=placements, initial_state=start_state,
                                 progress=progress, **numerics)
    draw("subsystems", tan_sub, out / "subsystems_tangent.png")
    draw("rescaled", tan_sub, out / "subsystems_tangent_rescaled.png")

    spec = lyapunov_spectrum(scene, params, exponents=spectrum_exponents, initial_state=start_state,
                             t_transient=0.0, t_align=min(20.0, spectrum_time / 4), t_total=spectrum_time,
                             progress=progress)
    storage.write_spectrum(out / "spectrum.h5", spec)
    draw("spectrum", spec, out / "spectrum.png")

    summary = {
        "scene": scene, "parameters": sim.parameters, "t_total": t_total, "t_skip": t_skip,
        "simulation": {"file": "simulation.h5", "frames": len(sim.times), "save_every": save_every},
        "subsystems_data": data_sub, "subsystems_tangent": tan_sub, "spectrum": spec.to_dict(),
        "files": sorted(p.name for p in out.iterdir()) + ["summary.json"],
        "wall_s": time.perf_counter() - start,
        "provenance": provenance.record(),
    }
    (out / "summary.json").write_text(json.dumps(_finite(summary)))
    return summary


def _finite(obj):
    """JSON has no NaN: replace non-finite floats by None."""
    if isinstance(obj, float):
        return obj if np.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj
