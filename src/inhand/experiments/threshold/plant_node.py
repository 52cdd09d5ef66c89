"""The simulated plant's node of ``inhand up threshold``: the SimPlant paced to the wall clock.

It ramps the commanded joint targets at their rates (a servo driver's velocity command),
publishes the joints every tick and each new dome frame, lets go of the hand-over once the
fingers hold, and ends the run (``finished``) when the fingers are done or report a failure, the
object is crushed or dropped, the simulated time limit passes, or any hold has lasted
``hold_ends_run_s`` (every hold latches, so a held run cannot go on). Before it ends it writes
``up_summary.json``; a run stopped early (Ctrl-C) still writes it.
"""

from __future__ import annotations

import json
import math
import threading
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Command, Status
from inhand.control.threshold_grasp import PHASES
from inhand.runtime.messages import Message
from inhand.runtime.node import Node
from inhand.runtime.node_config import Fault, NodeConfig, PeerWatch, StreamInput
from inhand.runtime.streams import Bus
from inhand.sensors.readings import OpticalDomeReading

from .config import ThresholdRunConfig
from .links import STATUS_CODES
from .nodes import FINGERS, UpTimings, publish_sample, stream_values
from .world import DOME_KEYS

__all__ = ["PlantNode"]

FloatArray = NDArray[np.float64]


class PlantNode(Node):
    """The SimPlant as a node (module docstring); ``up_summary.json`` goes to ``out``."""

    def __init__(
        self,
        config: ThresholdRunConfig,
        bus: Bus,
        timings: UpTimings,
        *,
        finished: threading.Event | None = None,
        duration_s: float = 30.0,
        out: Path | None = None,
        allowed: frozenset[str] | None = None,
        hold_ends_run_s: float = 0.5,
    ) -> None:
        super().__init__(
            NodeConfig(
                name="plant",
                period_s=timings.plant_period_s,
                inputs=(
                    StreamInput(key="cmd/fingers", stale_after_s=timings.command_stale_s),
                    StreamInput(key="cmd/arm", stale_after_s=timings.command_stale_s),
                    StreamInput(key="finger/state", stale_after_s=timings.command_stale_s),
                ),
                outputs=("joints", *(f"dome/{f}" for f in FINGERS)),
                peers=(PeerWatch(name="finger", timeout_s=timings.peer_timeout_s),),
                allowed_senders=allowed,
                hold_name="hold every joint",
            ),
            bus,
        )
        self.world = config.world()
        self.plant = self.world.plant
        self.finished = finished or threading.Event()
        self.duration_s = duration_s
        self.out = out
        self._n = max(1, round(timings.plant_period_s / self.plant.dt))
        self._cmd: dict[str, tuple[float, FloatArray, FloatArray]] = {}
        self._frame_t = dict.fromkeys(FINGERS, -math.inf)
        self._released = False
        self._state: FloatArray | None = None
        self._peak = 0.0
        self._hold_ends_run_s = hold_ends_run_s
        self._held_since: float | None = None
        self._sent_at = dict.fromkeys(FINGERS, -math.inf)
        self._repeat_s = timings.controller_period_s
        self.summary: dict[str, object] = {}

    def every_period(self, now: float) -> None:
        """Publish the joints and new dome frames (the physics steps only once every controller
        has been heard from; until then the last dome reading is repeated every controller
        period, so a node that subscribes late still hears it), and end a run held too long."""
        self._publish_state(now)
        if not self.held:
            self._held_since = None
        elif self._held_since is None:
            self._held_since = now
        elif now - self._held_since > self._hold_ends_run_s and self.fault is not None:
            self._end(f"safe hold: {self.fault.describe()}")

    def on_tick(self, now: float, inputs: Mapping[str, Message]) -> None:
        for key in ("cmd/fingers", "cmd/arm"):
            got = stream_values(inputs, key)
            if got is not None:
                n = 6 if key == "cmd/fingers" else 3
                self._cmd[key] = (got[1][0], got[1][1 : 1 + n], got[1][1 + n : 1 + 2 * n])
        state = stream_values(inputs, "finger/state")
        if state is not None:
            self._state = state[1]
        self._scenario()
        t = self.plant.time
        q = np.array(self.plant.read().q_command, dtype=float)
        for key, sl in (("cmd/arm", slice(0, 3)), ("cmd/fingers", slice(3, 9))):
            if key in self._cmd:
                t_cmd, q_target, rate = self._cmd[key]
                q[sl] = q_target + rate * min(max(t - t_cmd, 0.0), 0.1)
        self.plant.write(Command(q_target=q))
        self.plant.step(self._n)

    def _publish_state(self, now: float) -> None:
        obs = self.plant.read()
        publish_sample(self, "joints", obs.t, np.asarray(obs.joints.q, dtype=float))
        for f in FINGERS:
            reading = obs.readings.get(DOME_KEYS[f])
            if not isinstance(reading, OpticalDomeReading):
                continue
            repeat = not self.all_seen and now - self._sent_at[f] >= self._repeat_s
            if reading.t > self._frame_t[f] or repeat:  # before the first frame: invalid
                self._frame_t[f] = reading.t
                self._sent_at[f] = now
                publish_sample(self, f"dome/{f}", obs.t, np.zeros(0), {"dome": reading})

    def _scenario(self) -> None:
        truth = self.plant.truth()
        forces = [float(np.linalg.norm(v)) for v in truth.finger_force_P.values()]
        self._peak = max(self._peak, *forces, 0.0)
        phase = -1 if self._state is None else int(self._state[0])
        if not self._released and phase >= PHASES.index("move"):
            self.plant.release_object()
            self._released = True
            self.log.info("plant: the fingers hold: hand-over released at t=%.2f s", truth.t)
        touching = sum(bool(v) for v in truth.finger_in_contact.values())
        code = Status.OK if self._state is None else STATUS_CODES[int(self._state[1])]
        why = ""
        if truth.object_broken:
            why = "crushed"
        elif self._released and touching < 2:
            why = "dropped"
        elif phase == PHASES.index("done"):
            why = "done"
        elif code.is_terminal and code is not Status.DONE:
            why = f"the finger controller reports {code.value}"
        elif truth.t > self.duration_s:
            why = f"time limit {self.duration_s:g} s"
        if why:
            self._end(why)

    def _end(self, why: str) -> None:
        if self.finished.is_set():
            return
        self.log.info("plant: run ends at t=%.2f s: %s", self.plant.time, why)
        self._write_summary(why)
        self.finished.set()

    def on_stop(self) -> None:
        """A run stopped before its end still leaves its summary."""
        if not self.finished.is_set():
            self._write_summary("stopped before the end")

    def safe_hold(self, fault: Fault) -> None:
        q = np.asarray(self.plant.read().joints.q, dtype=float)
        self._cmd = {
            "cmd/arm": (self.plant.time, q[:3], np.zeros(3)),
            "cmd/fingers": (self.plant.time, q[3:], np.zeros(6)),
        }
        self.plant.write(Command(q_target=q))

    def _write_summary(self, why: str) -> None:
        truth = self.plant.truth()
        hardness = None
        if self._state is not None and self._state[2] >= 0:
            hardness = "hard" if self._state[2] > 0.5 else "soft"
        summary = {
            "ended": why,
            "t_s": truth.t,
            "crushed": bool(truth.object_broken),
            "dropped": why == "dropped",
            "completed": why == "done",
            "peak_force_n": self._peak,
            "crush_force_n": self.world.obj.spec.crush_force,
            "hardness": hardness,
            "hardness_true": self.world.obj.hardness,
            "hardness_correct": hardness == self.world.obj.hardness,
            "object": self.world.obj.describe(),
        }
        self.summary = summary
        if self.out is not None:
            self.out.mkdir(parents=True, exist_ok=True)
            (self.out / "up_summary.json").write_text(json.dumps(summary, indent=2) + "\n")
