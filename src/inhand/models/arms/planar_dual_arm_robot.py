"""The planar dual-arm robot of paper s5 (Sec. 3, Figs. 3-4): two 2R arms with circular disc hands.

Layout (plane frame {W} = the simulator world, table plane z = 0; the arms move in the plane
z = ``PLANE_Z_M``): arm 1's shoulder at (-base_spacing/2, 0), arm 2's at (+base_spacing/2, 0),
both hinges about +z; each arm's hand body H (no joint, welded to link 2 at its end) carries the
disc hand (a cylinder of radius r0 about z) and the 6-axis F/T site ``arm<i>_ft`` at the disc
centre with H's axes (x along link 2, z up). So the site frame is the hand frame of Eq. 8 and the
sensor measures the wrench between the hand body and link 2 (MuJoCo ``force`` / ``torque``
sensors ``arm<i>_ft_force`` / ``arm<i>_ft_torque`` are on it; mind their sign, FACTS s5).
Joint vector: arm1_shoulder, arm1_elbow, arm2_shoulder, arm2_elbow; position actuators of the
same names with stiffness ``kp`` and damping ``kv`` (a joint-space impedance). The hinges are
continuous (no joint limits in the model); the kinematics take one turn, [-pi, pi].

Contacts (FACTS, "Rolling contact and wrist wrenches in MuJoCo (s5)"): the hand discs carry a
rubber-like cladding that wins every contact (priority 1): condim 3 (no rolling or torsional
friction: it would corrupt the wrench axis), friction 1.0 (>= 0.6; below that the hands slipped),
solref (0.005, 1) (stiff enough that penetration does not shrink the rolling radius, not so stiff
that it chatters). Only the hands collide: the links are visual (in the real setup they pass
above the object).

The paper gives the layout but no numbers: the lengths, masses, gains and contact settings are
this project's. The scene around the robot (table, object on planar joints, physics) is
:mod:`inhand.models.arms.planar_dual_arm_scene`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco

from inhand.checks import check_fields
from inhand.errors import ConfigError
from inhand.kinematics.planar_arm import PlanarArm
from inhand.kinematics.planar_arm_chain import planar_arm_chain
from inhand.kinematics.tip_chain import TipChain
from inhand.models.robot import RobotDescription, SensorMount, ServoGains
from inhand.models.servos import add_position_servo

__all__ = [
    "ACTUATOR_NAMES",
    "ARM_NAMES",
    "DESCRIPTION",
    "FT_FORCE_SENSORS",
    "FT_SITES",
    "FT_TORQUE_SENSORS",
    "HAND_BODIES",
    "HAND_GEOMS",
    "JOINT_NAMES",
    "OPEN_POSE",
    "PLANE_Z_M",
    "ROBOT_BASE_BODY",
    "DualArmConfig",
    "arm_chains",
    "arm_kinematics",
    "build_planar_dual_arm",
]

ARM_NAMES: tuple[str, str] = ("arm1", "arm2")
JOINT_NAMES: tuple[str, ...] = tuple(f"{a}_{j}" for a in ARM_NAMES for j in ("shoulder", "elbow"))
ACTUATOR_NAMES: tuple[str, ...] = JOINT_NAMES
ROBOT_BASE_BODY = "robot_base"
HAND_BODIES: tuple[str, str] = ("arm1_hand", "arm2_hand")
HAND_GEOMS: tuple[str, str] = ("arm1_hand_disc", "arm2_hand_disc")
FT_SITES: tuple[str, str] = ("arm1_ft", "arm2_ft")
FT_FORCE_SENSORS: tuple[str, str] = ("arm1_ft_force", "arm2_ft_force")
FT_TORQUE_SENSORS: tuple[str, str] = ("arm1_ft_torque", "arm2_ft_torque")
PLANE_Z_M = 0.05
"""Height of the motion plane above the table, m."""
OPEN_POSE: tuple[float, ...] = (2.0, -1.2, math.pi - 2.0, 1.2)
"""Both arms raised, elbows out (arm 1's negative, arm 2's positive, the IK branches of
:class:`DualArmConfig`), rad: the hands 0.33 m apart and 0.49 m out along y, clear of an object
at the arms' working point (0, 0.35)."""


@dataclass(frozen=True, kw_only=True)
class DualArmConfig:
    """The robot's numbers.

    Attributes:
        l1_m: shoulder-to-elbow length, m.
        l2_m: elbow-to-hand-centre length, m.
        base_spacing_m: distance between the two shoulders along x, m.
        hand_radius_m: disc hand radius r0, m.
        hand_half_height_m: half thickness of the disc along z, m.
        hand_mass_kg: mass of each hand body (disc + sensor flange), kg.
        link_mass_kg: mass of each link, kg.
        kp_nm_per_rad: joint stiffness of the position servos, N m/rad.
        kv_nms_per_rad: joint damping of the servos, N m s/rad.
        hand_friction: sliding friction of the rubber cladding (>= 0.6, FACTS s5).
        hand_solref: (time constant s, damping ratio) of the cladding's contacts.
        hand_solimp: (d0, dwidth, width m, midpoint, power) of the cladding's contacts.
        elbow_signs: IK branch (sign of the elbow angle) per arm; the defaults put both elbows
            outwards, away from the object.
    """

    l1_m: float = 0.3
    l2_m: float = 0.3
    base_spacing_m: float = 0.5
    hand_radius_m: float = 0.05
    hand_half_height_m: float = 0.012
    hand_mass_kg: float = 0.1
    link_mass_kg: float = 0.3
    kp_nm_per_rad: float = 60.0
    kv_nms_per_rad: float = 3.0
    hand_friction: float = 1.0
    hand_solref: tuple[float, float] = (0.005, 1.0)
    hand_solimp: tuple[float, float, float, float, float] = (0.9, 0.95, 0.001, 0.5, 2.0)
    elbow_signs: tuple[int, int] = (-1, 1)

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=(
                "l1_m",
                "l2_m",
                "base_spacing_m",
                "hand_radius_m",
                "hand_half_height_m",
                "hand_mass_kg",
                "link_mass_kg",
                "kp_nm_per_rad",
            ),
            non_negative=("kv_nms_per_rad",),
        )
        if not (math.isfinite(self.hand_friction) and 0 < self.hand_friction <= 5):
            raise ConfigError(
                f"DualArmConfig.hand_friction must be in (0, 5], got {self.hand_friction}"
            )
        if len(self.hand_solref) != 2 or not self.hand_solref[0] > 0:
            raise ConfigError(
                "DualArmConfig.hand_solref must be (timeconst > 0, dampratio), got "
                f"{self.hand_solref}"
            )
        if len(self.hand_solimp) != 5:
            raise ConfigError(f"DualArmConfig.hand_solimp needs 5 values, got {self.hand_solimp}")
        if any(s not in (-1, 1) for s in self.elbow_signs) or len(self.elbow_signs) != 2:
            raise ConfigError(
                f"DualArmConfig.elbow_signs must be two of +1/-1, got {self.elbow_signs}"
            )

    def base_W(self, arm: int) -> tuple[float, float]:
        """Shoulder position of arm 0 or 1 in {W}, m."""
        half = 0.5 * self.base_spacing_m
        return (-half, 0.0) if arm == 0 else (half, 0.0)


def arm_kinematics(config: DualArmConfig) -> tuple[PlanarArm, PlanarArm]:
    """The two arms' kinematic models (robot knowledge a controller may hold)."""
    return tuple(  # type: ignore[return-value]
        PlanarArm(
            l1_m=config.l1_m,
            l2_m=config.l2_m,
            base_W=config.base_W(i),
            elbow_sign=config.elbow_signs[i],
        )
        for i in range(2)
    )


def build_planar_dual_arm(config: DualArmConfig | None = None) -> mujoco.MjSpec:
    """The robot alone: a static base body holding both arms, with actuators and F/T sensors."""
    c = config or DualArmConfig()
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.modelname = "planar_dual_arm"
    base = spec.worldbody.add_body(name=ROBOT_BASE_BODY, pos=[0.0, 0.0, PLANE_Z_M])
    G = mujoco.mjtGeom
    for i, arm in enumerate(ARM_NAMES):
        bx, by = c.base_W(i)
        base.add_geom(
            name=f"{arm}_pedestal",
            type=G.mjGEOM_CYLINDER,
            size=[0.03, 0.01, 0.0],
            pos=[bx, by, 0.0],
            contype=0,
            conaffinity=0,
            rgba=[0.3, 0.3, 0.3, 1.0],
        )
        parent = base
        for j, (joint, length, pos) in enumerate(
            (("shoulder", c.l1_m, [bx, by, 0.0]), ("elbow", c.l2_m, [c.l1_m, 0.0, 0.0]))
        ):
            link = parent.add_body(name=f"{arm}_link{j + 1}", pos=pos)
            link.add_joint(
                name=f"{arm}_{joint}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0]
            )
            link.add_geom(
                name=f"{arm}_link{j + 1}_geom",
                type=G.mjGEOM_CAPSULE,
                size=[0.012, 0.0, 0.0],
                fromto=[0.0, 0.0, 0.0, length, 0.0, 0.0],
                mass=c.link_mass_kg,
                contype=0,
                conaffinity=0,
                rgba=[0.55, 0.6, 0.7, 1.0],
            )
            parent = link
        hand = parent.add_body(name=HAND_BODIES[i], pos=[c.l2_m, 0.0, 0.0])
        hand.add_geom(
            name=HAND_GEOMS[i],
            type=G.mjGEOM_CYLINDER,
            size=[c.hand_radius_m, c.hand_half_height_m, 0.0],
            mass=c.hand_mass_kg,
            condim=3,
            priority=1,
            friction=[c.hand_friction, 0.0, 0.0],
            solref=list(c.hand_solref),
            solimp=list(c.hand_solimp),
            rgba=[0.15, 0.15, 0.15, 1.0],
        )
        hand.add_site(name=FT_SITES[i], size=[0.005, 0.0, 0.0])
        spec.add_sensor(
            name=FT_FORCE_SENSORS[i],
            type=mujoco.mjtSensor.mjSENS_FORCE,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=FT_SITES[i],
        )
        spec.add_sensor(
            name=FT_TORQUE_SENSORS[i],
            type=mujoco.mjtSensor.mjSENS_TORQUE,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=FT_SITES[i],
        )
    for joint in JOINT_NAMES:
        add_position_servo(
            spec, joint, kp_nm_per_rad=c.kp_nm_per_rad, kv_nms_per_rad=c.kv_nms_per_rad
        )
    return spec


def arm_chains(config: DualArmConfig) -> tuple[TipChain, TipChain]:
    """Both arms as chains in the robot base frame (body ``robot_base``, in the motion plane):
    joints ``arm<i>_shoulder``, ``arm<i>_elbow``, tip the F/T site, closed-form IK."""
    arms = arm_kinematics(config)
    return tuple(  # type: ignore[return-value]
        planar_arm_chain(
            arm,
            name=ARM_NAMES[i],
            joint_names=(JOINT_NAMES[2 * i], JOINT_NAMES[2 * i + 1]),
            joint_indices=(2 * i, 2 * i + 1),
            tip_site=FT_SITES[i],
        )
        for i, arm in enumerate(arms)
    )


def _default_arms() -> tuple[PlanarArm, PlanarArm]:
    return arm_kinematics(DualArmConfig())


_DEFAULT = DualArmConfig()
DESCRIPTION: RobotDescription[tuple[PlanarArm, PlanarArm]] = RobotDescription(
    name="planar-dual-arm",
    summary="two planar 2-link arms with disc hands and wrist F/T sensors (s5)",
    source="layout from paper s5 (Sec. 3, Figs. 3-4); lengths, masses, gains, contacts: "
    "this project (the paper gives none)",
    licence="BSD-3-Clause (this project)",
    build_spec=build_planar_dual_arm,
    base_body=ROBOT_BASE_BODY,
    joint_names=JOINT_NAMES,
    actuator_names=ACTUATOR_NAMES,
    lower=tuple(v for arm in _default_arms() for v in arm.lower),
    upper=tuple(v for arm in _default_arms() for v in arm.upper),
    gains=ServoGains(
        kp_nm_per_rad=_DEFAULT.kp_nm_per_rad, damping_nms_per_rad=_DEFAULT.kv_nms_per_rad
    ),
    chains=arm_chains(_DEFAULT),
    sensors=tuple(SensorMount(name=s, kind="wrist-ft", site=s) for s in FT_SITES),
    open_pose=OPEN_POSE,
    kinematics=_default_arms,
)
"""The default planar dual arm as a registry entry (name ``"planar-dual-arm"``); the
controller-facing model is the pair of :class:`~inhand.kinematics.planar_arm.PlanarArm`."""
