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


class _RecordingIk:
    def __init__(self) -> None:
        self.targets: list[list[np.ndarray]] = []

    def velocities(self, q, targets, dt):  # type: ignore[no-untyped-def]
        self.targets.append([np.array(t) for t in targets])
        return np.zeros_like(q)


def _touching(t: float, force_n: float, *, marker_at: np.ndarray) -> Observation:
    """Both pads pressed (a 4 x 4 blob of ``force_n`` at each face centre), the marker seen."""
    from inhand.sensors.readings import PoseMeasurement, TactileImage
    from inhand.spatial.rotations import matrix_to_quat

    img = np.zeros((16, 16))
    img[6:10, 6:10] = force_n / 16
    q = np.array(kp.OPEN_POSE)
    readings = {p: TactileImage(t=t, force_n=img, pitch_m=0.005) for p in kp.PAD_NAMES}
    readings["marker"] = PoseMeasurement(
        t=t, p_AB=marker_at[:3, 3], quat_AB=matrix_to_quat(marker_at[:3, :3])
    )
    return Observation(t=t, joints=JointState(t=t, q=q), q_command=q, readings=readings)


def _held(force_n: float, ik: _RecordingIk) -> tuple[VisuotactileController, np.ndarray]:
    ctl = VisuotactileController(
        VisuotactileConfig(),
        kp.arm_chains(),
        ik,
        X_BC=np.eye(4),
        pad_sensors=kp.PAD_NAMES,
        camera_sensor="marker",
        lower=np.array(kp.DESCRIPTION.lower),
        upper=np.array(kp.DESCRIPTION.upper),
    )
    X_O = make(np.eye(3), [0.0, 0.0, kp.OPEN_HEIGHT_M + 0.03])
    ctl.reset(_touching(0.0, force_n, marker_at=X_O), VisionGraspTask())
    for k in range(3):  # marker sample, grasp closure, the first held ticks
        ctl.step(_touching(0.008 * k, force_n, marker_at=X_O))
    return ctl, X_O


def test_a_weak_grip_pushes_each_pad_towards_the_contact_centroid() -> None:
    ik = _RecordingIk()
    ctl, _ = _held(1.0, ik)  # 1 N against a plan that ramps from 1 N to 10 N
    tips = ctl._tips(ctl._q_cmd)
    for _ in range(60):
        ctl.step(
            _touching(0.5, 1.0, marker_at=make(np.eye(3), [0.0, 0.0, kp.OPEN_HEIGHT_M + 0.03]))
        )
    last = ik.targets[-1]
    dx = [float(last[i][0, 3] - tips[i][0, 3]) for i in range(2)]
    assert dx[0] > 0 > dx[1]  # pad 1 (at -x) moves +x, pad 2 (at +x) moves -x: squeeze
    assert abs(dx[0] + dx[1]) < 1e-9  # equal and opposite (two pads, zero resultant)


def test_a_goal_above_moves_both_pad_targets_up_and_a_lost_pad_ends_the_task() -> None:
    ik = _RecordingIk()
    ctl, X_O = _held(10.0, ik)
    goal = X_O.copy()
    goal[2, 3] += 0.05
    ctl.reset(_touching(0.1, 10.0, marker_at=X_O), MoveObjectTask(X_BO_goal=goal))
    z0 = [t[2, 3] for t in ctl._tips(ctl._q_cmd)]
    for k in range(20):
        ctl.step(_touching(0.1 + 0.008 * k, 10.0, marker_at=X_O))
    dz = [t[2, 3] - z for t, z in zip(ik.targets[-1], z0, strict=True)]
    assert dz[0] > 0 and dz[1] > 0 and abs(dz[0] - dz[1]) < 1e-9  # the grasp frame rises
    status = None
    for k in range(30):  # no contact on either pad
        _, status = ctl.step(_touching(0.3 + 0.008 * k, 0.0, marker_at=X_O))
    assert status is not None and status.code.value == "lost_contact"
