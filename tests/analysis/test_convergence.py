"""Convergence diagnostics of local exponents (analysis.convergence) on synthetic records of known answer."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from analysis.convergence import (MIN_INDEPENDENT, QR_SPREAD_LIMIT, SUM_CHECK_RELATIVE, diagnose, qr_interval_check,
                                  sum_check_ok)
from analysis.correlated import batch_means


def ar1(phi, n, rng, columns=1):
    e = rng.standard_normal((n, columns))
    e[0] /= math.sqrt(1 - phi * phi)
    return lfilter([1.0], [1.0, -phi], e, axis=0)


def test_a_stationary_record_is_trustworthy_with_the_larger_error(rng):
    local = np.array([0.9, 0.0, -14.5]) + ar1(0.6, 2 ** 14, rng, 3) * np.array([4.0, 2.0, 3.0])
    c = diagnose(local, 0.1)
    assert c.trustworthy and c.reasons == []
    batch, _ = batch_means(local, 20)
    np.testing.assert_array_equal(c.stderr, np.maximum(batch, [e.blocking_stderr for e in c.exponents]))
    for e in c.exponents:
        assert e.plateau_reached and e.change_points == [] and abs(e.halves_z) < 4
        assert e.tau_int == pytest.approx(4.0, rel=0.3)  # (1 + 0.6) / (1 - 0.6)
        assert e.tau_int_time == pytest.approx(0.1 * e.tau_int)
        assert e.n_independent > MIN_INDEPENDENT
    d = c.to_dict()
    assert d["trustworthy"] and len(d["exponents"]) == 3


def test_a_change_of_regime_is_flagged_with_its_time(rng):
    # 4000 intervals of 0.1: lambda1 ~ 0 (nearly regular) for 150 time units, then 0.1 (chaotic)
    local = ar1(0.5, 4000, rng, 2) * np.array([0.5, 0.5])
    local[1500:, 0] += 0.1
    c = diagnose(local, 0.1)
    assert not c.trustworthy
    first = c.exponents[0]
    assert len(first.change_points) >= 1 and abs(first.change_points[0] - 150.0) < 10.0
    assert c.exponents[1].change_points == []
    assert any("change of regime" in r and f"{first.change_points[0]:.4g}" in r for r in c.reasons)


def test_a_short_record_has_too_few_independent_samples(rng):
    local = ar1(0.9, 1000, rng, 1)  # tau_int = 19: about 50 independent samples
    c = diagnose(local, 0.5, time_keyword="t_lyapunov")
    assert not c.trustworthy
    assert c.exponents[0].n_independent < MIN_INDEPENDENT
    reason = next(r for r in c.reasons if "too few independent samples" in r)
    assert "t_lyapunov=" in reason  # the caller's name of its averaging time


def test_a_periodic_record_never_decorrelates(rng):
    t = np.arange(4000) * 0.05
    local = 0.3 * np.sin(2 * math.pi * t / 3.7)[:, None]  # a limit cycle's local exponent: periodic, mean 0
    c = diagnose(local, 0.05)
    assert not c.exponents[0].decorrelated and not c.trustworthy
    assert any("stay correlated over the whole run" in r for r in c.reasons)


def test_falling_blocking_estimates_leave_the_batch_means(rng):
    # fluctuations that cancel (a coboundary, like the stretching and folding within one turn of a flow) on a
    # small independent part: the short blocks overestimate the error, which the batch means' longer ones do less
    g = 3.0 * rng.standard_normal(2 ** 14 + 1)
    local = (np.diff(g) + 0.05 * rng.standard_normal(2 ** 14))[:, None]
    c = diagnose(local, 0.1)
    e = c.exponents[0]
    if e.blocking_bound == "upper":
        assert e.error_method == "batch means" and e.stderr == e.batch_stderr
    assert e.stderr >= 0.05 / math.sqrt(2 ** 14)  # never below the error of the independent part


def test_qr_interval_check():
    ok = qr_interval_check([0.9, 0.0, -14.6], 0.1, 0.01)
    assert ok["ok"] and ok["suggested_qr_time"] is None
    assert ok["spread_per_interval"] == pytest.approx(1.55) and ok["limit"] == pytest.approx(math.log(1e8))
    bad = qr_interval_check([0.05, -60.0], 1.0, 0.25)
    assert not bad["ok"] and bad["spread_per_interval"] > QR_SPREAD_LIMIT
    # half the limit, in whole steps of 0.25: 0.5 * 18.42 / 60.05 = 0.153 -> one step
    assert bad["suggested_qr_time"] == pytest.approx(0.25)
    assert qr_interval_check([0.05, -60.0], 1.0, 0.01)["suggested_qr_time"] == pytest.approx(0.15)
    # without local exponents the per-interval figures are absent, not invented
    assert ok["spread_per_interval_p95"] is None and ok["share_beyond_limit"] is None


def test_qr_interval_check_judges_the_bursts_of_single_intervals():
    """Bursts in 10 % of the intervals: the mean exponents' spread passes, the 95th percentile of the single
    intervals' spread does not (the case of the full kymchaos spectrum at tau 0.018, docs/extensive-chaos.md)."""
    tau = 0.1
    local = np.tile([0.9, 0.0, -14.6], (1000, 1))
    local[::10, 2] = -214.6  # one interval in ten: the bottom exponent bursts
    lam = local.mean(axis=0)
    mean_only = qr_interval_check(lam, tau, 0.01)
    assert mean_only["ok"] and mean_only["spread_per_interval"] == pytest.approx(3.55)  # (0.9 + 34.6) 0.1
    check = qr_interval_check(lam, tau, 0.01, local_exponents=local)
    assert check["spread_per_interval"] == pytest.approx(3.55)  # the mean figure is kept
    assert check["spread_per_interval_p95"] == pytest.approx(21.55) and check["share_beyond_limit"] == 0.1
    assert not check["ok"]
    # half the limit for the bursts, in whole steps of 0.01: 0.5 * 18.42 * 0.1 / 21.55 = 0.0427 -> 0.04
    assert check["suggested_qr_time"] == pytest.approx(0.04)
    # bursts in fewer than 5 % of the intervals leave the 95th percentile at the calm intervals' spread
    rare = np.tile([0.9, 0.0, -14.6], (1000, 1))
    rare[::50, 2] = -214.6
    passed = qr_interval_check(rare.mean(axis=0), tau, 0.01, local_exponents=rare)
    assert passed["ok"] and passed["spread_per_interval_p95"] == pytest.approx(1.55)
    assert passed["share_beyond_limit"] == pytest.approx(0.02)


def test_qr_interval_check_skips_non_finite_intervals_and_checks_the_shape():
    local = np.array([[1.0, -1.0], [np.nan, 0.0], [1.0, -1.0]])
    check = qr_interval_check([1.0, -1.0], 1.0, local_exponents=local)
    assert check["spread_per_interval_p95"] == pytest.approx(2.0) and check["share_beyond_limit"] == 0.0
    with pytest.raises(ValueError, match="local_exponents"):
        qr_interval_check([1.0, -1.0, 0.0], 1.0, local_exponents=local)


def test_sum_check_threshold():
    assert sum_check_ok(-13.6665, -13.66667)  # rk4 lorenz63 at dt 0.01
    assert not sum_check_ok(-10.86, -13.67)  # rk4 lorenz63 at dt 0.1: off by 2.8
    assert sum_check_ok(-13.67 * (1 - 0.5 * SUM_CHECK_RELATIVE), -13.67)
    assert sum_check_ok(1e-10, 0.0) and not sum_check_ok(1e-3, 0.0)


def test_bad_records_are_value_errors():
    with pytest.raises(ValueError):
        diagnose(np.zeros((3, 2)), 0.1)
    with pytest.raises(ValueError):
        diagnose(np.zeros((10, 2)), 0.0)
    with pytest.raises(ValueError):
        diagnose(np.full((10, 1), np.nan), 0.1)
