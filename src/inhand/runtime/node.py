"""A runtime node: a named fixed-period loop that publishes its heartbeat, reads streams with
staleness limits, watches its peers' heartbeats, and goes to its safe hold on a fault.

Subclass :class:`Node` and give it :meth:`Node.safe_hold` (for s4's finger controller: STOP,
hold the fingertips where they are) and :meth:`Node.on_tick` (the node's work; it runs only
while the node is not held and once every input and peer has been seen). Each period the loop

1. drains its subscribers: every payload is decoded and checked; an undecodable, wrong-version
   or unknown-type payload, a sender outside ``allowed_senders``, a message the key does not
   carry, or a sample not newer than the last one is counted (:class:`NodeCounters`) and
   ignored, never raised;
2. publishes its heartbeat;
3. checks every seen input and peer against its limit: the first fault calls ``safe_hold``
   once and logs one line naming it (``finger: stream dome/f1 stale for 0.21 s > 0.10 s:
   STOP``); the node stays held by the config's :data:`~inhand.runtime.node_config.Recovery`
   rule;
4. runs ``on_tick`` when running.

It logs one line when it starts, when all its inputs and peers have been seen, and when it
stops; a stop event or Ctrl-C stops it cleanly (``on_stop`` runs, the bus's handles close).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Mapping

from inhand.errors import ConfigError
from inhand.runtime.codec import DecodeError, decode_frame, encode
from inhand.runtime.messages import (
    CommandMessage,
    Heartbeat,
    Message,
    ObservationMessage,
    StreamSample,
)
from inhand.runtime.node_config import Fault, FaultKind, NodeConfig, NodeCounters, heartbeat_key
from inhand.runtime.streams import Bus, Publisher, Subscriber

__all__ = ["Node"]

_STREAM_TYPES = (StreamSample, ObservationMessage, CommandMessage)


class Node:
    """A named node on ``bus``; subclass it (see the module docstring).

    Args:
        config: name, period, inputs, peers and fault rules.
        bus: where its streams travel (the same bus object for nodes in one process).
        clock: monotonic wall clock, s.
    """

    def __init__(
        self, config: NodeConfig, bus: Bus, *, clock: Callable[[], float] = time.monotonic
    ) -> None:
        self.config = config
        self.counters = NodeCounters()
        self.log = logging.getLogger(f"inhand.runtime.{config.name}")
        self._bus = bus
        self._clock = clock
        self._subs: list[tuple[Subscriber, str]] = []
        self._pubs: dict[str, Publisher] = {}
        self._heartbeat: Publisher | None = None
        self._latest: dict[str, Message] = {}
        self._last_rx: dict[str, float] = {}
        self._last_seq: dict[str, int] = {}
        self._limits = {i.key: i.stale_after_s for i in config.inputs}
        self._peer_of = {heartbeat_key(p.name): p for p in config.peers}
        self._out_seq: dict[str, int] = {}
        self._warned: set[tuple[str, str]] = set()
        self._release_asked = threading.Event()
        self._fresh_since: float | None = None
        self.fault: Fault | None = None
        """The fault holding the node, or None while it runs."""
        self.all_seen = False
        """True once every input and peer has been heard from."""

    # -- hooks ----------------------------------------------------------------------------------
    def safe_hold(self, fault: Fault) -> None:
        """Put what the node drives in its safe state (called once per fault, on the loop's
        thread). Override it; the default does nothing."""

    def on_tick(self, now: float, inputs: Mapping[str, Message]) -> None:
        """The node's work for one period (``inputs``: the latest message per input key).
        Override it."""

    def every_period(self, now: float) -> None:
        """Called at the start of every period, held or not, before the inputs are all seen:
        for what a node says regardless (a plant's own sensor streams, an idle state its peers
        wait for). Override it; the default does nothing."""

    def on_release(self) -> None:
        """Called when a hold is released, before the next ``on_tick``."""

    def on_stop(self) -> None:
        """Called once when the loop stops."""

    # -- for subclasses -------------------------------------------------------------------------
    @property
    def held(self) -> bool:
        """True while the node is in its safe hold."""
        return self.fault is not None

    def publish(self, key: str, message: Message) -> None:
        """Send ``message`` on output ``key`` (one of ``config.outputs``), as this node."""
        pub = self._pubs.get(key)
        if pub is None:
            raise ConfigError(
                f"{key!r} is not an output of {self.config.name}: {sorted(self._pubs)}"
            )
        pub.put(encode(message, sender=self.config.name))

    def next_seq(self, key: str) -> int:
        """The next sample number on output ``key`` (0, 1, ...), for a StreamSample's seq."""
        n = self._out_seq.get(key, 0)
        self._out_seq[key] = n + 1
        return n

    def release(self) -> None:
        """Ask a latched hold to be released (at the next tick whose inputs are all fresh)."""
        self._release_asked.set()

    # -- running --------------------------------------------------------------------------------
    def start(self) -> tuple[threading.Thread, threading.Event]:
        """Run on a daemon thread; set the returned event to stop it (then join)."""
        stop = threading.Event()
        name = f"node {self.config.name}"
        thread = threading.Thread(target=self.run, args=(stop,), daemon=True, name=name)
        thread.start()
        return thread, stop

    def run(self, stop: threading.Event) -> None:
        """Open the streams and loop every ``period_s`` until ``stop`` is set or Ctrl-C."""
        c = self.config
        self.open()
        inputs = ", ".join(f"{i.key}<={i.stale_after_s:g}s" for i in c.inputs) or "none"
        peers = ", ".join(f"{p.name}<={p.timeout_s:g}s" for p in c.peers) or "none"
        self.log.info(
            "%s: started (period %g s; inputs %s; peers %s)", c.name, c.period_s, inputs, peers
        )
        why = "stop asked"
        try:
            due = self._clock()
            while not stop.is_set():
                self.tick(self._clock())
                due += c.period_s
                wait = due - self._clock()
                if wait < 0:
                    self.counters.overruns += 1
                    due = self._clock()
                else:
                    stop.wait(wait)
        except KeyboardInterrupt:
            why = "interrupted"
        finally:
            self.close()
            self.log.info("%s: stopped (%s): %s", c.name, why, self.counters)

    def open(self) -> None:
        """Declare the subscribers and publishers (``run`` does it; for stepping by hand)."""
        c = self.config
        self._subs = [(self._bus.subscriber(i.key), i.key) for i in c.inputs]
        self._subs += [(self._bus.subscriber(k), k) for k in self._peer_of]
        self._pubs = {k: self._bus.publisher(k) for k in c.outputs}
        self._heartbeat = self._bus.publisher(heartbeat_key(c.name))

    def close(self) -> None:
        """Run ``on_stop`` and close the node's handles (not the bus)."""
        try:
            self.on_stop()
        finally:
            for sub, _ in self._subs:
                sub.close()
            for pub in (*self._pubs.values(), self._heartbeat):
                if pub is not None:
                    pub.close()

    def tick(self, now: float) -> None:
        """One period: every_period, drain, heartbeat, check, work."""
        self.counters.ticks += 1
        self.every_period(now)
        for sub, key in self._subs:
            for payload in sub.drain():
                self._accept(key, payload, now)
        self.counters.inbox_dropped = sum(sub.dropped for sub, _ in self._subs)
        self._send_heartbeat(now)
        self._check(now)
        if self.all_seen and not self.held:
            try:
                self.on_tick(now, self._latest)
            except Exception as exc:  # the loop outlives its tick: hold and latch
                self._enter_hold(Fault(kind="tick_error", source="tick", detail=repr(exc)))

    # -- internals ------------------------------------------------------------------------------
    def _send_heartbeat(self, now: float) -> None:
        assert self._heartbeat is not None
        beat = Heartbeat(seq=self.counters.ticks - 1, node=self.config.name, t=now, held=self.held)
        self._heartbeat.put(encode(beat, sender=self.config.name))

    def _reject(self, counter: str, key: str, reason: str) -> None:
        setattr(self.counters, counter, getattr(self.counters, counter) + 1)
        level = logging.DEBUG if (counter, key) in self._warned else logging.WARNING
        self._warned.add((counter, key))
        self.log.log(
            level, "%s: rejected a message on %s (%s): %s", self.config.name, key, counter, reason
        )

    def _accept(self, key: str, payload: bytes, now: float) -> None:
        try:
            frame = decode_frame(payload)
        except DecodeError as exc:
            counter = {"version": "wrong_version"}.get(exc.kind, exc.kind)
            self._reject(counter, key, str(exc))
            return
        allowed = self.config.allowed_senders
        if allowed is not None and frame.sender not in allowed:
            self._reject("rejected_peer", key, f"sender {frame.sender!r} is not allowed")
            return
        message = frame.message
        peer = self._peer_of.get(key)
        if peer is not None:
            if not (isinstance(message, Heartbeat) and message.node == peer.name):
                self._reject("unexpected", key, f"a {type(message).__name__} is not {peer.name}'s")
                return
            if allowed is not None and frame.sender != peer.name:
                self._reject("rejected_peer", key, f"{frame.sender!r} beats for {peer.name!r}")
                return
        elif not isinstance(message, _STREAM_TYPES):
            self._reject("unexpected", key, f"a {type(message).__name__} is not a stream sample")
            return
        seq = getattr(message, "seq", None)
        if seq is not None:
            if key in self._last_seq and seq <= self._last_seq[key]:
                self._reject("out_of_order", key, f"seq {seq} after {self._last_seq[key]}")
                return
            self._last_seq[key] = seq
        if peer is not None:
            self.counters.heartbeats += 1
        else:
            self.counters.samples += 1
            self._latest[key] = message
        self._last_rx[key] = now

    def _check(self, now: float) -> None:
        c = self.config
        watched = list(self._limits.items())
        watched += [(k, p.timeout_s) for k, p in self._peer_of.items()]
        fault: Fault | None = None
        for key, limit in watched:
            last = self._last_rx.get(key)
            if last is not None and now - last > limit:
                self._last_seq.pop(key, None)  # a restarted publisher counts from 0 again
            if last is not None and now - last > limit and fault is None:
                peer = self._peer_of.get(key)
                kind: FaultKind = "peer_lost" if peer is not None else "stale_stream"
                source = peer.name if peer is not None else key
                fault = Fault(kind=kind, source=source, silent_s=now - last, limit_s=limit)
        seen = all(k in self._last_rx for k, _ in watched)
        if seen and not self.all_seen:
            self.all_seen = True
            names = [i.key for i in c.inputs] + [p.name for p in c.peers]
            self.log.info("%s: all inputs and peers seen (%s)", c.name, ", ".join(names) or "-")
        if fault is not None:
            self._fresh_since = None
            if not self.held:
                self._enter_hold(fault)
            return
        if self.held and seen:
            self._maybe_release(now)

    def _enter_hold(self, fault: Fault) -> None:
        self.fault = fault
        self.counters.faults += 1
        self._release_asked.clear()
        self.log.warning("%s: %s: %s", self.config.name, fault.describe(), self.config.hold_name)
        try:
            self.safe_hold(fault)
        except Exception as exc:
            self.log.error("%s: safe hold raised %r", self.config.name, exc)

    def _maybe_release(self, now: float) -> None:
        assert self.fault is not None
        if self._fresh_since is None:
            self._fresh_since = now
        auto = self.config.recovery == "auto" and self.fault.kind != "tick_error"
        if auto:
            if now - self._fresh_since < self.config.recover_after_s:
                return
        elif not self._release_asked.is_set():
            return
        why = "released on request" if not auto else "inputs fresh again"
        self.log.info("%s: %s after %s: resuming", self.config.name, why, self.fault.describe())
        self.fault = None
        self._fresh_since = None
        self._release_asked.clear()
        self.counters.releases += 1
        self.on_release()
