"""The s1 controllers, unchanged, drive the Gymnasium environment ``InHand-AllegroReorient-v0``.

Grasp acquisition closes the hand until it holds, the hand-over lets go, then the circular
reorientation turns the object about x; the environment's reward sums to the rotation achieved.
The controllers take the environment's unflattened observation (``env.unwrapped.observation``)
and their command is the action. Run it: ``.venv/bin/python examples/gym_s1.py --steps 300``.
"""

from __future__ import annotations

import argparse

import gymnasium
import numpy as np

import inhand.gym
from inhand.control.circular_reorientation import CircularReorientation
from inhand.control.grasp_acquisition import GraspAcquisition
from inhand.control.interface import Status
from inhand.control.tasks import ReorientTask
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.world import trial_world


def main(steps: int, seed: int) -> float:
    """Grasp, let go of the hand-over, rotate for ``steps`` control periods; the rotation
    achieved, deg (the sum of the rewards)."""
    env = gymnasium.make("InHand-AllegroReorient-v0")
    base = env.unwrapped
    assert isinstance(base, inhand.gym.PlantEnv)
    env.reset(seed=seed)
    config = ReorientExperimentConfig(seed=seed)
    world = trial_world(config)  # robot knowledge only: the hand's kinematics and the grasp task
    grasp = GraspAcquisition(config.grasp, world.hand)
    grasp.reset(base.observation, world.grasp_task())
    for _ in range(int(config.handover.grasp_time_limit_s / config.control_dt)):
        command, status = grasp.step(base.observation)
        env.step(command.q_target)
        if status.code is Status.HOLDING:
            break
    base.release_object()
    rotate = CircularReorientation(config.controller, world.hand)
    task = ReorientTask(axis_W=np.asarray(config.axis_W), angle_rad=np.radians(config.angle_deg))
    rotate.reset(base.observation, task)
    total = 0.0
    for _ in range(steps):
        command, status = rotate.step(base.observation)
        _, reward, terminated, truncated, info = env.step(command.q_target)
        total += float(reward)
        if terminated or truncated or status.code.is_terminal:
            print(f"episode ends: {info.get('termination') or status.code.value}")
            break
    env.close()
    print(f"rotation achieved about x: {np.degrees(total):.2f} deg in {steps} steps at most")
    return float(np.degrees(total))


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=1500, help="control periods of rotation")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    main(a.steps, a.seed)
