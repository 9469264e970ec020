"""Files stchaos writes and reads: one module per file kind, all netCDF-4 (HDF5) readable with h5py and xarray.

=====================  ==========================================
module                 file
=====================  ==========================================
``atomic``             atomic writes, checks before a run, readers that fail in one line
``lock``               one run per output file (``<out>.lock``)
``netcdf``             the netCDF-4 conventions: dimensions, units, booleans, missing values, provenance
``spectrum``           ``stchaos spectrum --out``
``checkpoint``         a running spectrum's checkpoint
``ensemble``           ``stchaos spectrum --ensemble N --out``
``simulation``         ``stchaos simulate --out``
``scaling``            ``stchaos scaling --out``
``sweep``              ``stchaos sweep --out`` (and phase diagrams)
``series``             readers of users' series (CSV, NPY, HDF5)
=====================  ==========================================
"""

from stchaos.storage.atomic import atomic_path, check_writable, open_hdf5
from stchaos.storage.lock import locks_output, output_lock
from stchaos.storage.checkpoint import mark_failed, read_checkpoint, write_checkpoint
from stchaos.storage.ensemble import read_ensemble, write_ensemble
from stchaos.storage.scaling import read_scaling, write_scaling
from stchaos.storage.simulation import field_names, last_state, read_simulation, write_simulation
from stchaos.storage.spectrum import write_spectrum
from stchaos.storage.sweep import SWEEP_POINT_ATTRS, read_sweep, read_sweep_grid, write_sweep_points

__all__ = ["locks_output", "output_lock", "mark_failed", "read_ensemble", "write_ensemble", "atomic_path", "check_writable", "open_hdf5", "read_checkpoint", "write_checkpoint", "read_scaling", "write_scaling",
           "field_names", "last_state", "read_simulation", "write_simulation", "write_spectrum",
           "SWEEP_POINT_ATTRS", "read_sweep", "read_sweep_grid", "write_sweep_points"]
