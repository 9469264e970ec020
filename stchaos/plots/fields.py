"""Pictures of simulation files: kymographs and snapshots of every field."""

from __future__ import annotations

import numpy as np

from stchaos.errors import InputError
from stchaos.plots.backend import pyplot


def _fields(data) -> list[str]:
    return [k for k in ("eps", "rho", "u") if k in data] or [
        k for k, v in data.items() if isinstance(v, np.ndarray) and v.ndim == 2]


def kymograph(data: dict, path, title: str = "") -> None:
    """Space-time pictures of every field (time upwards)."""
    plt = pyplot()
    names = _fields(data)
    fig, axes = plt.subplots(1, len(names), figsize=(5 * len(names), 6), squeeze=False)
    t, x = data["t"], data["x"]
    for ax, name in zip(axes[0], names):
        im = ax.pcolormesh(x, t, data[name], shading="auto", cmap="viridis" if name == "rho" else "RdBu_r")
        ax.set_xlabel("x")
        ax.set_ylabel("t")
        ax.set_title(name)
        fig.colorbar(im, ax=ax)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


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
        ax.set_ylabel(name)
    axes[-1, 0].set_xlabel("x")
    fig.suptitle(f"{title} t = {t[i]:g}".strip())
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return float(t[i])
