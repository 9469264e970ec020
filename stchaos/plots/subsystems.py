"""Pictures of subsystem spectra: their scaling with the window size, and the rescaled spectra.

Both take the dict of ``stchaos subsystems --json``, whose contract the
data-based form (:func:`analysis.subsystems.subsystem_spectra`) and the
tangent form (:func:`stchaos.run.subsystems_tangent.tangent_subsystems`) share;
:func:`plot_rescaled` needs the tangent form's ``rescaled`` entry.
"""

from __future__ import annotations

import numpy as np

from stchaos.plots.backend import pyplot

#: what a picture of data-based subsystem spectra says under it (docs/extensive-chaos.md, "From data")
DATA_CAVEAT = ("from data: the unobserved rest of the system acts on each window as noise, which local linear fits "
               "can turn into\npositive exponents; these are not the subsystem's own exponents (those come from the "
               "tangent dynamics: stchaos subsystems SCENE)")


def plot_subsystems(d: dict, path) -> None:
    """Two panels against s: positive exponents and the largest exponent, with the fitted lines.

    Spectra from data (every form but ``method == "tangent"``) carry
    :data:`DATA_CAVEAT` under the panels.
    """
    plt = pyplot()
    fig = subsystems_figure(d)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def subsystems_figure(d: dict):
    """The figure :func:`plot_subsystems` writes."""
    plt = pyplot()
    s = np.asarray(d["sizes"], dtype=float)
    from_data = d.get("method") != "tangent"
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.1 if from_data else 3.6), constrained_layout=True)
    for ax, key, label in ((axes[0], "n_positive", "positive exponents"),
                           (axes[1], "max_exponent", f"largest exponent ({d['units']})")):
        mean = np.asarray(d[key]["mean"], dtype=float)
        spread = np.asarray(d[key]["spread"], dtype=float)
        ax.errorbar(s, mean, yerr=spread, fmt="o", capsize=3, label="mean ± spread over placements")
        fit = d["fits"][key]
        if fit is not None:
            xs = np.linspace(0, s.max() * 1.05, 50)
            ax.plot(xs, fit["slope"] * xs + fit["intercept"], "-",
                    label=f"slope {fit['slope']:.3g}, r² {fit['r2']:.3f}")
        ax.set_xlabel("subsystem size s (sites)")
        ax.set_ylabel(label)
        ax.legend(fontsize=8)
    fig.suptitle(f"subsystem spectra{' from data' if from_data else ', tangent dynamics'}: "
                 f"{d['parameters_used']['source']}", fontsize=9)
    if from_data:
        fig.supxlabel(DATA_CAVEAT, fontsize=7, color="0.25")
    return fig


def plot_rescaled(d: dict, path) -> None:
    """Subsystem spectra against ``j / s`` on one plot (they collapse when chaos is extensive)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for r in d["rescaled"]:
        ax.plot(r["j_over_s"], r["exponents"], ".-", ms=3, label=f"s = {r['s']}")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("j / s")
    ax.set_ylabel("subsystem exponent (mean over placements)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
