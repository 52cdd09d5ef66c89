"""``inhand bench all``'s figure: each method's tick against its budget, and its cost beside
the bare physics of its world."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt

from inhand.viz.figure import legend_and_grid, save_figure

__all__ = ["BudgetBar", "plot_bench_all"]


@dataclass(frozen=True)
class BudgetBar:
    """One bar: a method's measured figure and its budget (us), and its cost over physics."""

    label: str
    value_us: float
    budget_us: float
    over_physics: float


def plot_bench_all(bars: Sequence[BudgetBar], path: Path, *, title: str) -> Path:
    """Left: measured / budget per method (log scale, the budget at 1). Right: the tick's
    median over the bare physics of one control period of the same world."""
    fig, (ax_b, ax_r) = plt.subplots(1, 2, figsize=(11, 0.6 * len(bars) + 2.2), sharey=True)
    y = list(range(len(bars)))
    share = [b.value_us / b.budget_us for b in bars]
    colours = ["tab:green" if s <= 1.0 else "tab:red" for s in share]
    ax_b.barh(y, share, color=colours)
    ax_b.axvline(1.0, color="k", lw=1, ls="--", label="budget")
    for yi, b, s in zip(y, bars, share, strict=True):
        ax_b.text(s, yi, f" {b.value_us:.0f} / {b.budget_us:.0f} us", va="center", fontsize=8)
    ax_b.set_xscale("log")
    ax_b.set_yticks(y, [b.label for b in bars])
    ax_b.set_xlabel("measured / budget (green: within, red: over)")
    ax_b.set_title("tick against its budget", fontsize=9)
    legend_and_grid(ax_b)
    ax_r.barh(y, [b.over_physics for b in bars], color="tab:blue", label="tick / bare physics")
    ax_r.set_xlabel("tick median / bare physics of one control period (s5: of one step)")
    ax_r.set_title("controller cost beside its world's physics", fontsize=9)
    legend_and_grid(ax_r)
    return save_figure(fig, path, title=title)
