"""Largest Lyapunov exponent from data by Kantz's method.

For each reference delay vector ``X_i``, all delay vectors within a radius
``eps`` outside the Theiler window form its neighbourhood ``U_i``. The
stretching function

    S(k) = < ln( mean_{j in U_i} |s_{i+k} - s_{j+k}| ) >_i

grows as ``lambda k`` in its linear region. Averaging distances inside the
log, over the whole neighbourhood, makes it more robust to noise than
Rosenstein's single neighbour. Kantz writes the distance of the scalar
observable ``s``; here it is the Euclidean distance of the whole delay
vectors ``k`` steps later (as in Rosenstein's curve), which smooths the
oscillation a scalar projection of a flow shows (on the Lorenz-63 x series
the scalar distance makes ``S(k)`` wobble with the orbit's period).

References and neighbours are taken among the vectors that can be followed
for the whole horizon, so every step averages the same neighbourhoods.

References
----------
.. [1] H. Kantz, "A robust method to estimate the maximal Lyapunov exponent
   of a time series", Phys. Lett. A 185, 77 (1994).
.. [2] H. Kantz, T. Schreiber, "Nonlinear Time Series Analysis", 2nd ed.,
   Cambridge (2004), section 5.3; TISEAN ``lyap_k``.
"""

from __future__ import annotations

import numpy as np

from analysis.divergence_curve import (HORIZON_START, N_BATCHES, LargestExponentResult, PairDistances,
                                       add_embedding_systematic, add_systematic, batch_of, batch_sum, follow,
                                       followed_length, largest_exponent, plateau_level, prepare)
from analysis.neighbours import theiler_neighbours
from analysis.line_fits import REGION_MIN_RISE, REGION_REL_TOL
from analysis.validation import DataError, check_int, check_length, check_positive

#: Neighbours kept per reference point (the nearest ones inside the radius).
MAX_NEIGHBOURS = 20
#: The automatic radius is the median distance to this neighbour (in rank).
EPS_RANK = 5


def min_length(dim: int = 1, delay: int = 1, theiler: int = 0, horizon: int = HORIZON_START,
               max_neighbours: int = MAX_NEIGHBOURS) -> int:
    """Shortest series :func:`kantz` accepts for these parameters.

    ``(dim - 1) * delay`` samples for the first delay vector, ``horizon - 1``
    more to follow a neighbourhood, and ``2 * theiler + 1 + max_neighbours``
    more so that every reference point has that many candidates outside its
    Theiler window.
    """
    base = followed_length(dim, delay, theiler, horizon)  # counts one candidate
    return base - 1 + check_int(max_neighbours, "max_neighbours")


def stretching_curve(dist_of: PairDistances, ref, nb, n_batches: int):
    """Kantz's ``S(k)`` for ``k = 0 .. horizon - 1``: sums and counts per batch of reference points.

    ``dist_of`` computes the distances of the vectors (it knows the
    horizon); ``(ref, nb)`` lists every (reference, neighbour) pair inside
    the radius, sorted by reference, all followable for the whole horizon.
    Batches are contiguous blocks of reference points.
    """
    horizon = dist_of.horizon
    refs, first = np.unique(ref, return_index=True)
    batch = batch_of(refs, n_batches)
    bounds = np.append(first, ref.size)
    size = np.diff(bounds).astype(float)
    sums = np.zeros((n_batches, horizon))
    counts = np.zeros((n_batches, horizon))
    per_block = max(dist_of.block, int(size.max()))
    g = 0
    while g < refs.size:  # blocks of whole neighbourhoods
        g_end = max(g + 1, int(np.searchsorted(bounds, bounds[g] + per_block, side="right")) - 1)
        p0, p1 = bounds[g], bounds[g_end]
        dist = dist_of(ref[p0:p1], nb[p0:p1])
        tot = np.add.reduceat(dist, first[g:g_end] - p0, axis=0)
        pos = tot > 0
        logs = np.where(pos, np.log(np.where(pos, tot, 1.0) / size[g:g_end, None]), 0.0)
        sums += batch_sum(logs, batch[g:g_end], n_batches)
        counts += batch_sum(pos.astype(float), batch[g:g_end], n_batches)
        g = g_end
    return sums, counts


def kantz(
    x,
    *,
    dt: float | None = None,
    dim: int | None = None,
    delay: int | None = None,
    theiler: int | None = None,
    eps: float | None = None,
    max_neighbours: int = MAX_NEIGHBOURS,
    horizon: int | None = None,
    fit_region: tuple[int, int] | None = None,
    dim_method: str = "fnn",
    delay_method: str = "autocorrelation",
    n_batches: int = N_BATCHES,
    rel_tol: float = REGION_REL_TOL,
    min_rise: float = REGION_MIN_RISE,
    systematic: bool = True,
) -> LargestExponentResult:
    """Largest Lyapunov exponent of a series by Kantz's method.

    Parameters
    ----------
    x : array_like, shape (n,) or (n, c)
        A scalar series (delay-embedded) or ``c`` observables.
    dt : float, optional
        Sampling interval (default 1: exponents per sample).
    dim, delay : int, optional
        Embedding; ``None`` chooses them as :func:`analysis.embedding.embed`.
    theiler : int, optional
        Theiler window in samples (default: the mean period of the series).
    eps : float, optional
        Neighbourhood radius (Euclidean, in the units of the series).
        ``None``: the median distance from a reference point to its 5th
        nearest neighbour outside the window.
    max_neighbours : int
        At most this many (the nearest) neighbours inside ``eps`` per
        reference point.
    horizon : int, optional
        Steps followed; ``None``: from 32, doubled until the curve saturates.
    fit_region : (int, int), optional
        ``[start, stop)`` in steps; ``None`` finds the linear region.
    dim_method, delay_method, n_batches, rel_tol, min_rise :
        As :func:`analysis.rosenstein.rosenstein`.
    systematic : bool
        Also estimate at the neighbouring embeddings and at half and twice
        the radius (up to 5 more estimates at the final horizon) for the
        systematic part of the uncertainty; ``False``: the fit region's part
        only.

    Returns
    -------
    LargestExponentResult
        ``method="kantz"``; ``parameters`` also holds ``eps`` (in the units
        of the series), its choice, and the mean neighbourhood size.

    Raises
    ------
    DataError
        (a ``ValueError``) for NaN or inf, a constant or too short series,
        impossible parameters, no neighbours inside ``eps``, or a curve
        without a linear region.

    References
    ----------
    .. [1] H. Kantz, Phys. Lett. A 185, 77 (1994).
    .. [2] H. Kantz, T. Schreiber, "Nonlinear Time Series Analysis" (2004); TISEAN ``lyap_k``.
    """
    setup = prepare(x, dim, delay, theiler, dt, horizon, n_batches, dim_method=dim_method,
                    delay_method=delay_method)
    emb, w, h, X, nv = setup.embedding, setup.theiler, setup.horizon, setup.vectors, setup.n_vectors
    K = check_int(max_neighbours, "max_neighbours")
    check_length(setup.series.shape[0], min_length(emb.dim, emb.delay, w, h, K),
                 f"Kantz's method (dim={emb.dim}, delay={emb.delay}, theiler={w}, horizon={h}, max_neighbours={K})",
                 "use a longer series, or a smaller dim, delay, theiler window, horizon or max_neighbours")
    plateau = plateau_level(X, "log_mean")
    rank = min(EPS_RANK, K) - 1
    eps_given = None if eps is None else check_positive(eps, "eps") / setup.scale  # the series is standardised
    eps_choice = "given" if eps is not None else f"automatic: median distance to the {rank + 1}th neighbour"
    found = {}

    def curve_at(h, stride=1):
        # references and neighbours among the first nv - h + 1 vectors: all followed h steps
        n_traj = nv - h + 1
        q = np.arange(0, n_traj, stride)
        d, J = theiler_neighbours(X[:n_traj], K, w, queries=q)
        if eps is None:
            finite = d[:, rank][np.isfinite(d[:, rank])]
            if finite.size == 0:
                raise DataError(f"no reference point has {rank + 1} neighbours outside the Theiler window "
                                f"{w}; use a longer series or a smaller theiler window")
            eps_v = float(np.median(finite))
        else:
            eps_v = eps_given
        mask = (J >= 0) & (d <= eps_v)
        n_ref = int(mask.any(axis=1).sum())
        if n_ref < 2:
            raise DataError(f"fewer than 2 reference points have a neighbour within eps={eps_v * setup.scale:g}; "
                            "use a larger eps")
        row, col = np.nonzero(mask)
        found.update(eps=eps_v, n_ref=n_ref, n_pairs=row.size)
        dist_of = PairDistances(setup.series, h, emb.dim, emb.delay)
        return stretching_curve(dist_of, q[row], J[row, col], setup.n_batches)

    sums, counts = follow(setup, curve_at, plateau)
    neighbourhoods = {"eps": found["eps"], "eps_choice": eps_choice, "max_neighbours": K,
                      "mean_neighbours": found["n_pairs"] / found["n_ref"], "n_reference": found["n_ref"]}
    res = largest_exponent("kantz", setup, sums, counts, plateau, fit_region=fit_region, rel_tol=rel_tol,
                           min_rise=min_rise, neighbour_parameters=neighbourhoods)
    if systematic:
        again = dict(dt=dt, theiler=w, max_neighbours=K, horizon=sums.shape[1], fit_region=fit_region,
                     n_batches=n_batches, rel_tol=rel_tol, min_rise=min_rise, systematic=False)
        add_embedding_systematic(res, lambda dim, delay: kantz(x, dim=dim, delay=delay, eps=eps, **again))
        # the radius is Kantz's own choice: half and twice it (Kantz & Schreiber 2004, Sect. 5.3: vary eps)
        used = res.parameters["eps"]
        add_systematic(res, "eps", [{"eps": 0.5 * used}, {"eps": 2.0 * used}],
                       lambda eps: kantz(x, dim=emb.dim, delay=emb.delay, eps=eps, **again))
    return res
