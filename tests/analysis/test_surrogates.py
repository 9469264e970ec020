"""IAAFT surrogates (one channel and several) and end matching.

What a surrogate must keep: the data's values exactly (the sorted values
are equal) and its Fourier amplitudes to a tolerance (the amplitude
adjustment is exact, the spectrum is approached by iteration: Schreiber &
Schmitz, PRL 77, 635 (1996)); with several channels also the
cross-spectra (Prichard & Theiler, PRL 73, 951 (1994)). The tolerances
below are a few times what the iteration reaches (measured: 0.2 % of the
amplitude spectrum for one channel, 2-3 % for the cross-spectra of two).
A heavy-tailed distribution keeps IAAFT from matching the spectrum well
(exp(0.5 AR(1)): 3-11 % even at the fixed point); the mismatch is then
reported, and the chaos test warns (tests/analysis/test_chaos_test.py).
"""

import numpy as np
import pytest

from analysis.surrogates import end_matched, iaaft
from analysis.validation import DataError


def ar1(n, phi, rng):
    e = rng.standard_normal(n + 200)
    x = np.empty_like(e)
    x[0] = e[0]
    for i in range(1, e.size):
        x[i] = phi * x[i - 1] + e[i]
    return x[200:]


def amplitude_error(a, b):
    """Relative distance of the Fourier amplitudes about the mean (the mean itself is kept exactly)."""
    fa, fb = (np.abs(np.fft.rfft(v - v.mean(axis=0), axis=0)) for v in (a, b))
    return np.linalg.norm(fa - fb) / np.linalg.norm(fa)


def test_one_channel_keeps_the_values_exactly_and_the_spectrum_closely(rng):
    x = np.exp(0.25 * ar1(4096, 0.9, rng))  # skewed: the amplitude adjustment matters
    s = iaaft(x, 8, np.random.default_rng(1))
    assert s.values.shape == (8, 4096) and s.method == "IAAFT"
    np.testing.assert_array_equal(np.sort(s.values, axis=1), np.broadcast_to(np.sort(x), (8, 4096)))
    errors = [amplitude_error(x, v) for v in s.values]
    assert max(errors) < 0.01
    np.testing.assert_allclose(errors, s.spectrum_mismatch, rtol=1e-9)
    assert s.converged.all()
    # a surrogate is not a copy: its correlation with the data is that of an independent realisation
    assert max(abs(np.corrcoef(x, v)[0, 1]) for v in s.values) < 0.5


def test_several_channels_keep_values_and_cross_spectra(rng):
    a = ar1(4096, 0.9, rng)
    b = 0.6 * a + 0.4 * ar1(4096, 0.5, rng) ** 3  # correlated, one channel non-Gaussian
    x = np.column_stack([a, b])
    s = iaaft(x, 4, np.random.default_rng(2))
    assert s.values.shape == (4, 4096, 2) and s.method == "multivariate IAAFT"
    for v in s.values:
        for c in range(2):
            np.testing.assert_array_equal(np.sort(v[:, c]), np.sort(x[:, c]))
        assert amplitude_error(x, v) < 0.05
        F, G = np.fft.rfft(x, axis=0), np.fft.rfft(v, axis=0)
        cross, cross_s = F[:, 0] * np.conj(F[:, 1]), G[:, 0] * np.conj(G[:, 1])
        assert np.linalg.norm(cross - cross_s) / np.linalg.norm(cross) < 0.1
        # the lag-0 cross-correlation, one number of the cross-spectrum, is kept
        assert np.corrcoef(v[:, 0], v[:, 1])[0, 1] == pytest.approx(np.corrcoef(a, b)[0, 1], abs=0.05)


def test_reproducible_with_a_seed_and_blind_to_units(rng):
    x = ar1(1024, 0.8, rng)
    first = iaaft(x, 3, np.random.default_rng(7)).values
    np.testing.assert_array_equal(first, iaaft(x, 3, np.random.default_rng(7)).values)
    assert not np.array_equal(first, iaaft(x, 3, np.random.default_rng(8)).values)
    for scale in (1e300, 1e-300):
        scaled = iaaft(x * scale, 3, np.random.default_rng(7)).values
        assert np.all(np.isfinite(scaled))
        np.testing.assert_array_equal(np.argsort(scaled, axis=1), np.argsort(first, axis=1))


def test_blocks_of_surrogates_are_the_same_as_one_call(rng, monkeypatch):
    import analysis.surrogates as surrogates

    x = ar1(512, 0.5, rng)
    whole = iaaft(x, 5, np.random.default_rng(3))
    monkeypatch.setattr(surrogates, "BLOCK_VALUES", 2 * 512)  # two surrogates per block
    blocks = iaaft(x, 5, np.random.default_rng(3))
    np.testing.assert_array_equal(whole.values, blocks.values)


def test_end_matching_picks_whole_periods(rng):
    # 20.37 periods of 97.3 samples: the whole series jumps at its ends, the matched one does not
    n, period = 1982, 97.3
    t = np.arange(n)
    x = np.sin(2 * np.pi * t / period) + 0.01 * rng.standard_normal(n)
    start, stop = end_matched(x)
    assert 0 <= start and stop <= n and n - (stop - start) <= 0.1 * n
    cycles = (stop - start) / period
    assert abs(cycles - round(cycles)) < 0.05
    assert abs(x[start] - x[stop - 1]) < abs(x[0] - x[-1])
    assert end_matched(x, max_trim=0.0) == (0, n)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_end_matching_of_a_noisy_finely_sampled_sine(seed):
    # 126 samples per period, 10 % noise: one-sample slopes are noise; comparing the data around the cuts
    # over one delay (24 samples) finds whole periods (the one-sample rule gave 30.6 periods for seed 1)
    t = 0.05 * np.arange(4000)
    x = np.sin(t) + 0.1 * np.random.default_rng(seed).standard_normal(t.size)
    start, stop = end_matched(x, lag=24)
    cycles = (stop - start) * 0.05 / (2 * np.pi)
    assert abs(cycles - round(cycles)) < 0.05 and 4000 - (stop - start) <= 400


def test_bad_input():
    with pytest.raises(DataError, match="at least 16 samples"):
        iaaft(np.arange(10.0), 3, np.random.default_rng(0))
    with pytest.raises(DataError, match="n_surrogates"):
        iaaft(np.arange(100.0), 0, np.random.default_rng(0))
    with pytest.raises(DataError, match="constant"):
        iaaft(np.ones(100), 3, np.random.default_rng(0))
    with pytest.raises(DataError, match="max_trim"):
        end_matched(np.arange(100.0), max_trim=1.5)
