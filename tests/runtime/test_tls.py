"""zenoh over mutual TLS on loopback, end to end: a throwaway CA and node certificates made with
the ``openssl`` CLI at test time, network files loaded as a user writes them, streams and a
plant's request/reply through ``tls/127.0.0.1`` links; a certificate from another CA (or none)
never reaches the plant; zenoh's access control matches the certificates' common names."""

from __future__ import annotations

import json
import shutil
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from runtime_nodes import FakePlant

from inhand.control.interface import Command
from inhand.errors import ConfigError, TransportError
from inhand.runtime.codec import decode_frame, encode
from inhand.runtime.messages import StreamSample
from inhand.runtime.network import RuntimeNetworkConfig, TlsFiles, load_network_config
from inhand.runtime.plant_server import PlantServer
from inhand.runtime.remote_plant import RemoteLinkLost, RemotePlant
from inhand.runtime.streams import Subscriber, ZenohBus, ZenohBusConfig
from inhand.runtime.transport import (
    ZenohClient,
    ZenohEndpoint,
    ZenohServer,
    free_loopback_port,
    open_zenoh,
    zenoh_config,
)

OPENSSL = shutil.which("openssl")
pytestmark = pytest.mark.skipif(
    OPENSSL is None, reason="the openssl CLI is needed to make the test certificates"
)

ALLOWED = ("plant", "arm")
LEAF_EXTENSIONS = (
    "basicConstraints=critical,CA:FALSE\n"
    "keyUsage=critical,digitalSignature\n"
    "extendedKeyUsage=serverAuth,clientAuth\n"
    "subjectAltName=IP:127.0.0.1,DNS:localhost\n"
)


def _openssl(*args: str, cwd: Path) -> None:
    assert OPENSSL is not None
    subprocess.run([OPENSSL, *args], cwd=cwd, check=True, capture_output=True, timeout=30)


def _make_ca(d: Path, name: str) -> None:
    _openssl(
        "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
        "-keyout", f"{name}.key", "-out", f"{name}.pem", "-days", "2", "-subj", f"/CN={name}",
        "-addext", "basicConstraints=critical,CA:TRUE",
        "-addext", "keyUsage=critical,keyCertSign,cRLSign",
        cwd=d,
    )  # fmt: skip


def _make_leaf(d: Path, name: str, ca: str) -> None:
    (d / f"{name}.ext").write_text(LEAF_EXTENSIONS)
    _openssl(
        "req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
        "-keyout", f"{name}.key", "-out", f"{name}.csr", "-subj", f"/CN={name}",
        cwd=d,
    )  # fmt: skip
    _openssl(
        "x509", "-req", "-in", f"{name}.csr", "-CA", f"{ca}.pem", "-CAkey", f"{ca}.key",
        "-CAcreateserial", "-days", "2", "-extfile", f"{name}.ext", "-out", f"{name}.pem",
        cwd=d,
    )  # fmt: skip


@pytest.fixture(scope="module")
def pki(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with CA ``ca`` (plant, arm, outsider) and CA ``rogue_ca`` (intruder)."""
    d = tmp_path_factory.mktemp("pki")
    for ca in ("ca", "rogue_ca"):
        _make_ca(d, ca)
    for leaf, ca in (("plant", "ca"), ("arm", "ca"), ("outsider", "ca"), ("intruder", "rogue_ca")):
        _make_leaf(d, leaf, ca)
    return d


def _network(pki: Path, who: str, *, acl: bool = False) -> RuntimeNetworkConfig:
    """``who``'s network file as a user writes it (every node trusts CA ``ca``), loaded."""
    path = pki / f"{who}{'-acl' if acl else ''}.toml"
    path.write_text(
        f'[node]\nid = "{who}"\n'
        f'[tls]\ncertificate = "{who}.pem"\nprivate_key = "{who}.key"\nroot_ca = "ca.pem"\n'
        f"[access]\nallowed_peers = {json.dumps(list(ALLOWED))}\n"
        f"zenoh_acl = {'true' if acl else 'false'}\n"
    )
    net = load_network_config(path)
    assert net.tls is not None and net.tls.mutual and net.protocol == "tls"
    return net


def _sample(seq: int) -> StreamSample:
    return StreamSample(seq=seq, stream="dome/f1", t=0.01 * seq, values=np.array([seq, 0.2, -1.0]))


def _exchange(pubs: dict[str, Any], sub: Subscriber, *, n: int = 5) -> list[tuple[str, Any]]:
    """Every publisher puts one sample each 20 ms (each frame names its publisher's key in
    ``pubs`` as sender) until ``n`` from ``arm`` arrived (or 5 s), then a few more rounds;
    returns what arrived as (sender, message)."""
    got: list[tuple[str, Any]] = []
    seq, extra, t_end = 0, 5, time.monotonic() + 5.0
    while time.monotonic() < t_end and extra > 0:
        for who, pub in pubs.items():
            pub.put(encode(_sample(seq), sender=who))
        seq += 1
        time.sleep(0.02)
        got += [(f.sender, f.message) for f in map(decode_frame, sub.drain())]
        if sum(s == "arm" for s, _ in got) >= n:
            extra -= 1
    return got


@pytest.fixture
def plant_server(pki: Path, request: pytest.FixtureRequest) -> Iterator[tuple[Any, ...]]:
    """A FakePlant behind a PlantServer on a ``tls/127.0.0.1`` queryable (zenoh ACL when the
    test is parametrised with ``acl=True``); the server checks no sender ids (TLS alone)."""
    acl = getattr(request, "param", False)
    plant = FakePlant()
    endpoint = ZenohEndpoint(port=free_loopback_port(), key="inhand/plant")
    channel = ZenohServer(endpoint, network=_network(pki, "plant", acl=acl))
    assert channel.locator == f"tls/127.0.0.1:{endpoint.port}"
    server = PlantServer(plant=plant, channel=channel)
    thread, stop = server.start()
    try:
        yield plant, server, endpoint
    finally:
        stop.set()
        thread.join(timeout=5.0)
        channel.close()


def _arm_moves_the_plant(pki: Path, plant: FakePlant, endpoint: ZenohEndpoint) -> None:
    arm = RemotePlant(ZenohClient(endpoint, network=_network(pki, "arm")), sender="arm")
    try:
        arm.write(Command(q_target=np.array([0.3, -0.4])))
        arm.step(4)
        obs = arm.read()
    finally:
        arm.close()
    assert plant.time == pytest.approx(4 * plant.dt)
    np.testing.assert_array_equal(plant.q_command, [0.3, -0.4])
    np.testing.assert_array_equal(obs.q_command, [0.3, -0.4])
    assert obs.t == pytest.approx(4 * plant.dt)


# -- (a) mutual TLS carries streams and plant requests ---------------------------------------
def test_mutual_tls_carries_stream_samples_both_ways(pki: Path) -> None:
    port = free_loopback_port()
    plant_bus = ZenohBus(ZenohBusConfig(listen_port=port, network=_network(pki, "plant")))
    arm_bus = ZenohBus(ZenohBusConfig(connect=(f"127.0.0.1:{port}",), network=_network(pki, "arm")))
    try:
        assert arm_bus.config.locators() == ([], [f"tls/127.0.0.1:{port}"])
        to_plant = plant_bus.subscriber("dome/f1")
        to_arm = arm_bus.subscriber("dome/f1")
        got = _exchange({"arm": arm_bus.publisher("dome/f1")}, to_plant)
        assert len(got) >= 5 and {s for s, _ in got} == {"arm"}
        for _, message in got:
            assert isinstance(message, StreamSample)
            np.testing.assert_array_equal(message.values, [message.seq, 0.2, -1.0])
        back = _exchange({"arm": plant_bus.publisher("dome/f1")}, to_arm)  # the other way
        assert len(back) >= 5
    finally:
        arm_bus.close()
        plant_bus.close()


def test_mutual_tls_carries_a_plant_request_and_reply(
    pki: Path, plant_server: tuple[Any, ...]
) -> None:
    plant, server, endpoint = plant_server
    _arm_moves_the_plant(pki, plant, endpoint)
    assert server.counters.requests == 4 and server.counters.rejected == 0  # info write step read


# -- (b) another CA's certificate, or none, gets nothing through -----------------------------
def _intruder(pki: Path, *, trusts: str) -> RuntimeNetworkConfig:
    """A client with a certificate of ``rogue_ca`` that trusts ``trusts`` (``ca``: it would
    accept the plant, so only mutual TLS keeps it out)."""
    return RuntimeNetworkConfig(
        node_id="arm",  # it claims to be the arm
        tls=TlsFiles(
            certificate=pki / "intruder.pem",
            private_key=pki / "intruder.key",
            root_ca=pki / f"{trusts}.pem",
        ),
    )


def _no_certificate_client(pki: Path, endpoint: ZenohEndpoint) -> Any:
    """A zenoh client that trusts the plant's CA but presents no certificate."""

    def config(zenoh: Any) -> Any:
        c = zenoh_config(zenoh, "client", [], [f"tls/127.0.0.1:{endpoint.port}"])
        c.insert_json5("transport/link/tls/root_ca_certificate", json.dumps(str(pki / "ca.pem")))
        return c

    return open_zenoh(config, "client without a certificate")


def test_a_certificate_from_another_ca_or_none_cannot_move_the_plant(
    pki: Path, plant_server: tuple[Any, ...]
) -> None:
    plant, server, endpoint = plant_server
    for trusts in ("ca", "rogue_ca"):
        with pytest.raises(TransportError, match=r"could not open the zenoh client.*tls"):
            ZenohClient(endpoint, network=_intruder(pki, trusts=trusts))
    with pytest.raises(TransportError, match="could not open"):
        _no_certificate_client(pki, endpoint)
    assert server.counters.requests == 0 and plant.time == 0.0  # nothing arrived
    np.testing.assert_array_equal(plant.q_command, [0.0, 0.0])
    _arm_moves_the_plant(pki, plant, endpoint)  # while the right certificate still works


def test_a_stream_from_another_cas_certificate_never_arrives(pki: Path) -> None:
    port = free_loopback_port()
    plant_bus = ZenohBus(ZenohBusConfig(listen_port=port, network=_network(pki, "plant")))
    senders = {
        "arm": _network(pki, "arm"),
        "intruder": _intruder(pki, trusts="ca"),
    }
    buses = {
        who: ZenohBus(ZenohBusConfig(connect=(f"127.0.0.1:{port}",), network=net))
        for who, net in senders.items()
    }
    try:
        sub = plant_bus.subscriber("dome/f1")
        got = _exchange({who: bus.publisher("dome/f1") for who, bus in buses.items()}, sub)
        senders_seen = [s for s, _ in got]
        assert senders_seen.count("arm") >= 5 and "intruder" not in senders_seen
    finally:
        for bus in buses.values():
            bus.close()
        plant_bus.close()


# -- zenoh's access control by certificate common name ---------------------------------------
@pytest.mark.parametrize("plant_server", [True], indirect=True)
def test_zenoh_acl_keeps_a_valid_certificate_with_another_common_name_off_the_plant(
    pki: Path, plant_server: tuple[Any, ...]
) -> None:
    """``outsider``'s certificate is signed by the right CA (its TLS link opens) but its common
    name is not an allowed peer: zenoh drops its queries, even though its frames claim to
    come from ``arm``."""
    plant, server, endpoint = plant_server
    outsider = RuntimeNetworkConfig(
        node_id="arm",
        tls=TlsFiles(
            certificate=pki / "outsider.pem",
            private_key=pki / "outsider.key",
            root_ca=pki / "ca.pem",
        ),
    )
    channel = ZenohClient(endpoint, network=outsider)  # the link itself is accepted
    try:
        with pytest.raises(RemoteLinkLost, match=r"no reply .* at tls/127\.0\.0\.1"):
            RemotePlant(channel, sender="arm", timeout_s=0.3, connect_timeout_s=0.6)
    finally:
        channel.close()
    assert server.counters.requests == 0 and plant.time == 0.0
    _arm_moves_the_plant(pki, plant, endpoint)  # CN "arm" is allowed


def test_zenoh_acl_drops_the_stream_of_a_common_name_outside_the_allowed_peers(
    pki: Path,
) -> None:
    port = free_loopback_port()
    plant_bus = ZenohBus(ZenohBusConfig(listen_port=port, network=_network(pki, "plant", acl=True)))
    buses = {
        who: ZenohBus(ZenohBusConfig(connect=(f"127.0.0.1:{port}",), network=_network(pki, who)))
        for who in ("arm", "outsider")
    }
    try:
        sub = plant_bus.subscriber("dome/f1")
        got = _exchange({who: bus.publisher("dome/f1") for who, bus in buses.items()}, sub)
        senders_seen = [s for s, _ in got]
        assert senders_seen.count("arm") >= 5 and "outsider" not in senders_seen
    finally:
        for bus in buses.values():
            bus.close()
        plant_bus.close()


def test_an_acl_on_common_names_needs_mutual_tls(pki: Path) -> None:
    """Without mutual TLS the listener never sees a peer's common name: the ACL would deny
    everyone, so the file is refused."""
    path = pki / "one-way.toml"
    path.write_text(
        '[tls]\ncertificate = "plant.pem"\nprivate_key = "plant.key"\nroot_ca = "ca.pem"\n'
        'mutual = false\n[access]\nallowed_peers = ["arm"]\nzenoh_acl = true\n'
    )
    with pytest.raises(ConfigError, match="mutual = true"):
        load_network_config(path)


def test_one_way_tls_still_encrypts_the_plant_link(pki: Path) -> None:
    """``mutual = false``: the client checks the plant's certificate, the plant checks none
    (any client that trusts the CA gets through, the no-certificate one included)."""
    one_way = {
        who: RuntimeNetworkConfig(
            node_id=who,
            tls=TlsFiles(
                certificate=pki / f"{who}.pem",
                private_key=pki / f"{who}.key",
                root_ca=pki / "ca.pem",
                mutual=False,
            ),
        )
        for who in ALLOWED
    }
    plant = FakePlant()
    endpoint = ZenohEndpoint(port=free_loopback_port(), key="inhand/plant")
    channel = ZenohServer(endpoint, network=one_way["plant"])
    thread, stop = PlantServer(plant=plant, channel=channel).start()
    try:
        session = _no_certificate_client(pki, endpoint)
        session.close()
        arm = RemotePlant(ZenohClient(endpoint, network=one_way["arm"]), sender="arm")
        arm.step(3)
        arm.close()
        assert plant.time == pytest.approx(3 * plant.dt)
    finally:
        stop.set()
        thread.join(timeout=5.0)
        channel.close()
