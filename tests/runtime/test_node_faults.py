"""A node goes to its safe hold, within its stated time and with one log line naming the fault,
when a stream goes stale, when a peer is killed, and when injected latency starves a stream;
bad payloads are rejected and counted while the node keeps running."""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import time
from collections.abc import Callable

import numpy as np
import pytest
from runtime_nodes import (
    PEER_TIMEOUT_S,
    PERIOD_S,
    STALE_S,
    FingerNode,
    SensorNode,
    finger_config,
    run_sensor_process,
    sensor_config,
)

from inhand.runtime.codec import encode
from inhand.runtime.latency import DelayedBus, LatencyModel
from inhand.runtime.messages import SCHEMA_VERSION, AckReply, Heartbeat, StreamSample
from inhand.runtime.node_config import NodeConfig, PeerWatch, StreamInput
from inhand.runtime.streams import InprocBus, ZenohBus, ZenohBusConfig
from inhand.runtime.transport import free_loopback_port

SLACK_S = 0.5
"""Detection may take this much longer than its stated limit on a loaded 2-core machine."""


def _until(cond: Callable[[], bool], timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not cond() and time.monotonic() < deadline:
        time.sleep(0.005)
    return cond()


def _fault_lines(caplog: pytest.LogCaptureFixture, words: str) -> list[str]:
    return [r.getMessage() for r in caplog.records if words in r.getMessage()]


def test_a_stale_sensor_stream_stops_the_finger_within_its_limit(
    caplog: pytest.LogCaptureFixture,
) -> None:
    bus = InprocBus()
    sensor = SensorNode(sensor_config(), bus)
    finger = FingerNode(finger_config(), bus)
    caplog.set_level(logging.INFO, logger="inhand.runtime")
    f_thread, f_stop = finger.start()
    s_thread, s_stop = sensor.start()
    try:
        assert _until(lambda: finger.all_seen and finger.velocity[2] > 0)
        assert not finger.held
        s_stop.set()  # the sensor stops publishing (its heartbeat stops too)
        s_thread.join(timeout=5.0)
        t_last = time.monotonic()
        assert finger.held_event.wait(timeout=5.0)
        t_hold, fault = finger.holds[0]
        assert fault.kind == "stale_stream" and fault.source == "dome/f1"
        assert t_hold - t_last <= STALE_S + PERIOD_S + SLACK_S
        assert np.all(finger.velocity == 0.0)  # STOP: zero fingertip velocity
        time.sleep(PEER_TIMEOUT_S + 0.1)  # the sensor's heartbeat is gone too: no second line
    finally:
        f_stop.set()
        f_thread.join(timeout=5.0)
    lines = _fault_lines(caplog, "stale for")
    assert len(lines) == 1 and lines[0].startswith("finger: stream dome/f1 stale for ")
    assert lines[0].endswith("> 0.10 s: STOP")
    assert len(finger.holds) == 1 and finger.counters.faults == 1
    assert _fault_lines(caplog, "finger: started") and _fault_lines(caplog, "finger: stopped")
    assert _fault_lines(caplog, "finger: all inputs and peers seen")


def test_a_killed_sensor_process_is_detected_by_its_peer(
    caplog: pytest.LogCaptureFixture,
) -> None:
    port = free_loopback_port()
    ctx = multiprocessing.get_context("spawn")
    ready, stop = ctx.Event(), ctx.Event()
    proc = ctx.Process(target=run_sensor_process, args=(port, ready, stop), daemon=True)
    proc.start()
    bus = ZenohBus(ZenohBusConfig(connect=(f"127.0.0.1:{port}",)))
    finger = FingerNode(finger_config(), bus)
    caplog.set_level(logging.INFO, logger="inhand.runtime.finger")
    thread, f_stop = finger.start()
    try:
        assert ready.wait(timeout=30.0)
        assert _until(lambda: finger.all_seen, timeout_s=30.0), finger.counters
        assert not finger.held
        assert proc.pid is not None
        os.kill(proc.pid, signal.SIGKILL)
        t_kill = time.monotonic()
        assert finger.held_event.wait(timeout=5.0)
        t_hold, fault = finger.holds[0]
        # the dome stream (0.10 s) goes stale before the heartbeat (0.30 s) is missed
        assert fault.kind == "stale_stream"
        assert t_hold - t_kill <= STALE_S + PERIOD_S + SLACK_S
        assert np.all(finger.velocity == 0.0)
    finally:
        f_stop.set()
        thread.join(timeout=5.0)
        bus.close()
        proc.join(timeout=5.0)
    assert proc.exitcode == -signal.SIGKILL
    assert len(_fault_lines(caplog, "STOP")) == 1


def test_a_killed_peer_heartbeat_alone_puts_the_node_in_safe_hold(
    caplog: pytest.LogCaptureFixture,
) -> None:
    """A node watching only a peer's heartbeat (an arm watching the finger)."""
    bus = InprocBus()
    finger = SensorNode(NodeConfig(name="finger", period_s=PERIOD_S), bus)
    arm = FingerNode(
        NodeConfig(
            name="arm",
            period_s=PERIOD_S,
            peers=(PeerWatch(name="finger", timeout_s=PEER_TIMEOUT_S),),
        ),
        bus,
    )
    caplog.set_level(logging.WARNING, logger="inhand.runtime.arm")
    a_thread, a_stop = arm.start()
    f_thread, f_stop = finger.start()
    try:
        assert _until(lambda: arm.all_seen)
        f_stop.set()
        f_thread.join(timeout=5.0)
        t_dead = time.monotonic()
        assert arm.held_event.wait(timeout=5.0)
        t_hold, fault = arm.holds[0]
        assert (fault.kind, fault.source) == ("peer_lost", "finger")
        assert t_hold - t_dead <= PEER_TIMEOUT_S + PERIOD_S + SLACK_S
    finally:
        a_stop.set()
        a_thread.join(timeout=5.0)
    (line,) = _fault_lines(caplog, "heartbeat lost")
    assert line.startswith("arm: peer finger heartbeat lost for ") and line.endswith("safe hold")


def test_bad_payloads_are_rejected_and_counted_and_the_node_keeps_running(
    caplog: pytest.LogCaptureFixture,
) -> None:
    bus = InprocBus()
    finger = FingerNode(finger_config(peers=(), allowed_senders=frozenset({"sensor"})), bus)
    finger.open()
    dome = bus.publisher("dome/f1")
    good = encode(StreamSample(seq=0, stream="dome/f1", t=0.0, values=np.zeros(3)), "sensor")
    payloads = [
        b"\x00garbage",
        good[:-5],
        good.replace(f'"v":{SCHEMA_VERSION}'.encode(), b'"v":7', 1),  # wrong schema version
        good.replace(b"StreamSample", b"StreamSampel", 1),  # unknown type
        encode(StreamSample(seq=1, stream="dome/f1", t=0.0, values=np.zeros(3)), "intruder"),
        encode(AckReply(seq=1, t=0.0), "sensor"),  # not a stream message
        encode(Heartbeat(seq=0, node="sensor", t=0.0), "sensor"),
    ]
    caplog.set_level(logging.WARNING, logger="inhand.runtime.finger")
    now = 100.0
    for payload in payloads:
        dome.put(payload)
        finger.tick(now)
        now += PERIOD_S
    c = finger.counters
    assert (c.malformed, c.wrong_version, c.unknown_type) == (2, 1, 1)
    assert (c.rejected_peer, c.unexpected, c.samples) == (1, 2, 0)
    assert not finger.all_seen and not finger.held
    assert any("schema version 7" in line for line in _fault_lines(caplog, "rejected"))
    # the loop goes on: a good sample is taken and acted on, a replayed one is not
    dome.put(good)
    finger.tick(now)
    dome.put(good)
    finger.tick(now + PERIOD_S)
    assert (c.samples, c.out_of_order) == (1, 1) and finger.all_seen
    assert finger.velocity[2] > 0 and c.ticks == len(payloads) + 2
    finger.close()


def test_injected_latency_starves_the_stream_and_stops_the_finger(
    caplog: pytest.LogCaptureFixture,
) -> None:
    inner = InprocBus()
    slow_link = DelayedBus(inner, LatencyModel(latency_s=0.002), np.random.default_rng(5))
    sensor = SensorNode(sensor_config(), slow_link)
    finger = FingerNode(finger_config(peers=()), inner)
    caplog.set_level(logging.WARNING, logger="inhand.runtime.finger")
    f_thread, f_stop = finger.start()
    s_thread, s_stop = sensor.start()
    try:
        assert _until(lambda: finger.all_seen and finger.velocity[2] > 0)
        assert not finger.held
        # the link's latency jumps from 2 ms to 400 ms: nothing arrives for ~0.4 s > 0.1 s
        t_jump = time.monotonic()
        slow_link.set_model(LatencyModel(latency_s=0.400, jitter_s=0.010))
        assert finger.held_event.wait(timeout=5.0)
        t_hold, fault = finger.holds[0]
        assert fault.kind == "stale_stream"
        assert t_hold - t_jump <= STALE_S + PERIOD_S + SLACK_S
        assert np.all(finger.velocity == 0.0)
    finally:
        s_stop.set()
        f_stop.set()
        s_thread.join(timeout=5.0)
        f_thread.join(timeout=5.0)
        slow_link.close()
    (line,) = _fault_lines(caplog, "STOP")
    assert line.startswith("finger: stream dome/f1 stale for ")


@pytest.mark.parametrize("recovery", ["auto", "latch"])
def test_recovery_follows_the_stated_rule(recovery: str) -> None:
    """Stepped by hand on a fake clock: auto releases after recover_after_s of fresh input,
    latch only when asked (and only while the input is fresh)."""
    bus = InprocBus()
    config = NodeConfig(
        name="finger",
        period_s=PERIOD_S,
        inputs=(StreamInput(key="dome/f1", stale_after_s=STALE_S),),
        recovery=recovery,  # type: ignore[arg-type]
        recover_after_s=0.2,
    )
    finger = FingerNode(config, bus)
    finger.open()
    dome = bus.publisher("dome/f1")
    seq = 0

    def run(t0: float, t1: float, publish: bool) -> None:
        nonlocal seq
        for t in np.arange(t0, t1, PERIOD_S):
            if publish:
                dome.put(
                    encode(StreamSample(seq=seq, stream="dome/f1", t=float(t), values=np.zeros(1)))
                )
                seq += 1
            finger.tick(float(t))

    run(0.0, 0.5, publish=True)
    assert finger.all_seen and not finger.held
    run(0.5, 0.7, publish=False)  # gap of 0.2 s > 0.1 s
    assert finger.held and finger.holds[0][1].kind == "stale_stream"
    # seen at the first tick past the limit: within limit + one period of the last sample
    assert STALE_S < finger.holds[0][1].silent_s <= STALE_S + PERIOD_S + 1e-9
    run(0.7, 1.05, publish=True)
    if recovery == "auto":
        assert not finger.held and finger.counters.releases == 1
        assert finger.counters.faults == 1 and len(finger.holds) == 1
    else:
        assert finger.held  # fresh for 0.35 s, but a latched hold waits to be asked
        finger.release()
        run(1.05, 1.07, publish=True)
        assert not finger.held and finger.counters.releases == 1
        run(1.07, 1.3, publish=False)  # stale again: a second hold
        assert finger.held and finger.counters.faults == 2
        finger.release()  # asked while stale: kept until the input is fresh
        run(1.3, 1.32, publish=False)
        assert finger.held
        run(1.32, 1.34, publish=True)
        assert not finger.held and finger.counters.releases == 2
    finger.close()
