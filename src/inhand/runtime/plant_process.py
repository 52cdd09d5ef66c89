"""A plant in a spawned process, served over zenoh on loopback; its truth over a private pipe.

:class:`ProcessHost` spawns (multiprocessing ``spawn``) a plant process that builds its plant
with ``factory(config)``, serves it with a :class:`~inhand.runtime.plant_server.PlantServer`
on ``tcp/127.0.0.1:PORT`` and answers the parent on a pipe: ``truth`` (for the experiment's
metrics; the controller's :class:`~inhand.runtime.remote_plant.RemotePlant` talks to the
server, which has no truth request), ``stats`` (the server's time per request) and ``stop``.

Shutdown: :meth:`ProcessHost.close` asks the process to stop, then terminates and at last kills
it. The process ignores Ctrl-C (the parent decides), and stops by itself when the pipe closes
or its parent is gone, so a killed parent leaves no plant process behind.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing as mp
import os
import signal
from multiprocessing.connection import Connection
from typing import Any

import numpy as np

from inhand.control.plant import Plant
from inhand.errors import TransportError
from inhand.runtime.hosted_plant import HostConfig, LockedPlant, PlantFactory, PlantHost, TruthT
from inhand.runtime.link_timing import LinkStats, TimedClient, TimedServer
from inhand.runtime.plant_server import PlantServer
from inhand.runtime.remote_plant import RemotePlant
from inhand.runtime.transport import ZenohClient, ZenohEndpoint, ZenohServer, free_loopback_port

__all__ = ["ProcessHost"]

_LOG = logging.getLogger(__name__)
_PARENT_CHECK_S = 0.5


class ProcessHost(PlantHost[TruthT]):
    """The plant ``factory(config)`` builds, in a spawned process, over zenoh.

    Args:
        factory: a module-level function (importable by the new process).
        config: its picklable argument (carrying the seed).
        options: server, timeouts.
    """

    transport = "zenoh"

    def __init__(
        self, factory: PlantFactory[Any, TruthT], config: object, options: HostConfig
    ) -> None:
        self._options = options
        self._closed = False
        self._stats: LinkStats | None = None
        self._remote: RemotePlant | None = None
        ctx = mp.get_context("spawn")
        endpoint = ZenohEndpoint(port=free_loopback_port(), key=f"inhand/plant/{os.getpid()}")
        self._conn, child = ctx.Pipe()
        self._process = ctx.Process(
            target=_plant_process,
            args=(factory, config, options, endpoint, child, os.getpid()),
            name="inhand-plant",
            daemon=True,
        )
        self._process.start()
        child.close()  # the child holds the only other end: its death closes the pipe
        try:
            self._expect("ready", options.start_timeout_s)
            self._client = TimedClient(ZenohClient(endpoint))
            self._remote = RemotePlant(
                self._client,
                timeout_s=options.reply_timeout_s,
                connect_timeout_s=options.start_timeout_s,
            )
        except BaseException:
            self.close()
            raise

    @property
    def pid(self) -> int | None:
        """The plant process's id."""
        return self._process.pid

    @property
    def plant(self) -> Plant:
        assert self._remote is not None
        return self._remote

    def truth(self) -> TruthT:
        self._conn.send(("truth",))
        value: TruthT = self._expect("truth", self._options.reply_timeout_s)
        return value

    def action(self, name: str) -> None:
        assert self._remote is not None
        self._remote.action(name)

    def link_stats(self) -> LinkStats | None:
        if self._stats is not None or self._closed:
            return self._stats
        self._conn.send(("stats",))
        return self._link(self._expect("stats", self._options.reply_timeout_s))

    def close(self) -> None:
        """Close the client, stop the process (terminate, then kill, if it does not)."""
        if self._closed:
            return
        self._closed = True
        if self._remote is not None:
            self._remote.close()
        timeout = self._options.stop_timeout_s
        try:
            if self._process.is_alive():
                self._conn.send(("stop",))
                served = self._expect("stopped", timeout, skip_others=True)
                if self._remote is not None:
                    self._stats = self._link(served)
        except (TransportError, OSError) as exc:
            _LOG.warning("plant process: no clean stop: %s", exc)
        finally:
            self._conn.close()
            self._end_process(timeout)

    # -- internals ----------------------------------------------------------------------------
    def _link(self, served_s: list[float]) -> LinkStats:
        return LinkStats(
            transport=self.transport,
            round_trip_s=np.asarray(self._client.round_trips_s, dtype=float),
            served_s=np.asarray(served_s, dtype=float),
        )

    def _expect(self, kind: str, timeout_s: float, *, skip_others: bool = False) -> Any:
        """The payload of the process's next message, which must be ``kind`` (``skip_others``:
        the next ``kind`` one, dropping answers to requests an interrupt left unread)."""
        while True:
            try:
                if not self._conn.poll(timeout_s):
                    raise TransportError(
                        f"the plant process sent no {kind!r} within {timeout_s:g} s"
                    )
                message = self._conn.recv()
            except (EOFError, OSError):
                code = self._process.exitcode
                raise TransportError(f"the plant process is gone (exit code {code})") from None
            if message[0] == kind:
                return message[1] if len(message) > 1 else None
            if skip_others:
                continue
            if message[0] == "error":
                raise TransportError(f"the plant process failed: {message[1]}")
            raise TransportError(f"the plant process answered {message[0]!r}, expected {kind!r}")

    def _end_process(self, timeout_s: float) -> None:
        p = self._process
        p.join(timeout_s)
        if p.is_alive():
            _LOG.warning("plant process %s did not stop within %g s: terminating", p.pid, timeout_s)
            p.terminate()
            p.join(2.0)
        if p.is_alive():
            p.kill()
            p.join(2.0)


# -- the plant process ------------------------------------------------------------------------
def _plant_process(
    factory: PlantFactory[Any, Any],
    config: object,
    options: HostConfig,
    endpoint: ZenohEndpoint,
    conn: Connection,
    parent_pid: int,
) -> None:
    """The spawned process: build, serve, answer the pipe until told to stop or orphaned."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    try:
        locked = LockedPlant(factory(config))
        channel = TimedServer(ZenohServer(endpoint))
    except Exception as exc:
        conn.send(("error", f"building or serving the plant: {type(exc).__name__}: {exc}"))
        conn.close()
        return
    server = PlantServer(
        plant=locked, channel=channel, config=options.server, actions=locked.actions()
    )
    thread, stop = server.start()
    try:
        conn.send(("ready",))
        _answer(conn, locked, channel, parent_pid)
    finally:
        stop.set()
        thread.join()
        channel.close()
        with contextlib.suppress(OSError):  # the parent may be gone
            conn.send(("stopped", channel.served_s()))
        conn.close()


def _answer(conn: Connection, locked: LockedPlant, channel: TimedServer, parent_pid: int) -> None:
    """Answer the parent's truth and stats requests until ``stop``, a closed pipe or a dead
    parent."""
    while True:
        try:
            if not conn.poll(_PARENT_CHECK_S):
                if os.getppid() != parent_pid:
                    _LOG.warning("plant process: the parent is gone; stopping")
                    return
                continue
            (kind,) = conn.recv()
        except (EOFError, OSError):
            return
        if kind == "stop":
            return
        try:
            if kind == "truth":
                conn.send(("truth", locked.truth()))
            elif kind == "stats":
                conn.send(("stats", channel.served_s()))
            else:
                conn.send(("error", f"unknown request {kind!r}"))
        except Exception as exc:
            conn.send(("error", f"{kind}: {type(exc).__name__}: {exc}"))
