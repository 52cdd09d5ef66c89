"""The Allegro hand model: structure, kinematics vs MuJoCo, contacts, attaching, mounts."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.kinematics.chain import forward_kinematics
from inhand.models.hands.allegro import (
    ACTUATOR_NAMES,
    FINGER_NAMES,
    JOINT_NAMES,
    OPEN_POSE,
    PREGRASP_POSE,
    TIP_RADIUS,
    HandMount,
    allegro_kinematics,
    allegro_robot_model,
    build_allegro_hand,
)


def _forward(model: mujoco.MjModel, q: np.ndarray) -> mujoco.MjData:
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    return data


def test_compiles_with_16_joints_and_actuators_in_documented_order() -> None:
    model = build_allegro_hand().compile()
    assert JOINT_NAMES[:4] == ("index_j0", "index_j1", "index_j2", "index_j3")
    assert JOINT_NAMES[12:] == ("thumb_j0", "thumb_j1", "thumb_j2", "thumb_j3")
    assert model.njnt == 16 and model.nu == 16 and model.nq == 16
    assert [model.joint(i).name for i in range(16)] == list(JOINT_NAMES)
    assert [model.actuator(i).name for i in range(16)] == list(ACTUATOR_NAMES)
    assert list(model.jnt_qposadr) == list(range(16))
    assert all(int(t) == int(mujoco.mjtJoint.mjJNT_HINGE) for t in model.jnt_type)
    assert list(model.actuator_trnid[:, 0]) == list(range(16))  # actuator i drives joint i


def test_dynamics_constants() -> None:
    model = allegro_robot_model()
    hand = allegro_kinematics()
    np.testing.assert_allclose(model.jnt_range[:, 0], hand.lower)
    np.testing.assert_allclose(model.jnt_range[:, 1], hand.upper)
    np.testing.assert_allclose(model.actuator_ctrlrange, model.jnt_range)
    np.testing.assert_allclose(model.actuator_forcerange, np.tile([-0.7, 0.7], (16, 1)))
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], 10.0)
    np.testing.assert_allclose(model.actuator_biasprm[:, :3], np.tile([0.0, -10.0, 0.0], (16, 1)))
    np.testing.assert_allclose(model.dof_damping, 1.0)
    assert model.body("palm").mass[0] == pytest.approx(0.4154)
    for f in FINGER_NAMES:
        for link in ("base", "proximal", "medial", "distal"):
            body = model.body(f"{f}_{link}")
            assert model.body_gravcomp[body.id] == 1.0 and body.mass[0] > 1e-3


def test_fingertip_sphere_and_sensor_site() -> None:
    model = allegro_robot_model()
    for f in allegro_kinematics().fingers:
        geom, site = model.geom(f"{f.name}_tip"), model.site(f"{f.name}_tip")
        assert int(geom.type[0]) == int(mujoco.mjtGeom.mjGEOM_SPHERE)
        assert geom.size[0] == TIP_RADIUS == f.tip_radius
        assert geom.condim[0] == 4 and geom.priority[0] == 1 and geom.friction[0] == 1.0
        distal = model.body(f"{f.name}_distal").id
        assert geom.bodyid[0] == distal and site.bodyid[0] == distal
        np.testing.assert_allclose(geom.pos, f.tip_center_L)
        np.testing.assert_allclose(site.pos, f.tip_center_L)
        np.testing.assert_allclose(site.quat, [1.0, 0.0, 0.0, 0.0])  # S has L's orientation
    assert allegro_kinematics().finger("middle").tip_center_L[2] == 0.029
    assert allegro_kinematics().finger("thumb").tip_center_L[2] == 0.043


def test_zero_pose_tip_ends_match_published_kinematics() -> None:
    expected = {
        "middle": (0.0, 0.0, 0.1505),
        "index": (0.0, 0.0566, 0.1477),
        "ring": (0.0, -0.0566, 0.1477),
        "thumb": (-0.0132, 0.1804, -0.0872),
    }
    for f in allegro_kinematics().fingers:
        X_WL = forward_kinematics(f.chain, np.zeros(4))
        p_end_L = f.tip_center_L + np.array([0.0, 0.0, f.tip_radius])  # the dome's far end
        p_end = X_WL[:3, :3] @ p_end_L + X_WL[:3, 3]
        np.testing.assert_allclose(p_end, expected[f.name], atol=1e-4)


def test_chain_forward_kinematics_matches_mujoco_at_random_configurations() -> None:
    model, hand = allegro_robot_model(), allegro_kinematics()
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = rng.uniform(hand.lower, hand.upper)
        data = _forward(model, q)
        for f in hand.fingers:
            X_WL = forward_kinematics(f.chain, q[list(f.joint_indices)])
            body = data.body(f"{f.name}_distal")
            np.testing.assert_allclose(X_WL[:3, 3], body.xpos, atol=1e-9)
            np.testing.assert_allclose(X_WL[:3, :3], body.xmat.reshape(3, 3), atol=1e-9)
            p_tip = X_WL[:3, :3] @ f.tip_center_L + X_WL[:3, 3]
            np.testing.assert_allclose(p_tip, data.site(f"{f.name}_tip").xpos, atol=1e-9)


def test_keyframes_and_poses_are_inside_the_limits() -> None:
    model, hand = allegro_robot_model(), allegro_kinematics()
    for name, pose in (("open", OPEN_POSE), ("pregrasp", PREGRASP_POSE)):
        assert pose.shape == (16,)
        assert np.all(pose >= hand.lower) and np.all(pose <= hand.upper)
        np.testing.assert_allclose(model.key(name).qpos, pose)
        np.testing.assert_allclose(model.key(name).ctrl, pose)


def test_contact_excludes_palm_vs_bases_and_adjacent_links() -> None:
    model = allegro_robot_model()
    pairs = {
        frozenset((model.body(int(b1)).name, model.body(int(b2)).name))
        for b1, b2 in (divmod(int(s), 1 << 16) for s in model.exclude_signature)
    }
    for f in FINGER_NAMES:
        assert frozenset(("palm", f"{f}_base")) in pairs
        for a, b in (("base", "proximal"), ("proximal", "medial"), ("medial", "distal")):
            assert frozenset((f"{f}_{a}", f"{f}_{b}")) in pairs
    assert frozenset(("palm", "thumb_proximal")) in pairs


def _scene_with_floor() -> mujoco.MjSpec:
    scene = mujoco.MjSpec()  # degrees by default: the hand's radians must survive attaching
    scene.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=(1.0, 1.0, 0.1))
    box = scene.worldbody.add_body(name="object", pos=(0.08, 0.0, 0.25))
    box.add_freejoint()
    box.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=(0.02, 0.02, 0.02), mass=0.1)
    return scene


@pytest.mark.parametrize("how", ["spec_into_frame", "palm_into_frame"])
def test_attaches_into_a_scene_and_compiles(how: str) -> None:
    scene = _scene_with_floor()
    frame = scene.worldbody.add_frame(pos=(0.0, 0.0, 0.1))
    hand = build_allegro_hand(HandMount.PALM_UP)
    if how == "spec_into_frame":
        scene.attach(hand, frame=frame, prefix="right_")
    else:
        frame.attach_body(hand.body("palm"), "right_", "")
    model = scene.compile()
    assert model.nu == 16 and model.njnt == 17
    assert model.joint("right_index_j1").range[1] == pytest.approx(1.61)  # still radians
    assert model.actuator("right_thumb_j3").ctrlrange[1] == pytest.approx(1.719)
    assert model.nexclude == allegro_robot_model().nexclude
    np.testing.assert_allclose(model.key("right_pregrasp").qpos[7:], PREGRASP_POSE)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.body("right_palm").xpos, [0.0, 0.0, 0.2], atol=1e-12)
    for _ in range(200):
        mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos))
    assert all(w.number == 0 for w in data.warning)


def test_name_prefix_prefixes_every_name() -> None:
    model = build_allegro_hand(name_prefix="left_").compile()
    assert model.joint(0).name == "left_index_j0" and model.actuator(15).name == "left_thumb_j3"
    assert model.site("left_ring_tip").id >= 0 and model.geom("left_ring_tip").id >= 0
    assert model.body("left_palm").id == 1 and model.key("left_open").id == 0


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
    data = _forward(build_allegro_hand(mount).compile(), np.zeros(16))
    R = data.body("palm").xmat.reshape(3, 3)
    np.testing.assert_allclose(R[:, 0], normal, atol=1e-12)  # palm x: the palm normal
    np.testing.assert_allclose(R[:, 2], fingers, atol=1e-12)  # palm z: along the fingers
    np.testing.assert_allclose(data.body("palm").xpos, mount.pos_W)


def test_robot_model_world_frame_is_the_palm_frame() -> None:
    data = _forward(allegro_robot_model(), np.zeros(16))
    np.testing.assert_allclose(data.body("palm").xpos, 0.0)
    np.testing.assert_allclose(data.body("palm").xmat.reshape(3, 3), np.eye(3))


@pytest.mark.parametrize(
    ("kwargs", "bad"),
    [
        ({"pos_W": (0.0, math.nan, 0.0), "quat_wxyz": (1, 0, 0, 0)}, "pos_W"),
        ({"pos_W": (0.0, 0.0), "quat_wxyz": (1, 0, 0, 0)}, "pos_W"),
        ({"pos_W": (0, 0, 0), "quat_wxyz": (0, 0, 0, 0)}, "quat_wxyz"),
        ({"pos_W": (0, 0, 0), "quat_wxyz": (1, 0, math.inf, 0)}, "quat_wxyz"),
        ({"pos_W": (0, 0, 0), "quat_wxyz": (1, 0, 0)}, "quat_wxyz"),
    ],
)
def test_hand_mount_rejects_bad_values(kwargs: dict, bad: str) -> None:
    with pytest.raises(ConfigError, match=bad):
        HandMount(**kwargs)


def test_hand_mount_normalises_its_quaternion() -> None:
    mount = HandMount(pos_W=(0, 0, 0), quat_wxyz=(2.0, 0.0, 0.0, 0.0))
    assert mount.quat_wxyz == (1.0, 0.0, 0.0, 0.0)
    assert np.linalg.norm(HandMount.PALM_UP.quat_wxyz) == pytest.approx(1.0)


def _press_middle_tip(box_mass: float | None) -> tuple[float, float, float]:
    """Middle finger flexes into a box with its actuator saturated: (force N, std N, depth m)."""
    scene = mujoco.MjSpec()
    scene.option.timestep = 0.002
    scene.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    scene.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    scene.option.noslip_iterations = 5
    hand = build_allegro_hand(HandMount.IDENTITY)
    scene.attach(hand, frame=scene.worldbody.add_frame(), prefix="h_")
    size, pos = (0.005, 0.03, 0.013), (0.025, 0.0, 0.1475)  # its face at x = 0.02, tip-high
    if box_mass is None:
        scene.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=size, pos=pos)
    else:
        body = scene.worldbody.add_body(pos=pos)
        body.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=(0, 1, 0), damping=1.0)
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=size, mass=box_mass)
    model = scene.compile()
    data = mujoco.MjData(model)
    data.ctrl[model.actuator("h_middle_j1").id] = 0.4  # far past contact: 0.7 N m at the motor
    tip = model.geom("h_middle_tip").id
    forces, depths = [], []
    wrench = np.zeros(6)
    for _ in range(1500):
        mujoco.mj_step(model, data)
        contacts = [i for i, c in enumerate(data.contact[: data.ncon]) if tip in (c.geom1, c.geom2)]
        assert len(contacts) <= 1
        if contacts:
            mujoco.mj_contactForce(model, data, contacts[0], wrench)
        forces.append(wrench[0] if contacts else 0.0)
        depths.append(-data.contact[contacts[0]].dist if contacts else 0.0)
    tail = slice(-500, None)
    return float(np.mean(forces[tail])), float(np.std(forces[tail])), float(np.mean(depths[tail]))


@pytest.mark.parametrize("box_mass", [None, 0.05])
def test_fingertip_pushes_5_newtons_with_a_millimetre_footprint(box_mass: float | None) -> None:
    force, jitter, depth = _press_middle_tip(box_mass)
    assert force > 5.0  # the 0.7 N m motors reach the s1 force of 5 N
    assert jitter < 1e-3
    assert 0.4e-3 < depth < 1.6e-3
