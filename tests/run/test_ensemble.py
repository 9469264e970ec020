"""Ensembles of independent spectra: pooling, the honest error, regimes, resume, failures, the CLI."""

import json

import numpy as np
import pytest

from analysis.ensemble import CHI2_LEVEL, group_by_ratio, pool
from stchaos.cli import main
from stchaos.errors import InputError
from stchaos.run.ensemble import REGIME_FACTOR, ensemble_spectrum

CHEAP = dict(t_total=20.0, t_transient=5.0, t_align=2.0)


def test_pool_of_equal_weights_is_the_mean_with_the_standard_error_of_the_spread(rng):
    x = rng.normal(1.0, 0.1, size=(8, 2))
    s = np.full((8, 2), 0.1)
    p = pool(x, s)
    np.testing.assert_allclose(p.mean, x.mean(axis=0))
    np.testing.assert_allclose(p.spread_stderr, x.std(axis=0, ddof=1) / np.sqrt(8))
    np.testing.assert_allclose(p.within_stderr, 0.1 / np.sqrt(8))
    np.testing.assert_allclose(p.stderr, np.maximum(p.spread_stderr, p.within_stderr))
    assert p.chi2_dof == 7


def test_pool_weights_members_by_their_averaging_time():
    p = pool([[1.0], [4.0]], [[0.1], [0.1]], weights=[3.0, 1.0])
    assert p.mean[0] == pytest.approx(1.75)


def test_chi2_flags_members_that_disagree_beyond_their_own_errors(rng):
    """Members drawn with errors 10x their stated ones: rejected; drawn as stated: accepted at ~the level."""
    stated = np.full((6, 1), 0.01)
    bad = pool(rng.normal(0.0, 0.1, size=(6, 1)), stated)
    assert not bad.consistent[0] and bad.chi2_p[0] < CHI2_LEVEL
    assert bad.stderr[0] == bad.spread_stderr[0] > bad.within_stderr[0]
    rejected = sum(not pool(rng.normal(0.0, 0.01, size=(6, 1)), stated).consistent[0] for _ in range(400))
    assert rejected / 400 < 4 * CHI2_LEVEL  # false alarms near the level (1 %), binomial spread included


def test_pool_refuses_bad_input():
    with pytest.raises(ValueError):
        pool(np.empty((0, 2)), np.empty((0, 2)))
    with pytest.raises(ValueError):
        pool([[np.nan]], [[0.1]])


def test_regimes_group_members_whose_state_statistics_agree():
    # two clusters of field spreads, a factor 3 apart; within each, within REGIME_FACTOR
    features = [[1.0, 2.0], [3.1, 6.0], [1.1, 2.2], [3.0, 6.5], [1.05, 2.1]]
    assert group_by_ratio(features, REGIME_FACTOR) == [0, 1, 0, 1, 0]
    assert group_by_ratio([[1.0]] * 4, REGIME_FACTOR) == [0, 0, 0, 0]
    assert group_by_ratio([[1.0], [np.nan]], REGIME_FACTOR) == [0, 1]  # no statistic: a group of its own


def test_lorenz_ensemble_pools_its_members():
    res = ensemble_spectrum("lorenz63", members=3, workers=1, **CHEAP)
    d = res.to_dict()
    json.dumps(d, allow_nan=False)
    e = d["ensemble"]
    assert e["n_members"] == 3 and [m["seed"] for m in e["members"]] == [0, 1, 2]
    lam = np.array([m["exponents"] for m in e["members"]])
    t = np.array([m["t_total"] for m in e["members"]])
    np.testing.assert_allclose(d["exponents"], (lam * t[:, None]).sum(axis=0) / t.sum())
    assert np.all(np.array(d["stderr"]) >= np.array(e["batch_stderr"]) - 1e-15)
    assert np.all(np.array(d["stderr"]) >= np.array(e["spread_stderr"]) - 1e-15)
    assert len({tuple(row) for row in lam}) == 3  # independent members
    assert len(e["regimes"]) == 1 and e["regimes"][0]["n_members"] == 3  # an ODE: one regime
    assert d["t_total"] == pytest.approx(t.sum()) and d["sum_check"] is not None
    assert d["exponents"][0] == pytest.approx(0.9056, abs=5 * d["stderr"][0])  # Sprott's tables


def test_ensemble_from_one_state_perturbs_it_independently():
    y0 = np.array([1.0, 1.0, 20.0])
    res = ensemble_spectrum("lorenz63", members=2, workers=1, initial_state=y0, **CHEAP)
    a, b = (m.result.exponents for m in res.members)
    assert not np.array_equal(a, b)


def test_resume_reuses_members_and_refuses_other_settings(tmp_path):
    out = tmp_path / "ens.h5"
    first = ensemble_spectrum("henon", members=2, workers=1, t_total=2000, out=out)
    more = ensemble_spectrum("henon", members=3, workers=1, t_total=2000, out=out)
    assert [m.reused for m in more.members] == [True, True, False]
    np.testing.assert_array_equal(more.members[0].result.exponents, first.members[0].result.exponents)
    with pytest.raises(InputError, match="other settings"):
        ensemble_spectrum("henon", members=3, workers=1, t_total=1000, out=out)


def test_a_failed_member_is_recorded_not_fatal(monkeypatch):
    import stchaos.run.ensemble as ens
    from stchaos.run.cluster import PointOutcome

    real = ens.compute_point

    def flaky(target, params, numerics, measure):
        if numerics["seed"] == 1:
            return PointOutcome("failed: IntegrationError: blew up", None, 0.0, "IntegrationError", "blew up")
        return real(target, params, numerics, measure)

    monkeypatch.setattr(ens, "compute_point", flaky)
    d = ensemble_spectrum("lorenz63", members=3, workers=1, **CHEAP).to_dict()
    assert d["ensemble"]["n_members"] == 2 and d["ensemble"]["n_failed"] == 1
    assert d["ensemble"]["members"][1]["status"].startswith("failed") and d["ensemble"]["members"][1]["exponents"] is None


def test_tol_adds_members_until_the_pooled_error_reaches_it():
    res = ensemble_spectrum("henon", members=2, max_members=6, workers=1, t_total=500, tol=1e-9)
    assert len(res.members) == 6 and res.stop_reason == "max_members"
    res = ensemble_spectrum("henon", members=2, max_members=6, workers=1, t_total=500, tol=1.0)
    assert len(res.members) == 2 and res.stop_reason == "tol"


def test_ensemble_on_an_embedded_cluster_matches_in_process():
    a = ensemble_spectrum("henon", members=2, workers=2, t_total=500)
    b = ensemble_spectrum("henon", members=2, workers=1, t_total=500)
    np.testing.assert_allclose(a.exponents, b.exponents, rtol=0, atol=1e-12)


@pytest.mark.parametrize("argv,needle", [
    (["--ensemble", "0"], "--ensemble 0"),
    (["--ensemble", "-2"], "--ensemble -2"),
    (["--workers", "2"], "--workers applies to --ensemble"),
    (["--ensemble", "2", "--max-members", "1", "--tol", "0.1"], "below"),
])
def test_bad_ensemble_options_exit_2_with_one_line(capsys, argv, needle):
    assert main(["spectrum", "henon", "--t-total", "100", *argv]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and needle in err


def test_ensemble_with_resume_is_refused(capsys, tmp_path):
    assert main(["spectrum", "--resume", str(tmp_path / "x.h5"), "--ensemble", "2"]) == 2
    assert "--resume continues a single run" in capsys.readouterr().err


def test_cli_ensemble_json(capsys, tmp_path):
    out = tmp_path / "e.h5"
    assert main(["spectrum", "henon", "--ensemble", "2", "--workers", "1", "--t-total", "500", "--json",
                 "--out", str(out)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d["ensemble"]) == {"n_members", "n_failed", "members", "batch_stderr", "spread_stderr", "chi2",
                                  "chi2_dof", "chi2_p", "chi2_level", "regimes", "regime_rule"}
    assert set(d["ensemble"]["members"][0]) == {"index", "seed", "status", "regime", "trustworthy", "exponents",
                                                "stderr", "t_total", "wall_s", "regime_features", "reused"}
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "_pins", Path(__file__).resolve().parents[1] / "cli" / "test_json_contract.py")
    pins = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(pins)
    assert set(d) == pins.SPECTRUM_KEYS | {"ensemble"}  # the spectrum's keys, pooled, and the ensemble's own
    assert d["convergence"] is None and "only 2 complete members" in d["warnings"][0]
    assert d["error_method"].startswith("ensemble of 2 members")
    import h5py

    with h5py.File(out, "r") as f:
        assert f.attrs["kind"] == "lyapunov_ensemble" and f["member_exponents"].shape == (2, 2)


def test_ensemble_file_is_netcdf_with_a_member_dimension(tmp_path):
    xr = pytest.importorskip("xarray")
    out = tmp_path / "e.h5"
    ensemble_spectrum("henon", members=2, workers=1, t_total=500, out=out)
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert ds["member_exponents"].dims == ("member", "exponent") and ds.sizes["member"] == 2
    assert ds["exponents"].dims == ("exponent",) and ds.attrs["kind"] == "lyapunov_ensemble"
    member = xr.open_dataset(out, engine="h5netcdf", group="members/m=0")
    assert member["local_exponents"].dims == ("interval", "exponent")


def test_scaling_with_ensembles_pools_each_length_and_resumes(tmp_path):
    from stchaos.run.size_scaling import members_file, size_scaling

    out = tmp_path / "scal.h5"
    run = dict(lengths=[12.0, 16.0], exponents=2, t_total=60.0, t_transient=20.0, t_align=5.0, ensemble=2,
               workers=1, out=out, params={"n": 32, "length": 16.0})
    params = run.pop("params")
    first = size_scaling("ks", {k: v for k, v in params.items() if k not in ("n", "length")}, **run)
    assert [type(r).__name__ for r in first.spectra] == ["EnsembleResult", "EnsembleResult"]
    assert all(len(r.complete) == 2 for r in first.spectra)
    d = first.to_dict()
    assert len(d["max_exponent"]) == 2 and d["exponents"][0] == first.spectra[0].exponents.tolist()
    assert members_file(out, 12.0).exists() and members_file(out, 16.0).exists()
    again = size_scaling("ks", {}, **run)
    assert all(m.reused for r in again.spectra for m in r.members)  # every member taken from its file
    np.testing.assert_array_equal(again.spectra[1].exponents, first.spectra[1].exponents)


def test_cost_reference_by_an_ensemble_carries_its_pooled_error():
    from stchaos.run.cost import accuracy_cost

    d = accuracy_cost("henon", knobs={"t_total": [200, 400]}, ensemble=3, workers=1)
    ref = d["reference"]
    assert ref["kind"].startswith("auto: ensemble of 3 members") and ref["uncertainty"] > 0
    assert ref["exponents"][0] == pytest.approx(0.41922, abs=5 * ref["uncertainty"])  # Sprott's tables
