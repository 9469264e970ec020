"""Straight-line fits: scaling laws against size, and the linear region of a curve.

:func:`linear_fit` is an ordinary least-squares line with the standard error
of its slope and ``r^2`` (scipy's ``linregress``). :func:`linear_region`
finds the scaling region of a divergence curve (Rosenstein, Kantz): the
longest stretch on which the curve is a straight line to within a
tolerance, rising by a good part of its total rise (which rules out the
saturated plateau).

References
----------
.. [1] M. T. Rosenstein, J. J. Collins, C. J. De Luca, Physica D 65, 117
   (1993), section 3: the linear region of the divergence curve.
.. [2] H. Kantz, T. Schreiber, "Nonlinear Time Series Analysis", 2nd ed.,
   Cambridge (2004), section 5.3: a scaling region must be identified
   before a slope means anything.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from analysis.validation import DataError

#: Residual tolerance of a linear region, as a fraction of the curve's total rise.
REGION_REL_TOL = 0.005
#: A linear region must rise by at least this fraction of the curve's total rise.
REGION_MIN_RISE = 0.3
#: Most candidate boundaries examined (a coarser grid for longer curves).
REGION_GRID = 400


@dataclass
class LinearFit:
    """A least-squares line ``y = slope * x + intercept``.

    Attributes
    ----------
    slope, slope_stderr, intercept, intercept_stderr : float
    r2 : float
        Coefficient of determination.
    n : int
        Number of points fitted.
    """

    slope: float
    slope_stderr: float
    intercept: float
    intercept_stderr: float
    r2: float
    n: int

    def to_dict(self) -> dict:
        """As JSON: an error that is undefined (two points: ``nan``) is None, never NaN."""
        finite = lambda v: v if math.isfinite(v) else None  # noqa: E731
        return {"slope": self.slope, "slope_stderr": finite(self.slope_stderr), "intercept": self.intercept,
                "intercept_stderr": finite(self.intercept_stderr), "r2": self.r2, "n": self.n}


def linear_fit(x, y) -> LinearFit:
    """Ordinary least-squares line through ``(x, y)`` with standard errors and ``r^2``.

    Needs at least 2 points with distinct ``x``; with exactly 2 the standard
    errors are ``nan`` (no residual degrees of freedom).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise DataError(f"x and y must be 1-D of the same length, got shapes {x.shape} and {y.shape}")
    if x.size < 2 or np.ptp(x) == 0:
        raise DataError(f"a line needs at least 2 points with distinct x, got {x.size}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise DataError("x and y of a line fit must be finite")
    if x.size == 2:
        slope = (y[1] - y[0]) / (x[1] - x[0])
        return LinearFit(float(slope), float("nan"), float(y[0] - slope * x[0]), float("nan"), 1.0, 2)
    r = stats.linregress(x, y)
    r2 = float(r.rvalue ** 2) if np.ptp(y) > 0 else 1.0
    return LinearFit(float(r.slope), float(r.stderr), float(r.intercept), float(r.intercept_stderr), r2, int(x.size))


def linear_region(y, *, rel_tol: float = REGION_REL_TOL, min_rise: float = REGION_MIN_RISE,
                  min_points: int = 4) -> tuple[int, int]:
    """The longest stretch ``[start, stop)`` of ``y(k)`` (``k = 0, 1, ...``) that is a straight line.

    Every candidate stretch of at least ``min_points`` points is fitted by a
    line; it qualifies if its RMS residual is at most ``rel_tol`` times the
    curve's total rise ``max(y) - min(y)`` and its fitted rise
    ``slope * (stop - start - 1)`` is at least ``min_rise`` times the total
    rise. The longest qualifying stretch wins (ties: the smaller residual).
    Curves longer than 400 points are searched on a grid of 400 boundaries.

    Parameters
    ----------
    y : array_like, shape (h,)
        A divergence curve (mean log distance against step).
    rel_tol, min_rise : float
    min_points : int

    Returns
    -------
    (start, stop) : tuple of int

    Raises
    ------
    DataError
        If no stretch qualifies (the curve never rises linearly: too short a
        series, too short a horizon, or no exponential divergence).

    References
    ----------
    .. [1] M. T. Rosenstein, J. J. Collins, C. J. De Luca, Physica D 65, 117 (1993).
    """
    y = np.asarray(y, dtype=float)
    h = y.size
    if h < min_points or not np.all(np.isfinite(y)):
        raise DataError(f"a divergence curve of {h} finite points is too short to find a linear region")
    total = float(y.max() - y.min())
    if total <= 0:
        raise DataError("the divergence curve is flat: neighbours do not separate, no exponent to fit")
    # prefix sums of 1, k, k^2, y, k y, y^2 give every stretch's least-squares fit in O(1)
    k = np.arange(h, dtype=float)
    yc = y - y.mean()
    cums = [np.concatenate([[0.0], np.cumsum(v)]) for v in (np.ones(h), k, k * k, yc, k * yc, yc * yc)]
    grid = np.unique(np.linspace(0, h, min(h, REGION_GRID) + 1).round().astype(int))
    a = grid[:, None]
    b = grid[None, :]
    S = [c[b] - c[a] for c in cums]
    n, sx, sxx, sy, sxy, syy = S
    with np.errstate(divide="ignore", invalid="ignore"):
        vxx = sxx - sx * sx / n
        vxy = sxy - sx * sy / n
        vyy = syy - sy * sy / n
        slope = vxy / vxx
        rss = np.maximum(vyy - slope * vxy, 0.0)
        rms = np.sqrt(rss / n)
        rise = slope * (n - 1)
    ok = (n >= min_points) & (rms <= rel_tol * total) & (rise >= min_rise * total)
    if not ok.any():
        raise DataError(
            "the divergence curve has no linear region (a straight stretch rising by "
            f"{min_rise:.0%} of its total rise within {rel_tol:.1%}); the series may be too short or "
            "not chaotic: give the fit region explicitly, or a longer horizon"
        )
    score = np.where(ok, n - rms / (rel_tol * total + 1e-300) * 1e-3, -np.inf)
    ia, ib = np.unravel_index(int(np.argmax(score)), score.shape)
    return int(grid[ia]), int(grid[ib])
