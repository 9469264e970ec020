"""Simulation of a scene: fields saved at regular times into an HDF5 file as the run goes.

The file (layout in :mod:`stchaos.storage`) is rewritten atomically at most every
``checkpoint_every`` seconds of wall time and at the end, so a killed run
leaves a readable file holding what was computed up to its last checkpoint.
A run whose fields stop being finite stops with an
:class:`~stchaos.errors.IntegrationError` naming the time, the field and a
step size that would work; the file keeps every frame before.
"""

from __future__ import annotations

import json
import time

import numpy as np

from analysis.resolution import UNDER_RESOLVED
from solvers.schemes import IntegrationError, make_stepper

from stchaos import storage
from stchaos.errors import InputError
from stchaos.models.targets import check_initial_state, resolve_target
from stchaos.results import Simulation
from stchaos.run.settings import SimulationSettings

#: |value| beyond which a field counts as blown up even if still finite
BLOWUP = 1e12


def _track_resolution(sim, system, frame, t) -> None:
    """Update ``sim.resolution`` with one saved frame (grid systems only; see analysis.resolution).

    The initial noise is not resolved by any grid; a field counts from the first frame its grid
    resolves, and what matters is whether it stays resolved.
    """
    for name, tail in system.resolution(frame).items():
        r = sim.resolution.setdefault(name, {"resolved_from": None, "lost_at": None, "worst": 0.0, "t_worst": None,
                                             "last": tail})
        r["last"] = tail
        if r["resolved_from"] is None:
            if tail <= UNDER_RESOLVED:
                r["resolved_from"] = t
            continue
        if tail > UNDER_RESOLVED and r["lost_at"] is None:
            r["lost_at"] = t
        if tail > r["worst"]:
            r["worst"], r["t_worst"] = tail, t


def simulate(target, params=None, *, t_total=None, save_every=None, dt=None, scheme=None, seed=None,
             out=None, checkpoint_every: float = 10.0, progress=None, initial_state=None,
             resume_frames=None) -> Simulation:
    """Run a scene (or system) and save its fields every ``save_every``.

    Parameters
    ----------
    target : str, Scene or System
        Scene name or TOML path (or a system name).
    params : dict, optional
        Overrides of parameters or numerics entries.
    t_total, save_every, dt, scheme, seed :
        Override the scene's numerics.
    out : path, optional
        HDF5 file, written atomically every ``checkpoint_every`` seconds and at the end.
    progress : callable, optional
        ``progress("simulate", t, t_total)``.
    initial_state : ndarray, optional
        Start here instead of the seeded noise (times then count from 0).
    resume_frames : (times, frames), optional
        Frames of an interrupted run with the same settings: continue after
        the last one (used by :func:`resume_simulation`).

    Returns
    -------
    Simulation

    Raises
    ------
    InputError
        Bad scene, parameter or numerics.
    IntegrationError
        The fields stopped being finite (``err.partial``, a :class:`~stchaos.results.Simulation`,
        holds the frames before, also written to ``out``).
    """
    start = time.perf_counter()
    resolved = resolve_target(target, params)
    system, scene_name = resolved.system, resolved.scene
    settings = SimulationSettings.resolve(system, resolved.numerics, scheme=scheme, dt=dt, t_total=t_total,
                                          save_every=save_every, seed=seed)
    steps_per_save, save_every, n_saves = settings.steps_per_save, settings.save_every, settings.n_saves
    if out is not None:
        storage.check_writable(out)
    stepper = make_stepper(settings.scheme, system.kernels, settings.dt)
    rng = np.random.default_rng(settings.seed)
    y = system.initial_state(rng) if initial_state is None else check_initial_state(system, initial_state)
    sim = Simulation(system=system.name, scene=scene_name, parameters=dict(system.values),
                     numerics=settings.to_dict(), x=system.cell_centres(), field_names=system.field_names)
    if isinstance(target, str):
        sim.settings = {"target": target, "params": {k: str(v) for k, v in (params or {}).items()},
                        "t_total": settings.t_total, "save_every": save_every, "dt": settings.dt,
                        "scheme": settings.scheme, "seed": settings.seed,
                        "initial_state": None if initial_state is None else np.asarray(initial_state).tolist()}
    nf = system.kernels.n_fields
    first = 0
    if resume_frames is None:
        sim.times.append(0.0)
        sim.frames.append(y.reshape(nf, -1).copy())
    else:
        sim.times, sim.frames = list(resume_frames[0]), [np.asarray(f) for f in resume_frames[1]]
        first = len(sim.times) - 1
        y = np.array(sim.frames[-1], dtype=np.float64).ravel()  # a copy: the frame itself stays
    for t_saved, frame in zip(sim.times, sim.frames):
        _track_resolution(sim, system, frame, t_saved)
    last_write = time.perf_counter()
    for i in range(first, n_saves):
        previous = y.copy()
        completed = stepper.advance(y, steps_per_save)
        if completed < steps_per_save or np.max(np.abs(y)) > BLOWUP:
            sim.status = "failed"
            err = _failure(system, stepper, previous, i * save_every, settings, sim)
            sim.status = f"failed: {err}"
            sim.wall_s = time.perf_counter() - start
            message = str(err)
            if out is not None:
                storage.write_simulation(out, sim)
                message += f"; the {len(sim.times)} frames before are in {out}"
            raise IntegrationError(message, err.time, err.completed, partial=sim)
        sim.times.append((i + 1) * save_every)
        sim.frames.append(y.reshape(nf, -1).copy())
        _track_resolution(sim, system, sim.frames[-1], sim.times[-1])
        if progress:
            progress("simulate", (i + 1) * save_every, n_saves * save_every)
        if out is not None and time.perf_counter() - last_write > checkpoint_every:
            sim.wall_s = time.perf_counter() - start
            storage.write_simulation(out, sim)
            last_write = time.perf_counter()
    sim.status = "complete"
    sim.wall_s = time.perf_counter() - start
    if out is not None:
        storage.write_simulation(out, sim)
    return sim


def _failure(system, stepper, y_start, t_start, settings: SimulationSettings, sim) -> IntegrationError:
    """Replay the failed save interval step by step to find when and where it broke."""
    y = y_start.copy()
    step = 0
    last_ok = y.copy()
    while True:
        ok = stepper.advance(y, 1) == 1 and np.max(np.abs(y)) <= BLOWUP
        if not ok or step > 10**7:
            break
        last_ok = y.copy()
        step += 1
    t_fail = t_start + step * settings.dt
    bad = [name for name, values in system.fields(y).items()
           if not np.all(np.isfinite(values)) or np.max(np.abs(values)) > BLOWUP]
    estimate = system.stable_step(last_ok)
    if estimate is None or settings.scheme == "imex":  # implicit stiff parts: the explicit bound does not apply
        suggestion = settings.dt / 4 if estimate is None else min(estimate, settings.dt / 4)
    else:
        suggestion = estimate
    field_text = " and ".join(bad) if bad else "the state"
    msg = (f"{field_text} stopped being finite at t={t_fail:.6g} with scheme {settings.scheme} and dt={settings.dt:g}; "
           f"a step of about {suggestion:.2g} would work (dt={suggestion:.2g})"
           + (", or use the scheme imex" if settings.scheme != "imex" and "imex" in system.schemes else ""))
    return IntegrationError(msg, t_fail, len(sim.times))


def resume_simulation(path, progress=None, checkpoint_every: float = 10.0) -> Simulation:
    """Continue the simulation whose file is ``path`` from its last frame; the frames equal the uninterrupted run's."""
    data = storage.read_simulation(path)
    settings = data["attrs"].get("settings_json")
    if settings is None:
        raise InputError(f"{path} does not record how it was run; it cannot be resumed")
    settings = json.loads(settings)
    init = settings.pop("initial_state", None)
    names = storage.field_names(data)
    frames = np.stack([data[k] for k in names], axis=1)  # (n_saved, n_fields, n)
    return simulate(settings.pop("target"), settings.pop("params"), out=path, progress=progress,
                    checkpoint_every=checkpoint_every, resume_frames=(data["t"].tolist(), list(frames)),
                    initial_state=None if init is None else np.asarray(init), **settings)
