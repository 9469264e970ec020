"""Readers for time series and space-time fields in CSV, NPY and HDF5 files.

Every reader returns a :class:`Series`: the numbers, the sampling interval
with where it came from, and a description of what was read. Problems with
the file (missing, unreadable, a missing column or dataset, non-numeric
values, inconsistent time stamps) raise :class:`~stchaos.errors.InputError`
with one line saying what is wrong and what would do: among them a text
file whose rows do not all have the header's number of cells (the line is
named), a header with no rows, and complex values (the estimators take real
series; no part is dropped silently). The numbers are not judged here (NaN,
constant series, length): the estimators check those.

Sampling interval, first found wins: ``--dt``; an attribute ``dt`` (or
``sampling_interval``) of the HDF5 dataset, then of the file root; the root
attribute ``save_every`` (files of ``stchaos simulate``); the spacing of a
time column ``t`` / ``time`` (CSV) or a root dataset ``t`` (HDF5). Without
any, exponents come out per sample.

Layout of a ``stchaos simulate`` file (a field reader default)::

    /t (n_saved,)   /x (n,)   /eps (n_saved, n)   /rho (n_saved, n)
    root attrs: kind="simulation", system, scene, status, save_every
    /parameters: one attribute per model parameter
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from stchaos.errors import InputError

TEXT_SUFFIXES = {".csv", ".tsv", ".txt", ".dat"}
NPY_SUFFIXES = {".npy"}
HDF5_SUFFIXES = {".h5", ".hdf5", ".hdf", ".he5"}
TIME_NAMES = ("t", "time")
#: Tolerance on the spacing of a time column or dataset: relative to the step, and to the
#: largest time (rounding of time stamps printed with 6 significant digits).
SPACING_RTOL, SPACING_ATOL = 1e-3, 1e-5


@dataclass
class Series:
    """Numbers read from a file, with their sampling interval.

    Attributes
    ----------
    data : ndarray
        ``(n,)`` for one series, ``(n, c)`` for several columns or a field.
    dt : float or None
        Sampling interval (``None``: unknown, exponents per sample).
    dt_source : str
        Where :attr:`dt` came from.
    source : str
        What was read (file, column or dataset).
    names : list of str
        Column names (CSV) or the dataset path.
    attrs : dict
        Root attributes of an HDF5 file.
    """

    data: np.ndarray = field(repr=False)
    dt: float | None
    dt_source: str
    source: str
    names: list = field(default_factory=list)
    attrs: dict = field(default_factory=dict, repr=False)


def _check_file(path) -> Path:
    path = Path(path)
    if not path.exists():
        raise InputError(f"no such file: {path}")
    if path.is_dir():
        raise InputError(f"{path} is a directory; give a CSV, NPY or HDF5 file")
    return path


def _kind(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix in TEXT_SUFFIXES:
        return "text"
    if suffix in NPY_SUFFIXES:
        return "npy"
    if suffix in HDF5_SUFFIXES:
        return "hdf5"
    raise InputError(f"cannot tell the format of {path.name} from its extension; use .csv (or .tsv, .txt, "
                     ".dat), .npy, or .h5 (.hdf5)")


def _spacing(t, what: str) -> float:
    """The step of evenly spaced times (to rounding of about 6 significant digits)."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise InputError(f"{what} must hold at least 2 times to give a sampling interval")
    if not np.all(np.isfinite(t)):
        raise InputError(f"{what} holds NaN or inf; fix the time stamps, or give dt=")
    step = np.diff(t)
    dt = float((t[-1] - t[0]) / (t.size - 1))
    tol = SPACING_RTOL * abs(dt) + SPACING_ATOL * float(np.max(np.abs(t)))
    if dt <= 0 or float(np.max(np.abs(step - dt))) > tol:
        raise InputError(f"{what} is not evenly spaced (steps from {step.min():g} to {step.max():g}); "
                         "resample the series evenly, or give dt=")
    return dt


def _given_dt(dt) -> float | None:
    if dt is None:
        return None
    dt = float(dt)
    if not math.isfinite(dt) or dt <= 0:
        raise InputError(f"dt={dt:g}: must be a positive finite number")
    return dt


# --- text ------------------------------------------------------------------------------------


def _delimiter(line: str):
    for d in (",", "\t", ";"):
        if d in line:
            return d
    return None  # whitespace


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _split(line: str, delim) -> list:
    return [c.strip().strip('"').strip("'") for c in (line.split(delim) if delim else line.split())]


def _pick_columns(spec, names: list, n_cols: int, path: Path) -> list:
    """Column indices from ``"x"``, ``"2"``, ``"x,y"`` (names or 0-based indices)."""
    out = []
    for item in str(spec).split(","):
        item = item.strip()
        if item in names:
            out.append(names.index(item))
        elif item.lstrip("-").isdigit():
            idx = int(item)
            if not 0 <= idx < n_cols:
                raise InputError(f"{path.name} has {n_cols} columns (0 to {n_cols - 1}); column {idx} does not exist")
            out.append(idx)
        else:
            known = ", ".join(names) if names else f"indices 0 to {n_cols - 1} (no header)"
            raise InputError(f"{path.name} has no column {item!r}; columns: {known}")
    return out


def read_text(path, column=None, dt=None, *, multi: bool = False) -> Series:
    """Read columns of a delimited text file (comma, tab, semicolon or whitespace).

    Parameters
    ----------
    path : path
    column : str or int, optional
        A column name or 0-based index; with ``multi``, several separated by
        commas. ``None``: the only column that is not time, or with ``multi``
        every column that is not time.
    dt : float, optional
        Overrides the spacing of a time column.
    multi : bool
        Allow several columns (returns ``(n, c)``).
    """
    path = _check_file(path)
    try:
        with open(path, encoding="utf-8") as fh:
            first = ""
            for first in fh:
                if first.strip() and not first.lstrip().startswith("#"):
                    break
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read {path} as text: {err}") from None
    if not first.strip():
        raise InputError(f"{path} is empty")
    delim = _delimiter(first)
    cells = _split(first, delim)
    header = not all(_is_number(c) for c in cells)
    names = cells if header else []
    n_cols = len(cells)
    time_cols = [i for i, name in enumerate(names) if name.lower() in TIME_NAMES]
    if column is None:
        cols = [i for i in range(n_cols) if i not in time_cols]
        if not cols:
            raise InputError(f"{path.name} has only a time column; there is no series to read")
        if len(cols) > 1 and not multi:
            known = ", ".join(names[i] for i in cols) if names else f"0 to {n_cols - 1}"
            raise InputError(f"{path.name} has {len(cols)} data columns ({known}); choose one with column=")
    else:
        if isinstance(column, (int, np.integer)):
            column = str(int(column))
        cols = _pick_columns(column, names, n_cols, path)
        if len(cols) > 1 and not multi:
            raise InputError(f"this estimator takes one column, got {len(cols)} ({column}); give one with column=")
    n_rows = _check_rows(path, delim, n_cols, header)
    if n_rows == 0:
        raise InputError(f"{path.name} has a header but no rows of numbers")
    use = cols + ([time_cols[0]] if time_cols else [])
    try:
        table = np.loadtxt(path, delimiter=delim, skiprows=_header_rows(path) if header else 0, usecols=use,
                           ndmin=2, comments="#")
    except ValueError as err:
        msg = str(err).splitlines()[0]
        what = ", ".join(names[i] if names else str(i) for i in cols)
        raise InputError(f"column {what} of {path.name} is not numeric ({msg}); give a numeric column") from None
    if table.shape[0] == 0:
        raise InputError(f"{path.name} has a header but no rows")
    data = table[:, : len(cols)]
    label = [names[i] if names else str(i) for i in cols]
    given = _given_dt(dt)
    if given is not None:
        dt_v, dt_src = given, "--dt"
    elif time_cols:
        dt_v, dt_src = _spacing(table[:, -1], f"time column {names[time_cols[0]]!r}"), \
            f"spacing of column {names[time_cols[0]]!r}"
    else:
        dt_v, dt_src = None, "none (exponents per sample)"
    data = data[:, 0] if (len(cols) == 1 and not multi) else data
    return Series(data=data, dt=dt_v, dt_source=dt_src, source=f"{path} column(s) {', '.join(label)}", names=label)


def _check_rows(path: Path, delim, n_cols: int, header: bool) -> int:
    """The number of data rows; InputError at the first row whose number of cells is not ``n_cols``.

    Blank lines and ``#`` comments are skipped, as ``numpy.loadtxt`` does;
    the first row that is not one is the header (when ``header``) or data.
    """
    rows = 0
    first = True
    with open(path, encoding="utf-8") as fh:
        for number, line in enumerate(fh, 1):
            text = line.split("#", 1)[0]
            if not text.strip():
                continue
            if first and header:
                first = False
                continue
            first = False
            cells = text.count(delim) + 1 if delim else len(text.split())
            if cells != n_cols:
                what = "the header" if header else "the first row"
                raise InputError(f"{path.name} line {number} has {cells} cell{'s' * (cells != 1)}, {what} has "
                                 f"{n_cols}; give every row the same columns")
            rows += 1
    return rows


def _header_rows(path: Path) -> int:
    """Rows up to and including the header (comments and blank lines before it count)."""
    with open(path, encoding="utf-8") as fh:
        for i, line in enumerate(fh):
            if line.strip() and not line.lstrip().startswith("#"):
                return i + 1
    return 0


# --- npy -------------------------------------------------------------------------------------


def _select_columns(arr, column, multi, path, what, kind, name_of, too_many):
    """Pick ``column`` of a (time, column) array, or accept a 1-D series; ``(array, labels)``.

    ``what`` names the source in messages ("x.npy", "dataset /a"), ``kind`` says
    what a 2-D source is called, ``name_of`` labels a picked column.
    """
    label = [what.removeprefix("dataset ")]
    if column is not None:
        if arr.ndim != 2:
            raise InputError(f"{what} is {arr.ndim}-D (shape {arr.shape}); column= needs a 2-D (time, column) {kind}")
        cols = _pick_columns(str(column), [], arr.shape[1], path)
        arr = arr[:, cols]
        label = [name_of(c) for c in cols]
        if len(cols) == 1 and not multi:
            arr = arr[:, 0]
    elif arr.ndim == 2 and not multi:
        if arr.shape[1] == 1:
            arr = arr[:, 0]
        else:
            raise InputError(f"{what} is 2-D (shape {arr.shape}); choose a column with column=I")
    if arr.ndim > 2:
        raise InputError(f"{what} is {arr.ndim}-D (shape {arr.shape}); {too_many}")
    return arr, label


def read_npy(path, column=None, dt=None, *, multi: bool = False) -> Series:
    """Read a ``.npy`` array: 1-D, or 2-D (time, column) with ``column`` a 0-based index."""
    path = _check_file(path)
    try:
        arr = np.load(path, allow_pickle=False)
    except (ValueError, OSError) as err:
        raise InputError(f"cannot read {path} as a .npy array: {str(err).splitlines()[0]}") from None
    if np.iscomplexobj(arr):
        raise InputError(f"{path.name} holds complex values ({arr.dtype}); the estimators take real series: save "
                         "the real part, the imaginary part or the modulus (np.real, np.imag, np.abs) as its own array")
    if not np.issubdtype(arr.dtype, np.number) and arr.dtype != np.bool_:
        raise InputError(f"{path.name} holds {arr.dtype} values, not numbers; save a numeric array")
    arr, label = _select_columns(arr, column, multi, path, path.name, "array", str,
                                 "give a 1-D series or a 2-D (time, column) array")
    given = _given_dt(dt)
    src = "--dt" if given is not None else "none (exponents per sample)"
    return Series(data=np.asarray(arr, dtype=float), dt=given, dt_source=src,
                  source=f"{path}" + (f" column(s) {', '.join(label)}" if column is not None else ""), names=label)


# --- hdf5 ------------------------------------------------------------------------------------


@contextlib.contextmanager
def _open_h5(path: Path):
    import h5py

    try:
        f = h5py.File(path, "r")
    except OSError as err:
        raise InputError(f"cannot open {path} as HDF5: {str(err).splitlines()[0]}") from None
    try:
        with f:
            yield f
    except OSError as err:  # the header read, the data did not
        raise InputError(f"{path} is damaged and cannot be read ({str(err).splitlines()[0]}); "
                         "use an intact copy") from None


def _datasets(f) -> list:
    import h5py

    names = []
    f.visititems(lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset) else None)
    return names


def _attr_float(attrs, *names):
    for name in names:
        if name in attrs:
            try:
                value = float(np.asarray(attrs[name]).reshape(-1)[0])
            except (TypeError, ValueError, IndexError):
                continue
            if math.isfinite(value) and value > 0:
                return value, name
    return None, None


def _h5_dt(f, ds, dt, n_rows: int):
    given = _given_dt(dt)
    if given is not None:
        return given, "--dt"
    v, name = _attr_float(ds.attrs, "dt", "sampling_interval")
    if v is not None:
        return v, f"attribute {name!r} of dataset {ds.name}"
    v, name = _attr_float(f.attrs, "dt", "sampling_interval", "save_every")
    if v is not None:
        return v, f"root attribute {name!r}"
    import h5py

    for tname in TIME_NAMES:
        t = f.get(tname)
        if isinstance(t, h5py.Dataset) and t.ndim == 1 and t.shape[0] == n_rows and t.name != ds.name:
            return _spacing(t[()], f"dataset {t.name}"), f"spacing of dataset {t.name}"
    return None, "none (exponents per sample)"


def _h5_dataset(f, path: Path, dataset):
    import h5py

    names = _datasets(f)
    if dataset is None:
        data_names = [n for n in names if n.split("/")[-1] not in TIME_NAMES + ("x",)]
        if len(data_names) != 1:
            shown = ", ".join(names[:12]) + (" ..." if len(names) > 12 else "") if names else "none"
            raise InputError(f"{path.name} holds {len(names)} datasets ({shown}); choose one with dataset=PATH")
        dataset = data_names[0]
    obj = f.get(dataset)
    if obj is None:
        shown = ", ".join(names[:12]) + (" ..." if len(names) > 12 else "") if names else "none"
        raise InputError(f"{path.name} has no dataset {dataset!r}; datasets: {shown}")
    if not isinstance(obj, h5py.Dataset):
        raise InputError(f"{dataset!r} in {path.name} is a group, not a dataset; give the path of a dataset")
    if obj.dtype.kind == "c":
        raise InputError(f"dataset {dataset!r} in {path.name} holds complex values ({obj.dtype}); the estimators "
                         "take real series: store the real part, the imaginary part or the modulus as a dataset")
    if obj.dtype.kind not in "biuf":
        raise InputError(f"dataset {dataset!r} in {path.name} holds {obj.dtype} values, not numbers")
    return obj


def read_hdf5(path, dataset=None, column=None, dt=None, *, multi: bool = False) -> Series:
    """Read a numeric HDF5 dataset: 1-D, or 2-D (time, column) with ``column`` a 0-based index."""
    path = _check_file(path)
    with _open_h5(path) as f:
        ds = _h5_dataset(f, path, dataset)
        arr = np.asarray(ds[()], dtype=float)
        arr, label = _select_columns(arr, column, multi, path, f"dataset {ds.name}", "dataset",
                                     lambda c: f"{ds.name}[:, {c}]", "give a 1-D or 2-D dataset")
        dt_v, dt_src = _h5_dt(f, ds, dt, arr.shape[0] if arr.ndim else 0)
        attrs = {k: _plain(v) for k, v in f.attrs.items()}
    return Series(data=arr, dt=dt_v, dt_source=dt_src, source=f"{path}:{', '.join(label)}", names=label, attrs=attrs)


def _plain(value):
    if isinstance(value, bytes):
        return value.decode(errors="replace")
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def read_series(path, column=None, dataset=None, dt=None, *, multi: bool = False) -> Series:
    """Read a series from a CSV / text, NPY or HDF5 file (format from the extension).

    Parameters
    ----------
    path : path
    column : str or int, optional
        Column name or 0-based index (text), or column index of a 2-D array
        or dataset; with ``multi``, several separated by commas.
    dataset : str, optional
        HDF5 dataset path (needed when the file holds several).
    dt : float, optional
        Sampling interval; overrides what the file says.
    multi : bool
        Allow several columns (``data`` of shape ``(n, c)``).

    Raises
    ------
    InputError
    """
    path = _check_file(path)
    kind = _kind(path)
    if dataset is not None and kind != "hdf5":
        raise InputError(f"dataset= applies to HDF5 files; {path.name} is not one")
    if kind == "text":
        return read_text(path, column, dt, multi=multi)
    if kind == "npy":
        return read_npy(path, column, dt, multi=multi)
    return read_hdf5(path, dataset, column, dt, multi=multi)


def read_field(path, field: str = "rho", dataset=None, dt=None) -> Series:
    """Read a space-time field ``(time, space)`` from HDF5 (a ``stchaos simulate`` file or any dataset).

    Parameters
    ----------
    path : path
    field : str
        Root dataset of a simulation file (``rho`` or ``eps``).
    dataset : str, optional
        Any dataset path; overrides ``field``.
    dt : float, optional
        Time between rows; otherwise ``save_every`` or the spacing of ``t``.

    Raises
    ------
    InputError
        A missing file or dataset, or a dataset that is not 2-D.
    """
    path = _check_file(path)
    if _kind(path) != "hdf5":
        raise InputError(f"{path.name} is not an HDF5 file; a field is read from .h5 (the file 'stchaos simulate' "
                         "writes, or any dataset shaped (time, space))")
    with _open_h5(path) as f:
        ds = _h5_dataset(f, path, dataset if dataset is not None else field)
        if ds.ndim != 2:
            raise InputError(f"dataset {ds.name} of {path.name} is {ds.ndim}-D (shape {ds.shape}); a field must be "
                             "2-D (time, space): give a (time, space) dataset with dataset=")
        arr = np.asarray(ds[()], dtype=float)
        dt_v, dt_src = _h5_dt(f, ds, dt, arr.shape[0])
        attrs = {k: _plain(v) for k, v in f.attrs.items()}
        name = ds.name
    return Series(data=arr, dt=dt_v, dt_source=dt_src, source=f"{path}:{name}", names=[name], attrs=attrs)
