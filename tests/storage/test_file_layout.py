"""The HDF5 files that ``--out`` writes: their layout is public (README; the writers' docstrings in
``stchaos/storage/``).

One small run per command (module-scoped), then the exact set of root attributes and of top-level members
(dataset or group) of each file, the attributes of its datasets and groups, and the JSON documents stored as
attributes, checked against the literal data below: the pin. Change it only together with those docstrings and
the README.
"""

from __future__ import annotations

import contextlib
import io
import json

import h5py
import pytest

from stchaos.cli import main

DS, GROUP = "dataset", "group"

# --- the pin --------------------------------------------------------------------------------------------------

SPECTRUM_ROOT_ATTRS = {"kind", "system", "status", "stchaos_version", "created", "summary_json"}
SPECTRUM_MEMBERS = {"parameters": GROUP, "numerics": GROUP, "exponents": DS, "stderr": DS, "local_exponents": DS,
                    "final_state": DS}
SPECTRUM_DATASET_ATTRS = {"exponents": {"units"}, "stderr": {"method"}, "local_exponents": {"interval_time", "units"},
                          "final_state": set()}
SPECTRUM_NUMERICS = {"scheme", "dt", "qr_every", "t_transient", "t_align", "t_total", "exponents", "tangent_dim",
                     "tangent_space", "seed", "tol", "scene"}

SIMULATION_ROOT_ATTRS = {"kind", "system", "scene", "status", "save_every", "wall_s", "settings_json", "field_names",
                         "resolution_json", "stchaos_version", "created"}
SIMULATION_MEMBERS = {  # the fields: eps and rho for the elastomer, u for one-field systems
    "ks": {"parameters": GROUP, "numerics": GROUP, "t": DS, "x": DS, "u": DS},
    "elastomer": {"parameters": GROUP, "numerics": GROUP, "t": DS, "x": DS, "eps": DS, "rho": DS},
}
SIMULATION_NUMERICS = {"scheme", "dt", "t_total", "save_every", "seed"}
SIMULATION_SETTINGS = {"target", "params", "t_total", "save_every", "dt", "scheme", "seed", "initial_state"}
RESOLUTION = {"resolved_from", "lost_at", "worst", "t_worst", "last"}

SCALING_ROOT_ATTRS = {"kind", "target", "status", "settings_json", "summary_json", "stchaos_version"}
SCALING_SETTINGS = {"target", "params", "exponents", "fraction", "numerics"}
SCALING_SUMMARY = {"target", "lengths", "grid_points", "exponents", "stderr", "n_positive", "kaplan_yorke_dimension",
                   "ks_entropy", "max_exponent", "fits", "density", "numerics", "wall_s", "reused"}
SCALING_LENGTH_ATTRS = {"length", "n", "status", "wall_s", "system", "is_map", "full_spectrum", "parameters_json",
                        "numerics_json", "interval_time", "t_averaged", "mean_divergence", "error_method",
                        "stop_reason", "resolution_json"}
SCALING_LENGTH_MEMBERS = {"exponents": DS, "stderr": DS, "local_exponents": DS, "final_state": DS,
                          "final_tangent": DS}

SWEEP_ROOT_ATTRS = {"kind", "sweep_json", "stchaos_version", "created", "updated"}
SWEEP_SETTINGS = {"target", "measure", "vary", "params", "numerics"}
SWEEP_POINT_ATTRS = {"status", "point_json", "wall_s"}  # and one attribute per varied value

RUNS = {
    "spectrum": ["spectrum", "lorenz63", "--t-total", "20", "--t-transient", "1", "--t-align", "1",
                 "--out", "{dir}/spectrum.h5", "--json", "--quiet"],
    "simulate ks": ["simulate", "ks", "--set", "n=32", "--t-total", "2", "--save-every", "0.5",
                    "--out", "{dir}/ks.h5", "--json", "--quiet"],
    "simulate elastomer": ["simulate", "segregated", "--set", "n=32", "--t-total", "1", "--save-every", "0.5",
                           "--out", "{dir}/elastomer.h5", "--json", "--quiet"],
    "scaling": ["scaling", "ks", "--lengths", "8,10", "--exponents", "2", "--t-total", "5", "--t-transient", "1",
                "--t-align", "1", "--out", "{dir}/scaling.h5", "--json", "--quiet"],
    "sweep spectrum": ["sweep", "lorenz63", "--vary", "rho=28,30", "--t-total", "5", "--t-transient", "1",
                       "--t-align", "1", "--workers", "1", "--out", "{dir}/sweep.h5", "--json", "--quiet"],
    "sweep simulate": ["sweep", "ks", "--measure", "simulate", "--vary", "length=10", "--set", "n=32", "--t-total",
                       "1", "--workers", "1", "--out", "{dir}/sweep_sim.h5", "--json", "--quiet"],
}


class Files:
    """Each run once, on demand; ``files[run]`` is (path of its file, its --json output)."""

    def __init__(self, directory):
        self.dir = directory
        self.done = {}

    def __getitem__(self, run):
        argv = [a.replace("{dir}", str(self.dir)) for a in RUNS[run]]
        if run not in self.done:
            try:
                out = io.StringIO()
                with contextlib.redirect_stdout(out):
                    assert main(argv) == 0, run
                self.done[run] = (argv[argv.index("--out") + 1], json.loads(out.getvalue()))
            except Exception as err:  # a crash is reported by every test of the run, but runs once
                self.done[run] = err
                raise
        if isinstance(self.done[run], Exception):
            pytest.fail(f"stchaos {' '.join(argv)} raised {self.done[run]!r} (in an earlier test)")
        return self.done[run]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    return Files(tmp_path_factory.mktemp("file_layout"))


def _same(actual, expected, what: str) -> None:
    """``set(actual) == set(expected)`` (for dicts: also the kinds), saying what is missing and what is new."""
    if isinstance(expected, dict):
        _same(set(actual), set(expected), what)
        kinds = {k: (actual[k], expected[k]) for k in expected if actual[k] != expected[k]}
        assert not kinds, f"{what}: (found, pinned) kinds differ: {kinds}"
        return
    actual, expected = set(actual), set(expected)
    assert actual == expected, (f"{what}: missing {sorted(expected - actual)}, "
                                f"not pinned {sorted(actual - expected)}")


def _members(group) -> dict:
    return {name: (DS if isinstance(obj, h5py.Dataset) else GROUP) for name, obj in group.items()}


def _check_spectrum_layout(g, summary: dict | None = None):
    """The layout of a spectrum file, at the root of a file or in a sweep's point group."""
    _same(_members(g), SPECTRUM_MEMBERS, f"members of {g.name}")
    for name, attrs in SPECTRUM_DATASET_ATTRS.items():
        _same(g[name].attrs, attrs, f"attributes of {g[name].name}")
    _same(g["numerics"].attrs, SPECTRUM_NUMERICS, f"attributes of {g.name}/numerics")
    assert g.attrs["kind"] == "lyapunov_spectrum" and g.attrs["status"] == "complete"
    stored = json.loads(g.attrs["summary_json"])
    _same(g["parameters"].attrs, set(stored["parameters"]), f"attributes of {g.name}/parameters")
    k = stored["numerics"]["exponents"]
    assert g["exponents"].shape == g["stderr"].shape == (k,)
    assert g["local_exponents"].shape == (stored["n_intervals"], k)
    assert g["final_state"].shape == (stored["numerics"]["tangent_dim"],)
    if summary is not None:
        assert stored == summary  # the file's summary is the --json output


def _check_simulation_layout(g, system: str, n_frames: int, n: int):
    _same(_members(g), SIMULATION_MEMBERS[system], f"members of {g.name}")
    assert g.attrs["kind"] == "simulation" and g.attrs["system"] == system and g.attrs["status"] == "complete"
    _same(g["numerics"].attrs, SIMULATION_NUMERICS, f"attributes of {g.name}/numerics")
    assert set(g["t"].attrs) == set(g["x"].attrs) == {"units"}
    assert g["t"].shape == (n_frames,) and g["x"].shape == (n,)
    fields = set(SIMULATION_MEMBERS[system]) - {"parameters", "numerics", "t", "x"}
    for name in fields:
        assert g[name].shape == (n_frames, n), name
    _same(json.loads(g.attrs["settings_json"]), SIMULATION_SETTINGS, f"keys of {g.name} settings_json")
    resolution = json.loads(g.attrs["resolution_json"])
    assert set(resolution) == fields and all(set(r) == RESOLUTION for r in resolution.values())


# --- spectrum --out ---------------------------------------------------------------------------------------------

def test_spectrum_file(files):
    path, summary = files["spectrum"]
    with h5py.File(path, "r") as f:
        _same(f.attrs, SPECTRUM_ROOT_ATTRS, "root attributes")
        assert f.attrs["system"] == "lorenz63"
        _same(f["parameters"].attrs, {"sigma", "rho", "beta"}, "attributes of /parameters")
        _check_spectrum_layout(f, summary)


# --- simulate --out ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("run, system", [("simulate ks", "ks"), ("simulate elastomer", "elastomer")])
def test_simulation_file(files, run, system):
    path, summary = files[run]
    with h5py.File(path, "r") as f:
        _same(f.attrs, SIMULATION_ROOT_ATTRS, "root attributes")
        _check_simulation_layout(f, system, summary["n_frames"], 32)
        assert f.attrs["save_every"] == 0.5
        assert f.attrs["scene"] == ("none" if system == "ks" else "segregated")  # None is stored as "none"


# --- scaling --out ----------------------------------------------------------------------------------------------

def test_scaling_file(files):
    path, summary = files["scaling"]
    with h5py.File(path, "r") as f:
        _same(f.attrs, SCALING_ROOT_ATTRS, "root attributes")
        assert (f.attrs["kind"], f.attrs["target"], f.attrs["status"]) == ("size_scaling", "ks", "complete")
        _same(json.loads(f.attrs["settings_json"]), SCALING_SETTINGS, "keys of settings_json")
        stored = json.loads(f.attrs["summary_json"])
        _same(stored, SCALING_SUMMARY, "keys of summary_json")
        assert stored["lengths"] == summary["lengths"]
        _same(_members(f), {"L=8": GROUP, "L=10": GROUP}, "members of /")  # one group per length
        for L, n in zip(summary["lengths"], summary["grid_points"]):
            g = f[f"L={L:g}"]
            _same(g.attrs, SCALING_LENGTH_ATTRS, f"attributes of {g.name}")
            _same(_members(g), SCALING_LENGTH_MEMBERS, f"members of {g.name}")
            assert g.attrs["length"] == L and g.attrs["n"] == n and g.attrs["status"] == "complete"
            assert g["exponents"].shape == (2,) and g["final_tangent"].shape[1] == 2
            assert g["final_tangent"].shape[0] == g["final_state"].shape[0]


# --- sweep --out ------------------------------------------------------------------------------------------------

def test_sweep_file_of_spectra(files):
    path, summary = files["sweep spectrum"]
    with h5py.File(path, "r") as f:
        _same(f.attrs, SWEEP_ROOT_ATTRS, "root attributes")
        assert f.attrs["kind"] == "sweep"
        settings = json.loads(f.attrs["sweep_json"])
        _same(settings, SWEEP_SETTINGS, "keys of sweep_json")
        assert settings["vary"] == ["rho"] and settings["measure"] == "spectrum"
        _same(_members(f), {"rho=28": GROUP, "rho=30": GROUP}, "members of /")  # one group per point
        for point in summary["points"]:
            g = f[point["group"]]
            # the point's attributes, one per varied value, and the root attributes of a spectrum file
            _same(g.attrs, SWEEP_POINT_ATTRS | {"rho"} | SPECTRUM_ROOT_ATTRS, f"attributes of {g.name}")
            assert json.loads(g.attrs["point_json"]) == point["values"] == {"rho": g.attrs["rho"]}
            _check_spectrum_layout(g)
            assert g["exponents"][0] == point["max_exponent"]


def test_sweep_file_of_simulations(files):
    path, summary = files["sweep simulate"]
    with h5py.File(path, "r") as f:
        _same(f.attrs, SWEEP_ROOT_ATTRS, "root attributes")
        assert f.attrs["kind"] == "sweep"
        _same(json.loads(f.attrs["sweep_json"]), SWEEP_SETTINGS, "keys of sweep_json")
        _same(_members(f), {"length=10": GROUP}, "members of /")
        g = f["length=10"]
        _same(g.attrs, SWEEP_POINT_ATTRS | {"length"} | SIMULATION_ROOT_ATTRS, f"attributes of {g.name}")
        _check_simulation_layout(g, "ks", g["t"].shape[0], 32)
