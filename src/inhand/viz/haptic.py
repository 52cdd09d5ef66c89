"""Plots of the haptic experiments of s5 (Figs. 2 and 7): truth vs haptic estimates over time."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from inhand.viz.figure import legend_and_grid, save_figure

__all__ = ["ESTIMATE_NAMES", "plot_dual_errors", "plot_dual_tracking", "plot_rolling_orientation"]

FloatArray = NDArray[np.float64]
_SCALE = (1e3, 1e3, np.degrees(1.0))
"""From [x m, y m, theta rad] to the plotted [mm, mm, deg]."""


def _shade_false(ax: plt.Axes, t: FloatArray, mask: NDArray[np.bool_], label: str) -> None:
    """Shade the time spans where ``mask`` is False."""
    first = True
    edges = np.flatnonzero(np.diff(np.concatenate([[1], mask.astype(int), [1]])))
    for a, b in zip(edges[::2], edges[1::2], strict=False):
        t_end = t[min(b, len(t) - 1)]
        ax.axvspan(t[a], t_end, color="0.85", label=label if first else None, lw=0)
        first = False


ESTIMATE_NAMES = {
    "hand1": "hand 1 (its wrist F/T, Algorithm 1)",
    "hand2": "hand 2 (its wrist F/T, Algorithm 1)",
    "fused": "fused (Gaussian fusion of both)",
}
"""Legend names of the estimates, by their key in the rows (others are shown as they are)."""


def _finish_panel(ax: plt.Axes, ylabel: str, t0_s: float | None, slip_at_s: float | None) -> None:
    """One x / y / theta panel: the start (dotted) and the injected slip (dashed), label, grid."""
    if t0_s is not None:
        ax.axvline(t0_s, color="0.5", ls=":", lw=1, label="tracking starts (t0)")
    if slip_at_s is not None:
        ax.axvline(slip_at_s, color="C3", ls="--", lw=1, label="shove (injected slip)")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)


def plot_rolling_orientation(
    t_s: FloatArray,
    theta_truth_rad: FloatArray,
    theta_haptic_rad: FloatArray,
    in_contact: NDArray[np.bool_],
    path: Path,
    *,
    slip_at_s: float | None = None,
    title: str = "",
) -> Path:
    """Object orientation, truth vs haptic (Eqs. 4, 6), no-contact phases shaded (Fig. 2d);
    ``title`` names the run."""
    fig, ax = plt.subplots(figsize=(8, 4))
    _shade_false(ax, t_s, np.asarray(in_contact, dtype=bool), "no contact")
    ax.plot(t_s, np.degrees(theta_truth_rad), "k-", lw=1.5, label="truth")
    ax.plot(t_s, np.degrees(theta_haptic_rad), "C1-", lw=1.0, label="haptic (hand 1, Eqs. 4, 6)")
    if slip_at_s is not None:
        ax.axvline(slip_at_s, color="C3", ls="--", lw=1, label="shove (injected slip)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("object orientation theta [deg]")
    legend_and_grid(ax)
    return save_figure(fig, path, title=title)


def plot_dual_tracking(
    t_s: FloatArray,
    truth: FloatArray,
    estimates: Mapping[str, tuple[FloatArray, FloatArray]],
    path: Path,
    *,
    t0_s: float | None = None,
    slip_at_s: float | None = None,
    title: str = "",
) -> Path:
    """x, y, theta over time: truth, each estimate (pose (n, 3), std (n, 3)) with 3-sigma bands
    (Fig. 7). NaN rows of an estimate are gaps. ``title`` names the run."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    labels = ("x [mm]", "y [mm]", "theta [deg]")
    for j, ax in enumerate(axes):
        ax.plot(t_s, truth[:, j] * _SCALE[j], "k-", lw=1.6, label="truth")
        for k, (name, (pose, std)) in enumerate(estimates.items()):
            m = pose[:, j] * _SCALE[j]
            s = 3.0 * std[:, j] * _SCALE[j]
            color = f"C{k}"
            ax.plot(t_s, m, color=color, lw=0.9, label=ESTIMATE_NAMES.get(name, name))
            ax.fill_between(t_s, m - s, m + s, color=color, alpha=0.2, lw=0)
        _finish_panel(ax, labels[j], t0_s, slip_at_s)
    axes[0].set_title("object pose in the plane frame: truth and estimates", fontsize=9)
    axes[0].legend(
        loc="best", fontsize=7, ncol=2, title="shaded: +-3 sigma of each estimate",
        title_fontsize=7,
    )  # fmt: skip
    axes[-1].set_xlabel("time [s]")
    return save_figure(fig, path, title=title)


def plot_dual_errors(
    t_s: FloatArray,
    errors: Mapping[str, tuple[FloatArray, FloatArray]],
    path: Path,
    *,
    t0_s: float | None = None,
    slip_at_s: float | None = None,
    title: str = "",
) -> Path:
    """Estimate minus truth in x, y, theta over time, each with its +-3 sigma band (error
    (n, 3), std (n, 3) per estimate; NaN rows are gaps): where the covariance is honest the
    error stays inside its band. ``title`` names the run."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    labels = ("x error [mm]", "y error [mm]", "theta error [deg]")
    for j, ax in enumerate(axes):
        for k, (name, (err, std)) in enumerate(errors.items()):
            e, s = err[:, j] * _SCALE[j], 3.0 * std[:, j] * _SCALE[j]
            color = f"C{k}"
            ax.plot(t_s, e, color=color, lw=0.8, label=ESTIMATE_NAMES.get(name, name))
            ax.fill_between(t_s, -s, s, color=color, alpha=0.15, lw=0)
        ax.axhline(0.0, color="k", lw=0.8, label="no error")
        _finish_panel(ax, labels[j], t0_s, slip_at_s)
    axes[0].set_title("estimate minus truth (object pose, plane frame)", fontsize=9)
    axes[0].legend(
        loc="best", fontsize=7, ncol=2, title="shaded: +-3 sigma of each estimate",
        title_fontsize=7,
    )  # fmt: skip
    axes[-1].set_xlabel("time [s]")
    return save_figure(fig, path, title=title)
