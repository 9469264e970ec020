"""Pictures of simulation files: kymographs and snapshots of every field.

Colour limits are robust to single spikes: they span the
:data:`PERCENTILES` of a field's values (stated on the colour bar), and
values beyond them show in the end colours (the bar's arrows). A field that
takes both signs (a strain) gets a diverging map centred on zero, with
limits symmetric about it; a field of one sign a sequential map. The fields
of the built-in models are nondimensional.
"""

from __future__ import annotations

import numpy as np

from stchaos.errors import InputError
from stchaos.plots.backend import pyplot

#: percentiles of a field's values that bound its colours (a lone spike does not wash out the rest)
PERCENTILES = (0.5, 99.5)


def _fields(data) -> list[str]:
    names = data.get("attrs", {}).get("field_names")
    if names is not None:
        return [str(n) for n in names if str(n) in data]
    return [k for k in ("eps", "rho", "u") if k in data] or [
        k for k, v in data.items() if isinstance(v, np.ndarray) and v.ndim == 2]


def colour_scale(values) -> dict:
    """Colour map and limits for a field: ``{"cmap", "vmin", "vmax", "extend", "diverging"}``.

    Limits are the :data:`PERCENTILES` of the finite values; a field with
    values of both signs (beyond the percentiles' span times 1e-3) is
    diverging: ``RdBu_r`` with limits ``-L, L`` where ``L`` is the upper
    percentile of ``|values|``, so zero is the map's centre.
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"cmap": "viridis", "vmin": 0.0, "vmax": 1.0, "extend": "neither", "diverging": False}
    lo, hi = (float(p) for p in np.percentile(v, PERCENTILES))
    span = max(hi - lo, abs(hi), abs(lo), 1e-300)
    diverging = lo < -1e-3 * span and hi > 1e-3 * span
    if diverging:
        limit = float(np.percentile(np.abs(v), PERCENTILES[1]))
        lo, hi = -limit, limit
    if hi <= lo:  # a constant field
        pad = 1e-3 * max(abs(lo), 1.0)
        lo, hi = lo - pad, hi + pad
    below, above = bool(v.min() < lo), bool(v.max() > hi)
    extend = {(True, True): "both", (True, False): "min", (False, True): "max"}.get((below, above), "neither")
    return {"cmap": "RdBu_r" if diverging else "viridis", "vmin": lo, "vmax": hi, "extend": extend,
            "diverging": diverging}


def colour_label(name: str, scale: dict) -> str:
    """The colour bar's label: the field, its units, and how its limits were chosen."""
    centre = ", centred on 0" if scale["diverging"] else ""
    low, high = PERCENTILES
    return f"{name} (nondimensional)\ncolours span the {low:g}-{high:g} percentiles{centre}"


def kymograph(data: dict, path, title: str = "") -> None:
    """Space-time pictures of every field (time upwards), each with a labelled colour bar (:func:`colour_scale`)."""
    plt = pyplot()
    fig = kymograph_figure(data, title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def kymograph_figure(data: dict, title: str = ""):
    """The figure :func:`kymograph` writes (for callers that add to it, and for tests)."""
    plt = pyplot()
    names = _fields(data)
    fig, axes = plt.subplots(1, len(names), figsize=(5 * len(names), 6), squeeze=False)
    t, x = data["t"], data["x"]
    for ax, name in zip(axes[0], names):
        scale = colour_scale(data[name])
        im = ax.pcolormesh(x, t, data[name], shading="auto", cmap=scale["cmap"], vmin=scale["vmin"],
                           vmax=scale["vmax"])
        ax.set_xlabel("x")
        ax.set_ylabel("t")
        ax.set_title(name)
        bar = fig.colorbar(im, ax=ax, extend=scale["extend"])
        bar.set_label(colour_label(name, scale), fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def snapshot(data: dict, path, time: float | None = None, title: str = "") -> float:
    """Profiles of every field at the saved time nearest ``time`` (default: the last). Returns that time."""
    plt = pyplot()
    t = data["t"]
    i = len(t) - 1 if time is None else int(np.argmin(np.abs(t - time)))
    if time is not None and not (t[0] - 1e-9 <= time <= t[-1] + 1e-9):
        raise InputError(f"time={time:g} is outside the saved range {t[0]:g}..{t[-1]:g}")
    names = _fields(data)
    fig, axes = plt.subplots(len(names), 1, figsize=(7, 2.6 * len(names)), sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        ax.plot(data["x"], data[name][i])
        ax.set_ylabel(f"{name} (nondimensional)")
    axes[-1, 0].set_xlabel("x")
    fig.suptitle(f"{title} t = {t[i]:g}".strip())
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return float(t[i])
