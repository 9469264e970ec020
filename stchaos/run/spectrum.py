"""The one-call Python API: ``lyapunov_spectrum("lorenz63")``.

This is the upper tier of the two-tier Lyapunov API; the lower tier is
:func:`solvers.lyapunov.lyapunov_spectrum`, which takes a prebuilt stepper
(so that sweeps do not rebuild kernels).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from threadpoolctl import threadpool_limits

from analysis.spectrum_measures import count_positive, kaplan_yorke_dimension, ks_entropy
from solvers.lyapunov import LyapunovResult
from solvers.lyapunov import lyapunov_spectrum as _engine
from solvers.schemes import IntegrationError, make_stepper

from stchaos.errors import InputError
from stchaos.models.systems import System, get_system


def resolve_target(target, params=None):
    """A system name, scene name, scene path, System or Scene -> (System, scene numerics, scene name)."""
    from stchaos.models.scenes import Scene, is_scene, load_scene, scene_names
    from stchaos.models.systems import SYSTEMS

    if isinstance(target, str):
        if is_scene(target):
            target = load_scene(target, params)
        elif target in SYSTEMS:
            return get_system(target, params), {}, None
        else:
            raise InputError(
                f"'{target}' is neither a scene ({', '.join(scene_names())}, or a .toml path) "
                f"nor a system ({', '.join(SYSTEMS)})"
            )
    elif params:
        raise InputError("params can only be given with a system or scene name")
    if isinstance(target, Scene):
        return target.system, dict(target.numerics), target.name
    if isinstance(target, System):
        return target, {}, None
    raise InputError(f"expected a system or scene name, got {target!r}")


@dataclass
class SpectrumResult:
    """A Lyapunov spectrum with everything needed to reproduce and judge it.

    Attributes
    ----------
    system : str
    parameters : dict
        Every model parameter, defaults included.
    numerics : dict
        scheme, dt, qr_every, t_transient, t_align, t_total (requested), k,
        seed, tol, and the tangent-space convention.
    lyapunov : LyapunovResult
        The engine's result (local exponents of every interval included).
    wall_s : float
        Wall time of the whole call, kernel loading or compilation included.
    status : str
        ``"complete"``, or ``"failed: <reason>"`` for the part of a run that
        was computed before it failed.
    """

    system: str
    parameters: dict
    numerics: dict
    lyapunov: LyapunovResult
    wall_s: float
    status: str = "complete"
    is_map: bool = False
    full_spectrum: bool = field(default=False)
    #: grid systems: field -> share of its variance in the upper half of the grid's wavenumbers at the
    #: final state (above analysis.resolution.UNDER_RESOLVED the grid does not resolve it)
    resolution: dict = field(default_factory=dict)

    @property
    def exponents(self) -> np.ndarray:
        return self.lyapunov.exponents

    @property
    def stderr(self) -> np.ndarray:
        return self.lyapunov.stderr

    @property
    def n_positive(self) -> int:
        return count_positive(self.exponents, self.stderr)

    @property
    def kaplan_yorke_dimension(self) -> float | None:
        return kaplan_yorke_dimension(self.exponents)

    @property
    def ks_entropy(self) -> float:
        return ks_entropy(self.exponents)

    @property
    def sum_check(self) -> dict | None:
        """Exponent sum against the mean divergence (full spectrum only)."""
        if not self.full_spectrum:
            return None
        total = float(self.exponents.sum())
        div = self.lyapunov.mean_divergence
        return {"exponent_sum": total, "mean_divergence": div, "difference": total - div}

    def to_dict(self) -> dict:
        """The JSON contract of ``stchaos spectrum --json`` (see README)."""
        return {
            "system": self.system,
            "parameters": self.parameters,
            "exponents": self.exponents.tolist(),
            "stderr": self.stderr.tolist(),
            "n_positive": self.n_positive,
            "kaplan_yorke_dimension": self.kaplan_yorke_dimension,
            "ks_entropy": self.ks_entropy,
            "sum_check": self.sum_check,
            "t_total": self.lyapunov.t_averaged,
            "wall_s": self.wall_s,
            "units": "per iteration" if self.is_map else "per time unit",
            "error_method": self.lyapunov.error_method,
            "stop_reason": self.lyapunov.stop_reason,
            "n_intervals": self.lyapunov.n_intervals,
            "numerics": self.numerics,
            "status": self.status,
            "resolution": self.resolution,
        }


def check_initial_state(system: System, y) -> np.ndarray:
    """A user-given initial state, checked against the system's dimension and finiteness."""
    y = np.ascontiguousarray(y, dtype=np.float64).ravel()
    if y.size != system.dim:
        raise InputError(f"initial state has {y.size} values, {system.name} with these parameters has {system.dim}")
    if not np.all(np.isfinite(y)):
        raise InputError("initial state holds NaN or inf values")
    return y


def _positive_time(name, value):
    if value is None:
        return None
    value = float(value)
    if not math.isfinite(value) or value < 0 or (name in ("dt", "t_total") and value == 0):
        kind = "positive" if name in ("dt", "t_total") else "non-negative"
        raise InputError(f"{name.replace('_', '-')} must be a {kind} finite number, got {value:g}")
    return value


def resolve_numerics(system: System, *, scheme=None, dt=None, exponents=None, t_transient=None,
                     t_align=None, t_total=None, qr_every=None, scene: dict | None = None,
                     spectrum: bool = True) -> dict:
    """Fill in the numerics: user choice, else the scene's, else the system's default.

    ``spectrum=False`` (a simulation) leaves out the check that ``t_total``
    holds at least 4 QR intervals, which only an averaged spectrum needs.
    """
    spec = system.spec
    num = spec.numerics
    scene = scene or {}
    scheme = scene.get("scheme") if scheme is None else scheme
    dt = scene.get("dt") if dt is None else dt
    exponents = scene.get("exponents") if exponents is None else exponents
    t_transient = scene.get("t_transient") if t_transient is None else t_transient
    t_align = scene.get("t_align") if t_align is None else t_align
    t_total = scene.get("t_total") if t_total is None else t_total
    qr_every = scene.get("qr_every") if qr_every is None else qr_every
    qr_time = scene.get("qr_time", num.qr_time)
    scheme = num.scheme if scheme is None else scheme
    if scheme not in spec.schemes:
        raise InputError(f"scheme '{scheme}' is not available for {spec.name}; use one of: {', '.join(spec.schemes)}")
    if spec.kind == "map" and dt is not None and float(dt) != 1.0:
        raise InputError(f"{spec.name} is a map: its step is one iteration, dt cannot be set")
    dt = num.dt if dt is None else _positive_time("dt", dt)
    t_total = num.t_total if t_total is None else _positive_time("t_total", t_total)
    t_transient = num.t_transient if t_transient is None else _positive_time("t_transient", t_transient)
    t_align = num.t_align if t_align is None else _positive_time("t_align", t_align)
    tdim = system.kernels.tangent_dim
    if exponents is None:
        exponents = tdim if num.exponents is None else min(num.exponents, tdim)
    if int(exponents) != exponents or not 1 <= exponents <= tdim:
        raise InputError(
            f"exponents must be an integer from 1 to the tangent dimension {tdim} of {spec.name}, got {exponents}"
        )
    if qr_every is None:
        qr_every = max(1, int(round(qr_time / dt)))
    if int(qr_every) != qr_every or qr_every < 1:
        raise InputError(f"qr-every must be a positive integer number of steps, got {qr_every}")
    tau = qr_every * dt
    if spectrum and t_total < 4 * tau:
        raise InputError(
            f"t-total {t_total:g} is shorter than 4 QR intervals of {tau:g}; use --t-total {4 * tau:g} or more"
        )
    convention = (
        "tangent vectors mean-free in fields " + ",".join(map(str, system.kernels.mean_free_fields))
        if system.kernels.mean_free_fields else "full tangent space"
    )
    return {
        "scheme": scheme, "dt": dt, "qr_every": int(qr_every), "t_transient": t_transient,
        "t_align": t_align, "t_total": t_total, "exponents": int(exponents),
        "tangent_dim": tdim, "tangent_space": convention,
    }


def lyapunov_spectrum(
    system: str | System,
    params: dict | None = None,
    *,
    exponents: int | None = None,
    dt: float | None = None,
    t_transient: float | None = None,
    t_align: float | None = None,
    t_total: float | None = None,
    qr_every: int | None = None,
    seed: int | None = None,
    tol: float | None = None,
    scheme: str | None = None,
    progress: Callable[[str, float, float], None] | None = None,
    initial_state: np.ndarray | None = None,
    checkpoint_path=None,
    checkpoint_every: float = 60.0,
    resume=None,
    tangent_mask: np.ndarray | None = None,
) -> SpectrumResult:
    """Lyapunov spectrum of a built-in system by tangent propagation and QR.

    Parameters
    ----------
    system : str, System or Scene
        A system name (``stchaos.models.systems.SYSTEMS``), a scene name or TOML path
        (``stchaos.models.scenes``), or a built system or scene.
    params : dict, optional
        Overrides (``{"rho": 30}``); for a scene, parameters or numerics entries.
    exponents : int, optional
        How many leading exponents (default: the system's default).
    dt, t_transient, t_align, t_total, qr_every, scheme :
        Numerics; ``None`` takes the system's defaults (``qr_every`` in steps).
    seed : int, optional
        Seeds the initial state and the initial tangent vectors (default:
        the scene's seed, else 0).
    tol : float, optional
        Stop once every standard error is at most ``tol`` (``t_total`` is
        then the maximum averaging time).
    progress : callable, optional
        ``progress(phase, done, total)``.
    initial_state : ndarray, optional
        Start here instead of the system's seeded initial state (for example
        the last frame of a long simulation: see :func:`stchaos.storage.files.last_state`).
    checkpoint_path : path, optional
        Write a checkpoint (state, tangent vectors, the local exponents so far,
        the settings) into this HDF5 file at most every ``checkpoint_every``
        seconds; :func:`resume_spectrum` continues from it. Needs ``system`` as
        a name or path.
    resume : solvers.lyapunov.EngineState, optional
        Continue from this checkpoint (used by :func:`resume_spectrum`).
    tangent_mask : ndarray, optional
        Subsystem spectrum: tangent vectors truncated to the state variables
        where the mask is 1 (see :mod:`stchaos.run.subsystems_tangent`).

    Returns
    -------
    SpectrumResult

    Raises
    ------
    InputError
        Bad system, parameter or numerics (a ``ValueError``).
    IntegrationError
        The run became non-finite; ``err.partial`` is a SpectrumResult of what
        was computed before (or None), and the message names a fix.
    """
    start = time.perf_counter()
    target_name = system
    system, scene_numerics, scene_name = resolve_target(system, params)
    if seed is None:
        seed = scene_numerics.get("seed", 0)
    if tol is not None and not (math.isfinite(float(tol)) and float(tol) > 0):
        raise InputError(f"tol must be a positive finite number, got {tol}")
    try:
        seed = int(seed)
    except (TypeError, ValueError):
        raise InputError(f"seed must be an integer, got {seed!r}") from None
    num = resolve_numerics(system, scheme=scheme, dt=dt, exponents=exponents, t_transient=t_transient,
                           t_align=t_align, t_total=t_total, qr_every=qr_every, scene=scene_numerics)
    num.update(seed=seed, tol=tol, scene=scene_name)
    rng = np.random.default_rng(seed)
    y0 = system.initial_state(rng)
    if initial_state is not None:
        y0 = check_initial_state(system, initial_state)
    stepper = make_stepper(num["scheme"], system.kernels, num["dt"])

    def wrap(res: LyapunovResult, status="complete") -> SpectrumResult:
        from stchaos.run.simulate import state_resolution

        finite = np.all(np.isfinite(res.state))
        return SpectrumResult(
            system=system.name, parameters=dict(system.values), numerics=num, lyapunov=res,
            wall_s=time.perf_counter() - start, status=status, is_map=system.kernels.kind == "map",
            full_spectrum=num["exponents"] == system.kernels.tangent_dim and tangent_mask is None,
            resolution=state_resolution(system, res.state) if finite else {},
        )

    checkpoint = None
    if checkpoint_path is not None:
        if not isinstance(target_name, str):
            raise InputError("checkpoints need the system or scene given by name or path")
        checkpoint = _Checkpointer(checkpoint_path, checkpoint_every, {
            "target": target_name, "params": {k: str(v) for k, v in (params or {}).items()},
            "exponents": num["exponents"], "dt": num["dt"], "t_transient": num["t_transient"],
            "t_align": num["t_align"], "t_total": num["t_total"], "qr_every": num["qr_every"],
            "seed": seed, "tol": tol, "scheme": num["scheme"],
            "initial_state": None if initial_state is None else np.asarray(initial_state).tolist(),
        })
    try:
        with threadpool_limits(limits=1):
            res = _engine(
                stepper, y0, num["exponents"], t_total=num["t_total"], t_transient=num["t_transient"],
                t_align=num["t_align"], qr_every=num["qr_every"], rng=rng, tol=tol, progress=progress,
                checkpoint=checkpoint, resume=resume, tangent_mask=tangent_mask,
            )
    except IntegrationError as err:
        hint = (
            f" with scheme {num['scheme']} and dt={num['dt']:g}; a smaller step would do, e.g. --dt {num['dt'] / 4:g}"
            if system.kernels.kind == "flow" else " (the orbit escaped to infinity; try other parameters or seed)"
        )
        new = IntegrationError(str(err) + hint, err.time, err.completed)
        new.partial = None if err.partial is None else wrap(err.partial, f"failed: {err}")
        raise new from None
    except ValueError as err:
        raise InputError(str(err)) from None
    return wrap(res)


class _Checkpointer:
    """Stores the engine's state into an HDF5 file, at most every ``every`` seconds (atomically)."""

    def __init__(self, path, every: float, settings: dict):
        import stchaos.storage.files as io

        io.check_writable(path)
        self.path, self.every, self.settings = path, float(every), settings
        self.last = -math.inf

    def __call__(self, state):
        import stchaos.storage.files as io

        now = time.perf_counter()
        if now - self.last >= self.every:
            io.write_checkpoint(self.path, self.settings, state)
            self.last = now


def resume_spectrum(path, progress=None, checkpoint_every: float = 60.0) -> SpectrumResult:
    """Continue the run whose checkpoint is in ``path``; the result equals the uninterrupted run's."""
    import stchaos.storage.files as io

    settings, state = io.read_checkpoint(path)
    init = settings.pop("initial_state", None)
    target, params = settings.pop("target"), settings.pop("params")
    return lyapunov_spectrum(target, params, progress=progress, checkpoint_path=path,
                             checkpoint_every=checkpoint_every, resume=state,
                             initial_state=None if init is None else np.asarray(init), **settings)
