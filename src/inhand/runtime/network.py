"""Who may talk to a node: the bind address, TLS files, authentication and the allowed peers,
from one TOML file (``docs/runtime_network.example.toml`` documents every key).

Loopback is the default: a session listens on ``127.0.0.1`` and connects only to
``127.0.0.1``. Any other address is refused unless the file says ``allow_remote = true`` *and*
gives TLS files; then the zenoh links are ``tls/`` with the given certificate, key and CA (mutual
authentication by default). The allowed peer ids are enforced twice where possible: by each
node or plant server on the frame's sender id (a counter ``rejected_peer``), and by zenoh's own
access control (deny by default, allow the runtime's keys for the allowed peers), whose subjects
are the peers' user names (zenoh user/password authentication) or certificate common names
(TLS). A sender id is only what the sender claims: it is trustworthy only on authenticated
links (TLS with mutual authentication, or user/password).
"""

from __future__ import annotations

import ipaddress
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from inhand.errors import ConfigError

__all__ = [
    "LOOPBACK",
    "RuntimeNetworkConfig",
    "TlsFiles",
    "UserPassword",
    "load_network_config",
]

LOOPBACK = "127.0.0.1"
_ID = re.compile(r"^[A-Za-z0-9_.\-]{1,64}$")
_PREFIX = re.compile(r"^[A-Za-z0-9_\-]+(/[A-Za-z0-9_\-]+)*$")


def _check_id(what: str, value: Any) -> None:
    if not isinstance(value, str) or not _ID.match(value):
        raise ConfigError(f"{what} must be 1-64 of [A-Za-z0-9_.-], got {value!r}")


@dataclass(frozen=True, kw_only=True)
class TlsFiles:
    """The TLS files of this node's zenoh links (PEM).

    Attributes:
        certificate: this node's certificate (its common name is its peer id for zenoh's
            access control; its subjectAltName must hold the address the peers connect to,
            e.g. ``IP:127.0.0.1``, or they refuse it).
        private_key: this node's private key.
        root_ca: the CA that signed every allowed peer's certificate.
        mutual: require the peer's certificate too (mutual TLS); the sender ids are
            trustworthy only then, and zenoh's access control learns the peers' common
            names only then.
    """

    certificate: Path
    private_key: Path
    root_ca: Path
    mutual: bool = True

    def __post_init__(self) -> None:
        for name in ("certificate", "private_key", "root_ca"):
            path = getattr(self, name)
            if not isinstance(path, Path) or not path.is_file():
                raise ConfigError(f"tls {name} {str(path)!r} is not a file")


@dataclass(frozen=True, kw_only=True)
class UserPassword:
    """zenoh user/password authentication of this node's links.

    Attributes:
        user: this node's user name (its peer id for zenoh's access control).
        password: this node's password (keep the file readable by its owner only).
        dictionary_file: ``user:password`` lines of the peers this node accepts (a listening
            node needs it), or None.
    """

    user: str
    password: str
    dictionary_file: Path | None = None

    def __post_init__(self) -> None:
        _check_id("auth user", self.user)
        if not isinstance(self.password, str) or not self.password:
            raise ConfigError("auth password must be a non-empty string")
        f = self.dictionary_file
        if f is not None and (not isinstance(f, Path) or not f.is_file()):
            raise ConfigError(f"auth dictionary_file {str(f)!r} is not a file")


@dataclass(frozen=True, kw_only=True)
class RuntimeNetworkConfig:
    """Where a node listens and whom it accepts.

    Attributes:
        node_id: this node's id, the sender id on everything it sends ("" when unnamed).
        bind_address: the IPv4 address zenoh sessions listen on; ``127.0.0.1`` unless
            ``allow_remote`` and ``tls`` are both given.
        allow_remote: the user's explicit consent to listen on / connect to a non-loopback
            address.
        tls: TLS files (required beyond loopback), or None for plain TCP on loopback.
        auth: zenoh user/password authentication, or None.
        allowed_peers: ids whose messages a node or plant server accepts; None accepts any
            sender (the loopback default).
        zenoh_acl: also configure zenoh's access control (deny by default; allow the
            ``key_prefix`` keys to the allowed peers, matched by user name or certificate
            common name); needs ``allowed_peers`` and ``auth`` or ``tls``.
        key_prefix: the zenoh key prefix of the runtime's streams, plant and heartbeats.
    """

    node_id: str = ""
    bind_address: str = LOOPBACK
    allow_remote: bool = False
    tls: TlsFiles | None = None
    auth: UserPassword | None = None
    allowed_peers: frozenset[str] | None = None
    zenoh_acl: bool = False
    key_prefix: str = "inhand"

    def __post_init__(self) -> None:
        if self.node_id != "":
            _check_id("node id", self.node_id)
        self.check_address(self.bind_address)
        if self.allowed_peers is not None:
            if not isinstance(self.allowed_peers, frozenset) or not self.allowed_peers:
                raise ConfigError(f"allowed_peers must be a non-empty set: {self.allowed_peers!r}")
            for peer in self.allowed_peers:
                _check_id("allowed peer", peer)
        if self.zenoh_acl:
            if self.allowed_peers is None:
                raise ConfigError("zenoh_acl needs allowed_peers (whom to allow)")
            if self.auth is None and self.tls is None:
                raise ConfigError("zenoh_acl needs auth or tls: zenoh matches peers by them")
            if self.auth is None and self.tls is not None and not self.tls.mutual:
                raise ConfigError(
                    "zenoh_acl with [tls] needs mutual = true: zenoh matches the peers by their "
                    "certificates' common names, which it sees only with mutual TLS"
                )
            if self.tls is None and self.auth is not None and self.auth.dictionary_file is None:
                raise ConfigError(
                    "zenoh_acl with [auth] needs its dictionary_file: only the side that checks "
                    "the peers' passwords knows their user names (give the ACL to the listener)"
                )
        if not _PREFIX.match(self.key_prefix):
            raise ConfigError(f"key_prefix must be plain segments, got {self.key_prefix!r}")

    # -- addresses --------------------------------------------------------------------------
    def check_address(self, address: str) -> None:
        """ConfigError unless ``address`` is loopback or remote binding was asked for with TLS."""
        try:
            ip = ipaddress.IPv4Address(address)
        except (ipaddress.AddressValueError, TypeError):
            raise ConfigError(f"address {address!r} is not an IPv4 address") from None
        if str(ip) == LOOPBACK:
            return
        if not self.allow_remote:
            raise ConfigError(
                f"address {address} is beyond loopback: set allow_remote = true (with TLS files) "
                "in the network file to bind or connect there"
            )
        if self.tls is None:
            raise ConfigError(f"address {address} is beyond loopback: it needs the [tls] files")

    @property
    def protocol(self) -> str:
        """``tls`` when TLS files are given, else ``tcp``."""
        return "tls" if self.tls is not None else "tcp"

    def listen_locator(self, port: int) -> str:
        """The zenoh locator to listen on, ``PROTO/BIND:PORT``."""
        return f"{self.protocol}/{self.bind_address}:{port}"

    def connect_locator(self, host: str, port: int) -> str:
        """The zenoh locator to connect to; ConfigError for a non-loopback host not allowed."""
        self.check_address(host)
        return f"{self.protocol}/{host}:{port}"

    def accepts(self, sender: str) -> bool:
        """Whether a message from ``sender`` may be acted on."""
        return self.allowed_peers is None or sender in self.allowed_peers

    # -- zenoh ------------------------------------------------------------------------------
    def zenoh_settings(self) -> dict[str, Any]:
        """zenoh config entries (path -> JSON value) for TLS, authentication and access
        control."""
        out: dict[str, Any] = {}
        if self.tls is not None:
            tls = "transport/link/tls/"
            out[tls + "root_ca_certificate"] = str(self.tls.root_ca)
            out[tls + "listen_certificate"] = str(self.tls.certificate)
            out[tls + "listen_private_key"] = str(self.tls.private_key)
            out[tls + "connect_certificate"] = str(self.tls.certificate)
            out[tls + "connect_private_key"] = str(self.tls.private_key)
            out[tls + "enable_mtls"] = self.tls.mutual
        if self.auth is not None:
            usrpwd: dict[str, str] = {"user": self.auth.user, "password": self.auth.password}
            if self.auth.dictionary_file is not None:
                usrpwd["dictionary_file"] = str(self.auth.dictionary_file)
            out["transport/auth/usrpwd"] = usrpwd
        if self.zenoh_acl:
            out["access_control"] = self._acl()
        return out

    def _acl(self) -> dict[str, Any]:
        assert self.allowed_peers is not None
        peers = sorted(self.allowed_peers)
        subject: dict[str, Any] = {"id": "allowed_peers"}
        if self.auth is not None:
            subject["usernames"] = peers
        else:
            subject["cert_common_names"] = peers
        rule = {
            "id": "runtime_keys",
            "permission": "allow",
            "flows": ["ingress", "egress"],
            "messages": [
                "put",
                "delete",
                "declare_subscriber",
                "query",
                "reply",
                "declare_queryable",
            ],
            "key_exprs": [f"{self.key_prefix}/**"],
        }
        return {
            "enabled": True,
            "default_permission": "deny",
            "rules": [rule],
            "subjects": [subject],
            "policies": [{"id": "peers", "rules": ["runtime_keys"], "subjects": ["allowed_peers"]}],
        }


# -- the file -------------------------------------------------------------------------------
_TABLES: dict[str, frozenset[str]] = {
    "node": frozenset({"id"}),
    "bind": frozenset({"address", "allow_remote"}),
    "tls": frozenset({"certificate", "private_key", "root_ca", "mutual"}),
    "auth": frozenset({"user", "password", "dictionary_file"}),
    "access": frozenset({"allowed_peers", "zenoh_acl", "key_prefix"}),
}


def load_network_config(path: Path) -> RuntimeNetworkConfig:
    """The network configuration in the TOML file ``path`` (relative file paths in it are
    relative to its folder); ConfigError naming any unknown or bad key."""
    try:
        raw = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"cannot read the network file {str(path)!r}: {exc}") from None
    for table, value in raw.items():
        if table not in _TABLES or not isinstance(value, dict):
            raise ConfigError(f"unknown table [{table}] in {path}; known: {sorted(_TABLES)}")
        extra = set(value) - _TABLES[table]
        if extra:
            raise ConfigError(f"unknown keys {sorted(extra)} in [{table}] of {path}")
    base = Path(path).parent

    def file(value: Any, what: str) -> Path:
        if not isinstance(value, str):
            raise ConfigError(f"{what} must be a path string, got {value!r}")
        p = Path(value)
        return p if p.is_absolute() else base / p

    node, bind = raw.get("node", {}), raw.get("bind", {})
    access = raw.get("access", {})
    tls = raw.get("tls")
    auth = raw.get("auth")
    peers = access.get("allowed_peers")
    if peers is not None and not (
        isinstance(peers, list) and all(isinstance(x, str) for x in peers)
    ):
        raise ConfigError(f"[access] allowed_peers must be a list of ids, got {peers!r}")
    for table, key, value in (
        ("bind", "allow_remote", bind.get("allow_remote", False)),
        ("access", "zenoh_acl", access.get("zenoh_acl", False)),
        ("tls", "mutual", (tls or {}).get("mutual", True)),
    ):
        if not isinstance(value, bool):
            raise ConfigError(f"[{table}] {key} must be true or false, got {value!r}")
    return RuntimeNetworkConfig(
        node_id=node.get("id", ""),
        bind_address=bind.get("address", LOOPBACK),
        allow_remote=bind.get("allow_remote", False),
        tls=None
        if tls is None
        else TlsFiles(
            certificate=file(tls.get("certificate"), "[tls] certificate"),
            private_key=file(tls.get("private_key"), "[tls] private_key"),
            root_ca=file(tls.get("root_ca"), "[tls] root_ca"),
            mutual=tls.get("mutual", True),
        ),
        auth=None
        if auth is None
        else UserPassword(
            user=auth.get("user"),
            password=auth.get("password"),
            dictionary_file=None
            if auth.get("dictionary_file") is None
            else file(auth["dictionary_file"], "[auth] dictionary_file"),
        ),
        allowed_peers=None if peers is None else frozenset(peers),
        zenoh_acl=access.get("zenoh_acl", False),
        key_prefix=access.get("key_prefix", "inhand"),
    )
