"""A LEAP-like right hand (s3): an MjSpec builder from primitives and its kinematic description.

Four identical LEAP fingers (mcp flexion, rot abduction, pip and dip flexion; Menagerie's link
offsets and ranges, :mod:`~inhand.models.hands.leap_constants`): index, middle and ring side by
side 45.4 mm apart, and a "thumb" of the same structure mounted on the palm opposite them, as
in the s3 paper's modified LEAP hand (Sec. III.A). The four fingertips close on a common grasp
centre above the palm; the default layout closes on the paper's egg (43 x 57 mm) and cup (70 mm
diameter). Numbers from MuJoCo Menagerie ``leap_hand/right_hand.xml`` (MIT licence, Copyright
2023 Ananye Agarwal); this module is written from them, no code or file was copied.

Frames: the palm frame {W} (x the palm normal, y across the fingers from ring to index, z along
the fingers, origin on the middle finger's mcp axis). Each finger's distal link frame L is
Menagerie's; the site ``<finger>_tip`` (the fingertip frame) sits at the fingertip sphere's
centre with L's orientation. The joint vector is index mcp, rot, pip, dip, then middle, ring,
thumb (16); joints and their position actuators share names (``index_mcp`` ...).

Servos: position actuators kp 3 N m/rad, kv 0.01 N m s/rad, no torque limit, joint damping
0.03 N m s/rad and friction loss 0.001 N m (Menagerie's); there is no gravity compensation (the
real hand's Dynamixel position loop has none), so the fingers sag under gravity and load. Scenes
should use the implicitfast integrator. Contacts: the tip spheres (condim 3, friction 0.5, no
priority) give a contact the larger of their and the object's friction and condim, and their
own softness.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.kinematics.chain import RevoluteJoint, SerialChain
from inhand.kinematics.dls_ik import DlsIk
from inhand.kinematics.hand import FingerKind, FingerKinematics, HandKinematics
from inhand.models.hands import leap_constants as c
from inhand.models.hands.mount import HandMount
from inhand.models.robot import (
    FingerOpening,
    GraspLayout,
    RobotDescription,
    SensorMount,
    ServoGains,
)
from inhand.spatial.transforms import from_pos_quat

__all__ = [
    "DESCRIPTION",
    "GRASP_LAYOUT",
    "OPEN_POSE",
    "PREGRASP_POSE",
    "TIP_COMPLIANCE_M_PER_N",
    "HandMount",
    "build_leap_hand",
    "leap_kinematics",
    "leap_robot_model",
]

FloatArray = NDArray[np.float64]

_JOINT_AXIS = (0.0, 0.0, -1.0)
"""Every joint's axis in its link frame (Menagerie's)."""

OPEN_POSE: FloatArray = np.zeros(16)
"""The flat open hand (every finger straight along its mount's z), rad, joint-vector order."""
PREGRASP_POSE: FloatArray = np.array([1.2, 0.0, 0.6, 0.6] * 4)
"""Every finger flexed over the palm, rad, joint-vector order (the open posture's IK start)."""
OPEN_POSE.setflags(write=False)
PREGRASP_POSE.setflags(write=False)

TIP_COMPLIANCE_M_PER_N = 3.0e-4
"""Compliance of the fingertip contact itself, m/N: 0.24 mm at 0.8 N against a fixed surface
(0.4 mm at 1 N on the 52 g egg; MuJoCo's soft contact also depends on the bodies' masses)."""


_DISTAL_HALF_MASS = c.LINK_MASSES[3] / 2.0
"""The distal link's mass is split evenly between its capsule and its fingertip sphere, kg."""


def _add_link_geom(body: mujoco.MjsBody, link: int) -> None:
    mass = c.LINK_MASSES[link]
    dark = (0.2, 0.2, 0.2, 1.0)
    if link < 3:
        half, centre = c.LINK_BOXES[link]
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=half, pos=centre, mass=mass, rgba=dark)
        return
    radius, p0, p1 = c.DISTAL_CAPSULE
    body.add_geom(
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        size=(radius, 0.0, 0.0),
        fromto=(*p0, *p1),
        mass=_DISTAL_HALF_MASS,
        rgba=dark,
    )


def _add_tip(body: mujoco.MjsBody, name: str) -> None:
    body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=(c.TIP_RADIUS, 0.0, 0.0),
        pos=c.TIP_CENTER_L,
        mass=_DISTAL_HALF_MASS,
        rgba=(0.9, 0.9, 0.9, 1.0),
        condim=c.TIP_CONDIM,
        friction=c.TIP_FRICTION,
        solref=c.TIP_SOLREF,
        solimp=c.TIP_SOLIMP,
        solmix=c.TIP_SOLMIX,
    )
    body.add_site(name=name, pos=c.TIP_CENTER_L, size=(0.002, 0.0, 0.0))


def _add_finger(spec: mujoco.MjSpec, palm: mujoco.MjsBody, finger: str, prefix: str) -> None:
    pos, quat = c.FINGER_MOUNTS[finger]
    parent: mujoco.MjsBody | mujoco.MjsFrame = palm.add_frame(pos=pos, quat=quat)
    for i, (link_pos, link_quat, rng) in enumerate(c.FINGER_LINKS):
        body = parent.add_body(
            name=f"{prefix}{finger}_{c.LINK_NAMES[i]}", pos=link_pos, quat=link_quat
        )
        joint = f"{prefix}{finger}_{c.FINGER_JOINTS[i]}"
        body.add_joint(
            name=joint,
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=_JOINT_AXIS,
            range=rng,
            damping=c.JOINT_DAMPING,
            frictionloss=c.JOINT_FRICTIONLOSS,
        )
        actuator = spec.add_actuator(
            name=joint, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT, ctrlrange=rng
        )
        actuator.set_to_position(kp=c.KP, kv=c.KV)
        _add_link_geom(body, i)
        if i < 3:
            spec.add_exclude(bodyname1=palm.name, bodyname2=body.name)
        parent = body
    _add_tip(body, f"{prefix}{finger}_tip")
    links = [f"{prefix}{finger}_{link}" for link in c.LINK_NAMES]
    for i, j in ((0, 2), (0, 3), (1, 3)):  # neighbours are filtered by MuJoCo (parent-child)
        spec.add_exclude(bodyname1=links[i], bodyname2=links[j])


def build_leap_hand(
    mount: HandMount = HandMount.PALM_UP, *, name_prefix: str = ""
) -> mujoco.MjSpec:
    """The LEAP-like right hand alone, its palm fixed to the world at ``mount``.

    The spec compiles alone (16 hinge joints, 16 position actuators, keyframes ``open`` and
    ``pregrasp``) and attaches into a scene as the Allegro's does
    (:func:`~inhand.models.hands.allegro.build_allegro_hand`): the whole spec into a frame, or
    its palm body. The angles are radians (``compiler.degree = False``), kept after attaching.

    Args:
        mount: palm pose in the parent frame.
        name_prefix: prefix for every name in the spec (``"right_"`` gives ``right_index_mcp``).

    Returns:
        A new, uncompiled MjSpec.
    """
    spec = mujoco.MjSpec()
    spec.modelname = "leap_like_right"
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    palm = spec.worldbody.add_body(name=f"{name_prefix}palm", pos=mount.pos_W, quat=mount.quat_wxyz)
    half, centre = c.PALM_BOX
    palm.add_geom(
        name=f"{name_prefix}palm_box", type=mujoco.mjtGeom.mjGEOM_BOX, size=half, pos=centre,
        mass=c.PALM_MASS, rgba=(0.2, 0.2, 0.2, 1.0),
    )  # fmt: skip
    for finger in c.FINGER_NAMES:
        _add_finger(spec, palm, finger, name_prefix)
    sides = [f"{name_prefix}{f}_base" for f in ("index", "middle", "ring")]
    for i, a in enumerate(sides):
        for b in sides[i + 1 :]:
            spec.add_exclude(bodyname1=a, bodyname2=b)
    for key, pose in (("open", OPEN_POSE), ("pregrasp", PREGRASP_POSE)):
        spec.add_key(name=f"{name_prefix}{key}", qpos=pose.tolist(), ctrl=pose.tolist())
    return spec


@functools.cache
def leap_robot_model() -> mujoco.MjModel:
    """The hand alone with the palm at the world origin, so the model's world frame is {W}.

    The controller's own kinematic model (for differential IK); cached, do not modify.
    """
    return build_leap_hand(HandMount.IDENTITY).compile()


def _finger_kinematics(finger: str, index: int) -> FingerKinematics:
    mount_pos, mount_quat = c.FINGER_MOUNTS[finger]
    X_WF = from_pos_quat(mount_pos, mount_quat)
    joints = []
    for i, (pos, quat, (lo, hi)) in enumerate(c.FINGER_LINKS):
        X_PJ = from_pos_quat(pos, quat)
        if i == 0:
            X_PJ = X_WF @ X_PJ
        axis_J = np.array(_JOINT_AXIS)
        X_PJ.setflags(write=False)
        axis_J.setflags(write=False)
        joints.append(
            RevoluteJoint(
                name=f"{finger}_{c.FINGER_JOINTS[i]}", X_PJ=X_PJ, axis_J=axis_J, lower=lo, upper=hi
            )
        )
    tip_center_L = np.array(c.TIP_CENTER_L)
    tip_center_L.setflags(write=False)
    masses, coms = _link_inertials(finger)
    return FingerKinematics(
        name=finger,
        kind=FingerKind.GENERIC,
        chain=SerialChain(name=finger, joints=tuple(joints)),
        joint_indices=tuple(range(4 * index, 4 * index + 4)),
        tip_center_L=tip_center_L,
        tip_radius=c.TIP_RADIUS,
        sensor=f"{finger}_force",
        ik_solver=DlsIk(),
        link_masses_kg=masses,
        link_coms_L=coms,
    )


def _link_inertials(finger: str) -> tuple[FloatArray, FloatArray]:
    """Each link's mass and centre of mass in its frame, as MuJoCo compiles them from the
    links' geoms (robot knowledge: what the hand's CAD publishes)."""
    model = leap_robot_model()
    ids = [model.body(f"{finger}_{link}").id for link in c.LINK_NAMES]
    masses = np.array([float(model.body_mass[i]) for i in ids])
    coms = np.array([model.body_ipos[i] for i in ids], dtype=float)
    masses.setflags(write=False)
    coms.setflags(write=False)
    return masses, coms


@functools.cache
def leap_kinematics() -> HandKinematics:
    """The hand's kinematic model in {W}, from the same constants as :func:`build_leap_hand`."""
    return HandKinematics(
        name="leap_like_right",
        joint_names=c.JOINT_NAMES,
        fingers=tuple(_finger_kinematics(f, i) for i, f in enumerate(c.FINGER_NAMES)),
        servo_stiffness_nm_per_rad=c.KP,
        tip_compliance_m_per_n=TIP_COMPLIANCE_M_PER_N,
    )


GRASP_LAYOUT = GraspLayout(
    lateral_axis_B=(0.0, 1.0, 0.0),
    approach_axis_B=(0.0, 0.0, 1.0),
    fingers={
        "index": FingerOpening(lateral_offset_m=c.GRASP_LATERAL_OFFSET, approach_side=1.0),
        "middle": FingerOpening(lateral_offset_m=0.0, approach_side=1.0),
        "ring": FingerOpening(lateral_offset_m=-c.GRASP_LATERAL_OFFSET, approach_side=1.0),
        "thumb": FingerOpening(lateral_offset_m=0.0, approach_side=-1.0),
    },
    pregrasp_pose=tuple(PREGRASP_POSE.tolist()),
    center_B=c.GRASP_CENTER,
    opening_m=c.GRASP_OPENING,
)
"""How the hand opens around a grasp centre in {W}: index, middle and ring wait beyond it along
the palm's z, the thumb before it, index and ring 28 mm to either side, so the middle finger and
the thumb close on the object along z and index and ring meet its sides (the egg's 57 deg from
z, a 70 mm cup's 37 deg). The default centre, 115 mm out along the palm normal and midway
between the fingers' and the thumb's mcp axes, and the 60 mm opening fit the s3 egg and cup
with 2-6 mm between neighbouring fingers' links (2.7 mm open, 2.0 mm 4 mm into the cup)."""

DESCRIPTION: RobotDescription[HandKinematics] = RobotDescription(
    name="leap",
    summary="LEAP-like right hand, 4 identical 4-joint LEAP fingers (one opposing), kp 3 servos "
    "(s3)",
    source="MuJoCo Menagerie leap_hand/right_hand.xml (Copyright 2023 Ananye Agarwal; the "
    "LEAP Hand, Shaw, Agarwal, Pathak, RSS 2023); four identical fingers after s3's modified "
    "hand, primitives, fingertip spheres and contact settings: this project",
    licence="MIT",
    build_spec=build_leap_hand,
    base_body="palm",
    joint_names=c.JOINT_NAMES,
    actuator_names=c.ACTUATOR_NAMES,
    lower=tuple(lo for _ in c.FINGER_NAMES for _, _, (lo, _) in c.FINGER_LINKS),
    upper=tuple(hi for _ in c.FINGER_NAMES for _, _, (_, hi) in c.FINGER_LINKS),
    gains=ServoGains(kp_nm_per_rad=c.KP, damping_nms_per_rad=c.JOINT_DAMPING + c.KV),
    chains=leap_kinematics().chains,
    sensors=tuple(
        SensorMount(name=f"{f}_force", kind="fingertip-force", site=f"{f}_tip", geom=f"{f}_tip")
        for f in c.FINGER_NAMES
    ),
    open_pose=tuple(OPEN_POSE.tolist()),
    kinematics=leap_kinematics,
    grasp=GRASP_LAYOUT,
)
"""The LEAP-like hand as a registry entry (:mod:`inhand.models.registry`, name ``"leap"``).

Its fingertip-force mounts are where a 3-axis force sensor would sit (the hand world's
fingertip sensors); the s3 method itself uses only the joint encoders."""
