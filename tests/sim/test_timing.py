"""The bare-physics replay of a closed loop (``inhand bench reorient``'s own-physics figure)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.sim.timing import StateTape, replayed_again_step_us, replayed_step_us

_XML = """
<mujoco>
  <option timestep="0.002"/>
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
    <body name="arm" pos="0 0 0.3">
      <joint name="hinge" type="hinge" axis="0 1 0" damping="0.1"/>
      <geom type="capsule" fromto="0 0 0 0.2 0 -0.25" size="0.02"/>
    </body>
    <body name="box" pos="0.1 0 0.05"><freejoint/><geom type="box" size="0.04 0.04 0.04"/></body>
  </worldbody>
  <actuator><position joint="hinge" kp="20"/></actuator>
</mujoco>
"""


def test_the_tape_replays_the_loops_own_physics() -> None:
    """Restoring tick k's recorded state and stepping a tick's physics gives tick k+1's state
    bit for bit: the tape holds the very steps the loop took, commands and contacts included."""
    model = mujoco.MjModel.from_xml_string(_XML)
    data = mujoco.MjData(model)
    tape, substeps, rng = StateTape(model), 5, np.random.default_rng(0)
    for _ in range(60):  # a "controller" that changes its command every tick
        data.ctrl[0] = rng.uniform(-1.0, 1.0)
        tape.record(data)
        for _ in range(substeps):
            mujoco.mj_step(model, data)
    replay = mujoco.MjData(model)
    n = 0
    for before, after in zip(tape.states, tape.states[1:], strict=False):
        mujoco.mj_setState(model, replay, before, mujoco.mjtState.mjSTATE_INTEGRATION)
        for _ in range(substeps):
            mujoco.mj_step(model, replay)
        np.testing.assert_array_equal(replay.qpos, _qpos(model, after))
        n += replay.ncon
    assert n > 0  # the box lay on the floor: contacts were replayed too
    us = replayed_step_us(tape, substeps)
    assert math.isfinite(us) and us > 0


def _qpos(model: mujoco.MjModel, state: np.ndarray) -> np.ndarray:
    d = mujoco.MjData(model)
    mujoco.mj_setState(model, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    return d.qpos.copy()


def test_an_empty_tape_is_refused() -> None:
    model = mujoco.MjModel.from_xml_string(_XML)
    with pytest.raises(ConfigError, match="recorded states"):
        replayed_step_us(StateTape(model), 5)


def test_a_tape_replaying_while_it_records_replays_every_state_once() -> None:
    """Batches of ``replay_every`` states are stepped as they fill (so a loop and its replay
    are sampled over the same seconds); the end replays the rest; each state's steps are
    timed once, and ``record`` says how long it took so the loop can leave it out."""
    model = mujoco.MjModel.from_xml_string(_XML)
    data = mujoco.MjData(model)
    tape = StateTape(model, substeps=5, replay_every=7)
    spent = []
    for k in range(30):
        data.ctrl[0] = 0.5 * math.sin(0.3 * k)
        spent.append(tape.record(data))
        assert tape.replayed == 7 * ((k + 1) // 7)  # replayed in whole batches as they fill
        for _ in range(5):
            mujoco.mj_step(model, data)
    assert all(s > 0.0 for s in spent) and tape.replay_s < sum(spent)
    us = replayed_step_us(tape)
    assert tape.replayed == 30 and math.isfinite(us) and us > 0
    with pytest.raises(ConfigError, match="replays 5 substeps"):
        replayed_step_us(tape, 4)
    kept = tape.replay_s
    assert replayed_again_step_us(tape) > 0 and tape.replay_s == kept  # its own figure
