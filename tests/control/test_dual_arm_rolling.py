"""The dual-arm rolling controller on synthetic observations: squeeze offset, script, statuses."""

import math

import numpy as np
import pytest

from inhand.control.dual_arm_rolling import (
    DualArmRolling,
    DualArmRollingConfig,
    DualArmRollingTask,
    PairKeyframe,
    pair_targets,
)
from inhand.control.interface import Observation, Status
from inhand.errors import ConfigError
from inhand.kinematics.planar_arm import (
    PlanarArm,
    planar_arm_ik,
    planar_arm_jacobian,
    planar_arm_pose,
)
from inhand.sensors.readings import JointState

ARMS = (PlanarArm(base_W=(-0.25, 0.0), elbow_sign=-1), PlanarArm(base_W=(0.25, 0.0), elbow_sign=1))
KP = 60.0


def _obs(t, q):
    return Observation(
        t=t, joints=JointState(t=t, q=np.asarray(q, float)), q_command=np.asarray(q, float)
    )


def _q_at(p1, p2):
    return np.concatenate([planar_arm_ik(ARMS[0], p1).q, planar_arm_ik(ARMS[1], p2).q])


def _task(*frames):
    return DualArmRollingTask(keyframes=tuple(frames))


def test_squeeze_is_the_joint_offset_kp_inverse_jt_f_at_the_measured_separation():
    # the hands rest on an object 0.18 m apart; the script's separation is smaller (a lower bound)
    p1, p2 = np.array([-0.09, 0.35]), np.array([0.09, 0.35])
    q = _q_at(p1, p2)
    task = _task(
        PairKeyframe(t_s=0.0, center_W=(0.0, 0.35), angle_rad=0.0, separation_m=0.15, squeeze_n=3.0)
    )
    ctl = DualArmRolling(DualArmRollingConfig(kp_nm_per_rad=KP), ARMS)
    ctl.reset(_obs(0.0, q), task)
    cmd, status = ctl.step(_obs(0.0, q))
    assert status.code is Status.DONE  # a one-keyframe script is done at once
    assert status.telemetry["separation_measured_m"] == pytest.approx(0.18)
    for i, (arm, f) in enumerate(
        ((ARMS[0], np.array([3.0, 0.0])), (ARMS[1], np.array([-3.0, 0.0])))
    ):
        qi = q[2 * i : 2 * i + 2]
        tau = KP * (cmd.q_target[2 * i : 2 * i + 2] - qi)
        J = planar_arm_jacobian(arm, qi)[:2]
        np.testing.assert_allclose(tau, J.T @ f, atol=1e-9)  # static hand force = f


def test_opening_follows_the_script_separation_without_force():
    p1, p2 = np.array([-0.09, 0.35]), np.array([0.09, 0.35])
    q = _q_at(p1, p2)
    task = _task(PairKeyframe(t_s=0.0, center_W=(0.0, 0.35), angle_rad=0.0, separation_m=0.24))
    ctl = DualArmRolling(DualArmRollingConfig(kp_nm_per_rad=KP), ARMS)
    ctl.reset(_obs(0.0, q), task)
    cmd, _ = ctl.step(_obs(0.0, q))
    h1 = planar_arm_pose(ARMS[0], cmd.q_target[:2])[:2]
    h2 = planar_arm_pose(ARMS[1], cmd.q_target[2:])[:2]
    np.testing.assert_allclose(h1, [-0.12, 0.35], atol=1e-12)
    np.testing.assert_allclose(h2, [0.12, 0.35], atol=1e-12)


def test_min_jerk_script_hits_keyframes_and_pivot_hand_stays_put():
    a = PairKeyframe(t_s=0.0, center_W=(0.0, 0.35), angle_rad=0.0, separation_m=0.18)
    h1 = np.array([-0.09, 0.35])
    phi = math.radians(20)
    c = h1 + 0.09 * np.array([math.cos(phi), math.sin(phi)])
    b = PairKeyframe(t_s=1.0, center_W=(c[0], c[1]), angle_rad=phi, separation_m=0.18, pivot=1)
    task = _task(a, b)
    for t in np.linspace(0.0, 1.0, 11):
        pair = task.at(t)
        p1, _, _ = pair_targets(pair, pair.separation_m)
        np.testing.assert_allclose(p1, h1, atol=1e-12)
    assert task.at(0.5).angle_rad == pytest.approx(phi / 2)  # min-jerk is symmetric
    assert task.at(0.1).angle_rad < 0.1 * phi  # and slow at the start
    np.testing.assert_allclose(task.at(2.0).center_W, b.center_W)


def test_unreachable_target_holds_the_last_command():
    q = _q_at(np.array([-0.09, 0.35]), np.array([0.09, 0.35]))
    task = _task(
        PairKeyframe(t_s=0.0, center_W=(0.0, 0.35), angle_rad=0.0, separation_m=0.18),
        PairKeyframe(t_s=1.0, center_W=(0.0, 1.5), angle_rad=0.0, separation_m=0.18),
    )
    ctl = DualArmRolling(DualArmRollingConfig(kp_nm_per_rad=KP), ARMS)
    ctl.reset(_obs(0.0, q), task)
    cmd, status = ctl.step(_obs(1.0, q))
    assert status.code is Status.UNREACHABLE and "out of reach" in status.reason
    np.testing.assert_allclose(cmd.q_target, q)


def test_bad_tasks_and_configs_are_refused():
    kf = PairKeyframe(t_s=0.0, center_W=(0.0, 0.35), angle_rad=0.0, separation_m=0.18)
    with pytest.raises(ConfigError, match="increase"):
        _task(kf, kf)
    with pytest.raises(ConfigError, match="t_s = 0"):
        _task(PairKeyframe(t_s=1.0, center_W=(0.0, 0.35), angle_rad=0.0, separation_m=0.18))
    with pytest.raises(ConfigError, match="squeeze"):
        PairKeyframe(t_s=0.0, center_W=(0.0, 0.35), angle_rad=0.0, separation_m=0.18, squeeze_n=-1)
    with pytest.raises(ConfigError, match="kp"):
        DualArmRollingConfig(kp_nm_per_rad=0.0)
    with pytest.raises(ConfigError, match="two arms"):
        DualArmRolling(DualArmRollingConfig(kp_nm_per_rad=KP), ARMS[:1])


def test_the_script_never_overshoots_a_keyframe_between_keyframes() -> None:
    # a squeeze ramping to zero stays >= 0 at every time (the min-jerk weight within [0, 1])
    from inhand.control.dual_arm_rolling import DualArmRollingTask, PairKeyframe

    a = PairKeyframe(t_s=0.0, center_W=(0.0, 0.3), angle_rad=0.0, separation_m=0.1, squeeze_n=3.0)
    b = PairKeyframe(t_s=0.5, center_W=(0.0, 0.3), angle_rad=0.0, separation_m=0.1, squeeze_n=0.0)
    task = DualArmRollingTask(keyframes=(a, b))
    times = [*np.linspace(0.0, 0.5, 501), *(0.5 - k * 1e-12 for k in range(1, 2000))]
    for t in times:
        f = task.at(float(t)).squeeze_n
        assert 0.0 <= f <= 3.0, (t, f)
