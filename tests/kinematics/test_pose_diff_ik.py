"""Per-tick pose IK with mink on the kuka-pair's own kinematic model (14 DOF, 2 tip sites)."""

from __future__ import annotations

import math

import numpy as np
import pose_ik_checks
import pytest

from inhand.errors import ConfigError, ModelError
from inhand.kinematics.pose_diff_ik import PoseDiffIk, PoseDiffIkConfig
from inhand.models.arms.kuka_pair import OPEN_POSE, OPEN_SEPARATION_M, TIP_SITES, build_kuka_pair
from inhand.spatial.rotations import axis_angle_to_matrix, rotation_angle

MODEL = build_kuka_pair().compile()
Q_OPEN = np.array(OPEN_POSE)
LOWER, UPPER = MODEL.jnt_range[:, 0], MODEL.jnt_range[:, 1]
DT = 0.008  # the s2 control period (125 Hz), s


def _ik(**config: float) -> PoseDiffIk:
    return PoseDiffIk(MODEL, TIP_SITES, nominal_q=Q_OPEN, config=PoseDiffIkConfig(**config))


def _run(ik: PoseDiffIk, q: np.ndarray, targets: list[np.ndarray], steps: int) -> tuple:
    speeds, q_min, q_max = [], q.copy(), q.copy()
    for _ in range(steps):
        qdot = ik.velocities(q, targets, DT)
        q = q + qdot * DT
        speeds.append(np.max(np.abs(qdot)))
        q_min, q_max = np.minimum(q_min, q), np.maximum(q_max, q)
    return q, max(speeds), q_min, q_max


def test_shifted_and_turned_targets_are_reached() -> None:
    ik = _ik()
    R_turn = axis_angle_to_matrix([1.0, -2.0, 0.5], math.radians(10.0))
    targets = []
    for X in ik.tip_poses(Q_OPEN):
        X_target = X.copy()
        X_target[:3, :3] = X[:3, :3] @ R_turn
        X_target[:3, 3] += 0.02
        targets.append(X_target)
    q, top_speed, _, _ = _run(ik, Q_OPEN.copy(), targets, 200)
    for X, X_target in zip(ik.tip_poses(q), targets, strict=True):
        assert np.linalg.norm(X[:3, 3] - X_target[:3, 3]) < 5e-4
        assert math.degrees(rotation_angle(X[:3, :3].T @ X_target[:3, :3])) < 0.1
    assert top_speed <= 1.0 and ik.failures == 0


def test_targets_out_of_reach_keep_the_joints_in_the_box() -> None:
    ik = _ik(max_joint_speed_rad_s=0.5)
    targets = [X.copy() for X in ik.tip_poses(Q_OPEN)]
    targets[0][:3, 3] += (-2.0, 0.0, 2.0)  # 2.8 m away: the arm stretches toward it
    targets[1][:3, 3] += (0.0, 3.0, 0.0)
    q, top_speed, q_min, q_max = _run(ik, Q_OPEN.copy(), targets, 600)
    assert top_speed <= 0.5 and ik.failures == 0
    assert np.all(q_min >= LOWER + 0.05 - 1e-6) and np.all(q_max <= UPPER - 0.05 + 1e-6)
    assert np.linalg.norm(q - Q_OPEN) > 1.0  # it did move


def test_a_joint_inside_the_margin_band_is_sent_back_at_the_speed_cap() -> None:
    ik = _ik()
    q = Q_OPEN.copy()
    q[1] = UPPER[1] - 0.01  # 0.04 rad into the 0.05 rad band
    qdot = ik.velocities(q, ik.tip_poses(q), DT)
    assert qdot[1] == pytest.approx(-1.0, abs=1e-6)  # not a failure: zeros and ik.failures == 0


def test_targets_at_the_current_poses_give_zero_velocity() -> None:
    pose_ik_checks.check_still_at_the_current_poses(_ik(), check_rotation=False)


def test_tip_poses_match_the_open_layout() -> None:
    X1, X2 = _ik().tip_poses(Q_OPEN)
    assert np.linalg.norm(X1[:3, 3] - X2[:3, 3]) == pytest.approx(OPEN_SEPARATION_M, abs=1e-4)
    assert X1[:3, 2] @ X2[:3, 2] == pytest.approx(-1.0, abs=1e-6)  # pad faces face each other


@pytest.mark.parametrize(
    ("q", "targets", "dt", "match"),
    [
        (np.zeros(13), [np.eye(4)] * 2, DT, "q must be 14"),
        (np.full(14, math.nan), [np.eye(4)] * 2, DT, "q must be 14"),
        (Q_OPEN, [np.eye(4)], DT, "one finite 4 x 4 target pose per site"),
        (Q_OPEN, [np.eye(4), np.eye(3)], DT, "one finite 4 x 4 target pose per site"),
        (Q_OPEN, [np.eye(4), np.diag([1.0, 1.0, math.inf, 1.0])], DT, "arm2_tactile_site"),
        (Q_OPEN, [np.diag([2.0, 1.0, 1.0, 1.0]), np.eye(4)], DT, "rigid transform"),
        (Q_OPEN, [np.eye(4), np.diag([1.0, 1.0, -1.0, 1.0])], DT, "arm2.*rigid transform"),
        (Q_OPEN, [np.eye(4)] * 2, 0.0, "dt must be"),
        (Q_OPEN, [np.eye(4)] * 2, math.nan, "dt must be"),
    ],
)
def test_malformed_call_names_the_value(
    q: np.ndarray, targets: list[np.ndarray], dt: float, match: str
) -> None:
    with pytest.raises(ConfigError, match=match):
        _ik().velocities(q, targets, dt)


def test_bad_construction_names_the_value() -> None:
    with pytest.raises(ModelError, match=r"arm3_tactile_site.*arm1_tactile_site"):
        PoseDiffIk(MODEL, ["arm3_tactile_site"], nominal_q=Q_OPEN, config=PoseDiffIkConfig())
    with pytest.raises(ConfigError, match="nominal_q"):
        PoseDiffIk(MODEL, TIP_SITES, nominal_q=Q_OPEN + 4.0, config=PoseDiffIkConfig())
    with pytest.raises(ConfigError, match="sites"):
        PoseDiffIk(MODEL, "arm1_tactile_site", nominal_q=Q_OPEN, config=PoseDiffIkConfig())
    bads = ({"limit_gain": 1.5}, {"posture_gain": 2.0}, {"orientation_cost": -1.0}, {"solver": "x"})
    for bad in bads:
        with pytest.raises(ConfigError, match=next(iter(bad))):
            PoseDiffIkConfig(**bad)  # type: ignore[arg-type]
