"""The planar dual-arm MjSpec builder: names, layout, contact settings, object, rolling physics."""

import math

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError, ModelError
from inhand.models.arms import planar_dual_arm as pda


@pytest.fixture(scope="module")
def scene():
    obj = pda.rectangle_object()
    model = pda.build_dual_arm_scene(obj, object_pose_W=(0.0, 0.35, 0.2)).compile()
    return obj, model


def test_names_exist_and_actuators_drive_their_joints(scene):
    _, m = scene
    for name in pda.JOINT_NAMES:
        act = m.actuator(name)
        assert m.actuator_trnid[act.id, 0] == m.joint(name).id
        assert int(m.jnt_type[m.joint(name).id]) == int(mujoco.mjtJoint.mjJNT_HINGE)
    for names, kind in (
        (pda.FT_SITES, "site"),
        (pda.HAND_GEOMS, "geom"),
        (pda.FT_FORCE_SENSORS, "sensor"),
        (pda.FT_TORQUE_SENSORS, "sensor"),
    ):
        for n in names:
            getattr(m, kind)(n)
    assert m.body(pda.ROBOT_BASE_BODY).id > 0


def test_servo_is_a_joint_spring_with_the_configured_gains(scene):
    _, m = scene
    cfg = pda.DualArmConfig()
    d = mujoco.MjData(m)
    j = m.joint(pda.JOINT_NAMES[1])
    d.qpos[m.jnt_qposadr[j.id]] = 0.3
    d.qvel[m.jnt_dofadr[j.id]] = 0.5
    d.ctrl[m.actuator(pda.JOINT_NAMES[1]).id] = 0.1
    mujoco.mj_forward(m, d)
    expected = cfg.kp_nm_per_rad * (0.1 - 0.3) - cfg.kv_nms_per_rad * 0.5
    assert d.actuator_force[m.actuator(pda.JOINT_NAMES[1]).id] == pytest.approx(expected)


def test_gravity_is_normal_to_the_plane_and_contacts_are_the_rolling_settings(scene):
    _, m = scene
    np.testing.assert_allclose(m.opt.gravity, [0.0, 0.0, -9.81])
    assert int(m.opt.cone) == int(mujoco.mjtCone.mjCONE_ELLIPTIC)
    assert m.opt.noslip_iterations >= 10 and m.opt.impratio >= 10
    for g in pda.HAND_GEOMS:
        geom = m.geom(g)
        assert int(m.geom_condim[geom.id]) == 3
        assert m.geom_friction[geom.id, 0] >= 0.6
        assert m.geom_size[geom.id, 0] == pytest.approx(pda.DualArmConfig().hand_radius_m)
        assert m.geom_priority[geom.id] > m.geom_priority[m.geom(pda.OBJECT_GEOM).id]
    # only the hands and the object collide
    colliding = {
        m.geom(i).name for i in range(m.ngeom) if m.geom_contype[i] or m.geom_conaffinity[i]
    }
    assert colliding == {*pda.HAND_GEOMS, pda.OBJECT_GEOM}


def test_object_rides_on_planar_joints_with_table_friction(scene):
    obj, m = scene
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    b = m.body(pda.OBJECT_BODY).id
    assert m.body_mass[b] == pytest.approx(obj.mass)
    R = d.xmat[b].reshape(3, 3)
    assert math.atan2(R[1, 0], R[0, 0]) == pytest.approx(0.2)
    np.testing.assert_allclose(d.xpos[b], [0.0, 0.35, pda.PLANE_Z_M])
    fl = [m.dof_frictionloss[m.jnt_dofadr[m.joint(n).id]] for n in pda.OBJECT_JOINTS]
    assert fl[0] == pytest.approx(0.02 * obj.mass * 9.81)
    assert 0 < fl[2] < fl[0]


def _squeezed(m, config):
    """Both hands pressed on the object by joint offsets kp^-1 J^T f (2 N each)."""
    from inhand.kinematics.planar_arm import planar_arm_ik, planar_arm_jacobian

    arms = pda.arm_kinematics(config)
    d = mujoco.MjData(m)
    sep = 0.08 + 2 * config.hand_radius_m
    q = []
    for arm, x, fx in ((arms[0], -sep / 2, 2.0), (arms[1], sep / 2, -2.0)):
        ik = planar_arm_ik(arm, (x, 0.35))
        J = planar_arm_jacobian(arm, ik.q)[:2]
        q.append(ik.q + J.T @ np.array([fx, 0.0]) / config.kp_nm_per_rad)
    qv = np.concatenate(q)
    adr = [m.jnt_qposadr[m.joint(n).id] for n in pda.JOINT_NAMES]
    d.qpos[adr] = qv - np.concatenate(
        [
            c - planar_arm_ik(a, (x, 0.35)).q
            for a, c, x in zip(arms, q, (-sep / 2, sep / 2), strict=True)
        ]
    )
    d.ctrl[:] = qv
    return d


def test_squeeze_holds_the_object_with_the_commanded_force_at_the_rim():
    m2 = pda.build_dual_arm_scene(pda.rectangle_object(), object_pose_W=(0.0, 0.35, 0.0)).compile()
    cfg = pda.DualArmConfig()
    d = _squeezed(m2, cfg)
    for _ in range(600):
        mujoco.mj_step(m2, d)
    obj = m2.geom(pda.OBJECT_GEOM).id
    normal = 0.0
    c6 = np.zeros(6)
    for i in range(d.ncon):
        con = d.contact[i]
        if obj in (con.geom1, con.geom2):
            mujoco.mj_contactForce(m2, d, i, c6)
            normal += c6[0]
            hand = con.geom2 if con.geom1 == obj else con.geom1
            # the contact point lies on the hand's rim, penetration < 0.05 mm
            r = np.linalg.norm(con.pos[:2] - d.geom_xpos[hand][:2])
            assert r == pytest.approx(cfg.hand_radius_m, abs=1e-4)
            assert con.dist > -5e-5
    assert normal == pytest.approx(4.0, rel=0.1)  # 2 N per hand (line contact may split)


def test_polygon_prism_compiles_as_a_planar_hull():
    obj = pda.polygon_prism("tri", [(-0.04, -0.04), (0.05, 0.0), (-0.04, 0.05)])
    m = pda.build_dual_arm_scene(obj, object_pose_W=(0.0, 0.35, 0.0)).compile()
    assert int(m.geom_type[m.geom(pda.OBJECT_GEOM).id]) == int(mujoco.mjtGeom.mjGEOM_MESH)


def test_bad_inputs_are_refused():
    with pytest.raises(ConfigError, match="hand_radius_m"):
        pda.DualArmConfig(hand_radius_m=0.0)
    with pytest.raises(ConfigError, match="elbow_signs"):
        pda.DualArmConfig(elbow_signs=(1, 0))
    with pytest.raises(ConfigError, match="pose_W"):
        pda.build_dual_arm_scene(pda.rectangle_object(), object_pose_W=(0.0, 0.35))
    with pytest.raises(ConfigError, match="vertices_xy"):
        pda.polygon_prism("bad", [(0.0, 0.0), (1.0, 0.0)])
    spec = pda.build_dual_arm_scene(pda.rectangle_object(), object_pose_W=(0.0, 0.35, 0.0))
    with pytest.raises(ModelError):
        pda.add_planar_object(spec, pda.rectangle_object(), pose_W=(0.0, 0.0, 0.0))
