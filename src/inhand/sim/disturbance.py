"""Scripted disturbances of the simulated world: a shove on the object.

A shove is a force on the object's centre of mass along a direction fixed in the object
(e.g. along the sides a hand rolls on, to make it slip), on for a time window. It belongs to
the world, not to any estimator or controller: :class:`ShovedPlant` is a :class:`SimPlant` that
sets the shoves' force before every physics step, from the object's pose at that step.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError
from inhand.sim.plant import JointSensor, SimPlant, SimPlantConfig, SimSensor

__all__ = ["ObjectShove", "ShovedPlant"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class ObjectShove:
    """A force on the object's centre of mass along a direction fixed in the object.

    Attributes:
        start_s: simulation time the shove starts, s, >= 0.
        duration_s: how long it lasts, s, > 0 (on for start_s <= t < start_s + duration_s).
        force_n: its magnitude, N, >= 0.
        direction_O: its direction in the object's frame, (3,), nonzero (normalised here);
            default +y of the object.
    """

    start_s: float
    duration_s: float
    force_n: float
    direction_O: tuple[float, float, float] = (0.0, 1.0, 0.0)

    def __post_init__(self) -> None:
        check_fields(self, positive=("duration_s",), non_negative=("start_s", "force_n"))
        d = np.asarray(self.direction_O, dtype=float)
        n = float(np.linalg.norm(d)) if d.shape == (3,) and np.all(np.isfinite(d)) else 0.0
        if not n > 0.0:
            raise ConfigError(f"direction_O must be a finite nonzero 3-vector, got {d!r}")
        object.__setattr__(self, "direction_O", tuple(float(v) / n for v in d))

    def active(self, t: float) -> bool:
        """Whether the shove is on at time t, s."""
        return self.start_s <= t < self.start_s + self.duration_s

    def force_W(self, t: float, R_WO: FloatArray) -> FloatArray:
        """The force in world axes at time t with the object at orientation R_WO (3x3), N."""
        if not self.active(t):
            return np.zeros(3)
        return self.force_n * (np.asarray(R_WO) @ np.asarray(self.direction_O))


class ShovedPlant(SimPlant):
    """A :class:`SimPlant` whose object is shoved by ``shoves`` (a scenario, not a sensor).

    Before every physics step the sum of the active shoves' forces is set as the object's
    external wrench (``xfrc_applied``), each along its direction turned by the object's current
    orientation; with no shove active it is zero.

    Args:
        model, config, joint_sensor, sensors, rng: as :class:`SimPlant`.
        shoves: the shoves.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        *,
        config: SimPlantConfig,
        joint_sensor: JointSensor,
        sensors: Sequence[SimSensor],
        rng: np.random.Generator,
        shoves: Sequence[ObjectShove] = (),
    ) -> None:
        super().__init__(model, config=config, joint_sensor=joint_sensor, sensors=sensors, rng=rng)
        self.shoves = tuple(shoves)
        self._shoved_body = int(
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, config.object_body)
        )

    def step(self, n_steps: int = 1) -> None:
        """Advance physics one step at a time, each with the shoves' force at its start."""
        if not self.shoves:
            super().step(n_steps)
            return
        d = self.data
        for _ in range(n_steps):
            R_WO = d.xmat[self._shoved_body].reshape(3, 3)
            f = sum((s.force_W(float(d.time), R_WO) for s in self.shoves), np.zeros(3))
            self.apply_object_wrench(np.concatenate([f, np.zeros(3)]))
            super().step(1)
