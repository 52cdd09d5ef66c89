"""Tasks the hand controllers accept."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Task
from inhand.errors import ConfigError
from inhand.spatial.rotations import normalize_axis

__all__ = ["GraspTask", "ReorientTask"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class ReorientTask(Task):
    """Rotate the grasped object by ``angle_rad`` about the line (axis_W through point_W).

    Attributes:
        axis_W: rotation axis u in the palm frame {W}; normalised here.
        angle_rad: total rotation gamma, rad, 0 < |gamma| <= pi.
        point_W: a point c on the axis in {W}, m; None: the centroid of the estimated contact
            points at the start (s1 Sec. II: c is user defined).
    """

    axis_W: FloatArray
    angle_rad: float
    point_W: FloatArray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "axis_W", normalize_axis(self.axis_W, name="rotation axis"))
        if not np.isfinite(self.angle_rad) or self.angle_rad == 0 or abs(self.angle_rad) > np.pi:
            raise ConfigError(
                f"rotation angle must be finite, non-zero and at most 180 deg in magnitude, "
                f"got {np.degrees(self.angle_rad)} deg"
            )
        if self.point_W is not None:
            c = np.asarray(self.point_W, dtype=float)
            if c.shape != (3,) or not np.all(np.isfinite(c)):
                raise ConfigError(f"rotation point must be a finite 3-vector, got {self.point_W!r}")
            object.__setattr__(self, "point_W", c)


@dataclass(frozen=True, kw_only=True)
class GraspTask(Task):
    """Close the hand on whatever is held out near ``center_W`` and hold it with ``f_desired_n``.

    Attributes:
        center_W: where the hand expects the object, in {W}, m (the hand's grasp frame, not
            object knowledge: a person hands the object over roughly there).
        approach_W: per finger, the direction it closes along in {W} (normalised here); a
            finger not named closes towards ``center_W``.
    """

    center_W: FloatArray
    approach_W: Mapping[str, FloatArray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        c = np.asarray(self.center_W, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ConfigError(f"grasp centre must be a finite 3-vector, got {self.center_W!r}")
        object.__setattr__(self, "center_W", c)
        object.__setattr__(
            self,
            "approach_W",
            {k: normalize_axis(v, name=f"approach of {k}") for k, v in self.approach_W.items()},
        )
