"""Pub/sub streams over inproc and zenoh carry codec frames bit for bit; the latency wrappers
add the delay they are told to (at least), in order, and lose what they are told to."""

from __future__ import annotations

import statistics
import time

import numpy as np
import pytest
from runtime_nodes import FakePlant

from inhand.errors import ConfigError, TransportError
from inhand.runtime.codec import decode_frame, encode
from inhand.runtime.latency import DelayedClient, DelayedPublisher, LatencyModel
from inhand.runtime.messages import Heartbeat, InfoReply, InfoRequest, StreamSample
from inhand.runtime.network import RuntimeNetworkConfig
from inhand.runtime.plant_server import PlantServer
from inhand.runtime.streams import Bus, InprocBus, Subscriber, ZenohBus, ZenohBusConfig
from inhand.runtime.transport import (
    ZenohClient,
    ZenohEndpoint,
    ZenohServer,
    free_loopback_port,
    inproc_pair,
)
from inhand.sensors.readings import Force3


def _bus(kind: str) -> Bus:
    if kind == "inproc":
        return InprocBus()
    return ZenohBus(ZenohBusConfig(listen_port=free_loopback_port()))


def _wait_for(sub: Subscriber, n: int, timeout_s: float = 5.0) -> list[bytes]:
    got: list[bytes] = []
    deadline = time.monotonic() + timeout_s
    while len(got) < n and time.monotonic() < deadline:
        got += sub.drain()
        time.sleep(0.005)
    return got


@pytest.mark.parametrize("kind", ["inproc", "zenoh"])
def test_a_stream_sample_arrives_bit_exact_with_its_sender(kind: str) -> None:
    bus = _bus(kind)
    try:
        sub = bus.subscriber("dome/f1")
        other = bus.subscriber("dome/f2")
        pub = bus.publisher("dome/f1")
        time.sleep(0.1)  # zenoh: let the subscriber's declaration settle
        values = np.array([[0.1, -2.5e-7, 3.0], [np.pi, 0.0, -0.0]])
        force = Force3(t=0.25, force_S=np.array([0.0, 0.0, 0.3]))
        for seq in range(3):
            sample = StreamSample(
                seq=seq, stream="dome/f1", t=0.01 * seq, values=values, readings={"tip": force}
            )
            pub.put(encode(sample, sender="sensor"))
        got = _wait_for(sub, 3)
        assert len(got) == 3 and other.drain() == []
        frames = [decode_frame(p) for p in got]
        assert {f.sender for f in frames} == {"sensor"}
        assert [f.message.seq for f in frames] == [0, 1, 2]  # type: ignore[union-attr]
        last = frames[-1].message
        assert isinstance(last, StreamSample)
        np.testing.assert_array_equal(last.values, values)
        assert np.signbit(last.values[1, 2])  # -0.0 survives
        tip = last.readings["tip"]
        assert isinstance(tip, Force3) and tip.t == force.t
        np.testing.assert_array_equal(tip.force_S, force.force_S)
    finally:
        bus.close()


def test_a_remote_bind_is_refused_unless_asked_for_with_tls() -> None:
    with pytest.raises(ConfigError, match="allow_remote"):
        ZenohBusConfig(listen_port=7447, network=RuntimeNetworkConfig(bind_address="10.0.0.2"))
    with pytest.raises(ConfigError, match="tls"):
        RuntimeNetworkConfig(bind_address="10.0.0.2", allow_remote=True)
    with pytest.raises(ConfigError, match="beyond loopback"):
        ZenohBusConfig(connect=("192.168.1.10:7447",)).locators()
    listen, connect = ZenohBusConfig(listen_port=7447, connect=("127.0.0.1:7448",)).locators()
    assert (listen, connect) == (["tcp/127.0.0.1:7447"], ["tcp/127.0.0.1:7448"])


def test_the_latency_model_draws_are_seeded_clipped_and_lose_their_fraction() -> None:
    model = LatencyModel(latency_s=0.002, jitter_s=0.004, distribution="normal", drop_fraction=0.2)
    a, b = np.random.default_rng(3), np.random.default_rng(3)
    assert [model.sample(a) for _ in range(50)] == [model.sample(b) for _ in range(50)]
    rng = np.random.default_rng(7)
    draws = [model.sample(rng) for _ in range(4000)]
    delays = np.array([d for d in draws if d is not None])
    assert 0.17 < 1 - delays.size / 4000 < 0.23
    assert delays.min() == 0.0 and np.mean(delays == 0.0) > 0.2  # clipped, not negative
    uniform = LatencyModel(latency_s=0.010, jitter_s=0.003)
    u = np.array([uniform.sample(rng) for _ in range(2000)], dtype=float)
    assert u.min() >= 0.007 and u.max() <= 0.013 and abs(u.mean() - 0.010) < 3e-4
    for bad in ({"latency_s": -1.0}, {"jitter_s": float("nan")}, {"drop_fraction": 1.5}):
        with pytest.raises(ConfigError):
            LatencyModel(**bad)  # type: ignore[arg-type]


def _round_trips(client: DelayedClient, n: int) -> list[float]:
    out = []
    for seq in range(1, n + 1):
        t0 = time.perf_counter()
        reply = decode_frame(client.request(encode(InfoRequest(seq=seq)), timeout_s=2.0))
        out.append(time.perf_counter() - t0)
        assert isinstance(reply.message, InfoReply) and reply.message.seq == seq
    return out


@pytest.mark.parametrize("kind", ["inproc", "zenoh"])
def test_injected_latency_shows_up_in_the_round_trip(kind: str) -> None:
    if kind == "inproc":
        server_ch, client_ch = inproc_pair()
    else:
        endpoint = ZenohEndpoint(port=free_loopback_port(), key="inhand/plant")
        server_ch, client_ch = ZenohServer(endpoint), ZenohClient(endpoint)
    server = PlantServer(plant=FakePlant(), channel=server_ch)
    thread, stop = server.start()
    try:
        plain = DelayedClient(client_ch, LatencyModel(), np.random.default_rng(0))
        _round_trips(plain, 5)  # warm up
        base = statistics.median(_round_trips(plain, 20))
        latency = 0.020
        delayed = DelayedClient(
            client_ch, LatencyModel(latency_s=latency, jitter_s=0.005), np.random.default_rng(1)
        )
        slow = statistics.median(_round_trips(delayed, 20))
        # a request and its reply each wait ~20 ms: the round trip grows by at least ~40 ms
        assert slow - base >= 0.9 * 2 * latency
        lossy = DelayedClient(client_ch, LatencyModel(drop_fraction=1.0), np.random.default_rng(2))
        with pytest.raises(TransportError, match="lost"):
            lossy.request(encode(InfoRequest(seq=99)), timeout_s=0.05)
    finally:
        stop.set()
        thread.join(timeout=5.0)
        client_ch.close()
        server_ch.close()


@pytest.mark.parametrize("kind", ["inproc", "zenoh"])
def test_a_delayed_publisher_delivers_late_in_order(kind: str) -> None:
    bus = _bus(kind)
    try:
        sub = bus.subscriber("hb/x")
        model = LatencyModel(latency_s=0.050, jitter_s=0.030)
        pub = DelayedPublisher(bus.publisher("hb/x"), model, np.random.default_rng(4))
        time.sleep(0.1)
        sent: dict[int, float] = {}
        arrived: dict[int, float] = {}
        for seq in range(20):
            sent[seq] = time.monotonic()
            pub.put(encode(Heartbeat(seq=seq, node="x", t=sent[seq])))
            time.sleep(0.002)
            for p in sub.drain():
                arrived[decode_frame(p).message.seq] = time.monotonic()  # type: ignore[union-attr]
        deadline = time.monotonic() + 5.0
        while len(arrived) < 20 and time.monotonic() < deadline:
            for p in sub.drain():
                arrived[decode_frame(p).message.seq] = time.monotonic()  # type: ignore[union-attr]
            time.sleep(0.002)
        assert sorted(arrived) == list(range(20))
        order = sorted(arrived, key=lambda s: arrived[s])
        assert order == list(range(20))  # jitter does not reorder
        delays = [arrived[s] - sent[s] for s in range(20)]
        assert statistics.median(delays) >= 0.9 * 0.050
        pub.close()
    finally:
        bus.close()
