"""Parameter sweeps on dask.distributed: every point of a grid is one task, the results go into one HDF5 file.

A sweep varies one or more parameters (or numerics entries such as ``dt`` or
``seed``) over a cartesian grid; each point runs
:func:`stchaos.run.spectrum.lyapunov_spectrum` (``measure="spectrum"``),
:func:`stchaos.run.simulate.simulate` (``measure="simulate"``) or
:func:`stchaos.elastomer.phase_diagram.measure_phase` (``measure="phase"``: the
classified long-time state, its window stored in the simulation layout with
the class as the attributes ``phase`` and ``phase_json``) on a worker of a
dask.distributed cluster: an embedded :class:`distributed.LocalCluster` on
this machine's cores (worker processes with one thread each, BLAS and numba
pinned to one thread), or an existing cluster given by its scheduler address.

Only the client writes the file, one point at a time as points finish, each
time atomically (copy, add the group, rename: see
:func:`stchaos.storage.write_sweep_points`), so the file stays readable whatever
happens to the sweep, and a rerun of the same sweep skips the points already
in it: a stored point is reused only when its stored values (``point_json``)
equal the grid point's exactly (:func:`stchaos.run.grid.point_key`), so a
rerun over another grid computes its new points beside the old ones, which
stay in the file. A point that fails (a blow-up, or any exception in the worker) is
recorded with ``status = "failed: <message>"`` and does not stop the others.

Everything is validated (syntax, parameter names, every point's values and
numerics) before a cluster is started. dask is imported only here, and only
when a cluster is needed.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass, field

from stchaos import provenance, storage
from stchaos.errors import InputError
from stchaos.models.targets import pin_target
from stchaos.run.cluster import PointOutcome, check_cluster, default_workers, run_points
from stchaos.run.grid import build_points, point_key
from stchaos.run.measures import Measure, get_measure


# --- the sweep ----------------------------------------------------------------------------------------------

@dataclass
class PointRecord:
    """One point of a finished (or resumed) sweep, as stored in its group."""

    group: str
    values: dict
    status: str
    wall_s: float
    computed: bool              # computed by this call (False: found finished in the file)
    max_exponent: float | None = None

    def to_dict(self, with_exponent: bool) -> dict:
        d = {"group": self.group, "values": self.values, "status": self.status,
             "wall_s": None if not math.isfinite(self.wall_s) else self.wall_s, "computed": self.computed}
        if with_exponent:
            d["max_exponent"] = self.max_exponent
        return d


@dataclass
class SweepResult:
    """Every point of a sweep (grid order) with its status, and the counts of this call.

    The results themselves are in the file ``out`` (read them with h5py, or
    :func:`stchaos.storage.read_sweep` for the statuses and leading exponents).
    """

    target: str
    measure: str
    out: str
    vary: dict
    points: list = field(default_factory=list)
    computed: int = 0
    skipped: int = 0
    workers: int | None = None
    scheduler: str | None = None
    wall_s: float = 0.0
    leading_exponent: bool = False  # the points' records carry their leading exponent (spectra)

    @property
    def n_failed(self) -> int:
        return sum(p.status != "complete" for p in self.points)

    def to_dict(self) -> dict:
        """The JSON summary of ``stchaos sweep --json``."""
        return {
            "target": self.target, "measure": self.measure, "out": self.out,
            "vary": self.vary, "n_points": len(self.points), "computed": self.computed,
            "skipped": self.skipped, "n_failed": self.n_failed,
            "scheduler": self.scheduler if self.scheduler is not None else ("local" if self.computed else None),
            "workers": self.workers, "wall_s": self.wall_s,
            "points": [p.to_dict(self.leading_exponent) for p in self.points],
        }


def _settings_difference(old: dict, new: dict) -> str:
    for key in ("target", "measure", "vary", "params", "numerics"):
        if old.get(key) != new.get(key):
            return f"{key} {old.get(key)!r} there, {new.get(key)!r} now"
    return "different settings"


@provenance.records_call
@storage.locks_output("out")
def sweep(target, vary: dict, params: dict | None = None, measure: Measure | str = "spectrum", scheduler=None,
          workers: int | None = None, *, out, progress=None, on_point=None, on_plan=None,
          retry_failed: bool = False, **numerics) -> SweepResult:
    """Compute ``measure`` at every point of the grid ``vary`` on a dask cluster; results into one HDF5 file.

    Parameters
    ----------
    target : str
        Scene or system name, or scene TOML path.
    vary : dict
        name -> list of values (the CLI's ``--vary NAME=START:STOP:STEP`` or
        ``NAME=V1,V2,...``, :mod:`stchaos.cli.parsing`); the grid is their
        cartesian product, the first name varying slowest.
    params : dict, optional
        Fixed overrides for every point (``--set``).
    measure : Measure or str
        What each point computes: ``"spectrum"``, ``"simulate"`` (the built-in
        measures of :mod:`stchaos.run.measures`) or a :class:`Measure`.
    scheduler : str, optional
        Address of an existing dask scheduler; default: an embedded
        LocalCluster on this machine's cores.
    workers : int, optional
        Worker processes of the embedded cluster (default: the cores, at most
        one per point to compute).
    out : path
        The sweep file (layout in :mod:`stchaos.storage`). If it exists it must
        hold a sweep with the same target, measure, varied names, fixed
        parameters and numerics; its finished points whose stored values equal
        a grid point's exactly (:func:`stchaos.run.grid.point_key`) are
        skipped, the other grid points computed and added, the points of other
        grids kept. The file records the grid of the call that last added
        points (``grid_json``).
    progress : callable, optional
        ``progress("points", done, total)`` over the points computed now.
    on_point : callable, optional
        ``on_point(record)`` with a :class:`PointRecord` right after each
        point is stored; an exception raised there stops the sweep (the
        points stored so far stay in the file).
    on_plan : callable, optional
        ``on_plan(computing, skipped)`` once, before any cluster starts: the
        number of points to compute and of those found finished in ``out``.
    retry_failed : bool
        Compute again the points stored as failed (default: skip them too).
    **numerics
        Options of the measure (its ``options``): exponents, dt,
        t_transient, t_align, t_total, qr_every, seed, tol, scheme for
        spectra; t_total, save_every, dt, scheme, seed for simulations.

    Returns
    -------
    SweepResult
        Failed points are in it with their status; the call does not raise
        for them.

    Raises
    ------
    InputError
        Anything wrong in what was asked, found before any cluster starts;
        an unreachable scheduler; an ``out`` holding another sweep, or (a
        file of an older stchaos, whose group names kept 12 digits) a group
        of a grid point's name that holds other values.
    """
    start = time.perf_counter()
    measure = get_measure(measure)
    check_cluster(scheduler, workers)
    vary = {str(k): list(v) for k, v in dict(vary).items()}
    tasks = build_points(target, vary, params, measure, numerics)
    storage.check_writable(out, storage.sweep.KIND)
    numerics = {k: v for k, v in numerics.items() if v is not None}
    settings = {"target": str(pin_target(target)), "measure": measure.name, "vary": list(vary),
                "params": {k: str(v) for k, v in (params or {}).items()},
                "numerics": {k: v for k, v in numerics.items()}}
    settings = json.loads(json.dumps(settings))  # as it reads back from the file
    grid = {k: _unique([t.values[k] for t in tasks]) for k in vary}
    for name, values in grid.items():
        try:
            json.dumps(values, allow_nan=False)
        except (ValueError, TypeError):
            raise InputError(f"vary {name}={values}: every value must be a finite number, a boolean or a "
                             "string") from None
    old_settings, finished = storage.read_sweep(out)
    if old_settings is not None and old_settings != settings:
        raise InputError(f"{out} holds a sweep with other settings ({_settings_difference(old_settings, settings)}); "
                         "choose another output file or remove it")
    stored_at = {point_key(info["values"]): name for name, info in finished.items()}
    records: list = [None] * len(tasks)
    todo, todo_at = [], []
    for i, task in enumerate(tasks):
        name = stored_at.get(point_key(task.values))
        if name is None and task.group in finished:
            raise InputError(f"{out}: its group {task.group} holds {_exact(finished[task.group]['values'])}, not "
                             f"{_exact(task.values)} of this grid (an older stchaos named groups by 12 digits); "
                             "choose another output file")
        info = finished.get(name)
        if info is not None and (info["status"] == "complete" or not retry_failed):
            records[i] = PointRecord(name, task.values, info["status"], info["wall_s"], False, info["max_exponent"])
        else:  # not in the file, or failed there and retried (into its group)
            todo.append(task if name is None else dataclasses.replace(task, group=name))
            todo_at.append(i)
    if on_plan is not None:
        on_plan(len(todo), len(tasks) - len(todo))
    n_workers = None
    if todo and scheduler is None:
        n_workers = workers if workers is not None else min(len(todo), default_workers())

    def store(i, outcome: PointOutcome):
        task = todo[i]
        attrs = {"status": outcome.status, "point_json": json.dumps(task.values),
                 "wall_s": outcome.wall_s}
        attrs.update({k: v for k, v in task.values.items() if k not in storage.SWEEP_POINT_ATTRS})
        stored = outcome.result
        if measure.stored is not None:  # what of the result the file keeps, and extra attributes
            extra, stored = measure.stored(stored)
            attrs.update(extra)
        storage.write_sweep_points(out, settings, [(task.group, attrs, stored)], measure.layout, grid=grid)
        lead = None
        res = outcome.result
        if measure.leading_exponent and res is not None and getattr(res, "exponents", None) is not None \
                and len(res.exponents):
            lead = float(res.exponents[0])
        record = PointRecord(task.group, task.values, outcome.status, outcome.wall_s, True, lead)
        records[todo_at[i]] = record
        if on_point is not None:
            on_point(record)

    run_points(target, todo, measure=measure, scheduler=scheduler, workers=n_workers, progress=progress,
               on_outcome=store, keep_results=False)
    return SweepResult(
        target=str(target), measure=measure.name, out=str(out),
        vary=grid, points=records, computed=len(todo), skipped=len(tasks) - len(todo),
        workers=n_workers, scheduler=scheduler, wall_s=time.perf_counter() - start,
        leading_exponent=measure.leading_exponent,
    )


def _exact(values: dict) -> str:
    """``rho=30.0000000000001``: a point's values in full (as stored), for a message."""
    return ",".join(f"{k}={v!r}" for k, v in values.items())


def _unique(values: list) -> list:
    seen, out = set(), []
    for v in values:
        key = (type(v).__name__, v)
        if key not in seen:
            seen.add(key)
            out.append(v)
    return out
