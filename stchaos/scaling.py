"""Extensive chaos: tangent-space spectra of whole systems of growing length.

For each length the grid spacing stays that of the scene (or system), the
spectrum is computed by :func:`stchaos.api.lyapunov_spectrum`, and the
number of positive exponents, the Kaplan–Yorke dimension, the
Kolmogorov–Sinai entropy and the largest exponent are fitted against length.
Extensive chaos shows as straight lines through (near) the origin and as the
collapse of the spectra, plotted against i/L, onto one Lyapunov density.

References
----------
.. [1] D. Ruelle, "Large volume limit of the distribution of characteristic
   exponents in turbulence", Commun. Math. Phys. 87, 287 (1982).
.. [2] H.-l. Yang, K. A. Takeuchi, F. Ginelli, H. Chaté, G. Radons, PRL 102,
   074102 (2009): KS, extensive chaos and the Lyapunov density.
.. [3] A. Karimi, M. R. Paul, Chaos 20, 043105 (2010).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from analysis.scaling import linear_fit

from .errors import InputError

#: the per-length quantities that are fitted against length
MEASURES = ("n_positive", "kaplan_yorke_dimension", "ks_entropy", "max_exponent")


@dataclass
class ScalingResult:
    """Spectra against system length, the derived measures and their linear fits."""

    target: str
    lengths: list
    grid_points: list
    spectra: list = field(default_factory=list)   # SpectrumResult per length
    fits: dict = field(default_factory=dict)       # measure -> LinearFit or None
    wall_s: float = 0.0

    def measures(self) -> dict:
        return {m: [getattr(r, m) if m != "max_exponent" else float(r.exponents[0]) for r in self.spectra]
                for m in MEASURES}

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
        }


def _parse_lengths(lengths) -> list[float]:
    if isinstance(lengths, str):
        try:
            lengths = [float(v) for v in lengths.split(",") if v.strip()]
        except ValueError:
            raise InputError(f"--lengths takes comma-separated numbers, got {lengths!r}") from None
    lengths = [float(v) for v in lengths]
    if len(lengths) < 2:
        raise InputError("give at least two lengths to fit against")
    if any(not (math.isfinite(v) and v > 0) for v in lengths):
        raise InputError(f"lengths must be positive, got {lengths}")
    return sorted(lengths)


def size_scaling(target: str, params: dict | None = None, *, lengths, exponents: int | None = None,
                 fraction: float | None = None, progress=None, scheduler=None, workers: int | None = None,
                 **numerics) -> ScalingResult:
    """Spectra of ``target`` at each length (fixed grid spacing) and fits against length.

    Parameters
    ----------
    target : str
        Scene or system with parameters ``length`` and ``n``.
    params : dict, optional
        Overrides (not ``length`` or ``n``, which this function sets).
    lengths : sequence of float or "L1,L2,..."
    exponents : int, optional
        Number of exponents at every length.
    fraction : float, optional
        Or the leading fraction of the tangent dimension at each length.
    progress : callable, optional
        ``progress(phase, done, total)``: per length and phase when
        sequential, ``("lengths", done, total)`` on a cluster.
    scheduler : str, optional
        Compute the lengths as points of a sweep (:mod:`stchaos.sweep`) on the
        dask cluster at this address.
    workers : int, optional
        Or on an embedded dask LocalCluster with this many worker processes.
        Without ``scheduler`` and ``workers`` the lengths run one after
        another in this process (the default). The result is the same either
        way (same seeds, same numerics).
    **numerics
        dt, t_transient, t_align, t_total, qr_every, seed, tol, scheme.

    Raises
    ------
    InputError
        Bad lengths, parameters or numerics (all checked before computing).
    IntegrationError
        A length blew up (on a cluster the message names the length).
    """
    from .api import lyapunov_spectrum, resolve_target

    start = time.perf_counter()
    lengths = _parse_lengths(lengths)
    params = dict(params or {})
    if "length" in params or "n" in params:
        raise InputError("length and n are set by --lengths (at the scene's grid spacing); do not --set them")
    if (exponents is None) == (fraction is None):
        raise InputError("give exactly one of --exponents K or --fraction F")
    if fraction is not None and not 0 < fraction <= 1:
        raise InputError(f"--fraction must be in (0, 1], got {fraction}")
    system, _, _ = resolve_target(target, params)
    if "length" not in system.values or "n" not in system.values:
        raise InputError(f"{target} has no length and n parameters to scale")
    dx = system.values["length"] / system.values["n"]
    result = ScalingResult(target=target, lengths=lengths, grid_points=[])
    plan = []  # (L, n, overrides, k) per length, all checked before anything is computed
    for L in lengths:
        n = max(8, int(round(L / dx)))
        sized = {**params, "length": L, "n": n}
        sys_L, _, _ = resolve_target(target, sized)
        k = exponents if exponents is not None else max(1, math.ceil(fraction * sys_L.kernels.tangent_dim))
        if k > sys_L.kernels.tangent_dim:
            raise InputError(f"{k} exponents asked at length {L:g}, but its tangent dimension is {sys_L.kernels.tangent_dim}")
        plan.append((L, n, sized, k))
    if scheduler is None and workers is None:
        for i, (L, n, sized, k) in enumerate(plan):
            stage = (lambda phase, done, total, i=i: progress(f"L={lengths[i]:g} {phase}", done, total)) if progress else None
            res = lyapunov_spectrum(target, sized, exponents=k, progress=stage, **numerics)
            result.grid_points.append(n)
            result.spectra.append(res)
    else:
        result.spectra = _on_cluster(target, plan, numerics, scheduler, workers, progress)
        result.grid_points = [n for _, n, _, _ in plan]
    meas = result.measures()
    for m in MEASURES:
        values = meas[m]
        if any(v is None for v in values):
            result.fits[m] = None  # a Kaplan-Yorke dimension beyond the computed exponents
        else:
            result.fits[m] = linear_fit(lengths, values)
    result.wall_s = time.perf_counter() - start
    return result


def _on_cluster(target, plan, numerics, scheduler, workers, progress) -> list:
    """The lengths of ``plan`` as sweep points on a dask cluster; their SpectrumResults in order."""
    from solvers.steppers import IntegrationError

    from .sweep import PointTask, check_cluster, check_point, run_points

    check_cluster(scheduler, workers)
    numerics = {k: v for k, v in numerics.items() if v is not None}
    tasks = []
    for L, n, sized, k in plan:
        task = PointTask(group=f"L={L:g}", values={"length": L, "n": n}, params=sized,
                         numerics={**numerics, "exponents": k})
        try:
            check_point(target, task.params, task.numerics, "spectrum")
        except InputError as err:
            raise InputError(f"length {L:g}: {err}") from None
        tasks.append(task)
    outcomes = run_points(target, tasks, measure="spectrum", scheduler=scheduler, workers=workers,
                          progress=(lambda phase, done, total: progress("lengths", done, total)) if progress else None)
    for (L, _, _, _), outcome in zip(plan, outcomes):
        if outcome.status != "complete":
            message = f"length {L:g}: {outcome.message}"
            if outcome.error_type == "IntegrationError":
                raise IntegrationError(message, math.nan, 0)
            if outcome.error_type == "InputError":
                raise InputError(message)
            raise RuntimeError(message)
    return [outcome.result for outcome in outcomes]


def plot_scaling(result: ScalingResult, path) -> None:
    """Four panels: n_positive, D_KY, h_KS against L with fits, and the density collapse."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    meas = result.measures()
    L = np.array(result.lengths)
    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    for ax, m, label in zip(axes.flat[:3], MEASURES[:3], ("positive exponents", "Kaplan-Yorke dimension",
                                                           "KS entropy")):
        vals = np.array([np.nan if v is None else v for v in meas[m]], dtype=float)
        ax.plot(L, vals, "o")
        fit = result.fits.get(m)
        if fit is not None:
            xs = np.linspace(0, L.max() * 1.05, 50)
            ax.plot(xs, fit.slope * xs + fit.intercept, "-",
                    label=f"slope {fit.slope:.3g} ± {fit.slope_stderr:.2g}, r² = {fit.r2:.3f}")
            ax.legend(fontsize=8)
        ax.set_xlabel("L")
        ax.set_ylabel(label)
    ax = axes.flat[3]
    for Lk, res in zip(result.lengths, result.spectra):
        i = np.arange(res.exponents.size) + 1
        ax.plot(i / Lk, res.exponents, ".-", ms=3, label=f"L = {Lk:g}")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("i / L")
    ax.set_ylabel("exponent")
    ax.set_title("Lyapunov density")
    ax.legend(fontsize=7)
    fig.suptitle(f"{result.target}: size scaling")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
