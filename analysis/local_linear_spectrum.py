"""Lyapunov spectrum from data: local linear fits of the tangent maps, then QR.

Along the trajectory ``X_0, X_s, X_2s, ...`` (``s`` samples apart), the
tangent map at each reference point ``X_r`` is estimated by an affine
least-squares fit ``X_{j+s} - <X_{j+s}> ~ J_r (X_j - <X_j>)`` over ``X_r``
and its ``k`` nearest neighbours ``X_j`` (max norm, outside the Theiler
window). The fitted Jacobians are multiplied along the trajectory and
re-orthonormalised by QR at each step (Benettin); the time averages of
``log |R_ii|`` are the exponents.

The state ``X`` can be the delay vectors of one series, or several
observables (several sites of a field), each optionally delay-embedded.
Channels are scaled to unit variance before the search and the fits (a
linear change of coordinates, which leaves the exponents unchanged), so
that observables in different units weigh alike in the max norm; the
scaling cannot overflow (:func:`analysis.validation.standardised`), so a
series in any units gives the same exponents.

Automatic choices for one series (each reported in ``parameters``):

- the delay: the earlier of the first minimum of the time-delayed mutual
  information (Fraser & Swinney 1986) and the lag where the
  autocorrelation falls below ``1/e`` (:func:`analysis.embedding.choose_delay`,
  ``"earliest"``). The autocorrelation alone overshoots for a flow with a
  slow component (the lobe switching of Lorenz's x): its ``1/e`` lag then
  spans so much of the orbit that the reconstructed attractor is folded at
  the scale of the neighbourhoods, where the local maps are no longer
  linear (on Lorenz x at ``dt = 0.01`` it gave 32 samples, fits with a
  relative residual of 0.12 and lambda_1 = 2.8 against 0.906; the mutual
  information's minimum is at 18). The mutual information alone
  overshoots for a map, where a fluctuation near its floor passes for a
  minimum;
- the step of the fitted maps: the delay. Over one sample of a finely
  sampled flow the map is close to the identity and the error of each fit
  (divided by ``step * dt``) dominates the exponent; over one delay the
  coordinates have changed by as much as the embedding resolves, while the
  map stays local. For a map (delay 1) this is TISEAN's step of 1.

With a delay embedding of dimension ``m`` larger than the attractor
needs, the spurious exponents of the extra directions are as unreliable as
in TISEAN; the positive and zero exponents are the robust part.

References
----------
.. [1] M. Sano, Y. Sawada, "Measurement of the Lyapunov spectrum from a
   chaotic time series", Phys. Rev. Lett. 55, 1082 (1985).
.. [2] J.-P. Eckmann, S. Oliffson Kamphorst, D. Ruelle, S. Ciliberto,
   "Liapunov exponents from time series", Phys. Rev. A 34, 4971 (1986).
.. [3] R. Hegger, H. Kantz, T. Schreiber, Chaos 9, 413 (1999): TISEAN
   ``lyap_spec`` (k nearest neighbours in the max norm, 30 by default;
   affine one-step fit; exponents per sample).
.. [4] G. Benettin, L. Galgani, A. Giorgilli, J.-M. Strelcyn, Meccanica 15,
   9 (1980): the QR procedure.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from analysis.embedding import Embedding, embed
from analysis.neighbours import theiler_neighbours
from analysis.spectrum_measures import count_positive, kaplan_yorke_dimension
from analysis.validation import (DataError, as_multivariate, batch_stderr, check_int, check_length, check_positive,
                                 standardised)

#: TISEAN lyap_spec's default number of neighbours.
NEIGHBOURS = 30
#: Number of batches for the error bars.
N_BATCHES = 20
#: Reference points whose fits are solved together (bounds memory).
FIT_BLOCK = 4096


@dataclass
class DataSpectrumResult:
    """A Lyapunov spectrum estimated from data.

    Attributes
    ----------
    exponents : ndarray, shape (D,)
        Descending, per time unit (per sample when ``dt = 1``).
    stderr : ndarray, shape (D,)
        Batch-means standard errors, in the same order.
    local_exponents : ndarray, shape (n_steps, D)
        ``log |R_ii| / (step * dt)`` of every QR step after the alignment,
        columns in QR order (that of :attr:`exponents` before sorting).
    kaplan_yorke_dimension : float or None
        From :func:`analysis.spectrum_measures.kaplan_yorke_dimension`
        (``None`` if the exponents sum to ``>= 0``).
    n_positive : int
        Exponents positive beyond 2 standard errors.
    dt : float
    step : int
        Samples spanned by each fitted tangent map.
    neighbours : int
        Neighbours per local fit (the reference point is fitted as well).
    theiler : int
    align : int
        Initial QR steps discarded while the tangent vectors align.
    embedding : Embedding
    n_points : int
        Samples in the series.
    fit_rms : float
        RMS residual of the local fits relative to the spread of the images
        (a diagnostic: near 1 means the local maps explain nothing).
    parameters : dict
        Every parameter actually used, automatic choices marked.
    """

    exponents: np.ndarray
    stderr: np.ndarray
    local_exponents: np.ndarray = field(repr=False)
    kaplan_yorke_dimension: float | None
    n_positive: int
    dt: float
    step: int
    neighbours: int
    theiler: int
    align: int
    embedding: Embedding = field(repr=False)
    n_points: int
    fit_rms: float
    parameters: dict = field(repr=False)

    @property
    def max_exponent(self) -> float:
        return float(self.exponents[0])


def default_neighbours(state_dim: int) -> int:
    """TISEAN's 30, or twice the parameters of one affine fit when that is more."""
    return max(NEIGHBOURS, 2 * (state_dim + 1))


def min_length(dim: int = 1, delay: int = 1, channels: int = 1, *, step: int = 1, neighbours: int | None = None,
               theiler: int = 0, align: int = 0, n_batches: int = N_BATCHES) -> int:
    """Shortest series :func:`lyapunov_spectrum_from_data` accepts for these parameters.

    ``(dim - 1) * delay`` samples for the first delay vector, then enough
    vectors that each reference point has ``neighbours`` candidates (whose
    images exist) outside its Theiler window, and ``align + 2 * n_batches``
    QR steps of ``step`` samples.
    """
    dim = check_int(dim, "dim")
    delay = check_int(delay, "delay")
    channels = check_int(channels, "channels")
    step = check_int(step, "step")
    k = default_neighbours(dim * channels) if neighbours is None else check_int(neighbours, "neighbours")
    theiler = check_int(theiler, "theiler", 0)
    align = check_int(align, "align", 0)
    n_batches = check_int(n_batches, "n_batches", 2)
    n_vec = max(k + 2 * theiler + 1 + step, (align + 2 * n_batches) * step + 1)
    return (dim - 1) * delay + n_vec


def local_jacobians(X, refs, step: int, k: int, theiler: int, *, tree=None):
    """Fitted tangent maps ``J_r`` (shape ``(len(refs), D, D)``) and the relative RMS residual.

    Each fit uses the reference point and its ``k`` nearest neighbours (max
    norm, outside the Theiler window) among the vectors whose image
    ``step`` samples later exists; the affine part is removed by centring
    on the neighbourhood means (``numpy.linalg.pinv``, batched).
    """
    nv, D = X.shape
    n_cand = nv - step
    _, nb = theiler_neighbours(X, k, theiler, queries=refs, n_candidates=n_cand, norm="max", tree=tree)
    if (nb < 0).any():
        raise DataError(f"some reference points have fewer than {k} neighbours outside the Theiler window "
                        f"{theiler}; use fewer neighbours, a smaller theiler window or a longer series")
    members = np.concatenate([refs[:, None], nb], axis=1)  # (n_ref, k + 1)
    J = np.empty((refs.size, D, D))
    res2 = spread2 = 0.0
    for start in range(0, refs.size, FIT_BLOCK):
        m = members[start: start + FIT_BLOCK]
        A = X[m]
        B = X[m + step]
        A = A - A.mean(axis=1, keepdims=True)
        B = B - B.mean(axis=1, keepdims=True)
        JT = np.linalg.pinv(A) @ B  # (n, D, D): B ~ A @ J^T
        J[start: start + FIT_BLOCK] = np.swapaxes(JT, 1, 2)
        res2 += float(np.sum((B - A @ JT) ** 2))
        spread2 += float(np.sum(B ** 2))
    return J, float(np.sqrt(res2 / spread2)) if spread2 > 0 else float("nan")


def qr_exponents(J) -> np.ndarray:
    """``log |R_ii|`` of each step of the QR procedure on the product of the ``J``'s (in order)."""
    D = J.shape[1]
    Q = np.eye(D)
    out = np.empty((J.shape[0], D))
    for t in range(J.shape[0]):
        Q, R = np.linalg.qr(J[t] @ Q)
        out[t] = np.log(np.abs(np.diagonal(R)))
    return out


def lyapunov_spectrum_from_data(
    x,
    *,
    dt: float | None = None,
    dim: int | None = None,
    delay: int | None = None,
    step: int | None = None,
    neighbours: int | None = None,
    theiler: int = 0,
    align: int | None = None,
    n_batches: int = N_BATCHES,
    dim_method: str = "fnn",
    delay_method: str | None = None,
) -> DataSpectrumResult:
    """Lyapunov spectrum of a series by local linear fits (Sano–Sawada / Eckmann) and QR.

    Parameters
    ----------
    x : array_like, shape (n,) or (n, c)
        One series (delay-embedded, ``dim`` and ``delay`` chosen
        automatically unless given) or ``c`` observables, e.g. ``c`` sites
        of a field (used as the state, or delay-embedded with ``dim`` delays
        at lag ``delay`` each).
    dt : float, optional
        Sampling interval (default 1: exponents per sample).
    dim, delay : int, optional
        Embedding; see :func:`analysis.embedding.embed`.
    step : int, optional
        Samples spanned by each fitted tangent map. ``None``: the
        embedding delay (1 for a map, or for several observables without
        delays; TISEAN's 1).
    neighbours : int, optional
        ``k`` nearest neighbours per fit (default ``max(30, 2 (D + 1))``
        for a state of dimension ``D``).
    theiler : int
        Theiler window of the neighbour search (0: only the point itself is
        left out; it is added back to the fit).
    align : int, optional
        Initial QR steps discarded while the tangent vectors align
        (default: 5% of the steps).
    n_batches : int
        Batches for the error bars.
    dim_method, delay_method : str
        Automatic embedding choices for one series (see
        :func:`analysis.embedding.embed`). ``delay_method=None``:
        ``"earliest"`` (see above).

    Returns
    -------
    DataSpectrumResult

    Raises
    ------
    DataError
        (a ``ValueError``) for NaN or inf, a constant or too short series or
        channel, or impossible parameters.

    References
    ----------
    .. [1] M. Sano, Y. Sawada, Phys. Rev. Lett. 55, 1082 (1985).
    .. [2] J.-P. Eckmann, S. Oliffson Kamphorst, D. Ruelle, S. Ciliberto, Phys. Rev. A 34, 4971 (1986).
    .. [3] TISEAN ``lyap_spec`` (R. Hegger, H. Kantz, T. Schreiber, Chaos 9, 413 (1999)).
    """
    arr = as_multivariate(x)
    dt = 1.0 if dt is None else check_positive(dt, "dt")
    step_given = step is not None
    if step_given:
        step = check_int(step, "step")
    theiler = check_int(theiler, "theiler", 0)
    n_batches = check_int(n_batches, "n_batches", 2)
    scaled, _ = standardised(arr, per_channel=True)
    emb = embed(scaled if arr.shape[1] > 1 else scaled[:, 0], dim, delay, dim_method=dim_method,
                delay_method="earliest" if delay_method is None else delay_method)
    if not step_given:
        step = emb.delay
    X = emb.vectors
    nv, D = X.shape
    k = default_neighbours(D) if neighbours is None else check_int(neighbours, "neighbours")
    if k < D + 1:
        raise DataError(f"a local affine fit in {D} dimensions needs at least {D + 1} neighbours, got {k}")
    n_steps = (nv - 1) // step
    a = max(0, n_steps // 20) if align is None else check_int(align, "align", 0)
    needed = min_length(emb.dim, emb.delay, emb.channels, step=step, neighbours=k, theiler=theiler, align=a,
                        n_batches=n_batches)
    check_length(arr.shape[0], needed,
                 f"the local-linear spectrum (state dimension {D}, step={step}, neighbours={k}, theiler={theiler})",
                 "use a longer series, or fewer neighbours, a smaller embedding or step")
    refs = np.arange(n_steps) * step
    J, fit_rms = local_jacobians(X, refs, step, k, theiler)
    local = qr_exponents(J)[a:] / (step * dt)
    mean = local.mean(axis=0)
    err = batch_stderr(local, n_batches)
    order = np.argsort(mean)[::-1]
    exps, errs = mean[order], err[order]
    params = {
        **emb.describe(),
        "state_dim": D, "step": step, "step_choice": "given" if step_given else "automatic: the delay",
        "neighbours": k,
        "neighbours_choice": "given" if neighbours is not None else "automatic: max(30, 2 (D + 1))",
        "theiler": theiler, "align": a, "align_choice": "given" if align is not None else "automatic: 5% of the steps",
        "n_steps": int(local.shape[0]), "n_batches": n_batches, "dt": dt, "norm": "max",
        "channels_scaled_to_unit_variance": True,
    }
    return DataSpectrumResult(
        exponents=exps, stderr=errs, local_exponents=local, kaplan_yorke_dimension=kaplan_yorke_dimension(exps),
        n_positive=count_positive(exps, errs), dt=dt, step=step, neighbours=k, theiler=theiler, align=a,
        embedding=emb, n_points=int(arr.shape[0]), fit_rms=fit_rms, parameters=params,
    )
