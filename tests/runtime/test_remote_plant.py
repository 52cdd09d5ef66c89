"""RemotePlant over inproc and zenoh gives the observations a direct SimPlant gives, bit for
bit; bad messages are rejected and counted without reaching the plant; the watchdog holds."""

from __future__ import annotations

import logging
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pytest
from runtime_worlds import assert_same_observation, reorient_world

from inhand.control.interface import Command, Observation
from inhand.control.plant import Plant
from inhand.errors import PlantFailure, TransportError
from inhand.runtime import messages as m
from inhand.runtime.codec import decode, encode
from inhand.runtime.plant_server import PlantServer, PlantServerConfig
from inhand.runtime.remote_plant import RemoteLinkLost, RemotePlant
from inhand.runtime.transport import (
    ClientChannel,
    ServerChannel,
    ZenohClient,
    ZenohEndpoint,
    ZenohServer,
    free_loopback_port,
    inproc_pair,
)


def _channels(kind: str) -> tuple[ServerChannel, ClientChannel]:
    if kind == "inproc":
        return inproc_pair()
    endpoint = ZenohEndpoint(port=free_loopback_port(), key="test/plant")
    return ZenohServer(endpoint), ZenohClient(endpoint)


@contextmanager
def _served(plant: Plant, kind: str, **config: float) -> Iterator[tuple[PlantServer, RemotePlant]]:
    server_ch, client_ch = _channels(kind)
    server = PlantServer(plant=plant, channel=server_ch, config=PlantServerConfig(**config))
    thread, stop = server.start()
    remote = RemotePlant(client_ch)
    try:
        yield server, remote
    finally:
        stop.set()
        thread.join(timeout=5.0)
        remote.close()
        server_ch.close()


def _drive(plant: Plant, n: int = 12) -> list[Observation]:
    """A fixed command sequence: small sinusoidal offsets about the start, 5 steps each."""
    q0 = plant.read().q_command
    out = [plant.read()]
    for k in range(n):
        offset = 0.05 * np.sin(0.7 * k + np.arange(q0.size))
        plant.write(Command(q_target=q0 + offset))
        plant.step(5)
        out.append(plant.read())
    return out


@pytest.fixture(scope="module")
def direct() -> list[Observation]:
    return _drive(reorient_world().plant)


@pytest.mark.parametrize("kind", ["inproc", "zenoh"])
def test_remote_observations_are_bit_identical_to_a_direct_plant(
    kind: str, direct: list[Observation]
) -> None:
    world = reorient_world()
    with _served(world.plant, kind) as (server, remote):
        assert remote.dt == world.plant.dt
        remote_obs = _drive(remote)
        assert remote.time == world.plant.time == pytest.approx(12 * 5 * remote.dt)
    assert len(remote_obs) == len(direct)
    assert set(direct[-1].readings) == {f"{f}_force" for f in ("thumb", "index", "middle", "ring")}
    for a, b in zip(direct, remote_obs, strict=True):
        assert_same_observation(a, b)
    # the joints moved: the sequence exercised the plant
    assert not np.array_equal(direct[0].joints.q, direct[-1].joints.q)
    assert server.counters.rejected == 0 and server.counters.requests > 3 * 12


def test_bad_messages_are_rejected_counted_and_never_reach_the_plant(
    caplog: pytest.LogCaptureFixture,
) -> None:
    world = reorient_world()
    server_ch, client_ch = inproc_pair()
    server = PlantServer(plant=world.plant, channel=server_ch)
    t0, q0 = world.plant.time, world.plant.read().q_command
    good = encode(m.StepRequest(seq=1, n_steps=3))
    wrong_version = good.replace(f'"v":{m.SCHEMA_VERSION}'.encode(), b'"v":9', 1)
    unknown = good.replace(b"StepRequest", b"StopRequest", 1)
    not_request = encode(m.AckReply(seq=1, t=0.0))
    nan_write = encode(
        m.WriteRequest(seq=2, command=m.CommandMessage(q_target=np.zeros(q0.size)))
    ).replace(b'"seq":2', b'"seq":-2', 1)
    with caplog.at_level(logging.WARNING, logger="inhand.runtime.plant_server"):
        for payload in (
            b"garbage",
            good[:-3] + b"]]]",
            wrong_version,
            unknown,
            not_request,
            nan_write,
        ):
            reply = decode(server.handle(payload))
            assert isinstance(reply, m.ErrorReply) and reply.kind == "malformed"
    c = server.counters
    assert (c.malformed, c.wrong_version, c.unknown_type, c.not_a_request) == (3, 1, 1, 1)
    assert c.requests == 0
    assert world.plant.time == t0 and np.array_equal(world.plant.read().q_command, q0)
    assert sum("rejected a message" in r.message for r in caplog.records) == 6
    assert any("schema version 9" in r.message for r in caplog.records)
    # the server still serves
    reply = decode(server.handle(good))
    assert isinstance(reply, m.AckReply) and reply.seq == 1
    assert reply.t == pytest.approx(t0 + 3 * world.plant.dt)
    # a client sees a refusal as a TransportError, a plant failure as PlantFailure
    thread, stop = server.start()
    try:
        remote = RemotePlant(client_ch)
        with pytest.raises(TransportError, match="no action named 'launch'"):
            remote.action("launch")
        with pytest.raises(PlantFailure, match="malformed command"):
            remote.write(Command(q_target=np.full(q0.size, np.nan)))
        with pytest.raises(PlantFailure, match="remote plant: refused a malformed command"):
            remote.write(Command(q_target=np.zeros(q0.size + 1)))
        assert c.plant_failures == 1 and c.refused == 1
    finally:
        stop.set()
        thread.join(5.0)


def test_the_watchdog_holds_the_last_command_and_logs_once(
    caplog: pytest.LogCaptureFixture,
) -> None:
    world = reorient_world()
    plant = world.plant
    now = [0.0]
    server_ch, client_ch = inproc_pair()
    server = PlantServer(
        plant=plant,
        channel=server_ch,
        config=PlantServerConfig(watchdog_timeout_s=0.2, poll_s=0.001),
        clock=lambda: now[0],
    )
    q_last = plant.read().q_command + 0.01
    server.handle(encode(m.WriteRequest(seq=1, command=m.CommandMessage(q_target=q_last))))
    # someone else (a confused process) writes straight to the plant: the hold must undo it
    plant.write(Command(q_target=q_last + 0.3))
    plant.write(Command(q_target=q_last))
    with caplog.at_level(logging.WARNING, logger="inhand.runtime.plant_server"):
        now[0] = 0.19
        server.serve_once()
        assert not server.held
        now[0] = 0.25
        server.serve_once()
        server.serve_once()
        now[0] = 5.0
        server.serve_once()
    assert server.held and server.counters.watchdog_trips == 1
    lines = [r.message for r in caplog.records if "watchdog" in r.message]
    assert len(lines) == 1 and "safe hold at the last command" in lines[0], lines
    assert np.array_equal(plant.read().q_command, q_last)
    # the next valid request releases the hold
    server.handle(encode(m.ReadRequest(seq=2)))
    assert not server.held
    client_ch.close()


def test_a_lost_link_is_a_plant_failure() -> None:
    server_ch, client_ch = inproc_pair()
    with pytest.raises(RemoteLinkLost, match="lost"):
        RemotePlant(client_ch, timeout_s=0.05, connect_timeout_s=0.1)
    endpoint = ZenohEndpoint(port=free_loopback_port(), key="test/nobody")
    with pytest.raises(TransportError, match="could not open the zenoh client"):
        ZenohClient(endpoint)  # nobody listens there
    server_z, client_z = _channels("zenoh")
    server = PlantServer(plant=reorient_world().plant, channel=server_z)
    thread, stop = server.start()
    remote = RemotePlant(client_z, timeout_s=0.2)
    remote.step(1)
    stop.set()
    thread.join(5.0)
    server_z.close()  # the plant process is gone
    try:
        with pytest.raises(RemoteLinkLost, match="no reply"):
            remote.step(1)
    finally:
        remote.close()
    assert isinstance(RemoteLinkLost("x"), PlantFailure)
    server_ch.close()


def test_only_loopback_endpoints_are_accepted() -> None:
    from inhand.errors import ConfigError

    assert ZenohEndpoint.parse("tcp/127.0.0.1:7447").port == 7447
    for bad in ("tcp/0.0.0.0:7447", "tcp/192.168.1.2:7447", "udp/127.0.0.1:7447"):
        with pytest.raises(ConfigError, match="only loopback"):
            ZenohEndpoint.parse(bad)
    with pytest.raises(ConfigError, match="key"):
        ZenohEndpoint(port=7447, key="inhand/**")
