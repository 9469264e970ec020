"""Move a state between grids of the same domain, conservatively.

Used to start runs at another resolution from a state computed on one grid
(``stchaos cost --initial FILE --knob n=...``): each field's cell averages
are remapped so that its integral is kept and a non-negative field stays
non-negative.
"""

from __future__ import annotations

import numpy as np

from stchaos.errors import InputError


def remap_cells(values: np.ndarray, n_new: int) -> np.ndarray:
    """Cell averages of ``values.size`` equal cells -> ``n_new`` equal cells of the same domain.

    The cumulative integral is interpolated linearly at the new cell edges
    and differenced (a piecewise-constant reconstruction in the old cells,
    so first-order accurate): the sum times the cell width is kept exactly
    (to round-off) and non-negative averages stay non-negative.
    """
    values = np.asarray(values, dtype=float)
    n_old = values.size
    cum = np.concatenate([[0.0], np.cumsum(values)]) / n_old  # integral over [0, x], x in units of the domain
    edges = np.interp(np.linspace(0.0, 1.0, n_new + 1), np.linspace(0.0, 1.0, n_old + 1), cum)
    return np.diff(edges) * n_new


def remap_state(y: np.ndarray, n_fields: int, n_new: int) -> np.ndarray:
    """A state of ``n_fields`` fields stored one after another, each remapped to ``n_new`` cells."""
    y = np.asarray(y, dtype=float).ravel()
    if n_fields < 1 or y.size % n_fields:
        raise InputError(f"a state of {y.size} numbers does not split into {n_fields} fields")
    return np.concatenate([remap_cells(f, n_new) for f in np.split(y, n_fields)])
