"""What every plot here ends with: the house legend and grid, and writing the PNG."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

__all__ = ["DPI", "legend_and_grid", "save_figure"]

DPI = 110
"""Resolution of every figure written, dots per inch."""


def legend_and_grid(ax: Axes) -> None:
    """A small legend (8 pt, placed where it hides least) and the light grid of the plots."""
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)


def save_figure(fig: Figure, path: Path, *, title: str = "", tight: bool = True) -> Path:
    """Write ``fig`` to ``path`` (PNG, :data:`DPI`) and close it; returns ``path``.

    Args:
        fig: the figure.
        path: file to write.
        title: a title over the whole figure (none when empty).
        tight: lay the panels out with ``tight_layout`` first (off for a figure whose colour
            bar spans several panels).
    """
    if title:
        fig.suptitle(title, fontsize=10)
    if tight:
        fig.tight_layout()
    fig.savefig(path, dpi=DPI, bbox_inches="tight", pad_inches=0.15)  # no label cut off
    plt.close(fig)
    return path
