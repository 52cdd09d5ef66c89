"""A Gymnasium environment over any simulated world of the project: what a controller sees in,
joint targets out.

:class:`PlantEnv` wraps a :class:`GymWorld` (a SimPlant, its robot's joint limits, the hand-over
release, and the task's reward and termination read from ground truth). Observations are the
controller's own :class:`~inhand.control.interface.Observation` flattened into a ``Dict`` of
float arrays: ``q`` (encoders), ``q_command`` (the targets last sent) and one entry per array
field of every sensor reading (``f"{sensor}/{field}"``: fingertip forces, dome element forces,
taxels...). The unflattened Observation is :attr:`PlantEnv.observation`, so a project
controller can drive the environment unchanged (``examples/gym_s1.py``). Actions are joint position
targets, clipped to the joint limits. One step is one control period. The reward and the
termination come from the world's task (ground truth, as a training world does); a diverged
simulation terminates the episode with ``info["failure"]``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from inhand.control.interface import Command, Observation
from inhand.errors import ConfigError, PlantFailure
from inhand.sim.plant import SimPlant
from inhand.sim.truth import Truth

__all__ = ["GymWorld", "PlantEnv", "flatten_observation"]

FloatArray = NDArray[np.float64]


class GymWorld(Protocol):
    """What :class:`PlantEnv` needs of a world (built fresh for each episode)."""

    @property
    def plant(self) -> SimPlant: ...

    @property
    def q_lower(self) -> FloatArray: ...

    @property
    def q_upper(self) -> FloatArray: ...

    def reward(self, before: Truth, after: Truth) -> float:
        """The step's reward from the truth before and after it."""
        ...

    def terminated(self, truth: Truth) -> str:
        """Why the episode ends now ("" while it goes on): dropped, crushed, goal reached."""
        ...


@dataclass(frozen=True, kw_only=True)
class EnvSettings:
    """One environment's timing.

    Attributes:
        control_dt: seconds per step (the method's control period).
        max_steps: steps before the episode is truncated.
        release_at_s: the hand-over lets go at this simulated time, s (None: never by itself;
            ``PlantEnv.release_object()`` lets go).
    """

    control_dt: float
    max_steps: int
    release_at_s: float | None = None


def flatten_observation(observation: Observation) -> dict[str, FloatArray]:
    """The observation as named float arrays (module docstring)."""
    out = {
        "q": np.array(observation.joints.q, dtype=np.float64),
        "q_command": np.array(observation.q_command, dtype=np.float64),
    }
    for name in sorted(observation.readings):
        reading = observation.readings[name]
        for f in dataclasses.fields(reading):
            value = getattr(reading, f.name)
            if isinstance(value, np.ndarray) and value.dtype.kind in "fbiu":
                out[f"{name}/{f.name}"] = np.array(value, dtype=np.float64)  # a copy
    return out


class PlantEnv(gymnasium.Env[dict[str, FloatArray], FloatArray]):
    """A world as a Gymnasium environment (module docstring).

    Args:
        make_world: builds the episode's world from a seed (object and sensor noise).
        settings: the step length, episode length and hand-over release.
    """

    metadata = {"render_modes": []}  # noqa: RUF012 (Gymnasium's own class attribute)

    def __init__(self, make_world: Callable[[int], GymWorld], settings: EnvSettings) -> None:
        if not (settings.control_dt > 0 and settings.max_steps >= 1):
            raise ConfigError(f"need control_dt > 0 and max_steps >= 1, got {settings}")
        self._make_world = make_world
        self.settings = settings
        self.world = make_world(0)
        obs = self.world.plant.read()
        self.observation_space = spaces.Dict(  # type: ignore[assignment]
            {
                k: spaces.Box(-np.inf, np.inf, shape=v.shape, dtype=np.float64)
                for k, v in flatten_observation(obs).items()
            }
        )
        lo = np.asarray(self.world.q_lower, dtype=np.float64)
        hi = np.asarray(self.world.q_upper, dtype=np.float64)
        self.action_space = spaces.Box(lo, hi, dtype=np.float64)
        self._lo, self._hi = lo, hi
        self._steps = 0
        self._released = False
        self.observation: Observation = obs
        """The last observation as the project's controllers take it (unflattened)."""

    @property
    def plant(self) -> SimPlant:
        """The episode's plant (for a project controller's own loop; see ``examples``)."""
        return self.world.plant

    def release_object(self) -> None:
        """Let go of the hand-over now."""
        if not self._released:
            self.world.plant.release_object()
            self._released = True

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, FloatArray], dict[str, Any]]:
        """A fresh world for ``seed`` (the same seed, the same episode)."""
        super().reset(seed=seed)
        episode_seed = int(self.np_random.integers(2**31)) if seed is None else int(seed)
        self.world = self._make_world(episode_seed)
        self._steps = 0
        self._released = False
        self.observation = obs = self.world.plant.read()
        return flatten_observation(obs), {"seed": episode_seed}

    def step(
        self, action: FloatArray
    ) -> tuple[dict[str, FloatArray], float, bool, bool, dict[str, Any]]:
        """Send ``action`` (joint targets, clipped to the limits) for one control period."""
        plant = self.world.plant
        q = np.clip(np.asarray(action, dtype=np.float64), self._lo, self._hi)
        before = plant.truth()
        info: dict[str, Any] = {}
        try:
            plant.write(Command(q_target=q))
            plant.step(max(1, round(self.settings.control_dt / plant.dt)))
        except PlantFailure as exc:
            self.observation = obs = plant.read()
            info["failure"] = str(exc)
            return flatten_observation(obs), 0.0, True, False, info
        release = self.settings.release_at_s
        if release is not None and plant.time >= release:
            self.release_object()
        self._steps += 1
        after = plant.truth()
        why = self.world.terminated(after) if self._released else ""
        self.observation = obs = plant.read()
        if why:
            info["termination"] = why
        truncated = self._steps >= self.settings.max_steps and not why
        return (
            flatten_observation(obs),
            float(self.world.reward(before, after)),
            bool(why),
            truncated,
            info,
        )
