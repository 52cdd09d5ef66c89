"""The simulated world of a haptic trial: planar dual arm, rectangle, wrist F/T sensors, plant.

Frames: the controllers' and estimators' plane frame {W} is the robot base frame (the simulator's
world shifted up to the motion plane), so a Truth pose in the base frame P compares directly with
an estimate in {W}.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.kinematics.planar_arm import PlanarArm, planar_arm_pose
from inhand.models.arms import planar_dual_arm as pda
from inhand.models.objects import ObjectSpec
from inhand.sensors.joint_encoder import JointEncoder, JointEncoderConfig
from inhand.sensors.wrist_ft import WristFTConfig, WristFTSensor, paper_ft_config
from inhand.sim.plant import SimPlant, SimPlantConfig
from inhand.sim.truth import Truth

from .config import HapticConfig, noise_assignment

__all__ = [
    "HAND_KEYS",
    "HapticWorld",
    "build_world",
    "hand_poses",
    "planar_covariance",
    "truth_object_pose",
]

FloatArray = NDArray[np.float64]

HAND_KEYS: tuple[str, str] = ("hand1", "hand2")
"""Names of the hands in readings (``<key>_ft``), Truth and metrics."""


@dataclass
class HapticWorld:
    """The pieces of one trial: what the estimator/controller may use, and what they never see."""

    plant: SimPlant
    arms: tuple[PlanarArm, PlanarArm]
    ft_configs: tuple[WristFTConfig, WristFTConfig]
    obj: ObjectSpec
    model: mujoco.MjModel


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


def build_world(config: HapticConfig, sensor_rng: np.random.Generator) -> HapticWorld:
    """Compile the scene, mount the wrist sensors and encoders, build the plant, open the hands."""
    obj = pda.rectangle_object(
        width_m=config.object_width_m,
        length_m=config.object_length_m,
        mass_kg=config.object_mass_kg,
        friction=config.object_friction,
    )
    spec = pda.build_dual_arm_scene(
        obj,
        object_pose_W=config.object_pose_W,
        config=config.robot,
        physics=config.physics,
        table_friction=config.table_friction,
    )
    model = spec.compile()
    arms = pda.arm_kinematics(config.robot)
    rate = min(1000.0, 1.0 / config.physics.timestep)
    ft_configs = tuple(
        paper_ft_config(
            hand,
            name=f"{key}_ft",
            site=pda.FT_SITES[i],
            noise_scale=scale,
            compensate_inertia=config.compensate_inertia,
            rate_hz=rate,
        )
        for i, (key, (hand, scale)) in enumerate(
            zip(HAND_KEYS, noise_assignment(config.noise), strict=True)
        )
    )
    sensors = [WristFTSensor(c, model) for c in ft_configs]
    encoder = JointEncoder(JointEncoderConfig(joint_names=pda.JOINT_NAMES, rate_hz=rate), model)
    plant = SimPlant(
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
    )
    return HapticWorld(
        plant=plant,
        arms=arms,
        ft_configs=(ft_configs[0], ft_configs[1]),
        obj=obj,
        model=model,
    )
