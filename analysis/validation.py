"""Input checks shared by the time-series estimators.

Every estimator calls these before computing anything, so that bad data
gives a clear :class:`DataError` (a ``ValueError``) saying what is wrong and
what would do, never a number. The command line turns the same message into
one line on stderr and exit status 2.
"""

from __future__ import annotations

import math
import operator

import numpy as np


class DataError(ValueError):
    """Data or parameters an estimator cannot use; the message says what would do."""


class EstimatorFailure(DataError):
    """The estimator ran, but the data do not have what it needs (no linear region, no embedding dimension).

    A finding about the data rather than a mistake in the input: white noise
    has no embedding dimension and no exponential divergence. A caller that
    also tests the data against surrogates (:mod:`analysis.chaos_test`)
    reports it next to the test's verdict instead of failing.
    """


def _numeric(x, name: str) -> np.ndarray:
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise DataError(f"{name} contains non-numeric values; give numbers only") from None
    return arr


def _finite(arr: np.ndarray, name: str) -> None:
    bad = ~np.isfinite(arr)
    if bad.any():
        first = int(np.argwhere(bad)[0][0])
        kinds = []
        if np.isnan(arr).any():
            kinds.append("NaN")
        if np.isinf(arr).any():
            kinds.append("inf")
        raise DataError(
            f"{name} contains {' and '.join(kinds)} values ({int(bad.sum())} of them, first at sample {first}); "
            "remove or interpolate them first"
        )


def as_series(x, name: str = "series") -> np.ndarray:
    """A finite, non-constant 1-D float series.

    Raises
    ------
    DataError
        If ``x`` is not numeric, not 1-D, empty, holds NaN or inf, or is constant.
    """
    arr = _numeric(x, name)
    if arr.ndim != 1:
        raise DataError(
            f"{name} must be 1-D (one scalar series), got an array of shape {arr.shape}; "
            "pick one column, or use the multivariate spectrum estimator"
        )
    if arr.size == 0:
        raise DataError(f"{name} is empty")
    _finite(arr, name)
    if np.all(arr == arr[0]):  # not ptp: max - min overflows for values near 1e308
        raise DataError(f"{name} is constant (every value is {arr[0]:g}): there are no dynamics to estimate")
    return arr


def as_multivariate(x, name: str = "series") -> np.ndarray:
    """A finite float array of shape ``(n, channels)``; a 1-D series becomes one channel.

    Raises
    ------
    DataError
        If ``x`` is not numeric, has more than 2 dimensions, holds NaN or inf,
        or if any channel is constant.
    """
    arr = _numeric(x, name)
    if arr.ndim == 1:
        return as_series(arr, name)[:, None]
    if arr.ndim != 2:
        raise DataError(f"{name} must be 1-D or 2-D (time, channel), got an array of shape {arr.shape}")
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise DataError(f"{name} is empty (shape {arr.shape})")
    _finite(arr, name)
    const = np.nonzero(np.all(arr == arr[0], axis=0))[0]
    if const.size:
        raise DataError(
            f"{name}: channel {int(const[0])} is constant (every value is {arr[0, const[0]]:g}); "
            "drop constant channels first"
        )
    return arr


def as_field(x, name: str = "field") -> np.ndarray:
    """A finite float array of shape ``(time, space)``.

    Raises
    ------
    DataError
        If ``x`` is not numeric, not 2-D, or holds NaN or inf.
    """
    arr = _numeric(x, name)
    if arr.ndim != 2:
        raise DataError(
            f"{name} must be 2-D (time, space), got an array of shape {arr.shape}; "
            "give a space-time field, one row per saved time"
        )
    if arr.shape[0] < 2 or arr.shape[1] < 1:
        raise DataError(f"{name} of shape {arr.shape} has no space-time extent")
    _finite(arr, name)
    return arr


def standardised(arr: np.ndarray, per_channel: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """``(x - mean) / scale`` of a finite ``(n, c)`` array, without overflow or underflow for any magnitude.

    The estimators are scale-free (an exponent does not depend on the units
    of the series), so they work on standardised values: a series scaled by
    ``1e308`` or ``1e-300`` gives the same numbers as the original. The
    values are divided by ``max |x|`` first (so that squares cannot
    overflow), then the mean is removed and the result divided by its
    standard deviation.

    Parameters
    ----------
    arr : ndarray, shape (n, c)
        Finite values; no channel constant.
    per_channel : bool
        ``True``: each channel to unit variance. ``False``: one factor for
        all channels (their mean variance becomes 1), which keeps the
        Euclidean metric between channels (only the means are removed per
        channel).

    Returns
    -------
    z : ndarray, shape (n, c)
    scale : ndarray, shape (c,)
        ``x - mean(x) = scale * z`` for each channel.
    """
    arr = np.asarray(arr, dtype=float)
    peak = np.max(np.abs(arr), axis=0) if per_channel else np.full(arr.shape[1], np.max(np.abs(arr)))
    y = arr / peak
    y = y - y.mean(axis=0)
    sd = y.std(axis=0) if per_channel else np.full(arr.shape[1], np.sqrt(np.mean(y.var(axis=0))))
    return y / sd, peak * sd


def check_int(value, name: str, minimum: int = 1) -> int:
    """An integer parameter ``>= minimum`` (a DataError otherwise)."""
    try:
        ivalue = operator.index(value)
    except TypeError:
        if isinstance(value, float) and value.is_integer():
            ivalue = int(value)
        else:
            raise DataError(f"{name} must be an integer >= {minimum}, got {value!r}") from None
    if ivalue < minimum:
        raise DataError(f"{name} must be an integer >= {minimum}, got {ivalue}")
    return ivalue


def check_positive(value, name: str) -> float:
    """A finite, positive float parameter (a DataError otherwise)."""
    try:
        fvalue = float(value)
    except (TypeError, ValueError):
        raise DataError(f"{name} must be a positive number, got {value!r}") from None
    if not math.isfinite(fvalue) or fvalue <= 0:
        raise DataError(f"{name} must be a positive finite number, got {value!r}")
    return fvalue


def check_length(n: int, needed: int, what: str, hint: str) -> None:
    """Raise a DataError when ``n`` samples are fewer than the ``needed`` ones."""
    if n < needed:
        raise DataError(f"{what} needs at least {needed} samples for these parameters, got {n}; {hint}")


def batch_stderr(samples: np.ndarray, n_batches: int = 20) -> np.ndarray:
    """Standard error of the mean of correlated samples by non-overlapping batch means.

    Parameters
    ----------
    samples : ndarray, shape (n,) or (n, k)
        Samples in time order.
    n_batches : int
        Number of batches (at most ``n``; the tail that fills no batch is
        left out of the error estimate only).

    Returns
    -------
    ndarray, shape () or (k,)

    See Also
    --------
    analysis.correlated.batch_means : the implementation (shared with the QR engine).

    References
    ----------
    .. [1] H. Flyvbjerg, H. G. Petersen, J. Chem. Phys. 91, 461 (1989).
    """
    from analysis.correlated import batch_means

    s = np.asarray(samples, dtype=float)
    if min(n_batches, s.shape[0]) < 2:
        raise DataError("need at least 2 samples for an error bar")
    return batch_means(s, n_batches)[0]
