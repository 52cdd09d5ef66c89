"""Plots of an F/T sensor calibration (s5, Appendix A.1): expected vs measured, before and after."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import ArrayLike

from inhand.viz.figure import save_figure

__all__ = ["plot_expected_vs_measured", "plot_residuals"]

_LABELS = (
    ("f_x", "N"),
    ("f_y", "N"),
    ("f_z", "N"),
    ("tau_x", "N m"),
    ("tau_y", "N m"),
    ("tau_z", "N m"),
)


def _check(*arrays: ArrayLike) -> list[np.ndarray]:
    out = [np.asarray(a, dtype=float) for a in arrays]
    for a in out:
        if a.ndim != 2 or a.shape[1] != 6 or a.shape != out[0].shape:
            raise ValueError(f"wrench arrays must all be (N, 6), got {[x.shape for x in out]}")
    return out


def plot_expected_vs_measured(
    expected: ArrayLike, raw: ArrayLike, calibrated: ArrayLike, path: Path, *, title: str = ""
) -> Path:
    """Per axis of the wrench (f_x .. tau_z), measured against expected, before and after.

    Args:
        expected: expected wrenches [f~, tau~] per pose, shape (N, 6).
        raw: the sensor's averaged raw wrenches per pose, shape (N, 6).
        calibrated: the same after calibration (Eqs. A3, A6), shape (N, 6).
        path: PNG to write.
        title: figure title.
    """
    e, r, c = _check(expected, raw, calibrated)
    fig, axes = plt.subplots(2, 3, figsize=(12, 7.5))
    for k, ax in enumerate(axes.flat):
        name, unit = _LABELS[k]
        lo, hi = float(np.min([e[:, k], r[:, k], c[:, k]])), float(np.max([e[:, k], r[:, k]]))
        ax.plot([lo, hi], [lo, hi], color="0.6", lw=1, ls="--", label="measured = expected")
        ax.plot(e[:, k], r[:, k], "o", ms=4, mfc="none", color="tab:red", label="before (raw)")
        ax.plot(e[:, k], c[:, k], "x", ms=5, color="tab:blue", label="after calibration")
        ax.set_xlabel(f"expected {name} [{unit}]")
        ax.set_ylabel(f"measured {name} [{unit}]")
        ax.grid(alpha=0.3)
        if k == 0:
            ax.legend(fontsize=8, loc="upper left")
    return save_figure(fig, path, title=title)


def plot_residuals(
    expected: ArrayLike, raw: ArrayLike, calibrated: ArrayLike, path: Path, *, title: str = ""
) -> Path:
    """Per pose and axis, measured - expected before and after calibration (log scale).

    Args: as :func:`plot_expected_vs_measured`.
    """
    e, r, c = _check(expected, raw, calibrated)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    poses = np.arange(len(e))
    for ax, cols, unit in ((axes[0], range(3), "N"), (axes[1], range(3, 6), "N m")):
        for k in cols:
            (line,) = ax.semilogy(poses, np.abs(r[:, k] - e[:, k]), "o-", ms=3, lw=0.8)
            ax.semilogy(
                poses, np.abs(c[:, k] - e[:, k]), "x--", ms=4, lw=0.8, color=line.get_color()
            )
            line.set_label(f"{_LABELS[k][0]}: o before, x after")
        ax.set_xlabel("pose")
        ax.set_ylabel(f"|measured - expected| [{unit}]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    return save_figure(fig, path, title=title)
