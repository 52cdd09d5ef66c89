"""The plant's per-step health check: MuJoCo's bad warnings and a non-finite state stop a run."""

from __future__ import annotations

import math

import mujoco
import pytest

from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.world import trial_world
from inhand.sim.plant import SimulationFailure


@pytest.fixture(scope="module")
def world():
    return trial_world(ReorientExperimentConfig())


def test_a_bad_warning_stops_the_step_and_a_harmless_one_does_not(world) -> None:
    plant = world.plant
    counts = plant.data.warning
    counts[int(mujoco.mjtWarning.mjWARN_INERTIA)].number = 3  # a model warning, not a failing step
    plant.step(2)
    counts[int(mujoco.mjtWarning.mjWARN_BADQACC)].number = 1
    with pytest.raises(SimulationFailure, match="mjWARN_BADQACC"):
        plant.step(1)
    counts[int(mujoco.mjtWarning.mjWARN_BADQACC)].number = 0
    counts[int(mujoco.mjtWarning.mjWARN_INERTIA)].number = 0


def test_a_non_finite_state_stops_the_step(world) -> None:
    plant = world.plant
    plant.step(1)
    plant.data.qvel[0] = math.nan
    with pytest.raises(SimulationFailure, match=r"mjWARN_BADQ|non-finite"):
        plant.step(1)
