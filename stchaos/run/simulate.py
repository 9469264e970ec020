"""Simulation of a scene: fields saved at regular times into an HDF5 file as the run goes.

The file (layout in :mod:`stchaos.storage.files`) is rewritten atomically at most every
``checkpoint_every`` seconds of wall time and at the end, so a killed run
leaves a readable file holding what was computed up to its last checkpoint.
A run whose fields stop being finite stops with an
:class:`~stchaos.errors.IntegrationError` naming the time, the field and a
step size that would work; the file keeps every frame before.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from solvers.schemes import IntegrationError, make_stepper

from stchaos.errors import InputError

#: |value| beyond which a field counts as blown up even if still finite
BLOWUP = 1e12


@dataclass
class Simulation:
    """Saved frames of a run (what the HDF5 file holds)."""

    system: str
    scene: str | None
    parameters: dict
    numerics: dict
    x: np.ndarray
    field_names: tuple
    times: list = field(default_factory=list)
    frames: list = field(default_factory=list)  # each (n_fields, n)
    status: str = "running"
    wall_s: float = 0.0
    settings: dict = field(default_factory=dict)  # how to rebuild the run (for --resume)
    #: per field of a grid system: {"resolved_from": first time its grid resolved it (None: not yet),
    #: "lost_at": first time after that it was not, "worst": largest grid tail fraction after
    #: resolved_from, "t_worst", "last": that of the last frame}
    resolution: dict = field(default_factory=dict)

    def lost_resolution(self) -> dict:
        """Fields that were resolved and later were not (tail fraction above UNDER_RESOLVED): name -> record."""
        from analysis.resolution import UNDER_RESOLVED

        return {name: r for name, r in self.resolution.items()
                if r["resolved_from"] is not None and r["worst"] > UNDER_RESOLVED}

    def never_resolved(self) -> dict:
        """Fields no saved frame resolved (still the initial noise after a short run, or a grid too coarse
        from the start): name -> record."""
        return {name: r for name, r in self.resolution.items() if r["resolved_from"] is None}

    def fields(self) -> dict:
        """name -> array (n_saved, n)."""
        data = np.array(self.frames).reshape(len(self.frames), len(self.field_names), -1)
        return {name: data[:, i, :] for i, name in enumerate(self.field_names)}


def _field_names(system) -> tuple:
    return ("eps", "rho") if system.name == "elastomer" else ("u",) if system.kernels.n_fields == 1 else tuple(
        f"field{i}" for i in range(system.kernels.n_fields))


def state_resolution(system, state) -> dict:
    """Field name -> share of its variance in the upper half of the grid's wavenumbers
    (:func:`analysis.resolution.grid_tail_fraction`); empty for a system without grid fields."""
    from analysis.resolution import grid_tail_fraction

    if not system.spec.grid_fields:
        return {}
    bc = system.values.get("bc", "periodic")
    fields = np.asarray(state, dtype=float).reshape(system.kernels.n_fields, -1)
    return {name: grid_tail_fraction(values, bc) for name, values in zip(_field_names(system), fields)}


def _track_resolution(sim, system, frame, t) -> None:
    """Update ``sim.resolution`` with one saved frame (grid systems only; see analysis.resolution).

    The initial noise is not resolved by any grid; a field counts from the first frame its grid
    resolves, and what matters is whether it stays resolved.
    """
    from analysis.resolution import UNDER_RESOLVED

    for name, tail in state_resolution(system, frame).items():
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


def _grid(system) -> np.ndarray:
    n = system.dim // system.kernels.n_fields
    length = system.values.get("length", n)
    return (np.arange(n) + 0.5) * length / n


def stable_step_estimate(system, y, scheme: str) -> float:
    """A step size the explicit scheme could take at state ``y`` (from its fastest local rates).

    For ``rk4`` the bound is 2.5 over the largest of: the local unbinding rate
    ``k exp(alpha eps)``, the diffusive rate ``4 D / dx^2`` and the elastic
    rate; for the implicit-explicit scheme a quarter of the current step is
    suggested instead.
    """
    v = system.values
    n = system.dim // system.kernels.n_fields
    dx = v.get("length", n) / n
    rates = [1.0]
    if system.name == "elastomer":
        eps = y[:n][np.isfinite(y[:n])]
        if v["turnover"] and eps.size:
            rates.append(v["k"] * math.exp(min(700.0, v["alpha"] * float(eps.max() if v["alpha"] > 0 else eps.min())))
                         if v["strain_unbinding"] else v["k"])
        if v["diffusion"]:
            rates.append(4.0 * v["D"] / dx**2)
        if not v["viscosity"]:
            rates.append(4.0 * abs(v["B"]) / dx**2)
    return 2.5 / max(rates)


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
        The fields stopped being finite (``err.simulation`` holds the frames
        before, also written to ``out``).
    """
    import stchaos.storage.files as io
    from stchaos.run.spectrum import check_initial_state, resolve_numerics, resolve_target

    start = time.perf_counter()
    system, scene_num, scene_name = resolve_target(target, params)
    num = resolve_numerics(system, scheme=scheme, dt=dt, t_total=t_total, scene=scene_num, spectrum=False)
    save_every = scene_num.get("save_every", 1.0) if save_every is None else float(save_every)
    seed = scene_num.get("seed", 0) if seed is None else int(seed)
    if not (math.isfinite(save_every) and save_every > 0):
        raise InputError(f"save-every must be a positive time, got {save_every:g}")
    steps_per_save = max(1, int(round(save_every / num["dt"])))
    save_every = steps_per_save * num["dt"]
    n_saves = int(num["t_total"] / save_every + 1e-9)
    if n_saves < 1:
        raise InputError(f"t-total {num['t_total']:g} is shorter than one save interval {save_every:g}")
    numerics = dict(scheme=num["scheme"], dt=num["dt"], t_total=num["t_total"], save_every=save_every, seed=seed)
    if out is not None:
        io.check_writable(out)
    stepper = make_stepper(num["scheme"], system.kernels, num["dt"])
    rng = np.random.default_rng(seed)
    y = system.initial_state(rng) if initial_state is None else check_initial_state(system, initial_state)
    sim = Simulation(system=system.name, scene=scene_name, parameters=dict(system.values), numerics=numerics,
                     x=_grid(system), field_names=_field_names(system))
    if isinstance(target, str):
        sim.settings = {"target": target, "params": {k: str(v) for k, v in (params or {}).items()},
                        "t_total": num["t_total"], "save_every": save_every, "dt": num["dt"],
                        "scheme": num["scheme"], "seed": seed,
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
            err = _failure(system, stepper, previous, i * save_every, num, sim)
            sim.status = f"failed: {err}"
            sim.wall_s = time.perf_counter() - start
            if out is not None:
                io.write_simulation(out, sim)
                err = IntegrationError(f"{err}; the {len(sim.times)} frames before are in {out}", err.time, err.completed)
            err.simulation = sim
            raise err
        sim.times.append((i + 1) * save_every)
        sim.frames.append(y.reshape(nf, -1).copy())
        _track_resolution(sim, system, sim.frames[-1], sim.times[-1])
        if progress:
            progress("simulate", (i + 1) * save_every, n_saves * save_every)
        if out is not None and time.perf_counter() - last_write > checkpoint_every:
            sim.wall_s = time.perf_counter() - start
            io.write_simulation(out, sim)
            last_write = time.perf_counter()
    sim.status = "complete"
    sim.wall_s = time.perf_counter() - start
    if out is not None:
        io.write_simulation(out, sim)
    return sim


def _failure(system, stepper, y_start, t_start, num, sim) -> IntegrationError:
    """Replay the failed save interval step by step to find when and where it broke."""
    y = y_start.copy()
    nf = system.kernels.n_fields
    n = system.dim // nf
    step = 0
    last_ok = y.copy()
    while True:
        ok = stepper.advance(y, 1) == 1 and np.max(np.abs(y)) <= BLOWUP
        if not ok or step > 10**7:
            break
        last_ok = y.copy()
        step += 1
    t_fail = t_start + step * num["dt"]
    bad = [name for f, name in enumerate(sim.field_names)
           if not np.all(np.isfinite(y[f * n:(f + 1) * n])) or np.max(np.abs(y[f * n:(f + 1) * n])) > BLOWUP]
    suggestion = stable_step_estimate(system, last_ok, num["scheme"])
    if num["scheme"] == "imex":
        suggestion = min(suggestion, num["dt"] / 4)
    field_text = " and ".join(bad) if bad else "the state"
    msg = (f"{field_text} stopped being finite at t={t_fail:.6g} with scheme {num['scheme']} and dt={num['dt']:g}; "
           f"a step of about {suggestion:.2g} would work (--dt {suggestion:.2g})"
           + (", or use the scheme imex" if num["scheme"] != "imex" and "imex" in system.spec.schemes else ""))
    return IntegrationError(msg, t_fail, len(sim.times))


def resume_simulation(path, progress=None, checkpoint_every: float = 10.0) -> Simulation:
    """Continue the simulation whose file is ``path`` from its last frame; the frames equal the uninterrupted run's."""
    import stchaos.storage.files as io

    data = io.read_simulation(path)
    settings = data["attrs"].get("settings_json")
    if settings is None:
        raise InputError(f"{path} does not record how it was run; it cannot be resumed")
    settings = __import__("json").loads(settings)
    init = settings.pop("initial_state", None)
    names = [k for k in ("eps", "rho", "u") if k in data]
    frames = np.stack([data[k] for k in names], axis=1)  # (n_saved, n_fields, n)
    return simulate(settings.pop("target"), settings.pop("params"), out=path, progress=progress,
                    checkpoint_every=checkpoint_every, resume_frames=(data["t"].tolist(), list(frames)),
                    initial_state=None if init is None else np.asarray(init), **settings)
