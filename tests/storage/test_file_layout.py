"""The HDF5 files that ``--out`` writes: their layout is public (docs/files.md; the writers' docstrings in
``stchaos/storage/``).

One small run per command (session-scoped, shared with test_netcdf: conftest.py), then the exact set of root
attributes and of top-level members (dataset or group) of each file, the attributes of its datasets and groups,
and the JSON documents stored as attributes, checked against the literal data below: the pin. Change it only
together with those docstrings and docs/files.md. The attributes HDF5 keeps for its dimension scales (CLASS,
NAME, REFERENCE_LIST, DIMENSION_LIST) are machinery, not layout, and left out of the comparison.
"""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

from stchaos.storage.netcdf import read_value

DS, GROUP = "dataset", "group"

# --- the pin --------------------------------------------------------------------------------------------------

#: on the root of every file (git_commit only when run from a git checkout)
PROVENANCE_ATTRS = {"provenance_json", "stchaos_version", "git_commit", "command"}
PROVENANCE_KEYS = {"stchaos_version", "git_commit", "git_dirty", "python", "numpy", "numba", "h5py", "scipy",
                   "command"}
#: every dataset: its units and long_name
VARIABLE_ATTRS = {"units", "long_name"}
#: HDF5 dimension-scale bookkeeping (h5py shows it as attributes)
SCALE_ATTRS = {"CLASS", "NAME", "REFERENCE_LIST", "DIMENSION_LIST"}

#: and parameter_*, numerics_*, and convergence_json where the result has convergence diagnostics
SPECTRUM_GROUP_ATTRS = {"kind", "system", "status", "created", "summary_json", "warnings_json"}
SPECTRUM_MEMBERS = {"parameters": GROUP, "numerics": GROUP, "exponent": DS, "interval": DS, "component": DS,
                    "exponents": DS, "stderr": DS, "local_exponents": DS, "final_state": DS}
SPECTRUM_DATASET_ATTRS = {"exponent": VARIABLE_ATTRS, "interval": VARIABLE_ATTRS, "component": VARIABLE_ATTRS,
                          "exponents": VARIABLE_ATTRS, "stderr": VARIABLE_ATTRS | {"method"},
                          "local_exponents": VARIABLE_ATTRS | {"interval_time"}, "final_state": VARIABLE_ATTRS}
SPECTRUM_DIMS = {"exponent": ("exponent",), "interval": ("interval",), "component": ("component",),
                 "exponents": ("exponent",), "stderr": ("exponent",), "local_exponents": ("interval", "exponent"),
                 "final_state": ("component",)}
SPECTRUM_NUMERICS = {"scheme", "dt", "qr_every", "t_transient", "t_align", "t_total", "exponents", "tangent_dim",
                     "tangent_space", "seed", "tol", "scene"}  # those that are None are left out of the file

SIMULATION_ROOT_ATTRS = {"kind", "system", "scene", "status", "save_every", "wall_s", "settings_json", "field_names",
                         "resolution_json", "created"}  # scene left out without one; and parameter_*, numerics_*
SIMULATION_MEMBERS = {  # the fields: eps and rho for the elastomer, u for one-field systems
    "ks": {"parameters": GROUP, "numerics": GROUP, "t": DS, "x": DS, "u": DS},
    "elastomer": {"parameters": GROUP, "numerics": GROUP, "t": DS, "x": DS, "eps": DS, "rho": DS},
}
SIMULATION_NUMERICS = {"scheme", "dt", "t_total", "save_every", "seed"}
SIMULATION_SETTINGS = {"target", "params", "t_total", "save_every", "dt", "scheme", "seed", "initial_state"}
RESOLUTION = {"resolved_from", "lost_at", "worst", "t_worst", "last"}

SCALING_ROOT_ATTRS = {"kind", "target", "status", "settings_json", "summary_json", "created"}
SCALING_ROOT_MEMBERS = {"length": DS, "exponent": DS, "grid_points": DS, "exponents": DS, "stderr": DS,
                        "n_positive": DS, "kaplan_yorke_dimension": DS, "ks_entropy": DS, "max_exponent": DS}
SCALING_ROOT_DIMS = {"length": ("length",), "exponent": ("exponent",), "grid_points": ("length",),
                     "exponents": ("length", "exponent"), "stderr": ("length", "exponent"),
                     "n_positive": ("length",), "kaplan_yorke_dimension": ("length",), "ks_entropy": ("length",),
                     "max_exponent": ("length",)}
SCALING_SETTINGS = {"target", "params", "exponents", "fraction", "numerics"}
SCALING_SUMMARY = {"target", "lengths", "grid_points", "exponents", "stderr", "n_positive", "kaplan_yorke_dimension",
                   "ks_entropy", "max_exponent", "fits", "density", "numerics", "wall_s", "reused", "k_choice",
                   "extensivity"}
SCALING_LENGTH_ATTRS = {"length", "n", "status", "wall_s", "system", "is_map", "full_spectrum", "parameters_json",
                        "numerics_json", "interval_time", "t_averaged", "mean_divergence", "error_method",
                        "stop_reason", "resolution_json"}
SCALING_LENGTH_MEMBERS = {"exponent": DS, "interval": DS, "component": DS, "exponents": DS, "stderr": DS,
                          "local_exponents": DS, "final_state": DS, "final_tangent": DS}

SWEEP_ROOT_ATTRS = {"kind", "sweep_json", "grid_json", "created", "updated"}
SWEEP_SETTINGS = {"target", "measure", "vary", "params", "numerics"}
SWEEP_POINT_ATTRS = {"status", "point_json", "wall_s"}  # and one attribute per varied value

CHECKPOINT_ROOT_ATTRS = {"kind", "status", "settings_json", "created"}
CHECKPOINT_MEMBERS = {"component": DS, "exponent": DS, "interval": DS, "state": DS, "tangent": DS, "log_r": DS,
                      "divergence": DS}
CHECKPOINT_ATTRS = {"phase", "done", "n_intervals_total"}
CHECKPOINT_DIMS = {"component": ("component",), "exponent": ("exponent",), "interval": ("interval",),
                   "state": ("component",), "tangent": ("component", "exponent"), "log_r": ("interval", "exponent"),
                   "divergence": ("interval",)}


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


def _attrs(obj) -> set:
    """The attribute names of an h5py object, the dimension-scale bookkeeping left out."""
    return set(obj.attrs) - SCALE_ATTRS


def _members(group) -> dict:
    return {name: (DS if isinstance(obj, h5py.Dataset) else GROUP) for name, obj in group.items()}


def _dims(ds) -> tuple:
    """The dimension names of a dataset: the names of the scales attached to each axis (one each); a
    coordinate (a dimension scale itself) is its own dimension."""
    if ds.is_scale:
        return (ds.name.rsplit("/", 1)[-1],)
    names = []
    for axis in ds.dims:
        assert len(axis) == 1, f"{ds.name}: {len(axis)} scales on one axis"
        names.append(axis[0].name.rsplit("/", 1)[-1])
    return tuple(names)


def _settings_attrs(values: dict, prefix: str) -> set:
    return {prefix + k for k, v in values.items() if v is not None}


def _provenance(f, command: str) -> None:
    """The root's provenance: the flat attributes and the JSON record agree; the command is the one run."""
    record = json.loads(f.attrs["provenance_json"])
    _same(record, PROVENANCE_KEYS, "keys of provenance_json")
    assert record["stchaos_version"] == f.attrs["stchaos_version"]
    assert record["command"] == f.attrs["command"] == command
    assert ("git_commit" in f.attrs) == (record["git_commit"] is not None)
    if record["git_commit"] is not None:
        assert f.attrs["git_commit"] == record["git_commit"] and len(record["git_commit"]) == 40


def _expected_root(f, kind_attrs: set) -> set:
    return kind_attrs | PROVENANCE_ATTRS - ({"git_commit"} if "git_commit" not in f.attrs else set())


def _check_spectrum_layout(g, summary: dict | None = None):
    """The layout of a spectrum file, at the root of a file or in a sweep's point group."""
    _same(_members(g), SPECTRUM_MEMBERS, f"members of {g.name}")
    for name, attrs in SPECTRUM_DATASET_ATTRS.items():
        _same(_attrs(g[name]), attrs, f"attributes of {g[name].name}")
        assert _dims(g[name]) == SPECTRUM_DIMS[name], name
    stored = json.loads(g.attrs["summary_json"])
    numerics = stored["numerics"]
    _same(numerics, SPECTRUM_NUMERICS, "keys of summary_json numerics")
    _same(_attrs(g["numerics"]), {k for k, v in numerics.items() if v is not None}, f"attributes of {g.name}/numerics")
    assert g.attrs["kind"] == "lyapunov_spectrum" and g.attrs["status"] == "complete"
    _same(_attrs(g["parameters"]), set(stored["parameters"]), f"attributes of {g.name}/parameters")
    for name, value in stored["parameters"].items():
        assert read_value(g.attrs["parameter_" + name]) == value
    k = numerics["exponents"]
    assert g["exponents"].shape == g["stderr"].shape == g["exponent"].shape == (k,)
    assert list(g["exponent"][()]) == list(range(1, k + 1))
    assert g["local_exponents"].shape == (stored["n_intervals"], k) == (g["interval"].shape[0], k)
    assert g["final_state"].shape == g["component"].shape == (numerics["tangent_dim"],)
    assert json.loads(g.attrs["warnings_json"]) == stored["warnings"]
    if "convergence_json" in g.attrs:
        assert json.loads(g.attrs["convergence_json"]) == stored["convergence"]
    if summary is not None:
        assert stored == summary  # the file's summary is the --json output
    return stored


def _spectrum_group_attrs(stored: dict) -> set:
    return (SPECTRUM_GROUP_ATTRS | _settings_attrs(stored["parameters"], "parameter_")
            | _settings_attrs(stored["numerics"], "numerics_")
            | ({"convergence_json"} if stored.get("convergence") is not None else set()))


def _check_simulation_layout(g, system: str, n_frames: int, n: int):
    _same(_members(g), SIMULATION_MEMBERS[system], f"members of {g.name}")
    assert g.attrs["kind"] == "simulation" and g.attrs["system"] == system and g.attrs["status"] == "complete"
    _same(_attrs(g["numerics"]), SIMULATION_NUMERICS, f"attributes of {g.name}/numerics")
    fields = set(SIMULATION_MEMBERS[system]) - {"parameters", "numerics", "t", "x"}
    for name in {"t", "x"} | fields:
        _same(_attrs(g[name]), VARIABLE_ATTRS, f"attributes of {g[name].name}")
    assert g["t"].shape == (n_frames,) and g["x"].shape == (n,)
    assert _dims(g["t"]) == ("t",) and _dims(g["x"]) == ("x",)
    for name in fields:
        assert g[name].shape == (n_frames, n) and _dims(g[name]) == ("t", "x"), name
    assert [str(v) for v in g.attrs["field_names"]] == sorted(fields, key=list(SIMULATION_MEMBERS[system]).index)
    _same(json.loads(g.attrs["settings_json"]), SIMULATION_SETTINGS, f"keys of {g.name} settings_json")
    resolution = json.loads(g.attrs["resolution_json"])
    assert set(resolution) == fields and all(set(r) == RESOLUTION for r in resolution.values())


def _simulation_attrs(g) -> set:
    expected = SIMULATION_ROOT_ATTRS - ({"scene"} if "scene" not in g.attrs else set())
    return (expected | {"parameter_" + k for k in g["parameters"].attrs}
            | {"numerics_" + k for k in g["numerics"].attrs})


# --- spectrum --out ---------------------------------------------------------------------------------------------

def test_spectrum_file(files):
    path, summary = files["spectrum"]
    with h5py.File(path, "r") as f:
        stored = _check_spectrum_layout(f, summary)
        _same(_attrs(f), _expected_root(f, _spectrum_group_attrs(stored)), "root attributes")
        assert f.attrs["system"] == "lorenz63"
        _same(_attrs(f["parameters"]), {"sigma", "rho", "beta"}, "attributes of /parameters")
        _provenance(f, "stchaos " + " ".join(files.argv("spectrum")))


# --- simulate --out ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("run, system", [("simulate ks", "ks"), ("simulate elastomer", "elastomer")])
def test_simulation_file(files, run, system):
    path, summary = files[run]
    with h5py.File(path, "r") as f:
        _same(_attrs(f), _expected_root(f, _simulation_attrs(f)), "root attributes")
        _check_simulation_layout(f, system, summary["n_frames"], 32)
        assert f.attrs["save_every"] == 0.5
        if system == "ks":
            assert "scene" not in f.attrs  # no scene: no attribute (a missing value is left out)
        else:
            assert f.attrs["scene"] == "segregated"
            assert f.attrs["parameter_viscosity"] == f["parameters"].attrs["viscosity"] == "true"  # a boolean
        _provenance(f, "stchaos " + " ".join(files.argv(run)))


# --- scaling --out ----------------------------------------------------------------------------------------------

def test_scaling_file(files):
    path, summary = files["scaling"]
    with h5py.File(path, "r") as f:
        _same(_attrs(f), _expected_root(f, SCALING_ROOT_ATTRS), "root attributes")
        assert (f.attrs["kind"], f.attrs["target"], f.attrs["status"]) == ("size_scaling", "ks", "complete")
        _same(json.loads(f.attrs["settings_json"]), SCALING_SETTINGS, "keys of settings_json")
        stored = json.loads(f.attrs["summary_json"])
        _same(stored, SCALING_SUMMARY, "keys of summary_json")
        assert stored["lengths"] == summary["lengths"]
        # one group per length, and the measures over the dimension length
        _same(_members(f), {"L=8": GROUP, "L=10": GROUP, **SCALING_ROOT_MEMBERS}, "members of /")
        for name, dims in SCALING_ROOT_DIMS.items():
            assert _dims(f[name]) == dims, name
            _same(_attrs(f[name]) - {"_FillValue"}, VARIABLE_ATTRS, f"attributes of /{name}")
        assert list(f["length"][()]) == summary["lengths"] and list(f["grid_points"][()]) == summary["grid_points"]
        assert np.array_equal(f["exponents"][()], np.array(summary["exponents"]))
        assert list(f["n_positive"][()]) == summary["n_positive"]
        _provenance(f, "stchaos " + " ".join(files.argv("scaling")))
        for L, n in zip(summary["lengths"], summary["grid_points"]):
            g = f[f"L={L:g}"]
            _same(_attrs(g), SCALING_LENGTH_ATTRS, f"attributes of {g.name}")
            _same(_members(g), SCALING_LENGTH_MEMBERS, f"members of {g.name}")
            assert g.attrs["length"] == L and g.attrs["n"] == n and g.attrs["status"] == "complete"
            assert (g.attrs["is_map"], g.attrs["full_spectrum"]) == ("false", "false")  # booleans
            assert g["exponents"].shape == (2,) and g["final_tangent"].shape[1] == 2
            assert g["final_tangent"].shape[0] == g["final_state"].shape[0]
            assert _dims(g["final_tangent"]) == ("component", "exponent")
            assert _dims(g["local_exponents"]) == ("interval", "exponent")


# --- sweep --out ------------------------------------------------------------------------------------------------

def test_sweep_file_of_spectra(files):
    path, summary = files["sweep spectrum"]
    with h5py.File(path, "r") as f:
        _same(_attrs(f), _expected_root(f, SWEEP_ROOT_ATTRS), "root attributes")
        assert f.attrs["kind"] == "sweep"
        settings = json.loads(f.attrs["sweep_json"])
        _same(settings, SWEEP_SETTINGS, "keys of sweep_json")
        assert settings["vary"] == ["rho"] and settings["measure"] == "spectrum"
        assert json.loads(f.attrs["grid_json"]) == summary["vary"] == {"rho": [28.0, 30.0]}  # the grid's values
        _same(_members(f), {"rho=28": GROUP, "rho=30": GROUP}, "members of /")  # one group per point
        _provenance(f, "stchaos " + " ".join(files.argv("sweep spectrum")))
        for point in summary["points"]:
            g = f[point["group"]]
            stored = _check_spectrum_layout(g)
            # the point's attributes, one per varied value, and the attributes of a spectrum file's root
            _same(_attrs(g), SWEEP_POINT_ATTRS | {"rho"} | _spectrum_group_attrs(stored), f"attributes of {g.name}")
            assert json.loads(g.attrs["point_json"]) == point["values"] == {"rho": g.attrs["rho"]}
            assert g["exponents"][0] == point["max_exponent"]


def test_sweep_file_of_simulations(files):
    path, summary = files["sweep simulate"]
    with h5py.File(path, "r") as f:
        _same(_attrs(f), _expected_root(f, SWEEP_ROOT_ATTRS), "root attributes")
        assert f.attrs["kind"] == "sweep"
        _same(json.loads(f.attrs["sweep_json"]), SWEEP_SETTINGS, "keys of sweep_json")
        _same(_members(f), {"length=10": GROUP}, "members of /")
        g = f["length=10"]
        _same(_attrs(g), SWEEP_POINT_ATTRS | {"length"} | _simulation_attrs(g), f"attributes of {g.name}")
        _check_simulation_layout(g, "ks", g["t"].shape[0], 32)


# --- a running spectrum's checkpoint ------------------------------------------------------------------------------

def test_checkpoint_file(tmp_path):
    from solvers.lyapunov import EngineState

    from stchaos.storage import read_checkpoint, write_checkpoint

    settings = {"target": "lorenz63", "params": {}, "exponents": 2, "dt": 0.01, "t_total": 1.0}
    state = EngineState("average", 3, np.arange(3.0), np.eye(3)[:, :2], np.ones((10, 2)), np.ones(10))
    path = write_checkpoint(tmp_path / "run.h5", settings, state)
    with h5py.File(path, "r") as f:
        _same(_attrs(f), _expected_root(f, CHECKPOINT_ROOT_ATTRS), "root attributes")
        assert (f.attrs["kind"], f.attrs["status"]) == ("lyapunov_spectrum", "running")
        _same(_members(f), {"checkpoint": GROUP}, "members of /")
        g = f["checkpoint"]
        _same(_attrs(g), CHECKPOINT_ATTRS, "attributes of /checkpoint")
        _same(_members(g), CHECKPOINT_MEMBERS, "members of /checkpoint")
        for name, dims in CHECKPOINT_DIMS.items():
            _same(_attrs(g[name]), VARIABLE_ATTRS, f"attributes of {g[name].name}")
            assert _dims(g[name]) == dims, name
        assert g["log_r"].shape == (3, 2) and g["divergence"].shape == (3,)  # the intervals done
    back, resumed = read_checkpoint(path)
    assert back == settings and (resumed.phase, resumed.done) == ("average", 3)
    assert np.array_equal(resumed.log_r[:3], state.log_r[:3]) and np.array_equal(resumed.tangent, state.tangent)


# --- clv --out ------------------------------------------------------------------------------------------------

CLV_ROOT_ATTRS = {"kind", "system", "status", "settings_json", "created", "phase", "done", "summary_json",
                  "warnings_json"}  # and parameter_*, numerics_*
CLV_DIMS = {"component": ("component",), "exponent": ("exponent",), "r_row": ("r_row",), "interval": ("interval",),
            "sample": ("sample",), "r_factor": ("interval", "r_row", "exponent"), "sample_interval": ("sample",),
            "sample_state": ("sample", "component"), "sample_q": ("sample", "component", "exponent"),
            "state": ("component",), "tangent": ("component", "exponent"), "window_interval": ("window_interval",),
            "sample_time": ("sample",), "clv": ("sample", "component", "exponent"),
            "log_growth": ("window_interval", "exponent"), "exponents": ("exponent",),
            "exponents_qr": ("exponent",), "stderr": ("exponent",)}


def test_clv_file(tmp_path):
    from stchaos.run.clv import covariant_vectors

    path = tmp_path / "clv.h5"
    res = covariant_vectors("lorenz63", t_total=2, t_transient=1, t_align=1, t_backward=1, sample_every=0.5, out=path)
    with h5py.File(path, "r") as f:
        stored = json.loads(f.attrs["summary_json"])
        expected = (CLV_ROOT_ATTRS | _settings_attrs(stored["parameters"], "parameter_")
                    | _settings_attrs(stored["numerics"], "numerics_"))
        _same(_attrs(f), _expected_root(f, expected), "root attributes")
        _same(_members(f), {**{name: DS for name in CLV_DIMS}, "parameters": GROUP, "numerics": GROUP}, "members of /")
        for name, dims in CLV_DIMS.items():
            _same(_attrs(f[name]), VARIABLE_ATTRS, f"attributes of {f[name].name}")
            assert _dims(f[name]) == dims, name
        assert (f.attrs["kind"], f.attrs["status"]) == ("covariant_lyapunov_vectors", "complete")
        assert f["r_factor"].shape == (30, 3, 3) and f["clv"].shape == (5, 3, 3) and f["log_growth"].shape == (20, 3)
        assert stored == json.loads(json.dumps(res.to_dict()))
