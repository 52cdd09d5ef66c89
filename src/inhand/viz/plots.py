"""Plots of a trial (matplotlib, headless Agg backend).

Each plot takes the data it draws as a frozen figure description and returns it, so a test
reads exactly the series, bands and limits that went into the PNG.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from numpy.typing import NDArray

from inhand.viz.figure import legend_and_grid, save_figure

__all__ = [
    "ForcesFigure",
    "RotationFigure",
    "plot_commanded_vs_achieved",
    "plot_finger_forces",
    "plot_rotation",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class ForcesFigure:
    """What ``forces.png`` draws.

    Attributes:
        title: names the run (experiment, robot, object, ...).
        t_s: sample times, s.
        forces_n: per finger, the fingertip contact force magnitude, N (simulator truth).
        f_nominal_n: the nominal target f_d every finger starts from, N (s1: 5 N).
        targets_n: per finger, the force target the controller actually asked for, N (after
            balancing; drawn dotted in the finger's colour).
        phases: (phase name, start time in s) of each phase, in order.
    """

    title: str
    t_s: FloatArray
    forces_n: Mapping[str, FloatArray]
    f_nominal_n: float
    targets_n: Mapping[str, FloatArray] = field(default_factory=dict)
    phases: Sequence[tuple[str, float]] = ()


@dataclass(frozen=True, kw_only=True)
class RotationFigure:
    """What ``rotation.png`` draws: rotation about the task axis u, and off it.

    Attributes:
        title: names the run (robot, object, axis, angle).
        t_s: sample times, s.
        series_deg: rotation about u, deg, by name (truth, estimate, command; signed).
        goal_deg: the commanded total rotation gamma, deg (signed).
        band_deg: the success band on the achieved angle, (low, high) deg: 80-120 % of gamma.
        off_axis_deg: rotation about axes other than u, deg, by name (>= 0).
        off_axis_limit_deg: the success limit on the off-axis rotation, deg.
        judged_at_s: when the criterion is judged (the end of the rotation), s; None: not marked.
    """

    title: str
    t_s: FloatArray
    series_deg: Mapping[str, FloatArray]
    goal_deg: float
    band_deg: tuple[float, float]
    off_axis_deg: Mapping[str, FloatArray]
    off_axis_limit_deg: float
    judged_at_s: float | None = None


def _phase_marks(ax: Axes, phases: Sequence[tuple[str, float]]) -> None:
    """A vertical line at each phase start, its name just inside the top of the axes, staggered
    on two rows so that names of phases that start close together do not overlap."""
    for i, (label, t0) in enumerate(phases):
        ax.axvline(t0, color="0.6", lw=0.8)
        ax.annotate(
            f"{label} >",
            xy=(t0, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(2, -3 - 9 * (i % 2)),
            textcoords="offset points",
            va="top",
            fontsize=7,
            color="0.3",
        )


def plot_finger_forces(fig_data: ForcesFigure, path: Path) -> ForcesFigure:
    """Per-finger contact force magnitude vs time, each finger's own target and the nominal f_d."""
    fig, ax = plt.subplots(figsize=(9, 4.4))
    d = fig_data
    for name, f in d.forces_n.items():
        (line,) = ax.plot(d.t_s, f, label=f"{name} |f| (truth)", lw=1.2)
        if name in d.targets_n:
            ax.plot(
                d.t_s, d.targets_n[name], color=line.get_color(), lw=0.9, ls=":",
                label=f"{name} target (controller)",
            )  # fmt: skip
    nominal = f"nominal f_d = {d.f_nominal_n:g} N" + (" (before balancing)" if d.targets_n else "")
    ax.axhline(d.f_nominal_n, color="k", ls="--", lw=0.8, label=nominal)
    _phase_marks(ax, d.phases)
    ax.set_ylim(top=ax.get_ylim()[1] * 1.12)  # room for the phase names
    ax.set_xlabel("time [s]")
    ax.set_ylabel("fingertip contact force magnitude [N]")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7)
    ax.grid(alpha=0.3)
    save_figure(fig, path, title=d.title)
    return d


def plot_rotation(fig_data: RotationFigure, path: Path) -> RotationFigure:
    """Rotation about u vs time (truth, estimate, command) with the success band; off-axis below
    with its limit."""
    d = fig_data
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(9, 6.4), sharex=True, height_ratios=(2, 1))
    if d.judged_at_s is not None:
        for a in (ax, ax2):
            a.axvline(
                d.judged_at_s, color="0.5", lw=0.8, ls="-.",
                label="end of rotation (judged here); final hold after",
            )  # fmt: skip
    for name, y in d.series_deg.items():
        ax.plot(d.t_s, y, label=name, lw=1.4)
    ax.axhline(d.goal_deg, color="k", ls="--", lw=1, label=f"goal gamma = {d.goal_deg:g} deg")
    lo, hi = d.band_deg
    ax.axhspan(lo, hi, color="g", alpha=0.1, label=f"success: {lo:.1f} to {hi:.1f} deg (80-120 %)")
    ax.set_ylabel("rotation about u [deg]")
    ax.set_title("rotation about the commanded axis u (palm frame)", fontsize=9)
    legend_and_grid(ax)
    for name, y in d.off_axis_deg.items():
        ax2.plot(d.t_s, y, label=name, lw=1.2)
    ax2.axhline(
        d.off_axis_limit_deg, color="r", ls="--", lw=1,
        label=f"success limit {d.off_axis_limit_deg:g} deg",
    )  # fmt: skip
    ax2.set_ylabel("off-axis rotation [deg]")
    ax2.set_xlabel("time [s]")
    legend_and_grid(ax2)
    save_figure(fig, path, title=d.title)
    return d


def plot_commanded_vs_achieved(
    labels: Sequence[str],
    commanded_deg: Sequence[float],
    achieved_deg: Sequence[float],
    estimated_deg: Sequence[float],
    path: Path,
    *,
    title: str = "Commanded vs achieved rotation",
) -> Path:
    """Bars of commanded, achieved (truth) and estimated rotation per case."""
    x = np.arange(len(labels))
    fig, ax = plt.subplots(figsize=(max(4.0, 1.6 * len(labels) + 2), 4))
    w = 0.27
    ax.bar(x - w, commanded_deg, w, label="commanded")
    ax.bar(x, achieved_deg, w, label="achieved (truth)")
    ax.bar(x + w, estimated_deg, w, label="estimated (touch)")
    ax.set_xticks(x, labels)
    ax.set_xlabel("case (axis, feedback)")
    ax.set_ylabel("rotation [deg]")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    return save_figure(fig, path)
