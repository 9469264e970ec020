"""The chaos test of a time-series estimate: the verdict on series whose nature is known.

Every series is made here (seeded), except Lorenz x, the first 5000 samples
of data_samples/lorenz63_xyz.csv (dt = 0.01, integrated with stchaos's own
Lorenz-63 by data_samples/make_samples.py). True largest exponents: ln 2
for the logistic map at r = 4 (exact); 0.41922 per iteration for Hénon
(a = 1.4, b = 0.3) and 0.9056 per time unit for Lorenz-63 (sigma = 10,
rho = 28, beta = 8/3): J. C. Sprott, "Chaos and Time-Series Analysis",
Oxford (2003), table of exponents; docs/references.md.

"Covers" means ``|exponent - truth| <= 2 uncertainty``: the stated
interval (about 95 %). The coverage over many seeds is measured by
benchmarks/bench_coverage.py, not here.
"""

from pathlib import Path

import numpy as np
import pytest

from analysis.chaos_test import (VERDICTS, chaos_test, decide, estimate_with_test, fallback_embedding,
                                 prediction_error, theiler_window)
from analysis.kantz import kantz
from analysis.local_linear_spectrum import lyapunov_spectrum_from_data
from analysis.rosenstein import rosenstein
from analysis.surrogates import iaaft
from analysis.validation import DataError

from known_series import ar1, henon, logistic, noise, noisy_sine, quasi_periodic

SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"
LN2 = float(np.log(2.0))
HENON_L1 = 0.41922  # Sprott (2003)
LORENZ_L1 = 0.9056  # Sprott (2003)
NOT_CHAOTIC = ("not distinguishable from linear noise", "nonlinear, chaos not shown", "undecided")


@pytest.fixture(scope="module")
def lorenz_xyz():
    return np.loadtxt(SAMPLES / "lorenz63_xyz.csv", delimiter=",", skiprows=1, max_rows=5000)[:, 1:]


def _exponent(tested):
    r = tested.result
    if tested.method == "spectrum":
        return float(r.exponents[0]), float(r.stderr[0])
    return r.exponent, r.uncertainty


# --- the default estimate (Rosenstein) and its verdict -------------------------------------------------------


@pytest.mark.parametrize("name,series", [
    ("iid noise", noise),
    ("AR(1), phi = 0.95", ar1),
])
def test_linear_noise_is_not_distinguishable(name, series):
    t = estimate_with_test(series(), seed=0)
    assert t.verdict == "not distinguishable from linear noise", t.chaos_test.reason
    assert t.chaos_test.p_value > 0.05 and t.chaos_test.surrogate_method == "IAAFT"


@pytest.mark.parametrize("name,series,dt", [
    ("sine with 10 % noise", noisy_sine, 0.05),
    ("quasi-periodic, two incommensurate frequencies", quasi_periodic, 0.05),
])
def test_regular_signals_are_not_called_chaotic(name, series, dt):
    t = estimate_with_test(series(), dt=dt, seed=0)
    assert t.verdict in NOT_CHAOTIC, t.chaos_test.reason
    if t.result is not None:  # an exponent, if any, is not positive beyond its uncertainty
        lam, u = _exponent(t)
        assert lam - 2 * u <= 0


@pytest.mark.parametrize("name,series,dt,truth", [
    ("logistic r = 4", logistic, None, LN2),
    ("Henon x", henon, None, HENON_L1),
])
def test_maps_are_chaotic_and_covered(name, series, dt, truth):
    t = estimate_with_test(series(), dt=dt, seed=0)
    assert t.verdict == "chaotic", t.chaos_test.reason
    lam, u = _exponent(t)
    assert abs(lam - truth) <= 2 * u, (lam, u)
    assert t.result.uncertainty_systematic > 0 and t.chaos_test.p_value == pytest.approx(1 / 40)


def test_lorenz_x_is_chaotic_and_covered(lorenz_xyz):
    t = estimate_with_test(lorenz_xyz[:, 0], dt=0.01, seed=0)
    assert t.verdict == "chaotic", t.chaos_test.reason
    lam, u = _exponent(t)
    assert abs(lam - LORENZ_L1) <= 2 * u and u < 0.3


@pytest.mark.parametrize("method", ["rosenstein", "kantz"])
def test_logistic_with_small_noise(method):
    t = estimate_with_test(logistic(noise_level=1e-3), method, seed=0)
    assert t.verdict == "chaotic", t.chaos_test.reason
    lam, u = _exponent(t)
    assert abs(lam - LN2) <= 2 * u, (lam, u)
    if method == "rosenstein":  # covered because the spread over the neighbours' distance states the noise bias
        alternatives = t.result.systematic["neighbour_distance"]["alternatives"]
        assert all(a["exponent"] > lam for a in alternatives) and abs(lam - LN2) > 2 * t.result.uncertainty_statistical
        assert any("noise floor" in w for w in t.result.warnings)


def test_local_linear_spectrum_of_lorenz_x_with_its_automatic_delay(lorenz_xyz):
    # the case: 5000 samples at dt = 0.01; the autocorrelation's 1/e delay gave 2.8 +- 0.3
    t = estimate_with_test(lorenz_xyz[:, 0], "spectrum", dt=0.01, seed=0)
    p = t.result.parameters
    assert p["delay_choice"].startswith("automatic: mutual_information (the earlier") and p["step"] == p["delay"]
    lam, u = _exponent(t)
    assert abs(lam - LORENZ_L1) <= 2 * u and u < 0.3
    assert t.verdict == "chaotic"


def test_several_observables_get_multivariate_surrogates(lorenz_xyz):
    t = estimate_with_test(lorenz_xyz[:3000], "spectrum", dt=0.01, seed=0)
    assert t.chaos_test.surrogate_method == "multivariate IAAFT" and t.verdict == "chaotic"
    rng = np.random.default_rng(4)
    mixed = rng.standard_normal((3000, 3)) @ np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 0.3], [0.0, 0.0, 1.0]])
    t = chaos_test(mixed, 0.1, 0.01, dim=1, delay=1, seed=0)
    assert t.verdict == "not distinguishable from linear noise"


# --- the rules ----------------------------------------------------------------------------------------------


def test_verdict_rules():
    assert decide(0.025, 0.05, 0.5, 0.1)[0] == "chaotic"
    assert decide(0.025, 0.05, 0.15, 0.1)[0] == "nonlinear, chaos not shown"  # 0.15 - 2 x 0.1 < 0
    assert decide(0.025, 0.05, None, None, estimate_error="no linear region")[0] == "undecided"
    assert decide(0.2, 0.05, 5.0, 0.1)[0] == "not distinguishable from linear noise"  # whatever the exponent
    assert decide(None, 0.05, 5.0, 0.1)[0] == "undecided"
    assert {decide(p, 0.05, lam, 0.1)[0] for p in (0.01, 0.5) for lam in (-1, 1)} <= set(VERDICTS)


def test_p_value_is_rank_based_and_reproducible():
    x = logistic(2000)
    few = chaos_test(x, LN2, 0.01, dim=1, delay=1, n_surrogates=9, seed=3)
    # the data beat all 9 surrogates, yet p = 1/10 > 0.05: 9 surrogates cannot reject at 5 %
    assert few.p_value == pytest.approx(0.1) and few.verdict == "not distinguishable from linear noise"
    again = chaos_test(x, LN2, 0.01, dim=1, delay=1, n_surrogates=9, seed=3)
    np.testing.assert_array_equal(few.surrogate_statistics, again.surrogate_statistics)
    other = chaos_test(x, LN2, 0.01, dim=1, delay=1, n_surrogates=9, seed=4)
    assert not np.array_equal(few.surrogate_statistics, other.surrogate_statistics)
    d = few.to_dict()
    assert d["surrogate_statistics"] == sorted(d["surrogate_statistics"]) and len(d["surrogate_statistics"]) == 9


def test_each_surrogate_gets_the_procedure_the_data_get():
    # Theiler et al. (1992): every data-adaptive choice (delay, dimension, Theiler window) is made again on each
    # surrogate; the data's own choice, reused, selects for the data's predictability (docs/estimators.md)
    x = logistic(1500)
    t = chaos_test(x, None, None, n_surrogates=5, seed=2)
    a, b = t.surrogates["end_matched"]
    assert t.statistic["dim"] == 1  # the surrogates, noise-like, get FALLBACK_DIM: a choice that differs

    def by_hand(y):
        dim, delay, _ = fallback_embedding(y)
        return prediction_error(y, dim, delay, delay, theiler=theiler_window(y))

    assert t.statistic["value"] == by_hand(x[a:b])
    surrogates = iaaft(x[a:b], 5, np.random.default_rng(2)).values
    np.testing.assert_array_equal(t.surrogate_statistics, np.sort([by_hand(s) for s in surrogates]))
    assert all(fallback_embedding(s)[0] != t.statistic["dim"] for s in surrogates)  # their own choice differs
    given = chaos_test(x, None, None, dim=t.statistic["dim"], delay=t.statistic["delay"], n_surrogates=5, seed=2)
    assert given.statistic["embedding_choice"] == "given" and given.statistic["value"] == t.statistic["value"]
    # a given embedding is held fixed on the surrogates: their statistics differ from the re-chosen ones
    assert not np.array_equal(given.surrogate_statistics, t.surrogate_statistics)


def test_too_short_is_undecided():
    t = chaos_test(logistic(40), LN2, 0.01, dim=1, delay=1, seed=0)
    assert t.verdict == "undecided" and t.p_value is None and "too short" in t.reason


def test_a_heavy_tailed_series_warns_that_its_surrogates_miss_the_spectrum():
    x = np.exp(ar1(2000, 0.9))  # lognormal: IAAFT cannot match the spectrum well
    t = chaos_test(x, None, None, dim=2, delay=5, n_surrogates=5, seed=0)
    assert t.surrogates["max_spectrum_mismatch"] > 0.05 and any("Fourier amplitudes" in w for w in t.warnings)


def test_prediction_error_of_a_map_and_of_noise():
    assert prediction_error(logistic(2000), 1, 1, 1) < 0.05
    assert prediction_error(noise(2000), 2, 1, 1) > 0.9


def test_periodic_prediction_error_is_the_plain_one_on_the_continued_series():
    # the continuation written out: n + span + horizon samples give the plain predictor the same n vectors and
    # targets; away from the ends the circular Theiler window is the plain one. The error is in units of each
    # series' standard deviation, so compare errors in the data's units.
    x, (dim, delay, w) = ar1(600, 0.9), (3, 4, 10)
    span_h = (dim - 1) * delay + delay
    ext = x[np.arange(x.size + span_h) % x.size]
    refs = np.arange(w + span_h, x.size - w - span_h, 3)
    periodic = prediction_error(x, dim, delay, delay, theiler=w, references=refs, periodic=True) * x.std()
    plain = prediction_error(ext, dim, delay, delay, theiler=w, references=refs) * ext.std()
    assert periodic == pytest.approx(plain, rel=1e-12)


def test_periodic_prediction_error_sees_the_seam():
    t = 0.05 * np.arange(2000)
    whole = np.sin(2 * np.pi * t / 10.0)  # exactly 10 periods: no seam
    cut = np.sin(2 * np.pi * t / 10.0 * 1.025)  # 10.25 periods: a kink where the end meets the start
    seam = np.arange(1940, 2000)  # references whose vectors or targets reach over the seam
    for x, worse in ((whole, False), (cut, True)):
        p = prediction_error(x, 3, 10, 10, theiler=5, references=seam, periodic=True)
        assert (p > 0.05) == worse, p
    # with all references: on the exactly periodic sine both errors are round-off; on the cut one the seam's
    # references cost the periodic error much more than the plain error's
    p, q = (prediction_error(whole, 3, 10, 10, theiler=5, periodic=b) for b in (True, False))
    assert p < 1e-10 and q < 1e-10
    p, q = (prediction_error(cut, 3, 10, 10, theiler=5, periodic=b) for b in (True, False))
    assert p > 10 * q


def test_the_chaos_test_on_the_periodic_continuation():
    x = logistic(1000)
    t = chaos_test(x, LN2, 0.01, n_surrogates=19, seed=0, periodic=True)
    assert t.verdict == "chaotic" and t.p_value == pytest.approx(0.05)
    assert "periodic continuation" in t.statistic["name"]
    assert t.statistic["n_references"] == t.surrogates["end_matched"][1] - t.surrogates["end_matched"][0]


def test_bad_parameters():
    with pytest.raises(DataError, match="n_surrogates"):
        chaos_test(logistic(500), n_surrogates=0)
    with pytest.raises(DataError, match="method"):
        estimate_with_test(logistic(500), "lyapunov")


# --- units do not matter -------------------------------------------------------------------------------------


@pytest.mark.parametrize("scale", [1e300, 1e308, 1e-300])
def test_scaled_series_give_the_same_exponents(scale):
    x = henon(3000)
    y = x * scale
    assert rosenstein(y, systematic=False).exponent == pytest.approx(rosenstein(x, systematic=False).exponent,
                                                                     rel=1e-9)
    given = dict(dim=2, delay=1, theiler=3, systematic=False)
    assert rosenstein(y, **given).exponent == pytest.approx(rosenstein(x, **given).exponent, rel=1e-9)
    ky, kx = kantz(y, **given), kantz(x, **given)
    assert ky.exponent == pytest.approx(kx.exponent, rel=1e-9)
    assert ky.parameters["eps"] == pytest.approx(kx.parameters["eps"] * scale, rel=1e-9)  # in the data's units
    np.testing.assert_allclose(lyapunov_spectrum_from_data(y, dim=2, systematic=False).exponents,
                               lyapunov_spectrum_from_data(x, dim=2, systematic=False).exponents, rtol=1e-9)
