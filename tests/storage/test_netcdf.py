"""Files that describe themselves: every HDF5 file stchaos writes opens in xarray (netCDF-4 through h5netcdf)
with named dimensions, coordinates, units, its parameters and numerics, and its provenance; booleans and missing
values read back the same in xarray and plain h5py. The runs are shared with test_file_layout (conftest.py).
"""

from __future__ import annotations

import json
import warnings

import h5py
import numpy as np
import pytest

from stchaos import provenance
from stchaos.storage.netcdf import attr_value, read_flag, read_value, variable

xr = pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")


def _open(path, **kwargs):
    """The file as xarray opens it; a warning while opening (phony dimensions, say) fails the test."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return xr.open_dataset(path, engine="h5netcdf", **kwargs)


def _datasets(path) -> dict:
    """path inside the file -> h5py attributes, for every dataset of a file."""
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.setdefault(name, dict(obj.attrs)) if isinstance(obj, h5py.Dataset) else None)
    return out


def _all_attrs(path) -> dict:
    """path inside the file -> attributes, for the root and every group and dataset."""
    out = {}
    with h5py.File(path, "r") as f:
        out["/"] = dict(f.attrs)
        f.visititems(lambda name, obj: out.setdefault(name, dict(obj.attrs)))
    return out


KINDS = ["spectrum", "simulate ks", "simulate elastomer", "scaling", "sweep spectrum", "sweep simulate"]


def test_a_simulation_opens_with_coordinates_t_and_x_and_its_fields(files):
    path, summary = files["simulate elastomer"]
    with _open(path) as ds:
        assert set(ds.coords) == {"t", "x"} and set(ds.dims) == {"t", "x"}
        assert set(ds.data_vars) == {"eps", "rho"}
        assert ds["eps"].dims == ds["rho"].dims == ("t", "x")
        assert ds.sizes["t"] == summary["n_frames"] and ds.sizes["x"] == 32
        np.testing.assert_allclose(ds["t"].values, [0.0, 0.5, 1.0])
        assert (ds["t"].attrs["units"], ds["x"].attrs["units"]) == ("time", "length")
        # parameters and numerics as attributes xarray shows; a boolean as "true"
        assert ds.attrs["parameter_n"] == 32 and ds.attrs["numerics_save_every"] == 0.5
        assert ds.attrs["parameter_viscosity"] == "true"
        assert ds.attrs["field_names"] == ["eps", "rho"]
        assert ds.attrs["command"].startswith("stchaos simulate segregated")
        np.testing.assert_allclose(ds["rho"].values[-1].mean(), summary["fields"]["rho"]["mean_last"])


def test_a_spectrum_opens_with_an_exponent_dimension_of_its_own(files):
    path, summary = files["spectrum"]
    with _open(path) as ds:
        assert ds["exponents"].dims == ds["stderr"].dims == ("exponent",)
        assert ds["local_exponents"].dims == ("interval", "exponent")
        assert ds["final_state"].dims == ("component",)  # not the exponents' dimension
        assert list(ds["exponent"].values) == [1, 2, 3]
        assert ds.sizes["interval"] == summary["n_intervals"]
        np.testing.assert_array_equal(ds["exponents"].values, summary["exponents"])
        assert ds["exponents"].attrs["units"] == "1/time"
        assert ds.attrs["parameter_rho"] == 28.0 and ds.attrs["numerics_scheme"] == summary["numerics"]["scheme"]


def test_a_scaling_file_opens_with_a_length_dimension(files):
    path, summary = files["scaling"]
    with _open(path) as ds:
        assert list(ds["length"].values) == summary["lengths"] == [8.0, 10.0]
        assert ds["exponents"].dims == ("length", "exponent")
        assert ds["max_exponent"].dims == ds["ks_entropy"].dims == ("length",)
        np.testing.assert_array_equal(ds["exponents"].values, summary["exponents"])
        np.testing.assert_allclose(ds["ks_entropy"].values, summary["ks_entropy"])
    with _open(path, group="L=10") as one:  # one length's spectrum, as a dataset of its own
        assert one["final_tangent"].dims == ("component", "exponent")
        assert one.sizes["component"] == summary["grid_points"][1]
        assert one.attrs["is_map"] == "false"


def test_a_sweep_point_opens_as_a_dataset(files):
    path, summary = files["sweep spectrum"]
    point = summary["points"][0]
    with _open(path, group=point["group"]) as ds:
        assert ds["exponents"].dims == ("exponent",) and ds.attrs["status"] == "complete"
        assert ds["exponents"].values[0] == point["max_exponent"]
    path, _ = files["sweep simulate"]
    with _open(path, group="length=10") as ds:
        assert set(ds.coords) == {"t", "x"} and set(ds.data_vars) == {"u"}


@pytest.mark.parametrize("run", KINDS)
def test_every_dataset_has_units_and_a_long_name(files, run):
    path, _ = files[run]
    datasets = _datasets(path)
    assert datasets
    missing = {name: sorted({"units", "long_name"} - set(attrs)) for name, attrs in datasets.items()
               if not {"units", "long_name"} <= set(attrs)}
    assert not missing, missing


@pytest.mark.parametrize("run", KINDS)
def test_no_attribute_says_none_or_is_an_hdf5_boolean(files, run):
    path, _ = files[run]
    for where, attrs in _all_attrs(path).items():
        for name, value in attrs.items():
            assert not (isinstance(value, str) and value == "none"), f"{where}: {name}"
            assert not isinstance(value, (bool, np.bool_)), f"{where}: {name}"


def test_booleans_and_missing_values_read_back_the_same_in_h5py_and_xarray(files):
    from stchaos.storage import read_scaling, read_simulation

    ks, _ = files["simulate ks"]
    with h5py.File(ks, "r") as f:
        assert "scene" not in f.attrs  # no scene: no attribute, not the string 'none'
    with _open(ks) as ds:
        assert "scene" not in ds.attrs
    assert read_simulation(ks)["attrs"].get("scene") is None
    elastomer, _ = files["simulate elastomer"]
    data = read_simulation(elastomer)
    assert data["parameters"]["viscosity"] is True and data["attrs"]["parameter_viscosity"] is True
    with h5py.File(elastomer, "r") as f, _open(elastomer) as ds:
        assert f.attrs["parameter_viscosity"] == ds.attrs["parameter_viscosity"] == "true"
    scaling, _ = files["scaling"]
    _, done = read_scaling(scaling)
    assert all(res.is_map is False and res.full_spectrum is False for _, res in done.values())
    spectrum, summary = files["spectrum"]
    assert summary["numerics"]["tol"] is None
    with h5py.File(spectrum, "r") as f, _open(spectrum) as ds:
        assert "tol" not in f["numerics"].attrs and "numerics_tol" not in f.attrs and "numerics_tol" not in ds.attrs


def test_a_missing_array_entry_is_a_declared_fill_value(tmp_path):
    path = tmp_path / "fill.h5"
    with h5py.File(path, "w") as f:
        from stchaos.storage.netcdf import index_dimension

        dim = index_dimension(f, "length", 3, "a dimension")
        variable(f, "kaplan_yorke_dimension", [1.5, np.nan, 2.5], (dim,), "1", "with a gap", fill=np.nan)
    with h5py.File(path, "r") as f:
        assert np.isnan(f["kaplan_yorke_dimension"].attrs["_FillValue"])
        assert np.isnan(f["kaplan_yorke_dimension"][1])
    with _open(path) as ds:
        assert ds["kaplan_yorke_dimension"].isnull().values.tolist() == [False, True, False]


def test_attribute_values_old_and_new():
    assert attr_value(True) == "true" and attr_value(np.bool_(False)) == "false" and attr_value(None) is None
    assert attr_value(np.int64(3)) == 3 and isinstance(attr_value(np.int64(3)), int)
    assert read_value("true") is True and read_value("false") is False and read_value(np.float64(2.0)) == 2.0
    assert read_value("none") is None  # the missing value of files written before
    assert read_flag(1) is True and read_flag(np.int64(0)) is False  # booleans of files written before
    assert read_flag("true") is True
    with pytest.raises(ValueError):
        read_flag("maybe")


@pytest.mark.parametrize("run", KINDS)
def test_every_file_records_its_provenance(files, run):
    path, _ = files[run]
    with h5py.File(path, "r") as f:
        record = json.loads(f.attrs["provenance_json"])
    for package in ("numpy", "numba", "h5py", "scipy"):
        assert record[package] == __import__(package).__version__
    assert record["command"] == "stchaos " + " ".join(files.argv(run))
    with _open(path) as ds:
        assert ds.attrs["stchaos_version"] == record["stchaos_version"] and ds.attrs["command"] == record["command"]


def test_provenance_of_a_python_call(tmp_path):
    """Outside the CLI the outermost recorded call is the command; a nested recorded call does not replace it."""
    from stchaos.storage.checkpoint import write_checkpoint
    from solvers.lyapunov import EngineState

    seen = []

    @provenance.records_call
    def inner(x, y=2):
        seen.append(provenance.command())

    @provenance.records_call
    def outer(target, params=None, *, t_total=None, state=None):
        inner(1)
        seen.append(provenance.command())
        state = EngineState("average", 0, np.zeros(2), np.eye(2), np.zeros((4, 2)), np.zeros(4))
        write_checkpoint(tmp_path / "c.h5", {"target": target}, state)

    outer("lorenz63", t_total=100, state=np.zeros((2, 3)))
    assert seen == ["python: outer('lorenz63', t_total=100, state=<array 2x3>)"] * 2
    with h5py.File(tmp_path / "c.h5", "r") as f:
        assert f.attrs["command"] == seen[0]
    assert provenance.command().startswith("python: ")  # after the call: the script


def test_the_git_commit_is_the_checkout_of_the_package():
    from pathlib import Path

    commit, dirty = provenance.git_state()
    checkout = (Path(provenance.__file__).resolve().parents[1] / ".git").exists()
    if not checkout:
        assert (commit, dirty) == (None, None)
    else:
        assert commit is not None and len(commit) == 40 and dirty in (True, False)


def test_files_written_before_these_conventions_still_read(files, tmp_path):
    """Older files stored a missing scene as "none" and booleans as 0/1: the readers take both forms."""
    import shutil

    from stchaos.storage import last_state, read_scaling, read_simulation

    old = shutil.copyfile(files["simulate ks"][0], tmp_path / "old_sim.h5")
    with h5py.File(old, "a") as f:
        f.attrs["scene"] = "none"
        f["parameters"].attrs["flag"] = 1
    data = read_simulation(old)
    assert data["attrs"]["scene"] is None and data["parameters"]["flag"] == 1
    np.testing.assert_array_equal(last_state(old), data["u"][-1])
    old = shutil.copyfile(files["scaling"][0], tmp_path / "old_scaling.h5")
    with h5py.File(old, "a") as f:
        for name in ("L=8", "L=10"):
            f[name].attrs["is_map"], f[name].attrs["full_spectrum"] = 0, 0
    _, done = read_scaling(old)
    assert sorted(done) == [8.0, 10.0] and all(not res.is_map and not res.full_spectrum for _, res in done.values())
