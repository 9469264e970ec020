"""Delay embedding, with automatic choices of the delay and the dimension.

A scalar series ``x`` becomes the delay vectors
``X_i = (x_i, x_{i+tau}, ..., x_{i+(m-1) tau})``; a multivariate series
``(n, c)`` becomes ``(x_i, x_{i+tau}, ...)`` with each ``x_i`` a row of
``c`` channels (channel-fastest within one delay). Row ``i`` of the
embedding follows row ``i - 1`` by one sample, so ``X_{i+k}`` is ``X_i``
``k`` samples later.

Automatic choices, each reported in the result:

- delay: the first lag where the autocorrelation falls below ``1/e``
  (the default of the divergence estimators), the first minimum of the
  time-delayed mutual information (Fraser & Swinney; a map's decays
  without one), or the earlier of the two (``"earliest"``, the default of
  the local-linear spectrum: see :func:`choose_delay`);
- dimension: the smallest ``m`` whose fraction of false nearest neighbours
  is below a threshold (Kennel, Brown & Abarbanel), or the smallest ``m``
  where Cao's ``E1(m)`` has saturated near 1 (Cao).

References
----------
.. [1] F. Takens, "Detecting strange attractors in turbulence", Lecture Notes
   in Mathematics 898 (1981).
.. [2] A. M. Fraser, H. L. Swinney, "Independent coordinates for strange
   attractors from mutual information", Phys. Rev. A 33, 1134 (1986).
.. [3] M. B. Kennel, R. Brown, H. D. I. Abarbanel, "Determining embedding
   dimension for phase-space reconstruction using a geometrical
   construction", Phys. Rev. A 45, 3403 (1992).
.. [4] L. Cao, "Practical method for determining the minimum embedding
   dimension of a scalar time series", Physica D 110, 43 (1997).
.. [5] R. Hegger, H. Kantz, T. Schreiber, "Practical implementation of
   nonlinear time series methods: The TISEAN package", Chaos 9, 413 (1999):
   ``mutual`` (equal-width boxes), ``false_nearest``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from analysis.neighbours import nearest_neighbour
from analysis.validation import DataError, EstimatorFailure, as_multivariate, as_series, check_int, check_length

DELAY_METHODS = ("mutual_information", "autocorrelation", "earliest")
DIM_METHODS = ("fnn", "cao")

#: Default bins per axis of the mutual-information histogram (TISEAN ``mutual`` uses 16).
MI_BINS = 16
#: Fraction of false nearest neighbours under which a dimension is accepted.
FNN_THRESHOLD = 0.01
#: Kennel et al.'s tolerances: distance ratio and attractor-size criterion.
FNN_RTOL, FNN_ATOL = 15.0, 2.0
#: Cao's E1(m) counts as saturated once it reaches this.
CAO_THRESHOLD = 0.9


@dataclass
class DelayChoice:
    """An automatic choice of the embedding delay.

    Attributes
    ----------
    delay : int
        The chosen delay in samples.
    method : str
        The criterion that gave :attr:`delay`: ``"mutual_information"``
        (first minimum) or ``"autocorrelation"`` (first lag below ``1/e``).
    lags : ndarray of int
        Lags at which :attr:`curve` was computed (from 0).
    curve : ndarray
        Mutual information in nats, or the normalised autocorrelation.
    note : str or None
        With ``method="earliest"``: which criterion gave the delay, and why.
    """

    delay: int
    method: str
    lags: np.ndarray = field(repr=False)
    curve: np.ndarray = field(repr=False)
    note: str | None = None


@dataclass
class DimensionChoice:
    """An automatic choice of the embedding dimension.

    Attributes
    ----------
    dim : int
    method : str
        ``"fnn"`` or ``"cao"``.
    dims : ndarray of int
        Dimensions at which :attr:`curve` was computed.
    curve : ndarray
        Fraction of false nearest neighbours (fnn) or ``E1(m)`` (cao).
    threshold : float
        The criterion that picked :attr:`dim`.
    """

    dim: int
    method: str
    dims: np.ndarray = field(repr=False)
    curve: np.ndarray = field(repr=False)
    threshold: float


@dataclass
class Embedding:
    """Delay vectors and how they were made.

    Attributes
    ----------
    vectors : ndarray, shape (n - (dim - 1) * delay, dim * channels)
    dim, delay : int
        Delays per channel and the lag between them, in samples.
    channels : int
    delay_choice : DelayChoice or None
        How the delay was chosen (``None`` when it was given).
    dim_choice : DimensionChoice or None
        How the dimension was chosen (``None`` when it was given).
    dim_source, delay_source : str
        ``"given"``, ``"automatic: <method>"``, or the default used for
        several observables.
    """

    vectors: np.ndarray = field(repr=False)
    dim: int
    delay: int
    channels: int = 1
    delay_choice: DelayChoice | None = None
    dim_choice: DimensionChoice | None = None

    dim_source: str = "given"
    delay_source: str = "given"

    def describe(self) -> dict:
        """The parameters used, automatic choices marked (for reports and JSON)."""
        return {
            "dim": self.dim,
            "delay": self.delay,
            "channels": self.channels,
            "dim_choice": self.dim_source,
            "delay_choice": self.delay_source,
        }


def min_length_embedding(dim: int, delay: int) -> int:
    """Shortest series that gives one delay vector of ``dim`` delays at lag ``delay``."""
    return (check_int(dim, "dim") - 1) * check_int(delay, "delay") + 1


def delay_vectors(x, dim: int, delay: int = 1) -> np.ndarray:
    """Delay vectors of a scalar ``(n,)`` or multivariate ``(n, c)`` series.

    Parameters
    ----------
    x : array_like, shape (n,) or (n, c)
    dim : int
        Number of delays per channel (``dim = 1``: the series itself).
    delay : int
        Lag between delays, in samples.

    Returns
    -------
    ndarray, shape (n - (dim - 1) * delay, dim * c)
        Row ``i`` is ``(x_i, x_{i+delay}, ..., x_{i+(dim-1) delay})``.
    """
    arr = np.asarray(x, dtype=float)
    arr = arr[:, None] if arr.ndim == 1 else arr
    dim = check_int(dim, "dim")
    delay = check_int(delay, "delay")
    span = (dim - 1) * delay
    check_length(arr.shape[0], span + 1, f"a delay embedding with dim={dim}, delay={delay}",
                 "use a smaller dim or delay")
    n_vec = arr.shape[0] - span
    return np.concatenate([arr[j * delay: j * delay + n_vec] for j in range(dim)], axis=1)


# --- delay ----------------------------------------------------------------------------------


def mutual_information(x, max_lag: int, bins: int = MI_BINS) -> np.ndarray:
    """Time-delayed mutual information ``I(tau)`` in nats, for ``tau = 0 .. max_lag``.

    Equal-width boxes on the range of ``x`` (as TISEAN's ``mutual``).

    References
    ----------
    .. [1] A. M. Fraser, H. L. Swinney, Phys. Rev. A 33, 1134 (1986).
    """
    x = as_series(x)
    max_lag = check_int(max_lag, "max_lag", 1)
    bins = check_int(bins, "bins", 2)
    check_length(x.size, max_lag + 2, f"mutual information up to lag {max_lag}", "use a smaller max_lag")
    lo, hi = x.min(), x.max()
    b = np.minimum(((x - lo) / (hi - lo) * bins).astype(np.intp), bins - 1)
    out = np.empty(max_lag + 1)
    for tau in range(max_lag + 1):
        a, c = b[: b.size - tau], b[tau:]
        joint = np.bincount(a * bins + c, minlength=bins * bins).astype(float)
        joint /= joint.sum()
        pa = joint.reshape(bins, bins).sum(axis=1)
        pc = joint.reshape(bins, bins).sum(axis=0)
        outer = np.outer(pa, pc).ravel()
        nz = joint > 0
        out[tau] = float(np.sum(joint[nz] * np.log(joint[nz] / outer[nz])))
    return out


def independence_level(n: int, bins: int = MI_BINS) -> float:
    """Expected mutual information of ``n`` independent pairs in ``bins x bins`` boxes.

    The bias ``(bins - 1)^2 / (2 n)`` of the plug-in estimator (G. A. Miller,
    1955; M. S. Roulston, Physica D 125, 285 (1999)).
    """
    return (bins - 1) ** 2 / (2.0 * n)


def autocorrelation(x, max_lag: int) -> np.ndarray:
    """Normalised autocorrelation ``C(tau) / C(0)`` for ``tau = 0 .. max_lag`` (by FFT)."""
    x = as_series(x)
    max_lag = check_int(max_lag, "max_lag", 1)
    check_length(x.size, max_lag + 2, f"the autocorrelation up to lag {max_lag}", "use a smaller max_lag")
    y = x - x.mean()
    nfft = 1 << int(np.ceil(np.log2(2 * y.size - 1)))
    f = np.fft.rfft(y, nfft)
    acf = np.fft.irfft(f * np.conj(f), nfft)[: max_lag + 1]
    return acf / acf[0]


def _default_max_lag(n: int) -> int:
    return max(1, min(n // 10, 1000))


def choose_delay(x, method: str = "autocorrelation", *, max_lag: int | None = None,
                 bins: int = MI_BINS) -> DelayChoice:
    """Choose the embedding delay of a scalar series.

    Parameters
    ----------
    x : array_like, shape (n,)
    method : {"autocorrelation", "mutual_information", "earliest"}
        The first lag where the autocorrelation drops below ``1/e``, or the
        first local minimum of the mutual information (Fraser & Swinney); a
        "minimum" at the level of independent samples (twice
        :func:`independence_level`) is the estimator's bias and does not
        count. The default is the autocorrelation because the mutual
        information of a map decays without a minimum. ``"earliest"``: the
        smaller of the two lags (the autocorrelation's alone where the
        mutual information has no minimum). Both criteria look for delay
        coordinates independent enough to unfold the attractor, and each
        overshoots in a known case: the autocorrelation where a slow
        component keeps it high (the lobe switching of Lorenz's x: 32
        samples at dt = 0.01 against the mutual information's 18), the
        mutual information where it has no genuine minimum and a
        fluctuation near its floor passes for one (Hénon x: 11 for some
        seeds, where the autocorrelation gives 1). The earlier lag is the
        first at which one of them says the coordinates are independent.
    max_lag : int, optional
        Largest lag examined (default ``min(n // 10, 1000)``).
    bins : int
        Boxes per axis for the mutual information.

    Returns
    -------
    DelayChoice

    Raises
    ------
    EstimatorFailure
        (a ``DataError``) if the criterion is not met up to ``max_lag``
        (give the delay explicitly, or a larger ``max_lag``); with
        ``"earliest"``, if neither is.

    References
    ----------
    .. [1] A. M. Fraser, H. L. Swinney, Phys. Rev. A 33, 1134 (1986).
    """
    x = as_series(x)
    if method not in DELAY_METHODS:
        raise DataError(f"delay method must be one of {', '.join(DELAY_METHODS)}, got {method!r}")
    if method == "earliest":
        try:
            mi = choose_delay(x, "mutual_information", max_lag=max_lag, bins=bins)
        except EstimatorFailure as err:
            mi, why = None, str(err).split(";")[0]
        try:
            ac = choose_delay(x, "autocorrelation", max_lag=max_lag)
        except EstimatorFailure:
            if mi is None:
                raise
            mi.note = "the earlier criterion: the autocorrelation stays above 1/e"
            return mi
        if mi is None:
            ac.note = f"the earlier criterion: {why}"
        elif mi.delay < ac.delay:
            mi.note = f"the earlier criterion (the autocorrelation's 1/e lag is {ac.delay})"
            return mi
        else:
            ac.note = f"the earlier criterion (the mutual information's first minimum is at {mi.delay})"
        return ac
    max_lag = _default_max_lag(x.size) if max_lag is None else check_int(max_lag, "max_lag", 1)
    lags = np.arange(max_lag + 1)
    if method == "mutual_information":
        curve = mutual_information(x, max_lag, bins)
        rising = np.nonzero(np.diff(curve[1:]) >= 0)[0]  # curve[t+1] >= curve[t], t >= 1
        # a minimum at the level of independent samples is the estimator's bias, not a minimum
        floor = 2.0 * independence_level(x.size, bins)
        if rising.size == 0 or curve[rising[0] + 1] <= floor:
            where = np.nonzero(curve <= floor)[0]
            how = f"decays to the level of independent samples at lag {where[0]}" if where.size else \
                f"has no minimum up to lag {max_lag}"
            raise EstimatorFailure(
                f"the mutual information {how} without a minimum (typical of maps); give the delay "
                "explicitly (1 for a map) or use delay method 'autocorrelation'"
            )
        delay = int(rising[0]) + 1
    else:
        curve = autocorrelation(x, max_lag)
        below = np.nonzero(curve[1:] < np.exp(-1.0))[0]
        if below.size == 0:
            raise EstimatorFailure(
                f"the autocorrelation stays above 1/e up to lag {max_lag}; give the delay explicitly"
            )
        delay = int(below[0]) + 1
    return DelayChoice(delay=delay, method=method, lags=lags, curve=curve)


# --- dimension ------------------------------------------------------------------------------


def _fnn_at(x, m: int, delay: int, theiler: int, rtol: float, atol: float, sigma: float) -> float:
    n_vec = x.size - m * delay  # vectors with an (m+1)-th coordinate
    X = delay_vectors(x[: n_vec + (m - 1) * delay], m, delay)
    d, j = nearest_neighbour(X, theiler)
    i = np.arange(n_vec)
    ok = (j >= 0) & (d > 0)
    extra = np.abs(x[i[ok] + m * delay] - x[j[ok] + m * delay])
    r_next = np.sqrt(d[ok] ** 2 + extra ** 2)
    false = (extra / d[ok] > rtol) | (r_next / sigma > atol)
    return float(false.mean()) if false.size else float("nan")


def _cao_e_at(x, m: int, delay: int, theiler: int) -> float:
    n_vec = x.size - m * delay
    X = delay_vectors(x[: n_vec + (m - 1) * delay], m, delay)
    d, j = nearest_neighbour(X, theiler, norm="max")
    i = np.arange(n_vec)
    ok = (j >= 0) & (d > 0)
    extra = np.abs(x[i[ok] + m * delay] - x[j[ok] + m * delay])
    return float(np.mean(np.maximum(d[ok], extra) / d[ok]))


def min_length_dimension(max_dim: int, delay: int, theiler: int = 0) -> int:
    """Shortest series the false-neighbour and Cao searches accept up to ``max_dim``."""
    return (check_int(max_dim, "max_dim") + 1) * check_int(delay, "delay") + 2 * check_int(theiler, "theiler", 0) + 3


def false_nearest_fraction(x, delay: int, max_dim: int = 10, *, theiler: int = 0,
                           rtol: float = FNN_RTOL, atol: float = FNN_ATOL) -> np.ndarray:
    """Fraction of false nearest neighbours for ``m = 1 .. max_dim``.

    A neighbour ``j`` of ``i`` in ``m`` dimensions is false when adding the
    ``(m+1)``-th delay separates them: ``|x_{i+m tau} - x_{j+m tau}| / R_m > rtol``
    or ``R_{m+1} / sigma_x > atol`` (Kennel et al.'s two criteria).

    References
    ----------
    .. [1] M. B. Kennel, R. Brown, H. D. I. Abarbanel, Phys. Rev. A 45, 3403 (1992).
    """
    x = as_series(x)
    delay = check_int(delay, "delay")
    check_length(x.size, min_length_dimension(max_dim, delay, theiler),
                 f"false nearest neighbours up to dim {max_dim}", "use a smaller max_dim or delay")
    sigma = x.std()
    return np.array([_fnn_at(x, m, delay, theiler, rtol, atol, sigma) for m in range(1, max_dim + 1)])


def cao_e1(x, delay: int, max_dim: int = 10, *, theiler: int = 0) -> np.ndarray:
    """Cao's ``E1(m) = E(m+1) / E(m)`` for ``m = 1 .. max_dim`` (max norm).

    References
    ----------
    .. [1] L. Cao, Physica D 110, 43 (1997).
    """
    x = as_series(x)
    delay = check_int(delay, "delay")
    check_length(x.size, min_length_dimension(max_dim, delay, theiler) + delay,
                 f"Cao's method up to dim {max_dim}", "use a smaller max_dim or delay")
    E = np.array([_cao_e_at(x, m, delay, theiler) for m in range(1, max_dim + 2)])
    return E[1:] / E[:-1]


def choose_dimension(x, delay: int, method: str = "fnn", *, max_dim: int = 10, theiler: int = 0,
                     threshold: float | None = None) -> DimensionChoice:
    """Choose the embedding dimension of a scalar series.

    The curve is computed dimension by dimension and stops at the first one
    that meets the criterion.

    Parameters
    ----------
    x : array_like, shape (n,)
    delay : int
    method : {"fnn", "cao"}
        ``"fnn"``: smallest ``m`` with a false-neighbour fraction below
        ``threshold`` (default 0.01). ``"cao"``: smallest ``m`` with
        ``E1(m) >= threshold`` (default 0.9).
    max_dim : int
        Largest dimension examined (less if the series is too short for it).
    theiler : int
        Theiler window of the neighbour search.

    Returns
    -------
    DimensionChoice

    Raises
    ------
    EstimatorFailure
        (a ``DataError``) if no dimension up to ``max_dim`` meets the
        criterion (noise fills every dimension).

    References
    ----------
    .. [1] M. B. Kennel, R. Brown, H. D. I. Abarbanel, Phys. Rev. A 45, 3403 (1992).
    .. [2] L. Cao, Physica D 110, 43 (1997).
    """
    if method not in DIM_METHODS:
        raise DataError(f"dimension method must be one of {', '.join(DIM_METHODS)}, got {method!r}")
    x = as_series(x)
    delay = check_int(delay, "delay")
    max_dim = check_int(max_dim, "max_dim")
    # the search stops at the largest dimension the series is long enough for
    fits = (x.size - 2 * theiler - 3) // delay - 2
    check_length(x.size, min_length_dimension(1, delay, theiler) + delay,
                 f"the {method} dimension search at delay {delay}", "use a smaller delay, or give the dimension")
    max_dim = min(max_dim, fits)
    curve = []
    if method == "fnn":
        thr = FNN_THRESHOLD if threshold is None else float(threshold)
        sigma = x.std()
        for m in range(1, max_dim + 1):
            curve.append(_fnn_at(x, m, delay, theiler, FNN_RTOL, FNN_ATOL, sigma))
            if curve[-1] < thr:
                break
    else:
        thr = CAO_THRESHOLD if threshold is None else float(threshold)
        E = [_cao_e_at(x, 1, delay, theiler)]
        for m in range(1, max_dim + 1):
            E.append(_cao_e_at(x, m + 1, delay, theiler))
            curve.append(E[-1] / E[-2])
            if curve[-1] >= thr:
                break
    met = curve[-1] < thr if method == "fnn" else curve[-1] >= thr
    if not met:
        raise EstimatorFailure(
            f"no embedding dimension up to {max_dim} meets the {method} criterion (threshold {thr:g}) at delay "
            f"{delay}; give the dimension explicitly (dim=), or a smaller delay"
        )
    dims = np.arange(1, len(curve) + 1)
    return DimensionChoice(dim=len(curve), method=method, dims=dims, curve=np.array(curve), threshold=thr)


def mean_period(x) -> int:
    """Mean period ``1 / <f>`` of a scalar series in samples (power-weighted mean frequency).

    Used as the default Theiler window (Rosenstein et al. 1993; as nolds' ``lyap_r``).
    """
    x = as_series(x)
    f = np.fft.rfftfreq(x.size)
    y = x / np.max(np.abs(x))  # the period does not depend on units; this keeps the squares finite
    psd = np.abs(np.fft.rfft(y - y.mean())) ** 2
    mf = np.sum(f[1:] * psd[1:]) / np.sum(psd[1:])
    return int(np.ceil(1.0 / mf))


def embed(x, dim: int | None = None, delay: int | None = None, *, dim_method: str = "fnn",
          delay_method: str = "autocorrelation", max_dim: int = 10, theiler: int = 0) -> Embedding:
    """Delay-embed a series, choosing what is not given.

    Parameters
    ----------
    x : array_like, shape (n,) or (n, c)
        A scalar series, or ``c`` observables (then ``dim`` and ``delay``
        default to 1: the observables are the state, and automatic choices
        are only made for a scalar series).
    dim, delay : int, optional
        ``None``: chosen by ``dim_method`` / ``delay_method`` (scalar series only).
    dim_method : {"fnn", "cao"}
    delay_method : {"mutual_information", "autocorrelation", "earliest"}
    max_dim : int
        Largest dimension examined by the automatic choice.
    theiler : int
        Theiler window for the false-neighbour search.

    Returns
    -------
    Embedding

    References
    ----------
    .. [1] F. Takens, Lecture Notes in Mathematics 898 (1981).
    .. [2] A. M. Fraser, H. L. Swinney, Phys. Rev. A 33, 1134 (1986).
    .. [3] M. B. Kennel, R. Brown, H. D. I. Abarbanel, Phys. Rev. A 45, 3403 (1992).
    .. [4] L. Cao, Physica D 110, 43 (1997).
    """
    arr = as_multivariate(x)
    channels = arr.shape[1]
    delay_choice = dim_choice = None
    dim_source = delay_source = "given"
    if channels > 1:
        if dim is None:
            dim, dim_source = 1, "default for several observables: 1 (no embedding)"
        else:
            dim = check_int(dim, "dim")
        if delay is None:
            delay, delay_source = 1, "default for several observables: 1"
        else:
            delay = check_int(delay, "delay")
    else:
        series = arr[:, 0]
        if delay is None:
            delay_choice = choose_delay(series, delay_method)
            delay = delay_choice.delay
            delay_source = f"automatic: {delay_choice.method}"
            if delay_choice.note:
                delay_source += f" ({delay_choice.note})"
        else:
            delay = check_int(delay, "delay")
        if dim is None:
            dim_choice = choose_dimension(series, delay, dim_method, max_dim=max_dim, theiler=theiler)
            dim = dim_choice.dim
            dim_source = f"automatic: {dim_method} (threshold {dim_choice.threshold:g})"
        else:
            dim = check_int(dim, "dim")
    vectors = delay_vectors(arr, dim, delay)
    return Embedding(vectors=vectors, dim=dim, delay=delay, channels=channels, delay_choice=delay_choice,
                     dim_choice=dim_choice, dim_source=dim_source, delay_source=delay_source)
