"""Scene composition: a robot spec, an unknown object, the handover fixture and physics options.

The object is held out to the hand by a soft weld to a mocap body, as a person hands an object
over; the plant releases the weld once the hand holds the object.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from inhand.checks import check_int
from inhand.errors import ConfigError
from inhand.models.objects import ObjectSpec, add_object

__all__ = ["HANDOVER_BODY", "HANDOVER_EQUALITY", "OBJECT_BODY", "PhysicsOptions", "compose_scene"]

OBJECT_BODY = "object"
HANDOVER_BODY = "handover"
HANDOVER_EQUALITY = "handover"

_INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}
_CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}


@dataclass(frozen=True, kw_only=True)
class PhysicsOptions:
    """MuJoCo options of a scene.

    The defaults are the contact settings that keep MuJoCo's soft friction from creeping under a
    held grasp (FACTS, "The s1 method in MuJoCo": noslip_iterations 5 removed a 23 mm / 26 deg
    drift of a held cylinder; elliptic cones with impratio 10 reduce it further).

    Attributes:
        timestep: physics step, s.
        integrator: "euler", "implicit", "implicitfast" or "rk4".
        cone: friction cone, "elliptic" or "pyramidal".
        impratio: frictional-to-normal constraint impedance ratio.
        noslip_iterations: iterations of the no-slip solver (0 disables it).
        gravity: gravity in the world frame, m/s^2.
        handover_solref: (time constant s, damping ratio) of the handover weld.
    """

    timestep: float = 0.002
    integrator: str = "implicitfast"
    cone: str = "elliptic"
    impratio: float = 10.0
    noslip_iterations: int = 5
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    handover_solref: tuple[float, float] = (0.01, 1.0)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.timestep) and 0 < self.timestep <= 0.01):
            raise ConfigError(f"timestep must be in (0, 0.01] s, got {self.timestep}")
        if self.integrator not in _INTEGRATORS:
            raise ConfigError(
                f"integrator {self.integrator!r} unknown; use one of {sorted(_INTEGRATORS)}"
            )
        if self.cone not in _CONES:
            raise ConfigError(f"cone {self.cone!r} unknown; use one of {sorted(_CONES)}")
        if not self.impratio >= 1:
            raise ConfigError(f"impratio must be >= 1, got {self.impratio}")
        check_int(self, "noslip_iterations", minimum=0)

    def apply(self, spec: mujoco.MjSpec) -> None:
        """Write these options into ``spec``."""
        spec.option.timestep = self.timestep
        spec.option.integrator = _INTEGRATORS[self.integrator]
        spec.option.cone = _CONES[self.cone]
        spec.option.impratio = self.impratio
        spec.option.noslip_iterations = self.noslip_iterations
        spec.option.gravity = list(self.gravity)


def compose_scene(
    robot: mujoco.MjSpec,
    obj: ObjectSpec,
    *,
    object_pos_W: tuple[float, float, float] | np.ndarray,
    object_quat_wxyz: tuple[float, float, float, float] | np.ndarray = (1.0, 0.0, 0.0, 0.0),
    options: PhysicsOptions | None = None,
    floor_z: float | None = 0.0,
) -> mujoco.MjSpec:
    """Add an object held out by a handover weld, a floor and options to a robot's spec.

    Args:
        robot: the robot's spec (modified in place and returned), e.g. ``build_allegro_hand()``.
        obj: the object (unknown to the controller).
        object_pos_W: where the object is held out, world frame, m.
        object_quat_wxyz: its orientation there.
        options: physics options (defaults: :class:`PhysicsOptions`).
        floor_z: height of a floor plane, m, or None for no floor.
    """
    spec = robot
    (options or PhysicsOptions()).apply(spec)
    pos = [float(v) for v in np.asarray(object_pos_W, dtype=float)]
    quat = [float(v) for v in np.asarray(object_quat_wxyz, dtype=float)]
    if floor_z is not None:
        spec.worldbody.add_geom(
            name="floor",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[1.0, 1.0, 0.01],
            pos=[0.0, 0.0, floor_z],
            rgba=[0.8, 0.8, 0.8, 1.0],
        )
        spec.worldbody.add_light(pos=[0.0, 0.0, 1.5], dir=[0.0, 0.0, -1.0])
    add_object(spec, obj, pos_W=pos, quat_wxyz=quat, body_name=OBJECT_BODY)
    spec.worldbody.add_body(name=HANDOVER_BODY, mocap=True, pos=pos, quat=quat)
    weld = spec.add_equality(
        name=HANDOVER_EQUALITY,
        type=mujoco.mjtEq.mjEQ_WELD,
        objtype=mujoco.mjtObj.mjOBJ_BODY,
        name1=HANDOVER_BODY,
        name2=OBJECT_BODY,
        solref=list((options or PhysicsOptions()).handover_solref),
    )
    # anchor (3), relative position (3), relative quaternion (4), torque scale: hold the object
    # exactly at the mocap body's pose.
    data = np.zeros(len(weld.data))
    data[6] = 1.0
    data[10] = 1.0
    weld.data = data
    return spec
