"""One call gives an experiment its plant over the transport it was asked for.

:func:`open_plant_host` with ``transport``:

- ``local``: the factory's plant itself, in this process (no link; today's behaviour).
- ``inproc``: a :class:`~inhand.runtime.plant_server.PlantServer` on a thread of this process
  and a :class:`~inhand.runtime.remote_plant.RemotePlant` client over an in-process channel:
  the codec and the server in the path, no second process.
- ``zenoh``: the plant built by ``factory(config)`` in a spawned process, served over zenoh on
  loopback (:class:`~inhand.runtime.plant_process.ProcessHost`).

Whatever the transport, the controller gets ``host.plant`` (the Plant protocol) and nothing
else; the experiment driver reads ``host.truth()`` for its metrics, runs scenario actions with
``host.action(name)`` and, over a link, reads the timing with ``host.link_stats()``.
"""

from __future__ import annotations

from typing import Any, Literal, get_args

import numpy as np

from inhand.control.plant import Plant
from inhand.errors import ConfigError
from inhand.runtime.hosted_plant import (
    HostConfig,
    HostedPlant,
    LockedPlant,
    PlantFactory,
    PlantHost,
    TruthT,
)
from inhand.runtime.link_timing import LinkStats, TimedClient, TimedServer
from inhand.runtime.plant_process import ProcessHost
from inhand.runtime.plant_server import PlantServer
from inhand.runtime.remote_plant import RemotePlant
from inhand.runtime.transport import inproc_pair

__all__ = [
    "TRANSPORTS",
    "InprocHost",
    "LocalHost",
    "Transport",
    "check_transport",
    "open_plant_host",
]

Transport = Literal["local", "inproc", "zenoh"]
"""Where an experiment's plant runs: in this process (``local``), behind an in-process server
(``inproc``) or in a spawned process over zenoh on loopback (``zenoh``)."""
TRANSPORTS: tuple[str, ...] = get_args(Transport)


def check_transport(name: object) -> Transport:
    """``name`` as a :data:`Transport`; ConfigError listing the choices otherwise."""
    if name == "local" or name == "inproc" or name == "zenoh":
        return name
    raise ConfigError(f"transport {name!r} unknown; use one of {', '.join(TRANSPORTS)}")


class LocalHost(PlantHost[TruthT]):
    """The hosted plant itself, in this process."""

    transport = "local"

    def __init__(self, hosted: HostedPlant[TruthT]) -> None:
        self._hosted = hosted

    @property
    def plant(self) -> Plant:
        return self._hosted.plant

    def truth(self) -> TruthT:
        return self._hosted.truth()

    def action(self, name: str) -> None:
        action = self._hosted.actions.get(name)
        if action is None:
            raise ConfigError(f"no action named {name!r}; have {sorted(self._hosted.actions)}")
        action()


class InprocHost(PlantHost[TruthT]):
    """The hosted plant behind a server thread and an in-process channel."""

    transport = "inproc"

    def __init__(self, hosted: HostedPlant[TruthT], options: HostConfig) -> None:
        self._locked = LockedPlant(hosted)
        server_channel, client_channel = inproc_pair()
        self._server_channel = TimedServer(server_channel)
        self._client = TimedClient(client_channel)
        server = PlantServer(
            plant=self._locked,
            channel=self._server_channel,
            config=options.server,
            actions=self._locked.actions(),
        )
        self._thread, self._stop = server.start()
        self._closed = False
        try:
            self._remote = RemotePlant(self._client, timeout_s=options.reply_timeout_s)
        except BaseException:
            self.close()
            raise

    @property
    def plant(self) -> Plant:
        return self._remote

    def truth(self) -> TruthT:
        value: TruthT = self._locked.truth()
        return value

    def action(self, name: str) -> None:
        self._remote.action(name)

    def link_stats(self) -> LinkStats:
        return LinkStats(
            transport=self.transport,
            round_trip_s=np.asarray(self._client.round_trips_s, dtype=float),
            served_s=np.asarray(self._server_channel.served_s(), dtype=float),
        )

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        self._thread.join()
        self._server_channel.close()
        self._client.close()


def open_plant_host(
    transport: Transport,
    factory: PlantFactory[Any, TruthT],
    config: object,
    *,
    built: HostedPlant[TruthT] | None = None,
    options: HostConfig | None = None,
) -> PlantHost[TruthT]:
    """The plant ``factory(config)`` builds, hosted over ``transport``; use it as a context
    manager (or call ``close``) so a server or plant process never outlives the experiment.

    Args:
        transport: ``local``, ``inproc`` or ``zenoh`` (see the module docstring).
        factory: builds the hosted plant from ``config``; for ``zenoh`` a module-level
            function, run in the spawned process.
        config: the factory's argument, carrying the seed; picklable for ``zenoh``.
        built: what ``factory(config)`` already returned in this process: ``local`` and
            ``inproc`` host it instead of building again (``zenoh`` always builds its own).
        options: server and timeouts; default :class:`HostConfig`.
    """
    options = HostConfig() if options is None else options
    transport = check_transport(transport)
    if transport == "zenoh":
        return ProcessHost(factory, config, options)
    hosted = factory(config) if built is None else built
    if transport == "inproc":
        return InprocHost(hosted, options)
    return LocalHost(hosted)
