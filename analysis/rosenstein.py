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

import numpy as np

from analysis.divergence_curve import (HORIZON_START, N_BATCHES, LargestExponentResult, PairDistances,
                                       add_embedding_systematic, batch_of, batch_sum, follow, followed_length,
                                       largest_exponent, plateau_level, prepare)
from analysis.neighbours import theiler_neighbours
from analysis.line_fits import REGION_MIN_RISE, REGION_REL_TOL
from analysis.validation import check_length

def min_length(dim: int = 1, delay: int = 1, theiler: int = 0, horizon: int = HORIZON_START) -> int:
    """Shortest series :func:`rosenstein` accepts for these parameters.

    ``(dim - 1) * delay`` samples for the first delay vector, ``horizon - 1``
    more to follow a pair, and ``2 * theiler + 1`` more so that every
    reference point has a candidate outside its Theiler window (the count of
    nolds' ``lyap_r_len``).
    """
    return followed_length(dim, delay, theiler, horizon)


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
        more estimates at the final horizon) for the systematic part of the
        uncertainty; ``False``: the fit region's part only.

    Returns
    -------
    LargestExponentResult
        ``uncertainty`` includes the systematic parts (see
        :mod:`analysis.divergence_curve`).

    Raises
    ------
    DataError
        (a ``ValueError``) for NaN or inf, a constant or too short series,
        impossible parameters, or a curve without a linear region.

    References
    ----------
    .. [1] M. T. Rosenstein, J. J. Collins, C. J. De Luca, Physica D 65, 117 (1993).
    """
    setup = prepare(x, dim, delay, theiler, dt, horizon, n_batches, dim_method=dim_method,
                    delay_method=delay_method)
    emb, w, h, X, nv = setup.embedding, setup.theiler, setup.horizon, setup.vectors, setup.n_vectors
    check_length(setup.series.shape[0], min_length(emb.dim, emb.delay, w, h),
                 f"Rosenstein's method (dim={emb.dim}, delay={emb.delay}, theiler={w}, horizon={h})",
                 "use a longer series, or a smaller dim, delay, theiler window or horizon")
    plateau = plateau_level(X, "mean_log")

    def curve_at(h, stride=1):
        # references and neighbours among the first nv - h + 1 vectors: every pair is followed h steps
        n_traj = nv - h + 1
        q = np.arange(0, n_traj, stride)
        d, j = theiler_neighbours(X[:n_traj], 1, w, queries=q)
        ok = j[:, 0] >= 0
        dist_of = PairDistances(setup.series, h, emb.dim, emb.delay)  # the vectors are delays of these rows
        return divergence_curve(dist_of, q[ok], j[ok, 0], setup.n_batches)

    sums, counts = follow(setup, curve_at, plateau)
    res = largest_exponent("rosenstein", setup, sums, counts, plateau, fit_region=fit_region, rel_tol=rel_tol,
                           min_rise=min_rise)
    if systematic:
        add_embedding_systematic(res, lambda dim, delay: rosenstein(
            x, dt=dt, dim=dim, delay=delay, theiler=w, horizon=sums.shape[1], fit_region=fit_region, n_batches=n_batches,
            rel_tol=rel_tol, min_rise=min_rise, systematic=False))
    return res
