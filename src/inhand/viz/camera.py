"""Pictures of the fiducial camera: the detection overlay and raw vs filtered pose series."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from inhand.viz.figure import save_figure

__all__ = ["AXIS_LABELS", "plot_detection_overlay", "plot_pose_series", "project_points"]

FloatArray = NDArray[np.float64]

AXIS_LABELS = (
    "x error [mm]", "y error [mm]", "z error [mm]",
    "roll error [deg]", "pitch error [deg]", "yaw error [deg]",
)  # fmt: skip
"""Labels of the six error components [dp in C, mm; dtheta about C's x, y, z, deg]."""


def project_points(K: FloatArray, X_CT: FloatArray, p_T: FloatArray) -> FloatArray:
    """Pixels (n, 2) of points ``p_T`` (n, 3) of frame T, with T at ``X_CT`` in the optical C."""
    p_C = np.asarray(p_T, dtype=float) @ X_CT[:3, :3].T + X_CT[:3, 3]
    uvw = p_C @ np.asarray(K, dtype=float).T
    return np.asarray(uvw[:, :2] / uvw[:, 2:3], dtype=float)


def plot_detection_overlay(
    image: NDArray[np.uint8],
    path: Path,
    *,
    K: FloatArray,
    tag_size_m: float,
    corners_px: FloatArray | None,
    X_CT: FloatArray | None,
    X_CT_true: FloatArray | None = None,
    title: str = "",
    zoom: bool = True,
) -> Path:
    """The camera frame with the detected corners and the estimated tag axes drawn on it.

    Args:
        image: the greyscale frame the detector saw, (H, W) uint8.
        path: PNG to write.
        K: the 3 x 3 camera matrix.
        tag_size_m: black-square edge, m (the drawn axes are half of it long).
        corners_px: detected corners (4, 2), or None when nothing was detected.
        X_CT: estimated tag pose in the optical frame C, or None.
        X_CT_true: true pose, drawn as a dashed outline when given.
        title: figure title.
        zoom: also show a close-up of the tag beside the full frame.
    """
    h = 0.5 * tag_size_m
    square_T = np.array([[-h, -h, 0], [h, -h, 0], [h, h, 0], [-h, h, 0], [-h, -h, 0]])
    axes_T = np.array([[0, 0, 0], [h, 0, 0], [0, h, 0], [0, 0, h]])
    n_panels = 2 if zoom and corners_px is not None else 1
    fig, axs = plt.subplots(1, n_panels, figsize=(6.4 * n_panels, 5.2), squeeze=False)
    for k, ax in enumerate(axs[0]):
        ax.imshow(image, cmap="gray", vmin=0, vmax=255, interpolation="nearest")
        if X_CT_true is not None:
            sq = project_points(K, X_CT_true, square_T)
            ax.plot(sq[:, 0], sq[:, 1], "--", color="tab:cyan", lw=1.2, label="truth")
        if corners_px is not None:
            c = np.vstack([corners_px, corners_px[:1]])
            ax.plot(c[:, 0], c[:, 1], "-", color="tab:orange", lw=1.5, label="detected corners")
            ax.plot(corners_px[:, 0], corners_px[:, 1], "o", color="tab:orange", ms=4)
        if X_CT is not None:
            a = project_points(K, X_CT, axes_T)
            for i, col in zip((1, 2, 3), ("red", "lime", "deepskyblue"), strict=True):
                ax.plot([a[0, 0], a[i, 0]], [a[0, 1], a[i, 1]], color=col, lw=2)
        if k == 1 and corners_px is not None:
            lo = corners_px.min(axis=0)
            hi = corners_px.max(axis=0)
            pad = 0.4 * float(np.max(hi - lo)) + 4.0
            ax.set_xlim(lo[0] - pad, hi[0] + pad)
            ax.set_ylim(hi[1] + pad, lo[1] - pad)
            ax.set_title("close-up (x red, y green, z blue)")
        elif k == 0:
            ax.set_title(title or "fiducial camera frame")
            if corners_px is None:
                ax.text(5, 15, "no detection", color="red")
        if k == 0 and (corners_px is not None or X_CT_true is not None):
            ax.legend(loc="lower right", fontsize=7)
        ax.set_xlabel("u (px)")
        ax.set_ylabel("v (px)")
    return save_figure(fig, path)


def plot_pose_series(
    t_raw: FloatArray,
    err_raw: FloatArray,
    t_filtered: FloatArray,
    err_filtered: FloatArray,
    path: Path,
    *,
    title: str = "",
) -> Path:
    """Six panels of pose error vs time: raw readings against the filtered pose.

    Args:
        t_raw: sample times, s, (n,).
        err_raw: errors (n, 6): position mm, rotation deg (see :data:`AXIS_LABELS`).
        t_filtered: filtered times, s, (m,).
        err_filtered: filtered errors (m, 6), same units.
        path: PNG to write.
        title: figure title.
    """
    fig, axs = plt.subplots(3, 2, figsize=(10, 7), sharex=True)
    for i in range(6):
        ax = axs[i % 3, i // 3]
        ax.plot(t_raw, err_raw[:, i], ".", ms=3, color="tab:gray", label="raw detection - truth")
        if len(t_filtered):
            ax.plot(
                t_filtered, err_filtered[:, i], "-", color="tab:blue", lw=1.5,
                label="filtered (sliding mean) - truth",
            )  # fmt: skip
        ax.axhline(0.0, color="k", lw=0.6, label="no error" if i == 0 else None)
        ax.set_ylabel(AXIS_LABELS[i])
        ax.grid(alpha=0.3)
    axs[0, 0].legend(fontsize=8)
    axs[2, 0].set_xlabel("time [s]")
    axs[2, 1].set_xlabel("time [s]")
    return save_figure(fig, path, title=title or "pose error vs truth, camera optical frame")
