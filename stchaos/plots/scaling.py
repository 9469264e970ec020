"""Picture of :func:`stchaos.run.size_scaling.size_scaling`: measures against length and the Lyapunov density."""

from __future__ import annotations

import numpy as np

from stchaos.plots.backend import pyplot
from stchaos.results import SCALING_MEASURES, ScalingResult


def plot_scaling(result: ScalingResult, path) -> None:
    """Four panels: n_positive, D_KY, h_KS against L with fits, and the density collapse."""
    plt = pyplot()
    meas = result.measures()
    L = np.array(result.lengths)
    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    for ax, m, label in zip(axes.flat[:3], SCALING_MEASURES[:3], ("positive exponents", "Kaplan-Yorke dimension",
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
