"""The controller nodes of ``inhand up threshold`` (s4 Fig. 7): the tactile sensor controller,
the finger controller and the arm controller, each a runtime :class:`~inhand.runtime.node.Node`
with its streams (layouts in :mod:`~inhand.experiments.threshold.links`); the simulated plant's
node is :mod:`~inhand.experiments.threshold.plant_node`.

Safe holds: the finger node STOPs (zero joint rates, the targets held) when the joints or a
dome's pins go stale or the sensor or arm node is lost; the arm node holds the hand when the
joints or the finger's state go stale or the finger node is lost; the plant holds every joint
where it is when a command stream goes stale or a controller node is lost. Every hold latches:
the operator restarts the run.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Status
from inhand.control.threshold_config import ThresholdConfig, TouchTask
from inhand.control.threshold_grasp import PHASES, FingerSequencer
from inhand.control.threshold_nodes import (
    ArmController,
    NormalForceRequest,
    PinStatusRequest,
    TactileSensorController,
)
from inhand.runtime.messages import Message, StreamSample
from inhand.runtime.node import Node
from inhand.runtime.node_config import Fault, NodeConfig, PeerWatch, StreamInput
from inhand.runtime.streams import Bus
from inhand.sensors.dome_layout import DomeLayout
from inhand.sensors.readings import OpticalDomeReading, Reading

from .links import STATUS_CODES, StreamSensorLink, pack_pins

__all__ = [
    "FINGERS",
    "NODE_NAMES",
    "ArmNode",
    "FingerNode",
    "SensorNode",
    "UpTimings",
    "publish_sample",
    "stream_values",
]

FloatArray = NDArray[np.float64]
FINGERS = ("f1", "f2")
NODE_NAMES = ("plant", "sensor", "finger", "arm")


@dataclass(frozen=True, kw_only=True)
class UpTimings:
    """Periods and staleness limits of the nodes, s.

    Attributes:
        plant_period_s: the plant's loop (the servo drivers' 2.5 ms).
        controller_period_s: the sensor, finger and arm controllers' loop (Table 2: 25 ms).
        joints_stale_s: the joints stream is stale after this.
        pins_stale_s: a dome's pins stream (40 Hz) is stale after this (four frames).
        command_stale_s: a command stream is stale after this.
        peer_timeout_s: a node whose heartbeat is silent this long is lost.
    """

    plant_period_s: float = 0.0025
    controller_period_s: float = 0.025
    joints_stale_s: float = 0.1
    pins_stale_s: float = 0.1
    command_stale_s: float = 0.15
    peer_timeout_s: float = 0.3


def publish_sample(
    node: Node,
    key: str,
    t: float,
    values: FloatArray,
    readings: Mapping[str, Reading] | None = None,
) -> None:
    msg = StreamSample(
        seq=node.next_seq(key), stream=key, t=float(t), values=values, readings=readings or {}
    )
    node.publish(key, msg)


def stream_values(inputs: Mapping[str, Message], key: str) -> tuple[float, FloatArray] | None:
    m = inputs.get(key)
    if not isinstance(m, StreamSample):
        return None
    return float(m.t), np.asarray(m.values, dtype=float)


# -- sensor controller ---------------------------------------------------------------------------
class SensorNode(Node):
    """The tactile sensor controller (Sec. V.B): folds each dome frame in and answers the
    finger controller's standing request every 25 ms (``pins/<finger>``)."""

    def __init__(
        self,
        config: ThresholdConfig,
        bus: Bus,
        timings: UpTimings,
        allowed: frozenset[str] | None = None,
    ) -> None:
        super().__init__(
            NodeConfig(
                name="sensor",
                period_s=timings.controller_period_s,
                inputs=tuple(
                    StreamInput(key=f"dome/{f}", stale_after_s=timings.pins_stale_s)
                    for f in FINGERS
                ),
                outputs=tuple(f"pins/{f}" for f in FINGERS),
                allowed_senders=allowed,
                hold_name="stop answering",
            ),
            bus,
        )
        self.layout = DomeLayout()
        self.controller = TactileSensorController(FINGERS, self.layout, config)
        self._touching = dict.fromkeys(FINGERS, False)

    def on_tick(self, now: float, inputs: Mapping[str, Message]) -> None:
        for f in FINGERS:
            m = inputs.get(f"dome/{f}")
            if isinstance(m, StreamSample):
                reading = m.readings.get("dome")
                if isinstance(reading, OpticalDomeReading):
                    self.controller.ingest(f, reading)
            pins = self.controller.pin_status(PinStatusRequest(f))
            forces = self.controller.normal_forces(NormalForceRequest(f))
            if pins.in_contact != self._touching[f]:
                self._touching[f] = pins.in_contact
                what = "touches" if pins.in_contact else "lets go"
                self.log.info("sensor: dome %s %s (%.2f N)", f, what, forces.total_normal_n)
            publish_sample(self, f"pins/{f}", pins.t or 0.0, pack_pins(pins, forces))


# -- finger controller -------------------------------------------------------------------------
class FingerNode(Node):
    """The finger controller (Sec. V.A): its connection module reads the sensor node's pins,
    its thinking routines run the s4 sequence, its hand/finger control module sends joint
    targets and rates (Eq. 14)."""

    def __init__(
        self,
        config: ThresholdConfig,
        kinematics: object,
        bus: Bus,
        timings: UpTimings,
        *,
        twist_rad: float,
        hold_s: float,
        allowed: frozenset[str] | None = None,
    ) -> None:
        super().__init__(
            NodeConfig(
                name="finger",
                period_s=timings.controller_period_s,
                inputs=(
                    StreamInput(key="joints", stale_after_s=timings.joints_stale_s),
                    *(
                        StreamInput(key=f"pins/{f}", stale_after_s=timings.pins_stale_s)
                        for f in FINGERS
                    ),
                    StreamInput(key="arm/state", stale_after_s=timings.command_stale_s),
                ),
                outputs=("cmd/fingers", "finger/state"),
                peers=(
                    PeerWatch(name="sensor", timeout_s=timings.peer_timeout_s),
                    PeerWatch(name="arm", timeout_s=timings.peer_timeout_s),
                ),
                allowed_senders=allowed,
                hold_name="STOP",
            ),
            bus,
        )
        self.kin = kinematics
        self.link = StreamSensorLink(FINGERS, DomeLayout().n_elements)
        self.sequencer = FingerSequencer(config, kinematics, self.link)  # type: ignore[arg-type]
        self.twist_rad, self.hold_s = twist_rad, hold_s
        self._q_cmd: FloatArray | None = None
        self._rates = np.zeros(6)
        self._t_last = 0.0
        self._code = Status.OK
        self._phase = ""

    def on_tick(self, now: float, inputs: Mapping[str, Message]) -> None:
        joints = stream_values(inputs, "joints")
        arm = stream_values(inputs, "arm/state")
        if joints is None:
            return
        t, q_meas = joints
        for f in FINGERS:
            pins = stream_values(inputs, f"pins/{f}")
            if pins is not None:
                self.link.update(f, pins[1])
        if self._q_cmd is None:
            self._q_cmd = q_meas.copy()
            self._t_last = t
            self.sequencer.start_touch(t, TouchTask().approach_B)
            self.log.info(
                "finger: closing both fingers at %.0f mm/s",
                1e3 * self.sequencer.config.approach_speed_m_s,
            )
        self._q_cmd[3:] += self._rates * max(t - self._t_last, 0.0)
        self._q_cmd[:3] = q_meas[:3]
        self._t_last = t
        arm_done = arm is not None and arm[1][1] > 0.5
        self._rates, code, reason = self.sequencer.sample(t, q_meas, self._q_cmd, arm_done=arm_done)
        if code is Status.HOLDING and self.sequencer.phase == "grip":
            h = self.sequencer.hardness
            twist = self.twist_rad if h is not None and h.hardness == "soft" else 0.0
            self.sequencer.start_manipulate(t, twist, self.hold_s)
        if code is not self._code and code.is_terminal and code is not Status.DONE:
            self.log.warning("finger: %s: %s", code.value, reason)
        self._code = code
        self._log_phase()
        publish_sample(self, "cmd/fingers", t, np.concatenate([[t], self._q_cmd[3:], self._rates]))
        publish_sample(self, "finger/state", t, self._state(code))

    def _log_phase(self) -> None:
        phase = self.sequencer.phase
        if phase == self._phase:
            return
        self._phase = phase
        h = self.sequencer.hardness
        if phase == "grip" and h is not None:
            self.log.info(
                "finger: the first touch reads %s (contact %.0f N/m): grip %.2f N",
                h.hardness, h.contact_stiffness_n_per_m, self.sequencer.grip.grip_n,  # type: ignore[union-attr]
            )  # fmt: skip
        else:
            self.log.info("finger: %s", phase)

    def _state(self, code: Status) -> FloatArray:
        h = self.sequencer.hardness
        hard = -1.0 if h is None else float(h.hardness == "hard")
        k = 0.0 if h is None else h.contact_stiffness_n_per_m
        return np.array(
            [PHASES.index(self.sequencer.phase), STATUS_CODES.index(code), hard, k], dtype=float
        )

    def safe_hold(self, fault: Fault) -> None:
        self._rates = np.zeros(6)
        if self._q_cmd is not None:
            t = self._t_last
            publish_sample(
                self, "cmd/fingers", t, np.concatenate([[t], self._q_cmd[3:], self._rates])
            )


# -- arm controller ----------------------------------------------------------------------------
class ArmNode(Node):
    """The arm controller: waits for the fingers to hold, then carries the hand along its path
    (lift along y, then forward along z for a hard object) with Eqs. 5-13."""

    def __init__(
        self,
        config: ThresholdConfig,
        kinematics: object,
        bus: Bus,
        timings: UpTimings,
        *,
        lift_m: float,
        forward_m: float,
        allowed: frozenset[str] | None = None,
    ) -> None:
        super().__init__(
            NodeConfig(
                name="arm",
                period_s=timings.controller_period_s,
                inputs=(
                    StreamInput(key="joints", stale_after_s=timings.joints_stale_s),
                    StreamInput(key="finger/state", stale_after_s=timings.command_stale_s),
                ),
                outputs=("cmd/arm", "arm/state"),
                peers=(PeerWatch(name="finger", timeout_s=timings.peer_timeout_s),),
                allowed_senders=allowed,
                hold_name="hold the hand",
            ),
            bus,
        )
        self.arm = ArmController(kinematics, config.hand_speed_m_s)  # type: ignore[arg-type]
        self.dt = timings.controller_period_s
        self.lift_m, self.forward_m = lift_m, forward_m
        self._q: FloatArray | None = None
        self._started = False

    def every_period(self, now: float) -> None:
        """Until every input is heard, say the arm is idle (the finger node waits for it)."""
        if not self.all_seen:
            publish_sample(self, "arm/state", 0.0, np.zeros(2))

    def on_tick(self, now: float, inputs: Mapping[str, Message]) -> None:
        joints = stream_values(inputs, "joints")
        state = stream_values(inputs, "finger/state")
        if joints is None:
            return
        t, q_meas = joints
        if self._q is None:
            self._q = q_meas[:3].copy()
        rate = np.zeros(3)
        if not self._started and state is not None and state[1][0] >= PHASES.index("move"):
            hard = state[1][2] > 0.5
            path = [(0.0, self.lift_m, 0.0)] + ([(0.0, 0.0, self.forward_m)] if hard else [])
            self.arm.start(q_meas, tuple(path))
            self._started = True
            legs = "; then ".join(
                "{:+.0f} mm along {}".format(
                    1e3 * max(p, key=abs), "xyz"[int(np.argmax(np.abs(p)))]
                )
                for p in path
            )
            self.log.info("arm: carrying the hand: %s", legs)
        if self._started and not self.arm.done:
            q_next = np.array(self.arm.step(self.dt))
            rate = (q_next - self._q) / self.dt
            if self.arm.done:
                self.log.info("arm: path done")
        publish_sample(self, "cmd/arm", t, np.concatenate([[t], self._q, rate]))
        if self._started:
            self._q = self._q + rate * self.dt
        done = self._started and self.arm.done
        publish_sample(
            self, "arm/state", t, np.array([float(self._started and not done), float(done)])
        )

    def safe_hold(self, fault: Fault) -> None:
        if self._q is not None:
            publish_sample(self, "cmd/arm", 0.0, np.concatenate([[0.0], self._q, np.zeros(3)]))
