"""The planar dual-arm robot of paper s5 and its scenes, under one (historical) import path.

The robot's description is :mod:`inhand.models.arms.planar_dual_arm_robot` (a registry entry,
``"planar-dual-arm"``); the table, object and physics of its experiments are
:mod:`inhand.models.arms.planar_dual_arm_scene`. This module re-exports both.
"""

from __future__ import annotations

from inhand.models.arms.planar_dual_arm_robot import (
    ACTUATOR_NAMES,
    ARM_NAMES,
    DESCRIPTION,
    FT_FORCE_SENSORS,
    FT_SITES,
    FT_TORQUE_SENSORS,
    HAND_BODIES,
    HAND_GEOMS,
    JOINT_NAMES,
    OPEN_POSE,
    PLANE_Z_M,
    ROBOT_BASE_BODY,
    DualArmConfig,
    arm_chains,
    arm_kinematics,
    build_planar_dual_arm,
)
from inhand.models.arms.planar_dual_arm_scene import (
    DUAL_ARM_PHYSICS,
    OBJECT_BODY,
    OBJECT_GEOM,
    OBJECT_JOINTS,
    add_planar_object,
    build_dual_arm_scene,
    polygon_prism,
    rectangle_object,
)

__all__ = [
    "ACTUATOR_NAMES",
    "ARM_NAMES",
    "DESCRIPTION",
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
    "OPEN_POSE",
    "PLANE_Z_M",
    "ROBOT_BASE_BODY",
    "DualArmConfig",
    "add_planar_object",
    "arm_chains",
    "arm_kinematics",
    "build_dual_arm_scene",
    "build_planar_dual_arm",
    "polygon_prism",
    "rectangle_object",
]
