"""A hand world can be decorated before it compiles and given extra sensors (a tagged object
under a camera, as s2's controller on the Allegro needs)."""

from __future__ import annotations

import mujoco
import numpy as np

from inhand.experiments.hand_world import HandWorldConfig, build_hand_world
from inhand.models.objects import get_object
from inhand.models.registry import get_hand
from inhand.models.scene import OBJECT_BODY
from inhand.sensors.readings import Reading


class _Height:
    name = "object_height"

    def __init__(self, model: mujoco.MjModel) -> None:
        self._site = model.site("on_top").id

    def read(self, data: mujoco.MjData, rng: np.random.Generator) -> Reading:
        self.z = float(data.site_xpos[self._site][2])
        return Reading(t=float(data.time))


def test_decorate_runs_before_compiling_and_extra_sensors_are_read() -> None:
    made: list[_Height] = []

    def decorate(spec: mujoco.MjSpec) -> None:
        spec.body(OBJECT_BODY).add_site(name="on_top", pos=[0.0, 0.0, 0.025])

    def extra(model: mujoco.MjModel) -> list[_Height]:
        made.append(_Height(model))
        return made

    world = build_hand_world(
        get_hand("allegro"),
        get_object("cube_50"),
        HandWorldConfig(),
        np.random.default_rng(0),
        decorate=decorate,
        extra_sensors=extra,
    )
    assert "object_height" in world.plant.read().readings
    obj_z = float(world.plant.data.xpos[world.model.body(OBJECT_BODY).id][2])
    assert abs(made[0].z - obj_z - 0.025) < 1e-9  # the site sits on the object
