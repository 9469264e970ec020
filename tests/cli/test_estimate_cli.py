"""``stchaos estimate``: JSON contract, the three methods, one-line errors with exit status 2."""

import json
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from stchaos.cli import main

SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"
HENON = SAMPLES / "henon_x.npy"
LORENZ = SAMPLES / "lorenz63_xyz.csv"
KEYS = {"method", "max_exponent", "uncertainty", "parameters_used", "n_points", "wall_s"}


def _json(capsys, *args):
    assert main(["estimate", *map(str, args), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_rosenstein_json_on_henon(capsys):
    d = _json(capsys, HENON)
    assert KEYS <= set(d) and d["method"] == "rosenstein" and "exponents" not in d
    # REFERENCES.md, Hénon row: 0.41922 per iteration
    assert abs(d["max_exponent"] - 0.41922) < 0.04
    p = d["parameters_used"]
    assert p["dim"] == 2 and p["dim_choice"].startswith("automatic") and p["delay_choice"].startswith("automatic")
    assert p["theiler_choice"].startswith("automatic") and p["dt_source"].startswith("none")
    assert d["n_points"] == 5000 and d["units"] == "per sample"


def test_kantz_with_given_parameters(capsys):
    d = _json(capsys, HENON, "--method", "kantz", "--dim", "2", "--delay", "1", "--theiler", "3")
    p = d["parameters_used"]
    assert d["method"] == "kantz" and (p["dim"], p["delay"], p["theiler"]) == (2, 1, 3)
    assert p["dim_choice"] == "given" and "eps" in p
    assert abs(d["max_exponent"] - 0.41922) < 0.04


def test_spectrum_json_on_lorenz_csv(capsys):
    d = _json(capsys, LORENZ, "--method", "spectrum", "--step", "10", "--neighbours", "8")
    assert KEYS <= set(d) and len(d["exponents"]) == 3
    assert d["max_exponent"] == d["exponents"][0] and d["uncertainty"] == d["exponents_uncertainty"][0]
    p = d["parameters_used"]
    assert p["dt"] == pytest.approx(0.01) and p["dt_source"] == "spacing of column 't'"
    assert d["units"] == "per time unit" and p["step"] == 10 and p["neighbours"] == 8
    # REFERENCES.md, Lorenz-63 row: 0.9056, 0
    assert abs(d["exponents"][0] - 0.9056) < 0.1 and abs(d["exponents"][1]) < 0.1


def test_human_readable_output(capsys):
    assert main(["estimate", str(HENON), "--method", "rosenstein"]) == 0
    out = capsys.readouterr().out
    assert "largest exponent" in out and "fit region" in out


def test_hdf5_dataset_with_dt_attribute(tmp_path, capsys):
    path = tmp_path / "h.h5"
    with h5py.File(path, "w") as f:
        f.create_dataset("series/henon", data=np.load(HENON)).attrs["dt"] = 2.0
        f.create_dataset("other", data=np.zeros(3))
    d = _json(capsys, path, "--dataset", "series/henon")
    assert d["parameters_used"]["dt"] == 2.0 and d["units"] == "per time unit"
    assert abs(d["max_exponent"] - 0.41922 / 2.0) < 0.02  # per time unit = per iteration / dt


def _write(tmp_path, name, values):
    path = tmp_path / name
    np.save(path, np.asarray(values))
    return path


@pytest.mark.parametrize("case,fragment", [
    ("nan", "NaN"),
    ("inf", "inf"),
    ("constant", "constant"),
    ("short", "needs at least"),
    ("text_column", "not numeric"),
    ("missing_dataset", "no dataset 'nope'"),
    ("missing_column", "no column 'w'"),
    ("several_columns", "choose one with --column"),
    ("missing_file", "no such file"),
])
def test_bad_input_one_line_exit_2(tmp_path, capsys, case, fragment):
    henon = np.load(HENON)
    extra = []
    if case in ("nan", "inf"):
        x = henon.copy()
        x[50] = np.nan if case == "nan" else np.inf
        path = _write(tmp_path, "x.npy", x)
    elif case == "constant":
        path = _write(tmp_path, "x.npy", np.ones(1000))
    elif case == "short":
        path = _write(tmp_path, "x.npy", henon[:20])
        extra = ["--dim", "2", "--delay", "1", "--theiler", "4"]
    elif case == "text_column":
        path = tmp_path / "x.csv"
        path.write_text("t,x\n0,1\n1,2\n2,oops\n")
        extra = ["--column", "x"]
    elif case == "missing_dataset":
        path = tmp_path / "x.h5"
        with h5py.File(path, "w") as f:
            f.create_dataset("a", data=henon)
        extra = ["--dataset", "nope"]
    elif case == "missing_column":
        path, extra = LORENZ, ["--column", "w"]
    elif case == "several_columns":
        path = LORENZ
    else:
        path = tmp_path / "absent.npy"
    assert main(["estimate", str(path), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("stchaos estimate: error:") and fragment in err


def test_error_through_a_real_process_has_no_traceback(tmp_path):
    path = _write(tmp_path, "x.npy", np.full(500, 3.0))
    proc = subprocess.run([sys.executable, "-m", "stchaos", "estimate", str(path), "--json"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stdout == ""
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1 and "constant" in proc.stderr
