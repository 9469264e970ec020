"""Bifurcation diagrams of built-in systems: maxima, largest exponent, Hopf points.

For each value of one parameter, :func:`bifurcation_diagram` integrates the
system from several seeded initial states: a transient, then a recording
phase that collects the local maxima of one state variable (maps: every
iterate, the orbit diagram), then the largest Lyapunov exponent along the
same orbit by the lower-tier QR engine (one prebuilt stepper per value; the
compiled kernels are shared by every value, nothing is recompiled). A run
whose state becomes non-finite or larger than ``runaway_threshold`` is
reported as a runaway, never as numbers. The exponent's error bar is the
honest one of :func:`analysis.convergence.diagnose` (the larger of batch
means and blocking), and an exponent counts as positive only when it
exceeds :data:`analysis.spectrum_measures.POSITIVE_Z` such errors *and* the
diagnostics trust them: a limit cycle's exponent, whose local exponents
never decorrelate, is not called positive.

Independently of the orbits, the eigenvalues of the Jacobian at the origin
(the NumPy ``jacobian_reference``; only when the origin is a fixed point)
locate where eigenvalues cross the imaginary axis: each complex pair that
crosses is a Hopf point, located by bisection, with the period at onset
``2 pi / |Im lambda|``.

References
----------
.. [1] Yu. A. Kuznetsov, *Elements of Applied Bifurcation Theory*, 3rd ed.,
   Springer (2004), Sect. 3.4: the Andronov-Hopf bifurcation (a complex pair
   crossing the imaginary axis; the period at onset is ``2 pi / omega``).
.. [2] G. Benettin et al., Meccanica 15 (1980): the largest exponent from the
   growth of one tangent vector, renormalised at every QR interval.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from threadpoolctl import threadpool_limits

from analysis.convergence import diagnose
from analysis.spectrum_measures import count_positive
from solvers.lyapunov import lyapunov_spectrum as _engine
from solvers.schemes import IntegrationError, make_stepper

from stchaos.errors import InputError
from stchaos.run.settings import check_qr_intervals, checked_dt, qr_steps
from stchaos.models.systems import SYSTEMS, System, get_system

#: default number of steps between two samples of the observable (flows)
SAMPLE_EVERY = 1
#: maxima kept per initial state (the last ones)
MAX_MAXIMA = 400


@dataclass
class HopfPoint:
    """A complex pair of the Jacobian at the origin crossing the imaginary axis."""

    value: float
    period: float  # 2 pi / |Im lambda| at the crossing
    frequency: float  # |Im lambda|
    direction: str  # "loses stability" (Re lambda grows through 0 as the parameter grows) or "gains stability"
    unstable_below: int  # eigenvalues with Re > 0 just below the crossing
    unstable_above: int

    def to_dict(self) -> dict:
        return dict(value=self.value, period=self.period, frequency=self.frequency, direction=self.direction,
                    unstable_below=self.unstable_below, unstable_above=self.unstable_above)


@dataclass
class OrbitRecord:
    """What one initial state did at one parameter value."""

    status: str  # "oscillation", "fixed point", "runaway"
    maxima: np.ndarray  # local maxima of the observable (maps: iterates), the last MAX_MAXIMA
    n_distinct: int  # distinct maxima (clusters); 0 for a fixed point
    final: float | None  # observable at the end of the recording (None for a runaway)
    exponent: float | None
    stderr: float | None  # the honest error (analysis.convergence.diagnose)
    detail: str = ""  # for a runaway: when and how
    trustworthy: bool | None = None  # whether the convergence diagnostics trust the error bar (None: no exponent)
    reasons: list = field(default_factory=list)  # why not

    @property
    def positive(self) -> bool | None:
        """Positive beyond POSITIVE_Z honest errors and trusted (None without an exponent)."""
        if self.exponent is None:
            return None
        return bool(self.trustworthy and count_positive([self.exponent], [self.stderr]) == 1)

    def to_dict(self) -> dict:
        return dict(status=self.status, maxima=self.maxima.tolist(), n_distinct=self.n_distinct,
                    final=self.final, exponent=self.exponent, stderr=self.stderr, detail=self.detail,
                    trustworthy=self.trustworthy, positive=self.positive, reasons=list(self.reasons))


@dataclass
class BifurcationResult:
    """A one-parameter bifurcation diagram.

    Attributes
    ----------
    system, parameter, observable : str
    values : ndarray
        The parameter values.
    parameters : dict
        The other parameters (defaults included).
    orbits : list of list of OrbitRecord
        ``orbits[i][j]``: value ``i``, initial state ``j``.
    hopf : list of HopfPoint
        Complex pairs of the Jacobian at the origin crossing the imaginary
        axis inside the range (empty when the origin is not a fixed point).
    real_crossings : list of dict
        Real eigenvalues crossing zero (``value``, ``direction``).
    origin_fixed_point : bool
        Whether the origin is a fixed point (``|f(0)| <= 1e-12``).
    origin_leading_real : ndarray
        Largest real part of the eigenvalues at the origin, per value (NaN,
        and None in JSON, when the origin is not a fixed point).
    numerics : dict
    wall_s : float
    """

    system: str
    parameter: str
    observable: str
    values: np.ndarray
    parameters: dict
    orbits: list
    hopf: list
    real_crossings: list
    origin_fixed_point: bool
    origin_leading_real: np.ndarray
    numerics: dict
    wall_s: float = 0.0
    is_map: bool = field(default=False)

    @property
    def runaway(self) -> np.ndarray:
        """Per value: did any initial state run away?"""
        return np.array([any(o.status == "runaway" for o in row) for row in self.orbits])

    @property
    def maxima(self) -> list:
        """Per value: the maxima of every initial state that did not run away, concatenated."""
        return [np.concatenate([o.maxima for o in row] + [np.empty(0)]) for row in self.orbits]

    def _best(self, i):
        done = [o for o in self.orbits[i] if o.exponent is not None]
        return max(done, key=lambda o: o.exponent) if done else None

    @property
    def max_exponent(self) -> list:
        """Per value: the largest exponent over the initial states (None if none finished)."""
        return [None if (b := self._best(i)) is None else b.exponent for i in range(len(self.values))]

    @property
    def max_exponent_stderr(self) -> list:
        return [None if (b := self._best(i)) is None else b.stderr for i in range(len(self.values))]

    @property
    def chaotic(self) -> list:
        """Per value: whether some initial state has a positive, trusted largest exponent (None if none finished)."""
        out = []
        for row in self.orbits:
            done = [o.positive for o in row if o.exponent is not None]
            out.append(any(done) if done else None)
        return out

    def to_dict(self) -> dict:
        """The JSON object of ``stchaos bifurcation --json``."""
        return {
            "system": self.system,
            "parameter": self.parameter,
            "observable": self.observable,
            "values": self.values.tolist(),
            "parameters": self.parameters,
            "maxima": [m.tolist() for m in self.maxima],
            "n_distinct_maxima": [[o.n_distinct for o in row] for row in self.orbits],
            "status": [[o.status for o in row] for row in self.orbits],
            "final": [[o.final for o in row] for row in self.orbits],
            "max_exponent": self.max_exponent,
            "max_exponent_stderr": self.max_exponent_stderr,
            "exponents": [[o.exponent for o in row] for row in self.orbits],
            "exponent_stderr": [[o.stderr for o in row] for row in self.orbits],
            "exponent_trustworthy": [[o.trustworthy for o in row] for row in self.orbits],
            "exponent_positive": [[o.positive for o in row] for row in self.orbits],
            "exponent_reasons": [[list(o.reasons) for o in row] for row in self.orbits],
            "chaotic": self.chaotic,
            "runaway": self.runaway.tolist(),
            "runaway_detail": [[o.detail for o in row if o.status == "runaway"] for row in self.orbits],
            "hopf": [h.to_dict() for h in self.hopf],
            "real_crossings": self.real_crossings,
            "origin_fixed_point": self.origin_fixed_point,
            "origin_leading_real": [float(x) if np.isfinite(x) else None for x in self.origin_leading_real],
            "numerics": self.numerics,
            "wall_s": self.wall_s,
        }


# --------------------------------------------------------------------------
# parameter ranges and observables


def observable_index(system: System, observable: str | None) -> tuple[int, str]:
    """Index and name of ``observable`` (a state name or ``y<i>``; default the first)."""
    names = system.state_names
    if observable is None:
        return 0, names[0]
    if observable in names:
        return names.index(observable), observable
    if observable.startswith("y") and observable[1:].isdigit() and int(observable[1:]) < system.dim:
        return int(observable[1:]), observable
    shown = ", ".join(names) if len(names) <= 12 else f"{names[0]}, ..., {names[-1]}"
    raise InputError(f"unknown observable '{observable}' for {system.name}; state variables: {shown} (or y0..y{system.dim - 1})")


# --------------------------------------------------------------------------
# linear stability of the origin


def _origin_spectrum(spec, fixed: dict, name: str, value: float) -> np.ndarray:
    system = spec.build({**fixed, name: value})
    return np.linalg.eigvals(system.jacobian_reference(np.zeros(system.dim)))


def origin_is_fixed_point(system: System, tol: float = 1e-12) -> bool:
    """Whether ``f(0) = 0`` (flows) or ``F(0) = 0`` (maps), to ``tol`` (checked at the first value)."""
    f = system.rhs_reference(np.zeros(system.dim))
    return bool(np.all(np.abs(f) <= tol))


def _n_unstable(ev):
    return int(np.sum(ev.real > 0.0))


def stability_crossings(spec, fixed: dict, name: str, values: np.ndarray, *, refine: int = 8, xtol: float = 1e-10):
    """Where eigenvalues of the Jacobian at the origin cross the imaginary axis.

    The number of eigenvalues with positive real part is evaluated on the
    grid ``values`` refined ``refine`` times; each change is bisected to
    ``xtol`` (relative). Where the critical eigenvalue (the one with the
    smallest ``|Re|`` there) is complex, the change is a Hopf point; where it
    is real, a real crossing, reported separately. Flows and real-valued
    parameters only (maps and integer parameters return no crossings).

    Returns
    -------
    hopf : list of HopfPoint
    real : list of dict
    leading : ndarray
        Largest real part of the spectrum at each of ``values``.
    """
    leading = np.array([np.max(_origin_spectrum(spec, fixed, name, v).real) for v in values])
    hopf, real = [], []
    kind = {p.name: p.kind for p in spec.params}[name]
    if spec.kind == "map" or kind is not float or len(values) < 2:
        return hopf, real, leading
    grid = np.unique(np.concatenate([np.linspace(a, b, refine + 1) for a, b in zip(values[:-1], values[1:])]))
    counts = [_n_unstable(_origin_spectrum(spec, fixed, name, v)) for v in grid]
    for a, b, ca, cb in zip(grid[:-1], grid[1:], counts[:-1], counts[1:]):
        if ca == cb:
            continue
        lo, hi = a, b
        while hi - lo > xtol * max(1.0, abs(lo)):
            mid = 0.5 * (lo + hi)
            if _n_unstable(_origin_spectrum(spec, fixed, name, mid)) == ca:
                lo = mid
            else:
                hi = mid
        at = 0.5 * (lo + hi)
        ev = _origin_spectrum(spec, fixed, name, at)
        crit = ev[np.argmin(np.abs(ev.real))]
        direction = "loses stability" if cb > ca else "gains stability"
        if abs(crit.imag) > 1e-9 * max(1.0, abs(crit)):
            hopf.append(HopfPoint(value=float(at), period=float(2 * math.pi / abs(crit.imag)),
                                  frequency=float(abs(crit.imag)), direction=direction,
                                  unstable_below=int(ca), unstable_above=int(cb)))
        else:
            real.append(dict(value=float(at), direction=direction, unstable_below=int(ca), unstable_above=int(cb)))
    return hopf, real, leading


# --------------------------------------------------------------------------
# orbits


#: inverse Vandermonde matrix of the offsets -2..2 (coefficients of the quartic through 5 samples)
_QUARTIC = np.linalg.inv(np.vander(np.arange(-2.0, 3.0), 5, increasing=True))


def local_maxima(x: np.ndarray) -> np.ndarray:
    """Local maxima of the equally spaced samples ``x``, refined by a quartic.

    A sample larger than its neighbours (not at the two ends) marks a
    maximum; the quartic through it and two samples on each side is
    maximised by Newton's method from the parabola's vertex. For a sinusoid
    sampled 20 times a period the peak values spread over 1.5e-4 of the
    amplitude (1.7e-3 with the three-point parabola; 40 samples: 5e-6).
    """
    x = np.asarray(x, dtype=float)
    if x.size < 5:
        return np.empty(0)
    mid = x[2:-2]
    idx = np.nonzero((mid > x[1:-3]) & (mid >= x[3:-1]))[0] + 2
    S = np.stack([x[idx + o] for o in (-2, -1, 0, 1, 2)], axis=1)
    C = S @ _QUARTIC.T
    a, b, c = S[:, 1], S[:, 2], S[:, 3]
    curv = a - 2 * b + c
    u = np.where(curv < 0, 0.5 * (a - c) / np.where(curv < 0, curv, -1.0), 0.0)
    for _ in range(8):
        d1 = C[:, 1] + 2 * C[:, 2] * u + 3 * C[:, 3] * u**2 + 4 * C[:, 4] * u**3
        d2 = 2 * C[:, 2] + 6 * C[:, 3] * u + 12 * C[:, 4] * u**2
        u = np.clip(u - np.where(d2 < 0, d1 / np.where(d2 < 0, d2, -1.0), 0.0), -1.0, 1.0)
    return np.maximum(b, C[:, 0] + C[:, 1] * u + C[:, 2] * u**2 + C[:, 3] * u**3 + C[:, 4] * u**4)


def count_distinct(maxima: np.ndarray, scale: float, rel_tol: float = 1e-3) -> int:
    """Number of clusters of ``maxima`` separated by more than ``rel_tol * scale``."""
    if maxima.size == 0:
        return 0
    gaps = np.diff(np.sort(maxima))
    return int(1 + np.sum(gaps > rel_tol * max(scale, 1e-12)))


def _follow(stepper, y, n_samples, every, index, threshold):
    """Advance ``y`` through ``n_samples`` samples.

    Returns the samples of ``y[index]``, the largest range of any state
    component over them, and a failure message ('' if none).
    """
    samples = np.empty(n_samples)
    lo, hi = y.copy(), y.copy()
    for s in range(n_samples):
        if stepper.advance(y, every) < every or not np.all(np.isfinite(y)):
            return samples[:s], 0.0, "the state became non-finite"
        if np.max(np.abs(y)) > threshold:
            return samples[:s], 0.0, f"|state| exceeded {threshold:g}"
        samples[s] = y[index]
        np.minimum(lo, y, out=lo)
        np.maximum(hi, y, out=hi)
    return samples, float(np.max(hi - lo)), ""


def bifurcation_diagram(
    system: str,
    vary: str,
    values,
    params: dict | None = None,
    *,
    observable: str | None = None,
    n_initial: int = 3,
    seed: int = 0,
    init_scale: float = 1.0,
    continuation: bool = False,
    dt: float | None = None,
    t_transient: float | None = None,
    t_record: float | None = None,
    t_lyapunov: float | None = None,
    sample_every: int | None = None,
    runaway_threshold: float = 1e6,
    progress: Callable[[str, float, float], None] | None = None,
) -> BifurcationResult:
    """Maxima, largest exponent and Hopf points of ``system`` along one parameter.

    Parameters
    ----------
    system : str
        A built-in system name.
    vary : str
        The parameter to vary.
    values : array_like
        Its values (e.g. from :func:`value_range`).
    params : dict, optional
        Overrides of the other parameters.
    observable : str, optional
        State variable whose local maxima are recorded (default: the first).
    n_initial : int
        Initial states per value, drawn from the system's seeded
        ``initial_state`` and multiplied by ``init_scale``.
    seed : int
        Seeds the initial states (the same at every value) and tangent vectors.
    continuation : bool
        Start each value after the first from the final states of the
        previous one (follows branches; a runaway restarts from a fresh draw).
    dt, t_transient : float, optional
        Step and state transient (default: the system's).
    t_record : float, optional
        Recording time for the maxima (default: half the transient; maps:
        200 iterations).
    t_lyapunov : float, optional
        Averaging time of the largest exponent (default: a quarter of the
        system's ``t_total``); 0 skips the exponents.
    sample_every : int, optional
        Steps between samples of the observable (flows; default 1); each
        maximum is refined by a quartic through five samples.
    runaway_threshold : float
        A state with a component beyond this is a runaway.
    progress : callable, optional
        ``progress(phase, done, total)``.

    Returns
    -------
    BifurcationResult

    Raises
    ------
    InputError
        Unknown system, parameter or observable; bad numerics.
    """
    start = time.perf_counter()
    if system not in SYSTEMS:
        get_system(system)  # raises the standard message
    spec = SYSTEMS[system]
    fixed = dict(params or {})
    known = [p.name for p in spec.params]
    if vary not in known:
        raise InputError(f"unknown parameter '{vary}' for {system}; known: {', '.join(known)}")
    if vary in fixed:
        raise InputError(f"parameter '{vary}' is varied; it cannot also be set")
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or values.size == 0:
        raise InputError("need at least one parameter value")
    base = spec.build({**fixed, vary: values[0]})  # validates everything
    index, obs_name = observable_index(base, observable)
    is_map = base.kernels.kind == "map"
    num = spec.numerics
    if int(n_initial) != n_initial or n_initial < 1:
        raise InputError(f"the number of initial states must be a positive integer, got {n_initial}")
    n_initial = int(n_initial)
    for label, x in (("init-scale", init_scale), ("runaway threshold", runaway_threshold)):
        if not (math.isfinite(x) and x > 0):
            raise InputError(f"{label} must be a positive finite number, got {x:g}")
    dt = checked_dt(base, dt)
    t_transient = num.t_transient if t_transient is None else float(t_transient)
    t_record = (200.0 if is_map else 0.5 * t_transient) if t_record is None else float(t_record)
    t_lyapunov = 0.25 * num.t_total if t_lyapunov is None else float(t_lyapunov)
    for label, x in (("t-transient", t_transient), ("t-record", t_record), ("t-lyapunov", t_lyapunov)):
        if not (math.isfinite(x) and x >= 0):
            raise InputError(f"{label} must be a non-negative finite time, got {x:g}")
    every = 1 if is_map else (SAMPLE_EVERY if sample_every is None else int(sample_every))
    if every < 1:
        raise InputError(f"sample-every must be a positive number of steps, got {sample_every}")
    n_transient = int(round(t_transient / dt))
    n_samples = int(round(t_record / (every * dt)))
    if n_samples < 3:
        raise InputError(f"t-record {t_record:g} holds fewer than 3 samples of {every * dt:g}; record longer")
    qr_every = qr_steps(base, dt)
    if t_lyapunov > 0:
        check_qr_intervals("t_lyapunov", t_lyapunov, qr_every * dt)
    numerics = dict(scheme=num.scheme, dt=dt, t_transient=t_transient, t_record=t_record, t_lyapunov=t_lyapunov,
                    qr_every=qr_every, sample_every=every, n_initial=n_initial, seed=int(seed),
                    init_scale=init_scale, continuation=bool(continuation), runaway_threshold=runaway_threshold,
                    maxima_kept=MAX_MAXIMA, distinct_tolerance="1e-3 of the observable's range")

    origin_fixed = origin_is_fixed_point(base)
    if origin_fixed:
        hopf, real, leading = stability_crossings(spec, fixed, vary, values)
    else:
        hopf, real, leading = [], [], np.full(values.size, np.nan)

    def fresh(system, j):
        rng = np.random.default_rng([int(seed), j])
        return init_scale * system.initial_state(rng)

    orbits, previous = [], [None] * n_initial
    total = values.size * n_initial
    with threadpool_limits(limits=1):
        for i, value in enumerate(values):
            sys_i = spec.build({**fixed, vary: value})
            try:
                stepper = make_stepper(num.scheme, sys_i.kernels, dt)
            except ValueError as err:
                raise InputError(str(err)) from None
            row = []
            for j in range(n_initial):
                carry = continuation and previous[j] is not None and previous[j].size == sys_i.dim
                y = previous[j] if carry else fresh(sys_i, j)
                y = np.ascontiguousarray(y, dtype=np.float64).copy()
                rec = _orbit(stepper, y, n_transient, n_samples, every, index, runaway_threshold, dt, is_map,
                             t_lyapunov, qr_every, np.random.default_rng([int(seed), j, 1]))
                row.append(rec)
                previous[j] = None if rec.status == "runaway" else y
                if progress:
                    progress("bifurcation", i * n_initial + j + 1, total)
            orbits.append(row)

    return BifurcationResult(
        system=system, parameter=vary, observable=obs_name, values=values,
        parameters={k: v for k, v in base.values.items() if k != vary}, orbits=orbits, hopf=hopf,
        real_crossings=real, origin_fixed_point=origin_fixed, origin_leading_real=leading, numerics=numerics,
        wall_s=time.perf_counter() - start, is_map=is_map,
    )


def _orbit(stepper, y, n_transient, n_samples, every, index, threshold, dt, is_map, t_lyapunov, qr_every, rng):
    """Transient, recording and largest exponent from ``y`` (updated in place)."""

    def runaway(phase, t, why):
        return OrbitRecord("runaway", np.empty(0), 0, None, None, None, f"{why} during the {phase} at t={t:.6g}")

    chunk = max(1, min(n_transient, 1000))
    done = 0
    while done < n_transient:
        step = min(chunk, n_transient - done)
        if stepper.advance(y, step) < step or not np.all(np.isfinite(y)):
            return runaway("transient", (done + step) * dt, "the state became non-finite")
        if np.max(np.abs(y)) > threshold:
            return runaway("transient", (done + step) * dt, f"|state| exceeded {threshold:g}")
        done += step
    samples, state_span, why = _follow(stepper, y, n_samples, every, index, threshold)
    if why:
        return runaway("recording", n_transient * dt + samples.size * every * dt, why)
    span = float(np.max(samples) - np.min(samples))
    # steady: no state component moves by more than 1e-6 (relative) over the recording
    steady = state_span <= 1e-6 * max(1.0, float(np.max(np.abs(y))))
    status = "fixed point" if steady else "oscillation"
    if steady:
        maxima = np.empty(0)
    elif is_map:
        maxima = samples[-MAX_MAXIMA:].copy()
    else:
        maxima = local_maxima(samples)[-MAX_MAXIMA:]
    n_distinct = count_distinct(maxima, span)
    exponent = stderr = None
    if t_lyapunov > 0:
        try:
            res = _engine(stepper, y, 1, t_total=t_lyapunov, t_align=min(t_lyapunov, 10 * qr_every * dt),
                          qr_every=qr_every, rng=rng)
        except IntegrationError as err:
            return runaway("exponent", n_transient * dt + n_samples * every * dt + err.time, "the integration became non-finite")
        if not np.all(np.isfinite(res.state)) or np.max(np.abs(res.state)) > threshold:
            return runaway("exponent", n_transient * dt + n_samples * every * dt + t_lyapunov, f"|state| exceeded {threshold:g}")
        y[:] = res.state
        conv = diagnose(res.local_exponents, res.interval_time, time_keyword="t_lyapunov")
        exponent, stderr = float(res.exponents[0]), float(conv.stderr[0])
        return OrbitRecord(status, maxima, n_distinct, float(samples[-1]), exponent, stderr,
                           trustworthy=conv.trustworthy, reasons=list(conv.reasons))
    return OrbitRecord(status, maxima, n_distinct, float(samples[-1]), exponent, stderr)
