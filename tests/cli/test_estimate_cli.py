"""``stchaos estimate``: JSON contract, the three methods, one-line errors with exit status 2."""

import json
import subprocess
import sys
import warnings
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
    # docs/references.md, Hénon row: 0.41922 per iteration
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
    # the chaos test of three observables is tested in tests/analysis/test_chaos_test.py (on a shorter series)
    d = _json(capsys, LORENZ, "--method", "spectrum", "--step", "10", "--neighbours", "8", "--no-chaos-test")
    assert KEYS <= set(d) and len(d["exponents"]) == 3
    assert d["max_exponent"] == d["exponents"][0] and d["uncertainty"] == d["exponents_uncertainty"][0]
    p = d["parameters_used"]
    assert p["dt"] == pytest.approx(0.01) and p["dt_source"] == "spacing of column 't'"
    assert d["units"] == "per time unit" and p["step"] == 10 and p["neighbours"] == 8
    # docs/references.md, Lorenz-63 row: 0.9056, 0
    assert abs(d["exponents"][0] - 0.9056) < 0.1 and abs(d["exponents"][1]) < 0.1
    assert d["chaos_test"] is None and p["step_choice"] == "given"


def test_human_readable_output_states_the_verdict_first(capsys):
    assert main(["estimate", str(HENON), "--method", "rosenstein"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("verdict: chaotic\n") and "IAAFT surrogates" in out.splitlines()[1]
    assert "largest exponent" in out and "fit region" in out and "systematic" in out


def test_white_noise_is_a_result_not_an_error(tmp_path, capsys):
    path = _write(tmp_path, "noise.npy", np.random.default_rng(5).standard_normal(3000))
    d = _json(capsys, path, "--seed", "1")
    assert d["chaos_test"]["verdict"] == "not distinguishable from linear noise"
    assert d["max_exponent"] is None and d["interval"] is None and "embedding dimension" in d["estimate_error"]
    assert main(["estimate", str(path)]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith("verdict: not distinguishable from linear noise")
    assert captured.err.count("\n") == 1 and captured.err.startswith("stchaos estimate: warning: no estimate")
    assert "--dim" in captured.err  # the library's dim= in the words of the command line
    # without the test there is no verdict: the estimator's refusal is the answer (exit 2, one line)
    assert main(["estimate", str(path), "--no-chaos-test"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "embedding dimension" in err


@pytest.mark.parametrize("n", ["0", "-3"])
def test_surrogates_must_be_positive(capsys, n):
    assert main(["estimate", str(HENON), "--surrogates", n]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--surrogates {n}" in err and "--no-chaos-test" in err


def test_a_poor_fit_region_is_flagged_also_when_given(tmp_path, capsys):
    # the case: a noisy sine, Rosenstein with --fit-region 0:20 gave 0.936 +- 0.021 with r^2 0.025
    t = 0.05 * np.arange(4000)
    x = np.sin(t) + 0.1 * np.random.default_rng(1).standard_normal(t.size)
    path = tmp_path / "sine.csv"
    np.savetxt(path, np.column_stack([t, x]), delimiter=",", header="t,x", comments="")
    assert main(["estimate", str(path), "--column", "x", "--fit-region", "0:20", "--json"]) == 0
    captured = capsys.readouterr()
    d = json.loads(captured.out)
    assert d["fit_r2"] < 0.9 and any("poor line" in w for w in d["warnings"])
    assert "stchaos estimate: warning: the fit region 0:20 is a poor line" in captured.err
    assert d["chaos_test"]["verdict"] != "chaotic"


@pytest.mark.parametrize("scale", [1e300, 1e308, 1e-300])
def test_a_series_in_any_units_gives_the_same_exponent(tmp_path, capsys, scale):
    henon = np.load(HENON)[:3000]
    path = _write(tmp_path, "scaled.npy", henon * scale)
    plain = _write(tmp_path, "plain.npy", henon)
    for extra in (["--method", "rosenstein"], ["--method", "kantz"], ["--dim", "2", "--delay", "1"],
                  ["--method", "spectrum", "--dim", "2"]):
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no overflow on the way
            a = _json(capsys, path, *extra, "--no-chaos-test")
        b = _json(capsys, plain, *extra, "--no-chaos-test")
        assert a["max_exponent"] == pytest.approx(b["max_exponent"], rel=1e-9), extra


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
