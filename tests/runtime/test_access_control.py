"""Who may talk to a node: the network file, a plant server that ignores senders outside its
allowed set (its plant never moves for them), and zenoh's own access control on loopback."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from runtime_nodes import FakePlant

from inhand.control.interface import Command
from inhand.errors import ConfigError, TransportError
from inhand.runtime.codec import decode, decode_frame, encode
from inhand.runtime.messages import (
    CommandMessage,
    ErrorReply,
    Request,
    StepRequest,
    StreamSample,
    WriteRequest,
)
from inhand.runtime.network import RuntimeNetworkConfig, UserPassword, load_network_config
from inhand.runtime.plant_server import PlantServer
from inhand.runtime.remote_plant import RemotePlant
from inhand.runtime.streams import ZenohBus, ZenohBusConfig
from inhand.runtime.transport import (
    ClientChannel,
    InprocClient,
    InprocServer,
    ZenohClient,
    ZenohEndpoint,
    ZenohServer,
    free_loopback_port,
    inproc_pair,
)

EXAMPLE = Path(__file__).parents[2] / "docs" / "runtime_network.example.toml"


def test_the_shipped_example_file_loads_as_loopback_with_its_allowed_peers() -> None:
    net = load_network_config(EXAMPLE)
    assert net.node_id == "finger" and net.bind_address == "127.0.0.1"
    assert net.allowed_peers == frozenset({"arm", "sensor", "finger"})
    assert net.accepts("arm") and not net.accepts("intruder")
    assert net.listen_locator(7447) == "tcp/127.0.0.1:7447" and net.zenoh_settings() == {}


def test_a_file_binding_beyond_loopback_needs_consent_and_tls(tmp_path: Path) -> None:
    for name in ("n.pem", "n.key", "ca.pem"):
        (tmp_path / name).write_text("-----BEGIN-----\n")
    remote = '[bind]\naddress = "192.168.1.20"\n'
    tls = '[tls]\ncertificate = "n.pem"\nprivate_key = "n.key"\nroot_ca = "ca.pem"\n'
    cases = [
        (remote, "allow_remote"),
        (remote + "allow_remote = true\n", "tls"),
        ("[bind]\nadress = '127.0.0.1'\n", "unknown keys"),
        ("[firewall]\n", "unknown table"),
        (
            '[auth]\nuser = "a"\npassword = "p"\n'
            '[access]\nzenoh_acl = true\nallowed_peers = ["a"]\n',
            "dictionary_file",
        ),
        ('[access]\nzenoh_acl = true\nallowed_peers = ["arm"]\n', "auth or tls"),
        (tls.replace("n.key", "missing.key"), "missing.key"),
    ]
    for i, (text, words) in enumerate(cases):
        path = tmp_path / f"bad{i}.toml"
        path.write_text(text)
        with pytest.raises(ConfigError, match=words):
            load_network_config(path)
    ok = tmp_path / "ok.toml"
    ok.write_text(
        remote + "allow_remote = true\n" + tls + '[access]\nallowed_peers = ["arm"]\n'
        "zenoh_acl = true\n"
    )
    net = load_network_config(ok)
    assert net.listen_locator(7447) == "tls/192.168.1.20:7447"
    settings = net.zenoh_settings()
    assert settings["transport/link/tls/enable_mtls"] is True
    assert settings["transport/link/tls/root_ca_certificate"] == str(tmp_path / "ca.pem")
    acl = settings["access_control"]
    assert acl["default_permission"] == "deny"
    assert acl["subjects"] == [{"id": "allowed_peers", "cert_common_names": ["arm"]}]


def test_a_peer_outside_the_allowed_set_cannot_move_the_plant() -> None:
    plant = FakePlant()
    server_ch, arm_ch = inproc_pair()
    assert isinstance(server_ch, InprocServer)
    server = PlantServer(plant=plant, channel=server_ch, allowed_peers=frozenset({"arm"}))
    thread, stop = server.start()
    try:
        with pytest.raises(TransportError, match="refused"):
            RemotePlant(InprocClient(server_ch), sender="intruder", connect_timeout_s=0.5)
        arm = RemotePlant(arm_ch, sender="arm")
        arm.write(Command(q_target=np.array([0.1, -0.2])))
        arm.step(5)
        t_after_arm = plant.time
        assert t_after_arm == pytest.approx(5 * plant.dt)
        np.testing.assert_array_equal(plant.q_command, [0.1, -0.2])
        before = server.counters.rejected_peer
        intruder = _RawRemote(InprocClient(server_ch), "intruder")
        for call in (
            lambda: intruder.write(Command(q_target=np.array([9.0, 9.0]))),
            lambda: intruder.step(50),
        ):
            with pytest.raises(TransportError, match="refused"):
                call()
        assert server.counters.rejected_peer == before + 2
        assert plant.time == t_after_arm  # its steps did not run
        np.testing.assert_array_equal(plant.q_command, [0.1, -0.2])  # nor its write
    finally:
        stop.set()
        thread.join(timeout=5.0)


class _RawRemote:
    """A client that skips RemotePlant's connect (whose info request is refused too)."""

    def __init__(self, client: ClientChannel, sender: str) -> None:
        self._client = client
        self._sender = sender
        self._seq = 0

    def _call(self, request: Request) -> None:
        reply = decode(self._client.request(encode(request, self._sender), 2.0))
        if isinstance(reply, ErrorReply):
            raise TransportError(f"{reply.kind}: {reply.reason}")

    def write(self, command: Command) -> None:
        self._seq += 1
        self._call(WriteRequest(seq=self._seq, command=CommandMessage.from_command(command)))

    def step(self, n: int) -> None:
        self._seq += 1
        self._call(StepRequest(seq=self._seq, n_steps=n))


# -- zenoh's own access control, on loopback ------------------------------------------------------
def _net(tmp_path: Path, user: str, *, listener: bool) -> RuntimeNetworkConfig:
    users = tmp_path / "users.txt"
    users.write_text("plant:plant-pw\narm:arm-pw\nintruder:intruder-pw\n")
    auth = UserPassword(
        user=user, password=f"{user}-pw", dictionary_file=users if listener else None
    )
    peers = frozenset({"plant", "arm"})
    return RuntimeNetworkConfig(node_id=user, auth=auth, allowed_peers=peers, zenoh_acl=listener)


def test_zenohs_access_control_keeps_an_authenticated_outsider_off_the_plant(
    tmp_path: Path,
) -> None:
    """zenoh's ACL (deny by default, the inhand/** keys allowed to users plant and arm): the
    intruder's session opens (its password is right) but its queries and puts never arrive."""
    plant = FakePlant()
    port = free_loopback_port()
    endpoint = ZenohEndpoint(port=port, key="inhand/plant")
    server_ch = ZenohServer(endpoint, network=_net(tmp_path, "plant", listener=True))
    server = PlantServer(plant=plant, channel=server_ch)  # no sender check: zenoh alone
    thread, stop = server.start()
    try:
        arm = RemotePlant(
            ZenohClient(endpoint, network=_net(tmp_path, "arm", listener=False)),
            sender="arm",
            timeout_s=1.0,
        )
        arm.write(Command(q_target=np.array([0.3, 0.4])))
        arm.step(2)
        assert plant.time == pytest.approx(2 * plant.dt)
        intruder_ch = ZenohClient(endpoint, network=_net(tmp_path, "intruder", listener=False))
        with pytest.raises(TransportError, match="no reply"):
            intruder_ch.request(b"anything", timeout_s=0.5)
        assert server.counters.requests == 3 and server.counters.rejected == 0  # never arrived
        np.testing.assert_array_equal(plant.q_command, [0.3, 0.4])
        assert plant.time == pytest.approx(2 * plant.dt)
        arm.close()
        intruder_ch.close()
    finally:
        stop.set()
        thread.join(timeout=5.0)
        server_ch.close()


def test_zenohs_access_control_drops_an_outsiders_stream(tmp_path: Path) -> None:
    port = free_loopback_port()
    listener = ZenohBus(
        ZenohBusConfig(listen_port=port, network=_net(tmp_path, "plant", listener=True))
    )
    sub = listener.subscriber("dome/f1")
    senders = {
        who: ZenohBus(
            ZenohBusConfig(
                connect=(f"127.0.0.1:{port}",), network=_net(tmp_path, who, listener=False)
            )
        )
        for who in ("arm", "intruder")
    }
    try:
        pubs = {who: bus.publisher("dome/f1") for who, bus in senders.items()}
        time.sleep(0.3)
        for seq in range(5):
            for who, pub in pubs.items():
                sample = StreamSample(seq=seq, stream="dome/f1", t=0.0, values=np.zeros(1))
                pub.put(encode(sample, sender=who))
        time.sleep(0.3)
        got = [decode_frame(p).sender for p in sub.drain()]
        assert got.count("arm") == 5 and "intruder" not in got
    finally:
        for bus in senders.values():
            bus.close()
        listener.close()
