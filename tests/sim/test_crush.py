"""The plant marks a fragile object broken when one contact's normal force exceeds its limit."""

import numpy as np
import pytest

from inhand.control.grasp_acquisition import GraspAcquisition, GraspConfig
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.world import build_world
from inhand.loop.phase import run_phase
from inhand.loop.safety import SafetyConfig, SafetyFilter
from inhand.models.objects import ObjectSpec


@pytest.mark.parametrize(("crush_n", "broken"), [(3.0, True), (200.0, False)])
def test_grasping_a_fragile_object_breaks_it_only_above_its_crush_force(crush_n, broken):
    obj = ObjectSpec(name="fragile", shape="box", size=(0.025, 0.025, 0.025), mass=0.1,
                     friction=1.0, crush_force=crush_n)  # fmt: skip
    cfg = ReorientExperimentConfig()
    world = build_world(cfg, obj, np.random.default_rng(0))
    grasp = GraspAcquisition(GraspConfig(), world.hand)
    grasp.reset(world.plant.read(), world.grasp_task())
    safety = SafetyFilter(
        SafetyConfig(q_lower=world.hand.lower, q_upper=world.hand.upper),
        world.plant.read().q_command,
    )
    run_phase(world.plant, grasp, safety, control_dt=0.01, duration_s=2.0)
    truth = world.plant.truth()
    assert truth.hand_object_normal_force > 5.0  # the hand really squeezes (about 15 N)
    assert truth.object_broken is broken
    # the limit is per contact: the peak one-body force lies between a quarter and all of the
    # total (four fingers share it) and is above the limit exactly when the object broke
    assert truth.hand_object_normal_force / 4 < truth.peak_contact_force_n
    assert (truth.peak_contact_force_n > crush_n) is broken
