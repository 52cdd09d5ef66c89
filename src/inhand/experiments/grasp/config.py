"""Configuration of the ``grasp`` experiment: any registered hand, any catalog object."""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field

import numpy as np

from inhand.control.grasp_acquisition import GraspConfig
from inhand.errors import ConfigError
from inhand.experiments.hand_world import HandWorldConfig
from inhand.models.scene import PhysicsOptions

__all__ = ["GraspExperimentConfig"]


@dataclass(frozen=True, kw_only=True)
class GraspExperimentConfig:
    """Everything one grasp trial needs.

    Attributes:
        robot: a registered hand (:data:`~inhand.models.registry.ROBOTS`).
        object_name: catalog name, or "random" for a seeded random object.
        seed: seed of every random draw (object, sensor noise).
        center_B: grasp centre in the hand's base frame, m, where the object is held out;
            None: the hand's layout's (``GraspLayout.center_B``).
        opening_m: how far from the centre the fingertips wait, m; None: the layout's.
        grasp_time_limit_s: time allowed to reach a settled grasp, s.
        hold_s: time the hand holds the object alone after the hand-over lets go, s.
        physics: MuJoCo options.
        grasp: the grasp controller's parameters (force target, approach speed, settling).
        force_noise_std_n: fingertip force sensor noise, N.
        force_rate_hz: fingertip force sensor output rate, Hz (at most the physics rate).
    """

    robot: str = "allegro"
    object_name: str = "cube_50"
    seed: int = 0
    center_B: tuple[float, float, float] | None = None
    opening_m: float | None = None
    grasp_time_limit_s: float = 4.0
    hold_s: float = 2.0
    physics: PhysicsOptions = field(default_factory=PhysicsOptions)
    grasp: GraspConfig = field(default_factory=GraspConfig)
    force_noise_std_n: float = 0.02
    force_rate_hz: float = 250.0

    def __post_init__(self) -> None:
        if not isinstance(self.robot, str) or not self.robot:
            raise ConfigError(f"robot must be a registered robot's name, got {self.robot!r}")
        if not isinstance(self.object_name, str) or not self.object_name:
            raise ConfigError(f"object_name must be a catalog name, got {self.object_name!r}")
        s = self.seed
        if isinstance(s, bool) or not isinstance(s, numbers.Integral) or s < 0:
            raise ConfigError(f"seed must be an integer >= 0, got {s!r}")
        for name in ("grasp_time_limit_s", "hold_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ConfigError(f"{name} must be finite and > 0 s, got {value}")
        self.world()  # validates the centre, opening and sensor settings

    def world(self) -> HandWorldConfig:
        """The hand world's part of this config."""
        return HandWorldConfig(
            center_B=self.center_B,
            opening_m=self.opening_m,
            physics=self.physics,
            force_noise_std_n=self.force_noise_std_n,
            force_rate_hz=self.force_rate_hz,
        )
