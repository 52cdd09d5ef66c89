"""s2 Figs. 8-10 for a visuotactile trial: force error per pad and the object's position and
orientation error (truth) over time, with the moments a new target was set."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt

from inhand.viz.figure import legend_and_grid, save_figure

__all__ = ["plot_trial"]


def plot_trial(trial: Any, path: Path) -> Path:
    """Three stacked panels over time: force error (f1, f2), position error (x, y, z, red,
    green, blue as s2 Fig. 8) and orientation error; dashed lines where a target was set,
    shading where the camera was blind or the object pushed."""
    col = trial.rows.column
    t = col("t")
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    keys = trial.rows.keys()  # a Recorder, not a dict
    n = sum(1 for k in keys if k.endswith("_true_n"))
    for i in range(1, n + 1):
        axes[0].plot(t, col(f"f{i}_true_n") - col(f"f{i}_plan_n"), label=f"contact {i}")
    axes[0].set_ylabel("force error\n(true - planned), N")
    for k, c in zip(("ex_mm", "ey_mm", "ez_mm"), ("tab:red", "tab:green", "tab:blue"), strict=True):
        axes[1].plot(t, col(k), color=c, label=k[1])
    axes[1].set_ylabel("position error, mm")
    axes[1].set_ylim(-15, 15)
    axes[2].plot(t, col("erot_deg"), color="k", label="|rotation error|")
    axes[2].set_ylabel("orientation error, deg")
    axes[2].set_ylim(0, 10)
    axes[2].set_xlabel("time, s")
    for ax in axes:
        for t0, _ in trial.target_starts:
            ax.axvline(t0, color="0.5", ls="--", lw=0.8)
        for window, colour in ((trial.push_window_s, "tab:orange"), (trial.loss_window_s, "0.8")):
            if window is not None:
                ax.axvspan(*window, color=colour, alpha=0.4)
        legend_and_grid(ax)
    title = (
        f"visuotactile {trial.config.phase}: {trial.config.object_name}, seed {trial.config.seed}"
    )
    return save_figure(fig, path, title=title + (" - DROPPED" if trial.dropped else ""))
