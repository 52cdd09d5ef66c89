"""Checks every registered robot description must pass (used by the registry's tests and by
tests that register a robot of their own): the spec compiles, names / order / limits / gains
match the compiled model, each chain's FK matches MuJoCo's site pose, IK round trips."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import pytest

from inhand.models.robot import RobotDescription

FK_TOL = 1e-9  # m and rad: the chain's FK against mj_kinematics
IK_TOL_M = 1e-6  # m: the IK round trip
SAMPLES = 20


def compile_robot(robot: RobotDescription[Any]) -> mujoco.MjModel:
    """The robot alone, compiled; its builder returns a fresh spec each call."""
    first, second = robot.build_spec(), robot.build_spec()
    assert first is not second
    return first.compile()


def check_joints_and_gains(robot: RobotDescription[Any], model: mujoco.MjModel) -> None:
    """Joint and actuator order, limits, servo gains and sensor sites as in the model."""
    assert [model.joint(i).name for i in range(model.njnt)] == list(robot.joint_names)
    assert [model.actuator(i).name for i in range(model.nu)] == list(robot.actuator_names)
    for i, name in enumerate(robot.joint_names):
        j = model.joint(name).id
        assert int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE)
        assert model.actuator_trnid[i, 0] == j
        lo, hi = robot.lower[i], robot.upper[i]
        if model.jnt_limited[j]:
            np.testing.assert_allclose(model.jnt_range[j], [lo, hi], atol=1e-12)
        else:  # a continuous hinge: the description covers one turn
            assert hi - lo >= 2 * np.pi - 1e-9, (name, lo, hi)
        gains = robot.joint_gains(i)
        kp = gains.kp_nm_per_rad
        assert model.actuator_gainprm[i, 0] == kp and model.actuator_biasprm[i, 1] == -kp
        damping = model.dof_damping[model.jnt_dofadr[j]] - model.actuator_biasprm[i, 2]
        assert damping == pytest.approx(gains.damping_nms_per_rad, abs=1e-12)
    for mount in robot.sensors:
        model.site(mount.site)  # raises if missing
    for chain in robot.chains:
        model.site(chain.tip_site)
    model.body(robot.base_body)


def check_postures(robot: RobotDescription[Any], model: mujoco.MjModel) -> None:
    """The open posture (and a layout's pregrasp posture) inside the limits; a keyframe
    ``open`` in the model, if any, is the open posture."""
    lo, hi = np.array(robot.lower), np.array(robot.upper)
    poses = [robot.open_pose] + ([robot.grasp.pregrasp_pose] if robot.grasp else [])
    for pose in poses:
        q = np.array(pose)
        assert np.all(lo <= q) and np.all(q <= hi), q
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "open")
    if key >= 0:
        np.testing.assert_array_equal(model.key_qpos[key], robot.open_pose)


def _pose(pos: np.ndarray, mat: np.ndarray) -> np.ndarray:
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = mat.reshape(3, 3), pos
    return X


def _random_q(robot: RobotDescription[Any], rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(np.array(robot.lower), np.array(robot.upper))


def check_fk_matches_mujoco(
    robot: RobotDescription[Any], model: mujoco.MjModel, rng: np.random.Generator
) -> float:
    """Every chain's X_BT against mj_kinematics at random joints; returns the largest error."""
    data = mujoco.MjData(model)
    adr = [model.jnt_qposadr[model.joint(n).id] for n in robot.joint_names]
    base = model.body(robot.base_body).id
    worst = 0.0
    for _ in range(SAMPLES):
        q = _random_q(robot, rng)
        data.qpos[adr] = q
        mujoco.mj_kinematics(model, data)
        X_WB_inv = np.linalg.inv(_pose(data.xpos[base], data.xmat[base]))
        for chain in robot.chains:
            s = model.site(chain.tip_site).id
            X_BT_mj = X_WB_inv @ _pose(data.site_xpos[s], data.site_xmat[s])
            X_BT = chain.fk(q[list(chain.joint_indices)])
            worst = max(worst, float(np.max(np.abs(X_BT - X_BT_mj))))
    assert worst < FK_TOL, worst
    return worst


def check_ik_round_trip(robot: RobotDescription[Any], rng: np.random.Generator) -> float:
    """FK of random joints -> IK from a perturbed start -> FK again; returns the largest miss."""
    worst = 0.0
    for chain in robot.chains:
        lo, hi = chain.lower, chain.upper
        for _ in range(SAMPLES):
            q = rng.uniform(lo, hi)
            p = chain.fk(q)[:3, 3]
            q0 = np.clip(q + rng.normal(0.0, 0.1, q.shape), lo, hi)
            r = chain.ik(p, q0)
            assert r.reachable, (chain.name, q, r)
            assert np.all(lo <= r.q) and np.all(r.q <= hi)
            miss = float(np.linalg.norm(chain.fk(r.q)[:3, 3] - p))
            assert abs(miss - r.position_error_m) < 1e-9
            worst = max(worst, miss)
    assert worst < IK_TOL_M, worst
    return worst


def check_kinematics_factory(robot: RobotDescription[Any]) -> None:
    """A hand's controller-facing model has the description's joints and chains."""
    kin = robot.kinematics()
    assert kin is not None
    joint_names = getattr(kin, "joint_names", None)
    if joint_names is not None:
        assert tuple(joint_names) == robot.joint_names
        assert [c.name for c in kin.chains] == [c.name for c in robot.chains]


def check_robot(robot: RobotDescription[Any], seed: int) -> None:
    """All of the above, seeded."""
    model = compile_robot(robot)
    check_joints_and_gains(robot, model)
    check_postures(robot, model)
    check_fk_matches_mujoco(robot, model, np.random.default_rng(seed))
    check_ik_round_trip(robot, np.random.default_rng(seed + 1))
    check_kinematics_factory(robot)
