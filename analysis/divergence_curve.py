"""The mean log-divergence curve shared by Rosenstein's and Kantz's estimators.

Both estimators follow pairs of delay vectors ``(X_i, X_j)`` for ``k``
steps and average a logarithm of their distance over reference points
``i``: a curve ``y(k)`` whose slope in its linear region, divided by the
sampling interval, estimates the largest exponent. They differ only in
which neighbours ``j`` a reference point has and how their distances are
averaged (:mod:`analysis.rosenstein`: the nearest neighbour;
:mod:`analysis.kantz`: every neighbour inside a radius). What they share
lives here:

- :func:`prepare`: checks, embedding, Theiler window, first horizon;
- :class:`PairDistances` and :func:`batch_sum`: the distances of pairs
  followed forward and their sums per batch of reference points;
- :func:`plateau_level`, :func:`is_saturated`, :func:`follow`: the
  automatic horizon (doubled until the curve saturates);
- :func:`fit_curve`: the linear region (:func:`analysis.line_fits.linear_region`),
  the fitted line and the error bar from per-batch slopes;
- :func:`largest_exponent`: the :class:`LargestExponentResult` of a curve;
- :func:`add_embedding_systematic`: the spread over neighbouring embeddings.

The stated uncertainty includes the choices (Kantz & Schreiber 2004,
Sect. 5.3: "the exponent is only as good as the scaling region"):

- statistical: the spread of the slopes of :data:`N_BATCHES` curves, each
  from a contiguous block of reference points, over the same region;
- systematic, fit region: the RMS deviation from the exponent of the slopes
  over the region's first half, middle half and last half (a curve that is
  a straight line gives the same slope on each; a curved one does not);
- systematic, embedding: the RMS deviation from the exponent of the
  estimates at the neighbouring embeddings :func:`neighbouring_embeddings`
  (``dim + 1``; twice and half the delay), with the same Theiler window and
  horizon, each with its own fit region (or the same given one);
- systematic, the estimator's own choices (Kantz: the radius, half and
  twice it): the RMS deviation likewise (:func:`add_systematic`);
- ``uncertainty``: the root sum of squares of all parts (independent
  sources); ``interval``: ``exponent +- 2 uncertainty`` (about 95 %, the
  rule :func:`analysis.spectrum_measures.count_positive` uses).

A fit whose line explains less than :data:`R2_MIN` of the curve's variance
in its region is flagged in :attr:`LargestExponentResult.warnings`, also
when the region was given.

The series is standardised first (:func:`analysis.validation.standardised`,
one factor for all channels), so any units give the same exponent; the
curve and the levels are reported in the units of the series.

References
----------
.. [1] M. T. Rosenstein, J. J. Collins, C. J. De Luca, Physica D 65, 117 (1993).
.. [2] H. Kantz, Phys. Lett. A 185, 77 (1994).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from analysis.embedding import Embedding, embed, mean_period
from analysis.line_fits import LinearFit, linear_fit, linear_region
from analysis.spectrum_measures import POSITIVE_Z
from analysis.validation import (DataError, EstimatorFailure, as_multivariate, check_int, check_positive,
                                 standardised)

#: Number of contiguous batches of reference points for the error bar.
N_BATCHES = 10
#: First horizon tried when the horizon is automatic (doubled until the curve saturates).
HORIZON_START = 32
#: The curve counts as saturated once within this fraction of its rise of the plateau level.
SATURATION_FRACTION = 0.1
#: The automatic horizon is found on about this many reference points (then all are used).
PILOT_REFERENCES = 2000
#: Values (pairs x steps x coordinates) handled per block of pairs (bounds memory to ~100 MB).
PAIR_BLOCK_VALUES = 1 << 22
#: A fit region whose line has r^2 below this is flagged as a poor linear region.
R2_MIN = 0.9


@dataclass
class LargestExponentResult:
    """A largest-exponent estimate from a divergence curve (Rosenstein or Kantz).

    Attributes
    ----------
    method : str
        ``"rosenstein"`` or ``"kantz"``.
    exponent : float
        Slope of the curve in :attr:`fit_region`, per time unit (per sample
        when ``dt = 1``).
    uncertainty : float
        Standard uncertainty of :attr:`exponent`: the root sum of squares of
        :attr:`uncertainty_statistical` and :attr:`uncertainty_systematic`.
    uncertainty_statistical : float
        The spread of the slopes of :attr:`n_batches` curves, each from a
        contiguous block of reference points, fitted over the same region.
    uncertainty_systematic : float
        Root sum of squares of the fit-region and embedding parts (see
        :attr:`systematic`).
    systematic : dict
        ``fit_region``: the alternative regions, their exponents and the RMS
        deviation; ``embedding``: the neighbouring embeddings, their
        exponents (or why they failed) and the RMS deviation.
    warnings : list of str
        One-line warnings (a poor linear region, a curve that did not
        saturate, neighbouring embeddings that failed).
    steps : ndarray of int
        ``k = 0 .. horizon - 1``.
    curve : ndarray
        Mean log divergence at each step (nats).
    n_pairs : ndarray of int
        Reference points averaged at each step.
    fit_region : (int, int)
        ``[start, stop)`` in steps.
    fit : LinearFit
        The least-squares line over the region (slope per step).
    region_choice : str
        ``"given"`` or how it was found automatically.
    saturated : bool
        Whether the curve reached its plateau within the horizon.
    dt : float
    embedding : Embedding
        Dimension and delay with their automatic choices (vectors kept).
    theiler : int
    theiler_choice : str
    n_points : int
        Samples in the series.
    parameters : dict
        Every parameter actually used, automatic choices marked.
    """

    method: str
    exponent: float
    uncertainty: float
    steps: np.ndarray = field(repr=False)
    curve: np.ndarray = field(repr=False)
    n_pairs: np.ndarray = field(repr=False)
    fit_region: tuple
    fit: LinearFit
    region_choice: str
    saturated: bool
    dt: float
    embedding: Embedding = field(repr=False)
    theiler: int
    theiler_choice: str
    n_points: int
    parameters: dict = field(repr=False)
    n_batches: int = N_BATCHES
    uncertainty_statistical: float = float("nan")
    uncertainty_systematic: float = 0.0
    systematic: dict = field(default_factory=dict, repr=False)
    warnings: list = field(default_factory=list)

    @property
    def times(self) -> np.ndarray:
        """:attr:`steps` times ``dt``."""
        return self.steps * self.dt

    @property
    def interval(self) -> tuple[float, float]:
        """``exponent -+ 2 uncertainty`` (about 95 %)."""
        return (self.exponent - POSITIVE_Z * self.uncertainty, self.exponent + POSITIVE_Z * self.uncertainty)


@dataclass
class CurveSetup:
    """What a divergence estimator fixes before following any pair (see :func:`prepare`).

    Attributes
    ----------
    series : ndarray, shape (n, c)
        The rows the delay vectors are made of.
    dt : float
    embedding : Embedding
    theiler : int
    theiler_choice : str
    n_batches : int
    horizon : int
        The given horizon, or the first one tried (:data:`HORIZON_START`).
    horizon_given : bool
    scale : float
        The standardised :attr:`series` times ``scale`` (plus the means) is
        the data: distances in the units of the data are ``scale`` times
        those of the vectors.
    """

    series: np.ndarray = field(repr=False)
    dt: float
    embedding: Embedding = field(repr=False)
    theiler: int
    theiler_choice: str
    n_batches: int
    horizon: int
    horizon_given: bool
    scale: float = 1.0

    @property
    def vectors(self) -> np.ndarray:
        """The delay vectors, shape ``(n_vectors, dim * c)``."""
        return self.embedding.vectors

    @property
    def n_vectors(self) -> int:
        """Number of delay vectors."""
        return int(self.embedding.vectors.shape[0])


def prepare(x, dim, delay, theiler, dt, horizon, n_batches, *, dim_method="fnn",
            delay_method="autocorrelation") -> CurveSetup:
    """Shared front end of the divergence estimators: checks, embedding, Theiler window, horizon.

    Parameters
    ----------
    x : array_like, shape (n,) or (n, c)
    dim, delay, theiler, horizon : int or None
        ``None`` chooses them (theiler: the mean period of the series, at
        most a quarter of it; horizon: :data:`HORIZON_START`, then doubled).
    dt : float or None
        ``None``: 1 (exponents per sample).
    n_batches : int
    dim_method, delay_method : str
        As :func:`analysis.embedding.embed`.

    Returns
    -------
    CurveSetup
        Its series standardised (one factor for all channels, which keeps
        the Euclidean metric).
    """
    arr, scale = standardised(as_multivariate(x), per_channel=False)
    dt = 1.0 if dt is None else check_positive(dt, "dt")
    if theiler is None:
        w = max(mean_period(arr[:, c]) for c in range(arr.shape[1]))
        w = min(w, arr.shape[0] // 4)
        theiler_choice = "automatic: mean period (Rosenstein et al. 1993)"
    else:
        w = check_int(theiler, "theiler", 0)
        theiler_choice = "given"
    emb = embed(arr if arr.shape[1] > 1 else arr[:, 0], dim, delay, dim_method=dim_method,
                delay_method=delay_method)
    n_batches = check_int(n_batches, "n_batches", 2)
    given = horizon is not None
    h = check_int(horizon, "horizon", 4) if given else HORIZON_START
    return CurveSetup(series=arr, dt=dt, embedding=emb, theiler=w, theiler_choice=theiler_choice,
                      n_batches=n_batches, horizon=h, horizon_given=given, scale=float(scale[0]))


def followed_length(dim: int, delay: int, theiler: int, horizon: int) -> int:
    """Shortest series in which a reference point has one neighbour it can follow for ``horizon`` steps.

    ``(dim - 1) * delay + 1`` samples for the first delay vector,
    ``horizon - 1`` more to follow a pair, and ``2 * theiler + 1`` more so
    that a reference point has one candidate outside its Theiler window.
    Each estimator's ``min_length`` adds what more neighbours need.
    """
    dim = check_int(dim, "dim")
    delay = check_int(delay, "delay")
    theiler = check_int(theiler, "theiler", 0)
    horizon = check_int(horizon, "horizon", 4)
    return (dim - 1) * delay + horizon + 2 * theiler + 1


class PairDistances:
    """Distances ``|X_{a+k} - X_{b+k}|``, ``k = 0 .. horizon - 1``, for blocks of pairs.

    ``X`` are the delay vectors of ``base`` (shape ``(n, c)``) with ``dim``
    delays at lag ``delay``: then ``|X_{a+k} - X_{b+k}|^2`` is the sum over
    ``l < dim`` of ``e(k + l delay)``, with ``e(t) = |base_{a+t} - base_{b+t}|^2``,
    so each pair reads ``horizon + (dim - 1) delay`` rows of ``base``
    instead of ``dim * horizon``. The coordinates are stored transposed, so
    that a pair's future values of one coordinate are a contiguous window
    of a strided view: no index array of size pairs x horizon is built.
    """

    def __init__(self, base, horizon: int, dim: int = 1, delay: int = 1):
        base = np.asarray(base, dtype=float)
        base = base[:, None] if base.ndim == 1 else base
        self.horizon = int(horizon)
        self.dim, self.delay = int(dim), int(delay)
        self.span = (self.dim - 1) * self.delay
        self.channels = base.shape[1]
        self.windows = np.lib.stride_tricks.sliding_window_view(
            np.ascontiguousarray(base.T), self.horizon + self.span, axis=1)  # (c, n - h - span + 1, h + span)
        self.block = max(1, PAIR_BLOCK_VALUES // ((self.horizon + self.span) * self.channels))

    def __call__(self, a, b) -> np.ndarray:
        """``(len(a), horizon)`` distances of the pairs ``(a, b)`` (vector indices)."""
        e = np.zeros((a.size, self.horizon + self.span))
        for c in range(self.channels):
            w = self.windows[c]
            diff = w[a] - w[b]
            e += diff * diff
        d2 = e[:, : self.horizon].copy()
        for lag in range(1, self.dim):
            d2 += e[:, lag * self.delay: lag * self.delay + self.horizon]
        return np.sqrt(d2)


def batch_of(refs: np.ndarray, n_batches: int) -> np.ndarray:
    """Batch (``0 .. n_batches - 1``) of each reference point: contiguous blocks of the indices."""
    return np.minimum((refs * n_batches) // (int(refs.max()) + 1), n_batches - 1)


def batch_sum(values: np.ndarray, batch: np.ndarray, n_batches: int) -> np.ndarray:
    """Column sums of ``values`` (rows sorted by ``batch``) per batch: shape ``(n_batches, cols)``."""
    out = np.zeros((n_batches, values.shape[1]))
    present, first = np.unique(batch, return_index=True)
    out[present] = np.add.reduceat(values, first, axis=0)
    return out


def plateau_level(X, kind: str = "log_mean") -> float:
    """The level a divergence curve saturates at: pairs of independent points on the attractor.

    Pairs ``(a, a + n/2)`` (half the series apart, hence uncorrelated) give
    ``E ln|X_a - X_b|`` (``kind="mean_log"``, Rosenstein's curve) or
    ``ln E|X_a - X_b|`` (``kind="log_mean"``, Kantz's curve).
    """
    nv = X.shape[0]
    half = nv // 2
    a = np.arange(0, half, max(1, half // 20000))
    diff = X[a] - X[a + half]
    d = np.sqrt(np.einsum("ij,ij->i", diff, diff))
    d = d[d > 0]
    return float(np.mean(np.log(d))) if kind == "mean_log" else float(np.log(np.mean(d)))


def is_saturated(curve: np.ndarray, plateau: float) -> bool:
    """Whether ``curve`` came within 10% of its rise of the ``plateau`` level."""
    rise = plateau - float(curve[0])
    return rise > 0 and float(curve.max()) >= plateau - SATURATION_FRACTION * rise


def auto_horizon(curve_at, h: int, h_max: int, plateau: float, n_vectors: int) -> int:
    """Double the horizon from ``h`` until the curve saturates (or reaches ``h_max``).

    ``curve_at(h, stride)`` returns ``(sums, counts)`` of the curve for
    every ``stride``-th reference point; the search uses about
    :data:`PILOT_REFERENCES` of them, so it costs a fraction of the final curve.
    """
    stride = max(1, n_vectors // PILOT_REFERENCES)
    while h < h_max:
        sums, counts = curve_at(h, stride)
        curve = sums.sum(axis=0) / np.maximum(counts.sum(axis=0), 1)
        if is_saturated(curve, plateau):
            break
        h = min(2 * h, h_max)
    return h


def follow(setup: CurveSetup, curve_at, plateau: float):
    """The curve over the final horizon: the given one, or doubled until it saturates.

    An automatic horizon grows at most to a quarter of the delay vectors.
    ``curve_at(h, stride=1)`` returns the ``(sums, counts)`` per batch of
    the estimator's curve; this returns them for the final horizon.
    """
    h = setup.horizon
    if not setup.horizon_given:
        h = auto_horizon(curve_at, h, max(h, setup.n_vectors // 4), plateau, setup.n_vectors)
    return curve_at(h)


def fit_curve(steps, sums, counts, fit_region, dt, *, rel_tol, min_rise):
    """Choose (or check) the fit region and fit the overall and per-batch curves.

    Parameters
    ----------
    steps : ndarray of int
    sums, counts : ndarray, shape (n_batches, horizon)
        Sums of the logarithms and their counts per batch and step.
    fit_region : (int, int) or None
        ``[start, stop)`` in steps; ``None`` finds the linear region.
    dt : float
    rel_tol, min_rise : float
        Criteria of :func:`analysis.line_fits.linear_region`.

    Returns
    -------
    curve, n_pairs, region, fit, choice, uncertainty
        The mean curve over the steps that have pairs, its counts, the
        region, the fitted line (slope per step), how the region was
        chosen, and the standard error of the exponent (per time unit).

    Raises
    ------
    DataError
        Fewer than 4 steps with pairs, or an impossible ``fit_region``.
    EstimatorFailure
        (a ``DataError``) if the curve has no linear region.
    """
    total_counts = counts.sum(axis=0)
    valid = total_counts > 0
    h = int(np.argmin(valid)) if not valid.all() else valid.size
    if h < 4:
        raise DataError("fewer than 4 steps of the divergence curve have pairs; use a longer series")
    curve = sums[:, :h].sum(axis=0) / total_counts[:h]
    if fit_region is None:
        try:
            start, stop = linear_region(curve, rel_tol=rel_tol, min_rise=min_rise)
        except DataError as err:
            raise EstimatorFailure(str(err)) from None
        choice = (f"automatic: longest straight stretch (RMS residual <= {rel_tol:g} of the rise, "
                  f"rising >= {min_rise:g} of it)")
    else:
        try:
            start, stop = (int(v) for v in fit_region)
        except (TypeError, ValueError):
            raise DataError(f"fit_region must be (start, stop) steps, got {fit_region!r}") from None
        if not 0 <= start < stop <= h or stop - start < 2:
            raise DataError(f"fit_region {fit_region} must satisfy 0 <= start < stop <= {h} "
                            "with at least 2 steps")
        choice = "given"
    k = steps[start:stop].astype(float)
    fit = linear_fit(k, curve[start:stop])
    # per-batch slopes over the same region
    nb = sums.shape[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        bc = sums[:, start:stop] / counts[:, start:stop]
    slopes = []
    for b in range(nb):
        ok = np.isfinite(bc[b])
        if ok.sum() >= 2:
            slopes.append(np.polyfit(k[ok], bc[b][ok], 1)[0])
    if len(slopes) >= 2:
        uncertainty = float(np.std(slopes, ddof=1) / math.sqrt(len(slopes))) / dt
    else:
        uncertainty = float("nan")
    return curve, total_counts[:h], (start, stop), fit, choice, uncertainty


def largest_exponent(method: str, setup: CurveSetup, sums, counts, plateau: float, *, fit_region, rel_tol,
                     min_rise, neighbour_parameters: dict | None = None) -> LargestExponentResult:
    """Fit the curve and gather the result with every parameter used.

    Parameters
    ----------
    method : str
        ``"rosenstein"`` or ``"kantz"``.
    setup : CurveSetup
    sums, counts : ndarray, shape (n_batches, horizon)
        The curve per batch, as :func:`follow` returns it.
    plateau : float
        Its saturation level (:func:`plateau_level`).
    fit_region, rel_tol, min_rise :
        As :func:`fit_curve`.
    neighbour_parameters : dict, optional
        The estimator's own parameters of its neighbourhoods, listed in
        ``parameters`` after the Theiler window.

    Returns
    -------
    LargestExponentResult
    """
    steps = np.arange(sums.shape[1])
    curve, n_pairs, region, fit, choice, unc = fit_curve(steps, sums, counts, fit_region, setup.dt,
                                                         rel_tol=rel_tol, min_rise=min_rise)
    emb, w, dt = setup.embedding, setup.theiler, setup.dt
    log_scale = math.log(setup.scale)  # distances in the units of the data
    curve = curve + log_scale
    plateau = plateau + log_scale
    region_part = region_systematic(curve, region, fit.slope, dt)
    warnings = []
    if fit.r2 < R2_MIN:
        warnings.append(f"the fit region {region[0]}:{region[1]} is a poor line (r^2 = {fit.r2:.3g} < {R2_MIN:g}): "
                        "the curve has no linear region there and its slope is not an exponent")
    if not is_saturated(curve, plateau):
        warnings.append("the divergence curve did not saturate within the horizon "
                        f"(horizon={curve.size}); a longer horizon may find another linear region")
    params = {
        **emb.describe(),
        "theiler": w, "theiler_choice": setup.theiler_choice,
        **(neighbour_parameters or {}),
        "horizon": int(curve.size), "horizon_choice": "given" if setup.horizon_given else
        f"automatic: doubled from 32 until the curve saturates (on every "
        f"{max(1, setup.n_vectors // PILOT_REFERENCES)}th reference point)",
        "fit_region": list(region), "fit_region_choice": choice,
        "dt": dt, "n_batches": setup.n_batches, "norm": "euclidean", "plateau_level": plateau,
    }
    if neighbour_parameters and "eps" in neighbour_parameters:
        params["eps"] = neighbour_parameters["eps"] * setup.scale  # in the units of the data
    u_sys = region_part["rms_deviation"]
    return LargestExponentResult(
        method=method, exponent=fit.slope / dt, uncertainty=math.hypot(unc, u_sys), steps=steps[: curve.size],
        curve=curve, n_pairs=n_pairs, fit_region=region, fit=fit, region_choice=choice,
        saturated=is_saturated(curve, plateau), dt=dt, embedding=emb, theiler=w,
        theiler_choice=setup.theiler_choice, n_points=int(setup.series.shape[0]), parameters=params,
        n_batches=setup.n_batches, uncertainty_statistical=unc, uncertainty_systematic=u_sys,
        systematic={"fit_region": region_part}, warnings=warnings,
    )


def region_systematic(curve: np.ndarray, region, slope: float, dt: float) -> dict:
    """The fit region's part of the systematic uncertainty: slopes over its halves and its middle half.

    A divergence curve that is straight over ``[start, stop)`` has the same
    slope on ``[start, start + L/2)``, ``[start + L/4, start + 3L/4)`` and
    ``[stop - L/2, stop)`` (``L = stop - start``); the RMS deviation of
    these slopes from the fitted one measures how much the exponent
    depends on where the region starts and stops. Regions of fewer than 4
    steps have no sub-regions (deviation 0).

    Returns
    -------
    dict
        ``regions`` (``[start, stop]`` each), ``exponents`` (per time unit),
        ``rms_deviation`` (per time unit).
    """
    start, stop = region
    length = stop - start
    if length < 4:
        return {"regions": [], "exponents": [], "rms_deviation": 0.0}
    half = length // 2
    subs = [(start, start + half), (start + length // 4, start + length // 4 + half), (stop - half, stop)]
    k = np.arange(curve.size, dtype=float)
    slopes = [linear_fit(k[a:b], curve[a:b]).slope for a, b in subs]
    dev = math.sqrt(float(np.mean((np.array(slopes) - slope) ** 2))) / dt
    return {"regions": [list(r) for r in subs], "exponents": [v / dt for v in slopes], "rms_deviation": dev}


def neighbouring_embeddings(dim: int, delay: int) -> list[tuple[int, int]]:
    """The embeddings next to ``(dim, delay)`` that are embeddings too.

    ``dim + 1`` at the same delay (an embedding stays one in more
    dimensions; ``dim - 1`` may not be one); with ``dim >= 2`` also twice
    the delay and, for ``delay >= 2``, half of it (the delay is a choice
    within a factor of about 2 of its criterion: Kantz & Schreiber 2004,
    Sect. 3.3). With ``dim = 1`` the delay does not enter.
    """
    out = [(dim + 1, delay)]
    if dim >= 2:
        out.append((dim, 2 * delay))
        if delay >= 2:
            out.append((dim, delay // 2))
    return out


def add_systematic(result: LargestExponentResult, part: str, choices: list[dict], rerun) -> LargestExponentResult:
    """Add the spread of the estimates at alternative ``choices`` to ``result``'s systematic uncertainty (in place).

    Parameters
    ----------
    result : LargestExponentResult
    part : str
        The name of the choice (``"embedding"``, ``"eps"``): the key in
        :attr:`LargestExponentResult.systematic`.
    choices : list of dict
        Keyword arguments of each alternative (e.g. ``{"dim": 3, "delay": 1}``).
    rerun : callable
        ``rerun(**choice)`` returns the estimate with that choice (same
        series, Theiler window, horizon and region rule, every other choice
        as in ``result``), or raises ``DataError``.

    Returns
    -------
    LargestExponentResult
        ``result``, with ``systematic[part]`` (``alternatives``: each choice
        with its ``exponent`` or ``error``; ``rms_deviation``: of their
        exponents from ``result``'s), the new ``uncertainty_systematic``
        (root sum of squares of every part) and ``uncertainty``, and a
        warning for each alternative that failed.
    """
    tried, values = [], []
    for choice in choices:
        entry = dict(choice)
        try:
            alt = rerun(**choice)
        except DataError as err:
            entry["error"] = str(err)
            said = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in choice.items())
            result.warnings.append(f"the alternative {said} gave no estimate ({str(err).split(';')[0]}); "
                                   "the systematic uncertainty leaves it out")
        else:
            entry["exponent"] = alt.exponent
            values.append(alt.exponent)
        tried.append(entry)
    dev = math.sqrt(float(np.mean((np.array(values) - result.exponent) ** 2))) if values else 0.0
    result.systematic[part] = {"alternatives": tried, "rms_deviation": dev}
    result.uncertainty_systematic = math.sqrt(sum(v["rms_deviation"] ** 2 for v in result.systematic.values()))
    result.uncertainty = math.hypot(result.uncertainty_statistical, result.uncertainty_systematic)
    return result


def add_embedding_systematic(result: LargestExponentResult, rerun) -> LargestExponentResult:
    """:func:`add_systematic` over :func:`neighbouring_embeddings` (``rerun(dim=..., delay=...)``)."""
    choices = [{"dim": d, "delay": t} for d, t in neighbouring_embeddings(result.embedding.dim, result.embedding.delay)]
    return add_systematic(result, "embedding", choices, rerun)
