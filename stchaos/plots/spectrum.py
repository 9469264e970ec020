"""Picture of a tangent-space Lyapunov spectrum."""

from __future__ import annotations

import numpy as np

from stchaos.plots.backend import pyplot


def plot_spectrum(spec, path) -> None:
    """Exponents of a :class:`~stchaos.run.spectrum.SpectrumResult` against their index, bars of 2 standard errors."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    i = np.arange(spec.exponents.size) + 1
    ax.errorbar(i, spec.exponents, yerr=2 * spec.stderr, fmt="o", ms=3, capsize=2)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("i")
    ax.set_ylabel("exponent (per time unit)")
    ax.set_title(f"tangent-space spectrum, {spec.numerics.get('scene') or spec.system}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
