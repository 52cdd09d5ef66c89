"""Plots of tactile images and of the probe experiment (matplotlib, headless Agg backend)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from inhand.viz.figure import save_figure

__all__ = ["MARK_NAMES", "plot_probe_errors", "plot_probe_positions", "plot_tactile_heatmaps"]

FloatArray = NDArray[np.float64]

MARK_NAMES = {"true": "+ true contact (probe centre)", "cog": "x computed contact (blob cog)"}
"""The legend's names of the heatmaps' marks, by their label."""


def plot_tactile_heatmaps(
    images_n: Sequence[FloatArray],
    titles: Sequence[str],
    pitch_m: float,
    path: Path,
    *,
    marks_P: Sequence[Sequence[tuple[float, float, str]]] = (),
    zoom_taxels: int | None = 4,
    title: str = "",
) -> Path:
    """Per-taxel force heatmaps (N) side by side, axes in mm in the pad frame P.

    Args:
        images_n: images (rows, cols), N.
        titles: one title per image.
        pitch_m: taxel spacing, m.
        path: PNG to write.
        marks_P: per image, points (x_m, y_m, label) to mark: label "true" is drawn as a white
            "+", any other as a red "x"; each label appears once in the figure's legend (named
            by :data:`MARK_NAMES`).
        zoom_taxels: show this many taxels around the loaded region's centre on each side
            (None: the whole pad).
        title: the figure's title (names the run).
    """
    n = len(images_n)
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.4), squeeze=False, sharey=True)
    vmax = max(float(np.max(img)) for img in images_n) if n else 1.0
    for k, (ax, img, panel) in enumerate(zip(axes[0], images_n, titles, strict=True)):
        rows, cols = np.shape(img)
        ext = np.array([-cols / 2, cols / 2, -rows / 2, rows / 2]) * pitch_m * 1e3
        im = ax.imshow(img, origin="lower", extent=tuple(ext), cmap="viridis", vmin=0, vmax=vmax)
        for x, y, label in marks_P[k] if k < len(marks_P) else ():
            ax.plot(
                x * 1e3,
                y * 1e3,
                "+" if label == "true" else "x",
                ms=9,
                mew=1.5,
                color="w" if label == "true" else "r",
                label=MARK_NAMES.get(label, label),
            )
        if zoom_taxels is not None and float(np.sum(img)) > 0:
            ii, jj = np.nonzero(img > 0.05 * float(np.max(img)))
            cx = (float(np.mean(jj)) - (cols - 1) / 2) * pitch_m * 1e3
            cy = (float(np.mean(ii)) - (rows - 1) / 2) * pitch_m * 1e3
            half = (zoom_taxels + 0.5) * pitch_m * 1e3
            ax.set_xlim(cx - half, cx + half)
            ax.set_ylim(cy - half, cy + half)
        ax.set_title(panel, fontsize=9)
        ax.set_xlabel("x_P [mm]")
        if k == 0:
            ax.set_ylabel("y_P [mm]")
    fig.colorbar(im, ax=axes[0].tolist(), shrink=0.8, label="taxel force [N]")
    handles: dict[str, Any] = {}
    for ax in axes[0]:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    if handles:
        fig.legend(
            handles=list(handles.values()), labels=list(handles), loc="lower center",
            ncol=len(handles), fontsize=8, bbox_to_anchor=(0.45, -0.06), facecolor="0.6",
        )  # fmt: skip
    return save_figure(fig, path, title=title, tight=False)


def plot_probe_positions(
    true_mm: FloatArray,
    computed_mm: Mapping[str, FloatArray],
    taxels_mm: Sequence[float],
    path: Path,
    *,
    title: str = "",
) -> Path:
    """Computed contact position (cog) vs the true one along the probe's path (s2 Fig. 3)."""
    fig, ax = plt.subplots(figsize=(6, 4.8))
    ax.plot(true_mm, true_mm, "k--", lw=1, label="ideal (computed = true)")
    for label, c in computed_mm.items():
        ax.plot(true_mm, c, "o-", ms=3, lw=1, label=f"cog, {label}")
    for i, x in enumerate(taxels_mm):
        ax.axvline(x, color="0.7", lw=0.8, label="taxel centres" if i == 0 else None)
    ax.set_xlabel("true contact position x_P [mm]")
    ax.set_ylabel("computed contact position (cog) x_P [mm]")
    ax.set_title("probe moved between two adjacent taxels", fontsize=9)
    ax.legend(fontsize=8)
    return save_figure(fig, path, title=title)


def plot_probe_errors(
    step_index: FloatArray,
    errors_mm: Mapping[str, FloatArray],
    path: Path,
    *,
    step_mm: float | None = None,
    title: str = "",
) -> Path:
    """Position error (computed cog minus true contact, along x_P) per probe step, mm."""
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for label, e in errors_mm.items():
        ax.plot(step_index, e, "o-", ms=3, lw=1, label=f"cog - true, {label}")
    ax.axhline(0.0, color="k", lw=0.8, label="no error")
    step = f" (each {step_mm:.3g} mm)" if step_mm is not None else ""
    ax.set_xlabel(f"probe step{step}")
    ax.set_ylabel("computed - true contact x_P [mm]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return save_figure(fig, path, title=title)
