"""Every controller answers a step before reset with a safe hold and FAULT, never an exception."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from inhand.control.circular_reorientation import CircularReorientation, ReorientConfig
from inhand.control.dual_arm_rolling import DualArmRolling, DualArmRollingConfig
from inhand.control.grasp_acquisition import GraspAcquisition, GraspConfig
from inhand.control.interface import Controller, Observation, Status
from inhand.kinematics.planar_arm import PlanarArm
from inhand.models.hands.allegro import PREGRASP_POSE, allegro_kinematics
from inhand.sensors.readings import JointState

HAND = allegro_kinematics()
ARMS = (PlanarArm(base_W=(-0.25, 0.0), elbow_sign=-1), PlanarArm(base_W=(0.25, 0.0), elbow_sign=1))

CONTROLLERS: dict[str, tuple[Callable[[], Controller], int]] = {
    "grasp": (lambda: GraspAcquisition(GraspConfig(), HAND), HAND.n_joints),
    "reorient": (lambda: CircularReorientation(ReorientConfig(), HAND), HAND.n_joints),
    "dual_arm": (lambda: DualArmRolling(DualArmRollingConfig(kp_nm_per_rad=60.0), ARMS), 4),
}


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_step_before_reset_holds_the_last_command_with_fault(name: str) -> None:
    make, n = CONTROLLERS[name]
    ctrl = make()
    q_command = (np.array(PREGRASP_POSE) if n == HAND.n_joints else np.full(n, 0.3)) + 0.01
    q_measured = q_command - 0.02  # the servos lag: the hold is the command, not the encoders
    obs = Observation(
        t=1.5, joints=JointState(t=1.5, q=q_measured), q_command=q_command.copy(), readings={}
    )
    for _ in range(2):  # and again: the fault does not leave the controller half-started
        cmd, status = ctrl.step(obs)
        assert status.code is Status.FAULT
        assert status.reason == "step before reset"
        np.testing.assert_array_equal(cmd.q_target, q_command)
        assert cmd.q_target is not obs.q_command  # a copy: the caller may not alias it
