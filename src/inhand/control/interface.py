"""What a controller sees, what it returns, and the protocol every controller implements.

A controller sees only what a real robot would have: sensor readings, joint encoders, the command
it sent last, its own robot's kinematic model (given at construction) and the task. It never sees
the simulated object or the simulator (see docs/conventions.md, "The honesty rule").
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from inhand.sensors.readings import JointState, Reading

__all__ = [
    "Command",
    "ControlStatus",
    "Controller",
    "Observation",
    "Status",
    "Task",
    "fault_hold",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class Observation:
    """Everything a controller may read at one tick.

    Attributes:
        t: robot clock at this tick, s.
        joints: the joint encoder reading.
        q_command: the joint position targets actually sent on the previous tick (after the
            safety layer), rad, shape (n,). A real robot knows what it commanded.
        readings: other sensor readings by sensor name (e.g. ``"index_force"``).
    """

    t: float
    joints: JointState
    q_command: FloatArray
    readings: Mapping[str, Reading] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class Command:
    """Joint position targets for the robot's position servos.

    Attributes:
        q_target: joint position targets, rad, shape (n,), in the robot's joint order.
    """

    q_target: FloatArray


class Status(enum.Enum):
    """Outcome of one controller tick. Expected conditions are statuses, never exceptions."""

    OK = "ok"
    """Working towards the goal."""
    HOLDING = "holding"
    """Goal-less steady state: holding the grasp."""
    DONE = "done"
    """The task's goal is reached."""
    UNREACHABLE = "unreachable"
    """This tick's target could not be reached; the previous command is held."""
    REACH_LIMIT = "reach_limit"
    """The hand's workspace ends: the task cannot go further."""
    SLIPPING = "slipping"
    """The fingers slide rather than roll; estimates are no longer trustworthy."""
    LOST_CONTACT = "lost_contact"
    """A finger that should touch the object reports no contact."""
    TIMEOUT = "timeout"
    """The controller's own time limit for the phase ran out."""
    FAULT = "fault"
    """An internal inconsistency; the command is a safe hold."""

    @property
    def is_terminal(self) -> bool:
        """True when the controller will not make further progress on its task."""
        return self not in (Status.OK, Status.HOLDING, Status.UNREACHABLE)


@dataclass(frozen=True, kw_only=True)
class ControlStatus:
    """A tick's status with a reason and scalar telemetry for the recorder.

    Attributes:
        code: the status.
        reason: human-readable detail (empty when ``code`` is OK).
        telemetry: named scalar or small-array diagnostics, recorded per tick (units in the name).
    """

    code: Status
    reason: str = ""
    telemetry: Mapping[str, float | FloatArray] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class Task:
    """Base class of tasks. Each controller defines the task type it accepts."""


@runtime_checkable
class Controller(Protocol):
    """A controller: ``reset`` once, then ``step`` at the control rate."""

    def reset(self, observation: Observation, task: Task) -> None:
        """Start a new task from the current observation."""
        ...

    def step(self, observation: Observation) -> tuple[Command, ControlStatus]:
        """One control tick: the command to send and the tick's status."""
        ...


def fault_hold(observation: Observation, reason: str) -> tuple[Command, ControlStatus]:
    """A safe answer for a tick the controller cannot serve: hold what was commanded last.

    The command is ``observation.q_command`` (the targets sent on the previous tick), the status
    FAULT with ``reason``.
    """
    q = np.array(observation.q_command, dtype=float, copy=True)
    return Command(q_target=q), ControlStatus(code=Status.FAULT, reason=reason)
