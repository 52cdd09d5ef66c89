"""What a runtime node is configured with, what faults it detects and what it counts.

Timing rules (the stated detection times, ``docs/runtime.md``): a node's loop runs every
``period_s``; an input stream whose last accepted sample arrived more than ``stale_after_s``
ago, or a peer whose last heartbeat arrived more than ``timeout_s`` ago, is a fault. It is seen
at the first tick after the limit passes, so the node calls its safe hold within
``limit + period_s`` of the last sample (plus the time its thread waits for a busy CPU).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Literal

from inhand.errors import ConfigError

__all__ = [
    "Fault",
    "FaultKind",
    "NodeConfig",
    "NodeCounters",
    "PeerWatch",
    "Recovery",
    "StreamInput",
    "heartbeat_key",
]

_NAME = re.compile(r"^[A-Za-z0-9_.\-]{1,64}$")
_KEY = re.compile(r"^[A-Za-z0-9_\-]+(/[A-Za-z0-9_\-]+)*$")

FaultKind = Literal["stale_stream", "peer_lost", "tick_error"]
"""A stream went stale, a peer's heartbeat stopped, or the node's own tick raised."""

Recovery = Literal["latch", "auto"]
"""After a fault: stay held until :meth:`Node.release` is asked for and every input is fresh
(``latch``), or release by itself once every input and peer has been fresh for
``recover_after_s`` (``auto``). A ``tick_error`` always latches."""


def heartbeat_key(node: str) -> str:
    """The stream key of ``node``'s heartbeat."""
    return f"hb/{node}"


def _positive(name: str, v: object) -> None:
    if isinstance(v, bool) or not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
        raise ConfigError(f"{name} must be a finite number > 0 s, got {v!r}")


def _check_key(what: str, key: object) -> None:
    if not isinstance(key, str) or not _KEY.match(key):
        raise ConfigError(f"{what} must be plain '/'-separated segments, got {key!r}")


@dataclass(frozen=True, kw_only=True)
class StreamInput:
    """A stream a node reads, with its staleness limit.

    Attributes:
        key: the stream's key (e.g. ``"dome/f1"``).
        stale_after_s: longest gap between two accepted samples before the stream is stale,
            s, > 0 (a few publisher periods).
    """

    key: str
    stale_after_s: float

    def __post_init__(self) -> None:
        _check_key("stream key", self.key)
        _positive("stale_after_s", self.stale_after_s)


@dataclass(frozen=True, kw_only=True)
class PeerWatch:
    """A peer node whose heartbeat a node watches.

    Attributes:
        name: the peer's node name.
        timeout_s: longest gap between two of its heartbeats before it is taken for dead, s,
            > 0 (a few of its periods).
    """

    name: str
    timeout_s: float

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ConfigError(f"peer name must be 1-64 of [A-Za-z0-9_.-], got {self.name!r}")
        _positive("timeout_s", self.timeout_s)


@dataclass(frozen=True, kw_only=True)
class NodeConfig:
    """A node's name, period, inputs, peers and fault rules.

    Attributes:
        name: the node's name: its sender id, its heartbeat key ``hb/<name>`` and its logger
            ``inhand.runtime.<name>``.
        period_s: loop period, s, > 0.
        inputs: the streams it reads, each with its staleness limit.
        outputs: the stream keys it publishes (besides its heartbeat).
        peers: the nodes whose heartbeats it watches.
        recovery: what follows a fault, see :data:`Recovery`.
        recover_after_s: with ``auto``, how long every input and peer must be fresh before
            the hold is released, s, > 0.
        allowed_senders: sender ids whose messages are accepted; None accepts any (the
            loopback default). Give it with a network file's ``allowed_peers``.
        hold_name: the safe hold's name in the fault line (``"STOP"`` for a finger).
    """

    name: str
    period_s: float
    inputs: tuple[StreamInput, ...] = ()
    outputs: tuple[str, ...] = ()
    peers: tuple[PeerWatch, ...] = ()
    recovery: Recovery = "latch"
    recover_after_s: float = 0.5
    allowed_senders: frozenset[str] | None = None
    hold_name: str = "safe hold"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ConfigError(f"node name must be 1-64 of [A-Za-z0-9_.-], got {self.name!r}")
        _positive("period_s", self.period_s)
        _positive("recover_after_s", self.recover_after_s)
        if self.recovery not in ("latch", "auto"):
            raise ConfigError(f"recovery must be latch or auto, got {self.recovery!r}")
        for key in self.outputs:
            _check_key("output key", key)
        keys = [i.key for i in self.inputs] + [heartbeat_key(p.name) for p in self.peers]
        if len(set(keys)) != len(keys):
            raise ConfigError(f"inputs and peers repeat a key: {keys}")
        if self.name in {p.name for p in self.peers}:
            raise ConfigError(f"node {self.name!r} cannot watch itself")
        if heartbeat_key(self.name) in self.outputs:
            raise ConfigError(f"output {heartbeat_key(self.name)!r} is the node's heartbeat")
        if not isinstance(self.hold_name, str) or not self.hold_name:
            raise ConfigError(f"hold_name must be a non-empty string, got {self.hold_name!r}")


@dataclass(frozen=True, kw_only=True)
class Fault:
    """A fault a node detected.

    Attributes:
        kind: what went wrong, see :data:`FaultKind`.
        source: the stream key, peer name or ``"tick"``.
        silent_s: how long the stream or peer had been silent, s (0 for a tick error).
        limit_s: the limit it passed, s (0 for a tick error).
        detail: more words for the log (the tick's exception).
    """

    kind: FaultKind
    source: str
    silent_s: float = 0.0
    limit_s: float = 0.0
    detail: str = ""

    def describe(self) -> str:
        """The fault in words, e.g. ``stream dome/f1 stale for 0.21 s > 0.10 s``."""
        if self.kind == "stale_stream":
            return f"stream {self.source} stale for {self.silent_s:.2f} s > {self.limit_s:.2f} s"
        if self.kind == "peer_lost":
            return (
                f"peer {self.source} heartbeat lost for {self.silent_s:.2f} s "
                f"> {self.limit_s:.2f} s"
            )
        return f"tick raised {self.detail}"


@dataclass
class NodeCounters:
    """What a node has seen and done (read them after a stop, or from its thread's owner).

    Attributes:
        ticks: loop periods run.
        overruns: periods whose work outlasted the period (the next tick was moved).
        samples: stream samples accepted.
        heartbeats: peer heartbeats accepted.
        malformed: payloads that could not be decoded or checked.
        wrong_version: payloads of another schema version.
        unknown_type: payloads naming a type this build does not know.
        rejected_peer: messages from a sender outside ``allowed_senders`` (ignored).
        unexpected: decodable messages of a type or origin the key does not carry.
        out_of_order: samples or heartbeats not newer than the last one (ignored).
        inbox_dropped: payloads lost because a subscriber's inbox was full.
        faults: faults that put the node in its safe hold.
        releases: holds released.
    """

    ticks: int = 0
    overruns: int = 0
    samples: int = 0
    heartbeats: int = 0
    malformed: int = 0
    wrong_version: int = 0
    unknown_type: int = 0
    rejected_peer: int = 0
    unexpected: int = 0
    out_of_order: int = 0
    inbox_dropped: int = 0
    faults: int = 0
    releases: int = 0

    @property
    def rejected(self) -> int:
        """Payloads refused before the node acted on them."""
        return (
            self.malformed
            + self.wrong_version
            + self.unknown_type
            + self.rejected_peer
            + self.unexpected
            + self.out_of_order
        )
