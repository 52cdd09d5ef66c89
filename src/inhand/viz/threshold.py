"""s4 Figs. 13-19 for a threshold trial: per finger, the fingertip's normal force and its
largest centroid change against the fingertip's movement along x, y and z of B, coloured by
phase, with F1, F2, the grip target and the crush force."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from inhand.viz.figure import legend_and_grid, save_figure

__all__ = ["plot_threshold"]

_PHASE_NAMES = ("touch", "probe", "grip", "move", "twist", "hold", "done")
_COLOURS = ("tab:gray", "tab:purple", "tab:blue", "tab:green", "tab:orange", "tab:olive", "k")


def plot_threshold(
    trial: Any,
    path: Path,
    *,
    title: str,
    stop_n: float,
    evade_n: float,
    crush_n: float | None,
    dr_m: float,
) -> Path:
    """4 x 3 panels: rows (finger 1 force, finger 1 centroid change, finger 2 force, finger 2
    centroid change), columns the fingertip's displacement along x, y, z (mm, from its start)."""
    rows = trial.rows
    phase = rows.column("ctl_phase").astype(int)
    fig, axes = plt.subplots(4, 3, figsize=(14, 13), sharex="col")
    for k, f in enumerate(("f1", "f2")):
        tip = rows.column(f"ctl_{f}_tip_B") * 1e3
        start = int(np.argmax(np.all(np.isfinite(tip), axis=1) & np.any(tip != 0.0, axis=1)))
        move = tip - tip[start]
        force = rows.column(f"ctl_{f}_total_normal_n")
        change = rows.column(f"ctl_{f}_centroid_change_m") * 1e6
        grip = rows.column(f"ctl_{f}_grip_n")
        for axis in range(3):
            ax_f, ax_c = axes[2 * k, axis], axes[2 * k + 1, axis]
            for p, name in enumerate(_PHASE_NAMES):
                m = phase == p
                if np.any(m):
                    ax_f.plot(move[m, axis], force[m], ".", ms=2, color=_COLOURS[p], label=name)
                    ax_c.plot(move[m, axis], change[m], ".", ms=2, color=_COLOURS[p], label=name)
            ax_f.axhline(stop_n, color="tab:red", lw=0.8, ls="--", label="F1")
            ax_f.axhline(evade_n, color="tab:red", lw=0.8, label="F2")
            ax_f.plot(move[:, axis], grip, color="tab:cyan", lw=0.6, label="grip target")
            if crush_n is not None:
                ax_f.axhline(crush_n, color="k", lw=0.8, ls=":", label="crush force")
            ax_c.axhline(dr_m * 1e6, color="tab:red", lw=0.8, ls="--", label="dr")
            ax_f.set_ylabel(f"finger {k + 1}: normal force, N")
            ax_c.set_ylabel(f"finger {k + 1}: largest centroid change, um")
            axes[3, axis].set_xlabel(f"fingertip movement along {'xyz'[axis]}_B, mm")
            if axis == 0:
                legend_and_grid(ax_f)
                legend_and_grid(ax_c)
            else:
                ax_f.grid(True, alpha=0.3)
                ax_c.grid(True, alpha=0.3)
    fig.suptitle(title)
    return save_figure(fig, path)
