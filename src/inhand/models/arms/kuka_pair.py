"""The two 7-DOF arms of paper s2 (Sec. IV, Fig. 7) as one robot: "two large fingers".

Layout (robot base frame B = body ``robot_base`` at the world origin, z up): arm 1's base at
``(-BASE_SEPARATION_M / 2, 0, 0)`` facing +x, arm 2's at ``(+BASE_SEPARATION_M / 2, 0, 0)``
turned 180 deg about z, so the two face each other across the workspace along x. Each arm is a
KUKA LBR iiwa 14 (numbers and their source: :mod:`inhand.models.arms.iiwa14`) built from
capsules with the Menagerie masses and inertias as explicit inertials (no meshes); the link
geoms are visual only (contype 0), the pads are what collides. Each flange carries s2's flat
16 x 16 tactile pad with 5 mm taxels (:func:`~inhand.models.sensor_mounts.add_tactile_pad`,
mount ``arm<i>_tactile``, its back on the flange, its face ``PAD_FACE_Z_M`` along link 7's z);
the pad's mount site ``arm<i>_tactile_site`` (face centre, link 7's orientation, z out of the
face) is the chain's tip frame T.

Joint vector: ``arm1_joint1..7``, then ``arm2_joint1..7``; a position servo of the same name on
each (stiffness ``KP``, damping ``KV``, torque clamped to the rated limit). As KUKA's joint
position control does, the arms carry their own weight (MuJoCo ``gravcomp`` 1 on every link):
the servos only see the load (a grasped object, contacts). The spec asks for the
``implicitfast`` integrator (as Menagerie's model does): with explicit Euler the servo damping
on link 7's small inertia (0.001 kg m^2) is unstable at a 2 ms step. The paper reads joint
encoders only (no joint torques) and commands joint angles through FRI at
``CONTROL_RATE_HZ``. Chains: ``arm1``, ``arm2``, each 7 revolute joints from B to link 7, tip at
the pad centre, damped least-squares position IK.

Open posture (``OPEN_POSE``, both arms the same joints): joints 1, 3, 5, 7 at 0, the shoulder
pitched forward 0.734 rad, the elbow bent 1.771 rad, the wrist turned so the pads face each other
along x, ``OPEN_SEPARATION_M`` apart at ``OPEN_HEIGHT_M``; an object of ~0.16 m between them is
grasped by moving each pad in ~0.07 m along x, the elbows staying bent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from inhand.checks import check_fields
from inhand.kinematics.chain import RevoluteJoint, SerialChain
from inhand.kinematics.dls_ik import DlsIk
from inhand.kinematics.tip_chain import TipChain
from inhand.models.arms import iiwa14
from inhand.models.robot import RobotDescription, SensorMount, ServoGains
from inhand.models.sensor_mounts import add_tactile_pad, tactile_element_names
from inhand.models.servos import add_position_servo
from inhand.spatial.rotations import quat_to_matrix

__all__ = [
    "ACTUATOR_NAMES",
    "ARM_NAMES",
    "BASE_SEPARATION_M",
    "CONTROL_RATE_HZ",
    "DESCRIPTION",
    "JOINT_NAMES",
    "LINK_NAMES",
    "OPEN_HEIGHT_M",
    "OPEN_POSE",
    "OPEN_SEPARATION_M",
    "PAD_FACE_Z_M",
    "PAD_NAMES",
    "ROBOT_BASE_BODY",
    "TIP_SITES",
    "PadFoam",
    "arm_chains",
    "build_kuka_pair",
]

ARM_NAMES: tuple[str, str] = ("arm1", "arm2")
ROBOT_BASE_BODY = "robot_base"
LINK_NAMES: tuple[tuple[str, ...], ...] = tuple(
    tuple(f"{a}_link{k}" for k in range(1, 8)) for a in ARM_NAMES
)
JOINT_NAMES: tuple[str, ...] = tuple(f"{a}_joint{k}" for a in ARM_NAMES for k in range(1, 8))
ACTUATOR_NAMES: tuple[str, ...] = JOINT_NAMES
PAD_NAMES: tuple[str, str] = ("arm1_tactile", "arm2_tactile")
TIP_SITES: tuple[str, str] = tuple(tactile_element_names(p).site for p in PAD_NAMES)  # type: ignore[assignment]

BASE_SEPARATION_M = 1.6
"""Distance between the two arm bases along x, m."""
CONTROL_RATE_HZ = 125.0
"""Joint angle read-out and command rate (KUKA FRI, s2 Sec. IV), Hz."""
PAD_THICKNESS_M = 0.005
"""Thickness of each tactile pad behind its face, m."""
PAD_FACE_Z_M = iiwa14.FLANGE_Z_M + PAD_THICKNESS_M
"""The pad's sensing face (the tip T) along link 7's z, m."""
_SHOULDER, _ELBOW = 0.734, -1.771
_WRIST = math.pi / 2 - _SHOULDER + _ELBOW  # joints 2, 4, 6 sum (signed) to a horizontal flange
_ARM: tuple[float, ...] = (0.0, _SHOULDER, 0.0, _ELBOW, 0.0, _WRIST, 0.0)
OPEN_POSE: tuple[float, ...] = _ARM + _ARM
"""Both arms, rad: joint 2 at 0.734, joint 4 at -1.771, joint 6 at pi/2 - 0.734 - 1.771 (-0.934).

Chosen with the base spacing for the s2 workspace (moves of 10 cm in x and z and rotations of
30 deg about z): over it the smallest singular value of each arm's 6 x 7 tip Jacobian stays
above 0.2 (this project's search over spacings 1.3-1.85 m and pad heights 0.3-0.6 m; wider or
higher placements came within a few cm of the elbow's reach or of the wrist singularity at
joint 6 = 0, FACTS s2)."""
OPEN_SEPARATION_M = 0.2998
"""Distance between the two pad centres in the open posture, m (FK, to 0.1 mm)."""
OPEN_HEIGHT_M = 0.3502
"""Height of the pad centres above the arm bases (z = 0 of B) in the open posture, m."""

_ARM_QUATS: tuple[tuple[float, float, float, float], ...] = (
    (1.0, 0.0, 0.0, 0.0),
    (0.0, 0.0, 0.0, 1.0),
)


def _arm_base_pos(arm: int) -> tuple[float, float, float]:
    half = 0.5 * BASE_SEPARATION_M
    return (-half, 0.0, 0.0) if arm == 0 else (half, 0.0, 0.0)


def _pose(pos: tuple[float, ...], quat: tuple[float, ...]) -> np.ndarray:
    X = np.eye(4)
    X[:3, :3] = quat_to_matrix(np.asarray(quat) / np.linalg.norm(quat))
    X[:3, 3] = pos
    return X


def build_kuka_pair(foam: PadFoam | None = None) -> mujoco.MjSpec:
    """The robot alone: both arms on ``robot_base``, servos, tactile pads, tip sites.

    Args:
        foam: the pads' passive compliance (:class:`PadFoam`), or None for pads rigid on the
            flange (the robot's kinematic model, e.g. for the IK).
    """
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.modelname = "kuka_pair"
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST  # as Menagerie's iiwa14
    base = spec.worldbody.add_body(name=ROBOT_BASE_BODY)
    for i, arm in enumerate(ARM_NAMES):
        link0 = base.add_body(
            name=f"{arm}_link0", pos=list(_arm_base_pos(i)), quat=list(_ARM_QUATS[i])
        )
        _set_inertia(link0, iiwa14.BASE_MASS_KG, iiwa14.BASE_COM_M, iiwa14.BASE_INERTIA_KGM2)
        parent = link0
        for k, link in enumerate(iiwa14.LINKS):
            _add_capsule(parent, f"{arm}_link{k}_geom", link.pos_m)
            body = parent.add_body(
                name=LINK_NAMES[i][k], pos=list(link.pos_m), quat=list(link.quat_wxyz)
            )
            _set_inertia(body, link.mass_kg, link.com_m, link.inertia_kgm2)
            body.add_joint(
                name=JOINT_NAMES[7 * i + k],
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=[0.0, 0.0, 1.0],
                range=[link.lower_rad, link.upper_rad],
                limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                armature=iiwa14.ARMATURE_KGM2,
            )
            parent = body
        _add_capsule(parent, f"{arm}_link7_geom", (0.0, 0.0, iiwa14.FLANGE_Z_M))
        carrier = _foam(parent, arm, foam) if foam is not None else parent
        add_tactile_pad(
            carrier, name=PAD_NAMES[i], pos=(0.0, 0.0, PAD_FACE_Z_M), thickness_m=PAD_THICKNESS_M
        )
    for j, joint in enumerate(JOINT_NAMES):
        add_position_servo(
            spec,
            joint,
            kp_nm_per_rad=iiwa14.KP_NM_PER_RAD,
            kv_nms_per_rad=iiwa14.KV_NMS_PER_RAD,
            torque_limit_nm=iiwa14.LINKS[j % 7].torque_limit_nm,
        )
    extra = [0.0, 0.0, 0.0] if foam is not None else []
    key = [*OPEN_POSE[:7], *extra, *OPEN_POSE[7:], *extra]
    spec.add_key(name="open", qpos=key, ctrl=list(OPEN_POSE))
    return spec


@dataclass(frozen=True, kw_only=True)
class PadFoam:
    """The sensor's foam as a passive compliance between the flange and the pad face.

    s2's pad measures through a conductive foam (Sec. II); foam shears and tilts under load, so
    two position-servoed arms squeezing a rigid object through it do not store the internal
    twist that rigid pads would (a 0.1 deg mismatch between two rigid pads about the squeeze
    axis saturated the friction at the face corners here). Modelled as three unactuated hinges
    through the face centre (about the pad normal, and the two face axes) with linear
    stiffness and damping; they are not in the robot's joint vector and no encoder reads them.
    The stiffnesses are our estimate (not from s2): a 3 mm foam of shear modulus ~0.1 MPa over
    a 6 x 6 cm contact gives ~70 N m/rad in torsion; we take softer values, since a foam's
    contact patch also slides locally.

    Attributes:
        torsion_nm_per_rad: stiffness about the pad normal, N m/rad.
        tilt_nm_per_rad: stiffness about each face axis, N m/rad.
        damping_nms_per_rad: damping of each hinge, N m s/rad.
        range_rad: travel of each hinge, rad.
    """

    torsion_nm_per_rad: float = 5.0
    tilt_nm_per_rad: float = 20.0
    damping_nms_per_rad: float = 0.05
    range_rad: float = 0.1

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=("torsion_nm_per_rad", "tilt_nm_per_rad", "damping_nms_per_rad", "range_rad"),
        )


_FOAM_ARMATURE_KGM2 = 5e-4  # keeps each hinge's period (2 pi sqrt(I / k)) well above the 2 ms step


def _foam(link7: mujoco.MjsBody, arm: str, foam: PadFoam) -> mujoco.MjsBody:
    body = link7.add_body(name=f"{arm}_foam", pos=[0.0, 0.0, PAD_FACE_Z_M])
    body.mass, body.inertia, body.explicitinertial = 1e-3, [1e-7] * 3, True
    for axis, k in (("x", foam.tilt_nm_per_rad), ("y", foam.tilt_nm_per_rad),
                    ("z", foam.torsion_nm_per_rad)):  # fmt: skip
        body.add_joint(
            name=f"{arm}_foam_{axis}",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[float(axis == "x"), float(axis == "y"), float(axis == "z")],
            stiffness=k,
            damping=foam.damping_nms_per_rad,
            armature=_FOAM_ARMATURE_KGM2,
            range=[-foam.range_rad, foam.range_rad],
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
        )
    # the pad mounts below at the face; the hinges turn about the face centre
    child = body.add_body(name=f"{arm}_foam_pad", pos=[0.0, 0.0, -PAD_FACE_Z_M])
    child.mass, child.inertia, child.explicitinertial = 1e-3, [1e-7] * 3, True
    return child


def _set_inertia(
    body: mujoco.MjsBody,
    mass_kg: float,
    com_m: tuple[float, float, float],
    inertia_kgm2: tuple[float, float, float],
) -> None:
    body.mass = mass_kg
    body.ipos = list(com_m)
    body.inertia = list(inertia_kgm2)
    body.explicitinertial = True
    body.gravcomp = 1.0


def _add_capsule(body: mujoco.MjsBody, name: str, to_m: tuple[float, float, float]) -> None:
    """A visual capsule from the body's origin to the next joint (no collisions, no mass)."""
    body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        size=[0.06, 0.0, 0.0],
        fromto=[0.0, 0.0, 0.0, *to_m],
        contype=0,
        conaffinity=0,
        density=0.0,
        mass=0.0,
        rgba=[0.95, 0.45, 0.1, 1.0],
    )


def _arm_chain(arm: int) -> TipChain:
    joints = []
    X_first = _pose(_arm_base_pos(arm), _ARM_QUATS[arm])
    for k, link in enumerate(iiwa14.LINKS):
        X_PJ = _pose(link.pos_m, link.quat_wxyz)
        joints.append(
            RevoluteJoint(
                name=JOINT_NAMES[7 * arm + k],
                X_PJ=X_first @ X_PJ if k == 0 else X_PJ,
                axis_J=np.array([0.0, 0.0, 1.0]),
                lower=link.lower_rad,
                upper=link.upper_rad,
            )
        )
    return TipChain(
        name=ARM_NAMES[arm],
        chain=SerialChain(name=ARM_NAMES[arm], joints=tuple(joints)),
        joint_indices=tuple(range(7 * arm, 7 * arm + 7)),
        tip_site=TIP_SITES[arm],
        p_LT=np.array([0.0, 0.0, PAD_FACE_Z_M]),
        solver=DlsIk(damping_m=1e-3, max_iterations=300),
    )


def arm_chains() -> tuple[TipChain, TipChain]:
    """Both arms as chains in B: joints 1..7, tip at the pad centre, DLS position IK."""
    return (_arm_chain(0), _arm_chain(1))


DESCRIPTION: RobotDescription[tuple[TipChain, TipChain]] = RobotDescription(
    name="kuka-pair",
    summary="two 7-DOF KUKA iiwa 14 arms with 16x16 tactile pads as two big fingers (s2)",
    source="layout from paper s2 (Sec. IV, Fig. 7); arm numbers: MuJoCo Menagerie "
    "kuka_iiwa_14/iiwa14.xml (from Drake's iiwa14 URDF); torque limits: KUKA LBR iiwa 14 R820 "
    "rated torques; base spacing and open posture: this project",
    licence="BSD-3-Clause (MuJoCo Menagerie / Drake)",
    build_spec=build_kuka_pair,
    base_body=ROBOT_BASE_BODY,
    joint_names=JOINT_NAMES,
    actuator_names=ACTUATOR_NAMES,
    lower=tuple(link.lower_rad for _ in ARM_NAMES for link in iiwa14.LINKS),
    upper=tuple(link.upper_rad for _ in ARM_NAMES for link in iiwa14.LINKS),
    gains=ServoGains(kp_nm_per_rad=iiwa14.KP_NM_PER_RAD, damping_nms_per_rad=iiwa14.KV_NMS_PER_RAD),
    chains=arm_chains(),
    sensors=tuple(
        SensorMount(
            name=tactile_element_names(p).sensor,
            kind="tactile-array",
            site=tactile_element_names(p).site,
            geom=tactile_element_names(p).pad_geom,
        )
        for p in PAD_NAMES
    ),
    open_pose=OPEN_POSE,
    kinematics=arm_chains,
)
"""The pair as a registry entry (name ``"kuka-pair"``); the controller-facing model is the pair
of arm chains (:class:`~inhand.kinematics.tip_chain.TipChain`, no MuJoCo)."""
