"""Nearest neighbours on a KD-tree, with a Theiler window.

Points closer in time than the Theiler window ``w`` (``|i - j| <= w``) are
not neighbours: their closeness comes from the temporal correlation of the
trajectory, not from its return to the same region of phase space. The
search never builds an N x N distance matrix: it queries a
:class:`scipy.spatial.cKDTree` for a few more neighbours than asked, drops
those inside the window, and queries again, with more, only the points that
still lack neighbours. Since at most ``2w + 1`` points lie inside a window,
``k + 2w + 1`` neighbours always suffice, so the result is exact.

With ``circular=True`` time is periodic, as on the periodic continuation of
a series (index ``i`` and ``i + n`` are the same sample): the window is
``min(|i - j|, n - |i - j|) <= w``, so the first and the last samples are
close in time too. It still holds at most ``2w + 1`` points.

References
----------
.. [1] J. Theiler, "Spurious dimension from correlation algorithms applied to
   limited time-series data", Phys. Rev. A 34, 2427 (1986).
.. [2] J. H. Friedman, J. L. Bentley, R. A. Finkel, "An algorithm for finding
   best matches in logarithmic expected time", ACM TOMS 3, 209 (1977).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from analysis.validation import DataError, check_int

#: Query points handled per batch (bounds the memory of one query).
CHUNK = 1 << 15

_NORMS = {"euclidean": 2.0, "max": np.inf}


def _p(norm: str) -> float:
    try:
        return _NORMS[norm]
    except KeyError:
        raise DataError(f"norm must be one of {', '.join(_NORMS)}, got {norm!r}") from None


def theiler_neighbours(
    points,
    k: int = 1,
    theiler: int = 0,
    *,
    queries=None,
    n_candidates: int | None = None,
    radius: float | None = None,
    norm: str = "euclidean",
    tree: cKDTree | None = None,
    circular: bool = False,
):
    """The ``k`` nearest neighbours of each query point outside its Theiler window.

    Parameters
    ----------
    points : ndarray, shape (n, d)
        Points in time order (row ``i`` is the state at time ``i``).
    k : int
        Neighbours wanted per query point.
    theiler : int
        Theiler window ``w >= 0``: candidates with ``|i - j| <= w`` are left
        out (``w = 0`` leaves out only the point itself).
    queries : ndarray of int, optional
        Row indices of the query points (default: ``0 .. n_candidates - 1``).
    n_candidates : int, optional
        Only rows ``0 .. n_candidates - 1`` are candidates (default: all);
        used when the neighbour must be followed forward in time.
    radius : float, optional
        Only neighbours with distance ``<= radius`` (then fewer than ``k``
        may be found).
    norm : {"euclidean", "max"}
    tree : cKDTree, optional
        A tree already built on ``points[:n_candidates]`` with the same norm.
    circular : bool
        Periodic time with period ``n`` (the number of points): the window
        leaves out the candidates with ``min(|i - j|, n - |i - j|) <= w``
        (default ``False``: ``|i - j| <= w``).

    Returns
    -------
    dist : ndarray, shape (n_queries, k)
        Distances, ascending; ``inf`` where fewer than ``k`` were found.
    idx : ndarray of int, shape (n_queries, k)
        Row indices of the neighbours; ``-1`` where fewer than ``k`` were found.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2:
        raise DataError(f"points must be 2-D (n, d), got shape {points.shape}")
    n = points.shape[0]
    k = check_int(k, "k", 1)
    w = check_int(theiler, "theiler", 0)
    m = n if n_candidates is None else check_int(n_candidates, "n_candidates", 1)
    if m > n:
        raise DataError(f"n_candidates {m} exceeds the number of points {n}")
    p = _p(norm)
    q_idx = np.arange(m) if queries is None else np.asarray(queries, dtype=np.intp)
    if tree is None:
        tree = cKDTree(points[:m])
    upper = np.inf if radius is None else float(radius)
    full = min(m, k + 2 * w + 1)  # always enough
    k0 = min(full, k + min(2 * w + 1, 8))

    out_d = np.full((q_idx.size, k), np.inf)
    out_i = np.full((q_idx.size, k), -1, dtype=np.intp)
    for start in range(0, q_idx.size, CHUNK):
        rows = np.arange(start, min(start + CHUNK, q_idx.size))
        kq = k0
        while rows.size:
            d, j = tree.query(points[q_idx[rows]], k=kq, p=p, distance_upper_bound=upper)
            d = d.reshape(rows.size, kq)
            j = j.reshape(rows.size, kq)
            gap = np.abs(j - q_idx[rows, None])
            ok = np.isfinite(d) & ((np.minimum(gap, n - gap) if circular else gap) > w)
            count = ok.sum(axis=1)
            # done: k found, or the query ran out of candidates within the radius, or kq was enough
            done = (count >= k) | ~np.isfinite(d[:, -1]) | (kq >= full)
            if done.any():
                dr, jr, okr = d[done], j[done], ok[done]
                # stable order of the valid entries first, keeping ascending distance
                order = np.argsort(~okr, axis=1, kind="stable")[:, :k]
                sel_d = np.take_along_axis(dr, order, axis=1)
                sel_i = np.take_along_axis(jr, order, axis=1)
                sel_ok = np.take_along_axis(okr, order, axis=1)
                ncol = sel_d.shape[1]
                out_d[rows[done], :ncol] = np.where(sel_ok, sel_d, np.inf)
                out_i[rows[done], :ncol] = np.where(sel_ok, sel_i, -1)
            rows = rows[~done]
            kq = min(full, 2 * kq)
    return out_d, out_i


def nearest_neighbour(points, theiler: int = 0, *, n_candidates: int | None = None,
                      norm: str = "euclidean", queries=None):
    """The single nearest neighbour outside the Theiler window (see :func:`theiler_neighbours`).

    Returns
    -------
    dist : ndarray, shape (n_queries,)
    idx : ndarray of int, shape (n_queries,)
        ``-1`` where no candidate lies outside the window.
    """
    d, i = theiler_neighbours(points, 1, theiler, n_candidates=n_candidates, norm=norm, queries=queries)
    return d[:, 0], i[:, 0]
