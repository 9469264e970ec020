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
    Settings whose error is exactly 0 (the reference's own settings, run
    again with the same seed) have no place on a log axis: they are drawn as
    open triangles on the bottom edge, at their wall time, and named so in
    the legend.
    """
    plt = pyplot()
    fig = cost_figure(d)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def cost_figure(d: dict):
    """The figure :func:`plot_cost` writes."""
    plt = pyplot()
    from matplotlib.transforms import blended_transform_factory

    fig, ax = plt.subplots(figsize=(6, 4.2))
    rows = [r for r in d["rows"] if r["error"] is not None]  # failed settings have no error to draw
    positive = [r for r in rows if r["error"] > 0]
    zero = [r for r in rows if r["error"] == 0]
    ax.set_xscale("log")
    ax.set_yscale("log")
    colours = {}
    for name in dict.fromkeys(r["knob"] for r in rows):
        sel = [r for r in positive if r["knob"] == name]
        y = np.array([r["error"] for r in sel])
        bar = np.array([max(r["stderr"]) if r["stderr"] else 0.0 for r in sel])
        line = ax.errorbar([r["wall_s"] for r in sel], y, yerr=[np.minimum(bar, 0.9 * y), bar], fmt="o", ms=4,
                           capsize=2, lw=0.8, label=name)
        colours[name] = line[0].get_color()
        for r in sel:
            ax.annotate(f"{r['value']}", (r["wall_s"], r["error"]), fontsize=6)
    front = sorted((r["wall_s"], r["error"]) for r in positive if r["pareto"])
    if front:
        ax.plot(*zip(*front), "k-", lw=0.8, label="Pareto front")
    unc = d["reference"].get("uncertainty")
    if unc:
        ax.axhline(unc, color="grey", ls=":", label="reference uncertainty")
    if zero:
        edge = blended_transform_factory(ax.transData, ax.transAxes)  # x in data, y on the axes' bottom edge
        for r in zero:
            ax.plot(r["wall_s"], 0.0, "v", ms=7, mfc="none", color=colours.get(r["knob"], "k"), transform=edge,
                    clip_on=False)
            ax.annotate(f"{r['value']}", (r["wall_s"], 0.02), xycoords=edge, fontsize=6)
        ax.plot([], [], "v", ms=7, mfc="none", color="k", label="error 0 (the reference's settings)")
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel(f"error of the {d['leading']} leading exponent(s)\n(bars: one standard error)")
    ax.legend(fontsize=7)
    ax.set_title(f"{d['target']}: accuracy against time")
    fig.tight_layout()
    return fig
