"""The planar dual-arm robot of paper s5 (Sec. 3, Figs. 3-4): two 2R arms with circular disc hands.

Layout (plane frame {W} = the simulator world, table plane z = 0; the arms move in the plane
z = ``PLANE_Z_M``): arm 1's shoulder at (-base_spacing/2, 0), arm 2's at (+base_spacing/2, 0),
both hinges about +z; each arm's hand body H (no joint, welded to link 2 at its end) carries the
disc hand (a cylinder of radius r0 about z) and the 6-axis F/T site ``arm<i>_ft`` at the disc
centre with H's axes (x along link 2, z up). So the site frame is the hand frame of Eq. 8 and the
sensor measures the wrench between the hand body and link 2 (MuJoCo ``force`` / ``torque``
sensors ``arm<i>_ft_force`` / ``arm<i>_ft_torque`` are on it; mind their sign, FACTS s5).
Joint vector: arm1_shoulder, arm1_elbow, arm2_shoulder, arm2_elbow; position actuators of the
same names with stiffness ``kp`` and damping ``kv`` (a joint-space impedance).

Gravity points into the table (-z), so the plane motion is free of gravity. The object rides on
planar joints (slide x, slide y, hinge yaw) just above the table; the table's friction is low and
is modelled as Coulomb friction loss on those joints (``mu_table m g`` on each slide, ``mu_table
m g r_eq`` on the yaw, r_eq a third of the object's half-diagonal: an approximation of the
friction torque of a uniformly supported slab).

Contacts (FACTS, "Rolling contact and wrist wrenches in MuJoCo (s5)"): the hand discs carry a
rubber-like cladding that wins every contact (priority 1): condim 3 (no rolling or torsional
friction: it would corrupt the wrench axis), friction 1.0 (>= 0.6; below that the hands slipped),
solref (0.005, 1) (stiff enough that penetration does not shrink the rolling radius, not so stiff
that it chatters). Scenes use elliptic cones, impratio 10 and 10 noslip iterations
(:data:`DUAL_ARM_PHYSICS`), the settings under which a disc rolls without creeping. Only the hands
and the object collide: the links are visual (in the real setup they pass above the object).

The default object is the paper's rectangle a1..a4 (Fig. 4; the paper gives no dimensions: we
choose 80 x 160 x 30 mm, 0.2 kg, friction 1.0): object frame {3} at its centre, x from side a1a2
(facing hand 1) to side a3a4 (facing hand 2), y along those sides, so a1 = (-w/2, -l/2),
a2 = (-w/2, l/2), a3 = (w/2, l/2), a4 = (w/2, -l/2). Other convex polygons come from
:func:`polygon_prism` (an extruded convex hull through :class:`inhand.models.objects.ObjectSpec`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from inhand.errors import ConfigError, ModelError
from inhand.kinematics.planar_arm import PlanarArm
from inhand.models.objects import ObjectSpec
from inhand.models.scene import PhysicsOptions

__all__ = [
    "ACTUATOR_NAMES",
    "ARM_NAMES",
    "DUAL_ARM_PHYSICS",
    "FT_FORCE_SENSORS",
    "FT_SITES",
    "FT_TORQUE_SENSORS",
    "HAND_BODIES",
    "HAND_GEOMS",
    "JOINT_NAMES",
    "OBJECT_BODY",
    "OBJECT_GEOM",
    "OBJECT_JOINTS",
    "PLANE_Z_M",
    "ROBOT_BASE_BODY",
    "DualArmConfig",
    "add_planar_object",
    "arm_kinematics",
    "build_dual_arm_scene",
    "build_planar_dual_arm",
    "polygon_prism",
    "rectangle_object",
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
OBJECT_BODY = "object"
OBJECT_GEOM = "object_geom"
OBJECT_JOINTS: tuple[str, str, str] = ("object_x", "object_y", "object_yaw")
PLANE_Z_M = 0.05
"""Height of the motion plane above the table, m."""
_GRAVITY = 9.81

DUAL_ARM_PHYSICS = PhysicsOptions(timestep=0.001, impratio=10.0, noslip_iterations=10)
"""Physics of the dual-arm scenes: 1 ms steps, implicitfast, elliptic cones, impratio 10, 10
noslip iterations (FACTS s5: 0.002 mm creep in 8 s under a 1 N sideways load)."""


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
        positive = (
            "l1_m",
            "l2_m",
            "base_spacing_m",
            "hand_radius_m",
            "hand_half_height_m",
            "hand_mass_kg",
            "link_mass_kg",
            "kp_nm_per_rad",
        )
        for name in positive:
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"DualArmConfig.{name} must be finite and > 0, got {v!r}")
        if not (math.isfinite(self.kv_nms_per_rad) and self.kv_nms_per_rad >= 0):
            raise ConfigError(
                f"DualArmConfig.kv_nms_per_rad must be >= 0, got {self.kv_nms_per_rad}"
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
        act = spec.add_actuator(name=joint, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        gain = np.zeros(len(act.gainprm))
        gain[0] = c.kp_nm_per_rad
        bias = np.zeros(len(act.biasprm))
        bias[1], bias[2] = -c.kp_nm_per_rad, -c.kv_nms_per_rad
        act.gainprm = gain
        act.biasprm = bias
    return spec


def rectangle_object(
    *,
    width_m: float = 0.08,
    length_m: float = 0.16,
    thickness_m: float = 0.03,
    mass_kg: float = 0.2,
    friction: float = 1.0,
) -> ObjectSpec:
    """The paper's rectangle a1..a4 (Fig. 4) as a box: ``width_m`` between the sides the hands
    touch (a1a2 and a3a4, along object x), ``length_m`` along them (object y)."""
    return ObjectSpec(
        name="rectangle",
        shape="box",
        size=(0.5 * width_m, 0.5 * length_m, 0.5 * thickness_m),
        mass=mass_kg,
        friction=friction,
    )


def polygon_prism(
    name: str,
    vertices_xy: Sequence[Sequence[float]],
    *,
    thickness_m: float = 0.03,
    mass_kg: float = 0.2,
    friction: float = 1.0,
) -> ObjectSpec:
    """A convex polygon (vertices in the object's x-y plane, m) extruded along z by
    ``thickness_m``, as a convex-hull ObjectSpec."""
    v = np.asarray(vertices_xy, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3 or not np.all(np.isfinite(v)):
        raise ConfigError(f"vertices_xy must be >= 3 finite (x, y) points, m, got {vertices_xy!r}")
    h = 0.5 * thickness_m
    verts = tuple((float(x), float(y), z) for z in (-h, h) for x, y in v)
    return ObjectSpec(name=name, shape="hull", vertices=verts, mass=mass_kg, friction=friction)


def add_planar_object(
    spec: mujoco.MjSpec,
    obj: ObjectSpec,
    *,
    pose_W: Sequence[float],
    table_friction: float = 0.02,
) -> mujoco.MjsBody:
    """Add ``obj`` on planar joints (x, y, yaw) in the motion plane at ``pose_W`` = [x, y, theta].

    The joints start at zero at ``pose_W``, so the object pose is pose_W + (qx, qy, qyaw).
    Table friction (coefficient ``table_friction``) is friction loss on the joints (module doc).
    """
    pose = np.asarray(pose_W, dtype=float)
    if pose.shape != (3,) or not np.all(np.isfinite(pose)):
        raise ConfigError(f"pose_W must be 3 finite numbers [x m, y m, theta rad], got {pose_W!r}")
    if not (math.isfinite(table_friction) and 0 <= table_friction <= 1):
        raise ConfigError(f"table_friction must be in [0, 1], got {table_friction!r}")
    if spec.body(OBJECT_BODY) is not None:
        raise ModelError(f"the spec already has a body named {OBJECT_BODY!r}")
    half = 0.5 * pose[2]
    body = spec.worldbody.add_body(
        name=OBJECT_BODY,
        pos=[pose[0], pose[1], PLANE_Z_M],
        quat=[math.cos(half), 0.0, 0.0, math.sin(half)],
    )
    f_n = table_friction * obj.mass * _GRAVITY
    r_eq = obj.bounding_radius / 3.0
    J = mujoco.mjtJoint
    body.add_joint(name=OBJECT_JOINTS[0], type=J.mjJNT_SLIDE, axis=[1, 0, 0], frictionloss=f_n)
    body.add_joint(name=OBJECT_JOINTS[1], type=J.mjJNT_SLIDE, axis=[0, 1, 0], frictionloss=f_n)
    body.add_joint(
        name=OBJECT_JOINTS[2], type=J.mjJNT_HINGE, axis=[0, 0, 1], frictionloss=f_n * r_eq
    )
    kw: dict[str, object] = {}
    if obj.shape == "hull":
        spec.add_mesh(
            name=f"{OBJECT_BODY}_mesh", uservert=np.asarray(obj.vertices).ravel().tolist()
        )
        kw["meshname"] = f"{OBJECT_BODY}_mesh"
        gtype = mujoco.mjtGeom.mjGEOM_MESH
    elif obj.shape == "box":
        kw["size"] = list(obj.size)
        gtype = mujoco.mjtGeom.mjGEOM_BOX
    else:
        raise ConfigError(f"planar objects are boxes or polygon prisms (hull), got {obj.shape!r}")
    body.add_geom(
        name=OBJECT_GEOM,
        type=gtype,
        mass=float(obj.mass),
        condim=3,
        friction=[float(obj.friction), 0.0, 0.0],
        rgba=list(obj.rgba),
        **kw,
    )
    return body


def build_dual_arm_scene(
    obj: ObjectSpec,
    *,
    object_pose_W: Sequence[float],
    config: DualArmConfig | None = None,
    physics: PhysicsOptions = DUAL_ARM_PHYSICS,
    table_friction: float = 0.02,
) -> mujoco.MjSpec:
    """Robot + table + object on planar joints + physics options, ready to compile."""
    spec = build_planar_dual_arm(config)
    physics.apply(spec)
    spec.worldbody.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[1.0, 1.0, 0.01],
        contype=0,
        conaffinity=0,
        rgba=[0.85, 0.85, 0.8, 1.0],
    )
    spec.worldbody.add_light(pos=[0.0, 0.3, 1.5], dir=[0.0, 0.0, -1.0])
    add_planar_object(spec, obj, pose_W=object_pose_W, table_friction=table_friction)
    return spec
