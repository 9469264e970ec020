"""Long runs survive interruption: SIGKILL mid-run, resume, same exponents as an uninterrupted run."""

import json
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

import stchaos.run.spectrum as api

ARGS = ["lorenz63", "--t-total", "20000", "--t-transient", "50", "--t-align", "20", "--seed", "3"]


def _checkpoint_phase(path):
    try:
        with h5py.File(path, "r") as f:
            g = f.get("checkpoint")
            return None if g is None else (str(g.attrs["phase"]), int(g.attrs["done"]))
    except OSError:
        return None  # being replaced right now


def test_killed_spectrum_resumes_to_the_uninterrupted_result(tmp_path):
    out = tmp_path / "run.h5"
    proc = subprocess.Popen([sys.executable, "-m", "stchaos", "spectrum", *ARGS, "--out", str(out),
                             "--checkpoint-every", "0.001", "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    seen = None
    while time.time() < deadline and proc.poll() is None:
        seen = _checkpoint_phase(out)
        if seen and seen[0] == "average" and seen[1] > 20000:
            break
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    phase = _checkpoint_phase(out)
    assert phase is not None and phase[0] == "average" and 0 < phase[1] < 200000, phase  # killed mid-average
    resumed = subprocess.run([sys.executable, "-m", "stchaos", "spectrum", "--resume", str(out), "--json", "--quiet"],
                             capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    got = json.loads(resumed.stdout)
    ref = api.lyapunov_spectrum("lorenz63", t_total=20000, t_transient=50, t_align=20, seed=3)
    np.testing.assert_allclose(got["exponents"], ref.exponents, rtol=1e-12, atol=1e-14)
    with h5py.File(out, "r") as f:
        assert f.attrs["status"] == "complete" and f["local_exponents"].shape == (200000, 3)


def test_resume_errors(tmp_path):
    done = tmp_path / "done.h5"
    assert subprocess.run([sys.executable, "-m", "stchaos", "spectrum", "henon", "--t-total", "1000",
                           "--out", str(done), "--quiet"], capture_output=True).returncode == 0
    proc = subprocess.run([sys.executable, "-m", "stchaos", "spectrum", "--resume", str(done)],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "no checkpoint" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    proc = subprocess.run([sys.executable, "-m", "stchaos", "spectrum", "henon", "--resume", str(done)],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "give no SYSTEM" in proc.stderr
