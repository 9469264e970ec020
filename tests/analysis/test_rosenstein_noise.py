"""Rosenstein's estimate and the distance of its neighbours: the systematic part that states a noise floor.

The logistic map at r = 4 has the exact largest exponent ln 2. Its clean
series separates at ln 2 from neighbours at any small distance; with
observational noise the nearest neighbours sit on the noise floor and the
slope falls short, while farther neighbours start above it.
"""

from pathlib import Path

import numpy as np
import pytest

from analysis.divergence_curve import PILOT_REFERENCES
from analysis.neighbours import theiler_neighbours
from analysis.rosenstein import MAX_RANK, distance_ranks, min_length, rosenstein
from analysis.validation import DataError

from known_series import henon, logistic

LN2 = float(np.log(2.0))
SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"


def test_distance_ranks_pick_the_first_rank_at_each_factor():
    # median distances 1, 1.5, 2.5, 3, 4.5 per rank: 2x at rank 3 (2.5), 4x at rank 5 (4.5)
    d = np.tile([1.0, 1.5, 2.5, 3.0, 4.5], (7, 1))
    assert distance_ranks(d) == [(3, 2.5), (5, 4.5)]
    # never reached: the farthest rank, once
    assert distance_ranks(np.tile([1.0, 1.2, 1.3], (3, 1))) == [(3, 1.3)]
    # rows with missing neighbours (inf) are left out (here the majority: kept, they would make the medians inf
    # and leave no alternatives); a zero nearest distance gives no alternatives
    d = np.vstack([np.tile([1.0, 2.0, 4.0], (3, 1)), np.tile([1.0, np.inf, np.inf], (4, 1))])
    assert distance_ranks(d) == [(2, 2.0), (3, 4.0)]
    assert distance_ranks(np.zeros((4, 3))) == []


def test_min_length_counts_the_neighbour_rank():
    n = min_length(1, 1, 4, 10, neighbour_rank=3)
    assert n == min_length(1, 1, 4, 10) + 2
    x = logistic(200)
    rosenstein(x[:n], dim=1, delay=1, theiler=4, horizon=10, fit_region=(0, 6), neighbour_rank=3, systematic=False)
    with pytest.raises(DataError, match="neighbour_rank=3"):
        rosenstein(x[: n - 1], dim=1, delay=1, theiler=4, horizon=10, fit_region=(0, 6), neighbour_rank=3,
                   systematic=False)


def test_clean_series_does_not_depend_on_the_neighbours_distance():
    res = rosenstein(logistic())
    part = res.systematic["neighbour_distance"]
    assert res.parameters["neighbour_rank"] == 1 and len(part["alternatives"]) == 2
    assert all(a["distance_factor"] >= 2 for a in part["alternatives"])
    assert all(abs(a["exponent"] - LN2) < 0.01 for a in part["alternatives"])
    assert part["rms_deviation"] < 0.005 and not any("noise floor" in w for w in res.warnings)
    assert abs(res.exponent - LN2) <= 2 * res.uncertainty


def test_noise_floor_shows_as_growth_with_the_neighbours_distance():
    res = rosenstein(logistic(noise_level=1e-3))
    farther = [a["exponent"] for a in res.systematic["neighbour_distance"]["alternatives"]]
    # the nearest neighbours' estimate is biased low beyond its statistical error; farther ones less so
    assert LN2 - res.exponent > 4 * res.uncertainty_statistical
    assert res.exponent < farther[0] < farther[-1] < LN2
    assert abs(res.exponent - LN2) <= 2 * res.uncertainty
    assert any("noise floor" in w for w in res.warnings)


def _rerun_alternatives(x, res, fit_region=None):
    """The farther neighbours' estimates the slow way: a pilot query of :data:`MAX_RANK` neighbours for the
    ranks, then each rank a new estimate from scratch (own embedding, KD-tree and neighbour search)."""
    X, w, h, rank = res.embedding.vectors, res.theiler, res.parameters["horizon"], res.parameters["neighbour_rank"]
    n_traj = X.shape[0] - h + 1
    pilot = np.arange(0, n_traj, max(1, n_traj // PILOT_REFERENCES))
    d, _ = theiler_neighbours(X[:n_traj], max(1, min(MAX_RANK, n_traj - 2 * w - 1)), w, queries=pilot)
    out = []
    for r, factor in distance_ranks(d):
        if r == rank:
            continue
        entry = {"neighbour_rank": r}
        try:
            entry["exponent"] = rosenstein(x, dim=res.embedding.dim, delay=res.embedding.delay, theiler=w, horizon=h,
                                           fit_region=fit_region, neighbour_rank=r, systematic=False,
                                           dt=res.dt).exponent
        except DataError as err:
            entry["error"] = str(err)
        entry["distance_factor"] = factor
        out.append(entry)
    return out


@pytest.mark.parametrize("case", ["noisy logistic", "lorenz x, one alternative fails", "rank 3, given region"])
def test_the_shared_neighbour_query_gives_the_reruns_exactly(case):
    # the alternatives come from the columns of the estimate's one neighbour query; rerunning each rank from
    # scratch must give the same ranks, factors, exponents and failures, to the last bit
    if case == "noisy logistic":
        x, given = logistic(noise_level=1e-3), {}
    elif case.startswith("lorenz"):
        x = np.loadtxt(SAMPLES / "lorenz63_xyz.csv", delimiter=",", skiprows=1, max_rows=5000)[:, 1]
        given = {"dt": 0.01}
    else:
        x, given = henon(3000), {"neighbour_rank": 3, "fit_region": (0, 8)}
    res = rosenstein(x, **given)
    alternatives = res.systematic["neighbour_distance"]["alternatives"]
    assert alternatives == _rerun_alternatives(x, res, given.get("fit_region"))
    assert len(alternatives) >= 1 + case.startswith("lorenz")
    assert ("error" in alternatives[-1]) == case.startswith("lorenz")
