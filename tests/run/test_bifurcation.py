"""Bifurcation diagrams: ranges, maxima, stability crossings, runaways, maps, the CLI contract."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from stchaos.cli.parsing import parse_range, value_range
from stchaos.run.bifurcation import bifurcation_diagram, count_distinct, local_maxima, stability_crossings
from stchaos.cli import main
from stchaos.errors import InputError
from stchaos.models.systems import SYSTEMS

JSON_KEYS = {"system", "parameter", "values", "maxima", "max_exponent", "max_exponent_stderr", "hopf",
             "runaway", "wall_s", "observable", "status", "n_distinct_maxima"}


def test_value_range_includes_stop_and_rejects_bad_steps():
    assert parse_range("zeta1=9:10:0.25")[0] == "zeta1"
    np.testing.assert_allclose(parse_range("zeta1=9:10:0.25")[1], [9, 9.25, 9.5, 9.75, 10])
    np.testing.assert_allclose(value_range(0.1, 0.3, 0.1), [0.1, 0.2, 0.3])  # float steps: stop still included
    assert value_range(2.0, 2.0, 1.0).tolist() == [2.0]
    for bad in ("zeta1=1:2", "zeta1", "=1:2:1", "zeta1=a:2:1", "zeta1=1:2:0", "zeta1=1:2:-1", "zeta1=2:1:0.5",
                "zeta1=1:inf:1"):
        with pytest.raises(InputError):
            parse_range(bad)


def test_local_maxima_are_accurate_between_samples():
    """A sinusoid sampled 20 times a period at an arbitrary phase: quartic refinement
    recovers the amplitude to 2e-4 (parabola alone: ~2e-3), never below a sample."""
    t = np.arange(4000) / 20.0
    x = 0.9 * np.sin(2 * np.pi * 1.0137 * t + 0.3)
    peaks = local_maxima(x)
    assert peaks.size == pytest.approx(4000 / 20 * 1.0137, abs=2)
    assert np.max(np.abs(peaks - 0.9)) < 2e-4
    assert local_maxima(np.linspace(0, 1, 50)).size == 0  # monotone: no maximum


def test_count_distinct_clusters():
    assert count_distinct(np.array([1.0, 1.0 + 1e-6, 0.5, 0.5 - 1e-6]), scale=1.0) == 2
    assert count_distinct(np.linspace(0, 1, 50), scale=1.0) == 50
    assert count_distinct(np.empty(0), scale=1.0) == 0


def test_real_crossing_of_lorenz63_origin_at_rho_1():
    """Lorenz-63's origin loses stability through a real eigenvalue exactly at rho = 1
    (lambda^2 + (sigma + 1) lambda + sigma (1 - rho) = 0): not a Hopf point."""
    hopf, real, leading = stability_crossings(SYSTEMS["lorenz63"], {}, "rho", np.arange(0.0, 2.01, 0.5))
    assert hopf == []
    assert len(real) == 1 and real[0]["value"] == pytest.approx(1.0, abs=1e-9)
    assert real[0]["direction"] == "loses stability"
    assert leading[0] < 0 < leading[-1]


def test_henon_orbit_diagram_fixed_point_then_period_two():
    """Henon, b = 0.3: the fixed point is stable for a < 3 (1 - b)^2 / 4 = 0.3675 and
    period 2 follows (up to a = 0.9125); a map's diagram records iterates, no Hopf analysis."""
    res = bifurcation_diagram("henon", "a", [0.2, 0.6], n_initial=2, t_transient=500, t_record=50, t_lyapunov=0)
    assert not res.origin_fixed_point and res.hopf == []
    low, high = res.orbits
    assert all(o.status == "fixed point" for o in low)
    assert all(o.status == "oscillation" and o.n_distinct == 2 for o in high)


def test_runaway_is_reported_not_written_as_nan():
    """galerkin2 at zeta1 = 20 from O(1) initial states blows up within t = 0.1."""
    res = bifurcation_diagram("galerkin2", "zeta1", [20.0], n_initial=2, init_scale=10.0, t_transient=2.0,
                              t_record=0.5, t_lyapunov=1.0)
    assert res.runaway.tolist() == [True]
    assert all(o.status == "runaway" and "transient" in o.detail for o in res.orbits[0])
    d = res.to_dict()
    json.dumps(d, allow_nan=False)  # no NaN anywhere
    assert d["max_exponent"] == [None] and d["maxima"] == [[]]


def test_threshold_runaway_and_user_errors():
    res = bifurcation_diagram("lorenz63", "rho", [28.0], n_initial=1, t_transient=1.0, t_record=1.0,
                              t_lyapunov=0.0, runaway_threshold=5.0)
    assert res.runaway.tolist() == [True] and "exceeded 5" in res.orbits[0][0].detail
    with pytest.raises(InputError, match="unknown parameter"):
        bifurcation_diagram("lorenz63", "nosuch", [1.0])
    with pytest.raises(InputError, match="unknown observable"):
        bifurcation_diagram("lorenz63", "rho", [1.0], observable="w")
    with pytest.raises(InputError, match="cannot also be set"):
        bifurcation_diagram("lorenz63", "rho", [1.0], params={"rho": 2})
    with pytest.raises(InputError, match="unknown system"):
        bifurcation_diagram("nosuch", "rho", [1.0])


def test_cli_json_contract_and_plot(tmp_path, capsys):
    png = tmp_path / "g1.png"
    assert main(["bifurcation", "galerkin1", "--vary", "zeta1=9:9.5:0.5", "--t-transient", "10", "--t-record", "1",
                 "--t-lyapunov", "2", "--n-initial", "2", "--observable", "rho1", "--json", "--plot", str(png)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert JSON_KEYS <= set(d)
    assert d["system"] == "galerkin1" and d["parameter"] == "zeta1" and d["observable"] == "rho1"
    assert d["values"] == [9.0, 9.5] and d["runaway"] == [False, False]
    assert d["maxima"][0] == [] and len(d["maxima"][1]) > 10
    assert d["max_exponent"][0] < -1 and abs(d["max_exponent"][1]) < 0.5  # stable focus; limit cycle (zero)
    assert len(d["hopf"]) == 1 and 9.0 < d["hopf"][0]["value"] < 9.5
    assert d["hopf"][0]["period"] == pytest.approx(2 * math.pi / 79.8, rel=0.01)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_human_readable(capsys):
    assert main(["bifurcation", "galerkin1", "--vary", "zeta1=9:9.5:0.5", "--t-transient", "2", "--t-record", "0.5",
                 "--t-lyapunov", "0", "--n-initial", "1"]) == 0
    text = capsys.readouterr().out
    assert "Hopf point of the origin: zeta1 = 9.27" in text and "period at onset" in text


@pytest.mark.parametrize("args,fragment", [
    (["--vary", "zeta1=1:2"], "NAME=START:STOP:STEP"),
    (["--vary", "zeta1=1:2:0"], "STEP must be positive"),
    (["--vary", "nosuch=1:2:1"], "unknown parameter"),
    (["--vary", "zeta1=1:2:1", "--observable", "w"], "unknown observable"),
    (["--vary", "zeta1=1:2:1", "--set", "B"], "NAME=VALUE"),
    (["--vary", "zeta1=1:2:1", "--plot", "x.pdf"], "PNG"),
    (["--vary", "zeta1=1:2:1", "--t-record", "-1"], "t-record"),
])
def test_cli_user_errors_exit_2_with_one_line(args, fragment):
    proc = subprocess.run([sys.executable, "-m", "stchaos", "bifurcation", "galerkin1", *args],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and "Traceback" not in proc.stderr
    assert proc.stdout == ""
