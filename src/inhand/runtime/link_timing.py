"""Timing a plant link: each request's round trip at the client, each reply's making at the server.

:class:`TimedClient` wraps a :class:`~inhand.runtime.transport.ClientChannel` and records the
wall time of every request that was answered (send, wait, reply received). :class:`TimedServer`
wraps a :class:`~inhand.runtime.transport.ServerChannel` and records, for every request, the
time from taking it off the channel to handing the reply back (decode, the plant's work,
encode). The client is synchronous (one request in flight), so the i-th answered request is the
server's i-th; :class:`LinkStats` pairs them: a request's *message latency* is its round trip
less the server's time on it, i.e. transport both ways, queueing and the client's codec,
without the plant's own work (a ``step`` request's physics).
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.runtime.transport import ClientChannel, IncomingRequest, ServerChannel

__all__ = ["LinkStats", "TimedClient", "TimedServer"]

FloatArray = NDArray[np.float64]


class TimedClient:
    """A client channel that records each answered request's round trip, s."""

    def __init__(self, channel: ClientChannel) -> None:
        self._channel = channel
        self.round_trips_s: list[float] = []

    def request(self, payload: bytes, timeout_s: float) -> bytes:
        """Send ``payload``, wait for the reply (as the wrapped channel does), time it."""
        t0 = time.perf_counter()
        reply = self._channel.request(payload, timeout_s)
        self.round_trips_s.append(time.perf_counter() - t0)
        return reply

    def close(self) -> None:
        """Close the wrapped channel."""
        self._channel.close()


class TimedServer:
    """A server channel that records, per request, the time from receiving it to replying, s."""

    def __init__(self, channel: ServerChannel) -> None:
        self._channel = channel
        self._lock = threading.Lock()
        self._served_s: list[float] = []

    def receive(self, timeout_s: float) -> IncomingRequest | None:
        """The next request, its reply timed from now."""
        incoming = self._channel.receive(timeout_s)
        if incoming is None:
            return None
        t0 = time.perf_counter()
        reply = incoming.reply

        def timed_reply(answer: bytes) -> None:
            with self._lock:
                self._served_s.append(time.perf_counter() - t0)
            reply(answer)

        return IncomingRequest(incoming.payload, timed_reply)

    def served_s(self) -> list[float]:
        """A copy of the server times so far, s, in the order the requests came."""
        with self._lock:
            return list(self._served_s)

    def close(self) -> None:
        """Close the wrapped channel."""
        self._channel.close()


def _percentile_us(values_s: FloatArray, q: float) -> float:
    return float(np.percentile(values_s, q) * 1e6) if values_s.size else math.nan


@dataclass(frozen=True)
class LinkStats:
    """The timing of one hosted plant's link.

    Attributes:
        transport: the transport's name (``inproc``, ``zenoh``).
        round_trip_s: each answered request's round trip at the client, s, in order.
        served_s: the server's time on each request, s, in order (empty when unknown).
    """

    transport: str
    round_trip_s: FloatArray
    served_s: FloatArray

    @property
    def paired(self) -> bool:
        """True when every round trip has its server time (same count)."""
        return self.round_trip_s.size == self.served_s.size

    @property
    def latency_s(self) -> FloatArray:
        """Per request, round trip less the server's time, s (empty when not paired)."""
        if not self.paired:
            return np.empty(0)
        return self.round_trip_s - self.served_s

    def metrics(self) -> dict[str, float | int | str]:
        """The figures for a results document: ``transport``, ``messages`` (requests answered),
        ``message_latency_p50_us`` / ``_p99_us`` (round trip less the server's time: transport
        and codec) and ``request_round_trip_p50_us`` / ``_p99_us`` (as the client waited,
        the plant's work included); latencies are NaN when the two sides' counts differ."""
        lat, rt = self.latency_s, self.round_trip_s
        return {
            "transport": self.transport,
            "messages": int(rt.size),
            "message_latency_p50_us": _percentile_us(lat, 50),
            "message_latency_p99_us": _percentile_us(lat, 99),
            "request_round_trip_p50_us": _percentile_us(rt, 50),
            "request_round_trip_p99_us": _percentile_us(rt, 99),
        }
