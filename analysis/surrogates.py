"""Surrogate series that keep the linear properties of data and destroy any nonlinear structure.

A surrogate has the same power spectrum (hence autocorrelation) and the
same distribution of values as the data, and is otherwise random: it is a
realisation of the null hypothesis "a stationary linear Gaussian process,
seen through a static monotone measurement function". A statistic that
separates the data from its surrogates rejects that null (Theiler et al.
1992).

- :func:`iaaft`: iterative amplitude-adjusted Fourier-transform surrogates
  (Schreiber & Schmitz 1996). Each iteration imposes the data's Fourier
  amplitudes (keeping the current phases), then the data's values (by rank
  order); the final step is the rank ordering, so the distribution is kept
  exactly and the spectrum to the accuracy the iteration reached
  (:attr:`Surrogates.spectrum_mismatch`). With several channels the phases
  are adjusted together, so that the cross-spectra are kept as well
  (Prichard & Theiler 1994; Schreiber & Schmitz 2000, Sect. 4.2).
- :func:`end_matched`: the sub-series whose ends fit together best. The
  discrete Fourier transform treats a series as periodic; a jump between
  its last and first values (or between their slopes) is a spurious
  feature every surrogate inherits as broadband power, which makes a
  periodic signal look "more deterministic than its surrogates"
  (Kantz & Schreiber 2004, Sect. 7.1; Schreiber & Schmitz 2000, Sect. 2.3).

Everything is vectorised over the surrogates and samples (``scipy.fft``);
the only loop is the iteration.

References
----------
.. [1] J. Theiler, S. Eubank, A. Longtin, B. Galdrikian, J. D. Farmer,
   "Testing for nonlinearity in time series: the method of surrogate data",
   Physica D 58, 77 (1992).
.. [2] D. Prichard, J. Theiler, "Generating surrogate data for time series
   with several simultaneously measured variables", Phys. Rev. Lett. 73,
   951 (1994).
.. [3] T. Schreiber, A. Schmitz, "Improved surrogate data for nonlinearity
   tests", Phys. Rev. Lett. 77, 635 (1996).
.. [4] T. Schreiber, A. Schmitz, "Surrogate time series", Physica D 142,
   346 (2000).
.. [5] H. Kantz, T. Schreiber, "Nonlinear Time Series Analysis", 2nd ed.,
   Cambridge (2004), chapter 7.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import fft

from analysis.validation import DataError, as_multivariate, check_int, standardised

#: Most iterations of the IAAFT loop.
MAX_ITERATIONS = 200
#: The loop also stops once the last STALL_WINDOW iterations lowered the spectral mismatch by less than this
#: fraction of it. Measured on exp(0.5 AR(1)), 4096 samples, 8 surrogates: run to a fixed point (450-1000
#: iterations) the mismatch is 0.03-0.11; a window of 1 stops at 20-60 iterations with 0.05-0.15, a window of 5
#: at 60-150 with 0.04-0.13. Gaussian-like series reach 0.1-0.2 % either way.
STALL_RTOL = 0.01
STALL_WINDOW = 5
#: End matching may leave out at most this fraction of the samples (both ends together).
MAX_TRIM = 0.1
#: Candidate first (and last) samples examined per end (a coarser grid for long series).
END_CANDIDATES = 1024
#: Shortest series surrogates are made of.
MIN_LENGTH = 16
#: Values (surrogates x samples x channels) iterated together (bounds memory to a few hundred MB).
BLOCK_VALUES = 1 << 22


@dataclass
class Surrogates:
    """Surrogates of a series and how well they met their constraints.

    Attributes
    ----------
    values : ndarray, shape (n_surrogates, n) or (n_surrogates, n, c)
        The surrogates (the shape of the input, with a leading axis).
    method : str
        ``"IAAFT"`` or ``"multivariate IAAFT"``.
    iterations : ndarray of int, shape (n_surrogates,)
        Iterations each surrogate took.
    converged : ndarray of bool, shape (n_surrogates,)
        Whether the iteration stopped before :data:`MAX_ITERATIONS` (the
        rank order stopped changing, or the spectral mismatch stopped
        improving: see :func:`iaaft`).
    spectrum_mismatch : ndarray, shape (n_surrogates,)
        ``|| |F(s)| - |F(x)| || / || |F(x)| ||`` over all frequencies (and
        channels): how far the surrogate's Fourier amplitudes are from the
        data's (0 would be exact).
    """

    values: np.ndarray = field(repr=False)
    method: str
    iterations: np.ndarray
    converged: np.ndarray
    spectrum_mismatch: np.ndarray


def end_matched(x, max_trim: float = MAX_TRIM, lag: int = 1) -> tuple[int, int]:
    """The sub-series ``x[start:stop]`` whose ends match best, leaving out at most ``max_trim`` of it.

    The mismatch is the sum over channels of Schreiber & Schmitz's
    discontinuities of value and of slope,

        gamma = [(x_start - x_{stop-1})^2 + ((x_{start+L} - x_start) - (x_{stop-1} - x_{stop-1-L}))^2]
                / sum_{start <= i < stop} (x_i - mean)^2,

    minimised over ``start`` in the first and ``stop`` in the last
    ``max_trim / 2`` of the samples (at most :data:`END_CANDIDATES` evenly
    spaced candidates per end). That is for ``L = 1``. A finely sampled
    noisy signal changes so little in one sample that its one-sample
    slope, and to a lesser degree its single end values, are noise (a sine
    of 126 samples per period with 10 % noise: the best of the 40 000
    candidate pairs held 30.6 periods, not a whole number, and its
    surrogates rejected the null spuriously). With ``L > 1`` the mismatch
    compares the data around the two cuts instead: the mean over
    ``-L <= k < L`` of ``(x_{start+k} - x_{stop+k})^2`` (over the sub-series
    variance). It is small when the periodic continuation, which puts
    ``x_start`` after ``x_{stop-1}``, continues the sub-series as the data
    themselves do (``x_stop`` is what followed ``x_{stop-1}``), averaged over
    ``2L`` samples against the noise; for a periodic signal, when the
    length is a whole number of periods. (Our variant; the chaos test
    takes ``L`` = the embedding delay.)

    Parameters
    ----------
    x : array_like, shape (n,) or (n, c)
    max_trim : float
        Fraction of the samples that may be left out, in ``[0, 1)``.
    lag : int
        ``L``: samples over which the slopes are taken.

    Returns
    -------
    (start, stop) : tuple of int

    References
    ----------
    .. [1] T. Schreiber, A. Schmitz, Physica D 142, 346 (2000), Sect. 2.3.
    .. [2] H. Kantz, T. Schreiber, "Nonlinear Time Series Analysis" (2004), Sect. 7.1; TISEAN ``endtoend``.
    """
    arr = as_multivariate(x)
    n = arr.shape[0]
    if not 0 <= max_trim < 1:
        raise DataError(f"max_trim must be in [0, 1), got {max_trim!r}")
    lag = check_int(lag, "lag")
    m = int(max_trim * n / 2)
    if m < 1 or n < MIN_LENGTH or (lag > 1 and m < lag) or n - 2 * m < 2 * lag + 2:
        return 0, n
    z, _ = standardised(arr)  # units cancel in gamma; this avoids overflow
    first = 0 if lag == 1 else lag  # with L > 1, the L samples before the start and after the stop are compared
    starts = np.unique(np.linspace(first, m, min(m - first + 1, END_CANDIDATES)).round().astype(int))
    stops = n - starts  # the same offsets from the end
    # exact sums of squares about the sub-series mean, from prefix sums
    c1 = np.concatenate([np.zeros((1, z.shape[1])), np.cumsum(z, axis=0)])
    c2 = np.concatenate([np.zeros((1, z.shape[1])), np.cumsum(z * z, axis=0)])
    a, b = starts[:, None], stops[None, :]
    length = (b - a)[..., None]
    s1 = c1[b] - c1[a]
    ss = (c2[b] - c2[a]) - s1 * s1 / length
    if lag == 1:  # Schreiber & Schmitz: the first and last values and one-sample slopes
        jump = (z[starts][:, None, :] - z[stops - 1][None, :, :]) ** 2
        slope_first, slope_last = z[starts + 1] - z[starts], z[stops - 1] - z[stops - 2]
        mismatch = jump + (slope_first[:, None, :] - slope_last[None, :, :]) ** 2
        gamma = (mismatch / (ss / length)).sum(axis=-1)
    else:  # the data around the cut at the start against the data around the cut at the stop
        k = np.arange(-lag, lag)
        wa = z[starts[:, None] + k].reshape(starts.size, -1)  # (candidates, 2L * c)
        wb = z[stops[:, None] + k].reshape(stops.size, -1)
        d2 = (wa * wa).sum(axis=1)[:, None] + (wb * wb).sum(axis=1)[None, :] - 2.0 * wa @ wb.T
        # summed over the channels (each standardised), over their mean variance in the sub-series
        gamma = np.maximum(d2, 0.0) / (2 * lag) / (ss / length).mean(axis=-1)
    i, j = np.unravel_index(int(np.argmin(gamma)), gamma.shape)
    return int(starts[i]), int(stops[j])


def _rank_order(y: np.ndarray, sorted_values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``y`` with its values replaced by ``sorted_values`` in the rank order of ``y`` (along the last axis)."""
    order = np.argsort(y, axis=-1)
    out = np.empty_like(y)
    np.put_along_axis(out, order, np.broadcast_to(sorted_values, y.shape), axis=-1)
    return out, order


def _unit(z: np.ndarray, size: np.ndarray) -> np.ndarray:
    """``z / |z|`` (phase 0 where ``z = 0``)."""
    return np.where(size > 0, z / np.where(size > 0, size, 1.0), 1.0)


def iaaft(x, n_surrogates: int, rng: np.random.Generator, *, max_iterations: int = MAX_ITERATIONS) -> Surrogates:
    """Iterative amplitude-adjusted Fourier-transform surrogates (one channel or several).

    Starts from the data with random Fourier phases (the same phase added
    to every channel at each frequency, Prichard & Theiler), ordered to
    the data's values; then alternates (a) the data's Fourier amplitudes
    with the current phases (with several channels, the data's phases
    turned by the common angle that best fits the current ones, which
    keeps the cross-spectra: Schreiber & Schmitz 2000, eq. 13) and (b) the
    data's values in the rank order of the result, until the rank order
    stops changing, or the last :data:`STALL_WINDOW` iterations lowered the
    spectral mismatch (the relative distance of the surrogate's Fourier
    amplitudes from the data's) by less than :data:`STALL_RTOL` of itself,
    or ``max_iterations`` is reached. (Near its fixed point the loop keeps
    swapping a few neighbouring ranks for many iterations while the
    spectrum no longer improves; the stall rule saves them.) The last step
    is (b): every surrogate holds exactly the data's values.

    Parameters
    ----------
    x : array_like, shape (n,) or (n, c)
        The series (time along the first axis). Match its ends first
        (:func:`end_matched`).
    n_surrogates : int
    rng : numpy.random.Generator
        The source of the random phases (reproducible with a seeded one).
    max_iterations : int

    Returns
    -------
    Surrogates

    Raises
    ------
    DataError
        For a series shorter than :data:`MIN_LENGTH`, NaN or inf, or a
        constant channel.

    References
    ----------
    .. [1] T. Schreiber, A. Schmitz, Phys. Rev. Lett. 77, 635 (1996).
    .. [2] D. Prichard, J. Theiler, Phys. Rev. Lett. 73, 951 (1994).
    .. [3] T. Schreiber, A. Schmitz, Physica D 142, 346 (2000).
    """
    raw = np.asarray(x)
    arr = as_multivariate(x)
    n, c = arr.shape
    if n < MIN_LENGTH:
        raise DataError(f"surrogates need at least {MIN_LENGTH} samples, got {n}")
    S = check_int(n_surrogates, "n_surrogates")
    max_iterations = check_int(max_iterations, "max_iterations")
    per_block = max(1, BLOCK_VALUES // (n * c))
    if S > per_block:  # blocks of surrogates, drawn one after another from rng: the same as one call
        parts = [iaaft(x, min(per_block, S - i), rng, max_iterations=max_iterations) for i in range(0, S, per_block)]
        return Surrogates(values=np.concatenate([q.values for q in parts]), method=parts[0].method,
                          iterations=np.concatenate([q.iterations for q in parts]),
                          converged=np.concatenate([q.converged for q in parts]),
                          spectrum_mismatch=np.concatenate([q.spectrum_mismatch for q in parts]))
    data = standardised(arr)[0].T  # (c, n), time last; in any units the FFT stays finite
    sorted_values = np.sort(data, axis=-1)[None]  # (1, c, n)
    spec = fft.rfft(data, axis=-1)  # (c, f)
    amp = np.abs(spec)
    unit = _unit(spec, amp)  # the data's phases
    nf = spec.shape[-1]
    phases = rng.uniform(0.0, 2.0 * np.pi, size=(S, 1, nf))
    phases[..., 0] = 0.0  # the mean
    if n % 2 == 0:
        phases[..., -1] = 0.0  # the Nyquist term stays real
    y = fft.irfft(spec[None] * np.exp(1j * phases), n=n, axis=-1)  # (S, c, n)
    s, order = _rank_order(y, sorted_values)
    iterations = np.zeros(S, dtype=int)
    converged = np.zeros(S, dtype=bool)
    norm = np.linalg.norm(amp)
    past = np.full((S, STALL_WINDOW), np.inf)  # the mismatch of the last STALL_WINDOW iterations
    active = np.arange(S)
    for it in range(1, max_iterations + 1):
        cur = fft.rfft(s[active], axis=-1)
        size = np.abs(cur)
        now = np.linalg.norm(size - amp, axis=(1, 2)) / norm  # of the current (rank-ordered) surrogates
        slot = it % STALL_WINDOW
        stalled = now > (1.0 - STALL_RTOL) * past[active, slot]
        past[active, slot] = now
        converged[active[stalled]] = True
        keep = ~stalled
        active, cur, size = active[keep], cur[keep], size[keep]
        if active.size == 0:
            break
        phase = _unit(cur, size)
        if c == 1:
            new = amp * phase
        else:
            # the common rotation alpha(f) of the data's phases that best fits the current phases
            rot = np.sum(phase * np.conj(unit), axis=1, keepdims=True)
            new = amp * unit * _unit(rot, np.abs(rot))
        y = fft.irfft(new, n=n, axis=-1)
        s_new, order_new = _rank_order(y, sorted_values)
        same = np.all(order_new == order[active], axis=(1, 2))
        s[active] = s_new
        order[active] = order_new
        iterations[active] = it
        converged[active[same]] = True
        active = active[~same]
        if active.size == 0:
            break
    mismatch = np.linalg.norm(np.abs(fft.rfft(s, axis=-1)) - amp, axis=(1, 2)) / norm
    # the data's own values in the final rank order (standardising is monotone: the same ranks)
    np.put_along_axis(s, order, np.broadcast_to(np.sort(arr.T, axis=-1)[None], s.shape), axis=-1)
    values = s[:, 0, :] if raw.ndim == 1 else np.swapaxes(s, 1, 2)
    return Surrogates(values=values, method="IAAFT" if c == 1 else "multivariate IAAFT", iterations=iterations,
                      converged=converged, spectrum_mismatch=mismatch)
