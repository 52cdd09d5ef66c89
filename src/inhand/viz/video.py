"""Offscreen video of a simulated trial (MuJoCo renderer + imageio)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import imageio.v2 as imageio
import mujoco

__all__ = ["VideoWriter"]


class VideoWriter:
    """Renders frames of a model/data pair at a fixed rate and writes an MP4.

    Rendering reads the simulator (it is a viewer, like a camera in the lab); it is used by
    experiments, never by controllers.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        path: Path,
        *,
        fps: int = 30,
        width: int = 480,
        height: int = 360,
        lookat: tuple[float, float, float] = (0.0, 0.0, 0.35),
        distance: float = 0.45,
        azimuth: float = 135.0,
        elevation: float = -25.0,
    ) -> None:
        self.path = path
        self.fps = fps
        self._renderer = mujoco.Renderer(model, height=height, width=width)
        self._camera = mujoco.MjvCamera()
        self._camera.lookat[:] = lookat
        self._camera.distance = distance
        self._camera.azimuth = azimuth
        self._camera.elevation = elevation
        self._frames: list[Any] = []
        self._next_t = 0.0

    def maybe_capture(self, data: mujoco.MjData) -> None:
        """Capture a frame if one is due at the data's time."""
        if data.time + 1e-9 < self._next_t:
            return
        self._renderer.update_scene(data, camera=self._camera)
        self._frames.append(self._renderer.render().copy())
        # keep to the frame schedule (captures land on control ticks, which need not divide the
        # frame period: restarting the period from the tick played the video up to 1.2x fast)
        period = 1.0 / self.fps
        self._next_t = max(self._next_t + period, data.time)

    def close(self) -> Path | None:
        """Write the MP4 (None when no frame was captured)."""
        self._renderer.close()
        if not self._frames:
            return None
        imageio.mimwrite(self.path, self._frames, fps=self.fps, macro_block_size=8)
        return self.path
