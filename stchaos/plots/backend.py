"""The one matplotlib set-up of stchaos: pyplot on the non-interactive Agg backend (files, no display)."""

from __future__ import annotations


def pyplot():
    """``matplotlib.pyplot`` with the Agg backend selected.

    Returns
    -------
    module
        ``matplotlib.pyplot``.

    Notes
    -----
    matplotlib is imported here, on the first picture, not when a module is
    imported: it would otherwise add to the start-up time of every CLI command.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def supported_formats() -> dict[str, str]:
    """File extensions (without the dot) the Agg canvas writes, with their descriptions (``{"png": ...}``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    return dict(FigureCanvasAgg.get_supported_filetypes())
