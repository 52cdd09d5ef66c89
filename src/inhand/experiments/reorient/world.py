"""The simulated world of a reorientation trial: the Allegro hand from the registry, an unknown
object, sensors, plant (the shared :mod:`~inhand.experiments.hand_world` with the Allegro's
mount pose and tactile-tip options)."""

from __future__ import annotations

import mujoco
import numpy as np

from inhand.experiments.hand_world import (
    HandWorld,
    TipSensorFactory,
    build_hand_world,
    choose_object,
)
from inhand.kinematics.hand import FingerKinematics
from inhand.models.hands import allegro
from inhand.models.objects import ObjectSpec
from inhand.models.registry import get_hand
from inhand.runtime.hosted_plant import HostedPlant, PlantHost
from inhand.runtime.plant_host import open_plant_host
from inhand.sensors.tactile_array import FOAM_THICKNESS_M, TactileArrayConfig, TactileArraySensor
from inhand.sensors.taxel_shear import TaxelShearConfig
from inhand.sim.truth import Truth

from .config import ReorientExperimentConfig

__all__ = [
    "ReorientWorld",
    "TrialHost",
    "build_world",
    "choose_object",
    "hand_reach_m",
    "hosted_trial_plant",
    "hosted_world",
    "open_trial_plant",
    "trial_object",
    "trial_world",
]

_ROBOT = "allegro"
"""The registered hand of the reorientation trials (its builder options are Allegro's)."""

ReorientWorld = HandWorld
"""The pieces of one trial (the shared hand world)."""

TrialHost = PlantHost[Truth]
"""A trial's hosted plant (:func:`open_trial_plant`)."""


def build_world(
    config: ReorientExperimentConfig,
    obj: ObjectSpec,
    sensor_rng: np.random.Generator,
    mount: allegro.HandMount = allegro.HandMount.PALM_UP,
) -> ReorientWorld:
    """Compile the scene (hand at ``mount``, object held out at the grasp centre) and its plant."""
    tips = allegro.TactileTips() if config.fingertip_sensor == "tactile" else None
    robot = get_hand(_ROBOT)
    return build_hand_world(
        robot,
        obj,
        config.world,
        sensor_rng,
        spec=allegro.build_allegro_hand(mount, tactile_tips=tips),
        tip_geoms={
            f: allegro.tip_geom_name(f, tactile=tips is not None) for f in allegro.FINGER_NAMES
        },
        tip_sensor=None if tips is None else _tactile_factory(config, tips),
    )


def hand_reach_m() -> float:
    """How far from the palm the trials' hand reaches, m (its robot description's chains)."""
    return get_hand(_ROBOT).kinematics().reach_m


def trial_world(config: ReorientExperimentConfig) -> ReorientWorld:
    """The world of the trial ``config`` describes, its object and sensor noise drawn from
    ``config.seed`` (deterministic: every process builds the same world from the same config)."""
    _, sensor_seq = np.random.SeedSequence(config.seed).spawn(2)
    return build_world(
        config, trial_object(config), np.random.default_rng(sensor_seq), config.hand_mount
    )


def trial_object(config: ReorientExperimentConfig) -> ObjectSpec:
    """The trial's object: the catalog's, or for ``"random"`` the one ``config.seed`` draws
    (the same draw :func:`trial_world` builds)."""
    object_seq, _ = np.random.SeedSequence(config.seed).spawn(2)
    return choose_object(config.object_name, np.random.default_rng(object_seq))


def hosted_world(world: ReorientWorld) -> HostedPlant[Truth]:
    """The world's plant as a runtime host serves it: its truth, and the hand-over release as
    the ``release_object`` action."""
    plant = world.plant
    return HostedPlant(
        plant=plant, truth=plant.truth, actions={"release_object": plant.release_object}
    )


def hosted_trial_plant(config: ReorientExperimentConfig) -> HostedPlant[Truth]:
    """The trial's plant factory for :func:`~inhand.runtime.plant_host.open_plant_host` (a
    plant process builds :func:`trial_world` from ``config``)."""
    return hosted_world(trial_world(config))


def open_trial_plant(config: ReorientExperimentConfig, world: ReorientWorld) -> TrialHost:
    """The trial's plant over ``config.transport``: ``world``'s own plant (``local``,
    ``inproc``) or the same world built in a plant process (``zenoh``)."""
    return open_plant_host(config.transport, hosted_trial_plant, config, built=hosted_world(world))


def _tactile_factory(
    config: ReorientExperimentConfig, tips: allegro.TactileTips
) -> TipSensorFactory:
    """Each finger's taxel dome (:func:`_tactile_sensor`) as the hand world builds it."""

    def make(finger: FingerKinematics, model: mujoco.MjModel) -> TactileArraySensor:
        return _tactile_sensor(config, finger.name, tips, model)

    return make


def _tactile_sensor(
    config: ReorientExperimentConfig,
    finger: str,
    tips: allegro.TactileTips,
    model: mujoco.MjModel,
) -> TactileArraySensor:
    """The taxel dome of ``finger``: the array's defaults (2 mN noise, 5 mN threshold, 4 N
    range per taxel, 12-bit ADC, the assumed 3 mm foam) at ``config.tactile_rate_hz``, with the
    shear channel's defaults (5 mN noise, 2 N range) unless ``config.tactile_shear`` is off."""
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
            shear=TaxelShearConfig() if config.tactile_shear else None,
        ),
        model,
    )
