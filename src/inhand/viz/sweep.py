"""A sweep's figure: the success rate against each swept parameter, one panel per parameter.

The figure's data is a frozen description (:class:`SweepFigure`); :func:`draw_sweep` returns the
drawn matplotlib figure, so a test reads the points and error bars that went into the PNG.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from inhand.errors import ConfigError
from inhand.viz.figure import save_figure

__all__ = ["SweepFigure", "SweepPanel", "draw_sweep", "plot_sweep"]

_PANEL_W_IN = 4.4
_PANEL_H_IN = 3.4


@dataclass(frozen=True, kw_only=True)
class SweepPanel:
    """One panel: the success rate at each value of one parameter, the others pooled.

    Attributes:
        parameter: the parameter's name (the x-axis label).
        labels: its values as text, in order.
        x: the values as numbers when every value is one (a numeric axis); None: the labels
            are categories, drawn at 0, 1, 2, ...
        rates: success rate at each value, in [0, 1].
        low: lower end of each rate's Wilson 95 % interval.
        high: upper end of each rate's Wilson 95 % interval.
        trials: trials pooled at each value.
    """

    parameter: str
    labels: tuple[str, ...]
    x: tuple[float, ...] | None
    rates: tuple[float, ...]
    low: tuple[float, ...]
    high: tuple[float, ...]
    trials: tuple[int, ...]

    def __post_init__(self) -> None:
        n = len(self.labels)
        sizes = [len(s) for s in (self.rates, self.low, self.high, self.trials)]
        if self.x is not None:
            sizes.append(len(self.x))
        if n == 0 or any(s != n for s in sizes):
            raise ConfigError(f"sweep panel {self.parameter!r}: series of lengths {n}, {sizes}")

    @property
    def positions(self) -> tuple[float, ...]:
        """Where the points are drawn on the x axis."""
        return self.x if self.x is not None else tuple(float(i) for i in range(len(self.labels)))


@dataclass(frozen=True, kw_only=True)
class SweepFigure:
    """What ``sweep.png`` draws.

    Attributes:
        title: names the sweep (experiment, parameters, trials per point, seed).
        panels: one per swept parameter, in the order given.
    """

    title: str
    panels: Sequence[SweepPanel]


def _panel(ax: Axes, panel: SweepPanel) -> None:
    pos = np.asarray(panel.positions, dtype=float)
    rates = np.asarray(panel.rates, dtype=float)
    err = np.stack([rates - np.asarray(panel.low), np.asarray(panel.high) - rates])  # (2, n)
    ax.errorbar(pos, rates, yerr=err, fmt="o-" if panel.x is not None else "o", capsize=4)
    for x, r, n in zip(pos, panel.rates, panel.trials, strict=True):
        ax.annotate(f"n={n}", (x, r), textcoords="offset points", xytext=(6, 4), fontsize=7)
    if panel.x is None:
        ax.set_xticks(pos, panel.labels)
        ax.set_xlim(-0.5, len(pos) - 0.5)
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel(panel.parameter)
    ax.set_ylabel("success rate (bars: Wilson 95 %)")
    ax.grid(alpha=0.3)


def draw_sweep(data: SweepFigure) -> Figure:
    """The figure: one panel per parameter, the title over them."""
    n = len(data.panels)
    fig, axes = plt.subplots(1, n, figsize=(_PANEL_W_IN * n, _PANEL_H_IN), squeeze=False)
    for ax, panel in zip(axes[0], data.panels, strict=True):
        _panel(ax, panel)
    fig.suptitle(data.title, fontsize=10)
    return fig


def plot_sweep(data: SweepFigure, path: Path) -> Path:
    """Draw ``data`` and write it to ``path`` (PNG); returns ``path``."""
    return save_figure(draw_sweep(data), path)
