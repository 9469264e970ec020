"""Pictures of numerical phase diagrams.

:func:`phase_diagram_plot` draws a :class:`~stchaos.elastomer.phase_diagram.PhaseDiagram`
over one or two varied parameters: one cell per grid point coloured by its
class, with its short label and, where a spectrum was computed, the largest
exponent. Over two parameters of the elastomer's M(q), the boundaries of the
linear phase classes of the scene's grid modes
(:func:`stchaos.elastomer.linear_stability.discrete_dispersion`) are drawn on top, so
the nonlinear states can be compared with the linear stability of the
homogeneous state.
"""

from __future__ import annotations

import numpy as np

from stchaos.errors import InputError
from stchaos.plots.backend import pyplot

#: colour and short label of each class (Okabe-Ito colours where possible)
PHASE_STYLE = {
    "homogeneous": ("#56B4E9", "H"),
    "segregated": ("#0072B2", "S"),
    "travelling pulse": ("#E69F00", "P"),
    "wavetrain": ("#009E73", "W"),
    "coexistence": ("#CC79A7", "Co"),
    "chaotic": ("#D55E00", "Ch"),
    "oscillatory": ("#F0E442", "O"),
    "irregular": ("#BBBBBB", "I"),
    "contractile collapse": ("#333333", "X"),
    "failed": ("#FFFFFF", "?"),
    "multistable": ("#882255", "M"),  # a cell whose seeds reached different classes (their labels follow)
    "pending": ("#EEEEEE", "·"),  # a campaign's point not computed yet
}


def _edges(values: np.ndarray) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def linear_classes(target, params: dict, x_name: str, x_values, y_name: str, y_values, resolution: int = 80):
    """Linear phase class (1..5) of the scene's grid modes on a fine grid covering the two ranges.

    Returns ``(x_fine, y_fine, classes)`` with ``classes`` of shape
    ``(resolution, resolution)`` (rows follow y), or None when the target is
    not an elastomer scene or a varied name does not enter M(q).
    """
    from stchaos.models.targets import resolve_target
    from stchaos.elastomer.linear_stability import LINEAR_PARAMS, discrete_dispersion, is_elastomer

    if x_name not in LINEAR_PARAMS or y_name not in LINEAR_PARAMS:
        return None
    system = resolve_target(target, params).system
    if not is_elastomer(system):
        return None
    base = dict(system.values)
    xe, ye = _edges(np.asarray(x_values, dtype=float)), _edges(np.asarray(y_values, dtype=float))
    xf = np.linspace(xe[0], xe[-1], resolution)
    yf = np.linspace(ye[0], ye[-1], resolution)
    classes = np.zeros((resolution, resolution), dtype=int)
    for i, yv in enumerate(yf):
        for j, xv in enumerate(xf):
            classes[i, j] = discrete_dispersion({**base, x_name: xv, y_name: yv}).phase_class
    return xf, yf, classes


def phase_diagram_plot(diagram, path, title: str = "", params: dict | None = None, linear: bool = True) -> None:
    """Draw a phase diagram over one or two varied parameters into a PNG.

    Parameters
    ----------
    diagram : PhaseDiagram
    path : path
    title : str
    params : dict, optional
        The fixed overrides of the run (for the linear classes).
    linear : bool
        Draw the boundaries of the linear classes (two parameters of M(q) only).

    Raises
    ------
    InputError
        More than two varied parameters.
    """
    from stchaos.elastomer.linear_stability import PHASE_CLASSES

    names = list(diagram.vary)
    if len(names) > 2:
        raise InputError(f"a phase diagram picture takes one or two varied parameters, got {len(names)}")
    plt = pyplot()
    from matplotlib.patches import Patch
    xs = np.asarray(diagram.vary[names[0]], dtype=float)
    ys = np.asarray(diagram.vary[names[1]], dtype=float) if len(names) == 2 else np.array([0.0])
    grid = diagram.grid().reshape(xs.size, ys.size)  # first name slowest: rows follow x
    points = np.empty(len(diagram.points), dtype=object)
    points[:] = diagram.points
    points = points.reshape(xs.size, ys.size)
    fig, ax = plt.subplots(figsize=(7.8, 5.6) if len(names) == 2 else (7.8, 2.6))
    xe, ye = _edges(xs), _edges(ys)
    seen = []
    for i in range(xs.size):
        for j in range(ys.size):
            phase = grid[i, j]
            colour, short = PHASE_STYLE.get(phase, ("#FFFFFF", "?"))
            if phase not in seen:
                seen.append(phase)
            ax.add_patch(plt.Rectangle((xe[i], ye[j]), xe[i + 1] - xe[i], ye[j + 1] - ye[j], facecolor=colour,
                                       edgecolor="0.6" if phase == "failed" else "white", lw=1.5))
            p = points[i, j]
            text = short
            if phase == "multistable":  # the seeds' own classes
                text += "\n" + "|".join(PHASE_STYLE.get(ph, ("", "?"))[1] for ph in p.get("phases", []))
            if p.get("lambda1") is not None:
                text += f"\n$\\lambda_1$={p['lambda1']:.2f}\n±{p['lambda1_stderr']:.2f}"
            elif p.get("speed") is not None and phase in ("travelling pulse", "wavetrain"):
                text += f"\nc={p['speed']:.2f}"
            dark = phase in ("contractile collapse", "segregated", "chaotic", "multistable")
            ax.text(xs[i], ys[j], text, ha="center", va="center", fontsize=7, color="white" if dark else "black")
    ax.set_xlim(xe[0], xe[-1])
    ax.set_ylim(ye[0], ye[-1])
    handles = [Patch(facecolor=PHASE_STYLE.get(ph, ("#FFFFFF", "?"))[0], edgecolor="0.5",
                     label=f"{PHASE_STYLE.get(ph, ('', '?'))[1]}: {ph}") for ph in seen]
    if len(names) == 2 and linear:
        lin = linear_classes(diagram.target, params or {}, names[0], xs, names[1], ys)
        if lin is not None:
            xf, yf, cls = lin
            for c in sorted(set(np.unique(cls))):
                mask = (cls == c).astype(float)
                if 0 < mask.sum() < mask.size:
                    ax.contour(xf, yf, mask, levels=[0.5], colors="k", linewidths=1.0, linestyles="--")
            for c in np.unique(cls):
                cells = np.argwhere(cls == c)
                iy, ix = np.round(cells.mean(axis=0)).astype(int)
                if cls[iy, ix] != c:  # a region that does not hold its centroid: one of its own cells
                    iy, ix = cells[len(cells) // 2]
                ax.text(xf[ix], yf[iy], f"({PHASE_CLASSES[int(c)][0]})", fontsize=8, color="0.15",
                        ha="center", va="center", style="italic", alpha=0.8,
                        bbox=dict(facecolor="white", alpha=0.5, lw=0, pad=0.5))
            handles.append(plt.Line2D([], [], color="k", ls="--", lw=1.0,
                                      label="linear classes (i)-(v) of the grid modes"))
    ax.set_xlabel(names[0])
    if len(names) == 2:
        ax.set_ylabel(names[1])
    else:
        ax.set_yticks([])
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), framealpha=0.9)
    ax.set_title(title or f"{diagram.target}: long-time state of every point ({len(diagram.points)} points)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
