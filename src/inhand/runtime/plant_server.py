"""A plant server: owns one Plant and answers read / write / step / info requests over a
transport channel, with a watchdog that holds the plant when its client goes quiet.

The server never crashes on what it is sent: an undecodable, wrong-version or unknown-type
payload is answered with an :class:`~inhand.runtime.messages.ErrorReply`, counted and logged,
and never reaches the plant. A plant failure (the simulation diverged) is answered the same way
and the client raises it as :class:`~inhand.errors.PlantFailure`.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Protocol

from inhand.control.interface import Command
from inhand.control.plant import Plant
from inhand.errors import ConfigError, InHandError, PlantFailure
from inhand.runtime.codec import DecodeError, decode_frame, encode
from inhand.runtime.messages import (
    AckReply,
    ActionRequest,
    ErrorKind,
    ErrorReply,
    InfoReply,
    InfoRequest,
    ObservationMessage,
    ObservationReply,
    ReadRequest,
    Reply,
    StepRequest,
    WriteRequest,
)
from inhand.runtime.transport import ServerChannel, ZenohEndpoint, ZenohServer

__all__ = ["PlantServer", "PlantServerConfig", "ServerCounters", "serve_zenoh"]

_LOG = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True)
class PlantServerConfig:
    """How a plant server waits and when it holds the plant.

    Attributes:
        watchdog_timeout_s: wall time without a valid request after which the plant is put in
            a safe hold (its last command written again), s, > 0; armed by the first request.
        poll_s: longest wait for one request before the watchdog is checked, s, > 0.
    """

    watchdog_timeout_s: float = 0.5
    poll_s: float = 0.01

    def __post_init__(self) -> None:
        for name in ("watchdog_timeout_s", "poll_s"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigError(f"{name} must be a finite number > 0 s, got {v!r}")


@dataclass
class ServerCounters:
    """What the server has seen (read them from the serving thread's owner after a stop).

    Attributes:
        requests: valid requests served.
        malformed: payloads that could not be decoded or checked.
        wrong_version: payloads of another schema version.
        unknown_type: payloads naming a type this build does not know.
        not_a_request: decodable messages that are not requests.
        plant_failures: requests the plant could not carry out (PlantFailure).
        refused: requests refused otherwise (unknown action, a plant error).
        rejected_peer: requests from a sender outside the allowed set (answered "refused",
            never reaching the plant).
        watchdog_trips: times the watchdog put the plant in a safe hold.
    """

    requests: int = 0
    malformed: int = 0
    wrong_version: int = 0
    unknown_type: int = 0
    not_a_request: int = 0
    plant_failures: int = 0
    refused: int = 0
    rejected_peer: int = 0
    watchdog_trips: int = 0

    @property
    def rejected(self) -> int:
        """Payloads refused before reaching the plant."""
        return (
            self.malformed
            + self.wrong_version
            + self.unknown_type
            + self.not_a_request
            + self.rejected_peer
        )


class _Clock(Protocol):
    def __call__(self) -> float: ...


@dataclass
class PlantServer:
    """Serve ``plant`` on ``channel``.

    Args:
        plant: the plant the server owns (nobody else steps it while it serves).
        channel: the server end of a transport.
        config: watchdog and polling.
        actions: named scenario actions a client may ask for (e.g. ``"release_object"`` of a
            simulated hand-over); empty for a real plant.
        clock: wall clock for the watchdog, s.
        allowed_peers: sender ids whose requests are served; None serves any sender (the
            loopback default). A request from anyone else is answered ``refused``, counted in
            ``rejected_peer`` and never reaches the plant (nor feeds the watchdog).
        name: the server's sender id on its replies.
    """

    plant: Plant
    channel: ServerChannel
    config: PlantServerConfig = field(default_factory=PlantServerConfig)
    actions: Mapping[str, Callable[[], None]] = field(default_factory=dict)
    clock: _Clock = time.monotonic
    allowed_peers: frozenset[str] | None = None
    name: str = "plant"
    counters: ServerCounters = field(default_factory=ServerCounters)
    held: bool = False
    """True while the watchdog holds the plant (cleared by the next valid request)."""
    _last_request: float | None = None

    # -- serving ------------------------------------------------------------------------------
    def serve_once(self) -> bool:
        """Wait up to ``poll_s`` for one request and answer it; check the watchdog. True when a
        request was served."""
        incoming = self.channel.receive(self.config.poll_s)
        if incoming is None:
            self._check_watchdog()
            return False
        answer = self.handle(incoming.payload)
        try:
            incoming.reply(answer)
        except Exception as exc:  # the client may be gone; the server goes on
            _LOG.warning("plant server: could not send a reply: %s", exc)
        self._check_watchdog()
        return True

    def serve(self, stop: threading.Event) -> None:
        """Serve until ``stop`` is set."""
        while not stop.is_set():
            self.serve_once()

    def start(self) -> tuple[threading.Thread, threading.Event]:
        """Serve on a daemon thread; set the returned event to stop it (then join)."""
        stop = threading.Event()
        thread = threading.Thread(target=self.serve, args=(stop,), daemon=True, name="plant")
        thread.start()
        return thread, stop

    # -- one request --------------------------------------------------------------------------
    def handle(self, payload: bytes) -> bytes:
        """The encoded reply to one request payload; never raises on what it is sent."""
        try:
            frame = decode_frame(payload)
        except DecodeError as exc:
            return self._reject(exc.kind, str(exc))
        request = frame.message
        if self.allowed_peers is not None and frame.sender not in self.allowed_peers:
            self.counters.rejected_peer += 1
            _LOG.warning("plant server: ignored a request from sender %r", frame.sender)
            seq = getattr(request, "seq", 0)
            refusal = ErrorReply(seq=seq, kind="refused", reason="sender not allowed")
            return encode(refusal, sender=self.name)
        if not isinstance(
            request, InfoRequest | ReadRequest | WriteRequest | StepRequest | ActionRequest
        ):
            return self._reject("not_a_request", f"a {type(request).__name__} is not a request")
        self.counters.requests += 1
        self._fed()
        return encode(self._dispatch(request), sender=self.name)

    def _dispatch(
        self, request: InfoRequest | ReadRequest | WriteRequest | StepRequest | ActionRequest
    ) -> Reply:
        plant, seq = self.plant, request.seq
        try:
            if isinstance(request, InfoRequest):
                return InfoReply(seq=seq, t=float(plant.time), dt=float(plant.dt))
            if isinstance(request, ReadRequest):
                obs = ObservationMessage.from_observation(plant.read())
                return ObservationReply(seq=seq, observation=obs)
            if isinstance(request, WriteRequest):
                plant.write(request.command.to_command())
            elif isinstance(request, StepRequest):
                plant.step(request.n_steps)
            else:
                action = self.actions.get(request.name)
                if action is None:
                    return self._error(seq, "refused", f"no action named {request.name!r}")
                action()
            return AckReply(seq=seq, t=float(plant.time))
        except PlantFailure as exc:
            self.counters.plant_failures += 1
            return self._error(seq, "plant_failure", str(exc))
        except InHandError as exc:
            return self._error(seq, "refused", f"{type(exc).__name__}: {exc}")

    def _error(self, seq: int, kind: ErrorKind, reason: str) -> ErrorReply:
        if kind == "refused":
            self.counters.refused += 1
        _LOG.warning("plant server: request %d: %s: %s", seq, kind, reason)
        return ErrorReply(seq=seq, kind=kind, reason=reason)

    def _reject(self, what: str, reason: str) -> bytes:
        counter = {"version": "wrong_version"}.get(what, what)
        setattr(self.counters, counter, getattr(self.counters, counter) + 1)
        _LOG.warning("plant server: rejected a message (%s): %s", what, reason)
        reply = ErrorReply(seq=0, kind="malformed", reason=f"{what}: {reason}")
        return encode(reply, sender=self.name)

    # -- watchdog -----------------------------------------------------------------------------
    def _fed(self) -> None:
        self._last_request = self.clock()
        if self.held:
            self.held = False
            _LOG.info("plant server: requests resumed; watchdog hold released")

    def _check_watchdog(self) -> None:
        if self._last_request is None or self.held:
            return
        quiet = self.clock() - self._last_request
        if quiet <= self.config.watchdog_timeout_s:
            return
        self.held = True
        self.counters.watchdog_trips += 1
        try:
            q_hold = self.plant.read().q_command
            self.plant.write(Command(q_target=q_hold))
        except InHandError as exc:
            _LOG.error("plant server: watchdog could not hold the plant: %s", exc)
            return
        _LOG.warning(
            "plant server: watchdog: no request for %.3f s (limit %.3f s); "
            "safe hold at the last command",
            quiet,
            self.config.watchdog_timeout_s,
        )


def serve_zenoh(
    make_plant: Callable[[], tuple[Plant, Mapping[str, Callable[[], None]]]],
    endpoint: ZenohEndpoint,
    config: PlantServerConfig,
    stop: threading.Event,
    ready: threading.Event | None = None,
) -> ServerCounters:
    """Build a plant with ``make_plant`` (the plant and its scenario actions), serve it over
    zenoh at ``endpoint`` until ``stop`` is set; the entry point of a plant process (``stop``
    and ``ready`` may be multiprocessing events)."""
    plant, actions = make_plant()
    channel = ZenohServer(endpoint)
    server = PlantServer(plant=plant, channel=channel, config=config, actions=actions)
    _LOG.info("plant server: serving on %s key %r", endpoint.locator, endpoint.key)
    if ready is not None:
        ready.set()
    try:
        server.serve(stop)
    finally:
        channel.close()
        _LOG.info("plant server: stopped (%s)", server.counters)
    return server.counters
