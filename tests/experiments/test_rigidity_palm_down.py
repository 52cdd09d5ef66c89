"""s3 with the palm down: every fingertip closes onto the egg's shell, not past it.

With the palm down the index fingertip meets the egg's flank and slides along it while its
push rises; a stall rule that waited for it to stop let the ring slide off the egg and
"touch" at its reach, where the press test found no k (a FAULT).
"""

from __future__ import annotations

import numpy as np

from inhand.control.interface import Status
from inhand.experiments.rigidity.config import RigidityRunConfig
from inhand.experiments.rigidity.run import _Run


def test_the_palm_down_grasp_touches_the_egg_with_every_finger_and_finds_k() -> None:
    cfg = RigidityRunConfig(task="egg", palm="down", baseline=False)
    run = _Run(cfg, "method", None)
    hw, plant = run.world.hand_world, run.world.hand_world.plant
    code = run.grasp()
    assert code is Status.HOLDING, run.trial.failure
    k_mm_per_n = run.ctl.stiffness_m_per_n[:, 0] * 1e3
    assert np.all((k_mm_per_n > 1.0) & (k_mm_per_n < 15.0)), k_mm_per_n
    truth = plant.truth()
    assert all(truth.finger_in_contact[f.name] for f in hw.hand.fingers), truth.finger_in_contact
    # each dome centre lies within a dome's reach of the shell: the egg's largest semi-axis
    # plus the dome radius plus 3 mm
    reach_m = max(hw.obj.size) + max(f.tip_radius for f in hw.hand.fingers) + 0.003
    tips_B = hw.hand.tip_centres(np.asarray(plant.read().joints.q, dtype=float))
    assert np.all(np.linalg.norm(tips_B - np.asarray(hw.center_B), axis=1) < reach_m)
