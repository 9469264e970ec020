"""Classify the long-time state of a periodic 1-D pattern from its (time, space) fields.

Pure NumPy on plain arrays: the fields of the last part of a run (the
*window*), sampled at a constant interval, on a periodic domain of length L.
:func:`pattern_features` measures what the rules need; :func:`classify`
applies the rules, first that fires wins:

1. **contractile collapse**: the integration failed (a field stopped being
   finite or exceeded the blow-up bound): runaway compression.
2. **homogeneous**: the contrast at the end of the window, the larger of
   ``(max - min) / |mean|`` of the first field (myosin) and ``max - min`` of
   the others (strain), is below :attr:`Thresholds.homogeneous` (1e-3, a
   tenth of the initial noise amplitude 0.01 of the scenes).
3. **rigid states** (constant shape and constant speed): the pattern keeps
   its shape in a co-moving frame, i.e. the relative L2 residual of the best
   rigid shift of the window's first frame onto every later frame is below
   :attr:`Thresholds.shape` (0.1) at every frame, and the displacement
   (consecutive best shifts, unwrapped) deviates from a straight line in time
   by less than :attr:`Thresholds.position_cells` (one grid cell, rms). Then

   * **segregated** (static domains): the net displacement over the window is
     below :attr:`Thresholds.static_cells` (one cell);
   * **wavetrain**: it moves and is spatially periodic, i.e. shifting a frame
     by ``L / m`` maps it onto itself (same relative residual bound) for some
     ``m >= 2`` (the largest such m is the number of wavelengths in L);
   * **travelling pulse**: it moves and has no shorter spatial period (one
     moving structure per period L; the number of myosin domains in it is
     reported).

4. **chaotic**: for the other (time-dependent) states, the largest
   Lyapunov exponent of a short tangent-space run exceeds ``2`` honest
   standard errors (the project's convention for "positive beyond its error
   bar", :data:`analysis.spectrum_measures.POSITIVE_Z`; the honest error is
   the larger of batch means and blocking, :func:`analysis.convergence.diagnose`)
   *and* the apparent exponent ``ln((t_a + T) / t_a) / T`` that a tangent
   vector growing only linearly in time (a neutral direction with phase
   drift, present in every regular time-dependent state with a conserved
   quantity) would show after alignment time ``t_a`` and averaging time
   ``T``, *and* the convergence diagnostics trust the error bar (enough
   independent samples, a blocking plateau or an upper bound, no change of
   regime within the run). Spectra stored without diagnostics (before they
   existed) are judged without the last condition, with a note.
5. **coexistence** (static and moving domains together): some cells are
   occupied by myosin all the time (the field above its space-time mean in at
   least :attr:`Thresholds.occupied` = 98 % of the frames), forming at least
   one run of :attr:`Thresholds.min_domain_cells` cells (a static domain),
   *and* domains detached from every static one (runs above the mean that
   hold no static cell: *free* domains) move: the cells they cover over the
   window are at least :attr:`Thresholds.transient_fraction` (10 %) of the
   system and at least twice their median width (a domain that only blinks
   in place covers its own width; a breathing static domain has no free
   domain at all).
6. **oscillatory**: time-dependent, not rigid, not shown chaotic, and
   recurrent: some later frame returns, up to a rigid shift, to within the
   shape bound of the first frame after having left it by twice that bound
   (a period in a co-moving frame; the period is reported).
7. **irregular**: everything else (time-dependent, not recurrent in the
   window, not shown chaotic: either no spectrum was computed or its largest
   exponent is not positive beyond its error bar).

Best shifts are found on both fields together (each with its spatial mean
removed and scaled by its rms over the window), as the maximum of their
cross-correlation, a trigonometric polynomial in the shift, refined to a
fraction of a cell by Newton's method on that polynomial; the residual then
follows from Parseval's identity. A consecutive shift is taken modulo the
spatial period ``L / m`` (the smallest displacement), so the frames must be
sampled finely enough that a pattern moves less than half its period between
frames (``features.undersampled`` says when the largest shift comes within
10 % of that limit).

References
----------
.. [1] B. Zitova, J. Flusser, "Image registration methods: a survey", Image
   Vision Comput. 21, 977 (2003): registration by the maximum of the
   cross-correlation, refined below the sampling step.
.. [2] G. Benettin, L. Galgani, A. Giorgilli, J.-M. Strelcyn, "Lyapunov
   characteristic exponents for smooth dynamical systems", Meccanica 15, 9
   (1980): the largest exponent from the growth of a tangent vector.
.. [3] H. Flyvbjerg, H. G. Petersen, "Error estimates on averages of
   correlated data", J. Chem. Phys. 91, 461 (1989): the batch-means error
   bar compared with the exponent.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from analysis.domains import domains_in_frame, periodic_runs
from analysis.validation import DataError

#: the classes, in the order of the rules
PHASES = ("contractile collapse", "homogeneous", "segregated", "wavetrain", "travelling pulse", "chaotic",
          "coexistence", "oscillatory", "irregular")


@dataclass(frozen=True)
class Thresholds:
    """The numbers behind the rules (see the module docstring for each rule).

    Attributes
    ----------
    homogeneous : float
        Largest contrast (relative for myosin, absolute for strain) of a homogeneous state.
    shape : float
        Largest relative L2 residual of a rigid shift for "constant shape" (and for spatial periodicity).
    position_cells : float
        Largest rms deviation, in grid cells, of the displacement from constant speed.
    static_cells : float
        Largest net displacement over the window, in grid cells, of a static pattern.
    occupied, empty : float
        Occupancy (fraction of frames above the space-time mean) of a static-domain cell (at least
        ``occupied``) and of an empty cell (at most ``empty``); in between a cell is transient.
    transient_fraction : float
        Fraction of the cells that free (moving) domains must cover beside static ones.
    min_domain_cells : int
        Smallest run of occupied cells counted as a static domain.
    lyapunov_sigmas : float
        Standard errors by which the largest exponent must be positive to be called chaotic.
    """

    homogeneous: float = 1e-3
    shape: float = 0.1
    position_cells: float = 1.0
    static_cells: float = 1.0
    occupied: float = 0.98
    empty: float = 0.02
    transient_fraction: float = 0.1
    min_domain_cells: int = 2
    lyapunov_sigmas: float = 2.0


THRESHOLDS = Thresholds()


@dataclass
class PatternFeatures:
    """What :func:`pattern_features` measures on a window of frames.

    Attributes
    ----------
    n_frames, duration, dx : int, float, float
        Frames in the window, its length in time, the grid spacing.
    contrast_start, contrast_end : float
        Contrast of the first and the last frame (see rule 2).
    growing : bool
        The contrast grew over the window (a homogeneous state still leaving).
    shape_residual : float
        Largest relative residual of the best rigid shift of the first frame onto a later one.
    shape_residual_end : float
        The same for the last frame.
    speed : float
        Least-squares slope of the displacement (length per time; positive: towards larger x).
    displacement_cells : float
        Net displacement over the window from that fit, in cells.
    position_rms_cells : float
        Rms deviation of the displacement from the fitted line, in cells.
    max_step_cells, step_limit_cells : float
        Largest consecutive shift and the limit ``n / (2 m)`` it must stay below.
    undersampled : bool
        ``max_step_cells > 0.9 * step_limit_cells``: the speed may be aliased.
    symmetry : int
        Largest m for which a shift by L/m maps the pattern onto itself (1: none).
    symmetry_residual : float
        The residual of that shift (for m = 1: the smallest over m >= 2).
    n_domains : float
        Median number of myosin domains per frame (runs above half the frame's maximum).
    n_static_domains : int
        Runs of cells occupied all the time (rule 5).
    transient_fraction : float
        Fraction of cells occupied part of the time (between ``empty`` and ``occupied``).
    free_coverage, free_width : float
        Fraction of the cells covered over the window by free domains (runs above the mean holding no
        static cell), and their median width as a fraction of the system (0 without free domains).
    moving_domains : bool
        ``free_coverage >= transient_fraction`` threshold and ``>= 2 free_width`` (rule 5).
    period : float or None
        Recurrence time in a co-moving frame (rule 6): the first return of the profiles to the first
        frame, None if none in the window. It is the period unless the first frame is passed more than
        once per cycle (a breathing amplitude started at its mean value returns after half a period).
    """

    n_frames: int
    duration: float
    dx: float
    contrast_start: float
    contrast_end: float
    growing: bool
    shape_residual: float = float("nan")
    shape_residual_end: float = float("nan")
    speed: float = 0.0
    displacement_cells: float = 0.0
    position_rms_cells: float = 0.0
    max_step_cells: float = 0.0
    step_limit_cells: float = float("nan")
    undersampled: bool = False
    symmetry: int = 1
    symmetry_residual: float = float("nan")
    n_domains: float = 0.0
    n_static_domains: int = 0
    transient_fraction: float = 0.0
    free_coverage: float = 0.0
    free_width: float = 0.0
    moving_domains: bool = False
    period: float | None = None

    def to_dict(self) -> dict:
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in asdict(self).items()}


@dataclass
class Classification:
    """The class of a state, the rule that gave it and why.

    Attributes
    ----------
    phase : str
        One of :data:`PHASES`.
    rule : int
        The rule's number (module docstring).
    reason : str
        One line with the measured numbers the rule compared.
    notes : list of str
        Warnings (an aliased speed, a contrast still growing, an inconclusive exponent).
    """

    phase: str
    rule: int
    reason: str
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"phase": self.phase, "rule": self.rule, "reason": self.reason, "notes": list(self.notes)}


# --- rigid shifts --------------------------------------------------------------------------------------------

def _spectra(frames: np.ndarray) -> np.ndarray:
    """rfft of (T, n_fields, n) frames, the mean and the Nyquist term dropped."""
    F = np.fft.rfft(frames, axis=-1)
    F[..., 0] = 0.0
    if frames.shape[-1] % 2 == 0:
        F[..., -1] = 0.0
    return F


def _weights(n: int, nk: int) -> np.ndarray:
    w = np.full(nk, 2.0)
    w[0] = 1.0
    if n % 2 == 0:
        w[-1] = 1.0
    return w


def _norm2(F: np.ndarray, n: int) -> np.ndarray:
    """Squared L2 norms of the frames behind F (Parseval), summed over fields: shape F.shape[:-2]."""
    w = _weights(n, F.shape[-1])
    return np.sum(w * np.abs(F) ** 2, axis=(-1, -2)) / n


def best_shifts(A: np.ndarray, B: np.ndarray, n: int, limit: float | None = None):
    """Best rigid shifts ``s`` (in cells) with ``B(x) ~ A(x - s dx)`` and their relative residuals.

    Parameters
    ----------
    A, B : ndarray, shape (m, n_fields, n // 2 + 1)
        Spectra (:func:`_spectra`) of the frames to shift and of the targets.
    n : int
        Grid size.
    limit : float, optional
        Search only ``|s| <= limit`` cells (default: every shift).

    Returns
    -------
    shifts : ndarray, shape (m,)
        In ``[-n/2, n/2)`` (or within the limit).
    residual : ndarray, shape (m,)
        ``||B - shift(A)|| / sqrt((||A||^2 + ||B||^2) / 2)`` (0 for two zero frames).
    """
    nk = A.shape[-1]
    w = _weights(n, nk)
    P = np.sum(np.conj(A) * B, axis=-2)  # (m, nk)
    corr = np.fft.irfft(P, n, axis=-1) * n  # S(j) at integer shifts j = 0..n-1
    j = np.arange(n)
    signed = np.where(j >= n - n // 2, j - n, j).astype(float)
    if limit is not None:
        corr = np.where(np.abs(signed)[None, :] <= limit + 1e-9, corr, -np.inf)
    s = signed[np.argmax(corr, axis=-1)]
    theta = 2.0 * np.pi * np.arange(nk) / n
    wP = w * P
    for _ in range(8):  # Newton on S(s) = Re sum_k w_k P_k exp(i theta_k s)
        e = np.exp(1j * np.outer(s, theta))
        d1 = np.real(np.sum(wP * 1j * theta * e, axis=-1))
        d2 = np.real(np.sum(-wP * theta ** 2 * e, axis=-1))
        step = np.where(d2 < 0, -d1 / np.where(d2 < 0, d2, -1.0), 0.0)
        step = np.clip(step, -0.5, 0.5)
        s = s + step
        if np.all(np.abs(step) < 1e-10):
            break
    e = np.exp(1j * np.outer(s, theta))
    S = np.real(np.sum(wP * e, axis=-1)) / n
    na, nb = _norm2(A, n), _norm2(B, n)
    scale = np.sqrt((na + nb) / 2.0)
    res = np.sqrt(np.maximum(na + nb - 2.0 * S, 0.0))
    res = np.where(scale > 0, res / np.where(scale > 0, scale, 1.0), 0.0)
    s = (s + n / 2.0) % n - n / 2.0
    return s, res


def symmetry_number(F: np.ndarray, n: int, tol: float, m_max: int | None = None) -> tuple[int, float]:
    """Largest m >= 2 such that shifting by n/m cells maps the pattern onto itself within ``tol``.

    ``F``: spectra of the frames, shape (T, n_fields, nk); the residual
    ``||f - f(x - L/m)|| / ||f||`` is computed from the time-summed power
    spectrum. Returns ``(m, residual)``; ``(1, smallest residual over m)``
    if no m qualifies.
    """
    nk = F.shape[-1]
    power = _weights(n, nk) * np.sum(np.abs(F) ** 2, axis=(0, 1))
    total = power.sum()
    if total <= 0:
        return 1, float("nan")
    k = np.arange(nk)
    m_max = max(2, n // 4) if m_max is None else m_max
    best_m, best_res, smallest = 1, float("nan"), float("inf")
    for m in range(2, m_max + 1):
        res = math.sqrt(float(np.sum(power * np.abs(1.0 - np.exp(-2j * np.pi * k / m)) ** 2) / total))
        smallest = min(smallest, res)
        if res < tol:
            best_m, best_res = m, res
    return best_m, (best_res if best_m > 1 else smallest)


# --- the features --------------------------------------------------------------------------------------------

def _contrast(fields: list[np.ndarray], i: int) -> float:
    first = fields[0][i]
    mean = abs(float(np.mean(first)))
    values = [float(np.ptp(first)) / mean if mean > 0 else float(np.ptp(first))]
    values += [float(np.ptp(f[i])) for f in fields[1:]]
    return max(values)


def pattern_features(fields, times, length: float, thresholds: Thresholds = THRESHOLDS) -> PatternFeatures:
    """Measure the features of a window of frames that :func:`classify` needs.

    Parameters
    ----------
    fields : sequence of ndarray, each (n_times, n)
        The fields of the window; the first one is the myosin density (the
        domains, occupancy and relative contrast are taken on it), the others
        (the strain) enter the contrast and the rigid shifts.
    times : ndarray, shape (n_times,)
        Equally spaced times of the frames.
    length : float
        Period of the domain.
    thresholds : Thresholds

    Returns
    -------
    PatternFeatures

    Raises
    ------
    DataError
        Fewer than 3 frames, fields of different shapes, non-finite values,
        times not increasing at a constant interval.
    """
    fields = [np.asarray(f, dtype=float) for f in fields]
    times = np.asarray(times, dtype=float)
    if not fields or any(f.ndim != 2 or f.shape != fields[0].shape for f in fields):
        raise DataError("give one or more (time, space) fields of the same shape")
    n_t, n = fields[0].shape
    if n_t < 3 or times.shape != (n_t,):
        raise DataError(f"need at least 3 frames with one time each, got {n_t} frames and {times.size} times")
    if not all(np.all(np.isfinite(f)) for f in fields) or not np.all(np.isfinite(times)):
        raise DataError("the fields hold NaN or inf values")
    steps = np.diff(times)
    if not (np.all(steps > 0) and np.ptp(steps) <= 1e-6 * steps.mean()):
        raise DataError("the frames must be sampled at a constant interval")
    if not (length > 0 and n >= 8):
        raise DataError(f"need a positive length and at least 8 cells, got length {length} and {n} cells")
    dx = length / n
    duration = float(times[-1] - times[0])
    c0, c1 = _contrast(fields, 0), _contrast(fields, -1)
    feat = PatternFeatures(n_frames=n_t, duration=duration, dx=dx, contrast_start=c0, contrast_end=c1,
                           growing=bool(c1 > c0))
    if c1 < thresholds.homogeneous:
        return feat

    # standardised frames (T, n_fields, n): each field's spatial mean removed, scaled by its rms over the window
    stack = []
    for f in fields:
        g = f - f.mean(axis=1, keepdims=True)
        rms = math.sqrt(float(np.mean(g ** 2)))
        stack.append(g / rms if rms > 0 else g)
    frames = np.stack(stack, axis=1)
    F = _spectra(frames)

    m, m_res = symmetry_number(F, n, thresholds.shape)
    feat.symmetry, feat.symmetry_residual = m, m_res

    # rigidity: the first frame shifted onto every frame
    _, res = best_shifts(np.repeat(F[:1], n_t, axis=0), F, n)
    feat.shape_residual = float(res[1:].max())
    feat.shape_residual_end = float(res[-1])

    # displacement: consecutive shifts, each the smallest modulo the period n / m
    limit = n / (2.0 * m)
    steps_cells, _ = best_shifts(F[:-1], F[1:], n, limit=limit)
    pos = np.concatenate([[0.0], np.cumsum(steps_cells)]) * dx
    slope, intercept = np.polyfit(times - times[0], pos, 1)
    feat.speed = float(slope)
    feat.displacement_cells = float(slope * duration / dx)
    feat.position_rms_cells = float(np.sqrt(np.mean((pos - (slope * (times - times[0]) + intercept)) ** 2)) / dx)
    feat.max_step_cells = float(np.abs(steps_cells).max())
    feat.step_limit_cells = float(limit)
    feat.undersampled = bool(feat.max_step_cells > 0.9 * limit)

    # recurrence in a co-moving frame: back within the shape bound after leaving by twice it
    left = np.flatnonzero(res > 2.0 * thresholds.shape)
    if left.size:
        back = np.flatnonzero((res < thresholds.shape) & (np.arange(n_t) > left[0]))
        if back.size:
            # the best return: the deepest minimum of the residual after leaving, before leaving again
            seg_end = left[left > back[0]]
            stop = seg_end[0] if seg_end.size else n_t
            j = back[0] + int(np.argmin(res[back[0]:stop]))
            feat.period = float(times[j] - times[0])

    rho = fields[0]
    feat.n_domains = float(np.median([len(domains_in_frame(row, 0.5)) for row in rho]))
    occupancy = np.mean(rho > rho.mean(), axis=0)
    static = occupancy >= thresholds.occupied
    feat.transient_fraction = float(np.mean((occupancy > thresholds.empty) & (occupancy < thresholds.occupied)))
    feat.n_static_domains = sum(len(run) >= thresholds.min_domain_cells for run in periodic_runs(static))
    covered, widths = np.zeros(n, dtype=bool), []
    for row in rho > rho.mean():
        for run in periodic_runs(row):
            if not static[run].any():
                covered[run] = True
                widths.append(run.size / n)
    feat.free_coverage = float(covered.mean())
    feat.free_width = float(np.median(widths)) if widths else 0.0
    feat.moving_domains = bool(widths and feat.free_coverage >= thresholds.transient_fraction
                               and feat.free_coverage >= 2.0 * feat.free_width)
    return feat


# --- the rules -----------------------------------------------------------------------------------------------

def linear_growth_floor(t_align: float, t_average: float) -> float:
    """Apparent exponent ``ln((t_a + T) / t_a) / T`` of a tangent vector whose norm grows linearly in time.

    A regular time-dependent state with a neutral direction coupled to a
    conserved quantity (a phase that drifts at a rate set by the conserved
    mean strain) makes the tangent vector grow like ``t``; averaged over
    ``[t_a, t_a + T]`` after an alignment time ``t_a``, its local exponents
    give this positive value, which a chaotic exponent must exceed.
    """
    if not (t_align > 0 and t_average > 0):
        raise DataError(f"need a positive alignment and averaging time, got {t_align} and {t_average}")
    return math.log((t_align + t_average) / t_align) / t_average


def beyond_bar(exponent: float, stderr: float, t_align: float, t_average: float,
               thresholds: Thresholds = THRESHOLDS) -> bool:
    """Whether a largest exponent lies beyond ``lyapunov_sigmas`` standard errors and the linear-growth floor."""
    return bool(exponent > thresholds.lyapunov_sigmas * stderr
                and exponent > linear_growth_floor(t_align, t_average))


def lyapunov_verdict(exponent: float, stderr: float, t_align: float, t_average: float,
                     thresholds: Thresholds = THRESHOLDS, trustworthy: bool | None = None,
                     reasons=()) -> tuple[bool, str]:
    """Rule 4: ``(chaotic, explanation)`` for a largest exponent and its (honest) standard error.

    ``trustworthy`` is the verdict of the convergence diagnostics on the
    error bar (:attr:`analysis.convergence.Convergence.trustworthy`, with
    its ``reasons``); None where none were made (then the rule ignores it).
    """
    floor = linear_growth_floor(t_align, t_average)
    bar = thresholds.lyapunov_sigmas * stderr
    text = (f"lambda1 = {exponent:.4g} +- {stderr:.2g} (T = {t_average:g}), "
            f"{thresholds.lyapunov_sigmas:g} standard errors {bar:.2g}, linear-growth floor {floor:.2g}")
    if trustworthy is False:
        text += "; error bar not trustworthy: " + ("; ".join(reasons) if reasons else "see the diagnostics")
    elif trustworthy is None:
        text += "; error bar not checked by convergence diagnostics"
    return beyond_bar(exponent, stderr, t_align, t_average, thresholds) and trustworthy is not False, text


def needs_spectrum(features: PatternFeatures, thresholds: Thresholds = THRESHOLDS) -> bool:
    """Whether rule 4 is reached: patterned and not rigid (the state is time-dependent in every frame)."""
    if features.contrast_end < thresholds.homogeneous:
        return False
    return not _rigid(features, thresholds)


def _rigid(f: PatternFeatures, th: Thresholds) -> bool:
    return bool(f.shape_residual < th.shape and f.position_rms_cells < th.position_cells)


def classify(features: PatternFeatures | None, *, failure: str | None = None, lyapunov: dict | None = None,
             thresholds: Thresholds = THRESHOLDS) -> Classification:
    """Apply the rules of the module docstring, first that fires wins.

    Parameters
    ----------
    features : PatternFeatures or None
        Of the window (None only with ``failure``).
    failure : str, optional
        The message of a failed integration (rule 1).
    lyapunov : dict, optional
        ``{"exponent", "stderr", "t_align", "t_average"}`` of the largest
        exponent computed from the end of the window (rule 4), ``stderr``
        the honest error, and optionally ``"trustworthy"`` and
        ``"convergence_reasons"`` of the convergence diagnostics; without it
        rule 4 cannot fire.
    thresholds : Thresholds

    Returns
    -------
    Classification
    """
    th = thresholds
    if failure is not None:
        return Classification("contractile collapse", 1, f"the integration failed: {failure}")
    if features is None:
        raise DataError("give the features of the window (or a failure)")
    f = features
    notes = []
    if f.undersampled:
        notes.append(f"the largest shift between frames ({f.max_step_cells:.3g} cells) is near the limit "
                     f"{f.step_limit_cells:.3g}: the speed may be aliased; save frames more often")
    if f.contrast_end < th.homogeneous:
        if f.growing:
            notes.append(f"the contrast grew over the window ({f.contrast_start:.2g} -> {f.contrast_end:.2g}): "
                         "a longer run may leave the homogeneous state")
        return Classification("homogeneous", 2, f"contrast {f.contrast_end:.2g} < {th.homogeneous:g}", notes)
    shape = (f"shape residual {f.shape_residual:.3g} (bound {th.shape:g}), position rms "
             f"{f.position_rms_cells:.3g} cells (bound {th.position_cells:g})")
    if _rigid(f, th):
        if abs(f.displacement_cells) < th.static_cells:
            return Classification("segregated", 3, f"{shape}; displacement {f.displacement_cells:.3g} cells "
                                                   f"< {th.static_cells:g}: static, {f.n_domains:g} domains", notes)
        moving = f"{shape}; speed {f.speed:.4g} ({f.displacement_cells:.3g} cells over the window)"
        if f.symmetry >= 2:
            return Classification("wavetrain", 3, f"{moving}; period L/{f.symmetry} "
                                                  f"(residual {f.symmetry_residual:.2g})", notes)
        return Classification("travelling pulse", 3, f"{moving}; no shorter spatial period, "
                                                     f"{f.n_domains:g} domains", notes)
    lyap_text = "no spectrum computed"
    if lyapunov is not None:
        chaotic, lyap_text = lyapunov_verdict(lyapunov["exponent"], lyapunov["stderr"], lyapunov["t_align"],
                                              lyapunov["t_average"], th, lyapunov.get("trustworthy"),
                                              lyapunov.get("convergence_reasons") or ())
        if chaotic:
            return Classification("chaotic", 4, f"{lyap_text}; {shape}", notes)
        if lyapunov["exponent"] > 0:
            beyond = beyond_bar(lyapunov["exponent"], lyapunov["stderr"], lyapunov["t_align"], lyapunov["t_average"],
                                th)
            why = ("beyond its error bar and the floor, but the error bar is not trustworthy" if beyond
                   else "not beyond its error bar and the floor")
            notes.append(f"lambda1 is positive, {why}: {lyap_text}")
    if f.n_static_domains >= 1 and f.moving_domains:
        return Classification("coexistence", 5, f"{f.n_static_domains} static domains; free domains cover "
                                                f"{f.free_coverage:.2f} of the cells (>= {th.transient_fraction:g} "
                                                f"and twice their width {f.free_width:.2f}); {lyap_text}", notes)
    if f.period is not None:
        return Classification("oscillatory", 6, f"{shape}; recurs after {f.period:.4g} in a co-moving frame; "
                                                f"{lyap_text}", notes)
    return Classification("irregular", 7, f"{shape}; no recurrence in the window; {lyap_text}", notes)
