"""RemotePlant: the Plant protocol over a transport channel to a :class:`PlantServer`.

Any controller and :func:`~inhand.loop.phase.run_phase` drive it as they drive a SimPlant. A
lost link (no reply in time) raises :class:`RemoteLinkLost`, a :class:`PlantFailure`, so the
loop ends the phase with it as the reason; a garbled reply raises TransportError.
"""

from __future__ import annotations

import math
import time

from inhand.control.interface import Command, Observation
from inhand.errors import ConfigError, PlantFailure, TransportError
from inhand.runtime.codec import decode, encode
from inhand.runtime.messages import (
    AckReply,
    ActionRequest,
    CommandMessage,
    ErrorReply,
    InfoReply,
    InfoRequest,
    ObservationReply,
    ReadRequest,
    Reply,
    Request,
    StepRequest,
    WriteRequest,
)
from inhand.runtime.transport import ClientChannel

__all__ = ["RemoteLinkLost", "RemotePlant"]


class RemoteLinkLost(PlantFailure):
    """The remote plant did not answer in time."""


class RemotePlant:
    """A plant in another process (or behind a queue), seen through the Plant protocol.

    Args:
        channel: the client end of a transport to a plant server.
        timeout_s: longest wait for one reply, s.
        connect_timeout_s: how long the first (info) request is retried while the server
            comes up, s.
        sender: this client's id on its requests (a server with an allowed set serves only
            the ids in it).
    """

    def __init__(
        self,
        channel: ClientChannel,
        *,
        timeout_s: float = 2.0,
        connect_timeout_s: float = 10.0,
        sender: str = "",
    ) -> None:
        for name, v in (("timeout_s", timeout_s), ("connect_timeout_s", connect_timeout_s)):
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"{name} must be a finite number > 0 s, got {v!r}")
        self._channel = channel
        self._sender = sender
        self._timeout_s = timeout_s
        self._seq = 0
        info = self._connect(connect_timeout_s)
        self._dt = info.dt

    # -- Plant protocol ---------------------------------------------------------------------
    @property
    def time(self) -> float:
        """The remote plant's clock, s (one round trip)."""
        reply = self._call(InfoRequest(seq=self._next_seq()))
        assert isinstance(reply, InfoReply)
        return reply.t

    @property
    def dt(self) -> float:
        """The remote plant's base period, s (asked once, when connecting)."""
        return self._dt

    def read(self) -> Observation:
        """The remote plant's latest observation."""
        reply = self._call(ReadRequest(seq=self._next_seq()))
        if not isinstance(reply, ObservationReply):
            raise TransportError(f"a read was answered with a {type(reply).__name__}")
        return reply.observation.to_observation()

    def write(self, command: Command) -> None:
        """Send joint targets; a non-finite or ill-shaped one is refused as SimPlant refuses it."""
        try:
            message = CommandMessage.from_command(command)
        except TransportError as exc:
            raise PlantFailure(f"refused a malformed command: {exc}") from None
        self._ack(self._call(WriteRequest(seq=self._next_seq(), command=message)))

    def step(self, n_steps: int = 1) -> None:
        """Advance the remote plant by ``n_steps`` base periods."""
        self._ack(self._call(StepRequest(seq=self._next_seq(), n_steps=int(n_steps))))

    # -- beyond the protocol ------------------------------------------------------------------
    def action(self, name: str) -> None:
        """Run a scenario action the server offers (e.g. ``"release_object"``)."""
        self._ack(self._call(ActionRequest(seq=self._next_seq(), name=name)))

    def close(self) -> None:
        """Release the channel."""
        self._channel.close()

    # -- internals ----------------------------------------------------------------------------
    def _next_seq(self) -> int:
        self._seq += 1
        return self._seq

    def _connect(self, connect_timeout_s: float) -> InfoReply:
        deadline = time.monotonic() + connect_timeout_s
        while True:
            try:
                reply = self._call(InfoRequest(seq=self._next_seq()))
            except RemoteLinkLost:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.02)
                continue
            if not isinstance(reply, InfoReply):
                raise TransportError(f"info was answered with a {type(reply).__name__}")
            return reply

    def _call(self, request: Request) -> Reply:
        try:
            payload = self._channel.request(encode(request, self._sender), self._timeout_s)
        except TransportError as exc:
            raise RemoteLinkLost(f"the link to the remote plant was lost: {exc}") from None
        reply = decode(payload)
        if isinstance(reply, ErrorReply):
            if reply.kind == "plant_failure":
                raise PlantFailure(f"remote plant: {reply.reason}")
            raise TransportError(
                f"the plant server refused {type(request).__name__}: {reply.kind}: {reply.reason}"
            )
        if not isinstance(reply, InfoReply | ObservationReply | AckReply):
            raise TransportError(f"a {type(reply).__name__} is not a reply")
        if reply.seq != request.seq:
            raise TransportError(f"reply to request {reply.seq}, expected {request.seq}")
        return reply

    @staticmethod
    def _ack(reply: Reply) -> None:
        if not isinstance(reply, AckReply):
            raise TransportError(f"expected an acknowledgement, got a {type(reply).__name__}")
