"""The simulated world of a haptic trial: planar dual arm, rectangle, wrist F/T sensors, motion
capture, plant (with the scripted shove, if any).

Frames: the controllers' and estimators' plane frame {W} is the robot base frame (the simulator's
world shifted up to the motion plane), so a Truth pose in the base frame P compares directly with
an estimate in {W}.

The motion capture (s5 Sec. 5's start pose source, :class:`MocapConfig`) is a
:class:`NoisyPoseSensor` above the plane looking down on a marker frame at the centre of the
object's top face, level and aligned with the object's axes (so its planar pose is the object
frame's). It draws its noise from its own generator, spawned from the trial's: adding it leaves
every seed's F/T noise as it was.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.estimation.start_pose import StartPoseSource
from inhand.kinematics.planar_arm import PlanarArm, planar_arm_pose
from inhand.models.arms import planar_dual_arm as pda
from inhand.models.fiducials import PinholeCamera, add_camera, add_tag, camera_quat_looking_at
from inhand.models.objects import ObjectSpec
from inhand.sensors.fiducial_camera import (
    NoisyPoseConfig,
    NoisyPoseSensor,
    PoseNoiseProfile,
    camera_pose_W,
)
from inhand.sensors.joint_encoder import JointEncoder, JointEncoderConfig
from inhand.sensors.sampled import PassedOn
from inhand.sensors.wrist_ft import WristFTConfig, WristFTSensor, paper_ft_config
from inhand.sim.disturbance import ObjectShove, ShovedPlant
from inhand.sim.plant import SimPlantConfig, SimSensor
from inhand.sim.truth import Truth

from .config import DisturbanceConfig, HapticConfig, MocapConfig, SensorsConfig, noise_assignment

__all__ = [
    "HAND_KEYS",
    "MOCAP_KEY",
    "HapticWorld",
    "build_world",
    "hand_poses",
    "mocap_config",
    "planar_covariance",
    "truth_object_pose",
]

FloatArray = NDArray[np.float64]

HAND_KEYS: tuple[str, str] = ("hand1", "hand2")
"""Names of the hands in readings (``<key>_ft``), Truth and metrics."""

MOCAP_KEY = "mocap"
"""Name of the motion capture's reading (the start pose) in an Observation."""
_MOCAP_CAMERA = "mocap_tracker"
_MARKER_SITE = "object_markers"


@dataclass
class HapticWorld:
    """The pieces of one trial: what the estimator/controller may use, and what they never see."""

    plant: ShovedPlant
    arms: tuple[PlanarArm, PlanarArm]
    ft_configs: tuple[WristFTConfig, WristFTConfig]
    obj: ObjectSpec
    model: mujoco.MjModel
    mocap: StartPoseSource
    """The motion capture's frame in {W} (its calibration) and its accuracy."""


def planar_covariance(config: WristFTConfig) -> FloatArray:
    """Sigma_W of s5 Eq. 11 for a sensor: its (fx, fy, tz) noise block, (3, 3), plus the
    quantiser's own variance step^2 / 12 on the diagonal (uniform rounding error, independent of
    the noise once the noise spans a few steps, as the paper's Mini40 does)."""
    idx = [0, 1, 5]
    cov = np.asarray(config.covariance_matrix[np.ix_(idx, idx)], dtype=np.float64)
    f_step = np.broadcast_to(np.asarray(config.resolution_n, dtype=np.float64), (3,))
    t_step = np.broadcast_to(np.asarray(config.resolution_nm, dtype=np.float64), (3,))
    steps = np.array([f_step[0], f_step[1], t_step[2]])
    return np.asarray(cov + np.diag(np.square(steps) / 12.0), dtype=np.float64)


def hand_poses(arms: tuple[PlanarArm, PlanarArm], q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Both hands' poses [x, y, theta] in {W} from the joint vector (Eq. 8)."""
    return planar_arm_pose(arms[0], q[:2]), planar_arm_pose(arms[1], q[2:])


def truth_object_pose(truth: Truth) -> FloatArray:
    """The object's true pose [x, y, theta] in the plane frame (from Truth.X_PO)."""
    X = truth.X_PO
    return np.array([X[0, 3], X[1, 3], np.arctan2(X[1, 0], X[0, 0])])


def mocap_config(config: MocapConfig) -> NoisyPoseConfig:
    """The motion capture as a pose sensor: per-axis std in its frame (x, y across the view,
    z along it; rotations about x, y, z), no bias, no dropouts beyond occlusion."""
    yaw = math.radians(config.yaw_std_deg)
    p, z = config.position_std_m, config.depth_std_m
    return NoisyPoseConfig(
        name=MOCAP_KEY,
        camera=_MOCAP_CAMERA,
        tag_site=_MARKER_SITE,
        tag_id=0,
        tag_size_m=config.marker_size_m,
        rate_hz=config.rate_hz,
        latency_s=config.latency_s,
        noise=PoseNoiseProfile(std=(p, p, z, yaw, yaw, yaw)),
    )


class _OwnNoise(PassedOn):
    """A sensor drawing from its own generator instead of the plant's shared one."""

    def __init__(self, sensor: NoisyPoseSensor, rng: np.random.Generator) -> None:
        super().__init__(sensor)
        self._rng = rng

    def take(self, data: mujoco.MjData, rng: np.random.Generator) -> bool:
        """The wrapped sensor's sample, noise from the own generator (``rng`` unused)."""
        return self.sensor.take(data, self._rng)

    def skip(self, data: mujoco.MjData, rng: np.random.Generator) -> bool:
        """The wrapped sensor's skip, its draws from the own generator (``rng`` unused)."""
        return super().skip(data, self._rng)


def _add_mocap(spec: mujoco.MjSpec, config: HapticConfig, obj: ObjectSpec) -> None:
    """The marker plate on the object's top face and the tracker above the start pose."""
    add_tag(
        spec,
        spec.body(pda.OBJECT_BODY),
        name=_MARKER_SITE,
        tag_id=0,
        tag_size_m=config.sensors.mocap.marker_size_m,
        pos=(0.0, 0.0, float(obj.size[2])),  # the box's top face
    )
    mocap = config.sensors.mocap
    x, y, _ = config.scene.object_pose_W
    eye = np.array([x, y, pda.PLANE_Z_M + mocap.height_m])
    target = np.array([x, y, pda.PLANE_Z_M])
    camera = PinholeCamera(name=_MOCAP_CAMERA, fovy_deg=mocap.fovy_deg)
    quat = camera_quat_looking_at(eye, target, up=(0.0, 1.0, 0.0))
    add_camera(spec, spec.worldbody, camera, pos=eye, quat_wxyz=quat)


def _mocap_source(
    model: mujoco.MjModel, data: mujoco.MjData, sensor: NoisyPoseConfig
) -> StartPoseSource:
    """The tracker's frame in {W} (the calibration s5 made against the robot's joints [28],
    here exact) and its covariance."""
    base = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, pda.ROBOT_BASE_BODY))
    X_SB = np.eye(4)  # simulator world S -> robot base {W}
    X_SB[:3, :3] = np.asarray(data.xmat[base]).reshape(3, 3)
    X_SB[:3, 3] = data.xpos[base]
    X_WC = np.linalg.inv(X_SB) @ camera_pose_W(model, data, sensor.camera)
    return StartPoseSource(X_WA=X_WC, cov_A=sensor.noise.covariance)


def _shoves(config: DisturbanceConfig) -> tuple[ObjectShove, ...]:
    """The ``--slip-at`` shove: along the object's sides (its y axis), if configured."""
    if config.slip_at_s is None:
        return ()
    return (
        ObjectShove(
            start_s=config.slip_at_s, duration_s=config.shove_duration_s, force_n=config.shove_n
        ),
    )


def _ft_configs(config: SensorsConfig, rate_hz: float) -> tuple[WristFTConfig, WristFTConfig]:
    c1, c2 = (
        paper_ft_config(
            hand,
            name=f"{key}_ft",
            site=pda.FT_SITES[i],
            noise_scale=scale,
            compensate_inertia=config.compensate_inertia,
            rate_hz=rate_hz,
        )
        for i, (key, (hand, scale)) in enumerate(
            zip(HAND_KEYS, noise_assignment(config.noise), strict=True)
        )
    )
    return c1, c2


def build_world(config: HapticConfig, sensor_rng: np.random.Generator) -> HapticWorld:
    """Compile the scene, mount the wrist sensors, encoders and motion capture, build the plant.

    The F/T sensors and encoders draw from ``sensor_rng``; the motion capture from a generator
    spawned from it (which leaves ``sensor_rng``'s own stream unchanged).
    """
    scene = config.scene
    obj = pda.rectangle_object(
        width_m=scene.object_width_m,
        length_m=scene.object_length_m,
        mass_kg=scene.object_mass_kg,
        friction=scene.object_friction,
    )
    spec = pda.build_dual_arm_scene(
        obj,
        object_pose_W=scene.object_pose_W,
        config=scene.robot,
        physics=scene.physics,
        table_friction=scene.table_friction,
    )
    _add_mocap(spec, config, obj)
    model = spec.compile()
    rate = min(1000.0, 1.0 / scene.physics.timestep)
    ft_configs = _ft_configs(config.sensors, rate)
    mocap = mocap_config(config.sensors.mocap)
    sensors: list[SimSensor] = [WristFTSensor(c, model) for c in ft_configs]
    sensors.append(_OwnNoise(NoisyPoseSensor(mocap, model), sensor_rng.spawn(1)[0]))
    encoder = JointEncoder(JointEncoderConfig(joint_names=pda.JOINT_NAMES, rate_hz=rate), model)
    plant = ShovedPlant(
        model,
        config=SimPlantConfig(
            actuators=pda.ACTUATOR_NAMES,
            palm_body=pda.ROBOT_BASE_BODY,
            object_body=pda.OBJECT_BODY,
            object_geom=pda.OBJECT_GEOM,
            finger_geoms=dict(zip(HAND_KEYS, pda.HAND_GEOMS, strict=True)),
        ),
        joint_sensor=encoder,
        sensors=sensors,
        rng=sensor_rng,
        shoves=_shoves(config.disturbance),
    )
    return HapticWorld(
        plant=plant,
        arms=pda.arm_kinematics(scene.robot),
        ft_configs=ft_configs,
        obj=obj,
        model=model,
        mocap=_mocap_source(model, plant.data, mocap),
    )
