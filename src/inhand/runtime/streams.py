"""Publish/subscribe streams beside the request/reply channels: a :class:`Bus` hands out
publishers and subscribers by key; payloads are codec frames (bytes).

Two buses: :class:`InprocBus` (one process: tests, several nodes on threads) and
:class:`ZenohBus` (zenoh ``put`` / ``declare_subscriber``). A zenoh bus listens on an explicit
port (loopback unless its network file says otherwise) and connects to the explicit endpoints
of the nodes it exchanges streams with; multicast scouting and gossip are off. zenoh peers do
not relay for each other here, so each node connects to every node whose streams it reads (or
is connected to by it).

A subscriber keeps what arrived in a bounded inbox that the node's loop drains once a period;
when the inbox is full the oldest payload is dropped and counted.
"""

from __future__ import annotations

import collections
import threading
from dataclasses import dataclass
from typing import Any, Protocol

from inhand.errors import ConfigError, TransportError
from inhand.runtime.network import RuntimeNetworkConfig
from inhand.runtime.transport import open_zenoh, zenoh_config

__all__ = [
    "Bus",
    "InprocBus",
    "Publisher",
    "Subscriber",
    "ZenohBus",
    "ZenohBusConfig",
]

INBOX_SIZE = 1024
"""Payloads a subscriber keeps between two drains."""


class Publisher(Protocol):
    """Sends payloads on one key."""

    key: str

    def put(self, payload: bytes) -> None:
        """Send ``payload`` to every subscriber of the key (best effort)."""
        ...

    def close(self) -> None:
        """Stop publishing; idempotent."""
        ...


class Subscriber(Protocol):
    """Receives the payloads published on one key."""

    key: str

    @property
    def dropped(self) -> int:
        """Payloads lost because the inbox was full."""
        ...

    def drain(self) -> list[bytes]:
        """Everything that arrived since the last drain, oldest first (never blocks)."""
        ...

    def close(self) -> None:
        """Stop receiving; idempotent."""
        ...


class Bus(Protocol):
    """Hands out publishers and subscribers by key."""

    def publisher(self, key: str) -> Publisher:
        """A publisher on ``key``."""
        ...

    def subscriber(self, key: str) -> Subscriber:
        """A subscriber on ``key``."""
        ...

    def close(self) -> None:
        """Release the bus and everything it handed out; idempotent."""
        ...


class _Inbox:
    """A bounded, thread-safe inbox that drops its oldest payload when full."""

    def __init__(self, key: str, size: int = INBOX_SIZE) -> None:
        self.key = key
        self._items: collections.deque[bytes] = collections.deque()
        self._size = size
        self._lock = threading.Lock()
        self._dropped = 0
        self.closed = False

    @property
    def dropped(self) -> int:
        return self._dropped

    def push(self, payload: bytes) -> None:
        with self._lock:
            if self.closed:
                return
            if len(self._items) >= self._size:
                self._items.popleft()
                self._dropped += 1
            self._items.append(payload)

    def drain(self) -> list[bytes]:
        with self._lock:
            out = list(self._items)
            self._items.clear()
        return out

    def close(self) -> None:
        self.closed = True


# -- inproc -----------------------------------------------------------------------------------
class _InprocPublisher:
    def __init__(self, bus: InprocBus, key: str) -> None:
        self._bus = bus
        self.key = key

    def put(self, payload: bytes) -> None:
        self._bus.deliver(self.key, bytes(payload))

    def close(self) -> None:
        pass


class InprocBus:
    """Streams between threads of one process: a publisher's put lands in every open
    subscriber inbox of its key."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._inboxes: dict[str, list[_Inbox]] = collections.defaultdict(list)

    def publisher(self, key: str) -> Publisher:
        """A publisher on ``key``."""
        return _InprocPublisher(self, key)

    def subscriber(self, key: str) -> Subscriber:
        """A subscriber on ``key``."""
        inbox = _Inbox(key)
        with self._lock:
            self._inboxes[key].append(inbox)
        return inbox

    def deliver(self, key: str, payload: bytes) -> None:
        """Hand ``payload`` to the subscribers of ``key`` (a publisher calls this)."""
        with self._lock:
            inboxes = [i for i in self._inboxes.get(key, ()) if not i.closed]
        for inbox in inboxes:
            inbox.push(payload)

    def close(self) -> None:
        """Close every subscriber."""
        with self._lock:
            for inboxes in self._inboxes.values():
                for inbox in inboxes:
                    inbox.close()


# -- zenoh ------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class ZenohBusConfig:
    """Where a node's zenoh session listens and whom it connects to.

    Attributes:
        listen_port: TCP port this session listens on (at the network's bind address,
            127.0.0.1 by default), or None to only connect.
        connect: ``HOST:PORT`` endpoints of the sessions to connect to (beyond 127.0.0.1 only
            where the network file allows it).
        network: TLS, authentication, access control and the key prefix; None for plain TCP
            on loopback.
    """

    listen_port: int | None = None
    connect: tuple[str, ...] = ()
    network: RuntimeNetworkConfig | None = None

    def __post_init__(self) -> None:
        p = self.listen_port
        if p is not None and (isinstance(p, bool) or not isinstance(p, int) or not 0 < p < 65536):
            raise ConfigError(f"listen_port must be in 1..65535 or None, got {p!r}")
        if p is None and not self.connect:
            raise ConfigError("a zenoh bus must listen on a port or connect somewhere")
        for endpoint in self.connect:
            self.split(endpoint)

    @staticmethod
    def split(endpoint: str) -> tuple[str, int]:
        """``HOST:PORT`` as (host, port); ConfigError for anything else."""
        host, sep, port = endpoint.rpartition(":")
        if not sep or not port.isdigit() or not 0 < int(port) < 65536:
            raise ConfigError(f"endpoint {endpoint!r} is not HOST:PORT")
        return host, int(port)

    def locators(self) -> tuple[list[str], list[str]]:
        """The (listen, connect) zenoh locators; ConfigError where an address is not allowed."""
        net = self.network or RuntimeNetworkConfig()
        listen = [] if self.listen_port is None else [net.listen_locator(self.listen_port)]
        connect = [net.connect_locator(*self.split(e)) for e in self.connect]
        return listen, connect


class _ZenohPublisher:
    def __init__(self, session: Any, key: str, wire_key: str) -> None:
        self.key = key
        self._publisher = session.declare_publisher(wire_key)
        self._closed = False

    def put(self, payload: bytes) -> None:
        if self._closed:
            raise TransportError(f"the publisher on {self.key!r} is closed")
        self._publisher.put(bytes(payload))

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._publisher.undeclare()


class _ZenohSubscriber(_Inbox):
    def __init__(self, session: Any, key: str, wire_key: str) -> None:
        super().__init__(key)
        self._subscriber = session.declare_subscriber(wire_key, self._on_sample)

    def _on_sample(self, sample: Any) -> None:
        self.push(bytes(sample.payload.to_bytes()))

    def close(self) -> None:
        if not self.closed:
            super().close()
            self._subscriber.undeclare()


class ZenohBus:
    """Streams over one zenoh peer session; key ``k`` travels as ``PREFIX/k`` (the network's
    ``key_prefix``, ``inhand`` by default)."""

    def __init__(self, config: ZenohBusConfig) -> None:
        listen, connect = config.locators()
        self.config = config
        self._prefix = (config.network or RuntimeNetworkConfig()).key_prefix
        self._session = open_zenoh(
            lambda z: zenoh_config(z, "peer", listen, connect, config.network), "bus"
        )
        self._lock = threading.Lock()
        self._handed: list[_ZenohPublisher | _ZenohSubscriber] = []
        self._closed = False

    def _wire(self, key: str) -> str:
        if self._closed:
            raise TransportError("the zenoh bus is closed")
        return f"{self._prefix}/{key}"

    def publisher(self, key: str) -> Publisher:
        """A publisher on ``key``."""
        pub = _ZenohPublisher(self._session, key, self._wire(key))
        with self._lock:
            self._handed.append(pub)
        return pub

    def subscriber(self, key: str) -> Subscriber:
        """A subscriber on ``key``."""
        sub = _ZenohSubscriber(self._session, key, self._wire(key))
        with self._lock:
            self._handed.append(sub)
        return sub

    def close(self) -> None:
        """Undeclare everything and close the session."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            handed, self._handed = self._handed, []
        for h in handed:
            h.close()
        self._session.close()
