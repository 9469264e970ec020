"""Readers for CSV / NPY / HDF5 series and fields: columns, datasets, the sampling interval, errors."""

import h5py
import numpy as np
import pytest

from stchaos.errors import InputError
from stchaos.storage.series import read_field, read_series


@pytest.fixture
def csv_file(tmp_path):
    t = 0.05 * np.arange(200)
    data = np.column_stack([t, np.sin(t), np.cos(t)])
    path = tmp_path / "s.csv"
    np.savetxt(path, data, delimiter=",", header="t,x,y", comments="", fmt="%.8g")
    return path, data


def test_csv_column_by_name_and_index(csv_file):
    path, data = csv_file
    s = read_series(path, column="x")
    np.testing.assert_allclose(s.data, data[:, 1], rtol=1e-7)
    assert s.dt == pytest.approx(0.05) and s.dt_source == "spacing of column 't'"
    s2 = read_series(path, column=2)
    np.testing.assert_allclose(s2.data, data[:, 2], rtol=1e-7)
    multi = read_series(path, multi=True)
    assert multi.data.shape == (200, 2) and multi.names == ["x", "y"]
    assert read_series(path, column="x", dt=0.5).dt == 0.5


def test_csv_without_header_whitespace(tmp_path):
    path = tmp_path / "s.txt"
    np.savetxt(path, np.column_stack([np.arange(50.0), np.arange(50.0) ** 2]))
    s = read_series(path, column=1)
    assert s.data[3] == 9.0 and s.dt is None and "per sample" in s.dt_source


def test_csv_errors(csv_file, tmp_path):
    path, _ = csv_file
    with pytest.raises(InputError, match="choose one with column="):
        read_series(path)
    with pytest.raises(InputError, match="no column 'z'; columns: t, x, y"):
        read_series(path, column="z")
    with pytest.raises(InputError, match="column 7 does not exist"):
        read_series(path, column=7)
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x\n0,1.0\n1,abc\n2,3\n")
    with pytest.raises(InputError, match="not numeric"):
        read_series(bad, column="x")
    uneven = tmp_path / "uneven.csv"
    uneven.write_text("t,x\n0,1\n1,2\n3,3\n4,5\n")
    with pytest.raises(InputError, match="not evenly spaced"):
        read_series(uneven, column="x")
    assert read_series(uneven, column="x", dt=1.0).dt == 1.0  # --dt decides
    with pytest.raises(InputError, match="no such file"):
        read_series(tmp_path / "missing.csv")
    odd = tmp_path / "x.xyz"
    odd.write_text("1\n2\n")
    with pytest.raises(InputError, match="extension"):
        read_series(odd)


def test_npy(tmp_path):
    p1 = tmp_path / "a.npy"
    np.save(p1, np.arange(10.0))
    s = read_series(p1)
    assert s.data.shape == (10,) and s.dt is None
    p2 = tmp_path / "b.npy"
    np.save(p2, np.arange(20.0).reshape(10, 2))
    assert read_series(p2, column=1).data[1] == 3.0
    with pytest.raises(InputError, match="choose a column"):
        read_series(p2)
    p3 = tmp_path / "c.npy"
    np.save(p3, np.array(["a", "b"]))
    with pytest.raises(InputError, match="not numbers"):
        read_series(p3)


def _simulation_file(path, n_t=100, n=16, save_every=0.5):
    t = save_every * np.arange(n_t)
    rng = np.random.default_rng(0)
    with h5py.File(path, "w") as f:
        f.attrs.update(kind="simulation", system="elastomer", scene="kymchaos", status="complete",
                       save_every=save_every)
        f.create_dataset("t", data=t)
        f.create_dataset("x", data=np.linspace(0, 30, n, endpoint=False))
        f.create_dataset("eps", data=rng.random((n_t, n)))
        f.create_dataset("rho", data=rng.random((n_t, n)))
        f.create_group("parameters").attrs["zeta1"] = 1.0
    return path


def test_hdf5_series_and_dt_sources(tmp_path):
    path = tmp_path / "s.h5"
    with h5py.File(path, "w") as f:
        f.create_dataset("obs/a", data=np.arange(30.0)).attrs["dt"] = 0.2
        f.create_dataset("obs/b", data=np.arange(30.0) * 2)
        f.create_dataset("two", data=np.ones((30, 3)))
        f.create_dataset("t", data=0.1 * np.arange(30))
    s = read_series(path, dataset="obs/a")
    assert s.dt == 0.2 and "attribute 'dt'" in s.dt_source
    s = read_series(path, dataset="obs/b")
    assert s.dt == pytest.approx(0.1) and s.dt_source == "spacing of dataset /t"
    assert read_series(path, dataset="two", column=2).data.shape == (30,)
    with pytest.raises(InputError, match="choose one with dataset="):
        read_series(path)
    with pytest.raises(InputError, match="no dataset 'nope'; datasets: obs/a, obs/b"):
        read_series(path, dataset="nope")
    with pytest.raises(InputError, match="is a group"):
        read_series(path, dataset="obs")
    with pytest.raises(InputError, match="cannot open"):
        bad = tmp_path / "bad.h5"
        bad.write_text("not hdf5")
        read_series(bad, dataset="x")


def test_read_field_of_a_simulation_file(tmp_path):
    path = _simulation_file(tmp_path / "sim.h5")
    f = read_field(path)
    assert f.data.shape == (100, 16) and f.dt == 0.5 and f.dt_source == "root attribute 'save_every'"
    assert read_field(path, field="eps").names == ["/eps"]
    assert read_field(path, dt=2.0).dt == 2.0
    with pytest.raises(InputError, match="must be\\s+2-D|2-D \\(time, space\\)"):
        read_field(path, dataset="t")
    with pytest.raises(InputError, match="no dataset 'u'"):
        read_field(path, field="u")
