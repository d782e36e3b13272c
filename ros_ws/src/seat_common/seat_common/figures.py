"""Matplotlib figures without pyplot: a Figure on its own Agg canvas, and PNG output."""

from __future__ import annotations

from typing import Literal


def agg_figure(
    figsize: tuple[float, float],
    layout: Literal["constrained", "compressed", "tight"] | None = "constrained",
):
    """A matplotlib Figure with an Agg canvas (no pyplot, no backend switch, no global state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def save_png(fig, path, dpi: int = 100) -> None:
    """Write ``fig`` as PNG to ``path`` (format fixed, whatever the file name)."""
    fig.savefig(path, format="png", dpi=dpi)
