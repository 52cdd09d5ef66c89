"""The run-scoped world watcher: nobody by default, set for a block and restored after it, and
told of the model and data of every plant built while it is set."""

from __future__ import annotations

import mujoco
import numpy as np

from inhand.experiments.grasp.config import GraspExperimentConfig
from inhand.experiments.hand_world import HandWorldConfig, build_hand_world
from inhand.models.objects import get_object
from inhand.models.registry import get_hand
from inhand.sim.watch import StepHook, watching, world_built


class Recording:
    def __init__(self) -> None:
        self.worlds: list[tuple[mujoco.MjModel, mujoco.MjData]] = []
        self.steps = 0

    def world_built(self, model: mujoco.MjModel, data: mujoco.MjData) -> StepHook | None:
        self.worlds.append((model, data))

        def hook() -> None:
            self.steps += 1

        return hook


def _model() -> mujoco.MjModel:
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0])
    return spec.compile()


def test_nobody_watches_by_default_and_the_previous_watcher_comes_back() -> None:
    model = _model()
    assert world_built(model, mujoco.MjData(model)) is None
    outer, inner = Recording(), Recording()
    with watching(outer):
        with watching(inner):
            world_built(model, mujoco.MjData(model))
        world_built(model, mujoco.MjData(model))
        with watching(None):
            assert world_built(model, mujoco.MjData(model)) is None
    assert world_built(model, mujoco.MjData(model)) is None
    assert (len(outer.worlds), len(inner.worlds)) == (1, 1)


def test_a_plant_tells_the_watcher_its_own_model_and_data_and_calls_it_after_steps() -> None:
    watcher = Recording()
    cfg = GraspExperimentConfig()
    with watching(watcher):
        world = build_hand_world(
            get_hand(cfg.robot),
            get_object("cube_50"),
            HandWorldConfig(),
            np.random.default_rng(0),
        )
    plant = world.plant
    assert len(watcher.worlds) == 1
    model, data = watcher.worlds[0]
    assert model is plant.model and data is plant.data
    plant.step(5)
    plant.step(5)
    assert watcher.steps == 2  # once per step call, after the steps
    assert data.time == plant.time
