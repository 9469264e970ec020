"""Subsystem spectra of a space-time field from data, and ``stchaos subsystems``.

The field is a chain of diffusively coupled logistic maps (a = 4,
coupling 0.3, 32 periodic sites), made here with NumPy: its chaos is
extensive (about half of the full lattice's 32 exponents are positive, by
its exact Jacobian), so the number of positive subsystem exponents must
grow in proportion to the window size.
"""

import json

import h5py
import numpy as np
import pytest

from analysis.subsystems import min_length, subsystem_spectra, subsystems_chaos_test, window_sites
from analysis.validation import DataError
from stchaos.cli import main

SIZES = [1, 2, 4, 8, 16]


def coupled_logistic(n=32, T=3000, eps=0.3, a=4.0, seed=0, transient=500):
    rng = np.random.default_rng(seed)
    x = rng.random(n)
    out = np.empty((T, n))
    for t in range(T + transient):
        fx = a * x * (1 - x)
        x = (1 - eps) * fx + 0.5 * eps * (np.roll(fx, 1) + np.roll(fx, -1))
        if t >= transient:
            out[t - transient] = x
    return out


@pytest.fixture(scope="module")
def field():
    return coupled_logistic()


def simulation_file(path, rho, save_every=1.0):
    """A file in the layout 'stchaos simulate' writes (docs/files.md / stchaos.storage.write_simulation)."""
    n_t, n = rho.shape
    with h5py.File(path, "w") as f:
        f.attrs.update(kind="simulation", system="elastomer", scene="synthetic", status="complete",
                       save_every=save_every)
        f.create_dataset("t", data=save_every * np.arange(n_t))
        f.create_dataset("x", data=np.arange(n, dtype=float))
        f.create_dataset("eps", data=np.roll(rho, 3, axis=1))
        f.create_dataset("rho", data=rho)
        f.create_group("parameters").attrs["coupling"] = 0.3
    return path


def test_window_sites():
    w = window_sites(10, 4, 3)
    np.testing.assert_array_equal(w[:, 0], [0, 3, 7])
    np.testing.assert_array_equal(w[2], [7, 8, 9, 0])  # wraps around
    nw = window_sites(10, 4, 3, periodic=False)
    assert nw.max() <= 9 and list(nw[:, 0]) == [0, 3, 6]
    with pytest.raises(DataError, match="does not fit"):
        window_sites(10, 11, 1)
    with pytest.raises(DataError, match="repeat windows"):
        window_sites(4, 2, 8)


def test_positive_exponents_grow_with_size(field):
    res = subsystem_spectra(field, [1, 2, 4, 8], placements=2)
    assert [s.shape for s in res.spectra] == [(2, 1), (2, 2), (2, 4), (2, 8)]
    mean = res.n_positive_mean
    assert np.all(np.diff(mean) >= 0) and mean[-1] >= 3
    fit = res.fit_n_positive
    assert 0 < fit.slope < 1 and fit.r2 > 0.9  # at most one positive exponent per site
    for row in res.results:
        for r in row:
            assert r.parameters["neighbours"] >= 2 * (r.exponents.size + 1)


def test_subsystem_errors(field):
    with pytest.raises(DataError, match="2-D"):
        subsystem_spectra(field[:, 0], [1])
    with pytest.raises(DataError, match="does not fit"):
        subsystem_spectra(field, [64])
    bad = field.copy()
    bad[10, 3] = np.nan
    with pytest.raises(DataError, match="NaN"):
        subsystem_spectra(bad, [1])
    flat = field.copy()
    flat[:, 5] = 0.25
    with pytest.raises(DataError, match="site 5 of the field is constant"):
        subsystem_spectra(flat, [2], placements=16)
    n = min_length([8], n_batches=20)
    with pytest.raises(DataError, match=f"needs at least {n} samples"):
        subsystem_spectra(field[: n - 1], [2, 8])


def test_cli_on_a_simulation_file(tmp_path, capsys, field):
    path = simulation_file(tmp_path / "sim.h5", field, save_every=0.5)
    png = tmp_path / "scaling.png"
    # the chaos test of windows of 16 sites costs 10 s; it is tested below on smaller ones
    assert main(["subsystems", str(path), "--sizes", ",".join(map(str, SIZES)), "--placements", "2",
                 "--plot", str(png), "--json", "--no-chaos-test"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["sizes"] == SIZES
    assert [len(s[0]) for s in d["spectra"]] == SIZES and all(len(s) == 2 for s in d["spectra"])
    for key in ("n_positive", "max_exponent"):
        assert len(d[key]["mean"]) == len(SIZES) and len(d[key]["spread"]) == len(SIZES)
        fit = d["fits"][key]
        assert {"slope", "slope_stderr", "r2"} <= set(fit)
    assert d["fits"]["n_positive"]["slope"] > 0
    p = d["parameters_used"]
    assert p["dt"] == 0.5 and p["dt_source"] == "root attribute 'save_every'" and p["source"].endswith(":/rho")
    assert d["units"] == "per time unit" and d["chaos_test"] is None
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_chaos_test_of_the_largest_windows(field):
    res = subsystem_spectra(field[:1500], [1, 2], placements=2)
    t = subsystems_chaos_test(field[:1500], res, seed=0)
    assert t.verdict == "chaotic" and t.surrogate_method == "multivariate IAAFT"
    assert "2 groups" in t.statistic["name"] and t.p_value == pytest.approx(1 / 40)
    # a field of independent noise: positive "exponents" from the fits, but no verdict of chaos
    noise = np.random.default_rng(3).standard_normal((1500, 32))
    res = subsystem_spectra(noise, [1, 2], placements=2)
    t = subsystems_chaos_test(noise, res, seed=0)
    assert res.n_positive.max() > 0 and t.verdict == "not distinguishable from linear noise"


def test_cli_states_the_verdict_first(tmp_path, capsys, field):
    path = simulation_file(tmp_path / "sim.h5", field[:1500], save_every=0.5)
    assert main(["subsystems", str(path), "--sizes", "1,2", "--placements", "2"]) == 0
    assert capsys.readouterr().out.startswith("verdict: chaotic")
    assert main(["subsystems", str(path), "--sizes", "1", "--surrogates", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--surrogates 0" in err


def test_cli_any_dataset_and_table(tmp_path, capsys, field):
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        f.create_dataset("runs/u", data=field[:, :12])
        f.create_dataset("runs/line", data=field[:, 0])
    assert main(["subsystems", str(path), "--dataset", "runs/u", "--sizes", "1,2", "--placements", "3"]) == 0
    out = capsys.readouterr().out
    assert "positive" in out and "fit n_positive" in out
    assert main(["subsystems", str(path), "--dataset", "runs/u", "--sizes", "1", "--skip", "1000", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["n_points"] == field.shape[0] - 1000 and d["parameters_used"]["skipped_rows"] == 1000
    assert main(["subsystems", str(path), "--dataset", "runs/line", "--sizes", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "2-D (time, space)" in err
    assert main(["subsystems", str(path), "--dataset", "nope"]) == 2
    assert "no dataset 'nope'" in capsys.readouterr().err
    assert main(["subsystems", str(path), "--dataset", "runs/u", "--sizes", "1,40"]) == 2
    assert "does not fit" in capsys.readouterr().err
