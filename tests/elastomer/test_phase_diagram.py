"""Numerical phase diagrams: the classifier (analysis.pattern_class) on constructed fields, the phase measure
(stchaos.elastomer.phase_diagram) on short runs of the named scenes, and ``stchaos phase-diagram`` on the sweep machinery."""

import json
import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from analysis.pattern_class import THRESHOLDS, _spectra, best_shifts, classify, linear_growth_floor, lyapunov_verdict, pattern_features
from analysis.validation import DataError
from stchaos import cli
from stchaos.elastomer.phase_diagram import (MULTISTABLE, PENDING, PhaseDiagram, combine_seeds, failed_phase,
                                            measure_phase, stored_diagram)

ROOT = Path(__file__).resolve().parents[2]
L, N = 10.0, 128
DX = L / N
X = (np.arange(N) + 0.5) * DX
T = np.round(np.arange(0.0, 10.0 + 1e-9, 0.05), 10)


def bump(x0, width=0.4, height=5.0):
    """A periodic Gaussian centred at ``x0`` (array of centres: one row each)."""
    d = (X[None, :] - np.atleast_1d(x0)[:, None] + L / 2) % L - L / 2
    return height * np.exp(-0.5 * (d / width) ** 2)


def feats(rho, times=T):
    eps = -0.1 * (rho - rho.mean(axis=1, keepdims=True))  # a second field moving with the first
    return pattern_features([rho, eps], times, L)


# --- the classifier on constructed fields --------------------------------------------------------------------

def test_best_shift_is_subcell_accurate_and_wraps():
    a = bump(3.0)[None]  # (1, 1 field, n)
    for shift in (3.3, -0.4 * N, 0.02):
        b = bump(3.0 + shift * DX)[None]
        s, res = best_shifts(_spectra(a), _spectra(b), N)
        assert s[0] == pytest.approx(shift, abs=2e-3) and res[0] < 2e-3


def test_homogeneous_and_a_growing_contrast_is_noted(rng):
    rho = 5.0 + 1e-5 * rng.standard_normal((T.size, N))
    c = classify(feats(rho))
    assert (c.phase, c.rule) == ("homogeneous", 2) and not c.notes
    growing = 5.0 + 1e-5 * np.exp(0.1 * T)[:, None] * np.cos(2 * np.pi * X / L)[None, :]
    c = classify(feats(growing))
    assert c.phase == "homogeneous" and "contrast grew" in c.notes[0]


def test_static_domains_are_segregated():
    rho = np.repeat(1.0 + bump(2.5) + bump(7.0, height=3.0), T.size, axis=0)
    f = feats(rho)
    c = classify(f)
    assert (c.phase, c.rule) == ("segregated", 3)
    assert f.n_domains == 2 and f.n_static_domains == 2 and f.transient_fraction == 0 and abs(f.speed) < 1e-9


def test_travelling_bump_is_a_pulse_with_its_speed():
    rho = 0.5 + bump(2.0 + 0.7 * T)
    f = feats(rho)
    c = classify(f)
    assert (c.phase, c.rule) == ("travelling pulse", 3)
    assert f.speed == pytest.approx(0.7, rel=1e-4) and f.symmetry == 1 and f.n_domains == 1
    assert f.shape_residual < 1e-3 and f.n_static_domains == 0 and f.transient_fraction > 0.5


def test_moving_periodic_pattern_is_a_wavetrain_and_aliasing_is_flagged():
    wave = 5.0 + np.cos(2 * np.pi * 3 * (X[None, :] + 1.3 * T[:, None]) / L)
    f = feats(wave)
    c = classify(f)
    assert (c.phase, c.rule) == ("wavetrain", 3) and not c.notes
    assert f.symmetry == 3 and f.speed == pytest.approx(-1.3, rel=1e-4)
    # 0.47 of a period per frame: still measured, but flagged
    fast = 5.0 + np.cos(2 * np.pi * 3 * (X[None, :] - 0.47 * (L / 3) / 0.05 * T[:, None]) / L)
    c = classify(feats(fast))
    assert c.phase == "wavetrain" and "aliased" in c.notes[0]


def test_breathing_static_domain_is_oscillatory_with_its_period():
    """The first frame at the largest amplitude: the profile first returns after a whole period.

    (Started at the mean amplitude it would return after half a period: the
    recurrence is that of the measured profiles.)
    """
    amp = 2.0 + 1.5 * np.cos(2 * np.pi * T / 2.5)
    rho = 5.0 + amp[:, None] * np.cos(2 * np.pi * X / L)[None, :]
    f = feats(rho)
    c = classify(f)
    assert (c.phase, c.rule) == ("oscillatory", 6)
    assert f.period == pytest.approx(2.5, abs=0.06) and f.shape_residual > 2 * THRESHOLDS.shape


def test_static_and_moving_domains_are_coexistence():
    rho = 0.5 + bump(2.0, width=0.6, height=3.0) + bump(5.0 + 1.0 * T, height=3.0)
    f = feats(rho)
    c = classify(f)
    assert (c.phase, c.rule) == ("coexistence", 5)
    assert f.n_static_domains == 1 and f.moving_domains and f.free_coverage > 0.5


def test_breathing_or_blinking_beside_a_static_domain_is_not_coexistence():
    """Cells swept by a breathing static domain's edges, or a domain blinking in place, are not moving domains."""
    width = 0.8 + 0.6 * np.sin(2 * np.pi * T / 2.5)
    breathing = np.stack([0.5 + bump(5.0, width=w, height=3.0)[0] for w in width])
    f = feats(breathing)
    assert f.n_static_domains == 1 and f.transient_fraction >= THRESHOLDS.transient_fraction
    assert not f.moving_domains and classify(f).phase == "oscillatory"
    blink = (0.5 + bump(2.0, width=0.6, height=3.0)
             + (1.5 + 1.5 * np.sin(2 * np.pi * T / 2.5))[:, None] * bump(7.0, height=1.0))
    f = feats(blink)
    assert f.n_static_domains == 1 and f.free_width > 0 and not f.moving_domains
    assert classify(f).phase == "oscillatory"


def test_irregular_field_is_chaotic_only_with_an_exponent_beyond_its_error_bar_and_the_floor(rng):
    rho = 5.0 + rng.standard_normal((T.size, N))
    f = feats(rho)
    assert classify(f).phase == "irregular" and f.period is None
    lyap = {"exponent": 0.2, "stderr": 0.05, "t_align": 10.0, "t_average": 150.0}
    assert (classify(f, lyapunov=lyap).phase, classify(f, lyapunov=lyap).rule) == ("chaotic", 4)
    within_bar = dict(lyap, exponent=0.08)  # 0.08 < 2 x 0.05
    c = classify(f, lyapunov=within_bar)
    assert c.phase == "irregular" and "not beyond its error bar" in c.notes[-1]
    below_floor = dict(lyap, exponent=0.012, stderr=0.001)  # beyond 2 errors, below ln(16)/150 = 0.0185
    assert classify(f, lyapunov=below_floor).phase == "irregular"
    untrusted = dict(lyap, trustworthy=False, convergence_reasons=["too few independent samples"])
    c = classify(f, lyapunov=untrusted)  # beyond the bar and the floor: the note names the distrust instead
    assert c.phase == "irregular" and "beyond its error bar and the floor, but the error bar is not trustworthy" \
        in c.notes[-1]


def test_linear_growth_floor_is_the_exponent_of_a_linearly_growing_vector():
    t_align, t_avg, tau = 10.0, 150.0, 0.1
    t = t_align + tau * np.arange(int(t_avg / tau) + 1)
    local = np.log(t[1:] / t[:-1]) / tau  # log |v| = log t: QR interval by QR interval
    assert local.mean() == pytest.approx(linear_growth_floor(t_align, t_avg), rel=1e-12)
    assert linear_growth_floor(10.0, 150.0) == pytest.approx(math.log(16.0) / 150.0)
    chaotic, text = lyapunov_verdict(0.1, 0.04, 10.0, 200.0)
    assert chaotic and "linear-growth floor" in text
    with pytest.raises(DataError):
        linear_growth_floor(0.0, 100.0)


def test_failure_is_a_collapse_and_failed_points_are_sorted():
    c = classify(None, failure="rho stopped being finite at t=0.9")
    assert (c.phase, c.rule) == ("contractile collapse", 1)
    assert failed_phase("failed: rho stopped being finite at t=1") == "contractile collapse"
    assert failed_phase("failed: KilledWorker: worker died") == "failed"


@pytest.mark.parametrize("fields, times, fragment", [
    ([np.ones((2, N))], T[:2], "at least 3 frames"),
    ([np.full((T.size, N), np.nan)], T, "NaN"),
    ([np.ones((T.size, N))], T ** 2, "constant interval"),
    ([np.ones((T.size, N)), np.ones((T.size, N + 1))], T, "same shape"),
])
def test_bad_fields_raise_data_error(fields, times, fragment):
    with pytest.raises(DataError, match=fragment):
        pattern_features(fields, times, L)


# --- the named scenes (short runs) ---------------------------------------------------------------------------

def test_wavetrain_scene_is_a_wavetrain():
    res = measure_phase("wavetrain", t_total=30.0, t_window=5.0)
    assert res.phase == "wavetrain", res.reason
    f = res.features
    assert f["symmetry"] == 2 and abs(f["speed"]) == pytest.approx(3.11, abs=0.05) and f["shape_residual"] < 1e-2
    assert res.lyapunov is None  # a rigid state needs no spectrum


def test_under_resolved_pulse_is_a_blinking_peak_not_a_travelling_pulse():
    """What the pulse parameters give at n = 128, second order, dt = 1e-3 (the scene's first numerics): no pulse.

    The myosin peak appears, travels and fades again with a period of about
    1.5 in a co-moving frame (the "blinking peak" of docs/phase-diagrams.md), so the
    shape residual is of order one and the class is oscillatory (the
    spectrum is skipped here for time; the benchmark's
    ``exponents = 1, T = 150`` run gave lambda1 = 0.013 +- 0.008, below the
    linear-growth floor 0.018: not chaotic). The next test shows that the
    paper's resolution gives the constant pulse.
    """
    res = measure_phase("pulse", {"n": 128, "order": 2}, dt=1e-3, t_total=40.0, t_window=10.0, exponents=0)
    f = res.features
    assert (res.phase, res.rule) == ("oscillatory", 6), res.reason
    assert f["shape_residual"] > 0.5 and f["period"] == pytest.approx(1.5, abs=0.2) and f["n_domains"] == 1


def test_pulse_scene_is_a_travelling_pulse():
    """The scene at the paper's resolution (n = 256, fourth order, dt = 5e-4; the paper: 256 modes,
    dt 5e-4): one pulse of constant shape and speed."""
    res = measure_phase("pulse", t_total=20.0, t_window=4.0, exponents=0)
    f = res.features
    assert res.phase == "travelling pulse", res.reason
    assert abs(f["speed"]) == pytest.approx(5.62, abs=0.05) and f["n_domains"] == 1
    assert f["shape_residual"] < THRESHOLDS.shape and f["position_rms_cells"] < 0.2


def test_kymchaos_state_is_chaotic_only_with_trusted_error_bars():
    """From the chaotic state of data_samples/ (order 4, n = 256): lambda1 > 2 errors and the floor, but T = 200.

    dt = 4e-3 (twice the scene's step; lambda1 0.106 there against 0.093 at
    2e-3 over T = 150, within the error bars) and T = 200 keep this under a
    minute. lambda1's local exponents decorrelate over about 20 time units,
    so T = 200 holds only about 10 independent stretches: the convergence
    diagnostics do not trust the error bar and rule 4 does not call it
    chaotic (it did before they existed); the reason says so.
    """
    state = np.load(ROOT / "data_samples" / "kymchaos_state.npy")
    res = measure_phase("kymchaos", initial_state=state, dt=4e-3, t_total=10.0, t_window=10.0, t_spectrum=200.0)
    lyap = res.lyapunov
    assert lyap["exponent"] > 2 * lyap["stderr"] and lyap["exponent"] > linear_growth_floor(10.0, 200.0)
    assert lyap["trustworthy"] is False and any("independent samples" in r for r in lyap["convergence_reasons"])
    assert res.phase != "chaotic" and "error bar not trustworthy" in res.reason


def test_runaway_compression_is_a_collapse_class_not_a_crash():
    res = measure_phase("pulse", {"B": 2.0, "zeta1": 17.0, "n": 128, "order": 2}, dt=1e-3, t_total=5.0, t_window=1.0)
    assert (res.phase, res.rule) == ("contractile collapse", 1)
    assert "stopped being finite" in res.failure and res.collapse["stage"] == "simulation"
    assert res.collapse["eps_min"] < -10 and res.collapse["rho_max"] > 100  # compression ran away first


# --- the command on the sweep machinery ----------------------------------------------------------------------

def test_cli_phase_diagram_classifies_resumes_and_plots(tmp_path, capsys):
    """segregated at zeta1 = 0.5 (linearly stable) and 3 (the scene): homogeneous and segregated."""
    out, png = tmp_path / "pd.h5", tmp_path / "pd.png"
    args = ["phase-diagram", "segregated", "--vary", "zeta1=0.5,3", "--t-total", "60", "--t-window", "5",
            "--workers", "1", "--out", str(out), "--json", "--quiet"]
    assert cli.main(args + ["--plot", str(png)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [p["phase"] for p in d["points"]] == ["homogeneous", "segregated"], d["points"]
    assert d["counts"] == {"homogeneous": 1, "segregated": 1} and d["computed"] == 2
    assert png.stat().st_size > 1000
    with h5py.File(out, "r") as f:
        g = f["zeta1=3"]
        assert g.attrs["phase"] == "segregated" and g.attrs["status"] == "complete"
        info = json.loads(g.attrs["phase_json"])
        assert info["rule"] == 3 and info["features"]["shape_residual"] < 0.05  # 0.01: settled by t = 55
        assert g["rho"].shape == (101, 128) and g["t"][0] == pytest.approx(55.0)
    assert cli.main(args) == 0  # a rerun skips every point
    again = json.loads(capsys.readouterr().out)
    assert (again["computed"], again["skipped"]) == (0, 2)
    assert [p["phase"] for p in again["points"]] == ["homogeneous", "segregated"]


@pytest.mark.parametrize("extra, fragment", [
    (["--vary", "zeta1=1,2", "--t-total", "5", "--t-window", "10"], "longer than the run"),
    (["--vary", "nope=1,2"], "cannot vary 'nope'"),
    (["--vary", "zeta1=1,2", "--exponents", "-1"], "non-negative integer"),
    (["--vary", "zeta1=1", "--vary", "B=1", "--vary", "k=1", "--plot", "x.png"], "one or two varied"),
])
def test_cli_user_errors_exit_2_with_one_line(extra, fragment, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["phase-diagram", "segregated", "--out", "x.h5"] + extra) == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err and "\n" not in err and not (tmp_path / "x.h5").exists()


def test_cli_refuses_a_system_without_fields(tmp_path, capsys):
    assert cli.main(["phase-diagram", "lorenz63", "--vary", "rho=28,30", "--out", str(tmp_path / "x.h5")]) == 2
    assert "elastomer fields" in capsys.readouterr().err


# --- seeds: the cells of a diagram ---------------------------------------------------------------------------

def _point(zeta1, seed, phase, lambda1=None, speed=None, stderr=0.01):
    return {"group": f"zeta1={zeta1},seed={seed}", "values": {"zeta1": zeta1, "seed": seed}, "phase": phase,
            "seed": seed, "lambda1": lambda1, "lambda1_stderr": None if lambda1 is None else stderr, "speed": speed}


def test_seeds_of_a_cell_combine_agree_or_multistable_and_failed_seeds_do_not_vote():
    assert combine_seeds(["wavetrain", "wavetrain"]) == "wavetrain"
    assert combine_seeds(["segregated", "coexistence"]) == MULTISTABLE
    assert combine_seeds(["failed", "travelling pulse"]) == "travelling pulse"
    assert combine_seeds(["failed", PENDING]) == "failed" and combine_seeds([PENDING, PENDING]) == PENDING
    points = [_point(2.0, 0, "segregated"), _point(2.0, 1, "segregated"),
              _point(4.0, 0, "oscillatory", 0.01, speed=-1.5), _point(4.0, 1, "chaotic", 0.05, speed=2.0, stderr=0.02),
              _point(6.0, 0, "failed"), _point(6.0, 1, "travelling pulse", speed=5.6)]
    dia = PhaseDiagram("pulse", "x.h5", {"zeta1": [2.0, 4.0, 6.0], "seed": [0, 1]}, points)
    cells = dia.cells()
    assert [c["values"] for c in cells] == [{"zeta1": 2.0}, {"zeta1": 4.0}, {"zeta1": 6.0}]
    assert [c["phase"] for c in cells] == ["segregated", MULTISTABLE, "travelling pulse"]
    assert cells[1]["phases"] == ["oscillatory", "chaotic"] and cells[1]["seeds"] == [0, 1]
    # the largest exponent (the second seed's, with its error); the first seed's speed
    assert cells[1]["lambda1"] == 0.05 and cells[1]["lambda1_stderr"] == 0.02 and cells[1]["speed"] == -1.5
    assert [c["complete"] for c in cells] == [True, True, False]
    d = dia.to_dict()
    assert d["n_cells"] == 3 and d["cell_counts"] == {"segregated": 1, MULTISTABLE: 1, "travelling pulse": 1}
    cd = dia.cell_diagram()
    assert cd.vary == {"zeta1": [2.0, 4.0, 6.0]} and list(cd.grid()) == ["segregated", MULTISTABLE,
                                                                         "travelling pulse"]


def test_cli_two_seeds_per_point_are_kept_in_the_file_and_combined_per_cell(tmp_path, capsys):
    """A linearly stable point (zeta1 = 0.5) from two seeds: both homogeneous, one cell; a stored diagram of a
    larger grid from the same file has the rest pending."""
    out, png = tmp_path / "pd.h5", tmp_path / "pd.png"
    args = ["phase-diagram", "segregated", "--vary", "zeta1=0.5", "--vary", "seed=0,1", "--set", "n=32",
            "--t-total", "20", "--t-window", "1", "--exponents", "0", "--workers", "1", "--out", str(out), "--quiet"]
    assert cli.main(args + ["--json", "--plot", str(png)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [(p["group"], p["seed"], p["phase"]) for p in d["points"]] == [
        ("zeta1=0.5,seed=0", 0, "homogeneous"), ("zeta1=0.5,seed=1", 1, "homogeneous")], d["points"]
    (cell,) = d["cells"]
    assert cell["values"] == {"zeta1": 0.5} and cell["phase"] == "homogeneous" and cell["seeds"] == [0, 1]
    assert cell["complete"] and d["cell_counts"] == {"homogeneous": 1} and png.stat().st_size > 1000
    with h5py.File(out, "r") as f:
        first = [f[f"zeta1=0.5,seed={s}"]["rho"][0] for s in (0, 1)]
        assert [json.loads(f[f"zeta1=0.5,seed={s}"].attrs["phase_json"])["numerics"]["seed"] for s in (0, 1)] == [0, 1]
    assert not np.allclose(first[0], first[1], rtol=0, atol=0)  # the seeds gave different noise
    assert cli.main(args) == 0  # the table names the cells
    assert "cells (seeds 0, 1 combined): 1: homogeneous 1" in capsys.readouterr().out
    partial = stored_diagram(out, "segregated", {"zeta1": [0.5, 3.0], "seed": [0, 1]})
    assert [p["phase"] for p in partial.points] == ["homogeneous", "homogeneous", PENDING, PENDING]
    assert partial.computed == 2 and [c["phase"] for c in partial.cells()] == ["homogeneous", PENDING]
    # points are found by their values, exactly: 0.5 + 1e-13 is another point (pending), though it agrees with
    # 0.5 in the 12 digits of a group name; without a grid, the one the file records (of the last run)
    near = stored_diagram(out, "segregated", {"zeta1": [0.5000000000001], "seed": [0, 1]})
    assert [p["phase"] for p in near.points] == [PENDING, PENDING] and near.points[0]["group"] == \
        "zeta1=0.5000000000001,seed=0"
    recorded = stored_diagram(out, "segregated")
    assert recorded.vary == {"zeta1": [0.5], "seed": [0, 1]} and recorded.computed == 2
