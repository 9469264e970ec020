"""Largest Lyapunov exponent from data by Rosenstein's method.

Each delay vector ``X_i`` is paired with its nearest neighbour ``X_j``
outside the Theiler window; both are followed ``k`` steps forward and the
mean over pairs of ``ln |X_{i+k} - X_{j+k}|`` gives the divergence curve
``y(k)``. Its slope in the linear region, divided by the sampling interval,
estimates the largest exponent. References and neighbours are taken among
the vectors that can be followed for the whole horizon, so every step
averages the same pairs (as nolds and TISEAN do; the paper lets pairs drop
out as they reach the end of the series).

The neighbour search uses a KD-tree (:mod:`analysis.neighbours`), never an
N x N distance matrix, so 10^6 points are routine.

References
----------
.. [1] M. T. Rosenstein, J. J. Collins, C. J. De Luca, "A practical method
   for calculating largest Lyapunov exponents from small data sets",
   Physica D 65, 117 (1993).
.. [2] nolds ``lyap_r`` (C. Schölzel), the reference implementation this one
   is checked against.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from analysis.embedding import Embedding, embed, mean_period
from analysis.neighbours import theiler_neighbours
from analysis.line_fits import REGION_MIN_RISE, REGION_REL_TOL, LinearFit, linear_fit, linear_region
from analysis.validation import DataError, as_multivariate, check_int, check_length, check_positive

#: Number of contiguous batches of reference points for the error bar.
N_BATCHES = 10
#: First horizon tried when the horizon is automatic (doubled until the curve saturates).
HORIZON_START = 32
#: The curve counts as saturated once within this fraction of its rise of the plateau level.
SATURATION_FRACTION = 0.1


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
        Standard error of :attr:`exponent`: the spread of the slopes of
        :attr:`n_batches` curves, each from a contiguous block of reference
        points, fitted over the same region.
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

    @property
    def times(self) -> np.ndarray:
        """:attr:`steps` times ``dt``."""
        return self.steps * self.dt


def prepare(x, dim, delay, theiler, dt, *, dim_method="fnn", delay_method="autocorrelation"):
    """Shared front end of the divergence estimators: checks, embedding, Theiler window."""
    arr = as_multivariate(x)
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
    return arr, dt, emb, w, theiler_choice


def min_length(dim: int = 1, delay: int = 1, theiler: int = 0, horizon: int = HORIZON_START) -> int:
    """Shortest series :func:`rosenstein` accepts for these parameters.

    ``(dim - 1) * delay`` samples for the first delay vector, ``horizon - 1``
    more to follow a pair, and ``2 * theiler + 1`` more so that every
    reference point has a candidate outside its Theiler window (the count of
    nolds' ``lyap_r_len``).
    """
    dim = check_int(dim, "dim")
    delay = check_int(delay, "delay")
    theiler = check_int(theiler, "theiler", 0)
    horizon = check_int(horizon, "horizon", 4)
    return (dim - 1) * delay + horizon + 2 * theiler + 1


#: Values (pairs x steps x coordinates) handled per block of pairs (bounds memory to ~100 MB).
PAIR_BLOCK_VALUES = 1 << 22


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


def batch_sum(values: np.ndarray, batch: np.ndarray, n_batches: int) -> np.ndarray:
    """Column sums of ``values`` (rows sorted by ``batch``) per batch: shape ``(n_batches, cols)``."""
    out = np.zeros((n_batches, values.shape[1]))
    present, first = np.unique(batch, return_index=True)
    out[present] = np.add.reduceat(values, first, axis=0)
    return out


def divergence_curve(dist_of: PairDistances, i, j, n_batches: int = N_BATCHES):
    """Sums and counts of ``ln |X_{i+k} - X_{j+k}|`` for ``k = 0 .. horizon - 1``, per batch.

    ``dist_of`` computes the distances (it knows ``X`` and the horizon).
    Every pair must be followable for the whole horizon. Batches are
    contiguous blocks of reference points ``i``. Zero distances (duplicate
    points) are left out at the step where they occur.

    Returns
    -------
    sums : ndarray, shape (n_batches, horizon)
    counts : ndarray, shape (n_batches, horizon)
    """
    horizon = dist_of.horizon
    batch = np.minimum((i * n_batches) // (int(i.max()) + 1), n_batches - 1)
    sums = np.zeros((n_batches, horizon))
    counts = np.zeros((n_batches, horizon))
    for start in range(0, i.size, dist_of.block):
        stop = min(start + dist_of.block, i.size)
        dist = dist_of(i[start:stop], j[start:stop])
        pos = dist > 0
        sums += batch_sum(np.log(np.where(pos, dist, 1.0)), batch[start:stop], n_batches)
        counts += batch_sum(pos.astype(float), batch[start:stop], n_batches)
    return sums, counts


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


#: The automatic horizon is found on about this many reference points (then all are used).
PILOT_REFERENCES = 2000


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


def fit_curve(steps, sums, counts, fit_region, dt, *, rel_tol, min_rise):
    """Choose (or check) the fit region and fit the overall and per-batch curves."""
    total_counts = counts.sum(axis=0)
    valid = total_counts > 0
    h = int(np.argmin(valid)) if not valid.all() else valid.size
    if h < 4:
        raise DataError("fewer than 4 steps of the divergence curve have pairs; use a longer series")
    curve = sums[:, :h].sum(axis=0) / total_counts[:h]
    if fit_region is None:
        start, stop = linear_region(curve, rel_tol=rel_tol, min_rise=min_rise)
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


def rosenstein(
    x,
    *,
    dt: float | None = None,
    dim: int | None = None,
    delay: int | None = None,
    theiler: int | None = None,
    horizon: int | None = None,
    fit_region: tuple[int, int] | None = None,
    dim_method: str = "fnn",
    delay_method: str = "autocorrelation",
    n_batches: int = N_BATCHES,
    rel_tol: float = REGION_REL_TOL,
    min_rise: float = REGION_MIN_RISE,
) -> LargestExponentResult:
    """Largest Lyapunov exponent of a series by Rosenstein's method.

    Parameters
    ----------
    x : array_like, shape (n,) or (n, c)
        A scalar series (delay-embedded) or ``c`` observables (used as the
        state, or delay-embedded with ``dim`` / ``delay``).
    dt : float, optional
        Sampling interval (default 1: exponents per sample).
    dim, delay : int, optional
        Embedding; ``None`` chooses them (scalar series: ``dim_method``,
        ``delay_method``; several observables: 1 and 1).
    theiler : int, optional
        Theiler window in samples (default: the mean period of the series).
    horizon : int, optional
        Steps the pairs are followed. ``None``: from 32, doubled until the
        curve saturates, at most a quarter of the delay vectors.
    fit_region : (int, int), optional
        ``[start, stop)`` in steps; ``None`` finds the linear region
        (:func:`analysis.line_fits.linear_region`).
    dim_method : {"fnn", "cao"}
    delay_method : {"autocorrelation", "mutual_information"}
    n_batches : int
        Contiguous batches of reference points for the error bar.
    rel_tol, min_rise : float
        Criteria of the automatic linear region.

    Returns
    -------
    LargestExponentResult

    Raises
    ------
    DataError
        (a ``ValueError``) for NaN or inf, a constant or too short series,
        impossible parameters, or a curve without a linear region.

    References
    ----------
    .. [1] M. T. Rosenstein, J. J. Collins, C. J. De Luca, Physica D 65, 117 (1993).
    """
    arr, dt, emb, w, theiler_choice = prepare(x, dim, delay, theiler, dt, dim_method=dim_method,
                                             delay_method=delay_method)
    X = emb.vectors
    series = arr  # the vectors are delays of these rows
    nv = X.shape[0]
    n_batches = check_int(n_batches, "n_batches", 2)
    h_given = horizon is not None
    h = check_int(horizon, "horizon", 4) if h_given else HORIZON_START
    needed = min_length(emb.dim, emb.delay, w, h)
    check_length(arr.shape[0], needed, f"Rosenstein's method (dim={emb.dim}, delay={emb.delay}, theiler={w}, "
                 f"horizon={h})", "use a longer series, or a smaller dim, delay, theiler window or horizon")
    h_max = h if h_given else max(h, nv // 4)

    plateau = plateau_level(X, "mean_log")

    def curve_at(h, stride=1):
        # references and neighbours among the first nv - h + 1 vectors: every pair is followed h steps
        n_traj = nv - h + 1
        q = np.arange(0, n_traj, stride)
        d, j = theiler_neighbours(X[:n_traj], 1, w, queries=q)
        ok = j[:, 0] >= 0
        return divergence_curve(PairDistances(series, h, emb.dim, emb.delay), q[ok], j[ok, 0], n_batches)

    if not h_given:
        h = auto_horizon(curve_at, h, h_max, plateau, nv)
    sums, counts = curve_at(h)
    steps = np.arange(sums.shape[1])
    curve, n_pairs, region, fit, choice, unc = fit_curve(steps, sums, counts, fit_region, dt,
                                                         rel_tol=rel_tol, min_rise=min_rise)
    params = {
        **emb.describe(),
        "theiler": w, "theiler_choice": theiler_choice,
        "horizon": int(curve.size), "horizon_choice": "given" if h_given else
        f"automatic: doubled from 32 until the curve saturates (on every {max(1, nv // PILOT_REFERENCES)}th "
        "reference point)",
        "fit_region": list(region), "fit_region_choice": choice,
        "dt": dt, "n_batches": n_batches, "norm": "euclidean", "plateau_level": plateau,
    }
    return LargestExponentResult(
        method="rosenstein", exponent=fit.slope / dt, uncertainty=unc, steps=steps[: curve.size],
        curve=curve, n_pairs=n_pairs, fit_region=region, fit=fit, region_choice=choice,
        saturated=is_saturated(curve, plateau), dt=dt, embedding=emb, theiler=w, theiler_choice=theiler_choice,
        n_points=int(arr.shape[0]), parameters=params, n_batches=n_batches,
    )
