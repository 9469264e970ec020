"""The conventions that make every stchaos HDF5 file a netCDF-4 file, written with h5py.

``xarray.open_dataset(path, engine="h5netcdf")`` (or ``group=...`` for a
group that holds a result) shows the coordinates and the data of a file, and
plain h5py reads the same datasets and attributes as before:

* **Dimensions** are HDF5 dimension scales (:func:`dimension`), each with a
  coordinate variable of its own name: ``t`` and ``x`` (simulations),
  ``exponent`` (1..k), ``interval`` (1..n, the QR intervals averaged),
  ``component`` (0..dim-1, the state vector's entries), ``length`` (size
  scaling), ``member`` (ensembles: :func:`member_dimension`). A data variable
  (:func:`variable`) names its dimensions by attaching their scales.
* **Every dataset** has ``units`` and ``long_name``. The models are
  nondimensional: ``units`` is ``"1"`` for dimensionless numbers and indices,
  ``"time"``/``"length"`` for the model's time and length, ``"1/time"`` (or
  ``"1/iteration"`` for maps) for exponents.
* **Parameters and numerics** stay in the groups ``parameters`` and
  ``numerics`` (one attribute per entry, for h5py users) and are repeated as
  attributes of the group holding the result, prefixed ``parameter_`` and
  ``numerics_`` (``parameter_rho``, ``numerics_dt``), which
  ``xarray.open_dataset`` shows (:func:`write_settings`).
* **Booleans** are the strings ``"true"`` and ``"false"`` (no integer stands
  for a boolean); :func:`read_value` turns them back into ``bool``.
* **Missing values** are left out: an attribute whose value is None is not
  written. Arrays with missing entries declare them with ``_FillValue``
  (NaN), which xarray masks. JSON documents stored as attributes (``*_json``)
  use ``null`` and never contain NaN (:func:`dumps`).
* **Provenance** (:mod:`stchaos.provenance`) is on the root of every file:
  ``provenance_json`` and, flat, ``stchaos_version``, ``git_commit`` (left out
  outside a checkout) and ``command`` (:func:`write_provenance`).

Files written before these conventions stored booleans as 0/1 and missing
values as the string ``"none"``; :func:`read_value` and :func:`read_flag`
read both forms.

References
----------
NetCDF Users Guide, "NetCDF-4 Format with HDF5": dimension scales as netCDF dimensions.
https://docs.unidata.ucar.edu/netcdf-c/current/file_format_specifications.html
CF Conventions 1.11, sections 2.5.1 (missing data, ``_FillValue``) and 3.1 (``units``), 3.2 (``long_name``).
"""

from __future__ import annotations

import json
import math

import numpy as np

TRUE, FALSE = "true", "false"
PARAMETER_PREFIX, NUMERICS_PREFIX = "parameter_", "numerics_"


# --- attributes -----------------------------------------------------------------------------------------------

def attr_value(value):
    """``value`` as an attribute: booleans as "true"/"false", NumPy scalars as Python ones; None stays None (omit)."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)):
        return TRUE if value else FALSE
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        if all(isinstance(v, str) for v in value):
            return [str(v) for v in value]
        return np.asarray(value)
    if isinstance(value, dict):
        return dumps(value)
    return value


def set_attrs(obj, mapping: dict) -> None:
    """Set the attributes of ``mapping`` on an h5py object; a None value removes (or does not write) it."""
    for name, value in mapping.items():
        stored = attr_value(value)
        if stored is None:
            if name in obj.attrs:
                del obj.attrs[name]
        else:
            obj.attrs[name] = stored


def read_value(raw):
    """An attribute as h5py reads it, as Python: "true"/"false" -> bool, "none" (older files) -> None."""
    if isinstance(raw, bytes):
        raw = raw.decode()
    if isinstance(raw, str):
        return {TRUE: True, FALSE: False, "none": None}.get(raw, raw)
    if isinstance(raw, np.generic):
        return raw.item()
    if isinstance(raw, np.ndarray):
        return [read_value(v) for v in raw.tolist()] if raw.dtype.kind in "OSU" else raw
    return raw


def read_attrs(attrs) -> dict:
    """Every attribute of an h5py object through :func:`read_value`."""
    return {name: read_value(value) for name, value in attrs.items()}


def read_flag(raw) -> bool:
    """A boolean attribute: "true"/"false", or 0/1 in files written before the strings."""
    value = read_value(raw)
    if isinstance(value, str):
        raise ValueError(f"not a boolean: {value!r}")
    return bool(value)


def _finite(obj):
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _finite(obj.tolist())
    if isinstance(obj, np.generic):
        return _finite(obj.item())
    return obj


def dumps(obj, default=None) -> str:
    """JSON text for a ``*_json`` attribute: a value that is not finite becomes null (JSON has no NaN)."""
    return json.dumps(_finite(obj), allow_nan=False, default=default)


# --- dimensions and variables ---------------------------------------------------------------------------------

def dimension(group, name: str, values, units: str, long_name: str):
    """A netCDF dimension with its coordinate variable: the dataset ``name`` made a dimension scale."""
    ds = group.create_dataset(name, data=np.asarray(values))
    ds.attrs["units"] = units
    ds.attrs["long_name"] = long_name
    ds.make_scale(name)
    return ds


def index_dimension(group, name: str, size: int, long_name: str, start: int = 1):
    """A dimension whose coordinate is an index ``start, start+1, ...`` (units "1")."""
    return dimension(group, name, np.arange(start, start + size, dtype=np.int64), "1", long_name)


def variable(group, name: str, data, dims, units: str, long_name: str, fill: float | None = None, **create):
    """A data variable over the dimensions ``dims`` (datasets from :func:`dimension`, one per axis).

    ``fill``: the value that marks a missing entry (written as ``_FillValue``); ``create`` goes to
    ``h5py.Group.create_dataset`` (compression, chunks).
    """
    data = np.asarray(data)
    if len(dims) != data.ndim:
        raise ValueError(f"{name}: {data.ndim} axes but {len(dims)} dimensions")
    if fill is not None:
        create["fillvalue"] = fill
    ds = group.create_dataset(name, data=data, **create)
    ds.attrs["units"] = units
    ds.attrs["long_name"] = long_name
    if fill is not None:
        ds.attrs["_FillValue"] = np.asarray(fill, dtype=data.dtype)
    for axis, dim in enumerate(dims):
        ds.dims[axis].attach_scale(dim)
    return ds


def member_dimension(group, indices, long_name: str = "index of the ensemble member"):
    """The ``member`` dimension of an ensemble: its coordinate holds the members' indices.

    Arrays over members are :func:`variable` with this dimension first; one
    member's full result is a group (``members/m=<i>``) laid out by
    :func:`stchaos.storage.spectrum.write_spectrum_group`.
    """
    return dimension(group, "member", np.asarray(list(indices), dtype=np.int64), "1", long_name)


# --- settings and provenance ----------------------------------------------------------------------------------

def write_settings(group, parameters: dict, numerics: dict) -> None:
    """The groups ``parameters`` and ``numerics`` (one attribute per entry), repeated on ``group`` with prefixes."""
    for sub, prefix, values in (("parameters", PARAMETER_PREFIX, parameters), ("numerics", NUMERICS_PREFIX, numerics)):
        g = group.create_group(sub)
        set_attrs(g, values)
        set_attrs(group, {prefix + name: value for name, value in values.items()})


def write_provenance(group) -> None:
    """The provenance of the file (:func:`stchaos.provenance.record`) on ``group`` (the root)."""
    from stchaos import provenance

    record = provenance.record()
    set_attrs(group, {"provenance_json": dumps(record), "stchaos_version": record["stchaos_version"],
                      "git_commit": record["git_commit"], "command": record["command"]})
