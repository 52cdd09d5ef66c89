"""Request/reply channels between a plant server and its clients, behind one small protocol.

Two implementations: ``inproc`` (queues in one process: tests, ``--transport inproc``) and
``zenoh`` (eclipse-zenoh queries and a queryable over TCP). The zenoh one is loopback by
default: the server listens and the client connects on ``tcp/127.0.0.1:PORT`` with explicit
endpoints, multicast scouting and gossip are off, so a session talks to the configured peer and
nobody else. A :class:`~inhand.runtime.network.RuntimeNetworkConfig` (one TOML file) may add TLS
(``tls/`` links), user/password authentication and zenoh access control, and only with it, by
saying so, may a session bind or connect beyond loopback.
"""

from __future__ import annotations

import json
import queue
import re
import socket
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from inhand.errors import ConfigError, TransportError
from inhand.runtime.network import RuntimeNetworkConfig

__all__ = [
    "ClientChannel",
    "IncomingRequest",
    "InprocClient",
    "InprocServer",
    "ServerChannel",
    "ZenohClient",
    "ZenohEndpoint",
    "ZenohServer",
    "free_loopback_port",
    "inproc_pair",
    "open_zenoh",
    "zenoh_config",
]

_LOOPBACK = "127.0.0.1"


@dataclass(frozen=True)
class IncomingRequest:
    """A request a server received: its bytes and how to answer it (exactly once)."""

    payload: bytes
    reply: Callable[[bytes], None]


class ServerChannel(Protocol):
    """The server's end: requests arrive, each is answered."""

    def receive(self, timeout_s: float) -> IncomingRequest | None:
        """The next request, or None when none came within ``timeout_s`` seconds."""
        ...

    def close(self) -> None:
        """Stop receiving; idempotent."""
        ...


class ClientChannel(Protocol):
    """The client's end: one request, one reply."""

    def request(self, payload: bytes, timeout_s: float) -> bytes:
        """Send ``payload`` and wait for the reply; TransportError when none comes within
        ``timeout_s`` seconds or the channel is closed."""
        ...

    def close(self) -> None:
        """Release the channel; idempotent."""
        ...


# -- inproc -----------------------------------------------------------------------------------
class InprocServer:
    """The server end of an in-process channel (a queue of requests)."""

    def __init__(self) -> None:
        self._requests: queue.Queue[IncomingRequest] = queue.Queue()
        self.closed = False

    def submit(self, request: IncomingRequest) -> None:
        """Queue a request (the client end calls this)."""
        if self.closed:
            raise TransportError("the in-process server is closed")
        self._requests.put(request)

    def receive(self, timeout_s: float) -> IncomingRequest | None:
        """The next request, or None after ``timeout_s`` seconds."""
        try:
            return self._requests.get(timeout=timeout_s)
        except queue.Empty:
            return None

    def close(self) -> None:
        """Refuse further requests."""
        self.closed = True


class InprocClient:
    """The client end of an in-process channel."""

    def __init__(self, server: InprocServer) -> None:
        self._server = server

    def request(self, payload: bytes, timeout_s: float) -> bytes:
        """Queue ``payload`` for the server and wait for its reply."""
        answer: queue.Queue[bytes] = queue.Queue(maxsize=1)
        self._server.submit(IncomingRequest(bytes(payload), answer.put))
        try:
            return answer.get(timeout=timeout_s)
        except queue.Empty:
            raise TransportError(f"no reply in-process within {timeout_s:g} s") from None

    def close(self) -> None:
        """Nothing to release."""


def inproc_pair() -> tuple[InprocServer, InprocClient]:
    """A connected in-process server and client."""
    server = InprocServer()
    return server, InprocClient(server)


# -- zenoh ------------------------------------------------------------------------------------
_ENDPOINT = re.compile(r"^tcp/127\.0\.0\.1:(\d{1,5})$")
_KEY = re.compile(r"^[A-Za-z0-9_\-]+(/[A-Za-z0-9_\-]+)*$")


@dataclass(frozen=True, kw_only=True)
class ZenohEndpoint:
    """Where a plant server listens and what key its queries use.

    Attributes:
        port: TCP port on 127.0.0.1, 1-65535 (loopback only).
        key: zenoh key expression of the plant's queryable, plain segments (no wildcards).
    """

    port: int
    key: str = "inhand/plant"

    def __post_init__(self) -> None:
        if isinstance(self.port, bool) or not isinstance(self.port, int):
            raise ConfigError(f"port must be an integer, got {self.port!r}")
        if not 1 <= self.port <= 65535:
            raise ConfigError(f"port must be in 1..65535, got {self.port}")
        if not _KEY.match(self.key):
            raise ConfigError(f"key must be plain '/'-separated segments, got {self.key!r}")

    @property
    def locator(self) -> str:
        """The plain zenoh locator, ``tcp/127.0.0.1:PORT`` (a session with a network file uses
        its protocol and address instead: ``ZenohServer.locator``, ``ZenohClient.locator``)."""
        return f"tcp/{_LOOPBACK}:{self.port}"

    @classmethod
    def parse(cls, locator: str, key: str = "inhand/plant") -> ZenohEndpoint:
        """From ``tcp/127.0.0.1:PORT``; ConfigError for anything not on loopback."""
        m = _ENDPOINT.match(locator)
        if m is None:
            raise ConfigError(
                f"endpoint {locator!r} is not tcp/127.0.0.1:PORT: only loopback is supported"
            )
        return cls(port=int(m.group(1)), key=key)


def free_loopback_port() -> int:
    """A TCP port on 127.0.0.1 the OS has just handed out and released (for a server to
    listen on; another process could take it in between, which the server's open reports)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((_LOOPBACK, 0))
        return int(s.getsockname()[1])


def _zenoh() -> Any:
    try:
        import zenoh
    except ImportError as exc:  # pragma: no cover - a dependency of the project
        raise TransportError(f"the zenoh transport needs eclipse-zenoh: {exc}") from None
    zenoh.init_log_from_env_or("error")
    return zenoh


def zenoh_config(
    zenoh: Any,
    mode: str,
    listen: list[str],
    connect: list[str],
    network: RuntimeNetworkConfig | None = None,
) -> Any:
    """A session config that reaches only the given endpoints: no multicast scouting, no
    gossip, explicit listen / connect locators, and ``network``'s TLS, authentication and
    access control."""
    c = zenoh.Config()
    if network is not None:
        for path, value in network.zenoh_settings().items():
            c.insert_json5(path, json.dumps(value))
    c.insert_json5("mode", json.dumps(mode))
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("scouting/gossip/enabled", "false")
    c.insert_json5("listen/endpoints", json.dumps(listen))
    c.insert_json5("connect/endpoints", json.dumps(connect))
    return c


def open_zenoh(config_of: Callable[[Any], Any], what: str) -> Any:
    """A zenoh session opened with the config ``config_of(zenoh)`` builds."""
    zenoh = _zenoh()
    return _open(zenoh, config_of(zenoh), what)


_TLS_HINT = (
    " (tls: the listener's certificate must be signed by this side's root_ca and name the "
    "address in its subjectAltName; with mutual TLS this side's certificate must be signed by "
    "the listener's root_ca; RUST_LOG=warn shows zenoh's reason)"
)


def _open(zenoh: Any, config: Any, what: str, tls: bool = False) -> Any:
    try:
        return zenoh.open(config)
    except Exception as exc:  # zenoh raises its own ZError
        hint = _TLS_HINT if tls else ""
        raise TransportError(f"could not open the zenoh {what}: {exc}{hint}") from None


class ZenohServer:
    """A zenoh peer listening on loopback (or the network file's address) with a queryable at
    ``endpoint.key``; each query is one request, answered by one reply. ``locator`` is where
    it listens (``tcp/...`` or ``tls/...``)."""

    def __init__(
        self, endpoint: ZenohEndpoint, network: RuntimeNetworkConfig | None = None
    ) -> None:
        zenoh = _zenoh()
        self.endpoint = endpoint
        net = network or RuntimeNetworkConfig()
        self.locator = net.listen_locator(endpoint.port)
        config = zenoh_config(zenoh, "peer", [self.locator], [], network)
        self._session = _open(zenoh, config, "server", net.tls is not None)
        self._requests: queue.Queue[IncomingRequest] = queue.Queue()
        self._lock = threading.Lock()
        self._closed = False
        self._queryable = self._session.declare_queryable(endpoint.key, self._on_query)

    def _on_query(self, query: Any) -> None:
        payload = query.payload
        data = b"" if payload is None else payload.to_bytes()
        key = query.key_expr

        def reply(answer: bytes) -> None:
            try:
                query.reply(key, answer)
            finally:
                query.drop()  # finalizes the query: the client stops waiting

        self._requests.put(IncomingRequest(data, reply))

    def receive(self, timeout_s: float) -> IncomingRequest | None:
        """The next query, or None after ``timeout_s`` seconds."""
        try:
            return self._requests.get(timeout=timeout_s)
        except queue.Empty:
            return None

    def close(self) -> None:
        """Undeclare the queryable and close the session."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        self._queryable.undeclare()
        self._session.close()


class ZenohClient:
    """A zenoh client connected to one server; a request is a query on its key. ``locator``
    is where it connects (``tcp/...`` or ``tls/...``).

    Args:
        endpoint: the server's port and key.
        network: TLS, authentication and access control; None for plain TCP on loopback.
        host: the server's address; beyond 127.0.0.1 only where ``network`` allows it.
    """

    def __init__(
        self,
        endpoint: ZenohEndpoint,
        network: RuntimeNetworkConfig | None = None,
        host: str = _LOOPBACK,
    ) -> None:
        zenoh = _zenoh()
        self.endpoint = endpoint
        net = network or RuntimeNetworkConfig()
        self.locator = net.connect_locator(host, endpoint.port)
        config = zenoh_config(zenoh, "client", [], [self.locator], network)
        self._session = _open(zenoh, config, "client", net.tls is not None)
        self._closed = False

    def request(self, payload: bytes, timeout_s: float) -> bytes:
        """Query the server and return its reply's bytes."""
        if self._closed:
            raise TransportError("the zenoh client is closed")
        replies = self._session.get(self.endpoint.key, payload=bytes(payload), timeout=timeout_s)
        for reply in replies:
            if reply.ok is not None:
                return bytes(reply.ok.payload.to_bytes())
            raise TransportError(f"the server answered with an error: {reply.err}")
        raise TransportError(
            f"no reply on {self.endpoint.key!r} at {self.locator} within {timeout_s:g} s"
        )

    def close(self) -> None:
        """Close the session."""
        if not self._closed:
            self._closed = True
            self._session.close()
