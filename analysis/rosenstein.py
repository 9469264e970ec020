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

The nearest neighbour is the method's one choice of neighbourhood, and its
distance sets where the curve starts. On a clean attractor any close
neighbour separates at the same rate, so the slope must not depend on it;
observational noise sets a floor of distances, the nearest neighbours sit
on it, their separation is partly noise that does not grow, and the slope
falls short (Kantz & Schreiber 2004, Sect. 5.3: a slope is an exponent only
if it is the same for a range of neighbourhood sizes). The systematic part therefore also holds the
estimates from neighbours about 2 and 4 times as far as the nearest
(:data:`DISTANCE_FACTORS`; the same span, a factor 4, over which
:func:`analysis.kantz.kantz` varies its radius), chosen by rank from the
measured neighbour distances (:func:`distance_ranks`) of a pilot of
:data:`analysis.divergence_curve.PILOT_REFERENCES` reference points. One
neighbour query at the final horizon, for as many neighbours as the
farthest of these ranks, serves all three curves (for shorter series the
pilot is every reference point, and its query is that one): the
alternatives share the embedding, the KD-tree and the reference points
with the nearest neighbours' curve, which gives the same estimates as
rerunning the method with ``neighbour_rank`` set to each rank.

References
----------
.. [1] M. T. Rosenstein, J. J. Collins, C. J. De Luca, "A practical method
   for calculating largest Lyapunov exponents from small data sets",
   Physica D 65, 117 (1993).
.. [2] nolds ``lyap_r`` (C. Schölzel), the reference implementation this one
   is checked against.
.. [3] H. Kantz, T. Schreiber, "Nonlinear Time Series Analysis", 2nd ed.,
   Cambridge (2004), section 5.3.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from analysis.divergence_curve import (HORIZON_START, N_BATCHES, PILOT_REFERENCES, LargestExponentResult,
                                       PairDistances, add_embedding_systematic, add_systematic, batch_of, batch_sum,
                                       follow, followed_length, largest_exponent, plateau_level, prepare)
from analysis.neighbours import theiler_neighbours
from analysis.line_fits import REGION_MIN_RISE, REGION_REL_TOL
from analysis.validation import check_int, check_length

#: The alternative neighbours start about this many times as far as the nearest (median over reference points).
DISTANCE_FACTORS = (2.0, 4.0)
#: Highest neighbour rank an alternative may use (a farther factor is then only approached).
MAX_RANK = 32


def min_length(dim: int = 1, delay: int = 1, theiler: int = 0, horizon: int = HORIZON_START,
               neighbour_rank: int = 1) -> int:
    """Shortest series :func:`rosenstein` accepts for these parameters.

    ``(dim - 1) * delay`` samples for the first delay vector, ``horizon - 1``
    more to follow a pair, and ``2 * theiler + neighbour_rank`` more so that
    every reference point has that many candidates outside its Theiler
    window (with rank 1 the count of nolds' ``lyap_r_len``).
    """
    return followed_length(dim, delay, theiler, horizon) - 1 + check_int(neighbour_rank, "neighbour_rank")


def distance_ranks(dist: np.ndarray, factors=DISTANCE_FACTORS) -> list[tuple[int, float]]:
    """Neighbour ranks whose distance is about ``factors`` times the nearest neighbour's.

    Parameters
    ----------
    dist : ndarray, shape (n_references, k)
        Distances of each reference point to its ``k`` nearest neighbours
        outside the Theiler window (``inf`` where there are fewer).
    factors : sequence of float

    Returns
    -------
    list of (rank, factor)
        For each factor, the smallest rank (1-based, at most ``k``) whose
        median distance is at least that factor times the median nearest
        distance (else rank ``k``), with the measured factor of that rank;
        each rank once, ranks above 1 only.
    """
    finite = np.all(np.isfinite(dist), axis=1)
    med = np.median(dist[finite], axis=0) if finite.any() else np.full(dist.shape[1], np.nan)
    if not (med[0] > 0 and np.all(np.isfinite(med))):
        return []
    ratio = med / med[0]
    out = []
    for f in factors:
        above = np.nonzero(ratio >= f)[0]
        r = int(above[0]) + 1 if above.size else dist.shape[1]
        if r > 1 and r not in [o[0] for o in out]:
            out.append((r, float(ratio[r - 1])))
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
    batch = batch_of(i, n_batches)
    sums = np.zeros((n_batches, horizon))
    counts = np.zeros((n_batches, horizon))
    for start in range(0, i.size, dist_of.block):
        stop = min(start + dist_of.block, i.size)
        dist = dist_of(i[start:stop], j[start:stop])
        pos = dist > 0
        sums += batch_sum(np.log(np.where(pos, dist, 1.0)), batch[start:stop], n_batches)
        counts += batch_sum(pos.astype(float), batch[start:stop], n_batches)
    return sums, counts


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
    systematic: bool = True,
    neighbour_rank: int = 1,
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
    systematic : bool
        Also estimate at the neighbouring embeddings
        (:func:`analysis.divergence_curve.neighbouring_embeddings`: up to 3
        more estimates at the final horizon) and from the neighbours about 2
        and 4 times as far as the nearest (:func:`distance_ranks`: up to 2
        more) for the systematic part of the uncertainty; ``False``: the fit
        region's part only.
    neighbour_rank : int
        Follow each reference point's ``neighbour_rank``-th nearest
        neighbour outside the Theiler window (1: the nearest, Rosenstein's
        choice; the systematic part's alternatives use others).

    Returns
    -------
    LargestExponentResult
        ``uncertainty`` includes the systematic parts (see
        :mod:`analysis.divergence_curve`); ``systematic["neighbour_distance"]``
        lists the alternative neighbours (``neighbour_rank``, the measured
        ``distance_factor`` of their median distance to the nearest's) and
        their exponents.

    Raises
    ------
    DataError
        (a ``ValueError``) for NaN or inf, a constant or too short series,
        impossible parameters, or a curve without a linear region.

    References
    ----------
    .. [1] M. T. Rosenstein, J. J. Collins, C. J. De Luca, Physica D 65, 117 (1993).
    .. [2] H. Kantz, T. Schreiber, "Nonlinear Time Series Analysis" (2004), Sect. 5.3.
    """
    rank = check_int(neighbour_rank, "neighbour_rank")
    setup = prepare(x, dim, delay, theiler, dt, horizon, n_batches, dim_method=dim_method,
                    delay_method=delay_method)
    emb, w, h, X, nv = setup.embedding, setup.theiler, setup.horizon, setup.vectors, setup.n_vectors
    check_length(setup.series.shape[0], min_length(emb.dim, emb.delay, w, h, rank),
                 f"Rosenstein's method (dim={emb.dim}, delay={emb.delay}, theiler={w}, horizon={h}"
                 + (f", neighbour_rank={rank})" if rank > 1 else ")"),
                 "use a longer series, or a smaller dim, delay, theiler window or horizon")
    plateau = plateau_level(X, "mean_log")
    final = {}  # the last curve over every reference point: after follow(), the final horizon's

    def neighbours(n_traj):
        # every reference point's neighbours at rank and at the farther ranks (about 2 and 4 times as far as the
        # nearest, see the module's docstring, measured on a pilot of the reference points): one tree, and one
        # query where the pilot holds every reference point
        tree = cKDTree(X[:n_traj])
        n_ranks = max(1, min(MAX_RANK, n_traj - 2 * w - 1))
        pilot = np.arange(0, n_traj, max(1, n_traj // PILOT_REFERENCES))
        d, j = theiler_neighbours(X[:n_traj], max(rank, n_ranks), w, queries=pilot, tree=tree)
        ranks = [(r, f) for r, f in distance_ranks(d[:, :n_ranks]) if r != rank]
        if pilot.size < n_traj:
            _, j = theiler_neighbours(X[:n_traj], max([rank] + [r for r, _ in ranks]), w, tree=tree)
        return ranks, j

    def curve_of(h, q, j):
        # the curve of the pairs (q, j), j < 0 where a reference point has no such neighbour
        ok = j >= 0
        dist_of = PairDistances(setup.series, h, emb.dim, emb.delay)  # the vectors are delays of these rows
        return divergence_curve(dist_of, q[ok], j[ok], setup.n_batches)

    def curve_at(h, stride=1):
        # references and neighbours among the first nv - h + 1 vectors: every pair is followed h steps
        if stride == 1 and final.get("h") == h:
            return final["curve"]  # the automatic horizon's last curve is the final one
        n_traj = nv - h + 1
        q = np.arange(0, n_traj, stride)
        if systematic and stride == 1:
            ranks, j = neighbours(n_traj)
        else:
            ranks, (_, j) = [], theiler_neighbours(X[:n_traj], rank, w, queries=q)
        curve = curve_of(h, q, j[:, rank - 1])
        if stride == 1:
            final.update(h=h, ranks=ranks, j={r: j[:, r - 1] for r, _ in ranks}, curve=curve)
        return curve

    sums, counts = follow(setup, curve_at, plateau)
    res = largest_exponent("rosenstein", setup, sums, counts, plateau, fit_region=fit_region, rel_tol=rel_tol,
                           min_rise=min_rise, neighbour_parameters={"neighbour_rank": rank})
    if systematic:
        again = dict(dt=dt, theiler=w, horizon=sums.shape[1], fit_region=fit_region, n_batches=n_batches,
                     rel_tol=rel_tol, min_rise=min_rise, systematic=False)
        add_embedding_systematic(res, lambda dim, delay: rosenstein(
            x, dim=dim, delay=delay, neighbour_rank=rank, **again))
        # the farther neighbours: the final query's other columns (a rank <= MAX_RANK always passes min_length)
        h, ranks, j = final["h"], final["ranks"], final["j"]
        refs = np.arange(nv - h + 1)

        def at_rank(neighbour_rank):
            s, c = curve_of(h, refs, j[neighbour_rank])
            return largest_exponent("rosenstein", setup, s, c, plateau, fit_region=fit_region, rel_tol=rel_tol,
                                    min_rise=min_rise)

        add_systematic(res, "neighbour_distance", [{"neighbour_rank": r} for r, _ in ranks], at_rank)
        alternatives = res.systematic["neighbour_distance"]["alternatives"]
        for entry, (_, factor) in zip(alternatives, ranks):
            entry["distance_factor"] = factor
        farther = [e["exponent"] for e in alternatives if "exponent" in e]
        if farther and len(farther) == len(alternatives) and \
                min(farther) - res.exponent > 2 * res.uncertainty_statistical:
            res.warnings.append(
                f"the exponent grows with the neighbours' distance ({res.exponent:.4g} from the nearest, "
                + ", ".join(f"{v:.4g} from {e['distance_factor']:.2g} times as far" for v, e in zip(farther, alternatives))
                + "): the nearest neighbours are likely at the noise floor of the data, and the exponent low; "
                "the uncertainty includes the spread")
    return res
