"""Plots of a trial (matplotlib, headless Agg backend)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from inhand.viz.figure import legend_and_grid, save_figure

__all__ = ["plot_commanded_vs_achieved", "plot_finger_forces", "plot_rotation"]

FloatArray = NDArray[np.float64]


def plot_finger_forces(
    t_s: FloatArray,
    forces_n: Mapping[str, FloatArray],
    f_desired_n: float,
    path: Path,
    *,
    phases: Sequence[tuple[str, float]] = (),
    targets_n: Mapping[str, FloatArray] | None = None,
) -> Path:
    """Per-finger contact force magnitude vs time with f_d and each finger's own target."""
    fig, ax = plt.subplots(figsize=(8, 4))
    for name, f in forces_n.items():
        (line,) = ax.plot(t_s, f, label=name, lw=1.2)
        if targets_n is not None and name in targets_n:
            ax.plot(t_s, targets_n[name], color=line.get_color(), lw=0.8, ls=":")
    ax.axhline(f_desired_n, color="k", ls="--", lw=1, label=f"f_d = {f_desired_n:g} N")
    for label, t0 in phases:
        ax.axvline(t0, color="0.6", lw=0.8)
        ax.text(t0, ax.get_ylim()[1], f" {label}", va="top", fontsize=8, color="0.4")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("fingertip force magnitude [N]")
    ax.set_title("Fingertip forces (simulator truth; dotted: each finger's target)")
    legend_and_grid(ax)
    return save_figure(fig, path)


def plot_rotation(
    t_s: FloatArray,
    series_deg: Mapping[str, FloatArray],
    goal_deg: float,
    path: Path,
    *,
    off_axis_deg: Mapping[str, FloatArray] | None = None,
) -> Path:
    """Object rotation about the task axis vs time (truth, estimate, command) and off-axis."""
    rows = 2 if off_axis_deg else 1
    fig, axes = plt.subplots(rows, 1, figsize=(8, 4 + 2.2 * (rows - 1)), sharex=True, squeeze=False)
    ax = axes[0, 0]
    for name, y in series_deg.items():
        ax.plot(t_s, y, label=name, lw=1.4)
    ax.axhline(goal_deg, color="k", ls="--", lw=1, label=f"goal {goal_deg:g} deg")
    ax.axhspan(0.9 * goal_deg, 1.1 * goal_deg, color="g", alpha=0.08, label="goal +-10 %")
    ax.set_ylabel("rotation about u [deg]")
    ax.set_title("Object rotation about the commanded axis")
    legend_and_grid(ax)
    if off_axis_deg:
        ax2 = axes[1, 0]
        for name, y in off_axis_deg.items():
            ax2.plot(t_s, y, label=name, lw=1.2)
        ax2.set_ylabel("off-axis [deg]")
        legend_and_grid(ax2)
    axes[-1, 0].set_xlabel("time [s]")
    return save_figure(fig, path)


def plot_commanded_vs_achieved(
    labels: Sequence[str],
    commanded_deg: Sequence[float],
    achieved_deg: Sequence[float],
    estimated_deg: Sequence[float],
    path: Path,
) -> Path:
    """Bars of commanded, achieved (truth) and estimated rotation per case."""
    x = np.arange(len(labels))
    fig, ax = plt.subplots(figsize=(max(4.0, 1.6 * len(labels) + 2), 4))
    w = 0.27
    ax.bar(x - w, commanded_deg, w, label="commanded")
    ax.bar(x, achieved_deg, w, label="achieved (truth)")
    ax.bar(x + w, estimated_deg, w, label="estimated (touch)")
    ax.set_xticks(x, labels)
    ax.set_ylabel("rotation [deg]")
    ax.set_title("Commanded vs achieved rotation")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    return save_figure(fig, path)
