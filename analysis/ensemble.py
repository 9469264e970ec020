"""Pooling independent runs: the ensemble's mean, its honest error, a consistency test, regimes.

An ensemble is N independent runs (members) of the same measurement, each
with its own estimate ``x_i``, standard error ``s_i`` (from within the run,
e.g. batch means) and weight ``t_i`` (its averaging time). Two errors of the
pooled mean can be formed:

* the **spread** of the members: sqrt(N/(N-1) Σ w_i² (x_i − x̄)²) with
  w_i = t_i / Σ t (for equal t_i this is std(x, ddof=1) / √N). It sees
  everything that differs between runs (initial states, regimes sampled),
  but with few members it is itself uncertain;
* the **pooled within-run error** sqrt(Σ w_i² s_i²), which sees only what
  each run saw.

The χ² statistic Σ (x_i − x̄)² / s_i² with N − 1 degrees of freedom tests
whether the members agree within their own errors; when they do not, the
within-run errors miss something (a regime change, correlations longer than
the batches).

Regimes are groups of members told apart by a state statistic (never by the
estimate itself): :func:`group_by_ratio`.

References
----------
.. [1] H. Flyvbjerg, H. G. Petersen, J. Chem. Phys. 91, 461 (1989): errors of
   averages of correlated data.
.. [2] W. H. Press et al., Numerical Recipes, 3rd ed. (2007), Sect. 14.3:
   the χ² test of consistency of measurements with stated errors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2 as _chi2

#: the χ² consistency test's level: below it the members disagree beyond their own errors
CHI2_LEVEL = 0.01


@dataclass
class Pooled:
    """The pooled estimate of an ensemble, per column.

    Attributes
    ----------
    mean : ndarray
        Weighted mean Σ w_i x_i.
    spread_stderr : ndarray
        Standard error from the members' spread (NaN for one member).
    within_stderr : ndarray
        Pooled within-run standard error sqrt(Σ w_i² s_i²).
    stderr : ndarray
        The honest error: the larger of the two (the within-run error alone for one member).
    chi2 : ndarray
        Σ (x_i − x̄)² / s_i² (NaN for one member).
    chi2_dof : int
        N − 1.
    chi2_p : ndarray
        Probability of a χ² at least this large if the members agree within their errors.
    consistent : ndarray of bool
        ``chi2_p >= CHI2_LEVEL``.
    """

    mean: np.ndarray
    spread_stderr: np.ndarray
    within_stderr: np.ndarray
    stderr: np.ndarray
    chi2: np.ndarray
    chi2_dof: int
    chi2_p: np.ndarray
    consistent: np.ndarray


def pool(values, stderr, weights=None) -> Pooled:
    """Pool the members' estimates ``values`` (N, k) with their errors ``stderr`` (N, k) and ``weights`` (N,).

    Raises
    ------
    ValueError
        No member, mismatched shapes, negative or all-zero weights, non-finite input.
    """
    x = np.atleast_2d(np.asarray(values, dtype=float))
    s = np.atleast_2d(np.asarray(stderr, dtype=float))
    n = x.shape[0]
    if n < 1 or x.shape != s.shape:
        raise ValueError(f"need one row of values and errors per member, got shapes {x.shape} and {s.shape}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(s))):
        raise ValueError("member values and errors must be finite")
    t = np.ones(n) if weights is None else np.asarray(weights, dtype=float)
    if t.shape != (n,) or np.any(t < 0) or not t.sum() > 0:
        raise ValueError("weights must be one non-negative number per member, not all zero")
    w = (t / t.sum())[:, None]
    mean = (w * x).sum(axis=0)
    within = np.sqrt((w**2 * s**2).sum(axis=0))
    dof = n - 1
    if n < 2:
        nan = np.full(x.shape[1], np.nan)
        return Pooled(mean, nan, within, within, nan, 0, nan, np.ones(x.shape[1], dtype=bool))
    spread = np.sqrt(n / (n - 1) * (w**2 * (x - mean) ** 2).sum(axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        chi2 = np.where(s > 0, (x - mean) ** 2 / np.where(s > 0, s, 1.0) ** 2, np.inf).sum(axis=0)
    p = _chi2.sf(chi2, dof)
    return Pooled(mean, spread, within, np.maximum(spread, within), chi2, dof, p, p >= CHI2_LEVEL)


def group_by_ratio(features, factor: float) -> list[int]:
    """Group labels 0, 1, ... of members whose positive features differ by less than ``factor``.

    ``features`` is (N, m): m positive state statistics per member (e.g. the
    spatial standard deviation of each field). Two members are linked when,
    for every statistic, the larger is less than ``factor`` times the
    smaller; regimes are the connected groups (single linkage), numbered by
    increasing first statistic. A member with a non-finite or non-positive
    statistic is a group of its own.
    """
    f = np.atleast_2d(np.asarray(features, dtype=float))
    n = f.shape[0]
    if not factor > 1:
        raise ValueError(f"factor must be above 1, got {factor}")
    ok = np.all(np.isfinite(f) & (f > 0), axis=1)
    logf = np.where(ok[:, None], np.log(np.where(f > 0, f, 1.0)), np.nan)
    limit = math.log(factor)
    label = -np.ones(n, dtype=int)
    groups = 0
    for i in range(n):
        if label[i] >= 0:
            continue
        label[i] = groups
        stack = [i]
        while stack and ok[i]:
            a = stack.pop()
            for b in range(n):
                if label[b] < 0 and ok[b] and np.all(np.abs(logf[a] - logf[b]) < limit):
                    label[b] = groups
                    stack.append(b)
        groups += 1
    # number the groups by their smallest first statistic (members without a valid one last)
    first = [np.nanmin(np.where(label == g, f[:, 0], np.nan)) if np.any(ok & (label == g)) else np.inf
             for g in range(groups)]
    order = {g: rank for rank, g in enumerate(np.argsort(first, kind="stable"))}
    return [int(order[g]) for g in label]
