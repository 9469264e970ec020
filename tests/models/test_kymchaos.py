"""kymchaos is chaotic at the scene's converged resolution (order 4, n = 256).

Starts from data_samples/kymchaos_state.npy, the state at t = 1100 of
`stchaos simulate kymchaos` (seed 0), past the merging of domains after which
the dynamics is chaotic (docs/model.md, "Where it gets hard").
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

STATE = Path(__file__).resolve().parents[2] / "data_samples" / "kymchaos_state.npy"


@pytest.mark.slow
def test_kymchaos_largest_exponent_positive_and_symmetry_exponents_near_zero():
    proc = subprocess.run([sys.executable, "-m", "stchaos", "spectrum", "kymchaos", "--initial", str(STATE),
                           "--exponents", "4", "--t-transient", "0", "--t-align", "20", "--t-total", "300",
                           "--json", "--quiet"], capture_output=True, text=True, timeout=1500)
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    lam, err = np.array(d["exponents"]), np.array(d["stderr"])
    assert d["n_positive"] >= 1 and lam[0] > 2 * err[0]
    # time translation, space translation and the conserved mean strain give three exact zeros
    assert np.all(np.abs(lam[1:4]) < 3 * err[1:4] + 0.01), (lam, err)
