"""Myosin domains in a periodic space-time field: how many, where, how fast they move.

A *domain* is a connected run of cells (periodic) where the field exceeds
``threshold`` times its spatial maximum. Its position is the circular mean
of the field over the run, so a domain crossing the boundary is handled, and
positions are unwrapped in time to give a velocity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class DomainTrack:
    """Domains of a field over time and the motion of the largest one.

    Attributes
    ----------
    counts : ndarray of int, shape (n_times,)
        Number of domains in each frame.
    position : ndarray, shape (n_times,)
        Unwrapped position of the largest domain.
    speed : float
        Least-squares slope of ``position`` against time.
    speed_spread : float
        Standard deviation of the frame-to-frame speeds.
    threshold : float
        Fraction of the spatial maximum that delimits a domain.
    """

    counts: np.ndarray
    position: np.ndarray
    speed: float
    speed_spread: float
    threshold: float


def periodic_runs(mask: np.ndarray) -> list[np.ndarray]:
    """Index arrays of the runs of True cells of a periodic 0/1 row (a run may wrap around)."""
    if mask.all() or not mask.any():
        return [np.arange(mask.size)] if mask.all() else []
    start = int(np.argmin(mask))  # a False cell: start the scan there
    order = (np.arange(mask.size) + start) % mask.size
    runs, current = [], []
    for i in order:
        if mask[i]:
            current.append(i)
        elif current:
            runs.append(np.array(current))
            current = []
    if current:
        runs.append(np.array(current))
    return runs


def domains_in_frame(row: np.ndarray, threshold: float = 0.5) -> list[np.ndarray]:
    """Index arrays of the periodic runs where ``row > threshold * max(row)``."""
    return periodic_runs(row > threshold * row.max())


def _circular_position(row, cells, length, level):
    """Circular mean of the excess over ``level`` (weights vanish at the run's edges: no jumps)."""
    n = row.size
    phase = np.exp(2j * np.pi * (cells + 0.5) / n)
    z = np.sum((row[cells] - level) * phase)
    return (np.angle(z) % (2 * np.pi)) / (2 * np.pi) * length


def track_domains(field: np.ndarray, times: np.ndarray, length: float, threshold: float = 0.5) -> DomainTrack:
    """Count the domains of ``field`` (time, space) and follow the largest one.

    Parameters
    ----------
    field : ndarray, shape (n_times, n)
    times : ndarray, shape (n_times,)
    length : float
        Period of the domain.
    threshold : float
        Fraction of each frame's maximum that delimits a domain.
    """
    field = np.asarray(field, dtype=float)
    times = np.asarray(times, dtype=float)
    if field.ndim != 2 or field.shape[0] != times.size or times.size < 3:
        raise ValueError("need a (time, space) field with at least 3 frames and matching times")
    counts = np.empty(times.size, dtype=int)
    pos = np.empty(times.size)
    for i, row in enumerate(field):
        runs = domains_in_frame(row, threshold)
        counts[i] = len(runs)
        biggest = max(runs, key=lambda cells: row[cells].sum())
        pos[i] = _circular_position(row, biggest, length, threshold * row.max())
    unwrapped = np.unwrap(pos * 2 * np.pi / length) * length / (2 * np.pi)
    speed = float(np.polyfit(times, unwrapped, 1)[0])
    speeds = np.diff(unwrapped) / np.diff(times)
    return DomainTrack(counts, unwrapped, speed, float(np.std(speeds)), threshold)
