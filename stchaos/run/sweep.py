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
:func:`stchaos.storage.files.write_sweep_points`), so the file stays readable whatever
happens to the sweep, and a rerun of the same sweep skips the points already
in it. A point that fails (a blow-up, or any exception in the worker) is
recorded with ``status = "failed: <message>"`` and does not stop the others.

Everything is validated (syntax, parameter names, every point's values and
numerics) before a cluster is started. dask is imported only here, and only
when a cluster is needed.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from decimal import Decimal, InvalidOperation

from stchaos.errors import InputError

#: what a point can compute ("phase": the classified long-time state, :mod:`stchaos.elastomer.phase_diagram`)
MEASURES = ("spectrum", "simulate", "phase")

#: numerics options each measure takes (besides the model parameters)
NUMERICS_OF = {
    "spectrum": ("exponents", "dt", "t_transient", "t_align", "t_total", "qr_every", "seed", "tol", "scheme"),
    "simulate": ("t_total", "save_every", "dt", "scheme", "seed"),
    "phase": ("t_total", "t_window", "save_every", "dt", "scheme", "seed", "exponents", "t_align", "t_spectrum"),
}
_INT_NUMERICS = ("exponents", "qr_every", "seed")
_STR_NUMERICS = ("scheme",)

#: at most this many points in one grid (a guard against a mistyped STEP)
MAX_POINTS = 100_000

#: environment of the embedded cluster's worker processes: one thread for numba and BLAS (on 2 cores, two BLAS
#: threads per worker beside a second worker slow LAPACK down 6 to 60 times; see DESIGN.md)
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "MKL_NUM_THREADS": "1"}

#: seconds to wait for an existing scheduler to answer
CONNECT_TIMEOUT = 10.0


# --- the grid -----------------------------------------------------------------------------------------------

def parse_vary(text: str) -> tuple[str, list]:
    """Parse ``NAME=START:STOP:STEP`` or ``NAME=V1,V2,...`` into ``(name, values)``.

    A range includes STOP when STOP lies on the grid (the arithmetic is done
    in decimal on the numbers as typed, so ``0:1:0.1`` gives 11 values ending
    at exactly 1.0 and its fourth value is 0.3). A list keeps its order;
    its values are floats when all are numbers, else strings (``true,false``,
    scheme names), converted by the parameter itself later.

    Raises
    ------
    InputError
        Bad syntax, a non-finite number, STEP <= 0, an empty grid (STOP below
        START), a repeated value, or more than :data:`MAX_POINTS` values.
    """
    name, sep, spec = str(text).partition("=")
    name, spec = name.strip(), spec.strip()
    if not sep or not name or not spec:
        raise InputError(f"--vary takes NAME=START:STOP:STEP or NAME=V1,V2,..., got {text!r}")
    if ":" in spec:
        parts = [p.strip() for p in spec.split(":")]
        if len(parts) != 3:
            raise InputError(f"--vary {name}: a range is START:STOP:STEP (three numbers), got {spec!r}")
        try:
            start, stop, step = (Decimal(p) for p in parts)
        except InvalidOperation:
            raise InputError(f"--vary {name}: START:STOP:STEP must be numbers, got {spec!r}") from None
        if not all(v.is_finite() for v in (start, stop, step)):
            raise InputError(f"--vary {name}: START, STOP and STEP must be finite, got {spec!r}")
        if step <= 0:
            raise InputError(f"--vary {name}: STEP must be positive, got {parts[2]}")
        if stop < start:
            raise InputError(f"--vary {name}: empty grid, STOP {parts[1]} is below START {parts[0]}")
        count = int((stop - start) / step + Decimal("1e-9")) + 1
        if count > MAX_POINTS:
            raise InputError(f"--vary {name}: {count} values is too many (at most {MAX_POINTS}); use a larger STEP")
        return name, [float(start + i * step) for i in range(count)]
    items = [v.strip() for v in spec.split(",")]
    if any(not v for v in items):
        raise InputError(f"--vary {name}: empty value in the list {spec!r}")
    try:
        values = [float(v) for v in items]
    except ValueError:
        values = items
    else:
        if not all(math.isfinite(v) for v in values):
            raise InputError(f"--vary {name}: values must be finite, got {spec!r}")
    if len(set(values)) != len(values):
        raise InputError(f"--vary {name}: a value is repeated in {spec!r}")
    return name, values


def parse_varies(texts) -> dict:
    """``--vary`` options (each ``NAME=...``, :func:`parse_vary`) -> ``{name: values}`` in the given order.

    Raises
    ------
    InputError
        A name given twice (all its values belong in one ``--vary``), or a bad option.
    """
    vary = {}
    for text in texts:
        name, values = parse_vary(text)
        if name in vary:
            raise InputError(f"--vary {name} is given twice; give all its values in one --vary")
        vary[name] = values
    return vary


def format_value(value) -> str:
    """A parameter value as it appears in a group name (``28``, ``0.3``, ``true``, ``rk4``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.12g}"
    return str(value)


def point_name(values: dict) -> str:
    """The HDF5 group name of a point: ``"rho=28,sigma=10"`` (the varied names in order)."""
    return ",".join(f"{k}={format_value(v)}" for k, v in values.items())


@dataclass
class PointTask:
    """One point: its group name, its varied values, and the overrides and numerics it runs with."""

    group: str
    values: dict
    params: dict
    numerics: dict


def _canonical_numeric(name, value):
    try:
        if name in _STR_NUMERICS:
            return str(value)
        as_float = float(value)
        if name in _INT_NUMERICS:
            if not as_float.is_integer():
                raise ValueError
            return int(as_float)
        return as_float
    except (TypeError, ValueError):
        kind = "a string" if name in _STR_NUMERICS else "an integer" if name in _INT_NUMERICS else "a number"
        raise InputError(f"{name.replace('_', '-')} must be {kind}, got {value!r}") from None


def check_point(target, params: dict, numerics: dict, measure: str = "spectrum"):
    """Validate one point as the worker will run it, without computing; returns ``(system, scene numerics)``.

    Raises
    ------
    InputError
        What the measure itself would reject: bad parameters, non-positive
        times, too many exponents, a t-total shorter than 4 QR intervals or
        one save interval, a bad seed or tol.
    """
    from stchaos.run.spectrum import resolve_numerics, resolve_target

    system, scene_num, _ = resolve_target(target, params)
    if measure == "phase":  # the phase measure validates its own options
        from stchaos.elastomer.phase_diagram import check_phase_numerics

        check_phase_numerics(system, scene_num, numerics)
        return system, scene_num
    keys = ("scheme", "dt", "exponents", "t_transient", "t_align", "t_total", "qr_every")
    num = resolve_numerics(system, scene=scene_num, spectrum=measure == "spectrum",
                           **{k: numerics.get(k) for k in keys if k in NUMERICS_OF[measure]})
    if numerics.get("seed") is not None:
        _canonical_numeric("seed", numerics["seed"])
    if numerics.get("tol") is not None and not (math.isfinite(float(numerics["tol"])) and float(numerics["tol"]) > 0):
        raise InputError(f"tol must be a positive finite number, got {numerics['tol']}")
    if measure == "simulate":
        save_every = numerics.get("save_every")
        save_every = scene_num.get("save_every", 1.0) if save_every is None else float(save_every)
        if not (math.isfinite(save_every) and save_every > 0):
            raise InputError(f"save-every must be a positive time, got {save_every:g}")
        save_every = max(1, int(round(save_every / num["dt"]))) * num["dt"]
        if int(num["t_total"] / save_every + 1e-9) < 1:
            raise InputError(f"t-total {num['t_total']:g} is shorter than one save interval {save_every:g}")
    return system, scene_num


def build_points(target, vary: dict, params: dict | None = None, measure: str = "spectrum",
                 numerics: dict | None = None) -> list[PointTask]:
    """The cartesian grid of ``vary`` (first name slowest), every point validated.

    Parameters
    ----------
    target : str
        System or scene name, or scene TOML path.
    vary : dict
        name -> list of values. A name is a model parameter (or, for a scene,
        any of its numerics entries), or a numerics option of the measure
        (:data:`NUMERICS_OF`, e.g. ``dt``, ``seed``).
    params : dict, optional
        Fixed overrides (``--set``); must not name a varied parameter.
    measure : {"spectrum", "simulate"}
    numerics : dict, optional
        Fixed numerics options of the measure (None entries are ignored).

    Returns
    -------
    list of PointTask
        In grid order, each with its canonical values (as the system parses
        them: ``n`` an int, booleans, floats).

    Raises
    ------
    InputError
        Unknown measure, target, parameter or numerics option; a name both
        varied and fixed; an empty or too large grid; a point the measure
        would reject (the message names the point).
    """
    from stchaos.models.scenes import NUMERICS as SCENE_NUMERICS
    from stchaos.models.scenes import is_scene

    if measure not in MEASURES:
        raise InputError(f"measure must be one of {', '.join(MEASURES)}, got {measure!r}")
    params = dict(params or {})
    numerics = {k: v for k, v in (numerics or {}).items() if v is not None}
    allowed = NUMERICS_OF[measure]
    for key in numerics:
        if key not in allowed:
            raise InputError(f"{key.replace('_', '-')} does not apply to measure {measure} (it takes: "
                             f"{', '.join(a.replace('_', '-') for a in allowed)})")
    if not vary:
        raise InputError("give at least one --vary NAME=VALUES")
    from stchaos.run.spectrum import resolve_target

    system, _, _ = resolve_target(target, params)
    known = {p.name for p in system.spec.params}
    scene = isinstance(target, str) and is_scene(target)
    kinds = {}
    for name, values in vary.items():
        if name in params:
            raise InputError(f"{name} is both varied (--vary) and fixed (--set); give it once")
        if name in numerics:
            raise InputError(f"{name} is both varied (--vary) and fixed (--{name.replace('_', '-')}); give it once")
        if not len(values):
            raise InputError(f"--vary {name}: no values")
        if name in known or (scene and name in SCENE_NUMERICS and name not in allowed):
            kinds[name] = "param"
        elif name in allowed:
            kinds[name] = "numerics"
        else:
            raise InputError(f"cannot vary '{name}': not a parameter of {system.name} ({', '.join(sorted(known))}) "
                             f"nor a numerics option of measure {measure} ({', '.join(allowed)})")
    total = math.prod(len(v) for v in vary.values())
    if total > MAX_POINTS:
        raise InputError(f"the grid has {total} points, too many (at most {MAX_POINTS})")
    tasks, seen = [], set()
    for combo in itertools.product(*vary.values()):
        raw = dict(zip(vary, combo))
        p_params = {**params, **{k: v for k, v in raw.items() if kinds[k] == "param"}}
        p_num = {**numerics, **{k: _canonical_numeric(k, v) for k, v in raw.items() if kinds[k] == "numerics"}}
        label = ",".join(f"{k}={v}" for k, v in raw.items())
        try:
            sys_p, scene_num = check_point(target, p_params, p_num, measure)
        except InputError as err:
            raise InputError(f"point {label}: {err}") from None
        values = {}
        for k, v in raw.items():
            if kinds[k] == "numerics":
                values[k] = p_num[k]
            elif k in sys_p.values:
                values[k] = sys_p.values[k]
            else:
                values[k] = scene_num.get(k, v)
        values = {k: (v.item() if hasattr(v, "item") else v) for k, v in values.items()}
        group = point_name(values)
        if "/" in group or group.startswith("."):
            raise InputError(f"point {label}: a value holding '/' or a leading '.' cannot name an HDF5 group")
        if group in seen:
            raise InputError(f"point {group} appears twice in the grid (values equal once parsed)")
        seen.add(group)
        tasks.append(PointTask(group=group, values=values,
                               params={k: (values[k] if k in values else v) for k, v in p_params.items()},
                               numerics=p_num))
    return tasks


# --- running points on a cluster ----------------------------------------------------------------------------

@dataclass
class PointOutcome:
    """What a worker sends back for one point."""

    status: str                     # "complete" or "failed: <message>"
    result: object = None           # SpectrumResult or Simulation (what was computed before a failure), or None
    wall_s: float = 0.0
    error_type: str | None = None   # the exception's class name for a failed point
    message: str | None = None


def _one_line(text) -> str:
    return " ".join(str(text).split())


def compute_point(target, params: dict, numerics: dict, measure: str = "spectrum") -> PointOutcome:
    """Run one point (on a worker): never raises, a failure comes back as the outcome's status.

    BLAS is pinned to one thread for the whole point (threadpoolctl), also on
    an existing cluster whose workers were started without the environment
    of :data:`WORKER_ENV`.
    """
    from threadpoolctl import threadpool_limits

    start = time.perf_counter()
    try:
        with threadpool_limits(limits=1):
            if measure == "spectrum":
                from stchaos.run.spectrum import lyapunov_spectrum

                result = lyapunov_spectrum(target, params, **numerics)
            elif measure == "phase":
                from stchaos.elastomer.phase_diagram import measure_phase

                result = measure_phase(target, params, **numerics)
            else:
                from stchaos.run.simulate import simulate

                result = simulate(target, params, **numerics)
        return PointOutcome("complete", result, time.perf_counter() - start)
    except Exception as err:  # noqa: BLE001  (every failure is recorded, none stops the sweep)
        from solvers.schemes import IntegrationError

        partial = getattr(err, "partial", None) if measure == "spectrum" else getattr(err, "simulation", None)
        name = type(err).__name__
        message = _one_line(err) if isinstance(err, (IntegrationError, InputError)) else f"{name}: {_one_line(err)}"
        return PointOutcome(f"failed: {message}", partial, time.perf_counter() - start, name, message)


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover  (not Linux)
        return os.cpu_count() or 1


def check_cluster(scheduler=None, workers=None) -> None:
    """Raise InputError for a bad ``workers`` or for ``workers`` given with ``scheduler``."""
    if workers is not None:
        if isinstance(workers, bool) or int(workers) != workers or workers < 1:
            raise InputError(f"workers must be a positive integer, got {workers!r}")
        if scheduler is not None:
            raise InputError("--workers sizes the embedded cluster; an existing cluster (--scheduler) has its own")
    if scheduler is not None and not str(scheduler).strip():
        raise InputError("--scheduler needs an address such as tcp://HOST:8786")


@contextmanager
def local_cluster(workers: int = 1):
    """An embedded dask LocalCluster: ``workers`` processes, one thread each, :data:`WORKER_ENV`, no dashboard.

    Its scheduler listens on a free port of 127.0.0.1 (its HTTP endpoint
    too, so no clash with another cluster's 8787); the worker processes end
    when the block exits.
    """
    import logging

    from distributed import LocalCluster

    with LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
                      silence_logs=logging.ERROR, env=dict(WORKER_ENV)) as cluster:
        yield cluster


@contextmanager
def dask_client(scheduler=None, workers: int = 1):
    """A dask.distributed Client: of the cluster at ``scheduler``, else of an embedded LocalCluster.

    The embedded cluster is :func:`local_cluster`, closed (its processes
    ended) when the block exits, however it exits.
    """
    from distributed import Client

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError, TypeError) as err:
            raise InputError(f"cannot reach the dask scheduler at {scheduler}: {_one_line(err)}") from None
        with client:
            yield client
        return
    with local_cluster(workers) as cluster, Client(cluster) as client:
        yield client


def run_points(target, tasks: list[PointTask], *, measure: str = "spectrum", scheduler=None, workers=None,
               progress=None, on_outcome=None, keep_results: bool = True) -> list[PointOutcome]:
    """Compute ``tasks`` on a dask cluster, one task per point; outcomes in the order of ``tasks``.

    Parameters
    ----------
    target : str
        System or scene name or path (sent to the workers, which import stchaos).
    tasks : list of PointTask
        Already validated (:func:`build_points`, :func:`check_point`).
    measure : {"spectrum", "simulate"}
    scheduler : str, optional
        Address of an existing scheduler (``tcp://HOST:8786``); default: an
        embedded LocalCluster.
    workers : int, optional
        Worker processes of the embedded cluster (default: the cores, at most
        one per point).
    progress : callable, optional
        ``progress("points", done, total)`` after each point.
    on_outcome : callable, optional
        ``on_outcome(index, outcome)`` on the client as each point finishes,
        in completion order. An exception raised there stops the run: the
        remaining tasks are cancelled and the cluster closed.
    keep_results : bool
        Keep each outcome's result in the returned list (False drops it after
        ``on_outcome``, for sweeps whose results go to a file).

    Returns
    -------
    list of PointOutcome
        A worker that died or a task that could not run gives a failed outcome.
    """
    check_cluster(scheduler, workers)
    if not tasks:
        return []
    from distributed import as_completed

    n_workers = workers if workers is not None else min(len(tasks), default_workers())
    outcomes: list = [None] * len(tasks)
    with dask_client(scheduler, n_workers) as client:
        futures = [client.submit(compute_point, target, t.params, t.numerics, measure, pure=False,
                                 priority=len(tasks) - i) for i, t in enumerate(tasks)]
        index = {f.key: i for i, f in enumerate(futures)}
        if progress:
            progress("points", 0, len(tasks))
        try:
            for done, fut in enumerate(as_completed(futures), 1):
                i = index[fut.key]
                try:
                    outcome = fut.result()
                except Exception as err:  # noqa: BLE001  (a worker died, the task was lost, ...)
                    message = f"{type(err).__name__}: {_one_line(err)}"
                    outcome = PointOutcome(f"failed: {message}", None, 0.0, type(err).__name__, message)
                fut.release()
                if on_outcome is not None:
                    on_outcome(i, outcome)
                if not keep_results:
                    outcome.result = None
                outcomes[i] = outcome
                if progress:
                    progress("points", done, len(tasks))
        finally:
            pending = [f for f in futures if not f.done()]
            if pending:
                client.cancel(pending)
    return outcomes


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

    def to_dict(self, measure: str) -> dict:
        d = {"group": self.group, "values": self.values, "status": self.status,
             "wall_s": None if not math.isfinite(self.wall_s) else self.wall_s, "computed": self.computed}
        if measure == "spectrum":
            d["max_exponent"] = self.max_exponent
        return d


@dataclass
class SweepResult:
    """Every point of a sweep (grid order) with its status, and the counts of this call.

    The results themselves are in the file ``out`` (read them with h5py, or
    :func:`stchaos.storage.files.read_sweep` for the statuses and leading exponents).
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
            "points": [p.to_dict(self.measure) for p in self.points],
        }


def _settings_difference(old: dict, new: dict) -> str:
    for key in ("target", "measure", "vary", "params", "numerics"):
        if old.get(key) != new.get(key):
            return f"{key} {old.get(key)!r} there, {new.get(key)!r} now"
    return "different settings"


def sweep(target, vary: dict, params: dict | None = None, measure: str = "spectrum", scheduler=None,
          workers: int | None = None, *, out, progress=None, on_point=None, on_plan=None,
          retry_failed: bool = False, **numerics) -> SweepResult:
    """Compute ``measure`` at every point of the grid ``vary`` on a dask cluster; results into one HDF5 file.

    Parameters
    ----------
    target : str
        Scene or system name, or scene TOML path.
    vary : dict
        name -> list of values (:func:`parse_vary` makes them from
        ``NAME=START:STOP:STEP`` or ``NAME=V1,V2,...``); the grid is their
        cartesian product, the first name varying slowest.
    params : dict, optional
        Fixed overrides for every point (``--set``).
    measure : {"spectrum", "simulate"}
    scheduler : str, optional
        Address of an existing dask scheduler; default: an embedded
        LocalCluster on this machine's cores.
    workers : int, optional
        Worker processes of the embedded cluster (default: the cores, at most
        one per point to compute).
    out : path
        The sweep file (layout in :mod:`stchaos.storage.files`). If it exists it must
        hold a sweep with the same target, measure, varied names, fixed
        parameters and numerics: its finished points are skipped.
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
        Options of the measure (:data:`NUMERICS_OF`): exponents, dt,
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
        an unreachable scheduler; an ``out`` holding another sweep.
    """
    import stchaos.storage.files as io

    start = time.perf_counter()
    check_cluster(scheduler, workers)
    vary = {str(k): list(v) for k, v in dict(vary).items()}
    tasks = build_points(target, vary, params, measure, numerics)
    io.check_writable(out)
    numerics = {k: v for k, v in numerics.items() if v is not None}
    settings = {"target": str(target), "measure": measure, "vary": list(vary),
                "params": {k: str(v) for k, v in (params or {}).items()},
                "numerics": {k: v for k, v in numerics.items()}}
    settings = json.loads(json.dumps(settings))  # as it reads back from the file
    old_settings, finished = io.read_sweep(out)
    if old_settings is not None and old_settings != settings:
        raise InputError(f"{out} holds a sweep with other settings ({_settings_difference(old_settings, settings)}); "
                         "give another --out or remove the file")
    records: dict[str, PointRecord] = {}
    todo = []
    for task in tasks:
        info = finished.get(task.group)
        if info is not None and (info["status"] == "complete" or not retry_failed):
            records[task.group] = PointRecord(task.group, task.values, info["status"], info["wall_s"], False,
                                              info["max_exponent"])
        else:
            todo.append(task)
    if on_plan is not None:
        on_plan(len(todo), len(tasks) - len(todo))
    n_workers = None
    if todo and scheduler is None:
        n_workers = workers if workers is not None else min(len(todo), default_workers())

    def store(i, outcome: PointOutcome):
        task = todo[i]
        attrs = {"status": outcome.status, "point_json": json.dumps(task.values),
                 "wall_s": outcome.wall_s}
        attrs.update({k: v for k, v in task.values.items() if k not in io.SWEEP_POINT_ATTRS})
        stored, layout = outcome.result, measure
        if measure == "phase":  # the window's frames in the simulation layout, the class as attributes
            from stchaos.elastomer.phase_diagram import phase_attrs

            attrs.update(phase_attrs(stored))
            stored, layout = getattr(stored, "simulation", None), "simulate"
        io.write_sweep_points(out, settings, [(task.group, attrs, stored)], layout)
        lead = None
        res = outcome.result
        if measure == "spectrum" and res is not None and getattr(res, "exponents", None) is not None \
                and len(res.exponents):
            lead = float(res.exponents[0])
        record = PointRecord(task.group, task.values, outcome.status, outcome.wall_s, True, lead)
        records[task.group] = record
        if on_point is not None:
            on_point(record)

    run_points(target, todo, measure=measure, scheduler=scheduler, workers=n_workers, progress=progress,
               on_outcome=store, keep_results=False)
    return SweepResult(
        target=str(target), measure=measure, out=str(out),
        vary={k: _unique([t.values[k] for t in tasks]) for k in vary},
        points=[records[t.group] for t in tasks], computed=len(todo), skipped=len(tasks) - len(todo),
        workers=n_workers, scheduler=scheduler, wall_s=time.perf_counter() - start,
    )


def _unique(values: list) -> list:
    seen, out = set(), []
    for v in values:
        key = (type(v).__name__, v)
        if key not in seen:
            seen.add(key)
            out.append(v)
    return out
