"""Plots of :mod:`stchaos.run.bifurcation` results."""

from __future__ import annotations

import numpy as np

from stchaos.plots.backend import pyplot


def plot_bifurcation(result, path: str, title: str | None = None) -> None:
    """Maxima (top) and largest exponent (bottom) against the parameter, as a PNG.

    Parameters
    ----------
    result : stchaos.run.bifurcation.BifurcationResult
    path : str
        The PNG to write.
    title : str, optional

    Notes
    -----
    Maxima are dots (maps: iterates), fixed points squares, oscillations whose
    observable stays constant open circles; runaway values are shaded red and
    Hopf points of the origin are dashed lines. The exponent axis is linear
    within +-1 and logarithmic beyond, so that near-zero exponents of
    oscillations and strongly negative ones of fixed points both show.
    """
    plt = pyplot()
    with_exp = any(e is not None for e in result.max_exponent)
    fig, axes = plt.subplots(2 if with_exp else 1, 1, figsize=(7, 5.2 if with_exp else 3.2), sharex=True, squeeze=False)
    ax = axes[0, 0]
    flat = False
    for value, row in zip(result.values, result.orbits):
        for o in row:
            if o.status == "oscillation" and o.maxima.size:
                ax.plot([value] * o.maxima.size, o.maxima, ".", ms=1.2, color="k")
            elif o.status == "oscillation":  # the state oscillates, the observable does not
                ax.plot(value, o.final, "o", ms=3, mfc="none", color="tab:orange")
                flat = True
            elif o.status == "fixed point":
                ax.plot(value, o.final, "s", ms=2.5, color="tab:blue")
    bad = result.values[result.runaway]
    for v in bad:
        ax.axvspan(v - 0.5 * _step(result.values), v + 0.5 * _step(result.values), color="tab:red", alpha=0.15, lw=0)
    for h in result.hopf:
        ax.axvline(h.value, color="tab:green", ls="--", lw=0.8)
    ax.set_ylabel(("iterates of " if result.is_map else "maxima of ") + result.observable)
    ax.set_title(title or f"{result.system}: {'orbit' if result.is_map else 'bifurcation'} diagram in {result.parameter}",
                 fontsize=10)
    ax.plot([], [], "s", ms=3, color="tab:blue", label="fixed point")
    ax.plot([], [], ".", ms=3, color="k", label="maxima")
    if flat:
        ax.plot([], [], "o", ms=3, mfc="none", color="tab:orange", label=f"oscillation, {result.observable} constant")
    if result.hopf:
        ax.plot([], [], "--", color="tab:green", label="Hopf point of the origin")
    if bad.size:
        ax.fill_between([], [], color="tab:red", alpha=0.15, label="runaway")
    ax.legend(fontsize=7, loc="best")
    if with_exp:
        ax2 = axes[1, 0]
        lam = np.array([np.nan if e is None else e for e in result.max_exponent])
        err = np.array([np.nan if e is None else e for e in result.max_exponent_stderr])
        ax2.errorbar(result.values, lam, yerr=2 * err, fmt=".-", ms=3, lw=0.8, capsize=1.5, color="tab:purple")
        ax2.axhline(0, color="0.5", lw=0.6)
        ax2.set_yscale("symlog", linthresh=1.0)
        ax2.set_ylabel("largest exponent (±2 s.e.)")
        for h in result.hopf:
            ax2.axvline(h.value, color="tab:green", ls="--", lw=0.8)
    axes[-1, 0].set_xlabel(result.parameter)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _step(values):
    """Smallest spacing of the parameter values (the width of a shaded runaway band)."""
    return float(np.min(np.diff(values))) if values.size > 1 else 1.0
