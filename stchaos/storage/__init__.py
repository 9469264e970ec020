"""Files stchaos writes and reads: one module per file kind, all HDF5 readable with plain h5py.

=====================  ==========================================
module                 file
=====================  ==========================================
``atomic``             atomic writes, checks, attributes
``spectrum``           ``stchaos spectrum --out``
``checkpoint``         a running spectrum's checkpoint
``simulation``         ``stchaos simulate --out``
``scaling``            ``stchaos scaling --out``
``sweep``              ``stchaos sweep --out`` (and phase diagrams)
``series``             readers of users' series (CSV, NPY, HDF5)
=====================  ==========================================
"""

from stchaos.storage.atomic import atomic_path, check_writable, open_hdf5
from stchaos.storage.checkpoint import read_checkpoint, write_checkpoint
from stchaos.storage.scaling import read_scaling, write_scaling
from stchaos.storage.simulation import field_names, last_state, read_simulation, write_simulation
from stchaos.storage.spectrum import write_spectrum
from stchaos.storage.sweep import SWEEP_POINT_ATTRS, read_sweep, write_sweep_points

__all__ = ["atomic_path", "check_writable", "open_hdf5", "read_checkpoint", "write_checkpoint", "read_scaling", "write_scaling",
           "field_names", "last_state", "read_simulation", "write_simulation", "write_spectrum",
           "SWEEP_POINT_ATTRS", "read_sweep", "write_sweep_points"]
