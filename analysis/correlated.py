"""Statistics of correlated samples: the error of a time average, and whether it is stationary.

Samples taken along one trajectory (local Lyapunov exponents, per-window
estimates) are correlated in time, so the naive ``std / sqrt(n)``
underestimates the error of their mean. This module is the one home of the
estimators that account for it:

* :func:`batch_means`: non-overlapping batch means (the QR engine's error bars);
* :func:`blocking`: the Flyvbjerg–Petersen blocking analysis, with its
  plateau chosen by a test of the blocks' lag-1 correlation (after Jonsson
  2018);
* :func:`autocorrelation`, :func:`integrated_autocorrelation_time`: the
  normalised autocorrelation by FFT and ``tau_int = 1 + 2 sum_k rho_k`` with
  Sokal's automatic window;
* :func:`halves`: the difference of the means of the two halves in units of
  its standard error;
* :func:`change_point`, :func:`change_points`: a CUSUM test for a change of
  the mean within the series (Page 1954), normalised by the long-run
  variance, against the Kolmogorov distribution of the supremum of a
  Brownian bridge.

Every function takes samples of shape ``(n,)`` or ``(n, k)`` (columns:
independent quantities, e.g. the exponents) and answers per column
(:func:`change_points`: one column).

A leaf: imports only ``numpy`` and ``math``. It is the one documented
exception to the layer rule: :mod:`solvers` (which otherwise never imports
``analysis``) uses it for the error bars of the QR engine, so that the
engine and the estimators in :mod:`analysis` share one implementation.

References
----------
.. [1] H. Flyvbjerg, H. G. Petersen, "Error estimates on averages of
   correlated data", J. Chem. Phys. 91, 461 (1989).
.. [2] M. Jonsson, "Standard error estimation by an automated blocking
   method", Phys. Rev. E 98, 043304 (2018).
.. [3] N. Madras, A. D. Sokal, "The pivot algorithm: a highly efficient Monte
   Carlo method for the self-avoiding walk", J. Stat. Phys. 50, 109 (1988),
   appendix: the automatic window and the variance of ``tau_int``.
.. [4] A. D. Sokal, "Monte Carlo methods in statistical mechanics:
   foundations and new algorithms", in *Functional Integration*, NATO ASI
   Series B 361, Springer (1997), Sect. 3.
.. [5] E. S. Page, "Continuous inspection schemes", Biometrika 41, 100 (1954).
.. [6] M. Csörgő, L. Horváth, *Limit Theorems in Change-Point Analysis*,
   Wiley (1997), Sect. 2 and 4: CUSUM statistics of dependent data, the
   Brownian-bridge limit.
.. [7] T. J. Vogelsang, "Sources of nonmonotonic power when testing for a
   shift in mean of a dynamic time series", J. Econometrics 88, 283 (1999):
   why the long-run variance is estimated about the segment means.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Sokal's window constant: the window M is the smallest with M >= SOKAL_C * tau_int(M)
SOKAL_C = 5.0
#: blocking: the fewest blocks at which a plateau counts as reached (the stderr estimate's own relative
#: error is then at most 22 %; with fewer blocks the test of their correlation has too little power: on AR(1)
#: series with n / tau_int = 20 a plateau at 16 blocks came out 13 % low)
MIN_BLOCKS = 32
#: blocking: the level of the test that the blocks from the plateau level on are uncorrelated (Jonsson's 1 %)
BLOCKING_LEVEL = 0.01
#: blocking: levels with fewer blocks than this take no part in the test (their lag-1 correlation says nothing)
TEST_MIN_BLOCKS = 4
#: the change-point test's default level
CHANGE_LEVEL = 0.05


def batch_means(samples, n_batches: int = 20):
    """Standard error of the mean of correlated samples by non-overlapping batch means.

    The samples are cut into ``B = min(n_batches, n)`` consecutive batches of
    ``S = n // B`` samples; the standard error is the standard deviation of
    the batch means (``ddof=1``) over ``sqrt(B)``. Batches long compared
    with the correlation time have nearly independent means.

    Parameters
    ----------
    samples : array_like, shape (n,) or (n, k)
        Samples in time order (columns: independent quantities).
    n_batches : int
        Number of batches. The tail of ``n - B S`` samples that fills no
        batch is left out of the error estimate (not of the mean the caller
        reports).

    Returns
    -------
    stderr : ndarray, shape () or (k,)
        Standard error of the mean of each column.
    method : str
        ``"batch means (B batches of S intervals)"``, for reports.

    Raises
    ------
    ValueError
        If fewer than 2 batches can be formed.

    References
    ----------
    .. [1] H. Flyvbjerg, H. G. Petersen, J. Chem. Phys. 91, 461 (1989), Sect. 3.
    """
    s = np.asarray(samples, dtype=float)
    n = s.shape[0]
    b = min(int(n_batches), n)
    if b < 2:
        raise ValueError("need at least 2 samples for an error bar")
    size = n // b
    means = s[: b * size].reshape(b, size, *s.shape[1:]).mean(axis=1)
    return means.std(axis=0, ddof=1) / math.sqrt(b), f"batch means ({b} batches of {size} intervals)"


# --- helpers -------------------------------------------------------------------------------------------------

def _columns(samples) -> tuple[np.ndarray, bool]:
    """Samples as a float array (n, k) and whether they came as one column (n,)."""
    s = np.asarray(samples, dtype=float)
    if s.ndim not in (1, 2):
        raise ValueError(f"samples must have shape (n,) or (n, k), got {s.shape}")
    return s.reshape(s.shape[0], -1), s.ndim == 1


def _shaped(a, one: bool):
    """A per-column array back to the caller's shape: a scalar for one column."""
    a = np.asarray(a)
    return a[0].item() if one else a


def _is_constant(x: np.ndarray) -> np.ndarray:
    """Per column: no spread beyond round-off of the values' magnitude."""
    scale = np.max(np.abs(x), axis=0)
    return np.ptp(x, axis=0) <= 1e-13 * np.where(scale > 0, scale, 1.0)


def normal_quantile(p: float) -> float:
    """The ``p`` quantile of the standard normal distribution (bisection on ``math.erfc``, to 1e-12)."""
    if not 0.0 < p < 1.0:
        raise ValueError(f"need 0 < p < 1, got {p}")
    lo, hi = -40.0, 40.0
    while hi - lo > 1e-12:
        mid = 0.5 * (lo + hi)
        if 0.5 * math.erfc(-mid / math.sqrt(2.0)) < p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def chi2_quantile(p: float, dof: int) -> float:
    """The ``p`` quantile of the chi-squared distribution by the Wilson–Hilferty approximation.

    Within 1 % of the exact quantile for every ``dof >= 1`` at ``p = 0.99``
    (``dof = 1``: 6.58 against 6.63).

    References
    ----------
    .. [1] E. B. Wilson, M. M. Hilferty, "The distribution of chi-square",
       Proc. Natl. Acad. Sci. USA 17, 684 (1931).
    """
    if dof < 1:
        raise ValueError(f"need dof >= 1, got {dof}")
    h = 2.0 / (9.0 * dof)
    return dof * (1.0 - h + normal_quantile(p) * math.sqrt(h)) ** 3


def kolmogorov_sf(x: float) -> float:
    """``P(sup |B(t)| > x)`` for a Brownian bridge ``B`` on [0, 1]: ``2 sum_j (-1)^(j-1) exp(-2 j^2 x^2)``.

    The 5 % quantile is 1.358, the 1 % quantile 1.628.
    """
    if not x > 0.3:  # the series converges slowly there; the probability is above 1 - 1e-5
        return 1.0
    if math.isinf(x):
        return 0.0
    total = sum((-1) ** (j - 1) * math.exp(-2.0 * j * j * x * x) for j in range(1, 101))
    return min(1.0, max(0.0, 2.0 * total))


# --- autocorrelation -------------------------------------------------------------------------------------------

def autocorrelation(samples) -> np.ndarray:
    """Normalised autocorrelation ``rho_t = C(t) / C(0)`` of each column, by FFT.

    ``C(t) = (1/n) sum_{i < n - t} (x_i - mean)(x_{i+t} - mean)`` (the biased
    estimator, which keeps the sequence positive definite), for ``t = 0 ..
    n - 1``, from a zero-padded FFT of length at least ``2 n`` (no circular
    wrap-around). A constant column has ``rho = (1, 0, 0, ...)``.

    Parameters
    ----------
    samples : array_like, shape (n,) or (n, k)

    Returns
    -------
    rho : ndarray, shape (n,) or (n, k)

    References
    ----------
    .. [1] A. D. Sokal, in *Functional Integration*, NATO ASI Series B 361
       (1997), Sect. 3: the estimator and its FFT evaluation.
    """
    x, one = _columns(samples)
    n = x.shape[0]
    if n < 2:
        raise ValueError("need at least 2 samples for an autocorrelation")
    d = x - x.mean(axis=0)
    size = 1 << (2 * n - 1).bit_length()
    f = np.fft.rfft(d, size, axis=0)
    acov = np.fft.irfft((f * np.conj(f)).real, size, axis=0)[:n] / n
    rho = np.zeros_like(acov)
    rho[0] = 1.0
    varying = ~_is_constant(x) & (acov[0] > 0)
    rho[:, varying] = acov[:, varying] / acov[0, varying]
    return rho[:, 0] if one else rho


@dataclass(frozen=True)
class AutocorrelationTime:
    """The integrated autocorrelation time of each column (scalars for one column).

    Attributes
    ----------
    tau : float or ndarray
        ``tau_int = 1 + 2 sum_{t=1}^{M} rho_t`` in samples (so that the
        variance of the mean of ``n`` samples is ``var tau_int / n``; 1 for
        uncorrelated samples), at least ``1 / n``.
    window : int or ndarray
        The window ``M``: the smallest with ``M >= c tau_int(M)``.
    stderr : float or ndarray
        Its statistical error ``tau sqrt(2 (2 M + 1) / n)`` (Madras–Sokal).
    converged : bool or ndarray
        Whether such a window exists below ``n / 2``; otherwise ``window`` is
        ``n / 2`` and ``tau`` its value there (the series is too short for
        its correlations).
    std : float or ndarray
        The samples' standard deviation (``ddof=0``).
    mean_stderr : float or ndarray
        ``std sqrt(tau / n)``: the standard error of the mean it implies.
    """

    tau: object
    window: object
    stderr: object
    converged: object
    std: object
    mean_stderr: object


def _windowed(rho: np.ndarray, c: float):
    """Sokal's automatic window on ``rho`` (n, k): ``1 + 2 sum_{t<=M} rho_t`` at the smallest ``M >= c tau(M)``
    below n/2 (or at n/2: not found); returns (tau, M, found) per column."""
    n = rho.shape[0]
    half = max(1, n // 2)
    tau_m = 1.0 + 2.0 * np.cumsum(rho[1: half + 1], axis=0)  # tau(M) for M = 1 .. half
    m = np.arange(1, tau_m.shape[0] + 1)[:, None]
    ok = m >= c * tau_m
    found = ok.any(axis=0)
    window = np.where(found, np.argmax(ok, axis=0) + 1, tau_m.shape[0])
    return tau_m[window - 1, np.arange(rho.shape[1])], window, found


def decorrelation_time(samples, c: float = SOKAL_C):
    """How many samples apart two samples stop being correlated: ``1 + 2 sum_t |rho_t|`` with Sokal's window.

    For positively correlated samples this is the integrated
    autocorrelation time. Where the autocorrelation oscillates (local
    exponents of a flow that rotates: stretching and contraction within one
    turn cancel) ``tau_int`` is small, even below 1, while the samples stay
    correlated for as long as ``|rho|`` does; this time counts how many
    independent stretches a series holds (``n`` over it). The noise of
    ``|rho_t|`` does not cancel: it adds about ``2 M sqrt(2 / (pi n))`` (0.05
    for white noise of ``2**15`` samples).

    Parameters
    ----------
    samples : array_like, shape (n,) or (n, k)
    c : float
        Window constant.

    Returns
    -------
    tau : float or ndarray
        In samples, at least 1.
    converged : bool or ndarray
        Whether the window closed below ``n / 2``; otherwise ``tau`` is the
        sum up to ``n / 2``: the samples stay correlated over the whole
        series (a periodic signal, or a series shorter than its correlations).

    References
    ----------
    .. [1] A. D. Sokal, in *Functional Integration*, NATO ASI Series B 361
       (1997), Sect. 3: the automatic window, here applied to ``|rho_t|``.
    """
    x, one = _columns(samples)
    tau, _, found = _windowed(np.abs(autocorrelation(x)), c)
    return _shaped(np.maximum(tau, 1.0), one), _shaped(found, one)


def integrated_autocorrelation_time(samples, c: float = SOKAL_C) -> AutocorrelationTime:
    """Integrated autocorrelation time with Sokal's automatic window.

    The convention is ``tau_int = 1 + 2 sum_{t>=1} rho_t``: uncorrelated
    samples have 1, an AR(1) process ``x_{i+1} = phi x_i + noise`` has
    ``(1 + phi) / (1 - phi)``, and ``n / tau_int`` samples are worth as much
    as that many independent ones. The sum runs to the smallest window ``M``
    with ``M >= c tau_int(M)``: long enough that the neglected tail is
    ``~exp(-c)``, short enough that the noise of ``rho_t`` at large ``t``
    does not swamp the sum.

    Parameters
    ----------
    samples : array_like, shape (n,) or (n, k)
    c : float
        Window constant (Sokal recommends 4 to 10; default 5).

    Returns
    -------
    AutocorrelationTime

    References
    ----------
    .. [1] N. Madras, A. D. Sokal, J. Stat. Phys. 50, 109 (1988), appendix C.
    .. [2] A. D. Sokal, in *Functional Integration*, NATO ASI Series B 361
       (1997), Sect. 3, eq. (3.19) and the automatic windowing procedure.
    """
    x, one = _columns(samples)
    n = x.shape[0]
    tau, window, found = _windowed(autocorrelation(x), c)
    tau = np.maximum(tau, 1.0 / n)
    std = x.std(axis=0)
    return AutocorrelationTime(
        tau=_shaped(tau, one), window=_shaped(window, one),
        stderr=_shaped(tau * np.sqrt(2.0 * (2.0 * window + 1.0) / n), one), converged=_shaped(found, one),
        std=_shaped(std, one), mean_stderr=_shaped(std * np.sqrt(tau / n), one))


# --- blocking --------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Blocking:
    """A Flyvbjerg–Petersen blocking analysis (per column; scalars and one list for one column).

    Attributes
    ----------
    n_blocks : ndarray of int, shape (L,)
        Blocks at level ``l = 0 .. L-1`` (level ``l``: averages of ``2**l``
        consecutive samples; a block left over at an odd count is dropped).
    level_stderr : ndarray, shape (L,) or (L, k)
        The standard error of the mean at each level, ``sqrt(c0 / (n_l - 1))``
        with ``c0`` the blocks' variance.
    level_stderr_error : ndarray, shape (L,) or (L, k)
        Its own uncertainty, ``level_stderr / sqrt(2 (n_l - 1))``.
    statistic : ndarray, shape (L,) or (L, k)
        The test statistic ``M_l`` from level ``l`` on (zero where untested).
    dof : ndarray of int, shape (L,)
        Its degrees of freedom: the tested levels from ``l`` on.
    plateau_level : int or None, or list of them
        The plateau: the first level with at least ``min_blocks`` blocks from
        which the blocks of every level are uncorrelated by the test (None:
        none).
    reached : bool or ndarray of bool
        Whether a plateau was found.
    stderr : float or ndarray
        The standard error at the plateau, corrected for the blocks' residual
        positive lag-1 correlation; without a plateau, the estimate at the
        last level with at least ``min_blocks`` blocks (level 0 if none has
        so many).
    stderr_error : float or ndarray
        The uncertainty of ``stderr``.
    bound : str or None, or list of them
        Without a plateau, what ``stderr`` is: ``"lower"`` where the blocks
        of that level are still positively correlated (the estimates still
        grow with the level: the error is larger), ``"upper"`` where they
        are negatively correlated (they still fall: short-time fluctuations
        that cancel over longer times, the error is smaller); None at a
        plateau.
    """

    n_blocks: np.ndarray
    level_stderr: np.ndarray
    level_stderr_error: np.ndarray
    statistic: np.ndarray
    dof: np.ndarray
    plateau_level: object
    reached: object
    stderr: object
    stderr_error: object
    bound: object = None


def blocking(samples, min_blocks: int = MIN_BLOCKS, level: float = BLOCKING_LEVEL) -> Blocking:
    """Standard error of the mean of correlated samples by the blocking analysis.

    Flyvbjerg and Petersen average neighbouring samples pairwise, again and
    again: the standard error estimated from the blocks of level ``l``
    (``2**l`` samples each) grows with ``l`` while the blocks are
    correlated and stays level (a plateau) once they are not; there it is
    the error of the mean. Where the plateau starts is decided by a test
    after Jonsson (2018): at each level the blocks' lag-1 autocorrelation
    ``r_l``, centred by its bias ``-1 / n_l`` under independence and scaled
    by ``sqrt(n_l)``, is close to standard normal if the blocks are
    uncorrelated, so ``M_j = sum_{l >= j} n_l (r_l + 1 / n_l)^2`` is close to
    chi-squared with as many degrees of freedom as levels ``l >= j`` take
    part (those with at least :data:`TEST_MIN_BLOCKS` blocks). The plateau
    is the first level ``j`` with at least ``min_blocks`` blocks at which
    ``M_j`` stays below the chi-squared quantile ``1 - level``
    (:func:`chi2_quantile`). Without one the series is too short for its
    correlation time: the estimate at the last level with enough blocks bounds
    the error from below while the blocks are positively correlated there,
    from above while they are negatively correlated (``bound``).

    Parameters
    ----------
    samples : array_like, shape (n,) or (n, k)
        Samples in time order.
    min_blocks : int
        Fewest blocks at a plateau (default :data:`MIN_BLOCKS`).
    level : float
        Level of the test (default 1 %, Jonsson's choice).

    Returns
    -------
    Blocking

    Raises
    ------
    ValueError
        Fewer than 4 samples.

    References
    ----------
    .. [1] H. Flyvbjerg, H. G. Petersen, J. Chem. Phys. 91, 461 (1989),
       Sect. 3: the blocking transformation, ``c0 / (n' - 1)`` and its error.
    .. [2] M. Jonsson, Phys. Rev. E 98, 043304 (2018): the automated choice
       of the level from the blocks' lag-1 autocovariances.
    """
    x, one = _columns(samples)
    if x.shape[0] < 4:
        raise ValueError("need at least 4 samples for a blocking analysis")
    constant = _is_constant(x)
    counts, errs, z2, lag1 = [], [], [], []
    blocks = x
    while blocks.shape[0] >= 2:
        n_l = blocks.shape[0]
        d = blocks - blocks.mean(axis=0)
        c0 = np.mean(d * d, axis=0)
        c1 = np.sum(d[:-1] * d[1:], axis=0) / n_l
        r1 = np.where(c0 > 0, c1 / np.where(c0 > 0, c0, 1.0), 0.0)
        counts.append(n_l)
        errs.append(np.sqrt(c0 / (n_l - 1)))
        lag1.append(r1 + 1.0 / n_l)
        z2.append(np.where(constant, 0.0, n_l * (r1 + 1.0 / n_l) ** 2) if n_l >= TEST_MIN_BLOCKS
                  else np.zeros(x.shape[1]))
        m = n_l // 2
        blocks = 0.5 * (blocks[0: 2 * m: 2] + blocks[1: 2 * m: 2])
    n_blocks = np.array(counts)
    se = np.array(errs)
    se = np.where(constant[None, :], 0.0, se)
    se_err = se / np.sqrt(2.0 * (n_blocks[:, None] - 1.0))
    tested = n_blocks >= TEST_MIN_BLOCKS
    z2 = np.array(z2)
    stat = np.cumsum(z2[::-1], axis=0)[::-1]
    dof = np.cumsum(tested[::-1])[::-1]
    plateau, reached, chosen, chosen_err, bounds = [], [], [], [], []
    for c in range(x.shape[1]):
        level_found = None
        for j in np.flatnonzero(n_blocks >= min_blocks):
            if constant[c] or (dof[j] > 0 and stat[j, c] < chi2_quantile(1.0 - level, int(dof[j]))):
                level_found = int(j)
                break
        plateau.append(level_found)
        reached.append(level_found is not None)
        if level_found is not None:
            j = level_found
            # the residual lag-1 correlation of the blocks, the first term of the exact variance of the mean
            # beyond c0 (FP eq. 7); a negative one (noise or anticorrelated blocks) does not shrink the error
            factor = 1.0 + 2.0 * max(0.0, float(lag1[j][c]))
            chosen.append(se[j, c] * math.sqrt(factor))
            chosen_err.append(chosen[-1] * math.sqrt(1.0 / (2.0 * (n_blocks[j] - 1.0)) + 1.0 / n_blocks[j]))
            bounds.append(None)
        else:
            enough = np.flatnonzero(n_blocks >= min_blocks)
            j = int(enough[-1]) if enough.size else 0
            chosen.append(se[j, c])
            chosen_err.append(se_err[j, c])
            bounds.append("lower" if lag1[j][c] > 0 else "upper")
    return Blocking(
        n_blocks=n_blocks, level_stderr=se[:, 0] if one else se, level_stderr_error=se_err[:, 0] if one else se_err,
        statistic=stat[:, 0] if one else stat, dof=dof, plateau_level=plateau[0] if one else plateau,
        reached=_shaped(np.array(reached), one), stderr=_shaped(np.array(chosen), one),
        stderr_error=_shaped(np.array(chosen_err), one), bound=bounds[0] if one else bounds)


# --- stationarity --------------------------------------------------------------------------------------------

def halves(samples):
    """Difference of the means of the second and the first half in units of its standard error.

    Each half's standard error is its own blocking estimate
    (:func:`blocking`: robust where the autocorrelation oscillates, which
    the windowed ``tau_int`` is not), so a change of regime between the
    halves does not inflate it. For a stationary series the result is close
    to standard normal; ``inf`` if both halves are constant and differ, 0 if
    they are equal.

    Parameters
    ----------
    samples : array_like, shape (n,) or (n, k), n >= 8

    Returns
    -------
    z : float or ndarray
    """
    x, one = _columns(samples)
    n = x.shape[0]
    if n < 8:
        raise ValueError("need at least 8 samples to compare the halves")
    a, b = x[: n // 2], x[n // 2:]
    ea = np.asarray(blocking(a).stderr).reshape(-1)
    eb = np.asarray(blocking(b).stderr).reshape(-1)
    diff = b.mean(axis=0) - a.mean(axis=0)
    err = np.sqrt(ea ** 2 + eb ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(err > 0, diff / np.where(err > 0, err, 1.0), np.where(diff == 0, 0.0, np.sign(diff) * np.inf))
    return _shaped(z, one)


@dataclass(frozen=True)
class ChangePoint:
    """The CUSUM test for one change of the mean (per column; scalars for one column).

    Attributes
    ----------
    statistic : float or ndarray
        ``max_k |S_k| / sqrt(n sigma_lr^2)``, ``S_k`` the partial sums of the
        deviations from the mean, ``sigma_lr^2 = n stderr^2`` the long-run
        variance of the residuals about the two segment means, ``stderr``
        their blocking estimate.
    p_value : float or ndarray
        ``P(sup |B| > statistic)`` for a Brownian bridge ``B``
        (:func:`kolmogorov_sf`).
    index : int or ndarray
        Where the change is: the number of samples before it (argmax of
        ``|S_k|``).
    detected : bool or ndarray
        ``p_value < level``.
    """

    statistic: object
    p_value: object
    index: object
    detected: object


def change_point(samples, level: float = CHANGE_LEVEL) -> ChangePoint:
    """CUSUM test for a change of the mean within a series of correlated samples.

    The partial sums ``S_k = sum_{i <= k} (x_i - mean)`` of a stationary
    series, divided by ``sqrt(n sigma_lr^2)``, converge to a Brownian bridge
    (for weakly dependent samples, with the long-run variance ``sigma_lr^2
    = var tau_int``), so their largest modulus follows the Kolmogorov
    distribution (5 % quantile 1.358); a change of the mean makes it grow
    like ``sqrt(n)`` and puts its maximum at the change. The long-run
    variance is estimated by blocking (:func:`blocking`) from the residuals
    about the means before and after the candidate change: estimated about
    the overall mean it would contain the change itself, and a large change
    would hide itself (Vogelsang 1999).

    Parameters
    ----------
    samples : array_like, shape (n,) or (n, k), n >= 8
    level : float
        Level of the test (default 5 %).

    Returns
    -------
    ChangePoint

    References
    ----------
    .. [1] E. S. Page, Biometrika 41, 100 (1954): the CUSUM scheme.
    .. [2] M. Csörgő, L. Horváth, *Limit Theorems in Change-Point Analysis*,
       Wiley (1997): the Brownian-bridge limit for dependent samples.
    .. [3] T. J. Vogelsang, J. Econometrics 88, 283 (1999): the long-run
       variance about the segment means.
    """
    x, one = _columns(samples)
    n = x.shape[0]
    if n < 8:
        raise ValueError("need at least 8 samples for a change-point test")
    s = np.cumsum(x - x.mean(axis=0), axis=0)[:-1]  # S_k, k = 1 .. n-1
    k = np.argmax(np.abs(s), axis=0) + 1
    stats, pvals = [], []
    for col in range(x.shape[1]):
        kk = int(k[col])
        xc = x[:, col]
        resid = np.concatenate([xc[:kk] - xc[:kk].mean(), xc[kk:] - xc[kk:].mean()])
        lrv = n * float(blocking(resid).stderr) ** 2
        top = abs(float(s[kk - 1, col]))
        if lrv > 0 and not _is_constant(xc[:, None])[0]:
            stat = top / math.sqrt(n * lrv)
        else:
            stat = 0.0 if top <= 1e-13 * n * max(float(np.max(np.abs(xc))), 1e-300) else math.inf
        stats.append(stat)
        pvals.append(kolmogorov_sf(stat))
    stats, pvals = np.array(stats), np.array(pvals)
    return ChangePoint(statistic=_shaped(stats, one), p_value=_shaped(pvals, one), index=_shaped(k, one),
                       detected=_shaped(pvals < level, one))


def change_points(samples, level: float = CHANGE_LEVEL, min_size: int = 32, max_points: int = 8) -> list[int]:
    """Changes of the mean in one series by binary segmentation with :func:`change_point`.

    The whole series is tested; where a change is detected it is cut there
    and each part of at least ``2 * min_size`` samples is tested again, each
    test at ``level``, until no part shows a change or ``max_points`` are
    found.

    Parameters
    ----------
    samples : array_like, shape (n,)
    level : float
        As in :func:`change_point`.
    min_size : int
        Fewest samples of a part that is tested (at least 8).
    max_points : int

    Returns
    -------
    list of int
        Sorted indices (samples before each change).

    References
    ----------
    .. [1] A. J. Scott, M. Knott, "A cluster analysis method for grouping
       means in the analysis of variance", Biometrics 30, 507 (1974): binary
       segmentation.
    """
    x = np.asarray(samples, dtype=float)
    if x.ndim != 1:
        raise ValueError("change_points takes one series")
    min_size = max(8, int(min_size))
    found, todo = [], [(0, x.size)]
    while todo and len(found) < max_points:
        a, b = todo.pop(0)
        if b - a < max(2 * min_size, 8):
            continue
        cp = change_point(x[a:b], level)
        if cp.detected:
            cut = a + int(cp.index)
            found.append(cut)
            todo += [(a, cut), (cut, b)]
    return sorted(found)
