"""Delay embedding, automatic delay and dimension, Theiler-window neighbour search."""

from pathlib import Path

import numpy as np
import pytest

from analysis.embedding import autocorrelation, cao_e1, choose_delay, choose_dimension, delay_vectors, embed, false_nearest_fraction, mean_period, mutual_information
from analysis.neighbours import nearest_neighbour, theiler_neighbours
from analysis.validation import DataError

SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"


@pytest.fixture(scope="module")
def henon():
    return np.load(SAMPLES / "henon_x.npy")


@pytest.fixture(scope="module")
def lorenz_x():
    return np.loadtxt(SAMPLES / "lorenz63_xyz.csv", delimiter=",", skiprows=1)[:, 1]


def test_delay_vectors_layout():
    x = np.arange(10.0)
    X = delay_vectors(x, 3, 2)
    assert X.shape == (6, 3)
    np.testing.assert_array_equal(X[0], [0, 2, 4])
    np.testing.assert_array_equal(X[5], [5, 7, 9])
    # several channels: channel-fastest within one delay
    xy = np.column_stack([x, 10 * x])
    Y = delay_vectors(xy, 2, 3)
    np.testing.assert_array_equal(Y[1], [1, 10, 4, 40])
    with pytest.raises(DataError, match="needs at least 9 samples"):
        delay_vectors(np.arange(8.0), 5, 2)


def test_autocorrelation_delay_of_a_sine():
    period = 40
    x = np.sin(2 * np.pi * np.arange(4000) / period)
    acf = autocorrelation(x, 20)
    np.testing.assert_allclose(acf[:11], np.cos(2 * np.pi * np.arange(11) / period), atol=0.01)
    choice = choose_delay(x, "autocorrelation")
    # cos(2 pi tau / P) < 1/e first at tau = ceil(P acos(1/e) / 2 pi) = 8 for P = 40
    assert choice.delay == int(np.ceil(period * np.arccos(np.exp(-1)) / (2 * np.pi)))
    assert choice.method == "autocorrelation" and choice.curve.size == choice.lags.size


def test_mutual_information_first_minimum_near_quarter_period():
    period = 40
    t = np.arange(20000)
    x = np.sin(2 * np.pi * t / period) + 0.5 * np.sin(2 * np.pi * t / (period * 2.7))
    mi = mutual_information(x, 30)
    assert mi[0] > mi[1] > mi[5]
    choice = choose_delay(x, "mutual_information")
    assert abs(choice.delay - period / 4) <= 3


def test_mutual_information_of_a_map_has_no_minimum(henon):
    # the MI of the Henon map decays to the independence level without a minimum: an error, no number
    with pytest.raises(DataError, match="autocorrelation"):
        choose_delay(henon, "mutual_information")


def test_false_nearest_neighbours(henon, lorenz_x):
    f = false_nearest_fraction(henon, 1, 4)
    assert f[0] > 0.5 and f[1] < 0.01  # the Henon map needs 2 delays
    assert choose_dimension(henon, 1, "fnn").dim == 2
    assert choose_dimension(lorenz_x, 17, "fnn").dim == 3


def test_cao(henon):
    e1 = cao_e1(henon, 1, 4)
    assert e1[0] < 0.5 and e1[1] > 0.9
    choice = choose_dimension(henon, 1, "cao")
    assert choice.dim == 2 and choice.method == "cao"


def test_embed_reports_choices(henon):
    emb = embed(henon)
    assert (emb.dim, emb.delay) == (2, 1)
    d = emb.describe()
    assert d["dim_choice"].startswith("automatic: fnn") and d["delay_choice"] == "automatic: autocorrelation"
    given = embed(henon, 3, 2)
    assert given.vectors.shape == (henon.size - 4, 3) and given.describe()["dim_choice"] == "given"
    multi = embed(np.column_stack([henon, henon ** 2]))
    assert multi.vectors.shape == (henon.size, 2) and multi.describe()["dim_choice"].startswith("default")


def test_mean_period_of_a_sine():
    assert mean_period(np.sin(2 * np.pi * np.arange(5000) / 50)) == 50


def _brute(points, k, w, p, radius=np.inf):
    n = len(points)
    D = np.linalg.norm(points[:, None, :] - points[None, :, :], ord=p, axis=2)
    idx = np.arange(n)
    D[np.abs(idx[:, None] - idx[None, :]) <= w] = np.inf
    D[D > radius] = np.inf
    order = np.argsort(D, axis=1, kind="stable")[:, :k]
    return np.take_along_axis(D, order, axis=1)


@pytest.mark.parametrize("norm,p", [("euclidean", 2), ("max", np.inf)])
@pytest.mark.parametrize("w", [0, 3, 40])
def test_theiler_neighbours_match_brute_force(rng, norm, p, w):
    # a random walk: temporal neighbours are close, as in a finely sampled flow
    pts = np.cumsum(rng.standard_normal((400, 2)), axis=0) * 0.1
    d, j = theiler_neighbours(pts, 4, w, norm=norm)
    np.testing.assert_allclose(d, _brute(pts, 4, w, p), rtol=1e-12)
    i = np.arange(400)[:, None]
    assert np.all(np.abs(j - i) > w)
    np.testing.assert_allclose(np.linalg.norm(pts[j] - pts[i], ord=p, axis=2), d, rtol=1e-12)


def test_theiler_neighbours_radius_and_candidates(rng):
    pts = rng.random((300, 3))
    r = 0.1
    d, j = theiler_neighbours(pts, 5, 2, radius=r)
    ref = _brute(pts, 5, 2, 2, radius=r)
    np.testing.assert_allclose(d, ref)
    assert np.all((j >= 0) == np.isfinite(d))
    # candidates restricted to the first 200 rows
    d2, j2 = nearest_neighbour(pts, 0, n_candidates=200)
    assert j2.max() < 200 and d2.shape == (200,)


def test_theiler_neighbours_circular_window_matches_brute_force(rng):
    # a noisy closed loop sampled once round: the last points are the first ones' neighbours in space and, on
    # periodic time, in time too
    n, w, k = 60, 3, 3
    phase = 2 * np.pi * np.arange(n) / n
    pts = np.column_stack([np.cos(phase), np.sin(phase)]) + 0.01 * rng.standard_normal((n, 2))
    dist = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=2)
    gap = np.abs(np.arange(n)[:, None] - np.arange(n)[None, :])
    found = {}
    for circular, lag in ((False, gap), (True, np.minimum(gap, n - gap))):
        outside = np.where(lag > w, dist, np.inf)
        ref = np.argsort(outside, axis=1, kind="stable")[:, :k]
        d, j = theiler_neighbours(pts, k, w, circular=circular)
        np.testing.assert_array_equal(j, ref)
        np.testing.assert_allclose(d, np.take_along_axis(outside, ref, axis=1), rtol=1e-12)
        found[circular] = j
        # some query points, the candidates the first 50 rows (time still periodic with period n)
        q, m = np.array([0, 2, 30, 49, 58]), 50
        ref = np.argsort(outside[q][:, :m], axis=1, kind="stable")[:, :k]
        _, j = theiler_neighbours(pts, k, w, queries=q, n_candidates=m, circular=circular)
        np.testing.assert_array_equal(j, ref)
    # the windows differ exactly where the plain one lets the seam's other side in: the first and last w rows
    rows = np.nonzero(np.any(found[False] != found[True], axis=1))[0]
    np.testing.assert_array_equal(rows, np.r_[0:w, n - w:n])


def test_theiler_window_larger_than_series_leaves_no_neighbour(rng):
    pts = rng.random((20, 2))
    d, j = nearest_neighbour(pts, 25)
    assert np.all(j == -1) and np.all(np.isinf(d))
