"""The command line: JSON contract, HDF5 output, one-line errors with exit status 2."""

import json
import subprocess
import sys

import h5py
import numpy as np
import pytest

from stchaos import lyapunov_spectrum
from stchaos.cli import main
from stchaos.errors import InputError

JSON_KEYS = {"system", "parameters", "exponents", "stderr", "n_positive", "kaplan_yorke_dimension",
             "ks_entropy", "sum_check", "t_total", "wall_s"}


def _run(*args):
    return subprocess.run([sys.executable, "-m", "stchaos", *args], capture_output=True, text=True, timeout=300)


def test_spectrum_json_and_hdf5(tmp_path, capsys):
    out = tmp_path / "l63.h5"
    assert main(["spectrum", "lorenz63", "--t-total", "200", "--json", "--out", str(out), "--set", "rho=28"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert JSON_KEYS <= set(d)
    assert d["system"] == "lorenz63" and d["parameters"]["rho"] == 28.0
    assert d["exponents"] == sorted(d["exponents"], reverse=True)
    assert d["sum_check"]["mean_divergence"] == pytest.approx(-(10 + 1 + 8 / 3))
    with h5py.File(out, "r") as f:
        assert f.attrs["system"] == "lorenz63" and f.attrs["status"] == "complete"
        assert f["parameters"].attrs["sigma"] == 10.0
        np.testing.assert_allclose(f["exponents"][()], d["exponents"])
        local = f["local_exponents"]
        assert local.shape == (2000, 3) and local.attrs["interval_time"] == pytest.approx(0.1)
        np.testing.assert_allclose(local[()].mean(axis=0), d["exponents"], rtol=1e-10)


def test_partial_spectrum_needs_no_sum_check(capsys):
    assert main(["spectrum", "lorenz96", "--exponents", "3", "--t-total", "5", "--t-transient", "5",
                 "--t-align", "1", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert len(d["exponents"]) == 3 and d["sum_check"] is None


def test_human_readable_table(capsys):
    assert main(["spectrum", "henon", "--t-total", "1000"]) == 0
    text = capsys.readouterr().out
    assert "Kaplan-Yorke" in text and "per iteration" in text


@pytest.mark.parametrize("args,fragment", [
    (["spectrum", "nosuch"], "neither a scene"),
    (["spectrum", "lorenz63", "--set", "nosuch=1"], "unknown parameter"),
    (["spectrum", "lorenz63", "--set", "rho"], "NAME=VALUE"),
    (["spectrum", "lorenz63", "--dt", "0"], "dt"),
    (["spectrum", "lorenz63", "--dt", "-1"], "dt"),
    (["spectrum", "lorenz63", "--t-total", "-5"], "t-total"),
    (["spectrum", "lorenz63", "--exponents", "4"], "tangent dimension"),
    (["spectrum", "lorenz63", "--dt", "nan"], "finite"),
    (["spectrum", "lorenz63", "--out", "/nonexistent/dir/x.h5"], "does not exist"),
    (["spectrum", "lorenz63", "--dt", "0.2"], "non-finite"),
    (["spectrum"], "give a SYSTEM"),
])
def test_user_errors_exit_2_with_one_line(args, fragment):
    proc = _run(*args)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert fragment in lines[0] and "Traceback" not in proc.stderr
    assert proc.stdout == ""


def test_systems_listing():
    proc = _run("systems", "--json")
    assert proc.returncode == 0
    assert {"lorenz63", "rossler", "henon", "lorenz96", "ks"} <= set(json.loads(proc.stdout))


def test_spectrum_warns_when_the_grid_does_not_resolve_the_final_state(capsys):
    """kymchaos parameters at n = 64 reach a grid-scale state by t = 40 (tests/test_scenes_cli.py):
    its exponents would be those of the discretisation, and the spectrum says so; ks at its own grid,
    and systems without grid fields, say nothing (analysis.resolution)."""
    assert main(["spectrum", "kymchaos", "--set", "n=64", "--exponents", "1", "--t-transient", "40",
                 "--t-align", "1", "--t-total", "1", "--json", "--quiet"]) == 0
    captured = capsys.readouterr()
    d = json.loads(captured.out)
    assert max(d["resolution"].values()) > 0.05
    assert "not resolved by the grid (n = 64) at the final state" in captured.err and "--set n=128" in captured.err
    assert main(["spectrum", "ks", "--exponents", "2", "--t-total", "100", "--t-transient", "50", "--json"]) == 0
    captured = capsys.readouterr()
    d = json.loads(captured.out)
    assert set(d["resolution"]) == {"u"} and d["resolution"]["u"] < 1e-3
    assert "not resolved by the grid" not in captured.err  # (T = 100 is short: convergence warnings, no grid one)
    assert main(["spectrum", "lorenz63", "--t-total", "100", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["resolution"] == {}


def test_library_messages_name_the_flags_of_the_command(capsys):
    """The library names settings as keywords (t_total=...); the CLI says them as its flags."""
    from stchaos.cli import in_flags

    flags = {"t_total": "--t-total", "dt": "--dt", "column": "--column"}
    assert in_flags("t_total=0.01 is shorter than 4 QR intervals of 0.01; use t_total=0.04 or more", flags) == \
        "--t-total 0.01 is shorter than 4 QR intervals of 0.01; use --t-total 0.04 or more"
    assert in_flags("choose one with column=", flags) == "choose one with --column"
    assert in_flags("with scheme rk4 and dt=0.1; (dt=0.025)", flags) == "with scheme rk4 and --dt 0.1; (--dt 0.025)"
    assert in_flags("my_dt=3 stays", flags) == "my_dt=3 stays"  # only whole option names
    assert main(["spectrum", "lorenz63", "--t-total", "0.01"]) == 2
    err = capsys.readouterr().err
    assert "--t-total 0.01 is shorter than 4 QR intervals" in err and "t_total=" not in err
    with pytest.raises(InputError, match=r"t_total=0.01 is shorter than 4 QR intervals"):
        lyapunov_spectrum("lorenz63", t_total=0.01)
