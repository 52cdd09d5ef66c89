"""The registered Gymnasium environments pass Gymnasium's checker, repeat an episode for a
seed, and the s1 controllers turn the object through one (examples/gym_s1.py)."""

from __future__ import annotations

import runpy
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from inhand.gym import ENV_IDS, PlantEnv

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "gym_s1.py"


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_each_environment_passes_gymnasiums_checker(env_id: str) -> None:
    env = gymnasium.make(env_id, release_at_s=0.2)
    check_env(env.unwrapped, skip_render_check=True)
    assert isinstance(env.unwrapped, PlantEnv)
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert set(obs) >= {"q", "q_command"}


def test_a_seed_repeats_its_episode() -> None:
    def rollout() -> list[np.ndarray]:
        env = gymnasium.make("InHand-S4Threshold-v0")
        obs, _ = env.reset(seed=5)
        hold = obs["q_command"]
        out = []
        for _ in range(40):
            obs, reward, *_ = env.step(hold)
            out.append(np.concatenate([obs["q"], obs["f1_dome/normal_force_n"], [reward]]))
        return out

    a, b = rollout(), rollout()
    assert all(x.tobytes() == y.tobytes() for x, y in zip(a, b, strict=True))


def test_the_s1_controllers_rotate_the_object_through_the_environment() -> None:
    example = runpy.run_path(str(EXAMPLE))
    achieved_deg = example["main"](steps=250, seed=0)
    assert 3.0 < achieved_deg < 40.0  # about x, toward the 35 deg goal (measured 13.7 in 400)


@pytest.mark.parametrize(
    ("env_id", "steps"),
    [("InHand-KukaPairVisuotactile-v0", 60), ("InHand-PlanarDualArmHaptic-v0", 100)],
)
def test_holding_still_leaves_the_object_where_it_was(env_id: str, steps: int) -> None:
    """Holding the first command: the object rests (s2: on its pedestal; s5: between the
    hands), the episode goes on and the reward is the object's own (near-zero) motion."""
    env = gymnasium.make(env_id)
    obs, _ = env.reset(seed=1)
    plant = env.unwrapped.plant
    p0 = plant.truth().X_PO[:3, 3].copy()
    total = 0.0
    for _ in range(steps):
        obs, reward, terminated, _, info = env.step(obs["q_command"])
        total += reward
        assert not terminated, info
    drift = float(np.linalg.norm(plant.truth().X_PO[:3, 3] - p0))
    assert drift < 2e-3, drift
    assert abs(total) < 0.05


def test_the_leap_world_ends_dropped_when_the_hand_lets_the_cup_fall() -> None:
    """s3's world: the open hand never holds the cup, so once the hand-over lets go it falls and
    the episode ends 'dropped' with the penalty."""
    env = gymnasium.make("InHand-LeapRigidity-v0", release_at_s=0.1)
    obs, _ = env.reset(seed=0)
    q_open = env.unwrapped.world.q_lower * 0.0 + obs["q_command"]
    for _ in range(200):
        obs, reward, terminated, _, info = env.step(q_open)
        if terminated:
            break
    assert terminated and info["termination"] == "dropped"
    assert reward <= -1.0
