"""Exponents from data: Rosenstein, Kantz, local-linear spectra; accuracy on the project's own series.

Reference values: docs/references.md, Hénon row (Sprott: 0.41922 per iteration)
and Lorenz-63 row (Sprott: 0.9056, 0, -14.5723 per time unit). The series
are data_samples/henon_x.npy (5000 iterations) and
data_samples/lorenz63_xyz.csv (20 000 samples at dt = 0.01), made by
data_samples/make_samples.py with stchaos's own systems.
"""

import warnings
from pathlib import Path

import numpy as np
import pytest

from analysis import kantz as kantz_mod
from analysis import local_linear_spectrum as lls
from analysis import rosenstein as ros_mod
from analysis.kantz import kantz
from analysis.local_linear_spectrum import lyapunov_spectrum_from_data
from analysis.rosenstein import LargestExponentResult, rosenstein
from analysis.line_fits import linear_fit, linear_region
from analysis.spectrum_measures import kaplan_yorke_dimension
from analysis.validation import DataError

SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"
HENON_L1 = 0.41922  # docs/references.md, Hénon row
LORENZ = (0.9056, 0.0, -14.5723)  # docs/references.md, Lorenz-63 row
DT = 0.01


@pytest.fixture(scope="module")
def henon():
    return np.load(SAMPLES / "henon_x.npy")


@pytest.fixture(scope="module")
def lorenz():
    return np.loadtxt(SAMPLES / "lorenz63_xyz.csv", delimiter=",", skiprows=1)[:, 1:]


# --- accuracy on the project's own series (every choice automatic) ---------------------------


@pytest.mark.parametrize("method", [rosenstein, kantz])
def test_henon_largest_exponent(henon, method):
    res = method(henon)
    assert isinstance(res, LargestExponentResult)
    assert abs(res.exponent - HENON_L1) < 0.04
    assert 0 < res.uncertainty < 0.04
    assert (res.embedding.dim, res.embedding.delay) == (2, 1)
    assert res.saturated and res.fit.r2 > 0.99


@pytest.mark.parametrize("method", [rosenstein, kantz])
def test_lorenz_largest_exponent(lorenz, method):
    # Kantz's systematic part (5 more estimates on 20 000 samples, 12 s) is left out here: it is the shared
    # machinery of analysis.divergence_curve, tested through Rosenstein and tests/analysis/test_chaos_test.py
    res = method(lorenz[:, 0], dt=DT) if method is rosenstein else method(lorenz[:, 0], dt=DT, systematic=False)
    assert abs(res.exponent - LORENZ[0]) < 0.1
    assert 0 < res.uncertainty_statistical <= res.uncertainty < 0.1
    p = res.parameters
    for key in ("dim", "delay", "theiler", "horizon", "fit_region"):
        assert key in p and f"{key}_choice" in p
    assert p["dim_choice"].startswith("automatic") and p["fit_region_choice"].startswith("automatic")


def test_lorenz_spectrum_from_three_variables(lorenz):
    # a finely sampled flow: a tangent map over 10 samples (0.1 time units, the QR interval of the
    # project's own Lorenz-63 default) and small neighbourhoods (docs/estimators.md: the trade-off, measured)
    res = lyapunov_spectrum_from_data(lorenz, dt=DT, step=10, neighbours=8)
    lam = res.exponents
    assert abs(lam[0] - LORENZ[0]) < 0.1
    assert abs(lam[1] - LORENZ[1]) < 0.1
    assert lam[2] < -5  # strongly contracting; its value is not claimed
    assert res.n_positive == 1
    assert res.kaplan_yorke_dimension == kaplan_yorke_dimension(lam)
    assert np.all(np.diff(lam) <= 0) and res.stderr.shape == lam.shape


def test_henon_spectrum_from_delays(henon):
    res = lyapunov_spectrum_from_data(henon)
    assert res.embedding.dim == 2 and res.local_exponents.shape[1] == 2
    assert abs(res.exponents[0] - HENON_L1) < 0.04
    assert res.exponents[1] < 0
    assert 1.0 < res.kaplan_yorke_dimension < 1.5
    assert res.fit_rms < 0.1


def test_henon_spectrum_from_both_variables():
    # the Henon map's own (x, y), iterated here with NumPy: a multivariate series without delays
    n = 5000
    xy = np.empty((n + 1000, 2))
    xy[0] = [0.1, 0.1]
    for i in range(1, xy.shape[0]):
        xy[i] = [1 + xy[i - 1, 1] - 1.4 * xy[i - 1, 0] ** 2, 0.3 * xy[i - 1, 0]]
    res = lyapunov_spectrum_from_data(xy[1000:])
    assert res.embedding.dim == 1 and res.embedding.channels == 2
    assert abs(res.exponents[0] - HENON_L1) < 0.04
    assert res.exponents[1] < -1.0  # the contracting exponent of a thin attractor is not claimed


# --- against nolds ---------------------------------------------------------------------------


@pytest.mark.parametrize("case", ["henon", "lorenz"])
def test_rosenstein_agrees_with_nolds(henon, lorenz, case):
    nolds = pytest.importorskip("nolds")
    if case == "henon":
        x, dt, params = henon, 1.0, dict(emb_dim=2, lag=1, min_tsep=4, trajectory_len=10)
    else:
        x, dt, params = lorenz[:4000, 0], DT, dict(emb_dim=3, lag=10, min_tsep=100, trajectory_len=200)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = nolds.lyap_r(x, tau=dt, fit="poly", **params)
    res = rosenstein(x, dt=dt, dim=params["emb_dim"], delay=params["lag"], theiler=params["min_tsep"],
                     horizon=params["trajectory_len"], fit_region=(0, params["trajectory_len"]))
    assert abs(res.exponent / ref - 1) < 0.05
    assert res.parameters["fit_region_choice"] == "given" and res.parameters["horizon_choice"] == "given"


# --- minimum lengths and bad input -----------------------------------------------------------


def test_min_length_is_exact_for_rosenstein(henon):
    n = ros_mod.min_length(dim=2, delay=1, theiler=4, horizon=10)
    rosenstein(henon[:n], dim=2, delay=1, theiler=4, horizon=10, fit_region=(1, 8))
    with pytest.raises(DataError, match=f"needs at least {n} samples"):
        rosenstein(henon[: n - 1], dim=2, delay=1, theiler=4, horizon=10, fit_region=(1, 8))


def test_min_length_is_exact_for_kantz(henon):
    n = kantz_mod.min_length(dim=2, delay=1, theiler=4, horizon=10, max_neighbours=5)
    kantz(henon[:n], dim=2, delay=1, theiler=4, horizon=10, max_neighbours=5, fit_region=(1, 8), eps=1.0)
    with pytest.raises(DataError, match=f"needs at least {n} samples"):
        kantz(henon[: n - 1], dim=2, delay=1, theiler=4, horizon=10, max_neighbours=5, fit_region=(1, 8), eps=1.0)


def test_min_length_is_exact_for_the_spectrum(henon):
    n = lls.min_length(dim=2, delay=1, neighbours=6, align=0, n_batches=4)
    lyapunov_spectrum_from_data(henon[:n], dim=2, delay=1, neighbours=6, align=0, n_batches=4)
    with pytest.raises(DataError, match=f"needs at least {n} samples"):
        lyapunov_spectrum_from_data(henon[: n - 1], dim=2, delay=1, neighbours=6, align=0, n_batches=4)


@pytest.mark.parametrize("estimator", [rosenstein, kantz, lyapunov_spectrum_from_data])
@pytest.mark.parametrize("bad,fragment", [
    ("nan", "NaN"),
    ("inf", "inf"),
    ("constant", "constant"),
    ("text", "non-numeric"),
    ("3d", "1-D or 2-D"),
])
def test_bad_input_is_a_value_error_with_a_message(henon, estimator, bad, fragment):
    x = henon.copy()
    if bad == "nan":
        x[100] = np.nan
    elif bad == "inf":
        x[7] = np.inf
    elif bad == "constant":
        x = np.full(5000, 2.5)
    elif bad == "text":
        x = ["1.0", "abc"] * 100
    elif bad == "3d":
        x = np.ones((10, 10, 10))
    with pytest.raises(ValueError, match=fragment):
        estimator(x)


def test_bad_parameters(henon):
    with pytest.raises(DataError, match="dim"):
        rosenstein(henon, dim=0)
    with pytest.raises(DataError, match="fit_region"):
        rosenstein(henon, dim=2, delay=1, horizon=20, fit_region=(5, 50))
    with pytest.raises(DataError, match="dt"):
        kantz(henon, dt=-1.0)
    with pytest.raises(DataError, match="neighbours"):
        lyapunov_spectrum_from_data(henon, dim=3, neighbours=2)


def test_noise_has_no_linear_region(rng):
    # white noise: neighbours separate at once and the curve is flat; an error, not an exponent
    with pytest.raises(DataError, match="linear region|flat"):
        rosenstein(rng.standard_normal(3000), dim=3, delay=1, theiler=5)


# --- fits ------------------------------------------------------------------------------------


def test_linear_fit_and_region(rng):
    f = linear_fit([1, 2, 3, 4], [3, 5, 7, 9])
    assert f.slope == pytest.approx(2) and f.intercept == pytest.approx(1) and f.r2 == pytest.approx(1)
    k = np.arange(100)
    # a rise of slope 0.4, then a plateau (a divergence curve's shape)
    y = np.minimum(-8 + 0.4 * k, 0.0) + 1e-4 * rng.standard_normal(100)
    start, stop = linear_region(y)
    assert start <= 2 and 17 <= stop <= 22
    assert linear_fit(k[start:stop], y[start:stop]).slope == pytest.approx(0.4, abs=1e-3)
