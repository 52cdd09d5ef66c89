"""Configuration of the ``grasp`` experiment: any registered hand, any catalog object."""

from __future__ import annotations

from dataclasses import dataclass, field

from inhand.checks import check_fields
from inhand.control.grasp_acquisition import GraspConfig
from inhand.errors import ConfigError
from inhand.experiments.hand_world import HandWorldConfig
from inhand.experiments.skeleton import check_seed

__all__ = ["GraspExperimentConfig"]


@dataclass(frozen=True, kw_only=True)
class GraspExperimentConfig:
    """Everything one grasp trial needs.

    Attributes:
        robot: a registered hand (:data:`~inhand.models.registry.ROBOTS`).
        object_name: catalog name, or "random" for a seeded random object.
        seed: seed of every random draw (object, sensor noise).
        grasp_time_limit_s: time allowed to reach a settled grasp, s.
        hold_s: time the hand holds the object alone after the hand-over lets go, s.
        world: the hand world: grasp centre in the hand's base frame (``center_B``, where the
            object is held out; None: the hand's layout's), opening, physics, fingertip force
            sensing.
        grasp: the grasp controller's parameters (force target, approach speed, settling).
    """

    robot: str = "allegro"
    object_name: str = "cube_50"
    seed: int = 0
    grasp_time_limit_s: float = 4.0
    hold_s: float = 2.0
    world: HandWorldConfig = field(default_factory=HandWorldConfig)
    grasp: GraspConfig = field(default_factory=GraspConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.robot, str) or not self.robot:
            raise ConfigError(f"robot must be a registered robot's name, got {self.robot!r}")
        if not isinstance(self.object_name, str) or not self.object_name:
            raise ConfigError(f"object_name must be a catalog name, got {self.object_name!r}")
        check_seed(self.seed)
        check_fields(self, positive=("grasp_time_limit_s", "hold_s"))
