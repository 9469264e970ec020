"""Writing files safely: checks before a long run, atomic replacement, attributes h5py can store.

Every writer in :mod:`stchaos.storage` writes to a temporary name unique to
its process beside the final file and moves it into place
(:func:`atomic_path`), so a crash never leaves a half-written file under the
final name and two processes never write the same temporary file.
"""

from __future__ import annotations

import contextlib
import os
import time
from pathlib import Path

import numpy as np

from stchaos.errors import InputError


def h5_attr(value):
    """A value h5py can store as an attribute (None becomes the string 'none', booleans 0/1)."""
    if value is None:
        return "none"
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    return value


def now() -> str:
    """The local time, as the files record it."""
    return time.strftime("%Y-%m-%dT%H:%M:%S%z")


def check_writable(path) -> None:
    """Raise InputError unless a file can be created at ``path`` (checked before long runs)."""
    path = Path(path)
    parent = path.resolve().parent
    if not parent.is_dir():
        raise InputError(f"cannot write {path}: directory {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise InputError(f"cannot write {path}: directory {parent} is not writable")


def temporary_name(path: Path) -> Path:
    """The temporary name a process writes ``path`` under before moving it into place."""
    return path.with_name(f"{path.name}.{os.getpid()}.partial")


@contextlib.contextmanager
def atomic_path(path, copy_existing: bool = False):
    """Yield a temporary path to write; on success it replaces ``path``, on failure it is removed.

    With ``copy_existing`` the temporary file starts as a copy of ``path`` (if
    that exists), for writers that add to a file.
    """
    import shutil

    path = Path(path)
    tmp = temporary_name(path)
    if copy_existing and path.is_file():
        shutil.copyfile(path, tmp)
    try:
        yield tmp
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    os.replace(tmp, path)


def open_hdf5(path):
    """Open an HDF5 file for reading, or raise InputError saying why not."""
    import h5py

    path = Path(path)
    if not path.is_file():
        raise InputError(f"file {path} does not exist")
    try:
        return h5py.File(path, "r")
    except OSError:
        raise InputError(f"{path} is not a readable HDF5 file") from None


def write_settings(group, parameters: dict, numerics: dict) -> None:
    """The ``parameters`` and ``numerics`` groups, one attribute per entry."""
    g = group.create_group("parameters")
    for name, value in parameters.items():
        g.attrs[name] = h5_attr(value)
    g = group.create_group("numerics")
    for name, value in numerics.items():
        g.attrs[name] = h5_attr(value)
