"""Subsystem spectra from the truncated tangent dynamics (Carretero-González et al. 1999)."""

import json

import numpy as np
import pytest

import stchaos.run.spectrum as api
from stchaos.cli import main
from stchaos.run.subsystems_tangent import site_mask, tangent_subsystems
from stchaos.models.systems import get_system
from stchaos.models.systems.elastomer import homogeneous_state


def test_lorenz96_single_site_exponent_is_its_self_damping():
    """One site of Lorenz-96 sees J_ii = -1 only: its subsystem exponent is exactly -1."""
    d = tangent_subsystems("lorenz96", {"n": 12}, sizes=[1], placements=3, t_total=20.0, t_transient=10.0,
                           t_align=1.0)
    np.testing.assert_allclose(np.ravel(d["spectra"][0]), -1.0, atol=1e-8)


def test_elastomer_single_cell_at_homogeneous_state_is_its_local_block():
    """At the homogeneous state the s = 1 subsystem of the IMEX tangent has the real parts of the
    eigenvalues of the 2x2 block of J at that cell (eps and rho of one cell)."""
    system = get_system("elastomer", {"n": 16, "length": 6.0, "zeta1": 0.3, "noise": 0.0})  # stable state
    y = homogeneous_state(system.values)
    J = system.jacobian_reference(y)
    i, n = 5, 16
    block = J[np.ix_([i, n + i], [i, n + i])]
    expected = np.sort(np.linalg.eigvals(block).real)[::-1]
    res = api.lyapunov_spectrum(system, exponents=2, dt=1e-3, t_transient=0.0, t_align=2.0, t_total=50.0,
                                tangent_mask=site_mask(n, 2, [i]), seed=0)
    np.testing.assert_allclose(res.exponents, expected, atol=2e-3)
    assert res.sum_check is None


def test_whole_domain_window_is_the_full_spectrum():
    full = api.lyapunov_spectrum("lorenz96", {"n": 8}, t_total=50.0, t_transient=10.0, t_align=5.0, seed=1)
    window = api.lyapunov_spectrum("lorenz96", {"n": 8}, t_total=50.0, t_transient=10.0, t_align=5.0, seed=1,
                                   tangent_mask=np.ones(8))
    np.testing.assert_allclose(window.exponents, full.exponents, rtol=1e-10, atol=1e-12)


def test_cli_tangent_subsystems_json_and_plots(tmp_path, capsys):
    plot, rescaled = tmp_path / "s.png", tmp_path / "r.png"
    assert main(["subsystems", "lorenz96", "--set", "n=16", "--sizes", "1,2,4", "--placements", "2",
                 "--t-total", "10", "--t-transient", "5", "--t-align", "2", "--json",
                 "--plot", str(plot), "--rescaled-plot", str(rescaled)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["sizes"] == [1, 2, 4] and len(d["spectra"][2]) == 2 and len(d["spectra"][2][0]) == 4
    for key in ("n_positive", "max_exponent"):
        assert set(d[key]) == {"mean", "spread", "values"} and d["fits"][key]["r2"] >= 0
    assert plot.stat().st_size > 5000 and rescaled.stat().st_size > 5000


def test_etdrk4_refuses_subsystems():
    with pytest.raises(ValueError, match="rk4"):
        api.lyapunov_spectrum("ks", {"n": 32}, exponents=2, t_total=10.0, t_transient=1.0, t_align=1.0,
                              tangent_mask=site_mask(32, 1, [0, 1]))
