"""Quantities derived from a Lyapunov spectrum.

References
----------
.. [1] J. L. Kaplan, J. A. Yorke, "Chaotic behavior of multidimensional
   difference equations", Lecture Notes in Mathematics 730 (1979).
.. [2] Ya. B. Pesin, "Characteristic Lyapunov exponents and smooth ergodic
   theory", Russ. Math. Surveys 32, 55 (1977).
"""

from __future__ import annotations

import numpy as np

#: A positive exponent must exceed this many standard errors (about 97.7 % one-sided for a normal error).
POSITIVE_Z = 2.0


def count_positive(exponents, stderr=None, z: float = POSITIVE_Z) -> int:
    """Number of exponents positive beyond ``z`` standard errors (all > 0 if no stderr).

    The rule of every ``n_positive`` of the project: ``lambda_i > z sigma_i``
    with ``sigma_i`` the honest standard error (for tangent-space spectra the
    larger of batch means and blocking, :func:`analysis.convergence.diagnose`;
    for an ensemble its pooled error). Whether the error bars themselves can
    be trusted is judged apart (``convergence.trustworthy``).
    """
    lam = np.asarray(exponents, dtype=float)
    err = np.zeros_like(lam) if stderr is None else np.asarray(stderr, dtype=float)
    return int(np.sum(lam > z * err))


def kaplan_yorke_dimension(exponents) -> float | None:
    """Kaplan–Yorke (Lyapunov) dimension ``j + S_j / |lambda_{j+1}|``.

    ``j`` is the largest index with a non-negative partial sum ``S_j`` of the
    descending exponents. Returns ``0.0`` if the first exponent is negative,
    and ``None`` when the partial sums of all the exponents given stay
    non-negative (the dimension is then at least ``len(exponents)``: compute
    more exponents).
    """
    lam = np.sort(np.asarray(exponents, dtype=float))[::-1]
    sums = np.cumsum(lam)
    if sums[0] < 0:
        return 0.0
    nonneg = np.nonzero(sums >= 0)[0]
    j = int(nonneg[-1]) + 1  # number of exponents in the largest non-negative sum
    if j == lam.size:
        return None
    return float(j + sums[j - 1] / abs(lam[j]))


def ks_entropy(exponents) -> float:
    """Kolmogorov–Sinai entropy by Pesin's formula: the sum of the positive exponents."""
    lam = np.asarray(exponents, dtype=float)
    return float(lam[lam > 0].sum())
