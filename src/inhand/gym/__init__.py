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

ENV_IDS = ("InHand-AllegroReorient-v0", "InHand-S4Threshold-v0")
"""The registered environment ids."""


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


for _id, _entry in zip(ENV_IDS, (_reorient, _threshold), strict=True):
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry)
