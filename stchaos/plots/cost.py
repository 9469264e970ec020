"""Picture of :func:`stchaos.run.cost.accuracy_cost`: error against wall time, knob by knob."""

from __future__ import annotations

import numpy as np

from stchaos.plots.backend import pyplot


def plot_cost(d: dict, path) -> None:
    """Error against wall time, one marker per knob, the Pareto front joined.

    Each error carries a bar of one standard error of the run's own leading
    exponents (the largest of them): an error inside its bar is noise, not
    discretisation, so a Pareto front through such points follows chance.
    On the log axis a bar reaching zero is cut at a tenth of its point.
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.2))
    rows = [r for r in d["rows"] if r["error"] is not None]  # failed settings have no error to draw
    ax.set_xscale("log")
    ax.set_yscale("log")
    for name in dict.fromkeys(r["knob"] for r in rows):
        sel = [r for r in rows if r["knob"] == name]
        y = np.array([max(r["error"], 1e-16) for r in sel])
        bar = np.array([max(r["stderr"]) if r["stderr"] else 0.0 for r in sel])
        ax.errorbar([r["wall_s"] for r in sel], y, yerr=[np.minimum(bar, 0.9 * y), bar], fmt="o", ms=4,
                    capsize=2, lw=0.8, label=name)
        for r in sel:
            ax.annotate(f"{r['value']}", (r["wall_s"], max(r["error"], 1e-16)), fontsize=6)
    front = sorted((r["wall_s"], max(r["error"], 1e-16)) for r in rows if r["pareto"])
    if front:
        ax.plot(*zip(*front), "k-", lw=0.8, label="Pareto front")
    unc = d["reference"].get("uncertainty")
    if unc:
        ax.axhline(unc, color="grey", ls=":", label="reference uncertainty")
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel(f"error of the {d['leading']} leading exponent(s)\n(bars: one standard error)")
    ax.legend(fontsize=7)
    ax.set_title(f"{d['target']}: accuracy against time")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
