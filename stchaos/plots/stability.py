"""Pictures of the linear stability of the elastomer.

:func:`dispersion_plot` draws a :class:`~stchaos.elastomer.linear_stability.DispersionReport`
(Re and Im of lambda_+- against q, continuum lines and the grid's modes as
points, and the eigenvector angle); :func:`stability_diagram_plot` draws a
:class:`~stchaos.elastomer.linear_stability.StabilityDiagram` (categorical colours, the
near-exceptional region hatched, the exceptional line drawn).
"""

from __future__ import annotations

import numpy as np

from stchaos.elastomer.linear_stability import PHASE_CLASSES
from stchaos.plots.backend import pyplot

#: one colour per phase class (colour-blind friendly, Okabe-Ito)
CLASS_COLOURS = {1: "#0072B2", 2: "#E69F00", 3: "#D55E00", 4: "#56B4E9", 5: "#999999"}


def _label(number: int) -> str:
    roman, name = PHASE_CLASSES[number]
    return f"({roman}) {name}"


def dispersion_plot(report, path, title: str = "") -> None:
    """Re lambda, Im lambda and the eigenvector angle against q; exceptional points as dotted lines."""
    plt = pyplot()
    c, d = report.continuum, report.discrete
    shown = d.q <= report.q_max * (1 + 1e-12)
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 8.5), sharex=True,
                             gridspec_kw={"height_ratios": [1.4, 1.0, 1.0]})
    styles = (("lambda_plus", r"$\lambda_+$", "C0"), ("lambda_minus", r"$\lambda_-$", "C1"))
    for part, ax, label in ((np.real, axes[0], "Re"), (np.imag, axes[1], "Im")):
        for attr, name, colour in styles:
            ax.plot(c.q, part(getattr(c, attr)), color=colour, lw=1.6, label=f"{label} {name}, continuum")
            ax.plot(d.q[shown], part(getattr(d, attr))[shown], "o", ms=3.5, mfc="none", color=colour,
                    label=f"{label} {name}, grid modes")
        ax.axhline(0, color="k", lw=0.6)
        ax.set_ylabel(f"{label} " + r"$\lambda$")
    # keep lambda_+ readable: lambda_- falls like -D q^2 and would flatten the picture
    re_plus = c.lambda_plus.real
    lo, hi = min(re_plus.min(), -abs(re_plus.max())), max(re_plus.max(), 0.0)
    pad = 0.15 * (hi - lo if hi > lo else 1.0)
    axes[0].set_ylim(lo - pad, hi + pad)
    axes[0].legend(fontsize=7, ncol=2, loc="best")
    axes[2].plot(c.q, c.eigenvector_angle, color="C2", lw=1.6, label="continuum")
    axes[2].plot(d.q[shown], d.eigenvector_angle[shown], "o", ms=3.5, mfc="none", color="C2", label="grid modes")
    complex_pair = c.discriminant < 0
    if complex_pair.any():
        axes[2].fill_between(c.q, 0, np.pi / 2, where=complex_pair, color="0.85", step="mid",
                             label="complex pair")
    axes[2].set_ylim(0, np.pi / 2 * 1.02)
    axes[2].set_ylabel("eigenvector angle (rad)")
    axes[2].set_xlabel("q")
    for ax in axes:
        for qe in report.exceptional_points:
            ax.axvline(qe, color="k", ls=":", lw=0.9)
    if report.exceptional_points:
        axes[2].plot([], [], "k:", lw=0.9, label="exceptional points")
    axes[2].legend(fontsize=7, loc="best")
    axes[0].set_xlim(0, report.q_max)
    cls = PHASE_CLASSES[report.phase_class]
    head = title or report.scene
    fig.suptitle(f"{head}: class ({cls[0]}) {cls[1]}, B' = {report.B_prime:.3g}, most unstable grid mode "
                 f"q = {d.most_unstable_q:.3g} (Re $\\lambda_+$ = {d.max_growth_rate:.3g})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def stability_diagram_plot(diagram, path, title: str = "") -> None:
    """Phase classes as categorical colours, the near-exceptional region hatched, the exceptional line drawn."""
    plt = pyplot()
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    cmap = ListedColormap([CLASS_COLOURS[c] for c in sorted(PHASE_CLASSES)])
    norm = BoundaryNorm(np.arange(0.5, 6.5), cmap.N)
    x, y = diagram.x_values, diagram.y_values
    fig, ax = plt.subplots(figsize=(7.5, 5.8))
    ax.pcolormesh(x, y, diagram.phase_class, cmap=cmap, norm=norm, shading="nearest")
    handles = [Patch(facecolor=CLASS_COLOURS[c], label=_label(c)) for c in sorted(PHASE_CLASSES)]
    near = diagram.near_exceptional.astype(float)
    if x.size > 1 and y.size > 1:
        if near.any():
            ax.contourf(x, y, near, levels=[0.5, 1.5], colors="none", hatches=["xxxx"])
            ax.contour(x, y, near, levels=[0.5], colors="k", linewidths=0.5)
        disc = np.where(diagram.phase_class == 5, np.nan, diagram.discriminant)
        if np.nanmin(disc) < 0 < np.nanmax(disc):
            ax.contour(x, y, disc, levels=[0.0], colors="k", linewidths=1.4)
            handles.append(plt.Line2D([], [], color="k", lw=1.4, label="exceptional line (disc = 0)"))
    handles.append(Patch(facecolor="none", edgecolor="k", hatch="xxxx",
                         label=f"eigenvector angle < {diagram.angle_threshold:g} rad"))
    ax.legend(handles=handles, fontsize=7, loc="upper left", framealpha=0.9)
    ax.set_xlabel(diagram.x_name)
    ax.set_ylabel(diagram.y_name)
    fixed = {k: diagram.parameters[k] for k in ("c", "D", "k", "alpha", "zeta2", "chi0", "chi1", "B", "zeta1")
             if k in diagram.parameters and k not in (diagram.x_name, diagram.y_name)}
    sub = ", ".join(f"{k} = {v:g}" for k, v in fixed.items())
    base = f" (other parameters and effects: {diagram.scene})" if diagram.scene else ""
    ax.set_title((title + "\n" if title else "") + f"phase class of M(q) at q = {diagram.q:g}{base}\n{sub}",
                 fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
