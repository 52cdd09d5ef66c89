"""s3 Figs. 4-6 for a rigidity trial and its baseline: the tag's path over the target, the
contact forces against the crush force with the plan's decomposition, and TRD over time."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes

from inhand.viz.figure import legend_and_grid, save_figure

__all__ = ["plot_rigidity"]

_TRACK = 5.0


def _path_in_plane(trial: Any) -> tuple[np.ndarray, np.ndarray]:
    """(target, tracked) in the plane of the tag's x and y axes at the path's start, mm."""
    rows = trial.rows
    track = rows.column("ctl_phase_index") == _TRACK
    p = rows.column("tag_B")[track]
    if len(trial.path_B) < 2 or not len(p):
        return np.zeros((0, 2)), np.zeros((0, 2))
    X = trial.path_start_B
    axes, origin = X[:3, :2], X[:3, 3]
    return (trial.path_B - origin) @ axes * 1e3, (p - origin) @ axes * 1e3


def plot_rigidity(
    method: Any,
    baseline: Any | None,
    path: Path,
    *,
    title: str,
    tracked: str = "tag path (in the tag's plane)",
    source: str = "truth",
) -> Path:
    """Path (target, method, baseline), contact forces (truth) with the crush force and the
    method's planned components, and TRD, over time. ``tracked`` titles the path panel and
    ``source`` says where the tracked point comes from."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    runs = [("method", method, "tab:blue"), ("baseline", baseline, "tab:orange")]
    drawn_target = False
    for name, trial, colour in runs:
        if trial is None or not len(trial.rows):
            continue
        target, points = _path_in_plane(trial)
        if not drawn_target and len(target):
            axes[0].plot(target[:, 0], target[:, 1], color="k", lw=2, alpha=0.3, label="target")
            drawn_target = True
        if len(points):
            axes[0].plot(points[:, 0], points[:, 1], color=colour, lw=1, label=f"{name} ({source})")
        t = trial.rows.column("t")
        forces = trial.rows.column("contact_force_n")
        axes[1].plot(t, forces.max(axis=1), color=colour, label=f"{name}: largest contact")
        if name == "method" and "ctl_f_c_n" in trial.rows:
            for key, style in (
                ("ctl_f_ope_n", ":"),
                ("ctl_f_int_r_n", "--"),
                ("ctl_f_int_mu_n", "-."),
            ):
                axes[1].plot(
                    t,
                    trial.rows.column(key).max(axis=1),
                    color="0.4",
                    ls=style,
                    lw=0.8,
                    label=key[4:-2].replace("_", " "),
                )
        if "ctl_trd_pct" in trial.rows:
            axes[2].plot(t, trial.rows.column("ctl_trd_pct"), color=colour, label=name)
    _crush_line(axes[1], getattr(method, "crush_force_n", None))
    axes[0].set(
        xlabel="along the path's first axis, mm",
        ylabel="second axis, mm",
        title=tracked,
    )
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[1].set(xlabel="time, s", ylabel="force, N", title="contact forces (truth) and plan")
    axes[2].set(xlabel="time, s", ylabel="TRD, %", title="fingertip TRD (encoders)")
    for ax in axes:
        legend_and_grid(ax)
    return save_figure(fig, path, title=title)


def _crush_line(ax: Axes, crush_n: float | None) -> None:
    """The crush force as a line, or, far above the forces drawn (the egg's 25 N against
    ~1.5 N), named in the legend only so the forces keep the axis."""
    if crush_n is None:
        return
    drawn = [np.asarray(line.get_ydata(), dtype=float) for line in ax.get_lines()]
    top = max((float(np.nanmax(y)) for y in drawn if y.size), default=0.0)
    if crush_n <= 3.0 * top:
        ax.axhline(crush_n, color="tab:red", ls="--", label=f"crush {crush_n:g} N")
    else:
        ax.plot([], [], color="tab:red", ls="--", label=f"crush {crush_n:g} N (off the axis)")
