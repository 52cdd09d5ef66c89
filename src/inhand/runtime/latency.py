"""Latency, jitter and loss injection on any channel or stream, for fault tests and for
studying a controller under a slow link.

Each message is delayed by ``latency_s`` plus a seeded jitter draw (uniform on
``[-jitter_s, +jitter_s]`` or normal with standard deviation ``jitter_s``), clipped at 0, and
dropped with probability ``drop_fraction``. :class:`DelayedPublisher` delays a stream's puts
(in order by default: a message never overtakes the one before it, as on one TCP link);
:class:`DelayedClient` delays a request on its way out and its reply on its way back, so a
round trip grows by about twice the latency. :class:`DelayedBus` wraps a bus's publishers.
The wrappers sit on the protocols, so they work for inproc and zenoh alike.
"""

from __future__ import annotations

import heapq
import math
import threading
import time
from dataclasses import dataclass
from typing import Literal

import numpy as np

from inhand.errors import ConfigError, TransportError
from inhand.runtime.streams import Bus, Publisher, Subscriber
from inhand.runtime.transport import ClientChannel

__all__ = ["DelayedBus", "DelayedClient", "DelayedPublisher", "LatencyModel"]


@dataclass(frozen=True, kw_only=True)
class LatencyModel:
    """How long each message takes, and how many are lost.

    Attributes:
        latency_s: fixed one-way latency, s, >= 0.
        jitter_s: jitter scale, s, >= 0: the half-width of a uniform draw or the standard
            deviation of a normal one.
        distribution: ``uniform`` or ``normal``; the delay is clipped at 0 either way.
        drop_fraction: probability that a message is lost, in [0, 1].
    """

    latency_s: float = 0.0
    jitter_s: float = 0.0
    distribution: Literal["uniform", "normal"] = "uniform"
    drop_fraction: float = 0.0

    def __post_init__(self) -> None:
        for name in ("latency_s", "jitter_s"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"{name} must be a finite number >= 0 s, got {v!r}")
        if self.distribution not in ("uniform", "normal"):
            raise ConfigError(f"distribution must be uniform or normal, got {self.distribution!r}")
        d = self.drop_fraction
        if not (isinstance(d, int | float) and 0.0 <= d <= 1.0):
            raise ConfigError(f"drop_fraction must be in [0, 1], got {d!r}")

    def sample(self, rng: np.random.Generator) -> float | None:
        """One message's delay, s, or None when it is lost (two draws: loss, then delay)."""
        lost = self.drop_fraction > 0 and rng.random() < self.drop_fraction
        if self.distribution == "uniform":
            jitter = rng.uniform(-self.jitter_s, self.jitter_s) if self.jitter_s else 0.0
        else:
            jitter = rng.normal(0.0, self.jitter_s) if self.jitter_s else 0.0
        return None if lost else max(0.0, self.latency_s + float(jitter))


class DelayedPublisher:
    """A publisher whose puts reach ``inner`` after a delay drawn from ``model``.

    Args:
        inner: the publisher that really sends.
        model: the delay and loss (replace it while running with :meth:`set_model`).
        rng: the seeded generator of the draws.
        preserve_order: never deliver a message before the one put ahead of it.
    """

    def __init__(
        self,
        inner: Publisher,
        model: LatencyModel,
        rng: np.random.Generator,
        *,
        preserve_order: bool = True,
    ) -> None:
        self.key = inner.key
        self._inner = inner
        self._model = model
        self._rng = rng
        self._preserve_order = preserve_order
        self._queue: list[tuple[float, int, bytes]] = []
        self._count = 0
        self._last_due = 0.0
        self._cv = threading.Condition()
        self._closed = False
        self.dropped = 0
        """Messages the model lost."""
        self._thread = threading.Thread(target=self._deliver, daemon=True, name=f"delay {self.key}")
        self._thread.start()

    def set_model(self, model: LatencyModel) -> None:
        """Use ``model`` for the messages put from now on."""
        with self._cv:
            self._model = model

    def put(self, payload: bytes) -> None:
        """Schedule ``payload`` for delivery (or lose it)."""
        with self._cv:
            if self._closed:
                raise TransportError(f"the delayed publisher on {self.key!r} is closed")
            delay = self._model.sample(self._rng)
            if delay is None:
                self.dropped += 1
                return
            due = time.monotonic() + delay
            if self._preserve_order:
                due = max(due, self._last_due)
            self._last_due = due
            self._count += 1
            heapq.heappush(self._queue, (due, self._count, bytes(payload)))
            self._cv.notify()

    def _deliver(self) -> None:
        while True:
            with self._cv:
                while not self._closed and (
                    not self._queue or self._queue[0][0] > time.monotonic()
                ):
                    wait = self._queue[0][0] - time.monotonic() if self._queue else None
                    self._cv.wait(timeout=wait)
                if self._closed:
                    return
                _, _, payload = heapq.heappop(self._queue)
            try:
                self._inner.put(payload)
            except TransportError:
                return

    def close(self) -> None:
        """Stop delivering (what is still queued is lost) and close ``inner``."""
        with self._cv:
            self._closed = True
            self._cv.notify()
        self._thread.join(timeout=1.0)
        self._inner.close()


class DelayedClient:
    """A request/reply client whose request and reply each take a delay drawn from ``model``;
    a lost request or reply is a request that times out (TransportError after ``timeout_s``)."""

    def __init__(self, inner: ClientChannel, model: LatencyModel, rng: np.random.Generator) -> None:
        self._inner = inner
        self.model = model
        self._rng = rng
        self._lock = threading.Lock()

    def _draw(self) -> float | None:
        with self._lock:
            return self.model.sample(self._rng)

    def request(self, payload: bytes, timeout_s: float) -> bytes:
        """Send ``payload`` after the outbound delay and return the reply after the inbound one."""
        deadline = time.monotonic() + timeout_s
        out = self._draw()
        if out is None:
            time.sleep(timeout_s)
            raise TransportError(f"request lost (injected) after {timeout_s:g} s")
        time.sleep(out)
        reply = self._inner.request(payload, max(1e-3, deadline - time.monotonic()))
        back = self._draw()
        if back is None:
            time.sleep(max(0.0, deadline - time.monotonic()))
            raise TransportError(f"reply lost (injected) after {timeout_s:g} s")
        time.sleep(back)
        return reply

    def close(self) -> None:
        """Close ``inner``."""
        self._inner.close()


class DelayedBus:
    """A bus whose publishers are :class:`DelayedPublisher` s sharing one model and generator
    (subscribers are the inner bus's own)."""

    def __init__(self, inner: Bus, model: LatencyModel, rng: np.random.Generator) -> None:
        self._inner = inner
        self._model = model
        self._rng = rng
        self.publishers: list[DelayedPublisher] = []

    def set_model(self, model: LatencyModel) -> None:
        """Use ``model`` on every publisher from now on."""
        self._model = model
        for p in self.publishers:
            p.set_model(model)

    def publisher(self, key: str) -> Publisher:
        """A delayed publisher on ``key``."""
        rng = self._rng.spawn(1)[0]  # one generator per publisher: puts come from any thread
        pub = DelayedPublisher(self._inner.publisher(key), self._model, rng)
        self.publishers.append(pub)
        return pub

    def subscriber(self, key: str) -> Subscriber:
        """The inner bus's subscriber on ``key``."""
        return self._inner.subscriber(key)

    def close(self) -> None:
        """Close the publishers and the inner bus."""
        for p in self.publishers:
            p.close()
        self._inner.close()
