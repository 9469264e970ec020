"""The speed and profile of a travelling pulse, measured from the frames of a PDE run.

Three measures of the displacement of the myosin field ``rho(x, t)`` on a
periodic domain of length L, from frames sampled at a constant interval:

1. **the maximum**: the cell of the largest ``rho`` in each frame, refined to
   a fraction of a cell by the parabola through it and its two neighbours,
   unwrapped across the period (consecutive positions differ by less than
   L/2);
2. **the centre of mass** on the circle: the argument of
   ``sum (rho - min rho) exp(2 pi i x / L)``, unwrapped the same way (the
   circular mean; an asymmetric pulse has its centre a fixed distance from its
   maximum, so both move at the same speed);
3. **the cross-correlation** of successive frames: the shift maximising
   ``sum rho_j(x) rho_{j+1}(x + s)`` (the spatial mean removed), refined by a
   parabola through the correlation's peak, summed over the frames.

A state of ``m`` identical pulses spaced L/m apart (two pulses from noise on
L = 10 are common) is tracked on its own period L/m (:func:`pattern_copies`):
on the full period the maximum and the correlation peak jump between the
copies and the first Fourier mode of the centre of mass vanishes.

The speed is the least-squares slope of the position against time; the
first two measure a position and the third only a displacement, so the third
is independent of how the pulse's position is defined. Speeds are in the lab
frame, positive to +x: the paper writes pulses as functions of
``xi = x + v t``, so its ``v`` is minus this speed (a right-moving pulse has
``v < 0``). :func:`comoving_profile` averages the frames in the frame of the
maximum (each frame shifted by its measured position through the Fourier
shift theorem) to give the pulse's mean shape.

:data:`PULSE_SPEED_MEASURE` is the ``pulse-speed`` measure of
:func:`stchaos.run.sweep.sweep`: simulate a scene, then measure the final
window.

References
----------
.. [1] N. I. Fisher, *Statistical Analysis of Circular Data*, Cambridge
   University Press (1993), Sect. 2.2: the mean direction of circular data
   (here the centre of mass on a periodic domain).
.. [2] docs/travelling-pulses.md: the measure against synthetic profiles of
   known speed and against the ``pulse`` scene.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field

import numpy as np

from solvers.schemes import IntegrationError

from stchaos.errors import InputError
from stchaos.models.numerics import whole_steps
from stchaos.models.targets import Target, resolve_target
from stchaos.results import Simulation
from stchaos.run.measures import Measure
from stchaos.run.settings import SimulationSettings
from stchaos.run.simulate import simulate

#: numerics options of the pulse-speed measure
PULSE_NUMERICS = ("t_total", "t_window", "save_every", "dt", "scheme", "seed")

#: defaults of the options a scene does not set
DEFAULTS = {"t_total": 40.0, "t_window": 10.0, "save_every": 0.02}


def _check_frames(rho, times, length) -> tuple[np.ndarray, np.ndarray]:
    rho = np.asarray(rho, dtype=float)
    times = np.asarray(times, dtype=float)
    if rho.ndim != 2 or rho.shape[0] < 3 or times.shape != (rho.shape[0],):
        raise InputError(f"need at least 3 frames of rho with one time each, got frames of shape {rho.shape} "
                         f"and {times.size} times")
    if rho.shape[1] < 8:
        raise InputError(f"need at least 8 cells per frame, got {rho.shape[1]}")
    if not (np.all(np.isfinite(rho)) and np.all(np.isfinite(times))):
        raise InputError("the frames hold NaN or inf values")
    if not (np.all(np.diff(times) > 0)):
        raise InputError("the frame times must increase")
    if not (math.isfinite(length) and length > 0):
        raise InputError(f"length={length!r} must be a positive number")
    return rho, times


def _unwrap(pos: np.ndarray, length: float) -> np.ndarray:
    return np.unwrap(pos * (2.0 * np.pi / length)) * (length / (2.0 * np.pi))


def pattern_copies(rho, length: float, tol: float = 0.05) -> int:
    """How many identical copies of the pattern the period holds: the largest m with every frame equal to
    itself shifted by L/m to ``tol`` (rms, relative to the frames' contrast max - min); 1 for a single pulse.

    Shifts are by the Fourier shift theorem, so m need not divide the number of cells; m runs up to n/8
    (a copy of at least 8 cells). A homogeneous state (no contrast) is 1.
    """
    rho = np.asarray(rho, dtype=float)
    n = rho.shape[1]
    contrast = float(rho.max() - rho.min())
    if not contrast > 0:
        return 1
    for m in range(n // 8, 1, -1):
        moved = shift_frames(rho, np.full(rho.shape[0], length / m), length)
        if np.sqrt(np.mean((moved - rho) ** 2, axis=1)).max() <= tol * contrast:
            return m
    return 1


def maximum_positions(rho, length: float) -> np.ndarray:
    """Position of the maximum of each frame, refined by a parabola through three cells (not unwrapped).

    Parameters
    ----------
    rho : ndarray, shape (n_frames, n)
        Cell values; cell j is centred at ``(j + 1/2) L / n``.
    length : float

    Returns
    -------
    ndarray, shape (n_frames,), in [0, L)
    """
    rho = np.asarray(rho, dtype=float)
    n = rho.shape[1]
    j = np.argmax(rho, axis=1)
    rows = np.arange(rho.shape[0])
    fm, f0, fp = rho[rows, (j - 1) % n], rho[rows, j], rho[rows, (j + 1) % n]
    den = fm - 2.0 * f0 + fp
    off = np.where(den < 0, 0.5 * (fm - fp) / np.where(den < 0, den, -1.0), 0.0)
    return ((j + 0.5 + np.clip(off, -0.5, 0.5)) * (length / n)) % length


def centre_positions(rho, length: float, copies: int = 1) -> np.ndarray:
    """Circular centre of mass of ``rho - min(rho)`` in each frame (not unwrapped), in [0, L / copies) [1]_.

    With ``copies`` = m identical pulses the circle is the pattern's period L/m (the m-th Fourier mode).
    """
    rho = np.asarray(rho, dtype=float)
    n = rho.shape[1]
    w = rho - rho.min(axis=1, keepdims=True)
    phase = np.exp(2j * np.pi * copies * (np.arange(n) + 0.5) / n)
    z = w @ phase
    period = length / copies
    return (np.angle(z) * (period / (2.0 * np.pi))) % period


def correlation_steps(rho, length: float, copies: int = 1) -> np.ndarray:
    """Displacement between successive frames from the peak of their periodic cross-correlation.

    Returns
    -------
    ndarray, shape (n_frames - 1,)
        ``s_j`` with ``rho_{j+1}(x) ~ rho_j(x - s_j)``, in ``(-P/2, P/2]`` with P = L / ``copies``
        (the pattern's period: with m copies the correlation has m equal peaks P apart),
        refined to a fraction of a cell by a parabola through the peak.
    """
    rho = np.asarray(rho, dtype=float)
    n = rho.shape[1]
    g = rho - rho.mean(axis=1, keepdims=True)
    F = np.fft.rfft(g, axis=1)
    corr = np.fft.irfft(np.conj(F[:-1]) * F[1:], n, axis=1)  # C_j(s) = sum_x g_j(x) g_{j+1}(x + s)
    k = np.argmax(corr, axis=1)
    rows = np.arange(corr.shape[0])
    cm, c0, cp = corr[rows, (k - 1) % n], corr[rows, k], corr[rows, (k + 1) % n]
    den = cm - 2.0 * c0 + cp
    off = np.where(den < 0, 0.5 * (cm - cp) / np.where(den < 0, den, -1.0), 0.0)
    s = k + np.clip(off, -0.5, 0.5)
    s = s * (length / n)
    period = length / copies
    return (s + period / 2.0) % period - period / 2.0


def _fit(times: np.ndarray, pos: np.ndarray) -> tuple[float, float]:
    t = times - times[0]
    slope, intercept = np.polyfit(t, pos, 1)
    rms = float(np.sqrt(np.mean((pos - (slope * t + intercept)) ** 2)))
    return float(slope), rms


def shift_frames(frames, shifts, length: float) -> np.ndarray:
    """Each frame ``f_j(x)`` moved to ``f_j(x + shifts[j])`` by the Fourier shift theorem (periodic)."""
    frames = np.asarray(frames, dtype=float)
    n = frames.shape[-1]
    k = 2.0 * np.pi * np.fft.rfftfreq(n, d=length / n)
    F = np.fft.rfft(frames, axis=-1)
    phase = np.exp(1j * np.outer(np.asarray(shifts, dtype=float), k))
    if frames.ndim == 3:
        phase = phase[:, None, :]
    return np.fft.irfft(F * phase, n, axis=-1)


def comoving_profile(fields: dict, positions, length: float) -> dict:
    """The mean profile of each field in the frame of the pulse (its maximum at ``xi = 0``).

    Parameters
    ----------
    fields : dict
        name -> ndarray (n_frames, n).
    positions : ndarray, shape (n_frames,)
        The pulse's position in each frame (e.g. :func:`maximum_positions`).
    length : float

    Returns
    -------
    dict
        ``xi`` (cell centres relative to the pulse, in ``[-L/2, L/2)``) and,
        per field, its mean over the frames and ``<name>_spread``, the largest
        rms deviation of a frame from that mean (0 for a rigid pulse).
    """
    names = list(fields)
    n = np.asarray(fields[names[0]]).shape[1]
    dx = length / n
    xi = (np.arange(n) - n // 2) * dx  # cell n//2 (centre (n//2 + 1/2) dx) moved to xi = 0 below
    out = {"xi": xi}
    shift = np.asarray(positions, dtype=float) - (n // 2 + 0.5) * dx
    for name in names:
        aligned = shift_frames(fields[name], shift, length)
        mean = aligned.mean(axis=0)
        out[name] = mean
        out[f"{name}_spread"] = float(np.sqrt(np.mean((aligned - mean) ** 2, axis=1)).max())
    return out


@dataclass
class PulseSpeed:
    """A pulse's speed by three measures, its position track and its mean profile.

    Attributes
    ----------
    speed : float
        Lab-frame speed of the myosin maximum (positive: towards +x); the paper's ``v`` is ``-speed``.
    speed_centre, speed_correlation : float
        The same from the circular centre of mass and from the cross-correlation of successive frames.
    position_rms : float
        Rms deviation of the maximum's unwrapped track from its straight line (a rigid pulse: a small
        fraction of a cell).
    centre_rms, correlation_rms : float
        The same for the other two tracks.
    agreement : float
        The largest difference between the three speeds, relative to the largest of them in magnitude.
    rho_max, rho_min, eps_min, eps_max : float
        Of the mean comoving profile (None without eps).
    width : float
        Full width at half height of the profile's ``rho - rho_min`` (of one pulse when there are copies).
    profile : dict
        :func:`comoving_profile` of the frames (``xi``, ``rho``, ``eps`` when given).
    times, positions : ndarray
        The frames' times and the maximum's unwrapped track.
    dx, duration, n_frames :
    copies : int
        Identical pulses on the period (:func:`pattern_copies`); the tracks are taken on L / copies.
    """

    speed: float
    speed_centre: float
    speed_correlation: float
    position_rms: float
    centre_rms: float
    correlation_rms: float
    agreement: float
    rho_max: float
    rho_min: float
    eps_min: float | None
    eps_max: float | None
    width: float
    profile: dict = field(repr=False)
    times: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    dx: float = 0.0
    duration: float = 0.0
    n_frames: int = 0
    copies: int = 1

    def to_dict(self, profile: bool = False) -> dict:
        """JSON-ready numbers (finite); with ``profile`` also the mean profile's arrays as lists."""
        keys = ("speed", "speed_centre", "speed_correlation", "position_rms", "centre_rms", "correlation_rms",
                "agreement", "rho_max", "rho_min", "eps_min", "eps_max", "width", "dx", "duration", "n_frames",
                "copies")
        out = {k: getattr(self, k) for k in keys}
        if profile:
            out["profile"] = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.profile.items()}
        return out


def _width(xi: np.ndarray, f: np.ndarray) -> float:
    g = f - f.min()
    top = g.max()
    if top <= 0:
        return 0.0
    above = g >= 0.5 * top
    return float(above.sum() * (xi[1] - xi[0]))


def pulse_speed(rho, times, length: float, eps=None) -> PulseSpeed:
    """Measure the speed and mean profile of a pulse from frames of ``rho`` (and ``eps``).

    Parameters
    ----------
    rho : ndarray, shape (n_frames, n)
        Myosin frames on a periodic grid of n cells, at increasing ``times``.
    times : ndarray, shape (n_frames,)
    length : float
        The period L.
    eps : ndarray, shape (n_frames, n), optional
        Strain frames (its profile and extremes are reported).

    Returns
    -------
    PulseSpeed

    Raises
    ------
    InputError
        Fewer than 3 frames or 8 cells, non-finite values, times not increasing.

    Notes
    -----
    The tracks are unambiguous only if the pulse moves less than half the
    pattern's period (L / (2 copies)) between frames; ``agreement`` and the
    rms deviations say whether the three measures agree. Two pulses that are
    not copies of each other (different heights) are not separated: the
    maximum follows the higher one, and its track jumps where their heights
    cross (``position_rms`` of many cells).
    """
    rho, times = _check_frames(rho, times, length)
    fields = {"rho": rho}
    if eps is not None:
        eps = np.asarray(eps, dtype=float)
        if eps.shape != rho.shape or not np.all(np.isfinite(eps)):
            raise InputError(f"eps frames must be finite with the shape of rho {rho.shape}, got {eps.shape}")
        fields["eps"] = eps
    copies = pattern_copies(rho, length)
    period = length / copies
    pos_max = _unwrap(maximum_positions(rho, length) % period, period)
    pos_com = _unwrap(centre_positions(rho, length, copies), period)
    pos_cor = np.concatenate([[0.0], np.cumsum(correlation_steps(rho, length, copies))])
    v_max, rms_max = _fit(times, pos_max)
    v_com, rms_com = _fit(times, pos_com)
    v_cor, rms_cor = _fit(times, pos_cor)
    speeds = np.array([v_max, v_com, v_cor])
    scale = float(np.abs(speeds).max())
    agreement = float(np.ptp(speeds) / scale) if scale > 0 else 0.0
    prof = comoving_profile(fields, pos_max % length, length)
    n = rho.shape[1]
    return PulseSpeed(speed=v_max, speed_centre=v_com, speed_correlation=v_cor, position_rms=rms_max,
                      centre_rms=rms_com, correlation_rms=rms_cor, agreement=agreement,
                      rho_max=float(prof["rho"].max()), rho_min=float(prof["rho"].min()),
                      eps_min=float(prof["eps"].min()) if eps is not None else None,
                      eps_max=float(prof["eps"].max()) if eps is not None else None,
                      width=_width(prof["xi"], prof["rho"]) / copies, profile=prof, times=times,
                      positions=pos_max, dx=length / n, duration=float(times[-1] - times[0]),
                      n_frames=int(rho.shape[0]), copies=copies)


# --- the sweep measure -----------------------------------------------------------------------------------------

def resolve_pulse_numerics(system, scene_num: dict, numerics: dict) -> dict:
    """Every option of the pulse-speed measure filled in and validated.

    Raises
    ------
    InputError
        An unknown option, a non-positive time, a window longer than the run or shorter than 3 frames, a
        target without ``eps`` and ``rho`` fields on a grid.
    """
    if not {"eps", "rho"} <= set(system.field_names) or "length" not in system.values:
        raise InputError(f"the pulse-speed measure needs eps and rho fields on a grid; {system.name} has none")
    for key in numerics:
        if key not in PULSE_NUMERICS:
            raise InputError(f"{key}= is not an option of the pulse-speed measure ({', '.join(PULSE_NUMERICS)})")
    num = {k: v for k, v in numerics.items() if v is not None}
    out = {}
    for name in ("t_total", "t_window", "save_every"):
        value = num.get(name, DEFAULTS[name])
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise InputError(f"{name}={value!r} must be a number") from None
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"{name}={value:g} must be a positive finite number")
        out[name] = value
    base = SimulationSettings.resolve(system, scene_num, t_total=out["t_total"], save_every=out["save_every"],
                                      dt=num.get("dt"), scheme=num.get("scheme"), seed=num.get("seed"))
    out["dt"], out["scheme"], out["seed"] = base.dt, base.scheme, base.seed
    out["save_every"] = whole_steps(out["save_every"], base.dt)[1]
    if out["t_window"] > out["t_total"]:
        raise InputError(f"t_window={out['t_window']:g} is longer than the run t_total={out['t_total']:g}")
    if int(out["t_window"] / out["save_every"] + 1e-9) < 3:
        raise InputError(f"t_window={out['t_window']:g} holds fewer than 3 frames of save_every={out['save_every']:g}")
    return out


def check_pulse_numerics(target: Target, numerics: dict) -> None:
    """Validate a point of the pulse-speed measure (its :class:`~stchaos.run.measures.Measure` check)."""
    resolve_pulse_numerics(target.system, target.numerics, numerics)


@dataclass
class PulseRun:
    """One point of the pulse-speed measure: the measured pulse, or the failure of the run.

    Attributes
    ----------
    pulse : PulseSpeed or None
        None when the integration failed.
    failure : str or None
    numerics, parameters : dict
    simulation : Simulation
        The frames of the measured window.
    wall_s : float
    """

    pulse: PulseSpeed | None
    failure: str | None
    numerics: dict
    parameters: dict
    simulation: object = field(default=None, repr=False)
    wall_s: float = 0.0

    def to_dict(self) -> dict:
        params = {k: (v.item() if hasattr(v, "item") else v) for k, v in self.parameters.items()}
        return {"pulse": None if self.pulse is None else self.pulse.to_dict(), "failure": self.failure,
                "numerics": self.numerics, "parameters": params, "wall_s": self.wall_s}


def measure_pulse_speed(target, params=None, *, t_total=None, t_window=None, save_every=None, dt=None, scheme=None,
                        seed=None, initial_state=None, progress=None) -> PulseRun:
    """Simulate a scene and measure the pulse in the final window ``t_total - t_window .. t_total``.

    Parameters
    ----------
    target : str
        An elastomer scene (name or TOML path).
    params : dict, optional
        Overrides of parameters or scene numerics.
    t_total, t_window, save_every : float, optional
        Run time (default 40), measured window (default 10), frame interval (default 0.02).
    dt, scheme, seed :
        The simulation's numerics (default: the scene's).
    initial_state : ndarray, optional
        Start here (e.g. the last state of the previous point of a continuation).
    progress : callable, optional

    Returns
    -------
    PulseRun
        A failed integration is a result (``failure``), not an exception.
    """
    start = time.perf_counter()
    resolved = resolve_target(target, params)
    num = resolve_pulse_numerics(resolved.system, resolved.numerics,
                                 dict(t_total=t_total, t_window=t_window, save_every=save_every, dt=dt,
                                      scheme=scheme, seed=seed))
    try:
        sim = simulate(target, params, t_total=num["t_total"], save_every=num["save_every"], dt=num["dt"],
                       scheme=num["scheme"], seed=num["seed"], initial_state=initial_state, progress=progress)
    except IntegrationError as err:
        return PulseRun(None, str(err), num, dict(resolved.system.values), getattr(err, "partial", None),
                        time.perf_counter() - start)
    keep = [i for i, t in enumerate(sim.times) if t >= num["t_total"] - num["t_window"] - 1e-9]
    window = Simulation(system=sim.system, scene=sim.scene, parameters=sim.parameters, numerics=dict(sim.numerics),
                        x=sim.x, field_names=sim.field_names, times=[sim.times[i] for i in keep],
                        frames=[sim.frames[i] for i in keep], status=sim.status, wall_s=sim.wall_s,
                        settings=dict(sim.settings))
    f = window.fields()
    pulse = pulse_speed(f["rho"], np.asarray(window.times), float(resolved.system.values["length"]), eps=f["eps"])
    return PulseRun(pulse, None, num, dict(resolved.system.values), window, time.perf_counter() - start)


def _stored_pulse(result) -> tuple[dict, Simulation | None]:
    """What a pulse-speed point's group keeps: the measures as attributes, the window's frames."""
    if result is None:
        return {}, None
    attrs = {"pulse_json": json.dumps(result.to_dict(), allow_nan=False)}
    if result.pulse is not None:
        attrs["speed"] = result.pulse.speed
    return attrs, getattr(result, "simulation", None)


#: the ``pulse-speed`` measure of a sweep point (:mod:`stchaos.run.measures`)
PULSE_SPEED_MEASURE = Measure("pulse-speed", PULSE_NUMERICS, measure_pulse_speed, check_pulse_numerics, "simulate",
                              stored=_stored_pulse)
