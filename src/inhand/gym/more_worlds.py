"""The worlds of s2, s3 and s5 behind their registered environments, each with its task's reward.

- ``InHand-KukaPairVisuotactile-v0``: s2's two KUKA arms with tactile pads, the default box on
  its pedestal, the marker camera (8 ms steps). Reward: the object's rise during the step, m x
  100 (s2's lift), minus 1 when it falls. Ends when it falls 2 cm below its start or rises
  10 cm.
- ``InHand-LeapRigidity-v0``: s3's LEAP-like hand with the empty plastic cup held out to it,
  servo currents and the camera (20 ms steps). Reward: minus the object's drift from where it
  was when the hand-over let go, m x 10 per step (hold it still), minus 1 when it is crushed or
  dropped. Ends crushed, or dropped (fewer than two fingertips touching it).
- ``InHand-PlanarDualArmHaptic-v0``: s5's planar dual arm with disc hands and wrist F/T sensors
  around the rectangle (5 ms steps). Reward: the object's turn about the table normal during
  the step, rad (s5's rolling), minus 1 when it leaves the hands. Ends when neither hand has
  touched it for 0.1 s after one did.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from inhand.experiments.haptic.config import HapticConfig
from inhand.experiments.haptic.world import build_world as build_haptic_world
from inhand.experiments.haptic.world import truth_object_pose
from inhand.experiments.rigidity.config import RigidityRunConfig
from inhand.experiments.rigidity.world import build_rigidity_world
from inhand.experiments.visuotactile.config import VisuotactileRunConfig
from inhand.experiments.visuotactile.world import build_world as build_visuotactile_world
from inhand.models.registry import get_robot
from inhand.sim.plant import SimPlant
from inhand.sim.truth import Truth

__all__ = [
    "HapticGymWorld",
    "RigidityGymWorld",
    "VisuotactileGymWorld",
    "make_haptic_world",
    "make_rigidity_world",
    "make_visuotactile_world",
]

FloatArray = NDArray[np.float64]

_FALL_M = 0.02  # s2: the object has fallen when 2 cm below where it started
_LIFT_GOAL_M = 0.10  # s2's 10 cm lift
_LOST_CONTACT_S = 0.1  # s5: no hand touching the object for this long


def _limits(robot: str) -> tuple[FloatArray, FloatArray]:
    r = get_robot(robot)
    return np.asarray(r.lower, dtype=float), np.asarray(r.upper, dtype=float)


@dataclass
class VisuotactileGymWorld:
    """The s2 world with its lift reward."""

    plant: SimPlant
    q_lower: FloatArray
    q_upper: FloatArray
    _z0: float | None = field(default=None, repr=False)

    def _rise(self, truth: Truth) -> float:
        z = float(truth.X_PO[2, 3])
        if self._z0 is None:
            self._z0 = z
        return z - self._z0

    def reward(self, before: Truth, after: Truth) -> float:
        fell = self.terminated(after) == "dropped"
        return 100.0 * (self._rise(after) - self._rise(before)) - (1.0 if fell else 0.0)

    def terminated(self, truth: Truth) -> str:
        rise = self._rise(truth)
        if rise < -_FALL_M:
            return "dropped"
        if rise >= _LIFT_GOAL_M:
            return "goal reached"
        return ""


def make_visuotactile_world(seed: int) -> VisuotactileGymWorld:
    """The s2 world for ``seed`` (the default box; the arms open)."""
    config = VisuotactileRunConfig(seed=seed)
    world = build_visuotactile_world(config, np.random.default_rng(seed))
    lower, upper = _limits("kuka-pair")
    return VisuotactileGymWorld(plant=world.plant, q_lower=lower, q_upper=upper)


@dataclass
class RigidityGymWorld:
    """The s3 world with its hold-still reward."""

    plant: SimPlant
    q_lower: FloatArray
    q_upper: FloatArray
    _p0: FloatArray | None = field(default=None, repr=False)

    def _drift(self, truth: Truth) -> float:
        p = truth.X_PO[:3, 3]
        if self._p0 is None:
            self._p0 = p.copy()
        return float(np.linalg.norm(p - self._p0))

    def reward(self, before: Truth, after: Truth) -> float:
        bad = self.terminated(after) in ("crushed", "dropped")
        return -10.0 * self._drift(after) - (1.0 if bad else 0.0)

    def terminated(self, truth: Truth) -> str:
        if truth.object_broken:
            return "crushed"
        if sum(bool(v) for v in truth.finger_in_contact.values()) < 2:
            return "dropped"
        return ""


def make_rigidity_world(seed: int) -> RigidityGymWorld:
    """The s3 world for ``seed``: the empty cup held out to the hand, palm up."""
    config = RigidityRunConfig(task="cup", seed=seed)
    world = build_rigidity_world(config, config.object(), np.random.default_rng(seed))
    lower, upper = _limits(config.robot)
    return RigidityGymWorld(plant=world.hand_world.plant, q_lower=lower, q_upper=upper)


@dataclass
class HapticGymWorld:
    """The s5 world with its rolling reward."""

    plant: SimPlant
    q_lower: FloatArray
    q_upper: FloatArray
    _touched: bool = field(default=False, repr=False)
    _apart_since: float | None = field(default=None, repr=False)

    def reward(self, before: Truth, after: Truth) -> float:
        turn = float(truth_object_pose(after)[2] - truth_object_pose(before)[2])
        turn = (turn + np.pi) % (2.0 * np.pi) - np.pi
        return turn - (1.0 if self.terminated(after) == "left the hands" else 0.0)

    def terminated(self, truth: Truth) -> str:
        """ "left the hands" once neither hand has touched it for 0.1 s after one did."""
        if any(truth.finger_in_contact.values()):
            self._touched, self._apart_since = True, None
        elif self._touched and self._apart_since is None:
            self._apart_since = truth.t
        lost = self._apart_since is not None and truth.t - self._apart_since >= _LOST_CONTACT_S
        return "left the hands" if lost else ""


def make_haptic_world(seed: int) -> HapticGymWorld:
    """The s5 world for ``seed``: the rectangle between the two disc hands (mode dual)."""
    config = HapticConfig(mode="dual", seed=seed)
    world = build_haptic_world(config, np.random.default_rng(np.random.SeedSequence(seed)))
    lower, upper = _limits("planar-dual-arm")
    return HapticGymWorld(plant=world.plant, q_lower=lower, q_upper=upper)
