"""Statistics of correlated samples: the error of a time average.

Samples taken along one trajectory (local Lyapunov exponents, per-window
estimates) are correlated in time, so the naive ``std / sqrt(n)``
underestimates the error of their mean. This module is the one home of the
estimators that account for it; it starts with non-overlapping batch means,
and blocking analysis (Flyvbjerg–Petersen) belongs here too.

A leaf: imports only ``numpy`` and ``math``. It is the one documented
exception to the layer rule: :mod:`solvers` (which otherwise never imports
``analysis``) uses it for the error bars of the QR engine, so that the
engine and the estimators in :mod:`analysis` share one implementation.

References
----------
.. [1] H. Flyvbjerg, H. G. Petersen, "Error estimates on averages of
   correlated data", J. Chem. Phys. 91, 461 (1989).
"""

from __future__ import annotations

import math

import numpy as np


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
