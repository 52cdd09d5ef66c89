"""The s4 arm and fingers: Eq. 4 equals Table 1's DH product, Eqs. 5-13 invert it, Eq. 15 is the
tip's derivative, Eq. 14 follows a velocity, and the MuJoCo model agrees with all of them."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.kinematics.s4_arm import S4ArmGeometry, arm_ik, arm_pose, dh_craig
from inhand.kinematics.s4_finger import rmrc_joint_rates
from inhand.models.arms import s4_arm_robot as s4
from inhand.models.registry import get_robot
from inhand.models.sensor_domes import dome_names

GEO = S4ArmGeometry()


def _dh_product(q: np.ndarray) -> np.ndarray:
    """Eq. 3 from Table 1 row by row (Craig's convention)."""
    t1, t2, t3 = q
    return (
        dh_craig(t1 - math.pi / 2, 0.0, 0.0, math.pi / 2)
        @ dh_craig(t2, 0.0, 0.0, -math.pi / 2)
        @ dh_craig(t3, 0.0, GEO.l1_m, 0.0)
        @ dh_craig(0.0, 0.0, GEO.l2_m, 0.0)
    )


def test_eq4_is_table1s_dh_product() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = rng.uniform(-2.5, 2.5, 3)
        np.testing.assert_allclose(arm_pose(GEO, q), _dh_product(q), atol=1e-12)


def test_closed_form_ik_inverts_eq4_on_both_elbow_branches() -> None:
    rng = np.random.default_rng(1)
    for sign in (-1, 1):
        geo = S4ArmGeometry(elbow_sign=sign)
        for _ in range(100):
            q = np.array(
                [rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), sign * rng.uniform(0.1, 2.8)]
            )
            p = arm_pose(geo, q)[:3, 3]
            sol = arm_ik(geo, p)
            assert sol.reachable
            assert sol.position_error_m < 1e-12
            assert math.copysign(1.0, sol.q[2]) == sign


def test_ik_out_of_reach_says_so_and_stretches_toward_the_target() -> None:
    sol = arm_ik(GEO, (0.0, 0.0, -1.0))
    assert not sol.reachable
    assert sol.position_error_m == pytest.approx(1.0 - GEO.l1_m - GEO.l2_m, abs=1e-9)
    with pytest.raises(ConfigError, match="out of"):
        s4.s4_kinematics().hand_ik((0.0, 0.0, -1.0))


def _mujoco_tip_B(model: mujoco.MjModel, data: mujoco.MjData, finger: str) -> tuple:
    b = model.body(s4.BASE_BODY).id
    R_WB, p_WB = data.xmat[b].reshape(3, 3), data.xpos[b]
    s = model.site(dome_names(s4.DOME_PREFIXES[finger]).site).id
    return R_WB.T @ (data.site_xpos[s] - p_WB), R_WB.T @ data.site_xmat[s].reshape(3, 3)


def test_the_model_the_kinematics_and_eq15_agree() -> None:
    model = s4.build_s4_robot().compile()
    data = mujoco.MjData(model)
    kin = s4.s4_kinematics()
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = rng.uniform(kin.lower, kin.upper)
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        for f in s4.FINGERS:
            p_B, R_BS = _mujoco_tip_B(model, data, f)
            np.testing.assert_allclose(kin.tip_B(f, q), p_B, atol=1e-12)
            np.testing.assert_allclose(kin.R_BS(f, q), R_BS, atol=1e-12)
            J = kin.finger_jacobian_B(f, q)
            sl = kin.finger_slice(f)
            for i in range(3):
                dq = np.zeros(9)
                dq[sl.start + i] = 1e-6
                numeric = (kin.tip_B(f, q + dq) - kin.tip_B(f, q - dq)) / 2e-6
                np.testing.assert_allclose(J[:, i], numeric, atol=1e-8)


def test_registered_chains_match_the_model() -> None:
    robot = get_robot("s4-arm")
    model = robot.build_spec().compile()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    q = rng.uniform(robot.lower, robot.upper)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    for f in s4.FINGERS:
        chain = robot.chain(f)
        X = chain.fk(q[list(chain.joint_indices)])
        np.testing.assert_allclose(X[:3, 3], _mujoco_tip_B(model, data, f)[0], atol=1e-12)
    arm = robot.chain("arm")
    target = arm.fk(q[:3])[:3, 3]
    assert arm.ik(target, q[:3]).position_error_m < 1e-12


def test_rmrc_follows_a_straight_line() -> None:
    """Eq. 14 integrated at 1 ms moves the tip 10 mm along x to 0.5 % (the 1 mm damping slows it
    by (lambda / sigma)^2) with under 20 um of sideways drift."""
    kin = s4.s4_kinematics()
    q = np.array(s4.OPEN_POSE, dtype=float)
    q[kin.finger_slice("f1")] = (0.0, 0.2, 1.2)
    p0 = kin.tip_B("f1", q)
    v = np.array([0.01, 0.0, 0.0])
    for _ in range(1000):
        J = kin.finger_jacobian_B("f1", q)
        q[kin.finger_slice("f1")] += rmrc_joint_rates(J, v) * 1e-3
    d = kin.tip_B("f1", q) - p0
    assert d[0] == pytest.approx(0.01, rel=5e-3)
    assert float(np.linalg.norm(d[1:])) < 20e-6
