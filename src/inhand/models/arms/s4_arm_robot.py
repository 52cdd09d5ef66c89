"""The s4 robot (Sec. IV, Figs. 1, 5-6): a 3-DOF arm carrying two 3-DOF fingers with optical
three-axis domes on their tips; an MjSpec builder and its registered description.

Frames. The base body ``s4_base`` is the paper's workspace frame 0 =: B, placed in the world with
y_B up (gravity along -y_B) and x_B along the world's x, so "grasp along x, lift along y, move
forward along z" (Sec. VI) read as in the paper. The arm is Table 1 in Craig's DH convention
(:mod:`inhand.kinematics.s4_arm`): body ``arm_link1`` turns theta1 about y_B, ``arm_link2``
theta2 and ``arm_link3`` theta3 about the hand's z; the hand body ``hand`` (frame h, no joint)
sits l2 beyond the elbow. Each finger's base frame F is fixed in h: x_F = x_h (along the forearm),
the flexion axes z_F = -y_h (finger 1) or +y_h (finger 2), so both fingers flex toward each other
across z_h; they stand w apart along z_h. Finger joints: ``f<k>_j1`` about y_F, ``f<k>_j2`` and
``f<k>_j3`` about z (:mod:`inhand.kinematics.s4_finger`, Eq. 15). The dome (pad, skin, tactile
sensor, site ``f<k>_dome_site``; :func:`~inhand.models.sensor_domes.add_optical_dome`) sits at
the end of l4, its axis z_S along x_3 (Eq. 16).

Joint vector: arm_j1..3, f1_j1..3, f2_j1..3 (9); position actuators of the same names. Servos:
DC motors with harmonic drives (arm) and micro AC servos with harmonic gears (fingers): stiff
position loops, kp 300 / 20 N m/rad; the links are gravity-compensated (``gravcomp``), as the
real controllers hold their own weight. Only the domes collide.

s4 prints the arm's structure and no dimension: every length, mass and gain here is this
project's choice (stated at each constant).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.kinematics.chain import RevoluteJoint, SerialChain
from inhand.kinematics.dls_ik import DlsIk
from inhand.kinematics.s4_arm import S4ArmGeometry, arm_ik, arm_position
from inhand.kinematics.s4_finger import S4FingerGeometry
from inhand.kinematics.s4_robot import S4Kinematics, finger_base_pose_h
from inhand.kinematics.tip_chain import IkResult, TipChain
from inhand.models.robot import RobotDescription, SensorMount, ServoGains
from inhand.models.sensor_domes import DomeGeometry, add_optical_dome, dome_names
from inhand.models.servos import add_position_servo

__all__ = [
    "ARM_JOINTS",
    "BASE_BODY",
    "DESCRIPTION",
    "DOME_PREFIXES",
    "FINGERS",
    "FINGER_JOINTS",
    "HAND_BODY",
    "JOINT_NAMES",
    "OPEN_POSE",
    "S4RobotGeometry",
    "build_s4_robot",
    "s4_chains",
    "s4_kinematics",
]

FloatArray = NDArray[np.float64]

BASE_BODY, HAND_BODY = "s4_base", "hand"
FINGERS: tuple[str, str] = ("f1", "f2")
ARM_JOINTS: tuple[str, str, str] = ("arm_j1", "arm_j2", "arm_j3")
FINGER_JOINTS: dict[str, tuple[str, str, str]] = {
    f: (f"{f}_j1", f"{f}_j2", f"{f}_j3") for f in FINGERS
}
JOINT_NAMES: tuple[str, ...] = ARM_JOINTS + FINGER_JOINTS["f1"] + FINGER_JOINTS["f2"]
DOME_PREFIXES: dict[str, str] = {f: f"{f}_dome_" for f in FINGERS}

_DEG = math.pi / 180.0
_JOINT_DAMPING = 0.01
"""Every joint's own damping (bearing and gear), N m s/rad."""
_ARM_RANGE = ((-90 * _DEG, 90 * _DEG), (-90 * _DEG, 90 * _DEG), (-160 * _DEG, 0.0))
_FINGER_RANGE = ((-30 * _DEG, 30 * _DEG), (-45 * _DEG, 90 * _DEG), (0.0, 135 * _DEG))
OPEN_POSE: tuple[float, ...] = (0.0, 0.0, -90 * _DEG) + (0.0, 0.0, 90 * _DEG) * 2
"""Upper arm level along -z_B, forearm hanging down (the hand frame's x down, z_h along x_B);
both fingers' last links level, pointing at each other across the grasp axis x_B."""


@dataclass(frozen=True, kw_only=True)
class S4RobotGeometry:
    """The robot's numbers (all this project's: s4 gives none).

    Attributes:
        arm: the arm's link lengths and IK branch.
        finger: each finger's link lengths (both fingers alike).
        finger_offset_m: finger base F below the hand frame's origin along x_h, m.
        finger_spacing_m: distance between the two finger bases along z_h, m.
        dome: the dome on each fingertip (its radius, taxels, contact).
        base_pos_W: the base frame B's origin in the world, m.
        arm_kp / finger_kp: servo stiffness, N m/rad.
        arm_kv / finger_kv: servo damping, N m s/rad.
        arm_link_mass_kg / finger_link_mass_kg: mass of each link, kg.
    """

    arm: S4ArmGeometry = field(default_factory=S4ArmGeometry)
    finger: S4FingerGeometry = field(default_factory=S4FingerGeometry)
    finger_offset_m: float = 0.02
    finger_spacing_m: float = 0.16
    dome: DomeGeometry = field(default_factory=DomeGeometry)
    base_pos_W: tuple[float, float, float] = (0.0, 0.25, 0.6)
    arm_kp: float = 300.0
    arm_kv: float = 10.0
    finger_kp: float = 20.0
    finger_kv: float = 0.2
    arm_link_mass_kg: float = 0.5
    finger_link_mass_kg: float = 0.02


def _quat_x(angle: float) -> list[float]:
    return [math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0]


def _quat_z(angle: float) -> list[float]:
    return [math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)]


def _visual_capsule(body: mujoco.MjsBody, length: float, radius: float, mass: float) -> None:
    body.add_geom(
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0.0, 0.0, 0.0, length, 0.0, 0.0],
        size=[radius, 0.0, 0.0],
        mass=mass,
        contype=0,
        conaffinity=0,
        rgba=[0.3, 0.3, 0.35, 1.0],
    )


def _hinge(body: mujoco.MjsBody, name: str, axis: tuple[float, float, float], rng: tuple) -> None:
    body.add_joint(
        name=name,
        type=mujoco.mjtJoint.mjJNT_HINGE,
        axis=list(axis),
        range=list(rng),
        damping=_JOINT_DAMPING,
    )


def _add_finger(
    spec: mujoco.MjSpec, hand: mujoco.MjsBody, finger: str, side: float, geo: S4RobotGeometry
) -> None:
    """Finger ``finger`` on the hand; side -1: at -z_h, flexing toward +z_h (finger 1)."""
    fg = geo.finger
    m = geo.finger_link_mass_kg
    # F: x_F = x_h, z_F = side * y_h -> Rx(-side * 90 deg) (side -1: Rx(+90), F's y = z_h)
    base = hand.add_body(
        name=f"{finger}_base",
        pos=[geo.finger_offset_m, 0.0, side * geo.finger_spacing_m / 2],
        quat=_quat_x(-side * math.pi / 2),
    )
    j1, j2, j3 = FINGER_JOINTS[finger]
    link1 = base.add_body(name=f"{finger}_link1", gravcomp=1.0)
    _hinge(link1, j1, (0.0, 1.0, 0.0), _FINGER_RANGE[0])
    _visual_capsule(link1, fg.l2_m, 0.007, m)
    link2 = link1.add_body(name=f"{finger}_link2", pos=[fg.l2_m, 0.0, 0.0], gravcomp=1.0)
    _hinge(link2, j2, (0.0, 0.0, 1.0), _FINGER_RANGE[1])
    _visual_capsule(link2, fg.l3_m, 0.007, m)
    link3 = link2.add_body(name=f"{finger}_link3", pos=[fg.l3_m, 0.0, 0.0], gravcomp=1.0)
    _hinge(link3, j3, (0.0, 0.0, 1.0), _FINGER_RANGE[2])
    _visual_capsule(link3, fg.l4_m - geo.dome.radius_m, 0.007, m)
    link3.add_site(name=f"{finger}_tip", pos=[fg.l4_m, 0.0, 0.0], size=[0.002, 0, 0])
    # Eq. 16: S = frame 3 turned 90 deg about y (z_S = x_3)
    add_optical_dome(
        spec,
        link3,
        prefix=DOME_PREFIXES[finger],
        geometry=geo.dome,
        pos=(fg.l4_m, 0.0, 0.0),
        quat=(math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0),
    )
    for j in (j1, j2, j3):
        add_position_servo(spec, j, kp_nm_per_rad=geo.finger_kp, kv_nms_per_rad=geo.finger_kv)


def build_s4_robot(geo: S4RobotGeometry | None = None) -> mujoco.MjSpec:
    """The s4 arm with its two dome fingers, base fixed in the world (module docstring).

    Returns:
        A new, uncompiled MjSpec (radians; keyframe ``open`` = :data:`OPEN_POSE`).
    """
    g = geo or S4RobotGeometry()
    spec = mujoco.MjSpec()
    spec.modelname = "s4_arm"
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    # B in the world: Rx(+90 deg) maps y_B to the world's z (up)
    base = spec.worldbody.add_body(
        name=BASE_BODY, pos=list(g.base_pos_W), quat=_quat_x(math.pi / 2)
    )
    base.add_geom(
        type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.03, 0, 0], contype=0, conaffinity=0,
        rgba=[0.2, 0.2, 0.2, 1.0],
    )  # fmt: skip
    # Table 1, Craig's DH: row i = Rx(alpha_{i}) Tx(a_i) Rz(theta_i)
    q1 = _quat_x(math.pi / 2)
    rz = _quat_z(-math.pi / 2)
    link1 = base.add_body(name="arm_link1", quat=_mul(q1, rz), gravcomp=1.0)
    _hinge(link1, ARM_JOINTS[0], (0.0, 0.0, 1.0), _ARM_RANGE[0])
    link1.add_geom(
        type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.03, 0, 0], mass=g.arm_link_mass_kg,
        contype=0, conaffinity=0, rgba=[0.3, 0.3, 0.35, 1.0],
    )  # fmt: skip
    link2 = link1.add_body(name="arm_link2", quat=_quat_x(-math.pi / 2), gravcomp=1.0)
    _hinge(link2, ARM_JOINTS[1], (0.0, 0.0, 1.0), _ARM_RANGE[1])
    _visual_capsule(link2, g.arm.l1_m, 0.025, g.arm_link_mass_kg)
    link3 = link2.add_body(name="arm_link3", pos=[g.arm.l1_m, 0.0, 0.0], gravcomp=1.0)
    _hinge(link3, ARM_JOINTS[2], (0.0, 0.0, 1.0), _ARM_RANGE[2])
    _visual_capsule(link3, g.arm.l2_m, 0.02, g.arm_link_mass_kg)
    hand = link3.add_body(name=HAND_BODY, pos=[g.arm.l2_m, 0.0, 0.0], gravcomp=1.0)
    hand.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01, 0.02, g.finger_spacing_m / 2 + 0.01],
        mass=0.1, contype=0, conaffinity=0, rgba=[0.3, 0.3, 0.35, 1.0],
    )  # fmt: skip
    hand.add_site(name="hand_site", size=[0.003, 0, 0])
    for j in ARM_JOINTS:
        add_position_servo(spec, j, kp_nm_per_rad=g.arm_kp, kv_nms_per_rad=g.arm_kv)
    _add_finger(spec, hand, "f1", -1.0, g)
    _add_finger(spec, hand, "f2", 1.0, g)
    spec.add_key(name="open", qpos=list(OPEN_POSE), ctrl=list(OPEN_POSE))
    return spec


def _mul(a: list[float], b: list[float]) -> list[float]:
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    return [float(v) for v in out]


@functools.cache
def _dh_chains(geo: S4RobotGeometry) -> dict[str, SerialChain]:
    """The arm and finger chains as SerialChains from B (for the registry's generic chains)."""
    model = build_s4_robot(geo).compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    chains: dict[str, SerialChain] = {}

    def pose_W(body: int) -> FloatArray:
        X = np.eye(4)
        X[:3, :3] = data.xmat[body].reshape(3, 3)
        X[:3, 3] = data.xpos[body]
        return X

    def joints_of(names: tuple[str, ...]) -> tuple[RevoluteJoint, ...]:
        out, prev = [], model.body(BASE_BODY).id
        for n in names:  # at qpos0 (every hinge at 0) the world poses give the fixed offsets
            j = model.joint(n)
            body = int(j.bodyid[0])
            X_PJ = np.linalg.inv(pose_W(prev)) @ pose_W(body)
            lo, hi = (float(v) for v in model.jnt_range[j.id])
            axis = np.asarray(j.axis, dtype=float)
            out.append(RevoluteJoint(name=n, X_PJ=X_PJ, axis_J=axis, lower=lo, upper=hi))
            prev = body
        return tuple(out)

    chains["arm"] = SerialChain(name="arm", joints=joints_of(ARM_JOINTS))
    for f in FINGERS:
        chains[f] = SerialChain(name=f, joints=joints_of(ARM_JOINTS + FINGER_JOINTS[f]))
    return chains


class _ArmClosedForm:
    """The registry's IK for the arm chain: Eqs. 5-13 (closed form) on each of the four branches
    (elbow sign, reach sign); the one inside the limits nearest the start wins."""

    def __init__(self, geo: S4ArmGeometry) -> None:
        self.geo = geo

    def __call__(
        self, chain: SerialChain, p_L: FloatArray, p_B_target: FloatArray, q0: FloatArray
    ) -> IkResult:
        best: IkResult | None = None
        best_key = (math.inf, math.inf)
        for elbow in (-1, 1):
            geo = S4ArmGeometry(l1_m=self.geo.l1_m, l2_m=self.geo.l2_m, elbow_sign=elbow)
            for reach in (1, -1):
                sol = arm_ik(geo, p_B_target, theta1_hint=float(q0[0]), reach_sign=reach)
                q = np.clip(np.array(sol.q), chain.lower, chain.upper)
                err = math.dist(arm_position(geo, q), tuple(p_B_target))
                key = (err, float(np.linalg.norm(q - q0)))
                if key < best_key:
                    best_key = key
                    best = IkResult(
                        q=q, reachable=sol.reachable and err < 1e-9, position_error_m=err
                    )
        assert best is not None
        return best


def s4_chains(geo: S4RobotGeometry | None = None) -> tuple[TipChain, ...]:
    """The registry's chains: ``arm`` (B -> hand, closed-form IK) and ``f1`` / ``f2`` (B -> dome
    centre through the arm's joints, damped least squares; the site ``<finger>_tip`` there has
    frame 3's orientation, the dome's site S is turned by Eq. 16)."""
    g = geo or S4RobotGeometry()
    dh = _dh_chains(g)
    out = [
        TipChain(
            name="arm", chain=dh["arm"], joint_indices=(0, 1, 2), tip_site="hand_site",
            p_LT=np.array([g.arm.l2_m, 0.0, 0.0]), solver=_ArmClosedForm(g.arm),
        )
    ]  # fmt: skip
    for k, f in enumerate(FINGERS):
        out.append(
            TipChain(
                name=f,
                chain=dh[f],
                joint_indices=(0, 1, 2, 3 + 3 * k, 4 + 3 * k, 5 + 3 * k),
                tip_site=f"{f}_tip",
                p_LT=np.array([g.finger.l4_m, 0.0, 0.0]),
                solver=DlsIk(),
            )
        )
    return tuple(out)


def s4_kinematics(geo: S4RobotGeometry | None = None) -> S4Kinematics:
    """The controller-facing model of the robot (no MuJoCo)."""
    g = geo or S4RobotGeometry()
    lower = [r[0] for r in _ARM_RANGE] + [r[0] for r in _FINGER_RANGE] * 2
    upper = [r[1] for r in _ARM_RANGE] + [r[1] for r in _FINGER_RANGE] * 2
    return S4Kinematics(
        arm=g.arm,
        finger=g.finger,
        X_hF={
            f: finger_base_pose_h(side, g.finger_offset_m, g.finger_spacing_m)
            for f, side in zip(FINGERS, (-1.0, 1.0), strict=True)
        },
        lower=np.array(lower),
        upper=np.array(upper),
    )


_DEFAULT = S4RobotGeometry()

DESCRIPTION: RobotDescription[S4Kinematics] = RobotDescription(
    name="s4-arm",
    summary="3-DOF arm with two 3-DOF fingers and optical three-axis domes (s4)",
    source="structure from paper s4 (Sec. IV, Table 1, Eqs. 3-16); lengths, masses, gains, "
    "contacts: this project (the paper gives none)",
    licence="BSD-3-Clause (this project)",
    build_spec=build_s4_robot,
    base_body=BASE_BODY,
    joint_names=JOINT_NAMES,
    actuator_names=JOINT_NAMES,
    lower=tuple(s4_kinematics().lower),
    upper=tuple(s4_kinematics().upper),
    gains=tuple(
        ServoGains(kp_nm_per_rad=kp, damping_nms_per_rad=kv + _JOINT_DAMPING)
        for kp, kv in [(_DEFAULT.arm_kp, _DEFAULT.arm_kv)] * 3
        + [(_DEFAULT.finger_kp, _DEFAULT.finger_kv)] * 6
    ),
    chains=s4_chains(_DEFAULT),
    sensors=tuple(
        SensorMount(
            name=f"{f}_dome",
            kind="optical-dome",
            site=dome_names(DOME_PREFIXES[f]).site,
            geom=dome_names(DOME_PREFIXES[f]).pad_geom,
        )
        for f in FINGERS
    ),
    open_pose=OPEN_POSE,
    kinematics=s4_kinematics,
)
"""The s4 robot as a registry entry (name ``"s4-arm"``); the controller-facing model is
:class:`~inhand.kinematics.s4_robot.S4Kinematics`. Gains per joint: the arm's three drives,
then the fingers' six servos."""
