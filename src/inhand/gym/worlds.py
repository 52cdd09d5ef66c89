"""The worlds behind the registered environments, each with its task's reward.

- ``InHand-AllegroReorient-v0``: the s1 reorientation world (Allegro hand, the trial's object
  held out to it, fingertip force sensors, 10 ms steps). Reward: the object's rotation about the
  task axis during the step, rad (the swing-twist split of s1's metric), minus 1 when it is
  dropped. Ends when fewer than two fingertips touch it after the hand-over let go, or when the
  rotation reaches the goal angle.
- ``InHand-S4Threshold-v0``: the s4 world (the arm with two dome fingers, the wood block or
  paper box, 2.5 ms steps). Reward: the object's rise along y_B during the step, m x 100, minus
  1 when crushed or dropped. Ends crushed, dropped, or 20 mm up.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.world import trial_world
from inhand.experiments.threshold.config import ThresholdRunConfig
from inhand.experiments.threshold.world import S4World
from inhand.sim.plant import SimPlant
from inhand.sim.truth import Truth
from inhand.spatial.rotations import swing_twist

__all__ = ["ReorientGymWorld", "ThresholdGymWorld", "make_reorient_world", "make_threshold_world"]

FloatArray = NDArray[np.float64]


def _touching(truth: Truth) -> int:
    return sum(bool(v) for v in truth.finger_in_contact.values())


@dataclass
class ReorientGymWorld:
    """The s1 trial's world with its rotation reward."""

    plant: SimPlant
    q_lower: FloatArray
    q_upper: FloatArray
    axis_P: FloatArray
    goal_rad: float
    _R0: FloatArray | None = field(default=None, repr=False)

    def _twist(self, truth: Truth) -> float:
        if self._R0 is None:
            self._R0 = truth.X_PO[:3, :3].copy()
        twist, _ = swing_twist(truth.X_PO[:3, :3] @ self._R0.T, self.axis_P)
        return float(twist)

    def reward(self, before: Truth, after: Truth) -> float:
        gained = self._twist(after) - self._twist(before)
        return gained - (1.0 if self.terminated(after) == "dropped" else 0.0)

    def terminated(self, truth: Truth) -> str:
        if _touching(truth) < 2:
            return "dropped"
        if abs(self._twist(truth)) >= abs(self.goal_rad):
            return "goal reached"
        return ""


def make_reorient_world(seed: int) -> ReorientGymWorld:
    """The s1 reorient trial's world for ``seed`` (its defaults: cube, x axis, 35 deg)."""
    config = ReorientExperimentConfig(seed=seed)
    world = trial_world(config)
    axis = np.asarray(config.axis_W, dtype=float)
    return ReorientGymWorld(
        plant=world.plant,
        q_lower=np.asarray(world.hand.lower, dtype=float),
        q_upper=np.asarray(world.hand.upper, dtype=float),
        axis_P=axis / np.linalg.norm(axis),
        goal_rad=float(np.radians(config.angle_deg)),
    )


@dataclass
class ThresholdGymWorld:
    """The s4 world with its lift reward."""

    world: S4World
    lift_goal_m: float = 0.02
    _y0: float | None = field(default=None, repr=False)

    @property
    def plant(self) -> SimPlant:
        return self.world.plant

    @property
    def q_lower(self) -> FloatArray:
        return self.world.kinematics.lower

    @property
    def q_upper(self) -> FloatArray:
        return self.world.kinematics.upper

    def _rise(self, truth: Truth) -> float:
        y = float(truth.X_PO[1, 3])
        if self._y0 is None:
            self._y0 = y
        return y - self._y0

    def reward(self, before: Truth, after: Truth) -> float:
        bad = self.terminated(after) in ("crushed", "dropped")
        return 100.0 * (self._rise(after) - self._rise(before)) - (1.0 if bad else 0.0)

    def terminated(self, truth: Truth) -> str:
        if truth.object_broken:
            return "crushed"
        if _touching(truth) < 2:
            return "dropped"
        if self._rise(truth) >= self.lift_goal_m:
            return "goal reached"
        return ""


def make_threshold_world(seed: int, object_name: str = "paper-box") -> ThresholdGymWorld:
    """The s4 world for ``seed`` with ``object_name`` (wood-block, paper-box or random)."""
    config = ThresholdRunConfig(object_name=object_name, seed=seed)  # type: ignore[arg-type]
    return ThresholdGymWorld(world=config.world())
