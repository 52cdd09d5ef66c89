"""The s4 threshold controller: the arm, finger and tactile sensor controllers of Fig. 7 in one
process, on the Plant protocol.

Each servo tick (``servo_dt``, 2.5 ms) the hand/finger control module integrates the joint
rates into the joint targets, as servo drivers ramp a velocity command; every sample (``dt``,
25 ms) the sensor controller folds in the dome frames
(:class:`~inhand.control.threshold_nodes.TactileSensorController`) and the finger controller's
sequence (:class:`~inhand.control.threshold_grasp.FingerSequencer`) sets new rates. A
:class:`~inhand.control.threshold_config.TouchTask` closes the fingers (search, hardness press,
grip) and reports HOLDING once the grip has held still for ``settle_s``; a
:class:`~inhand.control.threshold_config.ManipulateTask` has the arm controller carry the hand
along a path (Eqs. 5-13) while the fingers keep the grip against slip, then the fingers twist
and hold; DONE at the end.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Command, ControlStatus, Observation, Status, Task
from inhand.control.threshold_config import (
    GripParameters,
    ManipulateTask,
    ThresholdConfig,
    TouchTask,
)
from inhand.control.threshold_grasp import FingerSequencer, HardnessEstimate
from inhand.control.threshold_nodes import ArmController, TactileSensorController
from inhand.errors import ConfigError
from inhand.kinematics.s4_robot import S4Kinematics
from inhand.sensors.dome_layout import DomeLayout
from inhand.sensors.readings import OpticalDomeReading

__all__ = ["HardnessEstimate", "ThresholdController"]

FloatArray = NDArray[np.float64]


class ThresholdController:
    """s4's controllers composed (module docstring).

    Args:
        config: Table 2's settings and ours.
        kinematics: the robot's model.
        dome_sensors: per finger, the key of its dome reading in the observation.
        layout: the domes' element layout.
    """

    def __init__(
        self,
        config: ThresholdConfig,
        kinematics: S4Kinematics,
        *,
        dome_sensors: dict[str, str] | None = None,
        layout: DomeLayout | None = None,
    ) -> None:
        self.config = config
        self.kin = kinematics
        self.fingers = kinematics.fingers
        self.dome_sensors = dome_sensors or {f: f"{f}_dome" for f in self.fingers}
        self.sensor = TactileSensorController(self.fingers, layout or DomeLayout(), config)
        self.sequencer = FingerSequencer(config, kinematics, self.sensor)
        self.arm = ArmController(kinematics, config.hand_speed_m_s)
        self._q = np.zeros(9)
        self._qdot = np.zeros(9)
        self._next_sample = 0.0
        self._status: tuple[Status, str] = (Status.OK, "")
        self._telemetry: dict[str, float | FloatArray] = {}
        self._task: Task | None = None

    @property
    def hardness(self) -> HardnessEstimate | None:
        """What the first touch found (None before it ended)."""
        return self.sequencer.hardness

    @property
    def grip(self) -> GripParameters | None:
        """The grip chosen from the hardness (None before the first touch ended)."""
        return self.sequencer.grip

    @property
    def task(self) -> Task | None:
        """The task being served."""
        return self._task

    # -- Controller protocol ---------------------------------------------------------------
    def reset(self, observation: Observation, task: Task) -> None:
        """Start ``task`` (a TouchTask or a ManipulateTask) from the current joint targets."""
        if isinstance(task, TouchTask):
            self.sequencer.start_touch(observation.t, task.approach_B)
        elif isinstance(task, ManipulateTask):
            if self.sequencer.grip is None:
                raise ConfigError("ManipulateTask needs a grasp first: run a TouchTask to HOLDING")
            self.arm.start(np.asarray(observation.q_command, dtype=float), task.hand_path_B)
            self.sequencer.start_manipulate(observation.t, task.twist_rad, task.hold_s)
        else:
            raise ConfigError(
                f"ThresholdController takes TouchTask or ManipulateTask, got {task!r}"
            )
        self._task = task
        self._q = np.array(observation.q_command, dtype=float, copy=True)
        self._qdot = np.zeros(9)
        self._next_sample = observation.t
        self._status = (Status.OK, "")

    def step(self, observation: Observation) -> tuple[Command, ControlStatus]:
        """One servo tick (module docstring)."""
        t = observation.t
        if t >= self._next_sample - 1e-9:
            self._next_sample += self.config.dt
            self._sample(observation)
        sdt = self.config.servo_dt
        self._q = np.clip(self._q + self._qdot * sdt, self.kin.lower, self.kin.upper)
        if self.sequencer.phase == "move":
            self._q[:3] = self.arm.step(sdt)
        code, reason = self._status
        return Command(q_target=self._q.copy()), ControlStatus(
            code=code, reason=reason, telemetry=self._telemetry
        )

    def _sample(self, observation: Observation) -> None:
        """The 25 ms sample: sensor controller, then the finger controller's sequence."""
        for f in self.fingers:
            reading = observation.readings.get(self.dome_sensors[f])
            if isinstance(reading, OpticalDomeReading):
                self.sensor.ingest(f, reading)
        q_meas = np.asarray(observation.joints.q, dtype=float)
        rates, code, reason = self.sequencer.sample(
            observation.t, q_meas, self._q, arm_done=self.arm.done
        )
        self._qdot[3:] = rates
        self._status = (code, reason)
        self._telemetry = self.sequencer.telemetry(q_meas, self._q)
