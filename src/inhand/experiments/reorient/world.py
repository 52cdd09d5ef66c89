"""The simulated world of a reorientation trial: Allegro hand, unknown object, sensors, plant."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from inhand.control.tasks import GraspTask
from inhand.errors import ConfigError
from inhand.kinematics.hand import HandKinematics
from inhand.models.hands import allegro
from inhand.models.objects import ObjectSpec, get_object, random_object
from inhand.models.registry import get_hand
from inhand.models.robot import GraspLayout
from inhand.models.scene import HANDOVER_EQUALITY, OBJECT_BODY, compose_scene
from inhand.sensors.fingertip_force import FingertipForceConfig, FingertipForceSensor
from inhand.sensors.joint_encoder import JointEncoder, JointEncoderConfig
from inhand.sensors.tactile_array import FOAM_THICKNESS_M, TactileArrayConfig, TactileArraySensor
from inhand.sim.plant import SimPlant, SimPlantConfig
from inhand.spatial.transforms import apply, from_pos_quat

from .config import ReorientExperimentConfig

__all__ = ["ReorientWorld", "build_world", "choose_object", "grasp_task", "pregrasp_pose"]

_ROBOT = "allegro"
"""The registered hand of the reorientation trials (its builder options are Allegro's)."""


@dataclass
class ReorientWorld:
    """The pieces of one trial: what the controller gets (``hand``) and what it never sees."""

    plant: SimPlant
    hand: HandKinematics
    obj: ObjectSpec
    model: mujoco.MjModel


class _NamedSensor:
    """Gives a fingertip sensor the ``name`` the plant keys its readings by."""

    def __init__(self, sensor: FingertipForceSensor | TactileArraySensor, name: str) -> None:
        self._sensor = sensor
        self.name = name

    def read(self, data: mujoco.MjData, rng: np.random.Generator) -> object:
        return self._sensor.read(data, rng)


def choose_object(name: str, rng: np.random.Generator) -> ObjectSpec:
    """A catalog object, or a random one drawn from ``rng`` for ``"random"``."""
    return random_object(rng) if name == "random" else get_object(name)


def build_world(
    config: ReorientExperimentConfig,
    obj: ObjectSpec,
    sensor_rng: np.random.Generator,
    mount: allegro.HandMount = allegro.HandMount.PALM_UP,
) -> ReorientWorld:
    """Compile the scene (hand at ``mount``, object held out at the grasp centre) and its plant."""
    tactile = config.fingertip_sensor == "tactile"
    tips = allegro.TactileTips() if tactile else None
    spec = allegro.build_allegro_hand(mount, tactile_tips=tips)
    X_world_palm = from_pos_quat(mount.pos_W, mount.quat_wxyz)
    p_obj = apply(X_world_palm, np.asarray(config.grasp_center_W))
    compose_scene(spec, obj, object_pos_W=p_obj, options=config.physics)
    model = spec.compile()
    robot = get_hand(_ROBOT)
    hand = robot.kinematics()
    sensors = [
        _NamedSensor(
            _tactile_sensor(config, f.name, tips, model)
            if tips is not None
            else FingertipForceSensor(
                FingertipForceConfig(
                    name=f.sensor,
                    geom=f"{f.name}_tip",
                    site=f"{f.name}_tip",
                    noise_std_n=config.force_noise_std_n,
                    rate_hz=config.force_rate_hz,
                ),
                model,
            ),
            f.sensor,
        )
        for f in hand.fingers
    ]
    encoder = JointEncoder(
        JointEncoderConfig(
            joint_names=robot.joint_names, rate_hz=min(1000.0, 1.0 / config.physics.timestep)
        ),
        model,
    )
    plant = SimPlant(
        model,
        config=SimPlantConfig(
            actuators=robot.actuator_names,
            palm_body=robot.base_body,
            object_body=OBJECT_BODY,
            object_geom=f"{OBJECT_BODY}_geom",
            finger_geoms={
                f.name: allegro.tip_geom_name(f.name, tactile=tactile) for f in hand.fingers
            },
            handover_equality=HANDOVER_EQUALITY,
            crush_force_n=obj.crush_force,
        ),
        joint_sensor=encoder,
        sensors=sensors,  # type: ignore[arg-type]
        rng=sensor_rng,
    )
    plant.set_joint_positions(
        pregrasp_pose(hand, np.asarray(config.grasp_center_W), config.opening_m)
    )
    return ReorientWorld(plant=plant, hand=hand, obj=obj, model=model)


def _tactile_sensor(
    config: ReorientExperimentConfig,
    finger: str,
    tips: allegro.TactileTips,
    model: mujoco.MjModel,
) -> TactileArraySensor:
    """The taxel dome of ``finger``: the array's defaults (2 mN noise, 5 mN threshold, 4 N
    range per taxel, 12-bit ADC, the assumed 3 mm foam) at ``config.tactile_rate_hz``."""
    rows, cols = tips.resolution
    pitch = allegro.TIP_RADIUS * np.pi / (max(rows, cols) - 1)  # arc between taxels, m
    return TactileArraySensor(
        TactileArrayConfig(
            name=f"{finger}_tactile",
            rows=rows,
            cols=cols,
            pitch_m=pitch,
            rate_hz=config.tactile_rate_hz,
            spreading_width_taxels=FOAM_THICKNESS_M / pitch,
        ),
        model,
    )


def _layout(layout: GraspLayout | None) -> GraspLayout:
    """``layout``, or the trial hand's own from its registry description."""
    if layout is not None:
        return layout
    own = get_hand(_ROBOT).grasp
    if own is None:
        raise ConfigError(f"the hand {_ROBOT!r} has no grasp layout in its description")
    return own


def grasp_task(center_W: np.ndarray, layout: GraspLayout | None = None) -> GraspTask:
    """Close each finger along its layout's approach towards the grasp centre (default: the
    Allegro's, along the palm's z; see :func:`pregrasp_pose`)."""
    lay = _layout(layout)
    return GraspTask(center_W=center_W, approach_W={f: lay.approach(f) for f in lay.fingers})


def pregrasp_pose(
    hand: HandKinematics,
    center_W: np.ndarray,
    opening_m: float,
    layout: GraspLayout | None = None,
) -> np.ndarray:
    """Joints that open the hand around ``center_W``: each fingertip ``opening_m`` from it along
    the layout's approach axis, on its side (default: the Allegro's layout: the fingers beyond
    the centre along the palm's z, the thumb before it, so each closes roughly along z, opposing
    the others), solved by each finger's IK from the layout's pregrasp posture. Robot knowledge
    only.
    """
    lay = _layout(layout)
    q = np.array(lay.pregrasp_pose)
    for f in hand.fingers:
        target = lay.tip_target(f.name, center_W, opening_m)
        ik = f.ik(target, q[list(f.joint_indices)])
        if not ik.reachable:
            raise ConfigError(
                f"the {f.name} cannot open to {opening_m * 1e3:.0f} mm around the grasp centre "
                f"{np.round(center_W, 3).tolist()} (IK miss {ik.position_error_m * 1e3:.1f} mm)"
            )
        q[list(f.joint_indices)] = ik.q
    return q
