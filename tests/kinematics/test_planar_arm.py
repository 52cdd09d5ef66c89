"""Planar 2R arm (s5 Eq. 8): FK and Jacobian vs MuJoCo and finite differences, IK round trips."""

import math

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.kinematics.planar_arm import (
    PlanarArm,
    planar_arm_ik,
    planar_arm_jacobian,
    planar_arm_pose,
)
from inhand.models.arms import planar_dual_arm as pda


@pytest.fixture(scope="module")
def robot():
    cfg = pda.DualArmConfig()
    model = pda.build_planar_dual_arm(cfg).compile()
    return cfg, model, pda.arm_kinematics(cfg)


def test_fk_matches_mujoco_hand_site_position_and_heading(robot):
    _cfg, model, arms = robot
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    adr = [model.jnt_qposadr[model.joint(n).id] for n in pda.JOINT_NAMES]
    for _ in range(20):
        q = rng.uniform(-math.pi, math.pi, 4)
        data.qpos[adr] = q
        mujoco.mj_kinematics(model, data)
        for i, arm in enumerate(arms):
            pose = planar_arm_pose(arm, q[2 * i : 2 * i + 2])
            site = model.site(pda.FT_SITES[i]).id
            p = data.site_xpos[site]
            R = data.site_xmat[site].reshape(3, 3)
            np.testing.assert_allclose(pose[:2], p[:2], atol=1e-12)
            assert p[2] == pytest.approx(pda.PLANE_Z_M)
            heading = math.atan2(R[1, 0], R[0, 0])
            assert math.remainder(pose[2] - heading, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


def test_jacobian_matches_central_differences():
    arm = PlanarArm(l1_m=0.3, l2_m=0.25, base_W=(0.1, -0.2))
    rng = np.random.default_rng(0)
    h = 1e-6
    for _ in range(20):
        q = rng.uniform(-3, 3, 2)
        J = planar_arm_jacobian(arm, q)
        num = np.column_stack(
            [
                (planar_arm_pose(arm, q + h * e) - planar_arm_pose(arm, q - h * e)) / (2 * h)
                for e in np.eye(2)
            ]
        )
        np.testing.assert_allclose(J, num, atol=1e-7)


@pytest.mark.parametrize("sign", [1, -1])
def test_ik_round_trip_on_both_branches(sign):
    arm = PlanarArm(base_W=(-0.25, 0.0), elbow_sign=sign)
    rng = np.random.default_rng(1)
    for _ in range(50):
        r = rng.uniform(0.05, 0.58)
        phi = rng.uniform(-math.pi, math.pi)
        p = np.asarray(arm.base_W) + r * np.array([math.cos(phi), math.sin(phi)])
        ik = planar_arm_ik(arm, p)
        assert ik.reachable
        assert np.sign(ik.q[1]) == sign
        np.testing.assert_allclose(planar_arm_pose(arm, ik.q)[:2], p, atol=1e-12)


def test_unreachable_point_is_flagged_with_its_miss():
    arm = PlanarArm()
    ik = planar_arm_ik(arm, (0.7, 0.0))
    assert not ik.reachable
    assert ik.position_error_m == pytest.approx(0.1, abs=1e-9)
    inner = planar_arm_ik(PlanarArm(l1_m=0.3, l2_m=0.1), (0.05, 0.0))
    assert not inner.reachable and inner.position_error_m == pytest.approx(0.15, abs=1e-6)


def test_joint_limits_make_a_point_unreachable():
    arm = PlanarArm(lower=(-0.1, -0.1), upper=(0.1, 0.1))
    assert not planar_arm_ik(arm, (0.0, 0.5)).reachable


@pytest.mark.parametrize(
    "kwargs",
    [
        {"l1_m": 0.0},
        {"l2_m": float("nan")},
        {"base_W": (0.0,)},
        {"elbow_sign": 0},
        {"lower": (0.0, 0.0), "upper": (0.0, 1.0)},
    ],
)
def test_bad_arm_is_refused(kwargs):
    with pytest.raises(ConfigError):
        PlanarArm(**kwargs)


def test_bad_q_and_target_are_refused():
    arm = PlanarArm()
    with pytest.raises(ConfigError, match="q must be"):
        planar_arm_pose(arm, [0.0, float("nan")])
    with pytest.raises(ConfigError, match="p_WH"):
        planar_arm_ik(arm, [0.1, 0.2, 0.3])
