"""The s3 world: a LEAP-like hand at a palm orientation, the object with a tag, a camera, servo
currents.

The tag sits where the palm normal leaves the object, on the face that looks away from the
palm (s3: "a raw egg with an AprilTag on top"; s3's cup carries it on the rim, ours, a solid
cylinder, at the centre of its top), and the camera looks back at it from 0.2 m along
the palm normal: fixed to the hand's frame, so the same view serves the palm up, sideways and
down. The camera is the fast fiducial sensor with the noise the rendered AprilTag pipeline
measured (``inhand run pose-filter --seed 0``, docs/sensing.md), at 30 Hz (s3's D405); the
servo currents are read at 30 Hz (a LEAP hand reads position, velocity and current together
at <= 30 Hz).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.errors import ConfigError
from inhand.experiments.hand_world import HandWorld, HandWorldConfig, build_hand_world
from inhand.models.fiducials import PinholeCamera, add_camera, add_tag, camera_quat_looking_at
from inhand.models.hands import allegro, leap
from inhand.models.hands.mount import HandMount
from inhand.models.objects import ObjectSpec
from inhand.models.registry import get_hand
from inhand.models.scene import OBJECT_BODY, PhysicsOptions
from inhand.sensors.fiducial_camera import (
    NoisyPoseConfig,
    NoisyPoseSensor,
    PoseNoiseProfile,
    camera_pose_W,
)
from inhand.sensors.servo_effort import ServoEffortConfig, ServoEffortSensor
from inhand.sim.plant import SimSensor
from inhand.spatial.transforms import invert

from .config import RigidityRunConfig

__all__ = [
    "CAMERA_KEY",
    "EFFORT_KEY",
    "MEASURED_CAMERA_STD",
    "RigidityWorld",
    "build_rigidity_world",
]

FloatArray = NDArray[np.float64]

CAMERA_KEY, EFFORT_KEY = "tag_camera", "servo_effort"
_CAMERA, _TAG = "s3_camera", "object_tag"
_TAG_SIZE_M, _CAMERA_DISTANCE_M = 0.02, 0.2

MEASURED_CAMERA_STD = (0.0057e-3, 0.0052e-3, 0.30e-3, *np.radians((0.075, 0.084, 0.012)))
"""Raw per-frame std of the rendered AprilTag pipeline [x, y, z m, roll, pitch, yaw rad] in the
camera frame (z along the optical axis), as ``inhand run pose-filter --seed 0`` measured it
(docs/sensing.md: 0.00057 / 0.00052 / 0.030 cm, 0.075 / 0.084 / 0.012 deg)."""

_MOUNTS = {"up": HandMount.PALM_UP, "side": HandMount.SIDEWAYS, "down": HandMount.PALM_DOWN}
_BUILDERS: dict[str, Callable[[HandMount], mujoco.MjSpec]] = {
    "leap": leap.build_leap_hand,
    "allegro": allegro.build_allegro_hand,
}


@dataclass
class RigidityWorld:
    """A built trial world.

    Attributes:
        hand_world: the hand, object and plant.
        X_BC: the camera's pose in the hand's base frame (its extrinsic calibration).
        g_B: gravity in the hand's base frame, m/s^2 (the hand's mounting).
        tag_offset_O: the tag frame in the object frame, 4x4 (ground truth, for metrics).
    """

    hand_world: HandWorld
    X_BC: FloatArray
    g_B: FloatArray
    tag_offset_O: FloatArray


def _surface_point(obj: ObjectSpec, d: FloatArray) -> FloatArray:
    """Where the ray from the object's centre along the unit ``d`` (object frame) leaves it."""
    s = obj.size
    if obj.shape in ("ellipsoid", "sphere"):
        a = np.array(s * 3 if len(s) == 1 else s, dtype=float)
        return d / math.sqrt(float(np.sum((d / a) ** 2)))
    if obj.shape == "cylinder":
        r, h = float(s[0]), float(s[1])
        radial = math.hypot(d[0], d[1])
        t = min(
            r / radial if radial > 1e-12 else math.inf,
            h / abs(d[2]) if abs(d[2]) > 1e-12 else math.inf,
        )
        return d * t
    if obj.shape == "box":
        t = min(float(s[i]) / abs(d[i]) for i in range(3) if abs(d[i]) > 1e-12)
        return d * t
    raise ConfigError(f"no tag placement for a {obj.shape}")


def _frame_with_z(z: FloatArray) -> FloatArray:
    """A rotation whose z axis is the unit ``z`` (x chosen from the world's x or y)."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _decorate(
    obj: ObjectSpec, normal_W: FloatArray, up_W: FloatArray
) -> Callable[[mujoco.MjSpec], None]:
    """The tag on the object where the palm normal leaves it; the camera 0.2 m out, looking back."""
    p_tag = _surface_point(obj, normal_W)
    from scipy.spatial.transform import Rotation

    q_xyzw = Rotation.from_matrix(_frame_with_z(normal_W)).as_quat()
    quat = (q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2])

    def decorate(spec: mujoco.MjSpec) -> None:
        body = spec.body(OBJECT_BODY)
        add_tag(spec, body, name=_TAG, tag_id=0, tag_size_m=_TAG_SIZE_M, pos=p_tag, quat_wxyz=quat)
        eye = np.asarray(body.pos, dtype=float) + p_tag + _CAMERA_DISTANCE_M * normal_W
        target = np.asarray(body.pos, dtype=float) + p_tag
        add_camera(
            spec,
            spec.worldbody,
            PinholeCamera(name=_CAMERA),
            pos=eye,
            quat_wxyz=camera_quat_looking_at(eye, target, up_W),
        )

    return decorate


def _sensors(robot_actuators: tuple[str, ...]) -> Callable[[mujoco.MjModel], list[SimSensor]]:
    def make(model: mujoco.MjModel) -> list[SimSensor]:
        camera = NoisyPoseSensor(
            NoisyPoseConfig(
                name=CAMERA_KEY,
                camera=_CAMERA,
                tag_id=0,
                tag_size_m=_TAG_SIZE_M,
                tag_site=_TAG,
                noise=PoseNoiseProfile(std=MEASURED_CAMERA_STD),
            ),
            model,
        )
        effort = ServoEffortSensor(
            ServoEffortConfig(actuators=robot_actuators, name=EFFORT_KEY), model
        )
        return [camera, effort]

    return make


def build_rigidity_world(
    config: RigidityRunConfig, obj: ObjectSpec, sensor_rng: np.random.Generator
) -> RigidityWorld:
    """The hand at ``config.palm``, ``obj`` held out at its grasp centre; tag, camera, currents."""
    robot = get_hand(config.robot)
    builder = _BUILDERS.get(config.robot)
    if builder is None:
        raise ConfigError(
            f"no mountable builder for robot {config.robot!r}; have {sorted(_BUILDERS)}"
        )
    mount = _MOUNTS[config.palm]
    spec = builder(mount)
    R_WB = _rotation(mount.quat_wxyz)
    normal_W = R_WB[:, 0]  # the palm normal is the base frame's x (both hands)
    physics = PhysicsOptions(noslip_iterations=10, impratio=10.0)
    world = build_hand_world(
        robot,
        obj,
        HandWorldConfig(physics=physics, center_B=config.center_B),
        sensor_rng,
        spec=spec,
        decorate=_decorate(obj, normal_W, R_WB[:, 2]),
        extra_sensors=_sensors(robot.actuator_names),
    )
    plant = world.plant
    if config.task == "yarn":  # the yarn carries no load: the object is a marker nothing touches
        g = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_GEOM, plant.config.object_geom)
        world.model.geom_contype[g] = world.model.geom_conaffinity[g] = 0
    X_BC = invert(world.X_world_base) @ camera_pose_W(world.model, plant.data, _CAMERA)
    g_B = R_WB.T @ np.asarray(physics.gravity, dtype=float)
    tag = world.model.site(_TAG)
    X_OT = np.eye(4)
    X_OT[:3, 3] = tag.pos
    X_OT[:3, :3] = _rotation(tag.quat)
    return RigidityWorld(hand_world=world, X_BC=X_BC, g_B=g_B, tag_offset_O=X_OT)


def _rotation(quat_wxyz: object) -> FloatArray:
    q = np.asarray(quat_wxyz, dtype=float)
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, q / np.linalg.norm(q))
    return m.reshape(3, 3)
