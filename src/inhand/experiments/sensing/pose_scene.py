"""The ``pose-filter`` scene: table, tagged box, calibrated camera, and the sample collection.

The camera samples at 30 Hz with 2 DN of pixel noise (see
:class:`~inhand.sensors.fiducial_camera.FiducialCameraConfig`); its fast twin
(:class:`~inhand.sensors.fiducial_camera.NoisyPoseSensor`) draws poses from a fitted profile.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np

from inhand.models.fiducials import PinholeCamera, add_camera, add_tag, camera_quat_looking_at
from inhand.sensors.fiducial_camera import (
    FiducialCameraConfig,
    NoisyPoseConfig,
    PoseNoiseProfile,
    tag_pose_in_camera,
)
from inhand.sensors.readings import JointState, PoseMeasurement
from inhand.sim.plant import SimPlant, SimPlantConfig, SimSensor

from .pose_config import (
    BOX_HALF_M,
    BOX_MASS_KG,
    CAMERA,
    OBJECT_BODY,
    OBJECT_GEOM,
    TAG_SITE,
    PoseFilterConfig,
)

__all__ = ["build_model", "camera_config", "collect", "fast_pose_config", "make_plant"]


def _add_box(spec: mujoco.MjSpec, config: PoseFilterConfig) -> None:
    body = spec.worldbody.add_body(
        name=OBJECT_BODY, pos=[0.0, 0.0, BOX_HALF_M], quat=[math.cos(0.2), 0, 0, math.sin(0.2)]
    )
    body.add_freejoint(name="object_free")
    body.add_geom(
        name=OBJECT_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[BOX_HALF_M] * 3,
        mass=BOX_MASS_KG,
        rgba=[0.75, 0.6, 0.4, 1.0],
    )
    add_tag(
        spec,
        body,
        name=TAG_SITE,
        tag_id=config.tag_id,
        tag_size_m=config.tag_size_m,
        pos=[0.0, 0.0, BOX_HALF_M],
    )


def build_model(config: PoseFilterConfig) -> mujoco.MjModel:
    """Table, tagged box resting on it, and the calibrated camera (:mod:`.pose_config`)."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = config.timestep
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.noslip_iterations = 5
    wb = spec.worldbody
    wb.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[1.0, 1.0, 0.01],
        rgba=[0.35, 0.35, 0.38, 1.0],
    )
    wb.add_light(
        pos=[0.0, 0.0, 2.0],
        dir=[0.0, 0.0, -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        castshadow=0,
        diffuse=[0.7, 0.7, 0.7],
        ambient=[0.25, 0.25, 0.25],
    )
    _add_box(spec, config)
    target = np.array([0.0, 0.0, 2 * BOX_HALF_M])
    tilt = math.radians(config.view_tilt_deg)
    eye = target + config.distance_m * np.array([0.0, -math.sin(tilt), math.cos(tilt)])
    camera = PinholeCamera(
        name=CAMERA, fovy_deg=config.fovy_deg, width=config.width, height=config.height
    )
    add_camera(spec, wb, camera, pos=eye, quat_wxyz=camera_quat_looking_at(eye, target))
    return spec.compile()


class _NoJoints:
    """The scene has no robot: an always-valid empty encoder reading."""

    def read(self, data: mujoco.MjData, rng: np.random.Generator) -> JointState:
        return JointState(t=float(data.time), q=np.zeros(0))


def make_plant(model: mujoco.MjModel, sensor: SimSensor, rng: np.random.Generator) -> SimPlant:
    """A plant over the scene with one pose sensor and no robot."""
    cfg = SimPlantConfig(
        actuators=(), palm_body="world", object_body=OBJECT_BODY, object_geom=OBJECT_GEOM
    )
    return SimPlant(model, config=cfg, joint_sensor=_NoJoints(), sensors=[sensor], rng=rng)


def camera_config(config: PoseFilterConfig) -> FiducialCameraConfig:
    """The rendered camera of this experiment."""
    return FiducialCameraConfig(
        name="camera",
        camera=CAMERA,
        tag_id=config.tag_id,
        tag_size_m=config.tag_size_m,
        width=config.width,
        height=config.height,
        pixel_noise_std=config.pixel_noise_std,
    )


def fast_pose_config(config: PoseFilterConfig, noise: PoseNoiseProfile) -> NoisyPoseConfig:
    """The fast pose sensor of this experiment with the given noise profile."""
    return NoisyPoseConfig(
        name="fast_pose",
        camera=CAMERA,
        tag_site=TAG_SITE,
        tag_id=config.tag_id,
        tag_size_m=config.tag_size_m,
        width=config.width,
        height=config.height,
        noise=noise,
    )


def collect(
    plant: SimPlant,
    name: str,
    config: PoseFilterConfig,
    on_sample: Callable[[], None] | None = None,
) -> tuple[list[PoseMeasurement], list[np.ndarray]]:
    """Step until ``frames`` samples taken after ``settle_s`` are delivered: (readings, X_CT).

    A sample is new when its time ``t`` changes; ``settle_s`` exceeds the latency, so every
    counted reading is a delivered sample (valid or a missed detection), and its truth is the
    tag pose at the step it was taken. ``on_sample()`` is called after each counted sample.
    """
    readings: list[PoseMeasurement] = []
    truths: list[np.ndarray] = []
    truth_at: dict[int, np.ndarray] = {}
    last_t = -math.inf
    dt = plant.physics_dt
    max_steps = 2 * int((config.settle_s + (config.frames + 5) / 30.0 + 1.0) / dt)
    for _ in range(max_steps):
        truth_at[round(plant.time / dt)] = tag_pose_in_camera(
            plant.model, plant.data, camera=CAMERA, site=TAG_SITE
        )
        r = plant.read().readings[name]
        assert isinstance(r, PoseMeasurement)
        if r.t > last_t + 1e-9 and r.t >= config.settle_s - 1e-9:
            last_t = r.t
            readings.append(r)
            truths.append(truth_at[round(r.t / dt)])
            if on_sample is not None:
                on_sample()
            if len(readings) >= config.frames:
                break
        plant.step()
    return readings, truths
