"""The sensing skin of a tactile mount: a non-colliding mesh geom and MuJoCo's ``tactile`` sensor.

Every tactile mount (:mod:`inhand.models.sensor_mounts`, :mod:`inhand.models.sensor_domes`)
lays a builtin mesh (``plate`` or ``wedge``; every vertex a taxel) over its colliding pad and
puts MuJoCo's built-in ``tactile`` sensor on it. The builtin meshes sense towards their own -z,
so the skin geom is turned 180 deg about x (:data:`FLIP_X`) to sense out of the mount frame's +z.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco

__all__ = ["FLIP_X", "add_skin_geom", "add_tactile_sensor"]

FLIP_X: tuple[float, float, float, float] = (0.0, 1.0, 0.0, 0.0)
"""180 deg about x, wxyz: the skin mesh's -z becomes the mount frame's +z."""


def add_skin_geom(
    parent: mujoco.MjsBody | mujoco.MjsFrame,
    *,
    name: str,
    mesh: str,
    rgba: Sequence[float],
    pos: Sequence[float] = (0.0, 0.0, 0.0),
) -> mujoco.MjsGeom:
    """Add the skin: mesh geom ``name`` of ``mesh`` at ``pos``, flipped by :data:`FLIP_X`.

    It does not collide (contype and conaffinity 0), has no mass (a sensing surface, not
    material) and sits in geom group 3 (hidden by default in the viewer).
    """
    return parent.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname=mesh,
        pos=list(pos),
        quat=list(FLIP_X),
        contype=0,
        conaffinity=0,
        group=3,
        rgba=list(rgba),
        mass=0.0,
        density=0.0,
    )


def add_tactile_sensor(spec: mujoco.MjSpec, *, name: str, mesh: str, skin_geom: str) -> None:
    """Add MuJoCo's ``tactile`` sensor ``name`` on ``mesh`` as laid by the geom ``skin_geom``:
    per vertex the penetration depth of what touches the pad (m), then two slip blocks."""
    spec.add_sensor(
        name=name,
        type=mujoco.mjtSensor.mjSENS_TACTILE,
        objtype=mujoco.mjtObj.mjOBJ_MESH,
        objname=mesh,
        reftype=mujoco.mjtObj.mjOBJ_GEOM,
        refname=skin_geom,
    )
