"""The sensors of a haptic trial: the wrist F/T noise assignment and the motion capture."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, get_args

from inhand.checks import check_fields
from inhand.errors import ConfigError

__all__ = ["NOISE_MODES", "MocapConfig", "NoiseMode", "SensorsConfig", "noise_assignment"]

NoiseMode = Literal["paper", "paper-hand1", "paper-hand2", "x10"]
NOISE_MODES: tuple[str, ...] = get_args(NoiseMode)


def noise_assignment(noise: str) -> tuple[tuple[int, float], tuple[int, float]]:
    """Per arm, (which paper sensor's covariance, Eq. A7 = 1 / A8 = 2; noise std scale).

    paper: hand 1 (A7) on arm 1 and hand 2 (A8) on arm 2; paper-hand1 / paper-hand2: that
    sensor on both arms; x10: as paper with every std times 10.
    """
    table: dict[str, tuple[tuple[int, float], tuple[int, float]]] = {
        "paper": ((1, 1.0), (2, 1.0)),
        "paper-hand1": ((1, 1.0), (1, 1.0)),
        "paper-hand2": ((2, 1.0), (2, 1.0)),
        "x10": ((1, 10.0), (2, 10.0)),
    }
    if noise not in table:
        raise ConfigError(f"noise {noise!r} unknown; use one of {', '.join(NOISE_MODES)}")
    return table[noise]


@dataclass(frozen=True, kw_only=True)
class MocapConfig:
    """The start pose source: s5 Sec. 5's motion capture (PTI Phoenix Visualeyez, LEDs on the
    object), simulated as :class:`~inhand.sensors.fiducial_camera.NoisyPoseSensor` looking down
    on the plane at a marker frame on the object's top face.

    s5 calls the system "highly accurate" and gives no figure. PTI's own accuracy page states
    its 3D volume accuracy as the root sum of the per-axis 1D accuracies, with the example
    0.32 mm (x), 0.32 mm (y), 0.48 mm (z, depth) = 0.66 mm, matching the Visualeyez's published
    nominal 0.65 +- 0.05 mm RMS (0.6-2.2 m from the tracker): those are the defaults here.

    Attributes:
        position_std_m: std of the marker frame's position across the tracker's view (the
            plane's x and y), m: one marker's 1D accuracy, not divided by the number of
            markers (a motion-capture accuracy is mostly calibration error, shared by nearby
            markers).
        depth_std_m: std along the tracker's view axis (normal to the plane), m.
        yaw_std_deg: std of the heading about the plane's normal, deg. Default: two markers
            140 mm apart on the 160 mm side, each 0.32 mm off independently (the shared part
            moves the body without turning it): sqrt(2) 0.32 mm / 140 mm = 3.2 mrad. Also used
            for the two tilts (which the planar tracker does not use).
        rate_hz: sample rate, Hz (the tracker samples each LED in turn at up to 3300 points/s).
        latency_s: delivery latency, s (PTI: < 0.6 ms; one physics step here).
        height_m: distance of the tracker above the plane, m (PTI states its resolution at
            1.2 m, inside its 0.6-2.2 m accuracy volume).
        fovy_deg: field of view used for the visibility test, deg.
        marker_size_m: edge of the marker plate drawn on the object's top face, m (visual and
            visibility test only).
    """

    position_std_m: float = 0.32e-3
    depth_std_m: float = 0.48e-3
    yaw_std_deg: float = math.degrees(math.sqrt(2.0) * 0.32e-3 / 0.14)
    rate_hz: float = 100.0
    latency_s: float = 0.001
    height_m: float = 1.2
    fovy_deg: float = 60.0
    marker_size_m: float = 0.05

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=("rate_hz", "height_m", "marker_size_m", "fovy_deg"),
            non_negative=("position_std_m", "depth_std_m", "yaw_std_deg", "latency_s"),
        )
        if not self.fovy_deg < 180:
            raise ConfigError(f"MocapConfig.fovy_deg must be in (0, 180), got {self.fovy_deg!r}")


@dataclass(frozen=True, kw_only=True)
class SensorsConfig:
    """What the robot senses with: the wrist F/T sensors' noise and the start pose's source.

    Attributes:
        noise: wrench noise per arm: see :func:`noise_assignment` (the paper's Eqs. A7, A8).
        compensate_inertia: the F/T sensors remove the hands' own inertia (FACTS s5: else ~0.1
            mm / 0.3 deg of error).
        mocap: the start pose measurement's source (s5 Sec. 5: motion capture at t0).
    """

    noise: NoiseMode = "paper"
    compensate_inertia: bool = True
    mocap: MocapConfig = field(default_factory=MocapConfig)

    def __post_init__(self) -> None:
        noise_assignment(self.noise)
        if not isinstance(self.compensate_inertia, bool):
            raise ConfigError(
                f"SensorsConfig.compensate_inertia must be a bool, got {self.compensate_inertia!r}"
            )
        if not isinstance(self.mocap, MocapConfig):
            raise ConfigError(f"SensorsConfig.mocap must be a MocapConfig, got {self.mocap!r}")
