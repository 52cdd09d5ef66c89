"""The LEAP-like hand model: structure, radians, Menagerie's kinematics, dynamics constants,
fingertips, mounts, attaching, self-collisions of the grasp layout and the pad's contact."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from inhand.models.hands import leap
from inhand.models.hands import leap_constants as c
from inhand.models.hands.mount import HandMount
from inhand.models.registry import get_hand

HAND = leap.leap_kinematics()


def _forward(model: mujoco.MjModel, q: np.ndarray) -> mujoco.MjData:
    data = mujoco.MjData(model)
    data.qpos[:16] = q
    mujoco.mj_kinematics(model, data)
    return data


def test_compiles_with_16_joints_and_actuators_in_documented_order() -> None:
    model = leap.build_leap_hand().compile()
    assert c.JOINT_NAMES[:4] == ("index_mcp", "index_rot", "index_pip", "index_dip")
    assert c.JOINT_NAMES[12:] == ("thumb_mcp", "thumb_rot", "thumb_pip", "thumb_dip")
    assert model.njnt == 16 and model.nu == 16 and model.nq == 16
    assert [model.joint(i).name for i in range(16)] == list(c.JOINT_NAMES)
    assert [model.actuator(i).name for i in range(16)] == list(c.ACTUATOR_NAMES)
    assert list(model.actuator_trnid[:, 0]) == list(range(16))
    assert all(int(t) == int(mujoco.mjtJoint.mjJNT_HINGE) for t in model.jnt_type)


def test_joint_limits_are_the_descriptions_in_radians() -> None:
    """MjSpec defaults to degrees: the builder must say radians, and attaching into a default
    (degree) scene must keep them."""
    robot = get_hand("leap")
    scene = mujoco.MjSpec()
    assert scene.compiler.degree  # the trap
    scene.attach(leap.build_leap_hand(HandMount.IDENTITY), frame=scene.worldbody.add_frame())
    for model in (leap.leap_robot_model(), scene.compile()):
        np.testing.assert_array_equal(model.jnt_range[:, 0], robot.lower)
        np.testing.assert_array_equal(model.jnt_range[:, 1], robot.upper)
        np.testing.assert_array_equal(model.actuator_ctrlrange, model.jnt_range)
        assert model.jnt_range[0, 1] == 2.23 and model.jnt_range[1, 0] == -1.047
    np.testing.assert_array_equal(robot.lower, HAND.lower)
    np.testing.assert_array_equal(robot.upper, HAND.upper)
    assert robot.lower[:4] == (-0.314, -1.047, -0.506, -0.366)  # Menagerie's mcp, rot, pip, dip
    assert robot.upper[:4] == (2.23, 1.047, 1.885, 2.042)
    assert robot.lower[12:] == robot.lower[:4]  # the thumb is a LEAP finger


def test_servos_joints_and_masses_are_menageries() -> None:
    model = leap.leap_robot_model()
    np.testing.assert_array_equal(model.actuator_gainprm[:, 0], 3.0)
    np.testing.assert_array_equal(
        model.actuator_biasprm[:, :3], np.tile([0.0, -3.0, -0.01], (16, 1))
    )
    assert not np.any(model.actuator_forcelimited)
    np.testing.assert_array_equal(model.dof_damping, 0.03)
    np.testing.assert_array_equal(model.dof_frictionloss, 0.001)
    np.testing.assert_array_equal(model.dof_armature, 0.0)
    np.testing.assert_array_equal(model.body_gravcomp, 0.0)  # the Dynamixel loop has none
    assert model.body("palm").mass[0] == pytest.approx(0.237)
    for f in c.FINGER_NAMES:
        masses = [model.body(f"{f}_{link}").mass[0] for link in c.LINK_NAMES]
        np.testing.assert_allclose(masses, [0.044, 0.032, 0.037, 0.016])
    assert model.body_subtreemass[model.body("palm").id] == pytest.approx(0.237 + 4 * 0.129)
    robot = get_hand("leap")
    assert robot.gains.kp_nm_per_rad == 3.0
    assert robot.gains.damping_nms_per_rad == pytest.approx(0.04)  # joint 0.03 + servo 0.01


def test_fingertip_spheres_sites_and_force_mounts() -> None:
    model, robot = leap.leap_robot_model(), get_hand("leap")
    mounts = {m.name: m for m in robot.sensors}
    for f in HAND.fingers:
        geom, site = model.geom(f"{f.name}_tip"), model.site(f"{f.name}_tip")
        assert int(geom.type[0]) == int(mujoco.mjtGeom.mjGEOM_SPHERE)
        assert geom.size[0] == c.TIP_RADIUS == f.tip_radius == 0.012
        assert geom.condim[0] == 3 and geom.priority[0] == 0 and geom.friction[0] == 0.5
        assert geom.solmix[0] == 1000.0
        distal = model.body(f"{f.name}_distal").id
        assert geom.bodyid[0] == distal and site.bodyid[0] == distal
        np.testing.assert_array_equal(geom.pos, f.tip_center_L)
        np.testing.assert_array_equal(site.pos, f.tip_center_L)
        np.testing.assert_array_equal(site.quat, [1.0, 0.0, 0.0, 0.0])  # the tip frame is L's
        m = mounts[f.sensor]
        assert (m.kind, m.site, m.geom) == ("fingertip-force", f.tip_site, f"{f.name}_tip")


def _menagerie_index() -> mujoco.MjModel:
    """Menagerie's index finger from its own numbers (unrounded quaternions), in its palm frame."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    body = spec.worldbody
    links = (
        ((-0.007, 0.023, -0.0187), (0.500003, 0.5, 0.5, -0.499997)),
        ((-0.0122, 0.0381, 0.0145), (0.500003, -0.5, -0.499997, 0.5)),
        ((0.015, 0.0143, -0.013), (0.500003, 0.5, -0.5, 0.499997)),
        ((0.0, -0.0361, 0.0002), (1.0, 0.0, 0.0, 0.0)),
    )
    for pos, quat in links:
        body = body.add_body(pos=pos, quat=quat)
        body.add_joint(axis=(0.0, 0.0, -1.0))
        body.add_geom(size=(0.005, 0.0, 0.0), mass=0.01)
    body.add_site(name="tip", pos=c.TIP_CENTER_L)
    return spec.compile()


def test_the_index_finger_is_menageries() -> None:
    """Our index tip against Menagerie's (its palm frame: fingers along +x, palm normal -z,
    our origin at its (-0.007, -0.0373, -0.0187)) at random joints, to Menagerie's rounding."""
    ref = _menagerie_index()
    data = mujoco.MjData(ref)
    rng = np.random.default_rng(5)
    f = HAND.finger("index")
    worst = 0.0
    for _ in range(50):
        q = rng.uniform(f.lower, f.upper)
        data.qpos[:] = q
        mujoco.mj_kinematics(ref, data)
        x, y, z = data.site("tip").xpos - np.array([-0.007, -0.0373, -0.0187])
        worst = max(worst, float(np.linalg.norm(f.fk(q)[:3, 3] - [-z, y, x])))
    assert worst < 5e-6, worst


def test_zero_pose_fingers_lie_straight_along_the_palm() -> None:
    data = _forward(leap.leap_robot_model(), np.zeros(16))
    expected = {"index": 0.0454, "middle": 0.0, "ring": -0.0454}
    for f, y in expected.items():
        np.testing.assert_allclose(data.site(f"{f}_tip").xpos, [0.0016, y, 0.1272], atol=1e-9)
        np.testing.assert_allclose(data.body(f"{f}_distal").xpos[[0, 2]], [0.0008, 0.0892])
    np.testing.assert_allclose(
        data.site("thumb_tip").xpos, [0.0016, 0.0, -0.12 - 0.1272], atol=1e-12
    )


@pytest.mark.parametrize(
    ("mount", "normal", "fingers"),
    [
        (HandMount.PALM_UP, (0, 0, 1), (1, 0, 0)),
        (HandMount.PALM_DOWN, (0, 0, -1), (1, 0, 0)),
        (HandMount.SIDEWAYS, (0, 1, 0), (1, 0, 0)),
        (HandMount.IDENTITY, (1, 0, 0), (0, 0, 1)),
    ],
)
def test_mounts_orient_the_palm(mount: HandMount, normal: tuple, fingers: tuple) -> None:
    model = leap.build_leap_hand(mount).compile()
    data = _forward(model, np.zeros(16))
    R = data.body("palm").xmat.reshape(3, 3)
    np.testing.assert_allclose(R[:, 0], normal, atol=1e-12)
    np.testing.assert_allclose(R[:, 2], fingers, atol=1e-12)
    np.testing.assert_allclose(data.body("palm").xpos, mount.pos_W)
    if mount is not HandMount.IDENTITY:  # the grasp centre stays well above a floor at 0
        assert (data.body("palm").xpos + R @ np.array(c.GRASP_CENTER))[2] > 0.08


def test_attaches_with_a_prefix_and_steps() -> None:
    scene = mujoco.MjSpec()
    scene.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=(1.0, 1.0, 0.1))
    frame = scene.worldbody.add_frame(pos=(0.0, 0.0, 0.05))
    scene.attach(leap.build_leap_hand(HandMount.PALM_UP), frame=frame, prefix="right_")
    model = scene.compile()
    assert model.joint(0).name == "right_index_mcp" and model.actuator(15).name == "right_thumb_dip"
    assert model.joint("right_thumb_pip").range[1] == 1.885
    assert model.nexclude == leap.leap_robot_model().nexclude
    np.testing.assert_array_equal(model.key("right_pregrasp").qpos, leap.PREGRASP_POSE)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("right_pregrasp").id)
    for _ in range(500):
        mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos)) and all(w.number == 0 for w in data.warning)
    np.testing.assert_allclose(data.qpos, leap.PREGRASP_POSE, atol=0.05)  # sag at kp 3


def test_contact_excludes_palm_and_links_of_one_finger() -> None:
    model = leap.leap_robot_model()
    pairs = {
        frozenset((model.body(int(b1)).name, model.body(int(b2)).name))
        for b1, b2 in (divmod(int(s), 1 << 16) for s in model.exclude_signature)
    }
    for f in c.FINGER_NAMES:
        for link in ("base", "proximal", "medial"):
            assert frozenset(("palm", f"{f}_{link}")) in pairs
        assert frozenset(("palm", f"{f}_distal")) not in pairs  # tips may touch the palm
        for a, b in (("base", "medial"), ("base", "distal"), ("proximal", "distal")):
            assert frozenset((f"{f}_{a}", f"{f}_{b}")) in pairs
    assert frozenset(("index_base", "middle_base")) in pairs
    assert frozenset(("index_medial", "middle_medial")) not in pairs  # neighbours collide


def _posture(targets: dict[str, np.ndarray]) -> np.ndarray:
    q = np.array(leap.PREGRASP_POSE)
    for f in HAND.fingers:
        r = f.ik(targets[f.name], q[list(f.joint_indices)])
        assert r.reachable, (f.name, r.position_error_m)
        q[list(f.joint_indices)] = r.q
    return q


def _contact_targets(radius_m: float, depth_m: float) -> dict[str, np.ndarray]:
    """Tip centres depth_m inside a vertical cylinder of radius_m about the grasp centre, each
    on the ray through its layout's lateral offset."""
    centre, s = np.array(c.GRASP_CENTER), radius_m + c.TIP_RADIUS
    out = {}
    for name, o in leap.GRASP_LAYOUT.fingers.items():
        y = o.lateral_offset_m
        n = np.array([0.0, y, o.approach_side * math.sqrt(s**2 - y**2)]) / s
        out[name] = centre + (s - depth_m) * n
    return out


def _clearance_between_fingers(q: np.ndarray) -> float:
    model = leap.leap_robot_model()
    data = _forward(model, q)
    finger = [model.body(int(b)).name.split("_")[0] for b in model.geom_bodyid]
    fromto = np.zeros(6)
    return min(
        mujoco.mj_geomDistance(model, data, g1, g2, 0.05, fromto)
        for g1 in range(model.ngeom)
        for g2 in range(g1 + 1, model.ngeom)
        if finger[g1] != finger[g2] and "palm" not in (finger[g1], finger[g2])
    )


@pytest.mark.parametrize(
    ("what", "targets"),
    [
        ("open", None),
        ("egg", _contact_targets(0.0215, 0.0)),
        ("egg 4 mm in", _contact_targets(0.0215, 0.004)),
        ("cup", _contact_targets(0.035, 0.0)),
        ("cup 4 mm in", _contact_targets(0.035, 0.004)),
    ],
)
def test_the_layout_keeps_neighbouring_fingers_apart(what: str, targets: dict | None) -> None:
    """Open around the default centre and touching the egg (43 mm) or the cup (70 mm), no
    two fingers' links overlap (the 26 mm wide medial motors are what comes closest)."""
    layout = leap.GRASP_LAYOUT
    if targets is None:
        centre = np.array(layout.center_B)
        targets = {f: layout.tip_target(f, centre, layout.opening_m) for f in layout.fingers}
    assert _clearance_between_fingers(_posture(targets)) > 0.001


def _press_middle_tip(push_m: float) -> tuple[float, float, float]:
    """The middle tip, in its egg-contact posture, commanded push_m into a fixed plate below
    it (gravity off, the scene options of a hand world): (normal N, depth m, |tangential| N)."""
    scene = mujoco.MjSpec()
    scene.option.timestep = 0.002
    scene.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    scene.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    scene.option.impratio = 10.0
    scene.option.noslip_iterations = 5
    scene.option.gravity = [0.0, 0.0, 0.0]
    scene.attach(
        leap.build_leap_hand(HandMount.IDENTITY), frame=scene.worldbody.add_frame(), prefix="h_"
    )
    f = HAND.finger("middle")
    tip = np.array(c.GRASP_CENTER) + np.array([0.0, 0.0, 0.0335])
    q = np.array(leap.PREGRASP_POSE)
    q[4:8] = f.ik(tip, q[4:8]).q
    q_push = q.copy()
    q_push[4:8] = f.ik(tip - np.array([0.0, 0.0, push_m]), q[4:8]).q
    face = tip[2] - c.TIP_RADIUS
    scene.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX, size=(0.02, 0.02, 0.005), pos=(tip[0], 0.0, face - 0.005)
    )
    model = scene.compile()
    data = mujoco.MjData(model)
    data.qpos[:] = q
    data.ctrl[:] = q_push
    geom, wrench, rows = model.geom("h_middle_tip").id, np.zeros(6), []
    for _ in range(1000):
        mujoco.mj_step(model, data)
    for i in range(data.ncon):
        con = data.contact[i]
        if geom in (con.geom1, con.geom2):
            mujoco.mj_contactForce(model, data, i, wrench)
            rows.append((wrench[0], -con.dist, float(np.linalg.norm(wrench[1:3]))))
    assert len(rows) == 1, rows
    return rows[0]


def test_a_fingertip_press_is_soft_and_its_friction_stays_in_the_cone() -> None:
    """4 mm commanded into a fixed plate: ~0.8 N through the kp 3 servos (~200 N/m at the
    tip), a depth matching TIP_COMPLIANCE_M_PER_N, friction inside the cone (with condim 4 the
    no-slip solver put 1e5 N of friction here)."""
    normal, depth, tangential = _press_middle_tip(0.004)
    assert 0.5 < normal < 1.2
    assert depth / normal == pytest.approx(leap.TIP_COMPLIANCE_M_PER_N, rel=0.25)
    assert tangential <= 1.0 * normal + 1e-6  # the plate's friction 1 is the larger
