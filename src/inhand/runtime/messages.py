"""Versioned messages between a plant server and its remote clients, and between nodes.

Every message is a frozen dataclass carrying the schema version it was written against
(:data:`SCHEMA_VERSION`); a peer that speaks another version is refused by the codec, never
half-understood. A request carries a sequence number its reply echoes, so a late reply to an
earlier request cannot be taken for the answer to this one. A node's stream samples and
heartbeats (:class:`StreamSample`, :class:`Heartbeat`) carry a sequence number too, counted by
their publisher, so a receiver can see gaps.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Command, Observation
from inhand.errors import TransportError
from inhand.sensors.readings import JointState, Reading

__all__ = [
    "MESSAGE_TYPES",
    "SCHEMA_VERSION",
    "AckReply",
    "ActionRequest",
    "CommandMessage",
    "ErrorKind",
    "ErrorReply",
    "Heartbeat",
    "InfoReply",
    "InfoRequest",
    "Message",
    "ObservationMessage",
    "ReadRequest",
    "Reply",
    "Request",
    "StepRequest",
    "StreamSample",
    "WriteRequest",
]

FloatArray = NDArray[np.float64]

SCHEMA_VERSION = 3
"""The message schema this build speaks; bump it on any change of a message's fields or of the
frame (2: the frame names its sender; heartbeats and stream samples; 3: a tactile image's
optional per-taxel shear, ``TactileImage.shear_P``)."""


def _check_version(version: int) -> None:
    if version != SCHEMA_VERSION:
        raise TransportError(
            f"message schema version {version}, this build speaks {SCHEMA_VERSION}"
        )


def _check_seq(seq: int) -> None:
    if isinstance(seq, bool) or not isinstance(seq, int) or seq < 0:
        raise TransportError(f"seq must be an integer >= 0, got {seq!r}")


@dataclass(frozen=True, kw_only=True)
class ObservationMessage:
    """What :meth:`Plant.read` returns, as it travels.

    Attributes:
        t: robot clock at the observation, s.
        joints: the joint encoder reading.
        q_command: the joint targets the plant applied last, rad, shape (n,).
        readings: the other sensor readings by sensor name.
        version: schema version.
    """

    t: float
    joints: JointState
    q_command: FloatArray
    readings: Mapping[str, Reading] = field(default_factory=dict)
    version: int = SCHEMA_VERSION

    def __post_init__(self) -> None:
        _check_version(self.version)
        if not isinstance(self.joints, JointState):
            raise TransportError(f"joints must be a JointState, got {type(self.joints).__name__}")
        if not isinstance(self.q_command, np.ndarray) or self.q_command.ndim != 1:
            raise TransportError(f"q_command must be a 1-D array, got {self.q_command!r}")
        for name, reading in self.readings.items():
            if not isinstance(name, str) or not isinstance(reading, Reading):
                raise TransportError(f"reading {name!r} is not a named Reading: {reading!r}")

    @classmethod
    def from_observation(cls, observation: Observation) -> ObservationMessage:
        """The message carrying ``observation``."""
        return cls(
            t=float(observation.t),
            joints=observation.joints,
            q_command=np.asarray(observation.q_command, dtype=float),
            readings=dict(observation.readings),
        )

    def to_observation(self) -> Observation:
        """The observation this message carries."""
        return Observation(
            t=self.t, joints=self.joints, q_command=self.q_command, readings=dict(self.readings)
        )


@dataclass(frozen=True, kw_only=True)
class CommandMessage:
    """Joint position targets, as they travel.

    Attributes:
        q_target: joint position targets, rad, shape (n,), all finite.
        version: schema version.
    """

    q_target: FloatArray
    version: int = SCHEMA_VERSION

    def __post_init__(self) -> None:
        _check_version(self.version)
        q = self.q_target
        if not isinstance(q, np.ndarray) or q.ndim != 1 or q.dtype.kind != "f":
            raise TransportError(f"q_target must be a 1-D float array, got {q!r}")
        if not np.all(np.isfinite(q)):
            raise TransportError(f"q_target must be finite, got {q!r}")

    @classmethod
    def from_command(cls, command: Command) -> CommandMessage:
        """The message carrying ``command``."""
        return cls(q_target=np.asarray(command.q_target, dtype=float))

    def to_command(self) -> Command:
        """The command this message carries."""
        return Command(q_target=self.q_target.copy())


@dataclass(frozen=True, kw_only=True)
class _Sequenced:
    """The fields every request and reply carries.

    Attributes:
        seq: request sequence number (a reply echoes its request's).
        version: schema version.
    """

    seq: int
    version: int = SCHEMA_VERSION

    def __post_init__(self) -> None:
        _check_version(self.version)
        _check_seq(self.seq)


@dataclass(frozen=True, kw_only=True)
class InfoRequest(_Sequenced):
    """Ask for the plant's clock and base period (the client's first call; also a keep-alive).

    Attributes:
        seq: request sequence number, echoed by the reply.
        version: schema version.
    """


@dataclass(frozen=True, kw_only=True)
class ReadRequest(_Sequenced):
    """Ask for :meth:`Plant.read`.

    Attributes:
        seq: request sequence number.
        version: schema version.
    """


@dataclass(frozen=True, kw_only=True)
class WriteRequest(_Sequenced):
    """Ask for :meth:`Plant.write`.

    Attributes:
        seq: request sequence number.
        command: the targets to send.
        version: schema version.
    """

    command: CommandMessage

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.command, CommandMessage):
            raise TransportError(f"command must be a CommandMessage, got {self.command!r}")


@dataclass(frozen=True, kw_only=True)
class StepRequest(_Sequenced):
    """Ask for :meth:`Plant.step`.

    Attributes:
        seq: request sequence number.
        n_steps: base periods to advance, >= 1.
        version: schema version.
    """

    n_steps: int = 1

    def __post_init__(self) -> None:
        super().__post_init__()
        n = self.n_steps
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise TransportError(f"n_steps must be an integer >= 1, got {n!r}")


@dataclass(frozen=True, kw_only=True)
class ActionRequest(_Sequenced):
    """Ask for a named scenario action the server was given (e.g. a simulated hand-over
    letting go of the object); a real plant offers none.

    Attributes:
        seq: request sequence number.
        name: the action's name.
        version: schema version.
    """

    name: str

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.name, str) or not self.name:
            raise TransportError(f"action name must be a non-empty string, got {self.name!r}")


@dataclass(frozen=True, kw_only=True)
class InfoReply(_Sequenced):
    """The plant's clock and base period.

    Attributes:
        seq: the request's sequence number.
        t: plant clock, s.
        dt: base period of one step, s, > 0.
        version: schema version.
    """

    t: float
    dt: float

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (isinstance(self.dt, float) and math.isfinite(self.dt) and self.dt > 0):
            raise TransportError(f"dt must be a finite float > 0 s, got {self.dt!r}")


@dataclass(frozen=True, kw_only=True)
class ObservationReply(_Sequenced):
    """The answer to a :class:`ReadRequest`.

    Attributes:
        seq: the request's sequence number.
        observation: the plant's latest observation.
        version: schema version.
    """

    observation: ObservationMessage

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.observation, ObservationMessage):
            raise TransportError(f"observation must be an ObservationMessage: {self.observation!r}")


@dataclass(frozen=True, kw_only=True)
class AckReply(_Sequenced):
    """The answer to a write, step or action request that succeeded.

    Attributes:
        seq: the request's sequence number.
        t: plant clock after the request, s.
        version: schema version.
    """

    t: float


ErrorKind = Literal["malformed", "plant_failure", "refused"]
"""Why a request failed: it could not be decoded or checked (``malformed``, including a wrong
version or an unknown type), the plant cannot go on (``plant_failure``), or the server would not
do it (``refused``: an unknown action, a plant error)."""

_ERROR_KINDS = ("malformed", "plant_failure", "refused")


@dataclass(frozen=True, kw_only=True)
class ErrorReply(_Sequenced):
    """A request that failed.

    Attributes:
        seq: the request's sequence number (0 when it could not be read).
        kind: why, see :data:`ErrorKind`.
        reason: what was wrong, for the log.
        version: schema version.
    """

    kind: ErrorKind
    reason: str

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.kind not in _ERROR_KINDS:
            raise TransportError(f"error kind must be one of {_ERROR_KINDS}, got {self.kind!r}")


@dataclass(frozen=True, kw_only=True)
class Heartbeat(_Sequenced):
    """A node saying it is alive, published once per loop period.

    Attributes:
        seq: the node's heartbeat count (0 first).
        node: the node's name.
        t: the node's clock when it sent this, s (its own monotonic clock: not comparable
            across computers).
        held: True while the node is in its safe hold.
        version: schema version.
    """

    node: str
    t: float
    held: bool = False

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.node, str) or not self.node:
            raise TransportError(f"node must be a non-empty string, got {self.node!r}")
        if not (isinstance(self.t, float | int) and math.isfinite(self.t)):
            raise TransportError(f"t must be a finite number of seconds, got {self.t!r}")


@dataclass(frozen=True, kw_only=True)
class StreamSample(_Sequenced):
    """One sample of a named stream (a sensor's element forces, an arm's joint state, a
    controller's set-points): a float array and, optionally, typed readings.

    Attributes:
        seq: the publisher's sample count on this stream (0 first).
        stream: the stream's name (e.g. ``"dome/f1"``).
        t: the publisher's clock at the sample, s.
        values: the sample's numbers, any shape, all finite (units are the stream's own).
        readings: typed sensor readings by name (e.g. an OpticalDomeReading), may be empty.
        version: schema version.
    """

    stream: str
    t: float
    values: FloatArray
    readings: Mapping[str, Reading] = field(default_factory=dict)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.stream, str) or not self.stream:
            raise TransportError(f"stream must be a non-empty string, got {self.stream!r}")
        if not (isinstance(self.t, float | int) and math.isfinite(self.t)):
            raise TransportError(f"t must be a finite number of seconds, got {self.t!r}")
        v = self.values
        if not isinstance(v, np.ndarray) or v.dtype.kind != "f" or not np.all(np.isfinite(v)):
            raise TransportError(f"values must be a finite float array, got {v!r}")
        for name, reading in self.readings.items():
            if not isinstance(name, str) or not isinstance(reading, Reading):
                raise TransportError(f"reading {name!r} is not a named Reading: {reading!r}")


Request = InfoRequest | ReadRequest | WriteRequest | StepRequest | ActionRequest
Reply = InfoReply | ObservationReply | AckReply | ErrorReply
Message = Request | Reply | ObservationMessage | CommandMessage | Heartbeat | StreamSample

MESSAGE_TYPES: tuple[type, ...] = (
    InfoRequest,
    ReadRequest,
    WriteRequest,
    StepRequest,
    ActionRequest,
    InfoReply,
    ObservationReply,
    AckReply,
    ErrorReply,
    ObservationMessage,
    CommandMessage,
    Heartbeat,
    StreamSample,
)
"""Every top-level message type the codec may carry."""
