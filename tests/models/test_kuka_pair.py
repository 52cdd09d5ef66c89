"""The kuka-pair robot (s2's two iiwa 14 arms with tactile pads): the open posture faces the pads
at the documented gap, the model carries the Menagerie masses / limits / torque limits, the
pads are 16 x 16 tactile arrays, and a 0.2 m grasp is reachable with the elbows bent. (The
generic registry checks, FK against MuJoCo and the IK round trip, run in test_robot_registry.)"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from inhand.models.arms import iiwa14
from inhand.models.arms import kuka_pair as kp
from inhand.models.registry import get_robot
from inhand.models.sensor_mounts import tactile_element_names

# MuJoCo Menagerie kuka_iiwa_14/iiwa14.xml, link1..link7 (the numbers the model claims to use)
MENAGERIE_MASSES_KG = (5.76, 6.35, 3.5, 3.5, 3.5, 1.8, 1.2)
MENAGERIE_LIMITS_RAD = (2.96706, 2.0944, 2.96706, 2.0944, 2.96706, 2.0944, 3.05433)
RATED_TORQUES_NM = (320.0, 320.0, 176.0, 176.0, 110.0, 40.0, 40.0)


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return kp.build_kuka_pair().compile()


def _open(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    data.qpos[:] = kp.OPEN_POSE
    mujoco.mj_forward(model, data)
    return data


def test_kuka_pair_is_registered_with_14_joints() -> None:
    robot = get_robot("kuka-pair")
    assert robot is kp.DESCRIPTION and robot.dof == 14
    assert [c.name for c in robot.chains] == ["arm1", "arm2"]
    assert [c.joint_indices for c in robot.chains] == [tuple(range(7)), tuple(range(7, 14))]


def test_open_posture_faces_the_pads_at_the_documented_gap(model) -> None:
    data = _open(model)
    s1, s2 = (data.site(s) for s in kp.TIP_SITES)
    n1, n2 = s1.xmat.reshape(3, 3)[:, 2], s2.xmat.reshape(3, 3)[:, 2]
    assert float(n1 @ n2) < -0.99
    gap = s2.xpos - s1.xpos
    assert float(n1 @ gap) > 0 and float(n2 @ -gap) > 0  # each face points at the other pad
    assert abs(float(np.linalg.norm(gap)) - kp.OPEN_SEPARATION_M) < 1e-3
    for s in (s1, s2):
        assert abs(float(s.xpos[2]) - kp.OPEN_HEIGHT_M) < 1e-3
    np.testing.assert_allclose(s1.xpos[:2], [-0.5 * gap[0], 0.0], atol=1e-12)  # symmetric


def test_open_posture_is_the_open_keyframe_and_inside_the_limits(model) -> None:
    key = model.key("open")
    np.testing.assert_array_equal(key.qpos, kp.OPEN_POSE)
    q = np.array(kp.OPEN_POSE)
    assert np.all(np.abs(q) < np.array(MENAGERIE_LIMITS_RAD * 2) - 0.3)  # 0.3 rad clear


def test_link_masses_are_the_menagerie_ones(model) -> None:
    for links in kp.LINK_NAMES:
        masses = [float(model.body(n).mass[0]) for n in links]
        np.testing.assert_allclose(masses, MENAGERIE_MASSES_KG, rtol=0, atol=1e-12)
    np.testing.assert_allclose(model.body("arm1_link0").mass, iiwa14.BASE_MASS_KG)


def test_joint_limits_and_torque_limits_are_the_stated_ones(model) -> None:
    limits = np.array(MENAGERIE_LIMITS_RAD * 2)
    robot = kp.DESCRIPTION
    np.testing.assert_array_equal(robot.upper, limits)
    np.testing.assert_array_equal(robot.lower, -limits)
    for i, name in enumerate(kp.JOINT_NAMES):
        np.testing.assert_array_equal(model.joint(name).range, [-limits[i], limits[i]])
        assert model.actuator(name).forcerange[1] == RATED_TORQUES_NM[i % 7]
        assert model.actuator(name).forcerange[0] == -RATED_TORQUES_NM[i % 7]


def test_each_pad_is_a_16_by_16_array_at_5_mm_pitch(model) -> None:
    for pad, mount in zip(kp.PAD_NAMES, kp.DESCRIPTION.sensors, strict=True):
        names = tactile_element_names(pad)
        assert mount.kind == "tactile-array" and mount.site == names.site
        sensor = model.sensor(names.sensor)
        assert int(sensor.dim[0]) == 3 * 16 * 16
        half = model.geom(names.pad_geom).size
        np.testing.assert_allclose(half[:2], [0.04, 0.04])  # 16 x 5 mm / 2
    only_pads_collide = [
        model.geom(g).name for g in range(model.ngeom) if model.geom_contype[g] != 0
    ]
    assert sorted(only_pads_collide) == sorted(
        tactile_element_names(p).pad_geom for p in kp.PAD_NAMES
    )


def test_a_grasp_of_a_0_2_m_object_is_reachable_with_the_elbows_bent() -> None:
    """Each pad 0.1 m from the centre (a 0.2 m object) by IK from the open posture."""
    q_open = np.array(kp.OPEN_POSE)
    for chain in kp.arm_chains():
        idx = list(chain.joint_indices)
        p_open = chain.fk(q_open[idx])[:3, 3]
        target = p_open.copy()
        target[0] = np.sign(p_open[0]) * 0.1
        r = chain.ik(target, q_open[idx])
        assert r.reachable, r
        assert abs(r.q[3]) > 0.8  # joint 4 (the elbow) stays well bent
        normal = chain.fk(r.q)[:3, 2]
        assert abs(normal[0]) > 0.99  # the pad still faces along x


def _hold(model: mujoco.MjModel, seconds: float = 1.0) -> mujoco.MjData:
    data = _open(model)
    data.ctrl[:] = kp.OPEN_POSE
    for _ in range(round(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)
    return data


def test_the_servos_hold_the_open_posture_with_the_arms_weight_compensated(model) -> None:
    data = _hold(model)
    assert float(np.max(np.abs(data.qpos - np.array(kp.OPEN_POSE)))) < 1e-6
    assert float(np.max(np.abs(data.qvel))) < 1e-6


def test_without_weight_compensation_the_servos_sag_but_stay_stable() -> None:
    """The same servos carrying the arms' weight: joint 2 (the shoulder) sags by ~0.026 rad
    (its gravity torque over kp = 2000 N m/rad), nothing runs away."""
    spec = kp.build_kuka_pair()
    for body in spec.bodies:
        body.gravcomp = 0.0
    data = _hold(spec.compile())
    sag = data.qpos - np.array(kp.OPEN_POSE)
    assert 0.015 < abs(float(sag[1])) < 0.04, sag
    assert float(np.max(np.abs(sag))) < 0.05 and float(np.max(np.abs(data.qvel))) < 1e-3


def test_control_rate_is_fri_125_hz() -> None:
    assert kp.CONTROL_RATE_HZ == 125.0
