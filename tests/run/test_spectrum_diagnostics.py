"""Convergence diagnostics on real spectra: warnings, the honest error, and the commands that call something chaotic.

Reference: Lorenz-63 at the classic parameters, lambda1 = 0.9056 (J. C. Sprott, *Chaos and Time-Series Analysis*,
Oxford 2003, table A.1; docs/references.md).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from analysis.pattern_class import classify, pattern_features
from solvers.lyapunov import LyapunovResult
from stchaos.cli import main
from stchaos.results import SpectrumResult
from stchaos.run.bifurcation import bifurcation_diagram
from stchaos.run.spectrum import lyapunov_spectrum

LORENZ_LAMBDA1 = 0.9056


def test_a_short_run_warns_in_json_and_on_stderr(capsys):
    rc = main(["spectrum", "lorenz63", "--t-total", "10", "--t-transient", "1", "--t-align", "1", "--json", "--quiet"])
    out, err = capsys.readouterr()
    assert rc == 0
    d = json.loads(out)
    assert d["convergence"]["trustworthy"] is False and d["warnings"]
    assert d["qr_interval_check"]["ok"] and d["sum_check"]["ok"]
    lines = [line for line in err.splitlines() if line.startswith("stchaos spectrum: warning:")]
    assert len(lines) == len(d["warnings"])
    assert any("too few independent samples" in line and "--t-total" in line for line in lines)
    assert "t_total=" not in err  # the library's keyword said as the command's flag


def test_a_long_run_is_trustworthy_and_its_honest_error_covers_the_reference():
    res = lyapunov_spectrum("lorenz63", t_total=2000.0, t_transient=50.0, t_align=20.0)
    assert res.trustworthy and res.warnings == []
    conv = res.convergence
    batch = np.array([e.batch_stderr for e in conv.exponents])
    assert np.all(res.stderr >= batch) and np.all(res.stderr > 0)
    assert abs(res.exponents[0] - LORENZ_LAMBDA1) < 3 * res.stderr[0]
    assert res.n_positive == 1
    # the honest error is a function of the local exponents: building the result again changes nothing
    again = SpectrumResult(system=res.system, parameters=res.parameters, numerics=res.numerics,
                           lyapunov=res.lyapunov, wall_s=res.wall_s, full_spectrum=True)
    np.testing.assert_array_equal(again.stderr, res.stderr)
    assert again.lyapunov.error_method == res.lyapunov.error_method
    d = res.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["error_method"] == conv.error_method


def test_a_coarse_step_fails_the_sum_check():
    res = lyapunov_spectrum("lorenz63", dt=0.1, t_total=1000.0, t_transient=50.0, t_align=20.0)
    sc = res.sum_check
    assert not sc["ok"] and sc["difference"] == pytest.approx(2.8, abs=0.2)
    assert any(w.startswith("sum check failed") and "dt=0.025" in w for w in res.warnings)
    fine = lyapunov_spectrum("lorenz63", t_total=200.0, t_transient=50.0, t_align=20.0)
    assert fine.sum_check["ok"]


def test_a_qr_interval_too_long_for_the_spread_is_said():
    # (lambda1 - lambda3) tau = 15.5 x 2 = 31 > ln(1e8) = 18.4
    res = lyapunov_spectrum("lorenz63", qr_every=200, t_total=400.0, t_transient=50.0, t_align=20.0)
    qr = res.qr_interval_check
    assert not qr["ok"] and qr["spread_per_interval"] == pytest.approx(31.0, rel=0.05)
    # the 95th percentile of the single intervals' spread, from its definition on the run's local exponents
    loc = np.asarray(res.lyapunov.local_exponents)
    p95 = qr["spread_per_interval_p95"]
    assert p95 == pytest.approx(np.percentile((loc.max(axis=1) - loc.min(axis=1)) * 2.0, 95), rel=1e-12)
    assert p95 > qr["spread_per_interval"] and qr["share_beyond_limit"] == pytest.approx(
        np.mean((loc.max(axis=1) - loc.min(axis=1)) * 2.0 > math.log(1e8)))
    # the suggestion halves the larger spread: shorter than the 0.59 that the mean exponents' spread would give
    assert qr["suggested_qr_time"] == pytest.approx(math.floor(50 * math.log(1e8) * 2.0 / p95) / 100)
    assert qr["suggested_qr_time"] < 0.59
    assert any("QR interval" in w and f"qr_time={qr['suggested_qr_time']:g}" in w for w in res.warnings)


def test_bursts_of_single_intervals_fail_the_qr_check_of_a_result(rng):
    """The result passes its local exponents to the QR-interval check: bursts in 10 % of the intervals fail it
    although the mean exponents' spread (3.55) passes, and the warning says which spread failed."""
    local = np.tile([0.9, 0.0, -14.6], (400, 1)) + 0.01 * rng.standard_normal((400, 3))
    local[::10, 2] -= 200.0
    lam = local.mean(axis=0)
    lyap = LyapunovResult(exponents=lam, stderr=np.full(3, 0.1), local_exponents=local, interval_time=0.1,
                          t_averaged=40.0, mean_divergence=float(lam.sum()), error_method="batch means",
                          stop_reason="t_total", state=np.zeros(3), tangent=np.eye(3))
    res = SpectrumResult(system="lorenz63", parameters={}, numerics={"dt": 0.01}, lyapunov=lyap, wall_s=0.0)
    qr = res.to_dict()["qr_interval_check"]
    assert qr["spread_per_interval"] < qr["limit"] < qr["spread_per_interval_p95"] and not qr["ok"]
    assert qr["share_beyond_limit"] == pytest.approx(0.1)
    assert qr["suggested_qr_time"] == pytest.approx(0.04)  # 0.5 * 18.42 * 0.1 / 21.55, in steps of 0.01
    warning = next(w for w in res.warnings if "QR interval" in w)
    assert "single intervals" in warning and "qr_time=0.04" in warning


def test_bifurcation_calls_a_limit_cycle_not_chaotic_and_lorenz_chaotic():
    cycle = bifurcation_diagram("galerkin1", "zeta1", [12.0], n_initial=1)
    orbit = cycle.orbits[0][0]
    assert orbit.status == "oscillation" and orbit.positive is False and cycle.chaotic == [False]
    assert orbit.trustworthy is False and orbit.reasons
    d = cycle.to_dict()
    assert d["exponent_positive"] == [[False]] and d["chaotic"] == [False]
    chaos = bifurcation_diagram("lorenz63", "rho", [28.0], n_initial=1)
    assert chaos.chaotic == [True] and chaos.orbits[0][0].trustworthy


def test_pattern_rule_needs_trusted_error_bars(rng):
    t = np.arange(40) * 0.5
    f = pattern_features([5.0 + rng.standard_normal((t.size, 32)), rng.standard_normal((t.size, 32))], t, 10.0)
    lyap = {"exponent": 0.2, "stderr": 0.05, "t_align": 10.0, "t_average": 150.0}
    assert classify(f, lyapunov=dict(lyap, trustworthy=True)).phase == "chaotic"
    c = classify(f, lyapunov=dict(lyap, trustworthy=False, convergence_reasons=["a change of regime"]))
    assert c.phase != "chaotic" and any("a change of regime" in n for n in c.notes)
    old = classify(f, lyapunov=lyap)  # stored before the diagnostics existed: judged without them, with a note
    assert old.phase == "chaotic" and "not checked by convergence diagnostics" in old.reason
