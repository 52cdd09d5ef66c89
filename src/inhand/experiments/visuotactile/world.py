"""The simulated world of a visuotactile trial: the s2 scene, its sensors, the plant, truth.

Sensors (s2 Sec. IV): joint encoders at 125 Hz (the FRI rate), a 16 x 16 tactile array per pad
at 30 Hz, and the overhead camera's marker pose at 30 Hz with the paper's raw noise (Table I,
as :data:`~inhand.experiments.sensing.pose_config.PAPER_RAW_STD`, applied in the camera frame)
and a 50 ms latency. The camera can be blinded for an interval (``--vision-loss``). The object
can be pushed (:class:`~inhand.sim.disturbance.ObjectShove`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.control.visuotactile import TipMotionSolver, VisuotactileController
from inhand.kinematics.tip_chain import TipChain
from inhand.models.arms import kuka_pair as kp
from inhand.models.arms.kuka_pair_scene import (
    CAMERA_NAME,
    OBJECT_GEOM,
    TAG_SITE,
    KukaPairScene,
    build_kuka_pair_scene,
    object_top_m,
)
from inhand.models.objects import ObjectSpec
from inhand.models.scene import OBJECT_BODY
from inhand.sensors.fiducial_camera import (
    NoisyPoseConfig,
    NoisyPoseSensor,
    PoseNoiseProfile,
    camera_pose_W,
)
from inhand.sensors.joint_encoder import JointEncoder, JointEncoderConfig
from inhand.sensors.readings import PoseMeasurement
from inhand.sensors.sampled import PassedOn
from inhand.sensors.tactile_array import TactileArrayConfig, TactileArraySensor
from inhand.sim.disturbance import ObjectShove, ShovedPlant
from inhand.sim.plant import SimPlantConfig, SimSensor
from inhand.spatial.transforms import make

from ..sensing.pose_config import PAPER_RAW_STD
from .config import VisuotactileRunConfig, s2_object

__all__ = [
    "CAMERA_KEY",
    "VisuotactileWorld",
    "build_controller",
    "build_world",
    "camera_noise",
    "pad_frames",
    "truth_tag_pose",
]

FloatArray = NDArray[np.float64]
CAMERA_KEY = "marker"
"""Name of the marker pose reading."""


def camera_noise() -> PoseNoiseProfile:
    """s2 Table I raw std (cm, deg) as camera-frame noise (m, rad)."""
    cm = [PAPER_RAW_STD[f"{a}_cm"] * 0.01 for a in "xyz"]
    deg = [math.radians(PAPER_RAW_STD[f"{a}_deg"]) for a in ("roll", "pitch", "yaw")]
    return PoseNoiseProfile(std=(*cm, *deg))


class _Blindable(PassedOn):
    """The camera, blind (invalid readings) while ``start_s <= t < end_s``."""

    def __init__(self, sensor: NoisyPoseSensor, start_s: float, end_s: float) -> None:
        super().__init__(sensor)
        self._camera, self.start_s, self.end_s = sensor, start_s, end_s

    def deliver(self, t: float) -> PoseMeasurement:
        """The camera's reading delivered by ``t`` (s), or an invalid one while blind (its
        frames are taken, and their noise drawn, blind or not)."""
        r = self._camera.deliver(t)
        if self.start_s <= t < self.end_s:
            return PoseMeasurement(t=t, valid=False, p_AB=r.p_AB, quat_AB=r.quat_AB)
        return r


@dataclass
class VisuotactileWorld:
    """One trial's pieces: the plant and what the controller is given, and the truth helpers."""

    plant: ShovedPlant
    obj: ObjectSpec
    camera: _Blindable
    X_BC: FloatArray
    tag_offset_m: float

    def blind(self, start_s: float, duration_s: float) -> None:
        """Blind the camera from ``start_s`` for ``duration_s``."""
        self.camera.start_s, self.camera.end_s = start_s, start_s + duration_s

    def push(self, start_s: float, duration_s: float, force_n: float) -> None:
        """Push the object along its y axis from ``start_s``."""
        self.plant.shoves = (ObjectShove(start_s=start_s, duration_s=duration_s, force_n=force_n),)


def truth_tag_pose(world: VisuotactileWorld) -> FloatArray:
    """The true tag (controlled object) frame in the robot base frame B, 4x4."""
    X_BO = world.plant.truth().X_PO
    return np.asarray(X_BO @ make(np.eye(3), [0.0, 0.0, world.tag_offset_m]), dtype=float)


def pad_frames(world: VisuotactileWorld) -> list[FloatArray]:
    """The pads' true frames (their face-centre sites, z out of the face) in B = the world, now
    (truth: with the foam's deflection, which the controller's FK does not see)."""
    d, m = world.plant.data, world.plant.model
    ids = [m.site(s).id for s in kp.TIP_SITES]
    return [make(d.site_xmat[i].reshape(3, 3), d.site_xpos[i]) for i in ids]


def _sensors(
    model: mujoco.MjModel, config: VisuotactileRunConfig
) -> tuple[list[SimSensor], _Blindable]:
    """The two pads and the (blindable) marker camera at the trial's rates."""
    pads = [
        TactileArraySensor(TactileArrayConfig(name=p, rate_hz=config.tactile_rate_hz), model)
        for p in kp.PAD_NAMES
    ]
    cam = NoisyPoseSensor(
        NoisyPoseConfig(
            name=CAMERA_KEY,
            camera=CAMERA_NAME,
            tag_id=0,
            tag_size_m=KukaPairScene().tag_size_m,
            tag_site=TAG_SITE,
            noise=camera_noise(),
            rate_hz=config.camera_rate_hz,
        ),
        model,
    )
    blind = _Blindable(cam, math.inf, math.inf)
    return [*pads, blind], blind


def build_world(config: VisuotactileRunConfig, rng: np.random.Generator) -> VisuotactileWorld:
    """Compile the scene, mount the sensors, build the plant at the open posture."""
    obj = _object(config)
    spec, _ = build_kuka_pair_scene(obj)
    model = spec.compile()
    sensors, blind = _sensors(model, config)
    encoder = JointEncoder(
        JointEncoderConfig(joint_names=kp.JOINT_NAMES, rate_hz=kp.CONTROL_RATE_HZ), model
    )
    plant = ShovedPlant(
        model,
        config=SimPlantConfig(
            actuators=kp.ACTUATOR_NAMES,
            palm_body=kp.ROBOT_BASE_BODY,
            object_body=OBJECT_BODY,
            object_geom=OBJECT_GEOM,
            finger_geoms={a: f"{p}_pad" for a, p in zip(kp.ARM_NAMES, kp.PAD_NAMES, strict=True)},
        ),
        joint_sensor=encoder,
        sensors=sensors,
        rng=rng,
    )
    plant.set_joint_positions(np.array(kp.OPEN_POSE))
    X_BC = camera_pose_W(model, plant.data, CAMERA_NAME)  # base frame = world (calibration)
    return VisuotactileWorld(plant, obj, blind, X_BC, object_top_m(obj))


def _object(config: VisuotactileRunConfig) -> ObjectSpec:
    return s2_object(config.object_name, config.seed)


def build_controller(
    world: VisuotactileWorld, config: VisuotactileRunConfig, solver: TipMotionSolver
) -> VisuotactileController:
    """The controller with the arms' chains, the IK, the camera calibration and sensor names."""
    chains: tuple[TipChain, TipChain] = kp.arm_chains()
    return VisuotactileController(
        config.controller,
        chains,
        solver,
        X_BC=world.X_BC,
        pad_sensors=kp.PAD_NAMES,
        camera_sensor=CAMERA_KEY,
        lower=np.array(kp.DESCRIPTION.lower),
        upper=np.array(kp.DESCRIPTION.upper),
    )
