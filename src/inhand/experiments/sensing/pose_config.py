"""The ``pose-filter`` experiment's configuration, its scene's names and s2 Table I.

Scene (our choice; s2 gives no distances): a 10 cm box (0.2 kg) resting on a table with a 6 cm
AprilTag 36h11 on its top face, seen by a VGA camera (640 x 480, 45 deg vertical field of view,
fy = 579 px) 0.8 m away, tilted 30 deg off the face normal (s2: "the camera observes the object
from the top"; its Fig. 1 notes the orientation error grows as the view approaches the marker
normal).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from inhand.errors import ConfigError
from inhand.models.fiducials import PinholeCamera
from inhand.sensors.fiducial_camera import FiducialCameraConfig

__all__ = [
    "AXES",
    "BOX_HALF_M",
    "BOX_MASS_KG",
    "CAMERA",
    "OBJECT_BODY",
    "OBJECT_GEOM",
    "PAPER_FILTERED_STD",
    "PAPER_RAW_STD",
    "TAG_SITE",
    "PoseFilterConfig",
]

AXES = ("x_cm", "y_cm", "z_cm", "roll_deg", "pitch_deg", "yaw_deg")
"""The per-axis figures, in the camera's optical frame C (roll / pitch / yaw about C's x, y, z)."""
PAPER_RAW_STD = dict(zip(AXES, (0.052, 0.008, 0.052, 0.017, 0.013, 0.004), strict=True))
"""s2 Table I, raw static std (cm, deg)."""
PAPER_FILTERED_STD = dict(zip(AXES, (0.012, 0.002, 0.012, 0.004, 0.003, 0.001), strict=True))
"""s2 Table I, filtered (10 samples) static std (cm, deg)."""

CAMERA = "overhead"
TAG_SITE = "tag"
OBJECT_BODY = "object"
OBJECT_GEOM = "object_box"
BOX_HALF_M = 0.05
"""Half edge of the tagged box, m."""
BOX_MASS_KG = 0.2
"""Mass of the tagged box, kg."""


@dataclass(frozen=True, kw_only=True)
class PoseFilterConfig:
    """The pose-filter experiment.

    Attributes:
        frames: camera frames to collect after the settle time.
        window: filter window, samples (s2: 10 in Sec. II, 20 in Sec. IV).
        seed: seed of the pixel noise and the fast sensor's noise.
        distance_m: camera to tag centre, m.
        view_tilt_deg: angle between the viewing direction and the tag normal, deg.
        tag_size_m: black-square edge of the tag, m.
        tag_id: tag36h11 id.
        width: image width, px.
        height: image height, px.
        fovy_deg: vertical field of view, deg.
        pixel_noise_std: pixel noise, 8-bit grey levels.
        settle_s: physics time before frames count, s (the box settles on the table; longer
            than the camera latency, so every counted reading is a delivered sample).
        timestep: physics step, s.
    """

    frames: int = 300
    window: int = 10
    seed: int = 0
    distance_m: float = 0.8
    view_tilt_deg: float = 30.0
    tag_size_m: float = 0.06
    tag_id: int = 3
    width: int = 640
    height: int = 480
    fovy_deg: float = 45.0
    pixel_noise_std: float = 2.0
    settle_s: float = 0.2
    timestep: float = 0.002

    def __post_init__(self) -> None:
        self._check_counts()
        if not (math.isfinite(self.distance_m) and 0.1 <= self.distance_m <= 5.0):
            raise ConfigError(f"distance_m must be in [0.1, 5] m, got {self.distance_m}")
        if not (0.0 <= self.view_tilt_deg <= 70.0):
            raise ConfigError(f"view_tilt_deg must be in [0, 70] deg, got {self.view_tilt_deg}")
        if not (0.005 <= self.tag_size_m <= 0.08):  # printed 1.25x: fits the 10 cm face
            raise ConfigError(f"tag_size_m must be in [0.005, 0.08] m, got {self.tag_size_m}")
        if not (0.0 < self.timestep <= 0.01):
            raise ConfigError(f"timestep must be in (0, 0.01] s, got {self.timestep}")
        if not (math.isfinite(self.settle_s) and 0.1 <= self.settle_s <= 10.0):
            raise ConfigError(
                f"settle_s must be in [0.1, 10] s (> the latency), got {self.settle_s}"
            )
        PinholeCamera(name=CAMERA, fovy_deg=self.fovy_deg, width=self.width, height=self.height)
        FiducialCameraConfig(
            name="camera",
            camera=CAMERA,
            tag_id=self.tag_id,
            tag_size_m=self.tag_size_m,
            pixel_noise_std=self.pixel_noise_std,
        )

    def _check_counts(self) -> None:
        if isinstance(self.window, bool) or not isinstance(self.window, int) or self.window < 1:
            raise ConfigError(f"--window must be an integer >= 1, got {self.window!r}")
        if isinstance(self.frames, bool) or not isinstance(self.frames, int):
            raise ConfigError(f"--frames must be an integer, got {self.frames!r}")
        if self.frames < self.window + 2:
            raise ConfigError(
                f"--frames {self.frames} must be >= window + 2 = {self.window + 2} "
                "(a filtered spread needs several full windows)"
            )
        if self.frames > 100_000:
            raise ConfigError(f"--frames {self.frames} is above the limit of 100000")
