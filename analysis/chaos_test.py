"""A chaos test for a time-series estimate: surrogate data, then the exponent's interval.

A positive exponent from data is no evidence of chaos by itself: the
estimators return numbers for noise too (a linear AR(1) series gets a
positive local-linear spectrum; a quasi-periodic signal a positive
Rosenstein slope). The test has two parts:

1. **Is there nonlinear structure?** The series is compared with IAAFT
   surrogates (:mod:`analysis.surrogates`), which share its power spectrum
   and its distribution of values and are otherwise random: realisations
   of the null hypothesis "a linear Gaussian process seen through a static
   monotone function". The discriminating statistic is the out-of-sample
   error of a zeroth-order (local-constant) predictor in the estimate's
   embedding (:func:`prediction_error`); deterministic structure lowers it.
   The one-sided rank p-value is ``(1 + #{surrogates with an error <= the
   data's}) / (N + 1)``, at least ``1 / (N + 1)``.
2. **Is the largest exponent positive?** Only beyond its stated
   uncertainty: the lower end of ``exponent +- 2 uncertainty`` must be
   above zero.

The verdict:

- ``"chaotic"``: the null is rejected (``p <= alpha``) and the exponent's
  interval lies above zero;
- ``"nonlinear, chaos not shown"``: rejected, but the interval reaches zero
  (rejection shows nonlinearity, or nonstationarity, or a strictly periodic
  signal whose lines the Fourier surrogates smear: not chaos);
- ``"not distinguishable from linear noise"``: not rejected (whatever the
  exponent: linear noise would give the same);
- ``"undecided"``: the test could not be run (too short a series), or it
  rejected the null but the estimator gave no exponent.

Why this statistic and not the estimator's own exponent on each
surrogate: the exponent is costly (``N`` more estimator runs, with
neighbouring embeddings), and on surrogates the estimators often fail
outright (no linear region), which leaves no distribution to rank
against. The prediction error itself is cheap (one KD-tree per series, at most
:data:`MAX_REFERENCES` predictions), defined for any series, and the
standard nonlinear-prediction statistic (Sugihara & May 1990; Kantz &
Schreiber 2004, Sect. 4.2 and 7.1; TISEAN ``zeroth``). It predicts one
delay ahead (one step for a map), from :data:`NEIGHBOURS` neighbours
outside a Theiler window of one mean period, so that the prediction does
not come from the point's own recent past. A series longer than
:data:`MAX_TEST_SAMPLES` is tested on its first :data:`MAX_TEST_SAMPLES`
samples (a few thousand predictions need no more).

**The same procedure on the data and on every surrogate** (Theiler et al.
1992): the statistic's data-adaptive choices, the delay (the
estimator's rule: the autocorrelation's 1/e lag, or the earlier of it and
the mutual information's minimum for the local-linear spectrum), the
dimension (false nearest neighbours) and the Theiler window (the mean
period), are made on the tested series and made again on each surrogate;
only an embedding the user gave is held fixed. The test used to reuse the
estimate's embedding, chosen on the data alone, for every surrogate. The
false-nearest-neighbour criterion is itself a prediction test, of the
coordinate one delay after the last, the very value the statistic
predicts, and stops at the first dimension where the data's neighbours
predict it well; reused on the surrogates, that choice favours the data.
Re-chosen, the data's statistic moved up among its surrogates' by
+0.35 +- 0.14 of their spread (AR(1), phi = 0.95, 10 paired seeds). The
price: one false-nearest-neighbour search per surrogate, which on
noise-like series runs through all ten dimensions (``stchaos estimate``
on 4000 samples of white noise: 6 s before, 60 s now, on a shared machine
under a load of about 7).

**A second cause, not removed** (``benchmarks/bench_coverage.py
--surrogate-bias``; docs/estimators.md): Fourier surrogates are periodic,
the data are not. The surrogates keep the data's *circular*
autocorrelation, in which the pairs that wrap from the end to the start
(uncorrelated in the data, as correlated as any other pair in a
surrogate) count too, so inside the stretch a surrogate is less
correlated at a lag ``k`` than the data by about ``k / n`` of the
correlation. On AR(1) at 5000 samples the data's lag-``delay``
autocorrelation lies +0.31 +- 0.09 of the surrogates' spread above theirs
(40 seeds, end-matched; the same at phi = 0.99, +0.21 +- 0.07 at
phi = 0.5, where the statistic's lags are short and it does no harm). The
statistic spans ``dim x delay`` samples, about 200 at phi = 0.95 and 500
at phi = 0.99, so there the data look a little more predictable than
their surrogates. Measured after the change (Rosenstein's default
estimate, 39 surrogates, 20 seeds): the null rejected in 3 of 20 AR(1)
series with phi = 0.95 (4 before) and 0 of 20 with phi = 0.99 (2 before). End matching helps only
as far as the ends continue each other. Surrogates that are typical
realisations of a fitted linear model (a different null: the model's
spectrum, not the data's periodogram) would address it too; not done.

**The statistic on the periodic continuation** (``periodic=True``, an
option; default off): the data and every surrogate are read as one period
of their periodic continuation, sample indices modulo ``n``, so that there
are ``n`` delay vectors, each with its target, and the Theiler window is
circular (:func:`prediction_error`). Why it should remove the second cause:
the second-order quantities a delay-vector statistic is built from are the
products ``x_i x_{i+k}`` over the pairs it sees. On the stretch those are
the pairs with ``i + k < n``, whose sum (the linear autocovariance) differs
between the data and a surrogate by exactly the wrapped pairs. On the
periodic continuation every ``i`` has its partner ``(i + k) mod n``, and
the sum over all of them is the circular autocovariance, the inverse
Fourier transform of the periodogram: the same for the data and an exact
Fourier surrogate by construction, and for IAAFT to its
``max_spectrum_mismatch``. What stays different is only where the
correlation sits: in the data the wrapped pairs are uncorrelated and the
deficit is at one place, the seam; a surrogate is circularly stationary.
The cost is that seam, one jump of the data from its last sample to its
first (end matching, done first, makes it as small as the series allows):
the ``dim x delay`` references whose vectors or targets reach over
it (4 % of 5000 samples at phi = 0.95) are predicted from a state the
series never visits, and the Theiler window has to be taken circularly,
or a reference near the end would find its own continuation at the start.
Measured (``benchmarks/bench_coverage.py --surrogate-bias ar1 --seeds 20
--periodic``: both statistics on the same data, surrogates and
embeddings): AR(1), phi = 0.95: z = -0.40 +- 0.24 plain, -0.27 +- 0.23
periodic (paired change +0.13 +- 0.12), rejections 3 and 1 of 20;
phi = 0.99: -0.28 +- 0.24 and -0.14 +- 0.24 (+0.14 +- 0.13), rejections
0 and 2; over the 40: -0.34 +- 0.17 and -0.21 +- 0.16 (+0.13 +- 0.09), 3 of
40 rejections either way; iid noise: +0.23 +- 0.23 and +0.11 +- 0.23,
rejections 0 and 1 of 20. The power stayed (``--chaos-test
--periodic --methods rosenstein --seeds 10 --systems logistic,henon,lorenz_x``:
the null rejected in 30 of 30, the same tally of verdicts as without it). The change
goes the predicted way but is within 1.5 standard errors of none, the
periodic statistic is not shown unbiased, and the rejections did not drop:
kept as an option, the default unchanged (docs/estimators.md).

References
----------
.. [1] J. Theiler, S. Eubank, A. Longtin, B. Galdrikian, J. D. Farmer,
   "Testing for nonlinearity in time series: the method of surrogate
   data", Physica D 58, 77 (1992).
.. [2] D. Prichard, J. Theiler, Phys. Rev. Lett. 73, 951 (1994):
   multivariate surrogates.
.. [3] T. Schreiber, A. Schmitz, Phys. Rev. Lett. 77, 635 (1996); Physica D
   142, 346 (2000).
.. [4] G. Sugihara, R. M. May, "Nonlinear forecasting as a way of
   distinguishing chaos from measurement error in time series", Nature
   344, 734 (1990).
.. [5] H. Kantz, T. Schreiber, "Nonlinear Time Series Analysis", 2nd ed.,
   Cambridge (2004), Sect. 4.2 (the zeroth-order predictor), chapter 7
   (surrogate tests).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from analysis.embedding import choose_delay, choose_dimension, delay_vectors, mean_period
from analysis.neighbours import theiler_neighbours
from analysis.spectrum_measures import POSITIVE_Z
from analysis.surrogates import end_matched, iaaft
from analysis.validation import (DataError, EstimatorFailure, as_multivariate, check_int, check_positive,
                                 standardised)

#: Surrogates by default: with alpha = 0.05 the smallest p-value is 1/40 = 0.025.
N_SURROGATES = 39
#: Significance level of the one-sided rank test.
ALPHA = 0.05
#: Neighbours of the local-constant predictor.
NEIGHBOURS = 5
#: Predictions per series (evenly spread reference points; bounds the cost on long series).
MAX_REFERENCES = 2000
#: The test uses at most this many samples (the first ones): the surrogates cost O(n log n) per iteration, and
#: the statistic, at most MAX_REFERENCES predictions, gains little from more (measured on Lorenz x at 10^5
#: samples: 47 s for the whole series, 45 s of it for the surrogates).
MAX_TEST_SAMPLES = 1 << 14
#: Embedding dimension of the test when the automatic choice found none (noise).
FALLBACK_DIM = 3
#: Fewest predictions the test accepts.
MIN_REFERENCES = 50
#: Surrogates whose Fourier amplitudes miss the data's by more than this (relative) get a warning.
SPECTRUM_MISMATCH_WARNING = 0.05

VERDICTS = ("chaotic", "nonlinear, chaos not shown", "not distinguishable from linear noise", "undecided")


@dataclass
class ChaosTest:
    """The verdict of a surrogate test combined with an exponent's interval.

    Attributes
    ----------
    verdict : str
        One of :data:`VERDICTS`.
    reason : str
        One line saying why.
    p_value : float or None
        One-sided rank p-value (``None`` when the test could not run).
    n_surrogates : int
    alpha : float
    statistic : dict
        ``name``, ``value`` (on the data), ``dim``, ``delay``, ``horizon``,
        ``neighbours``, ``theiler``, ``n_references`` (as chosen on the
        data; each surrogate gets its own), ``embedding_choice``.
    surrogate_method : str
    surrogate_statistics : ndarray
        The statistic on each surrogate, ascending.
    exponent, uncertainty : float or None
        The largest exponent and its stated (standard) uncertainty, as given.
    z : float
        Its interval is ``exponent +- z uncertainty``.
    surrogates : dict
        ``end_matched`` (``[start, stop]`` of the series the surrogates
        are made of: within its first :data:`MAX_TEST_SAMPLES`), ``max_iterations`` (of the IAAFT loop),
        ``max_spectrum_mismatch``, ``seed`` (as given, or ``None``).
    wall_s : float
        Seconds the test took (surrogates and statistics).
    warnings : list of str
        One-line warnings (surrogates that miss the data's spectrum by more
        than :data:`SPECTRUM_MISMATCH_WARNING`).
    """

    verdict: str
    reason: str
    p_value: float | None
    n_surrogates: int
    alpha: float
    statistic: dict
    surrogate_method: str
    surrogate_statistics: np.ndarray = field(repr=False)
    exponent: float | None = None
    uncertainty: float | None = None
    z: float = POSITIVE_Z
    surrogates: dict = field(default_factory=dict, repr=False)
    wall_s: float = 0.0
    warnings: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """As JSON (``chaos_test``): no NaN, numbers as Python floats."""
        finite = lambda v: None if v is None or not math.isfinite(v) else float(v)  # noqa: E731
        return {
            "verdict": self.verdict, "reason": self.reason, "p_value": finite(self.p_value),
            "n_surrogates": self.n_surrogates, "alpha": self.alpha,
            "statistic": {k: (finite(v) if isinstance(v, float) else v) for k, v in self.statistic.items()},
            "surrogate_method": self.surrogate_method,
            "surrogate_statistics": [float(v) for v in self.surrogate_statistics],
            "exponent_interval": (None if self.exponent is None or self.uncertainty is None
                                  or not math.isfinite(self.uncertainty)
                                  else [self.exponent - self.z * self.uncertainty,
                                        self.exponent + self.z * self.uncertainty]),
            "surrogates": self.surrogates, "wall_s": self.wall_s, "warnings": list(self.warnings),
        }


def prediction_error(x, dim: int, delay: int, horizon: int, *, neighbours: int = NEIGHBOURS, theiler: int = 0,
                     references=None, periodic: bool = False) -> float:
    """Normalised error of the local-constant predictor ``horizon`` samples ahead.

    Each reference delay vector ``X_i`` is predicted by the mean of the
    values ``horizon`` samples after its ``neighbours`` nearest neighbours
    (Euclidean, outside the Theiler window, among the vectors whose future
    exists). The error is the RMS over references and channels of the
    prediction error, each channel in units of its standard deviation
    (1 means no better than the mean).

    With ``periodic=True`` the series is read as one period of its periodic
    continuation: sample indices are taken modulo ``n``, so there are ``n``
    delay vectors, every one with a future (the vectors and targets near
    the end reach over the seam into the start), and the Theiler window is
    circular (``min(|i - j|, n - |i - j|) <= theiler`` is left out). It is
    the plain error of the series written out over ``n + dim x delay``
    samples of its continuation, all ``n`` vectors candidates, but for that
    window (module docstring, "The statistic on the periodic continuation").

    Parameters
    ----------
    x : array_like, shape (n,) or (n, c)
    dim, delay, horizon : int
    neighbours, theiler : int
    references : ndarray of int, optional
        Vector indices predicted (default: at most :data:`MAX_REFERENCES`,
        evenly spread).
    periodic : bool
        Compute it on the periodic continuation of ``x`` (indices modulo ``n``).

    Returns
    -------
    float

    References
    ----------
    .. [1] H. Kantz, T. Schreiber, "Nonlinear Time Series Analysis" (2004), Sect. 4.2.
    """
    z, _ = standardised(as_multivariate(x))
    span = (dim - 1) * delay
    if periodic:
        return _periodic_prediction_error(z, dim, delay, horizon, neighbours, theiler, references)
    X = delay_vectors(z, dim, delay)
    n_cand = X.shape[0] - horizon
    if n_cand < neighbours + 2 * theiler + 2:
        raise DataError(f"a prediction {horizon} samples ahead with dim={dim}, delay={delay} and theiler={theiler} "
                        f"needs a longer series than {z.shape[0]} samples")
    refs = default_references(n_cand) if references is None else np.asarray(references, dtype=np.intp)
    _, j = theiler_neighbours(X, neighbours, theiler, queries=refs, n_candidates=n_cand)
    ok = np.all(j >= 0, axis=1)
    return _rms_error(z, refs[ok], j[ok], span + horizon)


def _periodic_prediction_error(z, dim, delay, horizon, neighbours, theiler, references) -> float:
    """:func:`prediction_error` on the periodic continuation of the standardised ``z`` (indices modulo n)."""
    n = z.shape[0]
    span = (dim - 1) * delay
    w = check_int(theiler, "theiler", 0)
    if n < neighbours + 2 * w + 2 or span + horizon >= n:
        raise DataError(f"a periodic prediction {horizon} samples ahead with dim={dim}, delay={delay} and "
                        f"theiler={w} needs a longer series than {n} samples")
    ext = z[np.arange(n + span + horizon) % n]
    X = delay_vectors(ext[:n + span], dim, delay)  # n vectors, row i starts at sample i
    refs = default_references(n) if references is None else np.asarray(references, dtype=np.intp)
    _, j = theiler_neighbours(X, neighbours, w, queries=refs, circular=True)  # the length check leaves enough
    return _rms_error(ext, refs, j, span + horizon)


def _rms_error(z, refs, j, ahead: int) -> float:
    """RMS error of predicting ``z[refs + ahead]`` by the mean of ``z[j + ahead]`` over each row of neighbours."""
    err = z[refs + ahead] - z[j + ahead].mean(axis=1)
    return float(np.sqrt(np.mean(err * err)))


def default_references(n_candidates: int) -> np.ndarray:
    """At most :data:`MAX_REFERENCES` evenly spread indices in ``0 .. n_candidates - 1``."""
    return np.unique(np.linspace(0, n_candidates - 1, min(n_candidates, MAX_REFERENCES)).round().astype(np.intp))


def fallback_embedding(x, dim: int | None = None, delay: int | None = None, *,
                       delay_method: str = "autocorrelation", dim_method: str = "fnn") -> tuple[int, int, str]:
    """The test's embedding of one series: what is given, the rest chosen as the estimators choose it.

    The delay: ``delay_method`` (:func:`analysis.embedding.choose_delay`;
    where it finds none, 1); the dimension: ``dim_method`` at that delay
    (:func:`analysis.embedding.choose_dimension`; where none meets the
    criterion, :data:`FALLBACK_DIM`). Several channels: ``dim = delay = 1``
    unless given. :func:`chaos_test` applies it to the data and to every
    surrogate alike.
    """
    arr = as_multivariate(x)
    if arr.shape[1] > 1:
        return dim or 1, delay or 1, "several observables: the channels are the state"
    how = []
    if delay is None:
        try:
            delay = choose_delay(arr[:, 0], delay_method).delay
        except EstimatorFailure:
            delay, _ = 1, how.append(f"delay 1 (no {delay_method} delay)")
    if dim is None:
        try:
            dim = choose_dimension(arr[:, 0], delay, dim_method).dim
        except EstimatorFailure:
            dim, _ = FALLBACK_DIM, how.append(f"dim {FALLBACK_DIM} (no dimension met the {dim_method} criterion)")
    return dim, delay, "; ".join(how) or "automatic"


def theiler_window(x) -> int:
    """The test's Theiler window: one mean period (the largest over channels), at most a tenth of the series."""
    arr = as_multivariate(x)
    return int(min(max(mean_period(arr[:, c]) for c in range(arr.shape[1])), arr.shape[0] // 10))


def decide(p_value: float | None, alpha: float, exponent: float | None, uncertainty: float | None,
           z: float = POSITIVE_Z, estimate_error: str | None = None) -> tuple[str, str]:
    """The verdict and its one-line reason from the p-value and the exponent's interval (module docstring)."""
    if p_value is None:
        return "undecided", "the surrogate test could not be run"
    if p_value > alpha:
        return ("not distinguishable from linear noise",
                f"the prediction error of the data is within that of linear surrogates (p = {p_value:.3g} > {alpha:g})")
    rejected = f"the data are more predictable than linear surrogates (p = {p_value:.3g} <= {alpha:g})"
    if exponent is None or uncertainty is None or not math.isfinite(uncertainty):
        why = f": {estimate_error.split(';')[0]}" if estimate_error else ""
        return "undecided", f"{rejected}, but the estimator gave no exponent with an uncertainty{why}"
    low = exponent - z * uncertainty
    if low > 0:
        return "chaotic", f"{rejected}, and the largest exponent is positive: {exponent:.4g} +- {z:g} x {uncertainty:.2g}"
    return ("nonlinear, chaos not shown",
            f"{rejected}, but the largest exponent {exponent:.4g} +- {z:g} x {uncertainty:.2g} is not positive beyond "
            "its uncertainty (periodic, quasi-periodic or otherwise nonlinear, not shown chaotic)")


def chaos_test(x, exponent: float | None = None, uncertainty: float | None = None, *, dim: int | None = None,
               delay: int | None = None, estimate_error: str | None = None, n_surrogates: int = N_SURROGATES,
               rng: np.random.Generator | None = None, seed: int | None = None, alpha: float = ALPHA,
               neighbours: int = NEIGHBOURS, groups=None, delay_method: str = "autocorrelation",
               dim_method: str = "fnn", periodic: bool = False) -> ChaosTest:
    """Test a series against linear-noise surrogates and combine the result with its exponent's interval.

    Parameters
    ----------
    x : array_like, shape (n,) or (n, c)
        The series the exponent was estimated from (several channels get
        multivariate surrogates that keep the cross-spectra).
    exponent, uncertainty : float, optional
        The largest exponent and its standard uncertainty (``None``: the
        estimator gave none; see ``estimate_error``).
    dim, delay : int, optional
        The embedding, if given (by the user, not chosen from these data);
        ``None``: chosen by :func:`fallback_embedding` with ``delay_method``
        and ``dim_method`` (the estimator's rules) on the tested series,
        and again on each surrogate (module docstring).
    estimate_error : str, optional
        Why the estimator gave no exponent.
    n_surrogates : int
    rng : numpy.random.Generator, optional
        Source of the surrogates' phases; default ``numpy.random.default_rng(seed)``.
    seed : int, optional
        Recorded in the result (and seeds the default ``rng``).
    alpha : float
        Significance level (one-sided).
    neighbours : int
        Of the local-constant predictor.
    delay_method, dim_method : str
        The rules of the automatic choices (as :func:`analysis.embedding.embed`).
    groups : list of array_like of int, optional
        Channels predicted together (each group is one state, e.g. one
        window of a field); the statistic is the mean of the groups'
        errors. Default: all channels, one group. The surrogates are made
        of all channels together, so that the cross-spectra between groups
        are kept too.
    periodic : bool
        Compute the statistic on the periodic continuation of the tested
        series and of every surrogate alike (:func:`prediction_error`;
        module docstring, "The statistic on the periodic continuation");
        the statistic's ``name`` says so. Off by default: measured, it did
        not remove the bias it addresses beyond the standard error.

    Returns
    -------
    ChaosTest

    Raises
    ------
    DataError
        For input an estimator would refuse (NaN, constant), or
        ``n_surrogates < 1``.

    References
    ----------
    .. [1] J. Theiler et al., Physica D 58, 77 (1992).
    .. [2] T. Schreiber, A. Schmitz, Phys. Rev. Lett. 77, 635 (1996).
    .. [3] D. Prichard, J. Theiler, Phys. Rev. Lett. 73, 951 (1994).
    .. [4] H. Kantz, T. Schreiber, "Nonlinear Time Series Analysis" (2004), chapter 7.
    """
    t0 = time.perf_counter()
    arr = as_multivariate(x)
    n_surrogates = check_int(n_surrogates, "n_surrogates")
    alpha = check_positive(alpha, "alpha")
    neighbours = check_int(neighbours, "neighbours")
    rng = np.random.default_rng(seed) if rng is None else rng
    multi = arr.shape[1] > 1
    method = "multivariate IAAFT" if multi else "IAAFT"
    given = dict(dim=dim, delay=delay, delay_method=delay_method, dim_method=dim_method)
    lag = delay if delay is not None else 1 if multi else fallback_embedding(
        arr[:MAX_TEST_SAMPLES], 1, None, delay_method=delay_method)[1]
    start, stop = end_matched(arr[:MAX_TEST_SAMPLES], lag=lag)
    sub = arr[start:stop]
    name = ("local-constant prediction error" + (" on the periodic continuation" if periodic else "")
            + ("" if groups is None else f" (mean of {len(groups)} groups)"))
    groups = [np.arange(sub.shape[1])] if groups is None else [np.asarray(g, dtype=np.intp) for g in groups]
    choose = {"dim": dim, "delay": delay} if multi else given  # several channels: no automatic choice

    def setup(y):
        """The data-adaptive choices, made on ``y`` itself (the same rule for the data and every surrogate)."""
        d, tau, how = fallback_embedding(y, **choose)
        w = theiler_window(y)
        n_cand = y.shape[0] if periodic else y.shape[0] - (d - 1) * tau - tau  # horizon = delay
        refs = default_references(n_cand) if n_cand > 0 else np.zeros(0, dtype=np.intp)
        fits = refs.size >= MIN_REFERENCES and n_cand >= neighbours + 2 * w + 2 and d * tau < y.shape[0]
        return d, tau, w, refs, how, fits

    def statistic(y, d, tau, w, refs):
        return float(np.mean([prediction_error(y[:, g], d, tau, tau, neighbours=neighbours, theiler=w, references=refs,
                                               periodic=periodic) for g in groups]))

    auto_dim, auto_delay, theiler, refs, how, fits = setup(sub)
    horizon = auto_delay
    rechosen = not multi and (dim is None or delay is None)
    stat = {"name": name, "value": None, "dim": auto_dim, "delay": auto_delay,
            "horizon": horizon, "neighbours": neighbours, "theiler": int(theiler), "n_references": 0,
            "embedding_choice": ("given" if dim is not None and delay is not None else how if multi else
                                 f"{how}, on the tested series and again on each surrogate")}
    info = {"end_matched": [start, stop], "max_iterations": None, "max_spectrum_mismatch": None, "seed": seed}
    if not fits:
        verdict, reason = "undecided", (f"too short for the test: {sub.shape[0]} samples give {refs.size} predictions "
                                        f"{horizon} samples ahead in dim={auto_dim}, delay={auto_delay} "
                                        f"(at least {MIN_REFERENCES} needed)")
        return ChaosTest(verdict, reason, None, n_surrogates, alpha, stat, method, np.zeros(0), exponent, uncertainty,
                         surrogates=info, wall_s=time.perf_counter() - t0)
    value = statistic(sub, auto_dim, auto_delay, theiler, refs)
    surr = iaaft(sub if multi else sub[:, 0], n_surrogates, rng)
    values, unfit = [], 0
    for s in surr.values:
        s = s[:, None] if s.ndim == 1 else s
        choice = setup(s) if rechosen else (auto_dim, auto_delay, theiler, refs, how, True)
        if not choice[-1]:  # the surrogate's own choice leaves too few predictions: the data's choice
            choice, unfit = (auto_dim, auto_delay, theiler, refs, how, True), unfit + 1
        values.append(statistic(s, *choice[:4]))
    values = np.sort(values)
    p = (1 + int(np.sum(values <= value))) / (n_surrogates + 1)
    stat.update(value=value, n_references=int(refs.size))
    info.update(max_iterations=int(surr.iterations.max()), max_spectrum_mismatch=float(surr.spectrum_mismatch.max()))
    verdict, reason = decide(p, alpha, exponent, uncertainty, POSITIVE_Z, estimate_error)
    warnings = []
    if unfit:
        warnings.append(f"{unfit} of {n_surrogates} surrogates chose an embedding too large for the test and were "
                        f"tested in the data's (dim={auto_dim}, delay={auto_delay})")
    worst = info["max_spectrum_mismatch"]
    if worst > SPECTRUM_MISMATCH_WARNING:
        warnings.append(f"the surrogates match the data's Fourier amplitudes only to {worst:.0%} (IAAFT cannot do "
                        "better for a strongly non-Gaussian distribution): a rejection may come from that mismatch "
                        "rather than from nonlinear structure")
    return ChaosTest(verdict, reason, p, n_surrogates, alpha, stat, method, values, exponent, uncertainty,
                     surrogates=info, wall_s=time.perf_counter() - t0, warnings=warnings)


@dataclass
class TestedEstimate:
    """An estimate from data with its chaos test (:func:`estimate_with_test`).

    Attributes
    ----------
    method : str
        ``"rosenstein"``, ``"kantz"`` or ``"spectrum"``.
    result : LargestExponentResult or DataSpectrumResult or None
        ``None`` when the estimator found nothing to estimate (see :attr:`error`).
    error : str or None
        Why the estimator gave no exponent (an :class:`analysis.validation.EstimatorFailure`).
    chaos_test : ChaosTest
    """

    method: str
    result: object
    error: str | None
    chaos_test: ChaosTest

    @property
    def verdict(self) -> str:
        return self.chaos_test.verdict


METHODS = ("rosenstein", "kantz", "spectrum")


def estimate_with_test(x, method: str = "rosenstein", *, n_surrogates: int = N_SURROGATES, seed: int | None = None,
                       rng: np.random.Generator | None = None, alpha: float = ALPHA, periodic: bool = False,
                       **options) -> TestedEstimate:
    """The default estimate of a series and its chaos test, as ``stchaos estimate`` runs them.

    Parameters
    ----------
    x : array_like, shape (n,) or (n, c)
    method : {"rosenstein", "kantz", "spectrum"}
        :func:`analysis.rosenstein.rosenstein`, :func:`analysis.kantz.kantz`,
        or :func:`analysis.local_linear_spectrum.lyapunov_spectrum_from_data`.
    n_surrogates, seed, rng, alpha, periodic :
        As :func:`chaos_test`.
    **options
        Passed to the estimator (``dt``, ``dim``, ``delay``, ...).

    Returns
    -------
    TestedEstimate
        An estimator that found no structure to estimate (white noise: no
        embedding dimension, no linear region) gives ``result=None`` and
        its reason; the test still runs, so noise gets its verdict.

    Raises
    ------
    DataError
        For input the estimator refuses (NaN, constant, too short, impossible
        parameters).
    """
    if method not in METHODS:
        raise DataError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if method == "spectrum":
        from analysis.local_linear_spectrum import lyapunov_spectrum_from_data as estimator
    elif method == "kantz":
        from analysis.kantz import kantz as estimator
    else:
        from analysis.rosenstein import rosenstein as estimator
    n_surrogates = check_int(n_surrogates, "n_surrogates")
    try:
        res, error = estimator(x, **options), None
    except EstimatorFailure as err:
        res, error = None, str(err)
    if res is None:
        exponent = unc = None
    elif method == "spectrum":
        exponent, unc = float(res.exponents[0]), float(res.uncertainty[0])
    else:
        exponent, unc = res.exponent, res.uncertainty
    # the embedding as given, else chosen by the estimator's rules on the data and on each surrogate alike: the
    # estimate's own choice was made on the data alone (module docstring)
    default_delay = "earliest" if method == "spectrum" else "autocorrelation"
    rules = dict(delay_method=options.get("delay_method") or default_delay, dim_method=options.get("dim_method", "fnn"))
    test = chaos_test(x, exponent, unc, dim=options.get("dim"), delay=options.get("delay"), estimate_error=error,
                      n_surrogates=n_surrogates, rng=rng, seed=seed, alpha=alpha, periodic=periodic, **rules)
    return TestedEstimate(method=method, result=res, error=error, chaos_test=test)
