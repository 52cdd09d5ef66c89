"""inhand.gym: the project's simulated worlds as Gymnasium environments.

``import inhand.gym`` registers them; then ``gymnasium.make("InHand-AllegroReorient-v0")``.
Observations are what the project's controllers see (encoders, the targets last sent, every
sensor reading's arrays), actions are joint targets (:mod:`inhand.gym.plant_env`); the worlds
and their rewards are in :mod:`inhand.gym.worlds`.
"""

from __future__ import annotations

from typing import Any

import gymnasium

from inhand.gym.plant_env import EnvSettings, GymWorld, PlantEnv, flatten_observation

__all__ = ["ENV_IDS", "EnvSettings", "GymWorld", "PlantEnv", "flatten_observation"]

ENV_IDS = (
    "InHand-AllegroReorient-v0",
    "InHand-S4Threshold-v0",
    "InHand-KukaPairVisuotactile-v0",
    "InHand-LeapRigidity-v0",
    "InHand-PlanarDualArmHaptic-v0",
)
"""The registered environment ids: one per robot world (s1, s4, s2, s3, s5)."""


def _reorient(**kwargs: Any) -> PlantEnv:
    from inhand.gym.worlds import make_reorient_world

    settings = EnvSettings(control_dt=0.01, max_steps=3000, release_at_s=kwargs.get("release_at_s"))
    return PlantEnv(make_reorient_world, settings)


def _threshold(**kwargs: Any) -> PlantEnv:
    from inhand.gym.worlds import make_threshold_world

    obj = kwargs.get("object_name", "paper-box")
    settings = EnvSettings(
        control_dt=0.0025, max_steps=8000, release_at_s=kwargs.get("release_at_s")
    )
    return PlantEnv(lambda seed: make_threshold_world(seed, obj), settings)


def _visuotactile(**kwargs: Any) -> PlantEnv:
    from inhand.gym.more_worlds import make_visuotactile_world

    # the object rests on its pedestal: no hand-over to let go (the checks run from the start)
    return PlantEnv(make_visuotactile_world, EnvSettings(control_dt=0.008, max_steps=2500,
                                                         release_at_s=0.0))  # fmt: skip


def _rigidity(**kwargs: Any) -> PlantEnv:
    from inhand.gym.more_worlds import make_rigidity_world

    settings = EnvSettings(control_dt=0.02, max_steps=1500, release_at_s=kwargs.get("release_at_s"))
    return PlantEnv(make_rigidity_world, settings)


def _haptic(**kwargs: Any) -> PlantEnv:
    from inhand.gym.more_worlds import make_haptic_world

    return PlantEnv(make_haptic_world, EnvSettings(control_dt=0.005, max_steps=4000,
                                                   release_at_s=0.0))  # fmt: skip


_ENTRIES = (_reorient, _threshold, _visuotactile, _rigidity, _haptic)
for _id, _entry in zip(ENV_IDS, _ENTRIES, strict=True):
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry)
