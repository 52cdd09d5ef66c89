"""Pictures of an optical tactile dome: element forces and per-element maps (matplotlib, Agg).

Top view: azimuthal equidistant projection of the hemisphere seen from above its pole (the
radius is the polar angle theta in deg, the angle is the azimuth phi, x_S to the right), each
element a disc coloured by its value, shear as arrows (the element-frame shear drawn along the
x_S / y_S components of its tangent axes).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from numpy.typing import ArrayLike, NDArray

from inhand.sensors.dome_layout import DomeLayout
from inhand.viz.figure import save_figure

__all__ = ["plot_dome_forces", "plot_element_map", "top_view_xy"]

FloatArray = NDArray[np.float64]


def top_view_xy(layout: DomeLayout) -> FloatArray:
    """Element positions in the top view, (n, 2): theta_deg (cos phi, sin phi)."""
    r = np.degrees(layout.polar_rad)
    return np.stack([r * np.cos(layout.azimuth_rad), r * np.sin(layout.azimuth_rad)], axis=1)


def _top_axes(ax: Axes) -> None:
    for ring in (22.5, 45.0, 67.5, 90.0):
        t = np.linspace(0, 2 * np.pi, 200)
        ax.plot(ring * np.cos(t), ring * np.sin(t), color="0.85", lw=0.6, zorder=0)
    ax.set_aspect("equal")
    ax.set_xlim(-100, 100)
    ax.set_ylim(-100, 100)
    ax.set_xlabel("theta cos(phi) [deg]  (x_S)")
    ax.set_ylabel("theta sin(phi) [deg]  (y_S)")


def _top_map(ax: Axes, layout: DomeLayout, values: FloatArray, label: str, cmap: str) -> None:
    xy = top_view_xy(layout)
    _top_axes(ax)
    sc = ax.scatter(xy[:, 0], xy[:, 1], c=values, s=260, cmap=cmap, edgecolors="k", linewidths=0.5)
    for k, (x, y) in enumerate(xy):
        ax.text(x, y - 9.5, str(k), ha="center", va="top", fontsize=6, color="0.35")
    plt.colorbar(sc, ax=ax, shrink=0.8, label=label)


def plot_dome_forces(
    layout: DomeLayout,
    element_force_S: ArrayLike,
    path: Path,
    *,
    title: str = "",
    reference_force_S: ArrayLike | None = None,
) -> Path:
    """The dome with its element force vectors: top view (normal force colour, shear arrows)
    and a 3D quiver of the force each element feels, in S.

    Args:
        layout: the dome's elements.
        element_force_S: (n, 3) force on each element, N, in S.
        path: PNG to write.
        title: figure title.
        reference_force_S: optional known total force, N, in S, drawn at the contact (3D view).
    """
    f_S = np.asarray(element_force_S, dtype=float)
    f_K = layout.to_element_frames(f_S)
    fn = np.maximum(-f_K[:, 2], 0.0)
    fig = plt.figure(figsize=(11, 5.6))
    ax = fig.add_subplot(1, 2, 1)
    _top_map(ax, layout, fn, "element normal force [N]", "viridis")
    xy = top_view_xy(layout)
    shear_xy = (layout.R_SK[:, :2, 0] * f_K[:, :1]) + (layout.R_SK[:, :2, 1] * f_K[:, 1:2])
    big = np.linalg.norm(shear_xy, axis=1) > 1e-3
    if np.any(big):
        ax.quiver(
            xy[big, 0], xy[big, 1], shear_xy[big, 0], shear_xy[big, 1],
            color="crimson", angles="xy", scale_units="xy",
            scale=max(float(np.abs(shear_xy).max()), 1e-9) / 25.0, width=0.006,
            label="shear force on the element (direction; length scaled)",
        )  # fmt: skip
        ax.legend(loc="lower right", fontsize=7)
    ax.set_title("top view: colour = normal force, numbers = element index", fontsize=9)
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    u, v = np.mgrid[0 : 2 * np.pi : 24j, 0 : np.pi / 2 : 8j]
    r_mm = layout.radius_m * 1e3
    ax3.plot_wireframe(
        r_mm * np.cos(u) * np.sin(v), r_mm * np.sin(u) * np.sin(v), r_mm * np.cos(v),
        color="0.85", lw=0.4,
    )  # fmt: skip
    p = layout.p_S * 1e3
    ax3.scatter(p[:, 0], p[:, 1], p[:, 2], c=fn, cmap="viridis", s=18)
    scale = 0.5 * r_mm / max(float(np.linalg.norm(f_S, axis=1).max()), 1e-9)
    on = np.linalg.norm(f_S, axis=1) > 1e-3
    ax3.quiver(
        p[on, 0], p[on, 1], p[on, 2], f_S[on, 0] * scale, f_S[on, 1] * scale, f_S[on, 2] * scale,
        color="crimson", label="element force",
    )  # fmt: skip
    if reference_force_S is not None and np.any(on):
        F = np.asarray(reference_force_S, dtype=float)
        c = (fn[:, None] * p).sum(axis=0) / max(fn.sum(), 1e-12)
        s2 = (
            scale
            * max(float(np.linalg.norm(f_S, axis=1).max()), 1e-9)
            / max(float(np.linalg.norm(F)), 1e-9)
        )
        ax3.quiver(*c, *(F * s2), color="k", ls="--", label="known force (scaled)")
    ax3.set_xlabel("x_S [mm]")
    ax3.set_ylabel("y_S [mm]")
    ax3.set_zlabel("z_S [mm]")
    ax3.set_box_aspect((1, 1, 0.5))
    ax3.legend(loc="upper left", fontsize=7)
    ax3.set_title("element force vectors in the sensor frame S", fontsize=9)
    return save_figure(fig, path, title=title)


def plot_element_map(
    layout: DomeLayout,
    values: ArrayLike,
    path: Path,
    *,
    label: str,
    title: str = "",
    cmap: str = "magma",
) -> Path:
    """A heatmap of one value per element on the dome's top view (NaN: not measured, grey)."""
    vals = np.asarray(values, dtype=float)
    fig, ax = plt.subplots(figsize=(6, 5))
    missing = ~np.isfinite(vals)
    if np.any(missing):
        xy = top_view_xy(layout)[missing]
        ax.scatter(xy[:, 0], xy[:, 1], s=260, color="0.9", edgecolors="0.6", linewidths=0.5)
    shown = np.where(missing, np.nan, vals)
    _top_map(ax, layout, shown, label, cmap)
    ax.set_title(title or label)
    return save_figure(fig, path)
