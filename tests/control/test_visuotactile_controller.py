"""The s2 controller's pieces: Eq. 2 on SE(3), the bounded object step, task checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inhand.control.interface import Observation
from inhand.control.visuotactile import VisuotactileController, pose_error
from inhand.control.visuotactile_config import MoveObjectTask, VisionGraspTask, VisuotactileConfig
from inhand.errors import ConfigError
from inhand.models.arms import kuka_pair as kp
from inhand.sensors.readings import JointState
from inhand.spatial.rotations import axis_angle_to_matrix
from inhand.spatial.transforms import make


class _NoIk:
    def velocities(self, q, targets, dt):  # type: ignore[no-untyped-def]
        return np.zeros_like(q)


def _controller(**overrides: float) -> VisuotactileController:
    return VisuotactileController(
        VisuotactileConfig(**overrides),
        kp.arm_chains(),
        _NoIk(),
        X_BC=np.eye(4),
        pad_sensors=kp.PAD_NAMES,
        camera_sensor="marker",
        lower=np.array(kp.DESCRIPTION.lower),
        upper=np.array(kp.DESCRIPTION.upper),
    )


def _observation() -> Observation:
    q = np.array(kp.OPEN_POSE)
    return Observation(t=0.0, joints=JointState(t=0.0, q=q), q_command=q)


def test_pose_error_is_the_spatial_rotation_vector_and_position_difference() -> None:
    X = make(axis_angle_to_matrix([0, 0, 1], 0.2), [0.1, 0.0, 0.3])
    goal = make(axis_angle_to_matrix([1, 0, 0], 0.3) @ X[:3, :3], [0.1, 0.05, 0.3])
    e_p, e_R = pose_error(X, goal)
    np.testing.assert_allclose(e_p, [0.0, 0.05, 0.0], atol=1e-12)
    np.testing.assert_allclose(e_R, [0.3, 0.0, 0.0], atol=1e-9)


def test_the_object_step_ramps_at_the_acceleration_bound_then_cruises_at_the_speed_bound() -> None:
    ctl = _controller()
    cfg = ctl.config
    e = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])  # 10 cm away: the P term asks for 0.2 m/s
    steps = [ctl._object_step(e)[0] / cfg.dt for _ in range(200)]
    assert steps[0] == pytest.approx(cfg.max_accel_m_s2 * cfg.dt)
    ramp_ticks = cfg.max_speed_m_s / (cfg.max_accel_m_s2 * cfg.dt)
    assert steps[int(ramp_ticks) - 2] < cfg.max_speed_m_s
    assert max(steps) == pytest.approx(cfg.max_speed_m_s)
    e_rot = np.array([0.0, 0.0, 0.0, 0.0, 0.0, math.radians(30)])
    ctl2 = _controller()
    w = ctl2._object_step(e_rot)[5] / cfg.dt
    assert w == pytest.approx(cfg.max_angular_accel_rad_s2 * cfg.dt)


def test_moving_needs_a_grasp_and_tasks_are_checked() -> None:
    ctl = _controller()
    with pytest.raises(ConfigError, match="held object"):
        ctl.reset(_observation(), MoveObjectTask(X_BO_goal=np.eye(4)))
    ctl.reset(_observation(), VisionGraspTask())
    with pytest.raises(ConfigError, match="rigid transform"):
        MoveObjectTask(X_BO_goal=np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(ConfigError, match="f_contact_n"):
        VisuotactileConfig(f_contact_n=12.0)


def test_without_a_marker_the_command_holds() -> None:
    ctl = _controller()
    obs = _observation()
    ctl.reset(obs, VisionGraspTask())
    command, status = ctl.step(obs)
    np.testing.assert_allclose(command.q_target, obs.q_command)
    assert status.reason == "no marker yet"
