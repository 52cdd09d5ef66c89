"""The scenes of the planar dual arm (s5): table, an object on planar joints, rolling physics.

Gravity points into the table (-z), so the plane motion is free of gravity. The object rides on
planar joints (slide x, slide y, hinge yaw) just above the table; the table's friction is low and
is modelled as Coulomb friction loss on those joints (``mu_table m g`` on each slide, ``mu_table
m g r_eq`` on the yaw, r_eq a third of the object's half-diagonal: an approximation of the
friction torque of a uniformly supported slab).

Scenes use elliptic cones, impratio 10 and 10 noslip iterations (:data:`DUAL_ARM_PHYSICS`), the
settings under which a disc rolls without creeping (FACTS s5).

The default object is the paper's rectangle a1..a4 (Fig. 4; the paper gives no dimensions: we
choose 80 x 160 x 30 mm, 0.2 kg, friction 1.0): object frame {3} at its centre, x from side a1a2
(facing hand 1) to side a3a4 (facing hand 2), y along those sides, so a1 = (-w/2, -l/2),
a2 = (-w/2, l/2), a3 = (w/2, l/2), a4 = (w/2, -l/2). Other convex polygons come from
:func:`polygon_prism` (an extruded convex hull through :class:`inhand.models.objects.ObjectSpec`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from inhand.errors import ConfigError, ModelError
from inhand.models.arms.planar_dual_arm_robot import (
    PLANE_Z_M,
    DualArmConfig,
    build_planar_dual_arm,
)
from inhand.models.objects import ObjectSpec
from inhand.models.scene import PhysicsOptions

__all__ = [
    "DUAL_ARM_PHYSICS",
    "OBJECT_BODY",
    "OBJECT_GEOM",
    "OBJECT_JOINTS",
    "add_planar_object",
    "build_dual_arm_scene",
    "polygon_prism",
    "rectangle_object",
]

OBJECT_BODY = "object"
OBJECT_GEOM = "object_geom"
OBJECT_JOINTS: tuple[str, str, str] = ("object_x", "object_y", "object_yaw")
_GRAVITY = 9.81

DUAL_ARM_PHYSICS = PhysicsOptions(timestep=0.001, impratio=10.0, noslip_iterations=10)
"""Physics of the dual-arm scenes: 1 ms steps, implicitfast, elliptic cones, impratio 10, 10
noslip iterations (FACTS s5: 0.002 mm creep in 8 s under a 1 N sideways load)."""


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
