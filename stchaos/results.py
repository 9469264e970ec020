"""The result types: what the runs return, storage writes and the CLI prints.

Each lives apart from whoever computes or stores it (:mod:`stchaos.run`
computes, :mod:`stchaos.storage` writes, :mod:`stchaos.cli` formats), so
that none of them needs to import another.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from analysis.line_fits import LinearFit
from analysis.resolution import UNDER_RESOLVED
from analysis.spectrum_measures import count_positive, kaplan_yorke_dimension, ks_entropy
from solvers.lyapunov import LyapunovResult


@dataclass
class SpectrumResult:
    """A Lyapunov spectrum with everything needed to reproduce and judge it.

    Attributes
    ----------
    system : str
    parameters : dict
        Every model parameter, defaults included.
    numerics : dict
        scheme, dt, qr_every, t_transient, t_align, t_total (requested), k,
        seed, tol, and the tangent-space convention.
    lyapunov : LyapunovResult
        The engine's result (local exponents of every interval included).
    wall_s : float
        Wall time of the whole call, kernel loading or compilation included.
    status : str
        ``"complete"``, or ``"failed: <reason>"`` for the part of a run that
        was computed before it failed.
    """

    system: str
    parameters: dict
    numerics: dict
    lyapunov: LyapunovResult
    wall_s: float
    status: str = "complete"
    is_map: bool = False
    full_spectrum: bool = field(default=False)
    #: grid systems: field -> share of its variance in the upper half of the grid's wavenumbers at the
    #: final state (above analysis.resolution.UNDER_RESOLVED the grid does not resolve it)
    resolution: dict = field(default_factory=dict)

    @property
    def exponents(self) -> np.ndarray:
        return self.lyapunov.exponents

    @property
    def stderr(self) -> np.ndarray:
        return self.lyapunov.stderr

    @property
    def n_positive(self) -> int:
        return count_positive(self.exponents, self.stderr)

    @property
    def kaplan_yorke_dimension(self) -> float | None:
        return kaplan_yorke_dimension(self.exponents)

    @property
    def ks_entropy(self) -> float:
        return ks_entropy(self.exponents)

    @property
    def sum_check(self) -> dict | None:
        """Exponent sum against the mean divergence (full spectrum only)."""
        if not self.full_spectrum:
            return None
        total = float(self.exponents.sum())
        div = self.lyapunov.mean_divergence
        return {"exponent_sum": total, "mean_divergence": div, "difference": total - div}

    def to_dict(self) -> dict:
        """The JSON contract of ``stchaos spectrum --json`` (see README)."""
        return {
            "system": self.system,
            "parameters": self.parameters,
            "exponents": self.exponents.tolist(),
            "stderr": self.stderr.tolist(),
            "n_positive": self.n_positive,
            "kaplan_yorke_dimension": self.kaplan_yorke_dimension,
            "ks_entropy": self.ks_entropy,
            "sum_check": self.sum_check,
            "t_total": self.lyapunov.t_averaged,
            "wall_s": self.wall_s,
            "units": "per iteration" if self.is_map else "per time unit",
            "error_method": self.lyapunov.error_method,
            "stop_reason": self.lyapunov.stop_reason,
            "n_intervals": self.lyapunov.n_intervals,
            "numerics": self.numerics,
            "status": self.status,
            "resolution": self.resolution,
        }


@dataclass
class Simulation:
    """Saved frames of a run (what the HDF5 file holds)."""

    system: str
    scene: str | None
    parameters: dict
    numerics: dict
    x: np.ndarray
    field_names: tuple
    times: list = field(default_factory=list)
    frames: list = field(default_factory=list)  # each (n_fields, n)
    status: str = "running"
    wall_s: float = 0.0
    settings: dict = field(default_factory=dict)  # how to rebuild the run (for --resume)
    #: per field of a grid system: {"resolved_from": first time its grid resolved it (None: not yet),
    #: "lost_at": first time after that it was not, "worst": largest grid tail fraction after
    #: resolved_from, "t_worst", "last": that of the last frame}
    resolution: dict = field(default_factory=dict)

    def lost_resolution(self) -> dict:
        """Fields that were resolved and later were not (tail fraction above UNDER_RESOLVED): name -> record."""
        return {name: r for name, r in self.resolution.items()
                if r["resolved_from"] is not None and r["worst"] > UNDER_RESOLVED}

    def never_resolved(self) -> dict:
        """Fields no saved frame resolved (still the initial noise after a short run, or a grid too coarse
        from the start): name -> record."""
        return {name: r for name, r in self.resolution.items() if r["resolved_from"] is None}

    def fields(self) -> dict:
        """name -> array (n_saved, n)."""
        data = np.array(self.frames).reshape(len(self.frames), len(self.field_names), -1)
        return {name: data[:, i, :] for i, name in enumerate(self.field_names)}


#: the per-length quantities that are fitted against length
SCALING_MEASURES = ("n_positive", "kaplan_yorke_dimension", "ks_entropy", "max_exponent")


@dataclass
class ScalingResult:
    """Spectra against system length, the derived measures and their linear fits."""

    target: str
    lengths: list
    grid_points: list
    spectra: list = field(default_factory=list)   # SpectrumResult per length
    fits: dict[str, LinearFit | None] = field(default_factory=dict)  # measure -> fit
    wall_s: float = 0.0
    reused: list = field(default_factory=list)     # lengths taken from an existing out file, not recomputed

    def measures(self) -> dict:
        return {m: [getattr(r, m) if m != "max_exponent" else float(r.exponents[0]) for r in self.spectra]
                for m in SCALING_MEASURES}

    def to_dict(self) -> dict:
        meas = self.measures()
        return {
            "target": self.target,
            "lengths": self.lengths,
            "grid_points": self.grid_points,
            "exponents": [r.exponents.tolist() for r in self.spectra],
            "stderr": [r.stderr.tolist() for r in self.spectra],
            **meas,
            "fits": {m: (f.to_dict() if f is not None else None) for m, f in self.fits.items()},
            "density": [{"i_over_L": ((np.arange(r.exponents.size) + 1) / L).tolist(),
                         "exponents": r.exponents.tolist()} for L, r in zip(self.lengths, self.spectra)],
            "numerics": [r.numerics for r in self.spectra],
            "wall_s": self.wall_s,
            "reused": self.reused,
        }
