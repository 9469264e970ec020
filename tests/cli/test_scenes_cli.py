"""Scenes, `stchaos simulate` and `stchaos plot`: files written as the run goes, clear failures."""

import json
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from stchaos.cli import main
from stchaos.models.scenes import load_scene, scene_names

NAMED = {"kymchaos", "pulse", "wavetrain", "segregated", "simplified"}


def _run(*args, **kw):
    return subprocess.run([sys.executable, "-m", "stchaos", *args], capture_output=True, text=True, **kw)


def test_named_scenes_load_with_their_effects():
    assert NAMED <= set(scene_names())
    for name in NAMED:
        scene = load_scene(name)
        assert scene.system.name == "elastomer" and scene.description
    assert load_scene("simplified").system.values["mesh_feedback"] is False
    k = load_scene("kymchaos")
    assert (k.system.values["B"], k.system.values["zeta1"], k.system.values["alpha"], k.system.values["length"]) == (2.0, 4.25, 3.0, 30.0)


def test_overrides_and_user_scene_file(tmp_path):
    scene = load_scene("kymchaos", {"n": "64", "dt": "0.001", "viscosity": "false"})
    assert scene.system.values["n"] == 64 and scene.numerics["dt"] == 0.001
    assert scene.system.values["viscosity"] is False
    path = tmp_path / "mine.toml"
    path.write_text('description = "mine"\nsystem = "elastomer"\n[parameters]\nn = 32\nlength = 8.0\n'
                    '[numerics]\ndt = 0.002\nt_total = 1.0\nsave_every = 0.5\n')
    mine = load_scene(str(path))
    assert mine.name == "mine" and mine.system.values["n"] == 32
    with pytest.raises(ValueError, match="unknown entry 'nosuch'"):
        load_scene("pulse", {"nosuch": 1})
    with pytest.raises(ValueError, match="does not exist"):
        load_scene(str(tmp_path / "missing.toml"))


def test_scenes_listing(capsys):
    assert main(["scenes"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in NAMED)


def test_simulate_writes_fields_and_plot_draws_them(tmp_path, capsys):
    out = tmp_path / "run.h5"
    assert main(["simulate", "segregated", "--set", "n=32", "--t-total", "2", "--save-every", "0.5",
                 "--out", str(out), "--json", "--quiet"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "complete" and summary["n_frames"] == 5
    with h5py.File(out, "r") as f:
        assert f.attrs["kind"] == "simulation" and f.attrs["scene"] == "segregated"
        assert f["eps"].shape == (5, 32) and f["rho"].shape == (5, 32)
        np.testing.assert_allclose(f["t"][()], [0, 0.5, 1.0, 1.5, 2.0])
        assert f["parameters"].attrs["zeta1"] == 3.0 and f.attrs["save_every"] == 0.5
        assert np.all(np.isfinite(f["rho"][()]))
    for kind in ("kymograph", "snapshot"):
        png = tmp_path / f"{kind}.png"
        assert main(["plot", str(out), "--kind", kind, "-o", str(png)]) == 0
        assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"


def test_forced_explicit_step_stops_with_time_field_and_step(tmp_path):
    """docs/model.md: RK4 at dt = 1e-3 blows up in kymchaos (L = 30, n = 256) at t of about 8."""
    out = tmp_path / "blow.h5"
    proc = _run("simulate", "kymchaos", "--scheme", "rk4", "--dt", "1e-3", "--t-total", "30",
                "--out", str(out), "--quiet", timeout=600)
    assert proc.returncode == 2, proc.stderr
    line = proc.stderr.strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in line
    assert "rho" in line and "t=" in line and "--dt" in line
    t_fail = float(line.split("t=")[1].split()[0])
    assert 2 < t_fail < 30
    with h5py.File(out, "r") as f:
        assert f.attrs["status"].startswith("failed")
        assert f["t"][-1] <= t_fail and np.all(np.isfinite(f["rho"][()]))


def test_killed_simulation_resumes_to_the_uninterrupted_frames(tmp_path):
    args = ["segregated", "--set", "n=32", "--t-total", "300", "--save-every", "0.5"]
    whole = tmp_path / "whole.h5"
    assert main(["simulate", *args, "--out", str(whole), "--quiet"]) == 0
    part = tmp_path / "part.h5"
    proc = subprocess.Popen([sys.executable, "-m", "stchaos", "simulate", *args, "--out", str(part),
                             "--checkpoint-every", "0.001", "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
        try:
            with h5py.File(part, "r") as f:
                if f["t"].shape[0] > 20:
                    break
        except (OSError, KeyError):
            pass
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    with h5py.File(part, "r") as f:
        killed_at = f["t"].shape[0]
    assert 20 < killed_at < 601
    assert main(["simulate", "--resume", str(part), "--quiet"]) == 0
    with h5py.File(whole) as a, h5py.File(part) as b:
        assert b.attrs["status"] == "complete"
        np.testing.assert_array_equal(a["t"][()], b["t"][()])
        np.testing.assert_allclose(a["rho"][()], b["rho"][()], rtol=1e-13, atol=1e-13)


def test_killed_run_leaves_a_readable_file(tmp_path):
    out = tmp_path / "killed.h5"
    proc = subprocess.Popen([sys.executable, "-m", "stchaos", "simulate", "kymchaos", "--set", "n=64",
                             "--t-total", "5000", "--save-every", "0.5", "--checkpoint-every", "0.001",
                             "--out", str(out), "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline:
        time.sleep(0.5)
        if out.exists():
            try:
                with h5py.File(out, "r") as f:
                    if f["t"].shape[0] >= 5:
                        break
            except OSError:
                pass  # being replaced right now: try again
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    with h5py.File(out, "r") as f:
        n = f["t"].shape[0]
        assert n >= 5 and f["rho"].shape == (n, 64) and np.all(np.isfinite(f["eps"][()]))
        assert f.attrs["status"] == "running"


@pytest.mark.parametrize("args,fragment", [
    (["simulate", "nosuch", "--out", "x.h5"], "neither a scene"),
    (["simulate", "pulse"], "--out"),
    (["simulate", "missing.toml", "--out", "x.h5"], "does not exist"),
    (["simulate", "pulse", "--set", "nosuch=1", "--out", "x.h5"], "unknown entry"),
    (["simulate", "pulse", "--set", "n=abc", "--out", "x.h5"], "integer"),
    (["simulate", "pulse", "--save-every", "-1", "--out", "x.h5"], "save-every"),
    (["simulate", "pulse", "--out", "/nonexistent/x.h5"], "does not exist"),
    (["plot", "/nonexistent.h5", "-o", "x.png"], "does not exist"),
])
def test_user_errors_exit_2_with_one_line(args, fragment, tmp_path):
    proc = _run(*args, cwd=tmp_path, timeout=300)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], proc.stderr


def test_continue_from_the_last_frame_of_a_simulation(tmp_path, capsys):
    first = tmp_path / "a.h5"
    assert main(["simulate", "segregated", "--set", "n=32", "--t-total", "4", "--save-every", "1",
                 "--out", str(first), "--quiet"]) == 0
    second = tmp_path / "b.h5"
    assert main(["simulate", "segregated", "--set", "n=32", "--t-total", "2", "--save-every", "1",
                 "--initial", str(first), "--out", str(second), "--quiet"]) == 0
    with h5py.File(first) as f, h5py.File(second) as g:
        np.testing.assert_array_equal(g["rho"][0], f["rho"][-1])
    capsys.readouterr()
    assert main(["spectrum", "segregated", "--set", "n=32", "--initial", str(first), "--exponents", "2",
                 "--t-transient", "0", "--t-align", "1", "--t-total", "2", "--json", "--quiet"]) == 0
    assert len(json.loads(capsys.readouterr().out)["exponents"]) == 2
    proc = _run("spectrum", "segregated", "--set", "n=16", "--initial", str(first), timeout=300)
    assert proc.returncode == 2 and "64 values" in proc.stderr


def test_short_simulation_needs_no_qr_intervals(tmp_path, capsys):
    """A simulation shorter than the 4 QR intervals a spectrum needs is a valid run (it used to be
    refused with the spectrum's message)."""
    out = tmp_path / "short.h5"
    assert main(["simulate", "lorenz63", "--t-total", "0.1", "--save-every", "0.01", "--out", str(out),
                 "--quiet"]) == 0
    with h5py.File(out) as f:
        assert f.attrs["status"] == "complete" and f["t"][-1] == pytest.approx(0.1)
    capsys.readouterr()
    assert main(["spectrum", "lorenz63", "--t-total", "0.1"]) == 2
    assert "shorter than 4 QR intervals" in capsys.readouterr().err


def test_a_grid_that_loses_resolution_is_flagged(tmp_path, capsys):
    """The kymchaos parameters at n = 64 (dx 0.47) run into grid-scale compression (|eps| in the
    hundreds by t = 40, negative myosin): the run is finite, so only the resolution check says
    that it is wrong; at the scene's n = 256 nothing is flagged (analysis.resolution)."""
    coarse = tmp_path / "coarse.h5"
    assert main(["simulate", "kymchaos", "--set", "n=64", "--t-total", "40", "--save-every", "1",
                 "--out", str(coarse), "--quiet", "--json"]) == 0
    captured = capsys.readouterr()
    warnings = [line for line in captured.err.splitlines() if "not resolved by the grid (n = 64)" in line]
    assert warnings and all("--set n=128" in line for line in warnings)
    summary = json.loads(captured.out)
    lost = [name for name, r in summary["resolution"].items() if r["lost_at"] is not None]
    assert lost and all(summary["resolution"][name]["worst"] > 0.05 for name in lost)
    with h5py.File(coarse) as f:
        assert json.loads(f.attrs["resolution_json"]) == summary["resolution"]
    fine = tmp_path / "fine.h5"
    assert main(["simulate", "kymchaos", "--t-total", "20", "--save-every", "1", "--out", str(fine),
                 "--quiet", "--json"]) == 0
    captured = capsys.readouterr()
    assert "not resolved" not in captured.err
    resolution = json.loads(captured.out)["resolution"]
    assert all(r["resolved_from"] is not None and r["lost_at"] is None and r["worst"] < 0.005
               for r in resolution.values())
