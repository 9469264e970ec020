"""`stchaos reproduce`: every file of the figure from one small run, and a readable summary."""

import json

from stchaos.cli import main

SCENE = """description = "small test scene"
system = "elastomer"
[parameters]
B = 2.0
zeta1 = 4.25
alpha = 3.0
length = 8.0
n = 32
[numerics]
dt = 0.004
save_every = 0.5
seed = 1
"""


def test_reproduce_writes_every_file_and_summary(tmp_path, capsys):
    scene = tmp_path / "small.toml"
    scene.write_text(SCENE)
    out = tmp_path / "figure"
    assert main(["reproduce", str(scene), "-o", str(out), "--t-total", "40", "--t-skip", "10", "--sizes", "1,2,4",
                 "--placements", "2", "--window-time", "8", "--exponents", "4", "--spectrum-time", "10",
                 "--quiet"]) == 0
    capsys.readouterr()
    expected = {"simulation.h5", "kymograph.png", "subsystems_data.png", "subsystems_tangent.png",
                "subsystems_tangent_rescaled.png", "spectrum.h5", "spectrum.png", "summary.json"}
    assert expected <= {p.name for p in out.iterdir()}
    summary = json.loads((out / "summary.json").read_text())
    for key in ("subsystems_data", "subsystems_tangent"):
        assert summary[key]["sizes"] == [1, 2, 4]
        assert len(summary[key]["n_positive"]["mean"]) == 3
    assert len(summary["spectrum"]["exponents"]) == 4
    # the tangent windows have 2 variables per site (eps and rho), the data windows 1 (rho)
    assert len(summary["subsystems_tangent"]["spectra"][2][0]) == 8
    assert len(summary["subsystems_data"]["spectra"][2][0]) == 4


def test_reproduce_rejects_a_transient_longer_than_the_run(tmp_path, capsys):
    scene = tmp_path / "small.toml"
    scene.write_text(SCENE)
    assert main(["reproduce", str(scene), "-o", str(tmp_path / "x"), "--t-total", "10", "--t-skip", "20"]) == 2
