"""Small nodes and a fake plant shared by the runtime node tests (importable by a spawned
process)."""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping

import numpy as np

from inhand.control.interface import Command, Observation
from inhand.runtime.messages import Message, StreamSample
from inhand.runtime.node import Node
from inhand.runtime.node_config import Fault, NodeConfig, PeerWatch, StreamInput
from inhand.runtime.streams import Bus, ZenohBus, ZenohBusConfig
from inhand.sensors.readings import JointState

PERIOD_S = 0.01
STALE_S = 0.10
PEER_TIMEOUT_S = 0.30


class SensorNode(Node):
    """Publishes a 3-vector sample on ``dome/f1`` every tick (a dome's summed force)."""

    def on_tick(self, now: float, inputs: Mapping[str, Message]) -> None:
        values = np.array([0.0, 0.0, 0.2 + 0.01 * np.sin(now)])
        self.publish(
            "dome/f1",
            StreamSample(seq=self.next_seq("dome/f1"), stream="dome/f1", t=now, values=values),
        )


class FingerNode(Node):
    """A finger controller stand-in: drives a velocity from the dome stream; STOP zeroes it."""

    def __init__(self, config: NodeConfig, bus: Bus) -> None:
        super().__init__(config, bus)
        self.velocity = np.zeros(3)
        self.holds: list[tuple[float, Fault]] = []
        self.held_event = threading.Event()

    def on_tick(self, now: float, inputs: Mapping[str, Message]) -> None:
        sample = inputs.get("dome/f1")
        if isinstance(sample, StreamSample):
            self.velocity = np.array([0.0, 0.0, 0.01])  # pushing, m/s

    def safe_hold(self, fault: Fault) -> None:
        self.velocity = np.zeros(3)  # STOP: the fingertip holds its position
        self.holds.append((time.monotonic(), fault))
        self.held_event.set()


def sensor_config(name: str = "sensor") -> NodeConfig:
    return NodeConfig(name=name, period_s=PERIOD_S, outputs=("dome/f1",))


def finger_config(*, peers: tuple[str, ...] = ("sensor",), **kw: object) -> NodeConfig:
    return NodeConfig(
        name="finger",
        period_s=PERIOD_S,
        inputs=(StreamInput(key="dome/f1", stale_after_s=STALE_S),),
        peers=tuple(PeerWatch(name=p, timeout_s=PEER_TIMEOUT_S) for p in peers),
        hold_name="STOP",
        **kw,  # type: ignore[arg-type]
    )


def run_sensor_process(port: int, ready: threading.Event, stop: threading.Event) -> None:
    """A spawned process's entry: a sensor node on a zenoh bus listening on ``port``."""
    bus = ZenohBus(ZenohBusConfig(listen_port=port))
    node = SensorNode(sensor_config(), bus)
    ready.set()
    try:
        node.run(stop)
    finally:
        bus.close()


class FakePlant:
    """A 2-joint plant without physics: write sets the command, step advances the clock."""

    def __init__(self) -> None:
        self.dt = 0.002
        self.time = 0.0
        self.q_command = np.zeros(2)

    def read(self) -> Observation:
        joints = JointState(t=self.time, q=self.q_command.copy())
        return Observation(t=self.time, joints=joints, q_command=self.q_command.copy())

    def write(self, command: Command) -> None:
        self.q_command = np.asarray(command.q_target, dtype=float).copy()

    def step(self, n_steps: int = 1) -> None:
        self.time += n_steps * self.dt
