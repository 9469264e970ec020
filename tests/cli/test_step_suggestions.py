"""What a blown-up simulation suggests (issue 14, section 4 items 13 and 14): a step that was checked, or that
no step would help, never an absurd step.

The runs share kernels with other tests (kymchaos at n = 256 with rk4: test_scenes_cli; n = 64 with imex, with
and without viscosity: tests/cli/test_cli.py, tests/solvers/test_hard_cases.py).
"""

from __future__ import annotations

import re

import pytest

from stchaos.cli import main


def _fail(capsys, *argv) -> str:
    assert main(["simulate", *argv, "--quiet"]) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert out == "" and len(lines) == 1 and "Traceback" not in err
    return lines[0]


def test_the_suggested_step_is_checked_and_passes_where_the_run_failed(tmp_path, capsys):
    """rk4 at dt = 1e-3 blows up in kymchaos; the step the message names passes that stretch when run from the
    last saved frame (a run of its own, through the command line)."""
    out = tmp_path / "blow.h5"
    line = _fail(capsys, "kymchaos", "--scheme", "rk4", "--dt", "1e-3", "--t-total", "10", "--out", str(out))
    m = re.search(r"--dt (\S+) passes that point: checked from t=(\S+) to t=(\S+?),", line)
    assert m, line
    dt, t_start, t_end = (float(v) for v in m.groups())
    assert dt < 1e-3 and "beyond the check it is an estimate" in line and "from the model's stable-step" in line
    t_fail = float(line.split("stopped being finite at t=")[1].split()[0])
    assert t_start < t_fail < t_end
    span = t_end - t_start  # one frame (whole steps of dt) over the checked stretch, from its first frame
    assert main(["simulate", "kymchaos", "--scheme", "rk4", "--dt", f"{dt:g}", "--initial", str(out),
                 "--t-total", f"{1.001 * span:.12g}", "--save-every", f"{span:.12g}", "--out",
                 str(tmp_path / "again.h5"), "--quiet"]) == 0


def test_a_runaway_gets_no_absurd_step(tmp_path, capsys):
    """zeta1 = 30: the fields run away whatever the step; the model's estimate (about 1e-142) is no remedy."""
    line = _fail(capsys, "kymchaos", "--set", "n=64", "--set", "zeta1=30", "--t-total", "5",
                 "--out", str(tmp_path / "z.h5"))
    assert "no step size would help" in line and "change the parameters" in line
    assert not re.search(r"--dt \d", line.split("no step size would help")[1])  # no step is suggested


def test_an_ill_posed_variant_is_named_as_such(tmp_path, capsys):
    """Without viscosity the active stress makes short waves grow ~ q^2 (docs/model.md's M(q) with h = q^2)."""
    line = _fail(capsys, "kymchaos", "--set", "n=64", "--set", "viscosity=false", "--t-total", "5",
                 "--out", str(tmp_path / "v.h5"))
    assert "no step size would help: the model is ill-posed at the last finite state" in line


def test_ill_posed_cells_follow_the_principal_symbol():
    """The check against docs/model.md's M(q) at the homogeneous state: with h = q^2 (no viscosity) the q^2 part of
    M grows when B' < 0 (diffusion on) or when the advected active stress beats it; with viscosity never."""
    import numpy as np

    from stchaos.elastomer.linear_stability import coefficients, matrix_entries
    from stchaos.models.scenes import load_scene
    from stchaos.models.systems.elastomer import ill_posed_cells

    for zeta1 in (0.5, 1.0, 2.0, 4.25):
        system = load_scene("kymchaos", {"viscosity": False, "zeta1": zeta1, "n": 32}).system
        v = system.values
        y = np.concatenate([np.zeros(32), np.full(32, 1 / v["k"])])  # the homogeneous state
        m = np.array([e.item() for e in matrix_entries(coefficients(v), 1e8)]).reshape(2, 2) / 1e8
        grows = np.linalg.eigvals(m).real.max() > 1e-9
        cells = ill_posed_cells(v, y)
        assert cells.all() == grows and cells.any() == grows
        assert (system.stable_step(y) == 0.0) == grows
    with_viscosity = load_scene("kymchaos", {"n": 32}).system
    y = np.concatenate([np.zeros(32), np.full(32, 5.0)])
    assert not ill_posed_cells(with_viscosity.values, y).any() and with_viscosity.stable_step(y) > 0
