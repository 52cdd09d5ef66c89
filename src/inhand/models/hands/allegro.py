"""The Wonik Allegro V3 right hand: constants, an MjSpec builder and its kinematic description.

Kinematic and dynamic numbers (link offsets, joint axes and ranges, collision boxes, palm mass,
gains) are those published in MuJoCo Menagerie's ``wonik_allegro/right_hand.xml``
(BSD-2-Clause, Copyright DeepMind Technologies Limited); this module is written from those
numbers, no code or file was copied. The fingertips carry 12 mm hemispherical force-sensor domes
(OptoForce-like, as in s1) instead of Menagerie's capsules.

Frames: the palm frame {W} is the palm body frame (x the palm normal, y across the fingers from
ring to index, z along the fingers). Each finger's distal link frame L has its origin on the last
flexion axis; the site ``<finger>_tip`` (the force-sensor frame S) sits at the dome centre with L's
orientation. The joint vector is index j0..j3, middle j0..j3, ring j0..j3, thumb j0..j3 (16).
Joints and their position actuators share names (``index_j0`` ...).

Contacts: the tip spheres carry the contact parameters (priority 1, so they win against any
object geom): condim 4, friction 1.0, and a soft layer giving 0.6-1.0 mm penetration at 5 N
(static surface vs a 50 g body; measured at 1-2 ms steps, implicitfast). Soft contacts creep
under tangential load (~10 mm/s at |f_t|/|f_n| = 0.4): scenes should use elliptic cones and
``noslip_iterations`` >= 5, which removed the creep in our tests. With the 0.7 N m motors a
5 N pad force needs at most 0.61 N m (fingers) / 0.70 N m (thumb) over the joint ranges.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.errors import ConfigError
from inhand.kinematics.chain import RevoluteJoint, SerialChain
from inhand.kinematics.hand import FingerKind, FingerKinematics, HandKinematics
from inhand.models.hands.mount import HandMount
from inhand.models.robot import (
    FingerOpening,
    GraspLayout,
    RobotDescription,
    SensorMount,
    ServoGains,
)
from inhand.models.sensor_mounts import add_tactile_dome, tactile_element_names
from inhand.spatial.transforms import from_pos_quat

__all__ = [
    "ACTUATOR_NAMES",
    "DESCRIPTION",
    "FINGER_NAMES",
    "JOINT_NAMES",
    "OPEN_LAYOUT",
    "OPEN_POSE",
    "PREGRASP_POSE",
    "TACTILE_MOUNT_NAMES",
    "TIP_GEOM_NAMES",
    "TIP_RADIUS",
    "TIP_SITE_NAMES",
    "HandMount",
    "TactileTips",
    "allegro_kinematics",
    "allegro_robot_model",
    "build_allegro_hand",
    "tip_geom_name",
]

FloatArray = NDArray[np.float64]
Vec3 = tuple[float, float, float]

FINGER_NAMES: tuple[str, ...] = ("index", "middle", "ring", "thumb")
LINK_NAMES: tuple[str, ...] = ("base", "proximal", "medial", "distal")
JOINT_NAMES: tuple[str, ...] = tuple(f"{f}_j{i}" for f in FINGER_NAMES for i in range(4))
ACTUATOR_NAMES: tuple[str, ...] = JOINT_NAMES
TIP_GEOM_NAMES: tuple[str, ...] = tuple(f"{f}_tip" for f in FINGER_NAMES)
TIP_SITE_NAMES: tuple[str, ...] = TIP_GEOM_NAMES
TACTILE_MOUNT_NAMES: tuple[str, ...] = tuple(f"{f}_tactile" for f in FINGER_NAMES)
"""Tactile dome mount per finger (:class:`TactileTips`); its elements follow
:func:`~inhand.models.sensor_mounts.tactile_element_names` (pad geom ``<finger>_tactile_pad``)."""

TIP_RADIUS = 0.012
"""Radius of the hemispherical fingertip sensor dome, m."""
PALM_MASS = 0.4154
"""Palm mass, kg."""
LINK_DENSITY = 800.0
"""Density of the finger links' collision geoms, kg/m^3."""
JOINT_DAMPING = 1.0
"""Joint damping, N m s/rad."""
KP = 10.0
"""Position-actuator stiffness, N m/rad."""
TIP_COMPLIANCE_M_PER_N = 1.3e-4
"""Measured pad compliance of the tip dome: 0.63 mm at 5 N against a fixed surface, m/N."""
FORCE_LIMIT = 0.7
"""Actuator torque limit, N m (the real motors' stall torque)."""
TIP_FRICTION = (1.0, 0.003, 0.0001)
"""Fingertip sliding (-), torsional (m) and rolling (m) friction."""
TIP_SOLREF = (0.005, 2.0)
"""Fingertip contact time constant (s, >= 2 physics steps) and damping ratio (overdamped)."""
TIP_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
"""Fingertip impedance (d0, dwidth, width m, midpoint, power): ~1 mm penetration at 5 N."""

_R5 = math.radians(5.0) / 2.0
_FINGER_BASE_POSE: dict[str, tuple[Vec3, tuple[float, float, float, float]]] = {
    "index": ((0.0, 0.0435, -0.001542), (math.cos(_R5), -math.sin(_R5), 0.0, 0.0)),
    "middle": ((0.0, 0.0, 0.0007), (1.0, 0.0, 0.0, 0.0)),
    "ring": ((0.0, -0.0435, -0.001542), (math.cos(_R5), math.sin(_R5), 0.0, 0.0)),
    "thumb": ((-0.0182, 0.019333, -0.045987), (0.477714, -0.521334, -0.521334, -0.477714)),
}
_Y: Vec3 = (0.0, 1.0, 0.0)
_Z: Vec3 = (0.0, 0.0, 1.0)
# per link, base to distal: (position in its parent at q = 0, m (the base's: _FINGER_BASE_POSE),
# joint axis in the link frame, joint range, rad)
_FINGER_JOINTS: tuple[tuple[Vec3, Vec3, tuple[float, float]], ...] = (
    ((0.0, 0.0, 0.0), _Z, (-0.47, 0.47)),
    ((0.0, 0.0, 0.0164), _Y, (-0.196, 1.61)),
    ((0.0, 0.0, 0.054), _Y, (-0.174, 1.709)),
    ((0.0, 0.0, 0.0384), _Y, (-0.227, 1.618)),
)
_THUMB_JOINTS: tuple[tuple[Vec3, Vec3, tuple[float, float]], ...] = (
    ((0.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.263, 1.396)),
    ((-0.027, 0.005, 0.0399), _Z, (-0.105, 1.163)),
    ((0.0, 0.0, 0.0177), _Y, (-0.189, 1.644)),
    ((0.0, 0.0, 0.0514), _Y, (-0.162, 1.719)),
)
_FINGER_BOXES: tuple[tuple[Vec3, Vec3], ...] = (
    ((0.0098, 0.01375, 0.0082), (0.0, 0.0, 0.0082)),
    ((0.0098, 0.01375, 0.027), (0.0, 0.0, 0.027)),
    ((0.0098, 0.01375, 0.0192), (0.0, 0.0, 0.0192)),
)
_THUMB_BOXES: tuple[tuple[Vec3, Vec3], ...] = (
    ((0.0179, 0.017, 0.02275), (-0.0179, 0.009, 0.0145)),
    ((0.0098, 0.01375, 0.00885), (0.0, 0.0, 0.00885)),
    ((0.0098, 0.01375, 0.0257), (0.0, 0.0, 0.0257)),
)
_TIP_Z = {"finger": 0.029, "thumb": 0.043}
"""Dome centre beyond the last flexion axis along L's z, m (Menagerie's capsule end centre)."""
_DISTAL_CAPSULE_Z = {"finger": (0.009, 0.017), "thumb": (0.012, 0.031)}
"""Segment (z from, z to) of the distal link's capsule, m: its front ends at the dome centre."""
_PALM_BOX = ((0.0204, 0.0565, 0.0475), (-0.0093, 0.0, -0.0475))


def _kind(finger: str) -> str:
    return "thumb" if finger == "thumb" else "finger"


def _joints(finger: str) -> tuple[tuple[Vec3, Vec3, tuple[float, float]], ...]:
    return _THUMB_JOINTS if finger == "thumb" else _FINGER_JOINTS


OPEN_POSE: FloatArray = np.array([0.0, 0.1, 0.1, 0.1] * 3 + [0.4, 0.1, 0.1, 0.1])
"""A relaxed open hand, rad, joint-vector order."""
PREGRASP_POSE: FloatArray = np.array([0.0, 0.5, 0.5, 0.5] * 3 + [1.2, 0.3, 0.4, 0.4])
"""Fingers half-flexed with the thumb opposed, rad, joint-vector order."""
OPEN_POSE.setflags(write=False)
PREGRASP_POSE.setflags(write=False)


@dataclass(frozen=True, kw_only=True)
class TactileTips:
    """Tactile arrays on the fingertips instead of the plain force-sensor domes.

    Each distal link carries a hemispherical taxel dome
    (:func:`~inhand.models.sensor_mounts.add_tactile_dome`, mount ``<finger>_tactile``) with the
    plain dome's radius and centre and the mount frame P at the dome centre with the link
    frame's orientation (P's z, the pole, along the finger), so kinematics, the contact geometry
    and the grasp are the plain hand's. Its colliding sphere ``<finger>_tactile_pad`` replaces
    the sphere ``<finger>_tip`` with the same mass, friction, condim and priority; the site
    ``<finger>_tip`` stays.

    Attributes:
        resolution: wedge taxel grid (rows, cols); odd puts a taxel at the pole. 9 x 9 spaces
            the taxels ~4.1 mm apart on the 12 mm dome, the rim 78-88 deg from the pole.
        solref: pad contact (time constant s, damping ratio). Default: the plain dome's.
        solimp: pad impedance (dmin, dmax, width m). Default: the plain dome's, ~1 mm
            penetration at 5 N, which lights several taxels; softer settings give larger
            footprints but change the pad compliance the force loop is tuned for.
    """

    resolution: tuple[int, int] = (9, 9)
    solref: tuple[float, float] = TIP_SOLREF
    solimp: tuple[float, float, float] = (TIP_SOLIMP[0], TIP_SOLIMP[1], TIP_SOLIMP[2])

    def __post_init__(self) -> None:
        res = tuple(self.resolution)
        if len(res) != 2 or not all(isinstance(v, int) and v >= 2 for v in res):
            raise ConfigError(
                f"TactileTips.resolution must be two integers >= 2, got {self.resolution!r}"
            )
        if len(self.solref) != 2 or not all(math.isfinite(v) for v in self.solref):
            raise ConfigError(f"TactileTips.solref must be two finite numbers, got {self.solref!r}")
        d0, d1, width = (tuple(self.solimp) + (math.nan,) * 3)[:3]
        if len(self.solimp) != 3 or not (0.0 <= d0 <= d1 < 1.0 and width > 0.0):
            raise ConfigError(
                "TactileTips.solimp must be (dmin, dmax, width) with 0 <= dmin <= dmax < 1 and "
                f"width > 0 m, got {self.solimp!r}"
            )


def tip_geom_name(finger: str, *, tactile: bool = False, name_prefix: str = "") -> str:
    """The colliding fingertip geom of ``finger``: ``<finger>_tip``, or with
    :class:`TactileTips` the tactile pad ``<finger>_tactile_pad``."""
    if finger not in FINGER_NAMES:
        raise ConfigError(f"unknown finger {finger!r}; the fingers are {', '.join(FINGER_NAMES)}")
    if tactile:
        return tactile_element_names(f"{name_prefix}{finger}_tactile").pad_geom
    return f"{name_prefix}{finger}_tip"


_TIP_MASS = LINK_DENSITY * 4.0 / 3.0 * math.pi * TIP_RADIUS**3
"""Mass of the plain fingertip sphere, kg (the tactile pad gets the same)."""


def _add_tactile_tip(
    spec: mujoco.MjSpec, body: mujoco.MjsBody, name: str, tip: Vec3, tips: TactileTips
) -> None:
    names = add_tactile_dome(
        body,
        name=name,
        radius_m=TIP_RADIUS,
        resolution=tips.resolution,
        pos=tip,
        solref=tips.solref,
        solimp=tips.solimp,
        friction=TIP_FRICTION[0],
        mass_kg=_TIP_MASS,
    )
    pad = spec.geom(names.pad_geom)
    pad.condim = 4
    pad.priority = 1
    pad.friction = list(TIP_FRICTION)
    pad.rgba = [0.9, 0.9, 0.9, 1.0]
    spec.body(names.body).gravcomp = 1.0  # like every link of the hand


def _add_finger(
    spec: mujoco.MjSpec,
    palm: mujoco.MjsBody,
    finger: str,
    prefix: str,
    tactile_tips: TactileTips | None = None,
) -> None:
    kind = _kind(finger)
    boxes = _THUMB_BOXES if kind == "thumb" else _FINGER_BOXES
    base_pos, base_quat = _FINGER_BASE_POSE[finger]
    parent = palm
    for i, (pos, axis, rng) in enumerate(_joints(finger)):
        body = parent.add_body(
            name=f"{prefix}{finger}_{LINK_NAMES[i]}",
            pos=base_pos if i == 0 else pos,
            quat=base_quat if i == 0 else (1.0, 0.0, 0.0, 0.0),
            gravcomp=1.0,
        )
        joint_name = f"{prefix}{finger}_j{i}"
        body.add_joint(
            name=joint_name,
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=axis,
            range=rng,
            damping=JOINT_DAMPING,
        )
        actuator = spec.add_actuator(
            name=joint_name,
            target=joint_name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            ctrlrange=rng,
            forcerange=(-FORCE_LIMIT, FORCE_LIMIT),
        )
        actuator.set_to_position(kp=KP)
        if i < 3:
            half, centre = boxes[i]
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_BOX, size=half, pos=centre, density=LINK_DENSITY,
                rgba=(0.2, 0.2, 0.2, 1.0),
            )  # fmt: skip
        else:
            z0, z1 = _DISTAL_CAPSULE_Z[kind]
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                size=(TIP_RADIUS, (z1 - z0) / 2.0, 0.0),
                pos=(0.0, 0.0, (z0 + z1) / 2.0),
                density=LINK_DENSITY,
                rgba=(0.2, 0.2, 0.2, 1.0),
            )
            tip = (0.0, 0.0, _TIP_Z[kind])
            if tactile_tips is not None:
                _add_tactile_tip(spec, body, f"{prefix}{finger}_tactile", tip, tactile_tips)
            else:
                body.add_geom(
                    name=f"{prefix}{finger}_tip",
                    type=mujoco.mjtGeom.mjGEOM_SPHERE,
                    size=(TIP_RADIUS, 0.0, 0.0),
                    pos=tip,
                    density=LINK_DENSITY,
                    rgba=(0.9, 0.9, 0.9, 1.0),
                    condim=4,
                    priority=1,
                    friction=TIP_FRICTION,
                    solref=TIP_SOLREF,
                    solimp=TIP_SOLIMP,
                )
            body.add_site(name=f"{prefix}{finger}_tip", pos=tip, size=(0.002, 0.0, 0.0))
        if i > 0:
            spec.add_exclude(bodyname1=parent.name, bodyname2=body.name)
        parent = body


def build_allegro_hand(
    mount: HandMount = HandMount.PALM_UP,
    *,
    name_prefix: str = "",
    tactile_tips: TactileTips | None = None,
) -> mujoco.MjSpec:
    """The Allegro right hand alone, its palm fixed to the world at ``mount``.

    The spec compiles alone (16 hinge joints, 16 position actuators, keyframes ``open`` and
    ``pregrasp``). To put it into a scene, either attach the whole spec into a frame::

        frame = scene.worldbody.add_frame(pos=..., quat=...)
        scene.attach(build_allegro_hand(HandMount.IDENTITY), frame=frame, prefix="right_")

    or attach its palm body (``frame.attach_body(hand.body("palm"), "right_", "")``). Both carry
    the joints, actuators, contact excludes and keyframes with the prefix; a spec can be attached
    only once. The angles are radians (``compiler.degree = False``), kept after attaching.

    Args:
        mount: palm pose in the parent frame.
        name_prefix: prefix for every name in the spec (``"right_"`` gives ``right_index_j0``).
        tactile_tips: None (default): plain force-sensor domes (geoms ``<finger>_tip``); else
            taxel domes of the same shape (:class:`TactileTips`, geoms from
            :func:`tip_geom_name`).

    Returns:
        A new, uncompiled MjSpec.
    """
    spec = mujoco.MjSpec()
    spec.modelname = "allegro_right"
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    palm = spec.worldbody.add_body(name=f"{name_prefix}palm", pos=mount.pos_W, quat=mount.quat_wxyz)
    half, centre = _PALM_BOX
    palm.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX, size=half, pos=centre, mass=PALM_MASS,
        rgba=(0.2, 0.2, 0.2, 1.0),
    )  # fmt: skip
    for finger in FINGER_NAMES:
        _add_finger(spec, palm, finger, name_prefix, tactile_tips)
        spec.add_exclude(bodyname1=palm.name, bodyname2=f"{name_prefix}{finger}_base")
    spec.add_exclude(bodyname1=palm.name, bodyname2=f"{name_prefix}thumb_proximal")
    for key, pose in (("open", OPEN_POSE), ("pregrasp", PREGRASP_POSE)):
        spec.add_key(name=f"{name_prefix}{key}", qpos=pose.tolist(), ctrl=pose.tolist())
    return spec


@functools.cache
def allegro_robot_model() -> mujoco.MjModel:
    """The hand alone with the palm at the world origin, so the model's world frame is {W}.

    This is the controller's own kinematic model (for differential IK); cached, do not modify.
    """
    return build_allegro_hand(HandMount.IDENTITY).compile()


def _finger_kinematics(finger: str, index: int) -> FingerKinematics:
    base_pos, base_quat = _FINGER_BASE_POSE[finger]
    joints = []
    for i, (pos, axis, (lo, hi)) in enumerate(_joints(finger)):
        X_PJ = from_pos_quat(base_pos, base_quat) if i == 0 else from_pos_quat(pos, (1, 0, 0, 0))
        axis_J = np.array(axis, dtype=float)
        X_PJ.setflags(write=False)
        axis_J.setflags(write=False)
        joints.append(
            RevoluteJoint(name=f"{finger}_j{i}", X_PJ=X_PJ, axis_J=axis_J, lower=lo, upper=hi)
        )
    tip_center_L = np.array([0.0, 0.0, _TIP_Z[_kind(finger)]])
    tip_center_L.setflags(write=False)
    return FingerKinematics(
        name=finger,
        kind=FingerKind.THUMB if finger == "thumb" else FingerKind.FINGER,
        chain=SerialChain(name=finger, joints=tuple(joints)),
        joint_indices=tuple(range(4 * index, 4 * index + 4)),
        tip_center_L=tip_center_L,
        tip_radius=TIP_RADIUS,
        sensor=f"{finger}_force",
    )


@functools.cache
def allegro_kinematics() -> HandKinematics:
    """The hand's kinematic model in {W}, from the same constants as :func:`build_allegro_hand`."""
    return HandKinematics(
        name="allegro_right",
        joint_names=JOINT_NAMES,
        fingers=tuple(_finger_kinematics(f, i) for i, f in enumerate(FINGER_NAMES)),
        servo_stiffness_nm_per_rad=KP,
        tip_compliance_m_per_n=TIP_COMPLIANCE_M_PER_N,
    )


OPEN_LAYOUT = GraspLayout(
    lateral_axis_B=(0.0, 1.0, 0.0),
    approach_axis_B=(0.0, 0.0, 1.0),
    fingers={
        "index": FingerOpening(lateral_offset_m=0.025, approach_side=1.0),
        "middle": FingerOpening(lateral_offset_m=0.0, approach_side=1.0),
        "ring": FingerOpening(lateral_offset_m=-0.025, approach_side=1.0),
        "thumb": FingerOpening(lateral_offset_m=0.0, approach_side=-1.0),
    },
    pregrasp_pose=tuple(PREGRASP_POSE.tolist()),
    center_B=(0.08, 0.01, 0.025),
    opening_m=0.065,
)
"""How the hand opens around a grasp centre in {W}: the fingers wait beyond it along the palm's
z (towards the fingertips), the thumb before it, each offset along the palm's y (index 25 mm to
the index side, ring 25 mm to the ring side), so each closes roughly along z against the others;
the posture is solved from PREGRASP_POSE (fingers half flexed, thumb opposed). The default
centre, 80 mm out along the palm normal, and the 65 mm opening are the reorient trials'."""

DESCRIPTION: RobotDescription[HandKinematics] = RobotDescription(
    name="allegro",
    summary="Wonik Allegro V3 right hand, 4 fingers of 4 joints, fingertip 3-axis force (s1)",
    source="MuJoCo Menagerie wonik_allegro/right_hand.xml (DeepMind Technologies Limited); "
    "12 mm force-sensor domes and contact settings: this project",
    licence="BSD-2-Clause",
    build_spec=build_allegro_hand,
    base_body="palm",
    joint_names=JOINT_NAMES,
    actuator_names=ACTUATOR_NAMES,
    lower=tuple(lo for f in FINGER_NAMES for _, _, (lo, _) in _joints(f)),
    upper=tuple(hi for f in FINGER_NAMES for _, _, (_, hi) in _joints(f)),
    gains=ServoGains(kp_nm_per_rad=KP, damping_nms_per_rad=JOINT_DAMPING),
    chains=allegro_kinematics().chains,
    sensors=tuple(
        SensorMount(name=f"{f}_force", kind="fingertip-force", site=f"{f}_tip", geom=f"{f}_tip")
        for f in FINGER_NAMES
    ),
    open_pose=tuple(OPEN_POSE.tolist()),
    kinematics=allegro_kinematics,
    grasp=OPEN_LAYOUT,
)
"""The Allegro hand as a registry entry (:mod:`inhand.models.registry`, name ``"allegro"``)."""
