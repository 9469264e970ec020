"""Numerical phase diagrams: the long-time state of a scene at every point of a parameter grid.

Every point runs :func:`measure_phase` (the ``"phase"`` measure of
:mod:`stchaos.run.sweep`, so a phase diagram is a sweep: dask.distributed, one
HDF5 group per point, a rerun skips the finished points):

1. simulate the scene for ``t_total`` (the transient, then a *window* of
   ``t_window`` whose frames are saved every ``save_every``);
2. measure the window (:func:`analysis.pattern_class.pattern_features`):
   contrast, the best rigid shift of the first frame onto every later one
   (shape residual), the displacement and speed in the co-moving frame, the
   spatial period, the myosin domains, the occupancy of every cell;
3. for a time-dependent state (patterned and not rigid), compute the
   ``exponents`` (default 1) leading Lyapunov exponents from the final state
   (alignment ``t_align``, averaging ``t_spectrum``, same dt and scheme);
4. classify by the rules of :mod:`analysis.pattern_class` (homogeneous,
   segregated, travelling pulse, wavetrain, coexistence, chaotic,
   oscillatory, irregular) or, when the integration fails (a field stops
   being finite, in the simulation or the spectrum run), contractile
   collapse: a class, never a crash.

A point's group holds the window as a ``stchaos simulate`` file would (``t``,
``x``, ``eps``, ``rho``) and the attributes ``phase`` (the class) and
``phase_json`` (:meth:`PhaseResult.to_dict`: rule, reason, features,
exponent, numerics). A point that failed for another reason (a worker died)
has ``status = "failed: ..."`` and the class ``failed``. With a varied
``seed`` the points that differ only in it make one cell of the diagram
(:meth:`PhaseDiagram.cells`, :mod:`stchaos.elastomer.phase_cells`: one
class when the seeds agree, else ``multistable``); :func:`stored_diagram`
reads a diagram in progress.

References
----------
.. [1] docs/model.md, "Scenes from the paper": segregation, travelling
   pulses, wavetrains and spatiotemporal chaos of the renewable active
   elastomer, and the (zeta1, B) diagrams for catch and slip bonds.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field

import numpy as np

from analysis.pattern_class import THRESHOLDS, Thresholds, classify, needs_spectrum, pattern_features

from solvers.schemes import IntegrationError

from stchaos import storage
# the cells of a diagram live in phase_cells; MULTISTABLE and combine_seeds are imported from here too
from stchaos.elastomer.phase_cells import (FAILED, MULTISTABLE, PENDING, REPLICA, class_counts,  # noqa: F401
                                           combine_cells, combine_seeds)
from stchaos.errors import InputError
from stchaos.models.numerics import whole_steps
from stchaos.models.targets import Target, resolve_target
from stchaos.results import Simulation
from stchaos.run.measures import Measure
from stchaos.run.settings import SpectrumSettings
from stchaos.run.simulate import simulate
from stchaos.run.spectrum import lyapunov_spectrum
from stchaos.run.sweep import sweep

#: numerics options of the phase measure (also what ``stchaos phase-diagram`` takes)
PHASE_NUMERICS = ("t_total", "t_window", "save_every", "dt", "scheme", "seed", "exponents", "t_align", "t_spectrum")

#: defaults of the options the scenes do not set
DEFAULTS = {"t_window": 20.0, "save_every": 0.05, "exponents": 1, "t_align": 10.0, "t_spectrum": 150.0}

#: simulated time when neither the user nor the scene gives a state transient
DEFAULT_T_TOTAL = 200.0


def resolve_phase_numerics(system, scene_num: dict, numerics: dict) -> dict:
    """Every option of the phase measure filled in and validated.

    ``t_total`` (simulated time) defaults to the scene's state transient
    ``t_transient`` plus ``t_window``, else :data:`DEFAULT_T_TOTAL`; the
    frame interval is rounded to a whole number of steps as
    :func:`stchaos.run.simulate.simulate` does.

    Raises
    ------
    InputError
        An unknown option, a non-positive time, a window longer than the run
        or shorter than 3 frames, a negative number of exponents or more than
        the tangent dimension, a spectrum shorter than 4 QR intervals.
    """
    for key in numerics:
        if key not in PHASE_NUMERICS:
            raise InputError(f"{key.replace('_', '-')} is not an option of the phase measure "
                             f"({', '.join(k.replace('_', '-') for k in PHASE_NUMERICS)})")
    num = {k: v for k, v in numerics.items() if v is not None}

    def positive(name, default):
        value = num.get(name, default)
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise InputError(f"{name.replace('_', '-')} must be a number, got {value!r}") from None
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"{name.replace('_', '-')} must be a positive finite number, got {value:g}")
        return value

    t_window = positive("t_window", DEFAULTS["t_window"])
    default_total = scene_num["t_transient"] + t_window if "t_transient" in scene_num else DEFAULT_T_TOTAL
    t_total = positive("t_total", default_total)
    t_align = positive("t_align", DEFAULTS["t_align"])
    t_spectrum = positive("t_spectrum", DEFAULTS["t_spectrum"])
    save_every = positive("save_every", DEFAULTS["save_every"])
    exponents = num.get("exponents", DEFAULTS["exponents"])
    if isinstance(exponents, bool) or float(exponents) != int(float(exponents)) or int(float(exponents)) < 0:
        raise InputError(f"exponents must be a non-negative integer (0: no spectrum), got {exponents!r}")
    exponents = int(float(exponents))
    base = SpectrumSettings.resolve(system, scene_num, scheme=num.get("scheme"), dt=num.get("dt"),
                                    exponents=max(1, exponents), t_transient=0.0, t_align=t_align, t_total=t_spectrum)
    dt = base.dt
    save_every = whole_steps(save_every, dt)[1]
    if t_window > t_total:
        raise InputError(f"t-window {t_window:g} is longer than the run t-total {t_total:g}")
    if int(t_window / save_every + 1e-9) < 3:
        raise InputError(f"t-window {t_window:g} holds fewer than 3 frames of save-every {save_every:g}")
    seed = num.get("seed", scene_num.get("seed", 0))
    try:
        seed = int(seed)
    except (TypeError, ValueError):
        raise InputError(f"seed must be an integer, got {seed!r}") from None
    return {"t_total": t_total, "t_window": t_window, "save_every": save_every, "dt": dt, "scheme": base.scheme,
            "seed": seed, "exponents": exponents, "t_align": t_align, "t_spectrum": t_spectrum,
            "qr_every": base.qr_every}


def _check_fields(system) -> None:
    if not {"eps", "rho"} <= set(system.field_names):
        raise InputError(f"the phase measure classifies elastomer fields (eps, rho); {system.name} has none")


def check_phase_numerics(target: Target, numerics: dict) -> None:
    """Validate a point of the phase measure (its :class:`~stchaos.run.measures.Measure` check)."""
    _check_fields(target.system)
    resolve_phase_numerics(target.system, target.numerics, numerics)


@dataclass
class PhaseResult:
    """The measured state of one point.

    Attributes
    ----------
    phase, rule, reason, notes :
        The classification (:class:`analysis.pattern_class.Classification`).
    features : dict or None
        :class:`analysis.pattern_class.PatternFeatures` of the window (None for a collapse before a window).
    lyapunov : dict or None
        ``exponents``, ``stderr`` (lists), ``exponent``/``stderr`` of the
        largest (honest errors), ``t_align``, ``t_average``, ``wall_s``,
        ``trustworthy`` and ``convergence_reasons`` (the convergence
        diagnostics); None if no spectrum ran.
    failure : str or None
        The message of a failed integration (contractile collapse).
    collapse : dict or None
        For a collapse: ``t_fail`` (None if unknown), the last finite frame's ``eps_min``, ``eps_max``,
        ``rho_max``, and ``stage`` (``"simulation"`` or ``"spectrum"``).
    numerics, parameters : dict
        What was run (:func:`resolve_phase_numerics`), every model parameter.
    simulation : stchaos.run.simulate.Simulation
        The frames of the window (for a collapse: every frame before it).
    wall_s : float
    """

    phase: str
    rule: int
    reason: str
    notes: list
    features: dict | None
    lyapunov: dict | None
    failure: str | None
    collapse: dict | None
    numerics: dict
    parameters: dict
    simulation: object = field(default=None, repr=False)
    wall_s: float = 0.0

    def to_dict(self) -> dict:
        params = {k: (v.item() if hasattr(v, "item") else v) for k, v in self.parameters.items()}
        return {"phase": self.phase, "rule": self.rule, "reason": self.reason, "notes": list(self.notes),
                "features": self.features, "lyapunov": self.lyapunov, "failure": self.failure,
                "collapse": self.collapse, "numerics": self.numerics, "parameters": params, "wall_s": self.wall_s}


def phase_attrs(result) -> dict:
    """Attributes of a point group for a :class:`PhaseResult` (``{}`` for None)."""
    if result is None:
        return {}
    return {"phase": result.phase, "phase_json": json.dumps(result.to_dict())}


def _stored_phase(result) -> tuple[dict, Simulation | None]:
    """What a phase point's group keeps: the class as attributes, the window's frames in the simulation layout."""
    return phase_attrs(result), getattr(result, "simulation", None)


def _window(sim, t_start: float):
    keep = [i for i, t in enumerate(sim.times) if t >= t_start - 1e-9]
    return Simulation(system=sim.system, scene=sim.scene, parameters=sim.parameters, numerics=dict(sim.numerics),
                      x=sim.x, field_names=sim.field_names, times=[sim.times[i] for i in keep],
                      frames=[sim.frames[i] for i in keep], status=sim.status, wall_s=sim.wall_s,
                      settings=dict(sim.settings))


def _collapse_info(sim, err, stage: str) -> dict:
    fields = sim.fields() if sim is not None and sim.frames else {}
    info = {"stage": stage, "t_fail": getattr(err, "time", None)}
    if "eps" in fields and "rho" in fields:
        info.update(eps_min=float(fields["eps"][-1].min()), eps_max=float(fields["eps"][-1].max()),
                    rho_max=float(fields["rho"][-1].max()))
    return info


def measure_phase(target, params=None, *, t_total=None, t_window=None, save_every=None, dt=None, scheme=None,
                  seed=None, exponents=None, t_align=None, t_spectrum=None, initial_state=None,
                  thresholds: Thresholds = THRESHOLDS, progress=None) -> PhaseResult:
    """Simulate, measure and classify the long-time state of one scene (one point of a phase diagram).

    Parameters
    ----------
    target : str
        Scene name or TOML path (an elastomer scene: the classifier takes
        ``rho`` and ``eps``).
    params : dict, optional
        Overrides of parameters or scene numerics.
    t_total : float, optional
        Simulated time, the window included (default: the scene's
        ``t_transient`` + ``t_window``, else 200).
    t_window : float, optional
        The classified final part of the run (default 20).
    save_every : float, optional
        Frame interval in the window (default 0.05: a pattern must move less
        than half its spatial period between frames).
    dt, scheme, seed :
        Numerics of the simulation and the spectrum (default: the scene's).
    exponents : int, optional
        Lyapunov exponents computed for a time-dependent state (default 1;
        0 skips the spectrum, so rule 4 cannot fire).
    t_align, t_spectrum : float, optional
        Alignment and averaging time of that spectrum (defaults 10 and 150).
    initial_state : ndarray, optional
        Start here instead of the scene's seeded noise.
    thresholds : analysis.pattern_class.Thresholds
    progress : callable, optional
        ``progress(phase, done, total)`` of the simulation and the spectrum.

    Returns
    -------
    PhaseResult
        Never raises for a blow-up: that is the class "contractile collapse".

    Raises
    ------
    InputError
        Bad scene, parameter or numerics; a target without ``eps`` and ``rho`` fields.
    """
    start = time.perf_counter()
    resolved = resolve_target(target, params)
    system, scene_num = resolved.system, resolved.numerics
    _check_fields(system)
    num = resolve_phase_numerics(system, scene_num, dict(t_total=t_total, t_window=t_window, save_every=save_every,
                                                         dt=dt, scheme=scheme, seed=seed, exponents=exponents,
                                                         t_align=t_align, t_spectrum=t_spectrum))
    failure, collapse = None, None
    try:
        sim = simulate(target, params, t_total=num["t_total"], save_every=num["save_every"], dt=num["dt"],
                       scheme=num["scheme"], seed=num["seed"], initial_state=initial_state, progress=progress)
    except IntegrationError as err:
        sim = getattr(err, "partial", None)
        failure = str(err)
        collapse = _collapse_info(sim, err, "simulation")
    if failure is not None:
        window = sim
        cls = classify(None, failure=failure, thresholds=thresholds)
        return PhaseResult(cls.phase, cls.rule, cls.reason, cls.notes, None, None, failure, collapse, num,
                           dict(system.values), window, time.perf_counter() - start)
    window = _window(sim, num["t_total"] - num["t_window"])
    f = window.fields()
    feats = pattern_features([f["rho"], f["eps"]], np.asarray(window.times), float(system.values["length"]),
                             thresholds)
    lyap = None
    if num["exponents"] > 0 and needs_spectrum(feats, thresholds):
        final = np.concatenate([f["eps"][-1], f["rho"][-1]])
        try:
            res = lyapunov_spectrum(target, params, exponents=num["exponents"], dt=num["dt"], scheme=num["scheme"],
                                    t_transient=0.0, t_align=num["t_align"], t_total=num["t_spectrum"],
                                    qr_every=num["qr_every"], seed=num["seed"], initial_state=final,
                                    progress=progress)
        except IntegrationError as err:
            failure = f"in the spectrum run from the end of the window: {err}"
            collapse = _collapse_info(window, err, "spectrum")
            cls = classify(None, failure=failure, thresholds=thresholds)
            return PhaseResult(cls.phase, cls.rule, cls.reason, cls.notes, feats.to_dict(), None, failure, collapse,
                               num, dict(system.values), window, time.perf_counter() - start)
        lyap = {"exponent": float(res.exponents[0]), "stderr": float(res.stderr[0]), "t_align": num["t_align"],
                "t_average": float(res.lyapunov.t_averaged),
                "exponents": [float(x) for x in res.exponents], "stderrs": [float(x) for x in res.stderr],
                "error_method": res.lyapunov.error_method, "wall_s": res.wall_s,
                "trustworthy": res.trustworthy,  # the convergence diagnostics of the honest error bars
                "convergence_reasons": [] if res.convergence is None else list(res.convergence.reasons)}
    cls = classify(feats, lyapunov=lyap, thresholds=thresholds)
    return PhaseResult(cls.phase, cls.rule, cls.reason, cls.notes, feats.to_dict(), lyap, None, None, num,
                       dict(system.values), window, time.perf_counter() - start)


#: the phase measure of a sweep point (:mod:`stchaos.run.measures`)
PHASE_MEASURE = Measure("phase", PHASE_NUMERICS, measure_phase, check_phase_numerics, "simulate", stored=_stored_phase)


# --- the diagram ---------------------------------------------------------------------------------------------

@dataclass
class PhaseDiagram:
    """The classes of every point of a grid (grid order, first varied name slowest).

    Attributes
    ----------
    target, out : str
    vary : dict
        name -> the values, as the sweep parsed them.
    points : list of dict
        ``group``, ``values``, ``phase``, ``rule``, ``reason``, ``notes``,
        ``status``, ``wall_s``, ``computed``, ``lambda1``, ``lambda1_stderr``,
        ``speed``, ``features``, ``seed`` (varied or fixed: every point keeps it).
        A diagram over a varied ``seed`` combines the seeds of each cell: :meth:`cells`.
    computed, skipped : int
    workers, scheduler :
        Of the sweep.
    wall_s : float
    """

    target: str
    out: str
    vary: dict
    points: list
    computed: int = 0
    skipped: int = 0
    workers: int | None = None
    scheduler: str | None = None
    wall_s: float = 0.0

    def counts(self) -> dict:
        """class -> number of points (:func:`~stchaos.elastomer.phase_cells.class_counts`)."""
        return class_counts(self.points)

    def grid(self) -> np.ndarray:
        """The classes as an array of shape ``(len(values of name 1), len(values of name 2), ...)``."""
        shape = tuple(len(v) for v in self.vary.values())
        return np.array([p["phase"] for p in self.points], dtype=object).reshape(shape)

    def cells(self) -> list:
        """The diagram's cells: the points that differ only in :data:`REPLICA` (the seed), combined.

        :func:`stchaos.elastomer.phase_cells.combine_cells` of the points: one
        dict per combination of the other varied values, in grid order, with
        the class the seeds agree on or ``multistable``, each seed's class,
        seed and group. Without a varied seed every point is its own cell.
        """
        return combine_cells(self.points, self.vary)

    def cell_diagram(self) -> PhaseDiagram:
        """The diagram of the :meth:`cells` (the seed no longer varied): what ``--plot`` draws."""
        return PhaseDiagram(target=self.target, out=self.out, vary={k: v for k, v in self.vary.items() if k != REPLICA},
                            points=self.cells(), computed=self.computed, skipped=self.skipped, workers=self.workers,
                            scheduler=self.scheduler, wall_s=self.wall_s)

    def to_dict(self) -> dict:
        """The JSON summary of ``stchaos phase-diagram --json``."""
        cells = self.cells()
        cell_counts = class_counts(cells)
        return {"target": self.target, "out": self.out, "vary": self.vary, "n_points": len(self.points),
                "counts": self.counts(), "computed": self.computed, "skipped": self.skipped,
                "workers": self.workers, "scheduler": self.scheduler if self.scheduler is not None else
                ("local" if self.computed else None), "wall_s": self.wall_s,
                "thresholds": THRESHOLDS.__dict__.copy(), "points": self.points,
                "n_cells": len(cells), "cell_counts": cell_counts, "cells": cells}


def failed_phase(status: str) -> str:
    """Class of a point stored as failed: a blow-up message is a collapse, anything else :data:`FAILED`."""
    text = status.lower()
    if "stopped being finite" in text or "non-finite" in text or "blow" in text:
        return "contractile collapse"
    return FAILED


def unclassified_point(group: str, values: dict, status: str, phase: str, reason: str, wall_s=None) -> dict:
    """A point dict (see :class:`PhaseDiagram`) without a classification: failed, or not computed yet."""
    return {"group": group, "values": values, "status": status, "wall_s": wall_s, "phase": phase, "rule": None,
            "reason": reason, "notes": [], "features": None, "lambda1": None, "lambda1_stderr": None, "speed": None,
            "seed": values.get(REPLICA)}


def read_phase_points(path) -> dict:
    """group -> point dict (see :class:`PhaseDiagram`) of every point in the phase-diagram file ``path``."""
    import h5py

    out = {}
    with storage.open_hdf5(path) as f:
        for name, group in f.items():
            if not isinstance(group, h5py.Group) or "point_json" not in group.attrs:
                continue
            status = str(group.attrs.get("status", "unknown"))
            info = json.loads(group.attrs["phase_json"]) if "phase_json" in group.attrs else None
            wall = float(group.attrs.get("wall_s", float("nan")))
            values = json.loads(group.attrs["point_json"])
            wall_s = wall if math.isfinite(wall) else None
            if info is None:
                point = unclassified_point(name, values, status, failed_phase(status) if status != "complete"
                                           else FAILED, status, wall_s)
            else:
                lyap = info.get("lyapunov") or {}
                feats = info.get("features") or {}
                point = {"group": name, "values": values, "status": status, "wall_s": wall_s,
                         "seed": values.get(REPLICA, (info.get("numerics") or {}).get(REPLICA)),
                         "phase": info["phase"], "rule": info["rule"], "reason": info["reason"],
                         "notes": info["notes"], "features": feats or None, "lambda1": lyap.get("exponent"),
                         "lambda1_stderr": lyap.get("stderr"), "speed": feats.get("speed"),
                         "collapse": info.get("collapse")}
            out[name] = point
    return out


def reclassify_file(path, thresholds: Thresholds = THRESHOLDS) -> int:
    """Classify every stored point of a phase-diagram file again, from its stored window and exponent.

    For a changed rule or threshold, no simulation is rerun: the features are
    measured again on each group's ``rho``, ``eps`` and ``t`` datasets, the
    stored Lyapunov exponent (if any) is reused, a stored failure stays a
    collapse. The attributes ``phase`` and ``phase_json`` are rewritten, the
    file atomically (copy, rewrite, rename). Returns the number of points
    whose class changed.
    """
    import h5py

    changed = 0
    with storage.atomic_path(path, copy_existing=True) as tmp:
        with h5py.File(tmp, "a") as f:
            for group in f.values():
                if not isinstance(group, h5py.Group) or "phase_json" not in group.attrs:
                    continue
                info = json.loads(group.attrs["phase_json"])
                if info.get("failure") is not None:
                    cls = classify(None, failure=info["failure"], thresholds=thresholds)
                else:
                    length = float(group["parameters"].attrs["length"])
                    feats = pattern_features([group["rho"][()], group["eps"][()]], group["t"][()], length,
                                             thresholds)
                    cls = classify(feats, lyapunov=info.get("lyapunov"), thresholds=thresholds)
                    info["features"] = feats.to_dict()
                changed += cls.phase != info["phase"]
                info.update(cls.to_dict())
                group.attrs["phase"] = cls.phase
                group.attrs["phase_json"] = json.dumps(info)
    return changed


def phase_diagram(target, vary: dict, params: dict | None = None, scheduler=None, workers: int | None = None, *,
                  out, progress=None, on_plan=None, retry_failed: bool = False, reclassify: bool = False,
                  **numerics) -> PhaseDiagram:
    """Classify the long-time state at every point of a grid, on the sweep machinery.

    Parameters
    ----------
    target : str
        Elastomer scene name or TOML path.
    vary : dict
        name -> values (the CLI's ``--vary``: :mod:`stchaos.cli.parsing`); the grid is their
        cartesian product, the first name slowest.
    params : dict, optional
        Fixed overrides (``--set``).
    scheduler, workers :
        As :func:`stchaos.run.sweep.sweep` (an existing dask cluster, or the
        worker processes of an embedded one).
    out : path
        The sweep file; a rerun with the same settings skips finished points.
    progress, on_plan, retry_failed :
        As :func:`stchaos.run.sweep.sweep`.
    reclassify : bool
        After the sweep, classify every stored point again with the current
        rules (:func:`reclassify_file`), e.g. points found finished in ``out``.
    **numerics
        Options of :func:`measure_phase` (:data:`PHASE_NUMERICS`).

    Returns
    -------
    PhaseDiagram

    Raises
    ------
    InputError
        What the sweep rejects before starting (bad grid, parameter,
        numerics, an ``out`` holding another sweep).
    """
    start = time.perf_counter()
    res = sweep(target, vary, params, measure=PHASE_MEASURE, scheduler=scheduler, workers=workers, out=out,
                progress=progress, on_plan=on_plan, retry_failed=retry_failed, **numerics)
    if reclassify:
        reclassify_file(out)
    stored = read_phase_points(out)
    points = []
    for rec in res.points:
        p = dict(stored.get(rec.group) or unclassified_point(rec.group, rec.values, rec.status,
                                                             failed_phase(rec.status), rec.status))
        p["values"] = rec.values
        p["computed"] = rec.computed
        points.append(p)
    return PhaseDiagram(target=str(target), out=str(out), vary=res.vary, points=points, computed=res.computed,
                        skipped=res.skipped, workers=res.workers, scheduler=res.scheduler,
                        wall_s=time.perf_counter() - start)


def stored_diagram(path, target, vary: dict | None = None) -> PhaseDiagram:
    """The diagram of the grid ``vary`` as far as the file ``path`` holds it, without running anything.

    For a campaign run in chunks: the points found in the file (those whose
    stored values, ``point_json``, equal a grid point's exactly:
    :func:`stchaos.run.grid.point_key`; a file that does not exist yet holds
    none) come with their stored class, every other point of the grid is
    :data:`PENDING`. ``computed`` counts the points found. Without ``vary``,
    the grid the file records (that of the run that last added points).

    Raises
    ------
    InputError
        No ``vary`` and a file that records no grid (written before sweep
        files recorded theirs) or does not exist.
    """
    import itertools
    from pathlib import Path

    from stchaos.run.grid import point_key, point_name

    exists = Path(path).exists()
    if vary is None:
        vary = storage.read_sweep_grid(path) if exists else None
        if vary is None:
            raise InputError(f"{path} records no grid (a file of an older stchaos, or none yet); give vary=")
    stored = {point_key(p["values"]): p for p in read_phase_points(path).values()} if exists else {}
    points = []
    for combo in itertools.product(*vary.values()):
        values = dict(zip(vary, combo))
        p = stored.get(point_key(values))
        if p is None:
            p = unclassified_point(point_name(values), values, PENDING, PENDING, "not computed yet")
        points.append(dict(p, computed=p["phase"] != PENDING))
    return PhaseDiagram(target=str(target), out=str(path), vary={k: list(v) for k, v in vary.items()}, points=points,
                        computed=sum(p["computed"] for p in points))
