"""Statistics of correlated samples: blocking, tau_int, halves and the change-point test on series of known answer.

The AR(1) process ``x_{i+1} = phi x_i + e_i`` (unit normal innovations, started in its stationary law) has
``tau_int = (1 + phi) / (1 - phi)`` (convention ``1 + 2 sum rho_t``, ``rho_t = phi^t``) and the exact variance of
the mean of ``n`` samples ``sigma^2 / n [1 + 2 sum_{t<n} (1 - t/n) phi^t]`` with ``sigma^2 = 1 / (1 - phi^2)``
(e.g. M. B. Priestley, *Spectral Analysis and Time Series*, Academic Press 1981, Sect. 5.3).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from analysis.correlated import (AutocorrelationTime, Blocking, autocorrelation, blocking, change_point, change_points,
                                 chi2_quantile, decorrelation_time, halves, integrated_autocorrelation_time,
                                 kolmogorov_sf, normal_quantile)


def ar1(phi: float, n: int, rng, columns: int | None = None) -> np.ndarray:
    shape = (n,) if columns is None else (n, columns)
    e = rng.standard_normal(shape)
    e[0] /= math.sqrt(1.0 - phi * phi)
    return lfilter([1.0], [1.0, -phi], e, axis=0)


def exact_stderr(phi: float, n: int) -> float:
    t = np.arange(1, n)
    return math.sqrt((1.0 + 2.0 * np.sum((1.0 - t / n) * phi ** t)) / (n * (1.0 - phi * phi)))


@pytest.mark.parametrize("phi", [0.0, 0.5, 0.9])
def test_sokal_window_recovers_the_tau_int_of_ar1(rng, phi):
    x = ar1(phi, 2 ** 17, rng)
    act = integrated_autocorrelation_time(x)
    tau = (1 + phi) / (1 - phi)
    assert isinstance(act, AutocorrelationTime) and act.converged
    # within 3 of its Madras-Sokal errors (1.4 % for phi = 0, 5 % for 0.9); the window's bias exp(-5) is far below
    assert abs(act.tau - tau) < 3 * act.stderr, (act.tau, tau, act.stderr)
    assert act.stderr < 0.06 * tau


@pytest.mark.parametrize("phi", [0.0, 0.5, 0.9])
def test_blocking_plateau_is_the_true_error_of_the_mean_of_ar1(rng, phi):
    n = 2 ** 17
    x = ar1(phi, n, rng)
    b = blocking(x)
    assert isinstance(b, Blocking) and b.reached and b.bound is None
    assert b.n_blocks[b.plateau_level] >= 32
    true = exact_stderr(phi, n)
    assert abs(b.stderr - true) < 3 * b.stderr_error, (b.stderr, true, b.stderr_error)
    # the same number read as tau_int = n stderr^2 / var (the convention 1 + 2 sum rho)
    tau = (1 + phi) / (1 - phi)
    assert n * b.stderr ** 2 / x.var() == pytest.approx(tau, rel=6 * b.stderr_error / b.stderr)


def test_blocking_works_per_column_and_levels_grow_for_positive_correlation(rng):
    x = np.column_stack([ar1(0.0, 2 ** 14, rng), ar1(0.8, 2 ** 14, rng)])
    b = blocking(x)
    assert b.level_stderr.shape == (b.n_blocks.size, 2) and len(b.plateau_level) == 2
    assert np.all(b.reached) and b.plateau_level[0] <= b.plateau_level[1]
    # correlated samples: the naive level-0 error is too small by about sqrt(tau) = 3
    assert b.stderr[1] / b.level_stderr[0, 1] == pytest.approx(3.0, rel=0.2)
    assert b.stderr[0] / b.level_stderr[0, 0] == pytest.approx(1.0, rel=0.15)


def test_blocking_without_plateau_says_which_way_the_error_lies(rng):
    # n / tau_int = 2.6: too short for its correlations; the estimates still grow: a lower bound
    lower = [blocking(ar1(0.99, 512, rng)) for _ in range(20)]
    assert sum(not b.reached and b.bound == "lower" for b in lower) >= 15
    for b in lower:
        if not b.reached:
            assert b.stderr < exact_stderr(0.99, 512)
    # differences of white noise (a coboundary: the mean telescopes, its error falls like 1/n): never "lower"
    for _ in range(10):
        b = blocking(np.diff(rng.standard_normal(4097)))
        assert b.bound in (None, "upper")
        assert b.stderr >= math.sqrt(2.0) / 4096  # the true error of (g_n - g_0) / n, bounded from above


def test_decorrelation_time_sees_oscillating_correlations_that_tau_int_cancels(rng):
    # a noisy oscillation: rho_t ~ cos(2 pi t / 8) phi^t, whose positive and negative lobes cancel in tau_int
    n, phi = 2 ** 15, 0.97
    e = rng.standard_normal(n)
    c = 2 * phi * math.cos(2 * math.pi / 8)
    x = lfilter([1.0], [1.0, -c, phi * phi], e)
    tau_abs, converged = decorrelation_time(x)
    act = integrated_autocorrelation_time(x)
    assert converged and tau_abs > 10 * act.tau
    white, ok = decorrelation_time(rng.standard_normal(n))
    # white noise: 1, plus the noise of |rho_t| that does not cancel, about 2 M sqrt(2 / (pi n)) = 0.05 for M = 6
    assert ok and 1.0 <= white < 1.1
    periodic, ok = decorrelation_time(np.sin(2 * math.pi * np.arange(4000) / 50.0))
    assert not ok  # a periodic signal never decorrelates


def test_autocorrelation_matches_the_direct_sum_and_handles_constants(rng):
    x = rng.standard_normal(300)
    rho = autocorrelation(x)
    d = x - x.mean()
    direct = np.array([np.sum(d[: 300 - t] * d[t:]) for t in range(5)]) / np.sum(d * d)
    np.testing.assert_allclose(rho[:5], direct, rtol=1e-12, atol=1e-15)
    const = autocorrelation(np.full((50, 2), 3.7))
    assert np.all(const[0] == 1.0) and np.all(const[1:] == 0.0)
    b = blocking(np.full(64, -2.5))
    assert b.reached and b.stderr == 0.0
    assert integrated_autocorrelation_time(np.full(64, 1.0)).tau == 1.0
    assert halves(np.full(64, 1.0)) == 0.0 and not change_point(np.full(64, 1.0)).detected


def test_halves_are_standard_normal_for_a_stationary_series_and_large_after_a_shift(rng):
    x = ar1(0.5, 4000, rng, columns=200)
    z = halves(x)
    assert z.shape == (200,)
    assert abs(z.mean()) < 0.25 and 0.8 < z.std() < 1.2
    y = ar1(0.5, 4000, rng)
    y[2000:] += 8 * exact_stderr(0.5, 4000)  # 8 standard errors of the whole mean: 4 of the halves' difference
    assert halves(y) > 3


def test_change_point_finds_an_injected_change_of_regime_near_its_place(rng):
    n, phi = 4000, 0.5
    x = ar1(phi, n, rng, columns=50)
    shift = 12 * exact_stderr(phi, n)  # the mean of the second half moves by 12 standard errors of the mean
    x[n // 2:] += shift
    cp = change_point(x)
    assert np.mean(cp.detected) >= 0.95
    assert np.median(np.abs(cp.index - n // 2)) < 0.05 * n
    # a large change is found too (its long-run variance is taken about the two segment means)
    big = ar1(phi, n, rng)
    big[1000:] += 50.0
    cp = change_point(big)
    assert cp.detected and abs(cp.index - 1000) <= 2 and cp.p_value < 1e-6


def test_change_point_false_alarm_rate_is_its_level(rng):
    x = ar1(0.5, 2000, rng, columns=50)
    cp = change_point(x, level=0.05)
    # binomial(50, 0.05): at most 8 false alarms with probability 99.6 %
    assert np.sum(cp.detected) <= 8
    assert np.all((cp.p_value > 0) & (cp.p_value <= 1))


def test_binary_segmentation_finds_two_changes(rng):
    x = ar1(0.3, 6000, rng)
    x[2000:4000] += 1.0
    found = change_points(x, level=0.01)
    assert len(found) == 2
    assert abs(found[0] - 2000) < 100 and abs(found[1] - 4000) < 100
    assert change_points(ar1(0.3, 6000, rng), level=0.01) == []


def test_quantiles_of_the_reference_distributions():
    # Kolmogorov: P(sup|B| > 1.358) = 0.05, > 1.628 = 0.01 (Smirnov's table); chi2(1) 0.99 = 6.635, chi2(10) = 23.21
    assert kolmogorov_sf(1.358) == pytest.approx(0.05, abs=5e-4)
    assert kolmogorov_sf(1.628) == pytest.approx(0.01, abs=2e-4)
    assert kolmogorov_sf(0.1) == 1.0 and kolmogorov_sf(math.inf) == 0.0
    assert normal_quantile(0.975) == pytest.approx(1.959964, abs=1e-6)
    assert chi2_quantile(0.99, 1) == pytest.approx(6.635, rel=0.01)
    assert chi2_quantile(0.99, 10) == pytest.approx(23.209, rel=0.002)


def test_bad_input_is_a_value_error():
    with pytest.raises(ValueError):
        blocking([1.0, 2.0])
    with pytest.raises(ValueError):
        halves(np.zeros(4))
    with pytest.raises(ValueError):
        autocorrelation(np.zeros((2, 2, 2)))
    with pytest.raises(ValueError):
        change_points(np.zeros((10, 2)))
