"""The simulated world of a hand trial, for any registered hand, built from its description alone.

Given a hand's :class:`~inhand.models.robot.RobotDescription` and an object, this builds the
scene from the description's builder (the object held out by the hand-over weld at the grasp
centre, :func:`~inhand.models.scene.compose_scene`), one 3-axis fingertip force sensor per
finger at the description's ``fingertip-force`` mounts, the joint encoders, the
:class:`~inhand.sim.plant.SimPlant`, and opens the hand around the grasp centre from its
:class:`~inhand.models.robot.GraspLayout`. The grasp centre is in the hand's base frame B (the
controller's {W}); the base's pose in the simulator's world is read from the compiled builder.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.control.tasks import GraspTask
from inhand.errors import ConfigError
from inhand.kinematics.hand import FingerKinematics, HandKinematics
from inhand.models.objects import ObjectSpec, get_object, random_object
from inhand.models.robot import GraspLayout, RobotDescription, SensorMount
from inhand.models.scene import HANDOVER_EQUALITY, OBJECT_BODY, PhysicsOptions, compose_scene
from inhand.sensors.fingertip_force import FingertipForceConfig, FingertipForceSensor
from inhand.sensors.joint_encoder import JointEncoder, JointEncoderConfig
from inhand.sensors.readings import Reading
from inhand.sensors.sampled import PassedOn, ScheduledSensor
from inhand.sim.plant import SimPlant, SimPlantConfig, SimSensor
from inhand.spatial.transforms import apply, from_pos_quat

__all__ = [
    "FINGERTIP_FORCE",
    "HandWorld",
    "HandWorldConfig",
    "TipSensorFactory",
    "base_pose",
    "build_hand_world",
    "check_opening",
    "choose_object",
    "grasp_layout",
    "grasp_task",
    "open_posture",
]

FloatArray = NDArray[np.float64]

FINGERTIP_FORCE = "fingertip-force"
"""The sensor kind (``SensorMount.kind``) of a finger's 3-axis fingertip force sensor."""

TipSensorFactory = Callable[[FingerKinematics, mujoco.MjModel], SimSensor]
"""Builds a finger's fingertip sensor on the compiled scene (e.g. a taxel dome instead of the
force sensor); its readings are keyed by ``finger.sensor`` whatever its own name."""


@dataclass(frozen=True, kw_only=True)
class HandWorldConfig:
    """How a hand world is built.

    Attributes:
        center_B: grasp centre in the hand's base frame B, m: where the object is held out and
            the hand opens around; None: the hand's layout's (``GraspLayout.center_B``).
        opening_m: how far from the centre each fingertip waits, m; None: the layout's.
        physics: MuJoCo options.
        force_noise_std_n: per-axis noise of each fingertip force sensor, N.
        force_rate_hz: fingertip force sensor output rate, Hz (at most the physics rate).
        encoder_rate_hz: joint encoder rate, Hz; None: the physics rate, at most 1 kHz.
    """

    center_B: tuple[float, float, float] | None = None
    opening_m: float | None = None
    physics: PhysicsOptions = field(default_factory=PhysicsOptions)
    force_noise_std_n: float = 0.02
    force_rate_hz: float = 250.0
    encoder_rate_hz: float | None = None

    def __post_init__(self) -> None:
        if self.center_B is not None:
            c = np.asarray(self.center_B, dtype=float)
            if c.shape != (3,) or not np.all(np.isfinite(c)):
                raise ConfigError(f"center_B must be 3 finite numbers (m), got {self.center_B!r}")
        for name in ("opening_m", "encoder_rate_hz"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise ConfigError(f"{name} must be None or finite and > 0, got {v}")
        if not (np.isfinite(self.force_rate_hz) and self.force_rate_hz > 0):
            raise ConfigError(f"force_rate_hz must be finite and > 0, got {self.force_rate_hz}")
        if not (np.isfinite(self.force_noise_std_n) and self.force_noise_std_n >= 0):
            raise ConfigError(f"force_noise_std_n must be >= 0 N, got {self.force_noise_std_n}")


@dataclass
class HandWorld:
    """The pieces of one trial: what the controller gets (``hand``) and what it never sees.

    Attributes:
        plant: the simulated plant (the hand open around the centre, the object held out).
        hand: the controller-facing kinematic model (``robot.kinematics()``).
        obj: the object (ground truth).
        model: the compiled scene.
        robot: the hand's description.
        center_B: the grasp centre in B, m.
        opening_m: how far the fingertips waited from it, m.
        X_world_base: pose of the hand's base frame in the simulator's world (truth).
    """

    plant: SimPlant
    hand: HandKinematics
    obj: ObjectSpec
    model: mujoco.MjModel
    robot: RobotDescription[HandKinematics] | None = None
    center_B: FloatArray = field(default_factory=lambda: np.zeros(3))
    opening_m: float = 0.0
    X_world_base: FloatArray = field(default_factory=lambda: np.eye(4))

    def grasp_task(self) -> GraspTask:
        """Close along the hand's layout towards the world's grasp centre."""
        if self.robot is None:
            raise ConfigError("this world has no robot description to take a layout from")
        return grasp_task(grasp_layout(self.robot), self.center_B)


class _NamedSensor:
    """Gives a fingertip sensor the ``name`` the plant keys its readings by."""

    def __init__(self, sensor: SimSensor, name: str) -> None:
        self._sensor = sensor
        self.name = name

    def read(self, data: mujoco.MjData, rng: np.random.Generator) -> Reading:
        return self._sensor.read(data, rng)


class _NamedScheduled(PassedOn):
    """:class:`_NamedSensor` of a sensor the plant samples on schedule."""

    def __init__(self, sensor: ScheduledSensor, name: str) -> None:
        super().__init__(sensor)
        self._name = name

    @property
    def name(self) -> str:
        return self._name


def _named(sensor: SimSensor, name: str) -> SimSensor:
    """``sensor`` under ``name``, scheduled by the plant where the sensor is (as it is when it
    has that name already: a wrapper costs a call on every physics step)."""
    if sensor.name == name:
        return sensor
    if isinstance(sensor, ScheduledSensor):
        return _NamedScheduled(sensor, name)
    return _NamedSensor(sensor, name)


def choose_object(name: str, rng: np.random.Generator) -> ObjectSpec:
    """A catalog object, or a random one drawn from ``rng`` for ``"random"``."""
    return random_object(rng) if name == "random" else get_object(name)


def grasp_layout(robot: RobotDescription[HandKinematics]) -> GraspLayout:
    """The hand's grasp layout; ConfigError for a robot that has none."""
    if robot.grasp is None:
        raise ConfigError(f"the hand {robot.name!r} has no grasp layout in its description")
    return robot.grasp


def grasp_task(layout: GraspLayout, center_B: FloatArray) -> GraspTask:
    """Close each finger along its layout's approach towards ``center_B`` (m, in B)."""
    return GraspTask(
        center_W=np.asarray(center_B, dtype=float),
        approach_W={f: layout.approach(f) for f in layout.fingers},
    )


def open_posture(
    hand: HandKinematics, layout: GraspLayout, center_B: FloatArray, opening_m: float
) -> FloatArray:
    """Joints that open the hand around ``center_B``: each fingertip where the layout says,
    ``opening_m`` from the centre on its side of the approach axis, solved by each finger's IK
    from the layout's pregrasp posture. Robot knowledge only."""
    q = np.array(layout.pregrasp_pose)
    c = np.asarray(center_B, dtype=float)
    for f in hand.fingers:
        target = layout.tip_target(f.name, c, opening_m)
        ik = f.ik(target, q[list(f.joint_indices)])
        if not ik.reachable:
            raise ConfigError(
                f"the {f.name} cannot open to {opening_m * 1e3:.0f} mm around the grasp centre "
                f"{np.round(c, 3).tolist()} (IK miss {ik.position_error_m * 1e3:.1f} mm)"
            )
        q[list(f.joint_indices)] = ik.q
    return q


def base_pose(spec: mujoco.MjSpec, base_body: str) -> FloatArray:
    """X_world_base of a fixed-base robot's spec at its reference posture (a compiled copy)."""
    model = spec.copy().compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    b = model.body(base_body).id
    return from_pos_quat(data.xpos[b].copy(), data.xquat[b].copy())


def _centre_and_opening(
    robot: RobotDescription[HandKinematics], config: HandWorldConfig
) -> tuple[FloatArray, float]:
    """The config's grasp centre (m, B) and opening (m), or the hand's layout's."""
    layout = grasp_layout(robot)
    center = config.center_B if config.center_B is not None else layout.center_B
    opening = config.opening_m if config.opening_m is not None else layout.opening_m
    if center is None or opening is None:
        raise ConfigError(
            f"the hand {robot.name!r} has no default grasp centre and opening in its layout: "
            "give center_B and opening_m"
        )
    return np.asarray(center, dtype=float), float(opening)


def check_opening(robot: RobotDescription[HandKinematics], config: HandWorldConfig) -> FloatArray:
    """The open posture the world would start in (ConfigError naming an unreachable finger);
    kinematics only, no scene is built."""
    center_B, opening = _centre_and_opening(robot, config)
    return open_posture(robot.kinematics(), grasp_layout(robot), center_B, opening)


def _force_mounts(robot: RobotDescription[HandKinematics]) -> dict[str, SensorMount]:
    """Each finger's fingertip force mount (by the finger's ``sensor`` name)."""
    mounts = {m.name: m for m in robot.sensors}
    out = {}
    for f in robot.kinematics().fingers:
        m = mounts.get(f.sensor)
        if m is None or m.kind != FINGERTIP_FORCE:
            raise ConfigError(
                f"robot {robot.name}: finger {f.name} reads sensor {f.sensor!r}, but the "
                f"description's {FINGERTIP_FORCE} mounts are "
                f"{[n for n, s in mounts.items() if s.kind == FINGERTIP_FORCE]}"
            )
        if not m.geom:
            raise ConfigError(f"robot {robot.name}: the mount {m.name!r} names no geom to sense")
        out[f.name] = m
    return out


def _force_sensor(
    config: HandWorldConfig, mount: SensorMount, geom: str, model: mujoco.MjModel
) -> FingertipForceSensor:
    return FingertipForceSensor(
        FingertipForceConfig(
            name=mount.name,
            geom=geom,
            site=mount.site,
            noise_std_n=config.force_noise_std_n,
            rate_hz=config.force_rate_hz,
        ),
        model,
    )


def _tip_geoms(
    robot: RobotDescription[HandKinematics],
    hand: HandKinematics,
    tip_geoms: Mapping[str, str] | None,
) -> dict[str, str]:
    """Per finger, the colliding fingertip geom: given, or the force mount's."""
    mounts = _force_mounts(robot)
    return {f.name: (tip_geoms or {}).get(f.name, mounts[f.name].geom) for f in hand.fingers}


def _tip_sensors(
    robot: RobotDescription[HandKinematics],
    hand: HandKinematics,
    config: HandWorldConfig,
    geoms: Mapping[str, str],
    model: mujoco.MjModel,
    tip_sensor: TipSensorFactory | None,
) -> list[SimSensor]:
    """One fingertip sensor per finger, keyed by the finger's sensor name."""
    mounts = _force_mounts(robot)
    return [
        _named(
            tip_sensor(f, model)
            if tip_sensor is not None
            else _force_sensor(config, mounts[f.name], geoms[f.name], model),
            f.sensor,
        )
        for f in hand.fingers
    ]


def _plant(
    robot: RobotDescription[HandKinematics],
    obj: ObjectSpec,
    config: HandWorldConfig,
    model: mujoco.MjModel,
    geoms: Mapping[str, str],
    sensors: Sequence[SimSensor],
    sensor_rng: np.random.Generator,
) -> SimPlant:
    """The plant: the robot's actuators, the encoders, the fingertip sensors, the object."""
    rate = config.encoder_rate_hz or min(1000.0, 1.0 / config.physics.timestep)
    encoder = JointEncoder(JointEncoderConfig(joint_names=robot.joint_names, rate_hz=rate), model)
    return SimPlant(
        model,
        config=SimPlantConfig(
            actuators=robot.actuator_names,
            palm_body=robot.base_body,
            object_body=OBJECT_BODY,
            object_geom=f"{OBJECT_BODY}_geom",
            finger_geoms=dict(geoms),
            handover_equality=HANDOVER_EQUALITY,
            crush_force_n=obj.crush_force,
        ),
        joint_sensor=encoder,
        sensors=sensors,
        rng=sensor_rng,
    )


def build_hand_world(
    robot: RobotDescription[HandKinematics],
    obj: ObjectSpec,
    config: HandWorldConfig,
    sensor_rng: np.random.Generator,
    *,
    spec: mujoco.MjSpec | None = None,
    tip_geoms: Mapping[str, str] | None = None,
    tip_sensor: TipSensorFactory | None = None,
    decorate: Callable[[mujoco.MjSpec], None] | None = None,
    extra_sensors: Callable[[mujoco.MjModel], Sequence[SimSensor]] | None = None,
) -> HandWorld:
    """Compile the scene of ``robot`` holding out ``obj`` and its plant, the hand open.

    Args:
        robot: the hand's description (:func:`~inhand.models.registry.get_hand`).
        obj: the object (never shown to the controller).
        config: grasp centre, opening, physics and sensor settings.
        sensor_rng: the generator every sensor draws its noise from.
        spec: the robot's spec when built with options of its own builder (a mount pose,
            other fingertips); default ``robot.build_spec()``.
        tip_geoms: per finger, the colliding fingertip geom when ``spec`` changed it; default
            each fingertip force mount's ``geom``.
        tip_sensor: builds each finger's fingertip sensor instead of the 3-axis force sensor.
        decorate: adds to the composed scene before it compiles (e.g. a tag on the object and
            a camera); the object's body is :data:`~inhand.models.scene.OBJECT_BODY`.
        extra_sensors: builds further sensors on the compiled scene (e.g. that camera).
    """
    layout = grasp_layout(robot)
    center_B, opening = _centre_and_opening(robot, config)
    spec = robot.build_spec() if spec is None else spec
    X_world_base = base_pose(spec, robot.base_body)
    compose_scene(spec, obj, object_pos_W=apply(X_world_base, center_B), options=config.physics)
    if decorate is not None:
        decorate(spec)
    model = spec.compile()
    hand = robot.kinematics()
    geoms = _tip_geoms(robot, hand, tip_geoms)
    sensors: list[SimSensor] = [*_tip_sensors(robot, hand, config, geoms, model, tip_sensor)]
    if extra_sensors is not None:
        sensors.extend(extra_sensors(model))
    plant = _plant(robot, obj, config, model, geoms, sensors, sensor_rng)
    plant.set_joint_positions(open_posture(hand, layout, center_B, float(opening)))
    return HandWorld(
        plant=plant,
        hand=hand,
        obj=obj,
        model=model,
        robot=robot,
        center_B=center_B,
        opening_m=float(opening),
        X_world_base=X_world_base,
    )
