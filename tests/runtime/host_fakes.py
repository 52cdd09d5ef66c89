"""A small deterministic plant for the plant-host tests (importable by a spawned process; no
MuJoCo, so a plant process starts quickly)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from multiprocessing.connection import Connection

import numpy as np

from inhand.control.interface import Command, Observation
from inhand.errors import ConfigError
from inhand.runtime.hosted_plant import HostedPlant
from inhand.runtime.plant_host import open_plant_host
from inhand.sensors.readings import JointState


@dataclass(frozen=True, kw_only=True)
class FakeConfig:
    """seed: noise of the hidden state; fail: the factory raises (a world that cannot be built)."""

    seed: int = 0
    fail: bool = False


@dataclass(frozen=True, kw_only=True)
class FakeTruth:
    """What only the experiment may read: the hidden object's position and whether it is let go."""

    t: float
    hidden: np.ndarray
    released: bool


class LagPlant:
    """Two joints following their targets with a first-order lag; a hidden object follows the
    joints with seeded noise (the ground truth)."""

    dt = 0.01

    def __init__(self, seed: int) -> None:
        self._rng = np.random.default_rng(seed)
        self._t = 0.0
        self._q = np.zeros(2)
        self._target = np.zeros(2)
        self.hidden = np.zeros(2)
        self.released = False

    @property
    def time(self) -> float:
        return self._t

    def read(self) -> Observation:
        joints = JointState(t=self._t, q=self._q.copy(), names=("a", "b"))
        return Observation(t=self._t, joints=joints, q_command=self._target.copy())

    def write(self, command: Command) -> None:
        self._target = np.asarray(command.q_target, dtype=float).copy()

    def step(self, n_steps: int = 1) -> None:
        for _ in range(n_steps):
            self._q += 0.3 * (self._target - self._q)
            gain = 0.05 if self.released else 0.5
            self.hidden += gain * (self._q - self.hidden) + self._rng.normal(0.0, 1e-3, 2)
            self._t += self.dt

    def truth(self) -> FakeTruth:
        return FakeTruth(t=self._t, hidden=self.hidden.copy(), released=self.released)

    def release(self) -> None:
        self.released = True


def fake_plant(config: FakeConfig) -> HostedPlant[FakeTruth]:
    """The plant factory."""
    if config.fail:
        raise ConfigError("this world cannot be built (seed 13 on purpose)")
    plant = LagPlant(config.seed)
    return HostedPlant(plant=plant, truth=plant.truth, actions={"release": plant.release})


def open_and_die(pids: Connection) -> None:
    """A parent that opens a zenoh plant host, reports the plant process's id and dies without
    closing anything (as a killed parent would)."""
    host = open_plant_host("zenoh", fake_plant, FakeConfig())
    host.plant.read()
    pids.send(getattr(host, "pid", None))
    os._exit(3)
