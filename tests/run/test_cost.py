"""`stchaos cost`: knob parsing, the Pareto front, the reference, the JSON table."""

import json

import numpy as np

import pytest

from stchaos.cli import main
from stchaos.plots.cost import plot_cost
from stchaos.cli.parsing import parse_knob
from stchaos.run.cost import accuracy_cost, digits, pareto_front


def test_parse_knob():
    assert parse_knob("dt=0.01,0.005") == ("dt", [0.01, 0.005])
    assert parse_knob("n=64,128") == ("n", [64, 128])
    assert parse_knob("scheme=rk4,etdrk4") == ("scheme", ["rk4", "etdrk4"])
    with pytest.raises(ValueError, match="NAME=V1"):
        parse_knob("dt")


def test_pareto_front():
    errors = [1.0, 0.5, 0.5, 0.1, 2.0]
    times = [1.0, 2.0, 3.0, 10.0, 0.5]
    assert pareto_front(errors, times) == [True, True, False, True, True]


def test_digits():
    assert digits(0.001, 1.0) == pytest.approx(3.0)


def test_cost_table_against_a_loaded_reference(tmp_path):
    ref = tmp_path / "ref.json"
    ref.write_text(json.dumps({"exponents": [0.9056, 0.0, -14.5723]}))  # Sprott (docs/references.md)
    d = accuracy_cost("lorenz63", knobs={"dt": [0.02, 0.01], "t_total": [200.0, 400.0]}, reference=str(ref),
                      t_total=200.0, leading=3)
    assert [r["knob"] for r in d["rows"]] == ["dt", "dt", "t_total", "t_total"]
    assert all(r["error"] < 0.2 and r["wall_s"] > 0 for r in d["rows"])
    assert any(r["pareto"] for r in d["rows"])
    # the error is the largest deviation of the three leading exponents from the reference
    r = d["rows"][0]
    assert r["error"] == pytest.approx(max(abs(a - b) for a, b in zip(r["exponents"], [0.9056, 0.0, -14.5723])))


def test_cli_auto_reference_json(tmp_path, capsys):
    plot = tmp_path / "cost.png"
    assert main(["cost", "henon", "--knob", "t_total=1000,4000", "--t-total", "1000", "--json",
                 "--plot", str(plot), "--quiet"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["reference"]["settings"]["t_total"] == 4000 and "seed 1" in d["reference"]["check"]
    assert len(d["rows"]) == 2 and plot.stat().st_size > 5000


@pytest.mark.parametrize("args,fragment", [
    (["cost", "lorenz63", "--knob", "dt"], "NAME=V1"),
    (["cost", "lorenz63", "--knob", "rho=20,28"], "finest"),
    (["cost", "lorenz63", "--knob", "dt=0.01", "--reference", "/nonexistent.json"], "does not exist"),
])
def test_user_errors(args, fragment, capsys):
    assert main(args) == 2
    assert fragment in capsys.readouterr().err


def test_a_setting_that_blows_up_is_a_row_not_the_end(tmp_path):
    ref = tmp_path / "ref.json"
    ref.write_text(json.dumps({"exponents": [0.9056]}))  # Sprott (docs/references.md)
    # RK4 at dt 0.5 leaves Lorenz-63's attractor for infinity within a few steps
    d = accuracy_cost("lorenz63", knobs={"dt": [0.01, 0.5]}, reference=str(ref), t_total=100.0)
    good, bad = d["rows"]
    assert good["status"] == "complete" and good["error"] < 0.2 and good["pareto"]
    assert bad["status"].startswith("failed") and bad["error"] is None and not bad["pareto"]
    plot_cost(d, tmp_path / "cost.png")


def test_qr_time_of_a_scene_has_a_finest_value():
    from stchaos.run.cost import _finest

    assert _finest("qr_time", [0.5, 0.1, 0.2]) == 0.1


def test_runs_start_from_a_given_state_remapped_to_each_grid(tmp_path):
    """--initial: every run starts from the given state; the n knob gets it remapped to its grid."""
    from stchaos.models.targets import resolve_target

    ref = tmp_path / "ref.json"
    ref.write_text(json.dumps({"exponents": [0.048]}))  # KS L = 22 (docs/references.md)
    system = resolve_target("ks", {"length": 22.0, "n": 64}).system
    y0 = system.initial_state(np.random.default_rng(0))
    d = accuracy_cost("ks", {"length": 22.0, "n": 64}, knobs={"n": [32, 64]}, reference=str(ref),
                      initial_state=y0, t_total=20.0, t_transient=0.0, t_align=5.0)
    assert [r["status"] for r in d["rows"]] == ["complete", "complete"]
    assert all(np.isfinite(r["exponents"][0]) for r in d["rows"])
