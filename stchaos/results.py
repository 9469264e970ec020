"""The result types: what the runs return, storage writes and the CLI prints.

Each lives apart from whoever computes or stores it (:mod:`stchaos.run`
computes, :mod:`stchaos.storage` writes, :mod:`stchaos.cli` formats), so
that none of them needs to import another.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from analysis.convergence import SUM_CHECK_RELATIVE, Convergence, diagnose, qr_interval_check, sum_check_ok
from analysis.ensemble import CHI2_LEVEL
from analysis.line_fits import LinearFit
from analysis.resolution import UNDER_RESOLVED
from analysis.spectrum_measures import count_positive, kaplan_yorke_dimension, ks_entropy
from solvers.lyapunov import LyapunovResult


class SpectrumMeasures:
    """What a spectrum's exponents and honest errors give (for any result with ``exponents`` and ``stderr``)."""

    @property
    def n_positive(self) -> int:
        """Exponents positive beyond :data:`analysis.spectrum_measures.POSITIVE_Z` honest standard errors."""
        return count_positive(self.exponents, self.stderr)

    @property
    def kaplan_yorke_dimension(self) -> float | None:
        return kaplan_yorke_dimension(self.exponents)

    @property
    def ks_entropy(self) -> float:
        return ks_entropy(self.exponents)


@dataclass
class SpectrumResult(SpectrumMeasures):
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
        The engine's result (local exponents of every interval included),
        with its ``stderr`` and ``error_method`` replaced by the honest error
        of :attr:`convergence` (the engine's batch means stay in
        ``convergence.exponents[i].batch_stderr``).
    wall_s : float
        Wall time of the whole call, kernel loading or compilation included.
    status : str
        ``"complete"``, or ``"failed: <reason>"`` for the part of a run that
        was computed before it failed.
    convergence : analysis.convergence.Convergence or None
        The diagnostics of the error bars (:func:`analysis.convergence.diagnose`),
        computed from the local exponents when not given; None for fewer
        than 4 intervals.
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
    #: grid systems: field -> its spatial standard deviation averaged along the averaging phase (a state statistic)
    state_statistics: dict = field(default_factory=dict)
    convergence: Convergence | None = field(default=None, repr=False)

    def __post_init__(self):
        lyap = self.lyapunov
        local = getattr(lyap, "local_exponents", None)
        if self.convergence is None and local is not None and local.shape[0] >= 4 and np.all(np.isfinite(local)):
            self.convergence = diagnose(local, lyap.interval_time)
        if self.convergence is not None:  # the honest error (idempotent: it is computed from the local exponents)
            self.lyapunov = replace(lyap, stderr=self.convergence.stderr, error_method=self.convergence.error_method)

    @property
    def exponents(self) -> np.ndarray:
        return self.lyapunov.exponents

    @property
    def stderr(self) -> np.ndarray:
        return self.lyapunov.stderr

    @property
    def trustworthy(self) -> bool:
        """Whether the error bars passed the convergence diagnostics (False without diagnostics)."""
        return self.convergence is not None and self.convergence.trustworthy

    @property
    def qr_interval_check(self) -> dict:
        """The QR interval against the spread of the exponents, mean and per interval
        (:func:`analysis.convergence.qr_interval_check` on the local exponents)."""
        return qr_interval_check(self.exponents, self.lyapunov.interval_time, self.numerics.get("dt"),
                                 local_exponents=getattr(self.lyapunov, "local_exponents", None))

    @property
    def warnings(self) -> list:
        """One line per reason not to take the numbers at face value (settings named as keywords)."""
        out = []
        conv = self.convergence
        if conv is None:
            out.append(f"no convergence diagnostics: only {self.lyapunov.n_intervals} QR intervals (4 or more "
                       "needed); the error bars are not trustworthy")
        else:
            out += [f"the error bars are not trustworthy: {r}" for r in conv.reasons]
        qr = self.qr_interval_check
        if not qr["ok"]:
            if qr["spread_per_interval"] > qr["limit"]:
                spread = f"(lambda_1 - lambda_k) tau = {qr['spread_per_interval']:.3g} > ln(1e8) = {qr['limit']:.3g}"
            else:
                spread = (f"single intervals spread by more than ln(1e8) = {qr['limit']:.3g} (95th percentile "
                          f"{qr['spread_per_interval_p95']:.3g}, {100 * qr['share_beyond_limit']:.2g} % of the "
                          f"intervals beyond it; the mean exponents' (lambda_1 - lambda_k) tau is "
                          f"{qr['spread_per_interval']:.3g})")
            out.append(f"the QR interval {self.lyapunov.interval_time:g} is too long for the spread of the "
                       f"{self.exponents.size} exponents: {spread}, so the last exponents measure round-off, not "
                       f"dynamics; qr_time={qr['suggested_qr_time']:g} would do (or fewer exponents)")
        sc = self.sum_check
        if sc is not None and not sc["ok"]:
            rel = abs(sc["difference"]) / abs(sc["mean_divergence"]) if sc["mean_divergence"] else math.inf
            dt = self.numerics.get("dt")
            fix = (f"a smaller step would do, e.g. dt={dt / 4:g}, unless the tangent is wrong (check_tangent "
                   "checks it)" if not self.is_map and dt else
                   "the tangent map and log|det J| of the model disagree")
            if not qr["ok"]:
                fix = "shorten the QR interval first (see the QR warning)"
            out.append(f"sum check failed: the exponent sum {sc['exponent_sum']:.6g} differs from the mean "
                       f"divergence {sc['mean_divergence']:.6g} by {sc['difference']:.3g} ({100 * rel:.3g} % of it, "
                       f"more than {100 * SUM_CHECK_RELATIVE:g} %): the last exponents are those of the "
                       f"discretisation, not of the {'map' if self.is_map else 'flow'}; {fix}")
        tol = self.numerics.get("tol")
        if self.lyapunov.stop_reason == "tol" and tol and np.any(self.stderr > tol) and conv is not None:
            i = int(np.argmax(self.stderr))
            batch = np.array([e.batch_stderr for e in conv.exponents])
            ratio = float(np.max(self.stderr / np.where(batch > 0, batch, np.inf)))
            out.append(f"the run stopped when the batch-means errors reached tol={tol:g}, but the honest error of "
                       f"exponent {i + 1} is {self.stderr[i]:.3g}; tol={tol / max(ratio, 1.0):.2g} would reach "
                       f"{tol:g} (the averaging stops on batch means)")
        return out

    @property
    def sum_check(self) -> dict | None:
        """Exponent sum against the mean divergence (full spectrum only)."""
        if not self.full_spectrum:
            return None
        total = float(self.exponents.sum())
        div = self.lyapunov.mean_divergence
        return {"exponent_sum": total, "mean_divergence": div, "difference": total - div,
                "ok": sum_check_ok(total, div)}

    def to_dict(self) -> dict:
        """The JSON contract of ``stchaos spectrum --json`` (docs/json.md)."""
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
            "convergence": None if self.convergence is None else self.convergence.to_dict(),
            "qr_interval_check": self.qr_interval_check,
            "warnings": self.warnings,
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
    #: per length with exponents="auto": {"k", "tried", "reason"} (None where K was given)
    k_choice: list = field(default_factory=list)
    #: the study over the chaotic members: per length, fits, verdict (:func:`stchaos.run.campaign.extensivity`)
    extensivity: dict | None = None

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
            "k_choice": list(self.k_choice) + [None] * (len(self.lengths) - len(self.k_choice)),
            "extensivity": self.extensivity,
        }


@dataclass
class EnsembleMember:
    """One member of an ensemble: its seed, its spectrum (None if it failed before averaging), its regime."""

    index: int
    seed: int
    status: str
    result: "SpectrumResult | None" = None
    wall_s: float = 0.0
    regime: str | None = None
    #: the state statistics the regime rule reads (field -> spatial standard deviation of the final state)
    regime_features: dict = field(default_factory=dict)
    reused: bool = False  # taken from an existing out file, not recomputed

    def to_dict(self) -> dict:
        res = self.result
        return {"index": self.index, "seed": self.seed, "status": self.status, "regime": self.regime,
                "trustworthy": None if res is None else res.trustworthy,
                "exponents": None if res is None else res.exponents.tolist(),
                "stderr": None if res is None else res.stderr.tolist(),
                "t_total": None if res is None else res.lyapunov.t_averaged,
                "wall_s": self.wall_s, "regime_features": self.regime_features, "reused": self.reused}


@dataclass
class EnsembleResult(SpectrumMeasures):
    """Independent runs of one spectrum, pooled: the ensemble's exponents with an error that sees all of them.

    ``exponents`` is the pooled time average over every complete member
    (weights: their averaging times), ``stderr`` the larger of the members'
    spread / √N and their pooled batch-means error
    (:func:`analysis.ensemble.pool`); ``regimes`` pools the members of each
    regime apart (the rule that assigns them reads the state, never the
    exponents: :mod:`stchaos.run.ensemble`).
    """

    system: str
    parameters: dict
    numerics: dict
    members: list  # EnsembleMember, in index order
    exponents: np.ndarray
    stderr: np.ndarray
    batch_stderr: np.ndarray
    spread_stderr: np.ndarray
    chi2: np.ndarray
    chi2_dof: int
    chi2_p: np.ndarray
    regimes: list  # dicts: name, n_members, members, exponents, stderr
    regime_rule: str
    is_map: bool = False
    full_spectrum: bool = False
    wall_s: float = 0.0
    status: str = "complete"
    stop_reason: str = "members"

    @property
    def complete(self) -> list:
        return [m for m in self.members if m.result is not None and m.status == "complete"]

    @property
    def error_method(self) -> str:
        n = len(self.complete)
        if n < 2:
            return f"ensemble of {n} member: its batch means alone"
        return (f"ensemble of {n} members: the larger of the members' spread / sqrt(N) and their pooled "
                f"batch-means error (chi2 test of their agreement at level {CHI2_LEVEL:g})")

    @property
    def warnings(self) -> list:
        """One line per reason not to take the pooled numbers at face value (settings named as keywords)."""
        done = self.complete
        out = []
        if len(done) < 4:
            out.append(f"only {len(done)} complete members: their spread is itself uncertain (4 or more would do)")
        bad = np.asarray(self.chi2_p) < CHI2_LEVEL
        if len(done) >= 2 and np.any(bad):
            which = ", ".join(str(i + 1) for i in np.flatnonzero(bad)[:8])
            out.append(f"the members disagree beyond their own error bars (chi2 p < {CHI2_LEVEL:g} for exponent(s) "
                       f"{which}): the error is their spread" + (f"; {len(self.regimes)} regimes found, each pooled "
                                                                 "apart in ensemble.regimes" if len(self.regimes) > 1
                                                                 else ""))
        if done:
            qr = done[0].result.qr_interval_check
            if not qr["ok"]:
                out.append(f"the QR interval is too long for the spread of the exponents (see a member's run); "
                           f"qr_time={qr['suggested_qr_time']:g} would do")
            failed_sum = [m.index for m in done if m.result.sum_check is not None and not m.result.sum_check["ok"]]
            if failed_sum:
                out.append(f"sum check failed in member(s) {', '.join(map(str, failed_sum[:8]))}: the step is too "
                           "coarse for the last exponents")
        return out

    def to_dict(self) -> dict:
        """The JSON of ``stchaos spectrum --ensemble N --json`` (the spectrum's keys, pooled, plus ``ensemble``)."""
        done = self.complete
        t_total = float(sum(m.result.lyapunov.t_averaged for m in done))
        sum_check = None
        if self.full_spectrum and done:
            div = float(sum(m.result.lyapunov.mean_divergence * m.result.lyapunov.t_averaged for m in done) / t_total)
            total = float(self.exponents.sum())
            sum_check = {"exponent_sum": total, "mean_divergence": div, "difference": total - div,
                         "ok": bool(sum_check_ok(total, div))}
        resolution = {}
        for m in done:
            for name, tail in m.result.resolution.items():
                resolution[name] = max(resolution.get(name, 0.0), tail)
        finite = lambda a: [None if not np.isfinite(v) else float(v) for v in np.asarray(a, dtype=float)]  # noqa: E731
        pooled = bool(done)  # no complete member yet: no pooled values (null, never NaN)
        return {
            "system": self.system,
            "parameters": self.parameters,
            "exponents": finite(self.exponents),
            "stderr": finite(self.stderr),
            "n_positive": self.n_positive if pooled else None,
            "kaplan_yorke_dimension": kaplan_yorke_dimension(self.exponents) if pooled else None,
            "ks_entropy": ks_entropy(self.exponents) if pooled else None,
            "sum_check": sum_check,
            "t_total": t_total,
            "wall_s": self.wall_s,
            "units": "per iteration" if self.is_map else "per time unit",
            "error_method": self.error_method,
            "stop_reason": self.stop_reason,
            "n_intervals": int(sum(m.result.lyapunov.n_intervals for m in done)),
            "numerics": self.numerics,
            "status": self.status,
            "resolution": resolution,
            "convergence": None,  # per member: ensemble.members[].trustworthy and the members' own files
            "qr_interval_check": done[0].result.qr_interval_check if done else None,
            "warnings": self.warnings,
            "ensemble": {
                "n_members": len(done),
                "n_failed": sum(m.status != "complete" for m in self.members),
                "members": [m.to_dict() for m in self.members],
                "batch_stderr": finite(self.batch_stderr),
                "spread_stderr": finite(self.spread_stderr),
                "chi2": finite(self.chi2),
                "chi2_dof": self.chi2_dof,
                "chi2_p": finite(self.chi2_p),
                "chi2_level": CHI2_LEVEL,
                "regimes": self.regimes,
                "regime_rule": self.regime_rule,
            },
        }


@dataclass
class CLVResult:
    """Covariant Lyapunov vectors of a run, their exponents and measures (:func:`stchaos.run.clv.covariant_vectors`).

    Attributes
    ----------
    system : str
    parameters, numerics : dict
        As for :class:`SpectrumResult`; ``numerics`` adds ``t_backward``,
        ``sample_every`` and the norm the measures use.
    exponents : ndarray, shape (k,)
        Means of the CLVs' finite-time growth over the window (``t_total``).
    exponents_qr, stderr : ndarray, shape (k,)
        The QR exponents of the same intervals (``log R_jj``) and their batch-means errors.
    interval_time : float
    sample_times : ndarray, shape (n_samples,)
        Times (from the start of the window) where the CLVs are kept.
    clv : ndarray, shape (n_samples, dim, k)
        The CLVs there (unit columns in the Euclidean norm of the state vector).
    states : ndarray, shape (n_samples, dim)
        The state there.
    log_growth : ndarray, shape (n_intervals, k)
        ``log |J gamma_j|`` over every QR interval of the window.
    convergence : dict
        The backward transient's measured convergence (``groups``, ``sine``, ``worst``, ``tolerance``, ``ok``).
    measures : dict
        Angles, domination and physical modes, localisation (docs/clv.md).
    warnings : list of str
    wall_s : float
    status : str
    is_map : bool
    """

    system: str
    parameters: dict
    numerics: dict
    exponents: np.ndarray
    exponents_qr: np.ndarray
    stderr: np.ndarray
    interval_time: float
    sample_times: np.ndarray
    clv: np.ndarray = field(repr=False)
    states: np.ndarray = field(repr=False)
    log_growth: np.ndarray = field(repr=False)
    convergence: dict = field(default_factory=dict)
    measures: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    wall_s: float = 0.0
    status: str = "complete"
    is_map: bool = False

    def to_dict(self) -> dict:
        """The JSON contract of ``stchaos clv --json`` (docs/json.md)."""
        return {
            "system": self.system,
            "parameters": self.parameters,
            "exponents": self.exponents.tolist(),
            "exponents_qr": self.exponents_qr.tolist(),
            "stderr": self.stderr.tolist(),
            "units": "per iteration" if self.is_map else "per time unit",
            "t_total": float(self.log_growth.shape[0] * self.interval_time),
            "n_intervals": int(self.log_growth.shape[0]),
            "n_samples": int(self.sample_times.shape[0]),
            "numerics": self.numerics,
            "convergence": self.convergence,
            "angles": self.measures.get("angles"),
            "domination": self.measures.get("domination"),
            "localisation": self.measures.get("localisation"),
            "wall_s": self.wall_s,
            "status": self.status,
            "warnings": self.warnings,
        }
