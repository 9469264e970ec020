"""Convergence diagnostics of a Lyapunov spectrum from its local exponents: how sure its error bars are.

A tangent-space run records the local exponents ``log|R_ii| / tau`` of
every QR interval of length ``tau`` (an ``(n, k)`` array); their means are
the exponents. :func:`diagnose` judges, per exponent, how far the error bar
of that mean can be trusted, with the statistics of
:mod:`analysis.correlated`:

* **blocking** (Flyvbjerg–Petersen): the standard error at the plateau, and
  whether a plateau was reached (:func:`analysis.correlated.blocking`);
* **integrated autocorrelation time** ``tau_int = 1 + 2 sum_t rho_t``, in
  intervals and in time units, as the error bar implies it
  (``n stderr^2 / var``), and as Sokal's windowed sum gives it
  (``tau_int_window``). The two differ where the autocorrelation
  oscillates: local exponents of a rotating flow (Lorenz-63) have
  ``tau_int`` near 0.02 intervals (stretching and contraction within a
  turn cancel) while the window stops in the first lobe at 0.45;
* the **decorrelation time** ``1 + 2 sum_t |rho_t|`` (Sokal's window on
  ``|rho|``, :func:`analysis.correlated.decorrelation_time`): how long the
  samples stay correlated in either sign, and the number of independent
  stretches ``n_independent`` = averaging time over it;
* **halves**: the difference of the two halves' means in units of its
  standard error (close to standard normal for a stationary run; reported,
  not used by the rules: the change-point test below sees the same and more);
* **change points** of the mean (CUSUM by binary segmentation,
  :func:`analysis.correlated.change_points`), as times from the start of the
  averaging.

The honest error bar of one run is, per exponent, the larger of the batch
means (the QR engine's, :func:`analysis.correlated.batch_means`) and the
blocking estimate where that is at a plateau or a lower bound (no plateau,
the blocks still positively correlated); where the blocking estimates still
fall at the last level (no plateau, negatively correlated blocks: they
bound the error from above), the batch means alone, whose batches are
longer than any block of that level.

The rules: the error bars are **trustworthy** unless one of these holds for
some exponent (each adds a line to ``reasons``):

0. **no decorrelation**: the local exponents of some exponent stay
   correlated over the whole run (the window of the decorrelation time does
   not close within half of it): a periodic or quasi-periodic orbit, or a
   run far too short;
1. **too few independent samples**: ``n_independent`` below
   :data:`MIN_INDEPENDENT` (100: twenty batches of at least five
   decorrelation times each). Measured on AR(1) series (``phi = 0.9``, 400
   each): at 25 decorrelation times the honest 2-sigma interval covered the
   true mean in 87 % of them and the change-point test at 1 % rejected 24 %;
   at 50, 92 % and 4.3 %; at 100, 93.5 % and 1.5 %; at 200, 96.5 % and 1.5 %;
2. **no blocking plateau, error growing**: the blocks stay positively
   correlated up to the last level with
   :data:`analysis.correlated.MIN_BLOCKS` blocks, so the error bar is a
   lower bound (a plateau missing while the estimates fall is no reason:
   the error bar is then an upper bound);
3. **a change of regime**: the CUSUM test finds a change of the mean at the
   family-wise level :data:`REGIME_LEVEL` (1 %, split evenly over the ``k``
   exponents, Bonferroni). The halves' difference is not a rule of its own:
   for a change in the middle the CUSUM test is as strong, elsewhere stronger.

Two checks beside them concern the exponents rather than their error bars:

* :func:`qr_interval_check`: if ``(lambda_1 - lambda_k) tau`` exceeds
  ``ln(1e8)`` (:data:`QR_SPREAD_LIMIT`), the tangent block propagated over
  one interval has a condition number above 1e8, and the smallest
  ``log|R_kk|`` keeps fewer than 8 of the 16 digits: the last exponents
  measure round-off, not dynamics. Given the local exponents, it judges on
  the :data:`QR_SPREAD_PERCENTILE` th percentile of the spread of single
  intervals, which bursts of the local exponents push above the mean
  exponents' spread;
* :func:`sum_check_ok`: the sum of a full spectrum against the mean
  divergence along the same trajectory, within :data:`SUM_CHECK_RELATIVE`
  of ``|mean divergence|`` (or :data:`SUM_CHECK_ABSOLUTE` where that is
  zero).

References
----------
.. [1] H. Flyvbjerg, H. G. Petersen, J. Chem. Phys. 91, 461 (1989).
.. [2] M. Jonsson, Phys. Rev. E 98, 043304 (2018).
.. [3] A. D. Sokal, in *Functional Integration*, NATO ASI Series B 361 (1997).
.. [4] E. S. Page, Biometrika 41, 100 (1954); M. Csörgő, L. Horváth,
   *Limit Theorems in Change-Point Analysis*, Wiley (1997).
.. [5] G. Benettin, L. Galgani, A. Giorgilli, J.-M. Strelcyn, Meccanica 15,
   9 (1980): the local exponents and the re-orthonormalisation interval.
.. [6] K. Geist, U. Parlitz, W. Lauterborn, "Comparison of different methods
   for computing Lyapunov exponents", Prog. Theor. Phys. 83, 875 (1990):
   the re-orthonormalisation interval against the spread of the spectrum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from analysis.correlated import (MIN_BLOCKS, batch_means, blocking, change_points, decorrelation_time, halves,
                                 integrated_autocorrelation_time)

#: fewest independent samples (averaging time over the decorrelation time) of a trustworthy error bar (rule 1)
MIN_INDEPENDENT = 100.0
#: family-wise level of the change-of-regime test over the exponents (rule 3)
REGIME_LEVEL = 0.01
#: largest ``(lambda_1 - lambda_k) tau`` of one QR interval: ln(1e8)
QR_SPREAD_LIMIT = math.log(1e8)
#: the suggested interval keeps the spread per interval at this fraction of the limit
QR_SAFETY = 0.5
#: percentile of the single intervals' spread that the QR-interval check judges on, when it has the local
#: exponents. The full kymchaos spectrum (512 exponents, dt 2e-3) passed on the mean exponents at tau 0.018
#: (spread 12.8) with 16 % of its intervals beyond the limit (95th percentile 39.7) and its bottom eight exponents
#: off by up to 1.9 % against tau 0.004 (95th percentile 9.4, the interval this percentile suggests); at tau
#: 0.036 by up to 13 % (docs/extensive-chaos.md, "The QR interval")
QR_SPREAD_PERCENTILE = 95.0
#: a full spectrum's sum may differ from the mean divergence by this fraction of |mean divergence|. Measured on
#: correct runs (benchmarks/bench_sum_check.py, table in docs/numerics.md): rk4 and rk38 below 1e-5 at the default
#: dt; heun lorenz63 dt 0.01: 5.5e-3; imex elastomer (segregated, n 16, dt 2e-3): 2.2e-3; map henon: 0. A tangent
#: with one wrong diagonal coefficient: 7.3e-2 (lorenz63, beta + 1) and 1.0 (duffing, 2 delta). Unresolved stiff
#: modes are off too, rightly warned about: etdrk4 ks at dt 0.25, n 32: 0.33, n 64: 0.93 (the scheme's own
#: log|det| of the step differs from tr J there)
SUM_CHECK_RELATIVE = 1e-2
#: ... or by this much where the mean divergence is zero (per time unit or iteration)
SUM_CHECK_ABSOLUTE = 1e-8
#: shortest stretch, in intervals, in which a change point is looked for
MIN_SEGMENT = 32


@dataclass
class ExponentDiagnostics:
    """The diagnostics of one exponent (see the module docstring).

    Attributes
    ----------
    index : int
        1-based, in descending order of the exponents.
    batch_stderr, blocking_stderr, stderr : float
        Batch means, blocking and the honest standard error (the larger of the two).
    error_method : str
        ``"batch means"`` or ``"blocking"``: which one gave ``stderr``.
    plateau_reached : bool
    plateau_level : int or None
        Blocking level (blocks of ``2**level`` intervals) of the plateau.
    plateau_blocks : int or None
        Blocks at that level.
    blocking_bound : str or None
        Without a plateau: ``"lower"`` or ``"upper"``
        (:attr:`analysis.correlated.Blocking.bound`).
    tau_int : float
        Integrated autocorrelation time in intervals (``1 + 2 sum rho``) that
        the error bar implies, ``n stderr^2 / var``.
    tau_int_time : float
        The same in time units (iterations for maps).
    tau_int_window : float
        Sokal's windowed estimate, in intervals.
    decorrelation_time : float
        ``1 + 2 sum |rho|`` (windowed) in time units.
    decorrelated : bool
        Whether the window closed within half the run (False: the local
        exponents stay correlated over the whole run).
    n_independent : float
        Averaging time over the decorrelation time.
    halves_z : float or None
        Second half's mean minus the first's, in standard errors (None:
        fewer than 8 intervals, or both halves constant and different).
    change_points : list of float
        Times of the detected changes of the mean, from the start of the averaging.
    """

    index: int
    batch_stderr: float
    blocking_stderr: float
    stderr: float
    error_method: str
    plateau_reached: bool
    plateau_level: int | None
    plateau_blocks: int | None
    blocking_bound: str | None
    tau_int: float
    tau_int_time: float
    tau_int_window: float
    decorrelation_time: float
    n_independent: float
    decorrelated: bool
    halves_z: float | None
    change_points: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"index": self.index, "stderr": self.stderr, "error_method": self.error_method,
                "batch_stderr": self.batch_stderr, "blocking_stderr": self.blocking_stderr,
                "plateau_reached": self.plateau_reached, "plateau_level": self.plateau_level,
                "plateau_blocks": self.plateau_blocks, "blocking_bound": self.blocking_bound,
                "tau_int": self.tau_int, "tau_int_time": self.tau_int_time, "tau_int_window": self.tau_int_window,
                "decorrelation_time": self.decorrelation_time, "decorrelated": self.decorrelated,
                "n_independent": self.n_independent,
                "halves_z": self.halves_z,
                "change_points": list(self.change_points)}


@dataclass
class Convergence:
    """The diagnostics of a spectrum's error bars.

    Attributes
    ----------
    exponents : list of ExponentDiagnostics
    trustworthy : bool
        No rule of the module docstring fired.
    reasons : list of str
        One line per rule that fired.
    stderr : ndarray, shape (k,)
        The honest standard errors.
    error_method : str
        How ``stderr`` was formed, for reports.
    n_intervals : int
    interval_time : float
    """

    exponents: list
    trustworthy: bool
    reasons: list
    stderr: np.ndarray
    error_method: str
    n_intervals: int
    interval_time: float

    def to_dict(self) -> dict:
        return {"trustworthy": self.trustworthy, "reasons": list(self.reasons),
                "error_method": self.error_method, "n_intervals": self.n_intervals,
                "interval_time": self.interval_time, "min_independent": MIN_INDEPENDENT,
                "regime_level": REGIME_LEVEL, "min_blocks": MIN_BLOCKS,
                "exponents": [e.to_dict() for e in self.exponents]}


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _round_up(x: float) -> float:
    """``x`` rounded up to two significant digits (a time to suggest)."""
    if not (x > 0 and math.isfinite(x)):
        return x
    scale = 10.0 ** (math.floor(math.log10(x)) - 1)
    return math.ceil(x / scale - 1e-9) * scale


def _indices(items) -> str:
    """``[1, 2, 3, 5]`` -> ``"1-3, 5"``."""
    items = sorted(items)
    runs, start = [], None
    for a, b in zip(items, items[1:] + [None]):
        start = a if start is None else start
        if b != a + 1:
            runs.append(f"{start}" if start == a else f"{start}-{a}")
            start = None
    return ", ".join(runs)


def diagnose(local_exponents, interval_time: float, *, n_batches: int = 20,
             time_keyword: str = "t_total") -> Convergence:
    """Diagnose the error bars of the means of the local exponents.

    Parameters
    ----------
    local_exponents : array_like, shape (n, k) or (n,)
        ``log|R_ii| / tau`` of every QR interval of the averaging phase, in
        time order, columns in descending order of the exponents.
    interval_time : float
        The QR interval ``tau`` (time units; iterations for maps).
    n_batches : int
        Batches of the batch-means error (the QR engine's, 20).
    time_keyword : str
        The caller's name of the averaging time, used in the reasons
        (``"t_total=2000"``), so that an interface can name its own option.

    Returns
    -------
    Convergence

    Raises
    ------
    ValueError
        Fewer than 4 intervals, or a non-positive interval.
    """
    x = np.asarray(local_exponents, dtype=float)
    x = x.reshape(x.shape[0], -1)
    n, k = x.shape
    tau = float(interval_time)
    if not (tau > 0 and math.isfinite(tau)):
        raise ValueError(f"the QR interval must be a positive time, got {interval_time}")
    if n < 4:
        raise ValueError(f"need at least 4 QR intervals for convergence diagnostics, got {n}")
    if not np.all(np.isfinite(x)):
        raise ValueError("the local exponents hold NaN or inf values")
    batch, _ = batch_means(x, n_batches)
    blk = blocking(x)
    window = integrated_autocorrelation_time(x)
    t_dec, decorrelated = decorrelation_time(x)
    var = x.var(axis=0)
    z = halves(x) if n >= 8 else np.full(k, np.nan)
    per_level = REGIME_LEVEL / k
    items = []
    for i in range(k):
        level = blk.plateau_level[i]
        b_err, bl_err = float(batch[i]), float(blk.stderr[i])
        use_blocking = blk.bound[i] != "upper" and bl_err > b_err
        err = bl_err if use_blocking else b_err
        cps = change_points(x[:, i], level=per_level, min_size=MIN_SEGMENT) if n >= 2 * MIN_SEGMENT else []
        t_int = float(n * err ** 2 / var[i]) if var[i] > 0 else 1.0
        items.append(ExponentDiagnostics(
            index=i + 1, batch_stderr=b_err, blocking_stderr=bl_err, stderr=err,
            error_method="blocking" if use_blocking else "batch means",
            plateau_reached=bool(blk.reached[i]), plateau_level=level,
            plateau_blocks=None if level is None else int(blk.n_blocks[level]), blocking_bound=blk.bound[i],
            tau_int=t_int, tau_int_time=t_int * tau, tau_int_window=float(window.tau[i]),
            decorrelation_time=float(t_dec[i]) * tau, n_independent=n / float(t_dec[i]),
            decorrelated=bool(decorrelated[i]),
            halves_z=_finite(z[i]), change_points=[c * tau for c in cps]))

    reasons = []
    stuck = [e for e in items if not e.decorrelated]
    few = [e for e in items if e.n_independent < MIN_INDEPENDENT and e.decorrelated]
    if stuck:
        reasons.append(f"the local exponents of exponent{'s' if len(stuck) > 1 else ''} "
                       f"{_indices(e.index for e in stuck)} stay correlated over the whole run (a periodic or "
                       f"quasi-periodic orbit, or a run shorter than its correlations): one run cannot say how "
                       f"uncertain the mean is; run an ensemble or average much longer")
    if few:
        worst = min(few, key=lambda e: e.n_independent)
        need = _round_up(n * tau * MIN_INDEPENDENT / worst.n_independent)
        others = [e.index for e in few if e is not worst]
        also = f" (also exponent{'s' if len(others) > 1 else ''} {_indices(others)})" if others else ""
        reasons.append(f"too few independent samples: {worst.n_independent:.0f} (averaging time over the "
                       f"decorrelation time {worst.decorrelation_time:.3g}) for exponent {worst.index}, fewer than "
                       f"{MIN_INDEPENDENT:g}{also}; {time_keyword}={need:g} or longer would do")
    flat = [e.index for e in items if e.blocking_bound == "lower"]
    if flat:
        reasons.append(f"no blocking plateau for exponent{'s' if len(flat) > 1 else ''} {_indices(flat)}: the "
                       f"blocks stay positively correlated up to the last level with {MIN_BLOCKS} blocks, so the "
                       f"error bars are lower bounds; average longer")
    changed = [e for e in items if e.change_points]
    if changed:
        first = changed[0]
        times = ", ".join(f"{t:.4g}" for t in first.change_points)
        reasons.append(f"change of regime: the mean of exponent {first.index} changes at t = {times} after the "
                       f"start of the averaging (CUSUM test at {REGIME_LEVEL:g} over the exponents"
                       f"{'; also exponents ' + _indices(e.index for e in changed[1:]) if len(changed) > 1 else ''})"
                       f"; one run's error bar does not cover both regimes: run an ensemble or average longer")
    stderr = np.array([e.stderr for e in items])
    size = n // min(n_batches, n)
    batch_text = f"batch means ({min(n_batches, n)} batches of {size} intervals)"
    by_blocking = [e.index for e in items if e.error_method == "blocking"]
    if not by_blocking:
        method = f"{batch_text}, not below the blocking estimate"
    elif len(by_blocking) == k:
        method = f"blocking (Flyvbjerg-Petersen), larger than the {batch_text}"
    else:
        method = f"the larger of the {batch_text} and blocking (Flyvbjerg-Petersen): blocking for exponents " \
                 f"{_indices(by_blocking)}"
    return Convergence(exponents=items, trustworthy=not reasons, reasons=reasons, stderr=stderr,
                       error_method=method, n_intervals=n, interval_time=tau)


def qr_interval_check(exponents, interval_time: float, step: float | None = None, local_exponents=None) -> dict:
    """Whether the QR interval is short enough for the spread of the requested exponents.

    Over one interval ``tau`` the tangent vectors' lengths part by
    ``exp((lambda_1 - lambda_k) tau)``; above 1e8 (:data:`QR_SPREAD_LIMIT`)
    the last exponents keep fewer than half of the 16 digits of the
    arithmetic and measure round-off.

    What parts the vectors within one interval is that interval's own
    spread, ``(max_j - min_j) log|R_jj|`` over the exponents, i.e. ``tau``
    times the range of its local exponents. Where the local exponents burst
    (stiff modes that switch on in events) single intervals spread much
    more than the mean exponents do, and the mean check passes an interval
    that loses the bottom exponents in the bursts. Given the local exponents,
    the check therefore judges on the :data:`QR_SPREAD_PERCENTILE` th
    percentile of the single intervals' spread (and on the mean spread, which
    it rarely exceeds); without them, on the mean exponents alone.

    Parameters
    ----------
    exponents : array_like, shape (k,)
        The mean exponents.
    interval_time : float
        ``tau``.
    step : float, optional
        The time step: the suggested interval is a whole number of steps (at
        least one).
    local_exponents : array_like, shape (n_intervals, k), optional
        ``log|R_jj| / tau`` of each interval (rows with a non-finite entry
        are left out).

    Returns
    -------
    dict
        ``spread_per_interval`` ``(lambda_1 - lambda_k) tau`` of the mean
        exponents, ``spread_per_interval_p95`` the percentile of the single
        intervals' spread and ``share_beyond_limit`` the fraction of intervals
        whose spread exceeds the limit (both None without local exponents),
        ``limit``, ``ok`` (every judged spread within the limit),
        ``suggested_qr_time`` (None when ok): the longest interval, in whole
        steps, that brings the larger judged spread to :data:`QR_SAFETY` of
        the limit, scaling it in proportion to the interval. For bursts
        shorter than the interval that scaling is optimistic (a shorter
        interval can still hold a whole burst): the run with the suggested
        interval checks itself again.

    References
    ----------
    .. [1] K. Geist, U. Parlitz, W. Lauterborn, Prog. Theor. Phys. 83, 875
       (1990): the re-orthonormalisation interval against the spread of the
       spectrum.
    """
    lam = np.asarray(exponents, dtype=float)
    tau = float(interval_time)
    spread = float(lam.max() - lam.min()) if lam.size else 0.0
    per = spread * tau
    p95 = share = None
    judged = per
    if local_exponents is not None:
        local = np.asarray(local_exponents, dtype=float)
        if local.ndim != 2 or (lam.size and local.shape[1] != lam.size):
            raise ValueError(f"local_exponents must have shape (n_intervals, {lam.size}), got {local.shape}")
        local = local[np.all(np.isfinite(local), axis=1)]
        if local.shape[0] and local.shape[1]:
            single = (local.max(axis=1) - local.min(axis=1)) * tau
            p95 = float(np.percentile(single, QR_SPREAD_PERCENTILE))
            share = float(np.mean(single > QR_SPREAD_LIMIT))
            judged = max(per, p95)
    ok = bool(judged <= QR_SPREAD_LIMIT)
    suggested = None
    if not ok:
        t = QR_SAFETY * QR_SPREAD_LIMIT * tau / judged
        if step:
            t = max(1, math.floor(t / step + 1e-9)) * step
        suggested = float(t)
    return {"spread_per_interval": per, "spread_per_interval_p95": p95, "share_beyond_limit": share,
            "limit": QR_SPREAD_LIMIT, "ok": ok, "suggested_qr_time": suggested}


def sum_check_ok(exponent_sum: float, mean_divergence: float) -> bool:
    """Whether a full spectrum's sum agrees with the mean divergence (see the module docstring)."""
    diff = abs(float(exponent_sum) - float(mean_divergence))
    return bool(diff <= max(SUM_CHECK_RELATIVE * abs(float(mean_divergence)), SUM_CHECK_ABSOLUTE))
